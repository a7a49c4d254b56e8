"""The batch engine's closed loop, robot by robot (:mod:`.lockstep` runs N robots on it): the
single-case runner's loop (:func:`delta_pin.sim.runner.run_closed_loop`) on plain arrays, in
the subset of Python that numba compiles (:mod:`.kernels` compiles it with the dynamics and
the controllers; as plain Python it is the twin the compiled build equals).

At each control instant t_k: the encoder's reading of the state (its noise drawn beforehand
in the same order as :class:`~delta_pin.dynamics.Encoder` draws it), the divergence check
on the true tracking error, the controller (:mod:`.control`), the torque check, the
recording, then ``substeps`` plant steps under the held torque and the payload switch. The
full plant is its reduced dynamics in the three motor angles (:mod:`.closed_form`) under
the plants' RK4 (:func:`delta_pin.dynamics.schemes.rk4`, the same operations in the same
order), the torque limit and the motor friction of :class:`~delta_pin.dynamics.Friction`.

Status codes of a run (``status[i]``; :data:`REASONS` says each in words):
"""

from __future__ import annotations

import math

import numpy as np

from . import simplified as sp
from .closed_form import OK, forward_dynamics_into, position_into
from .control import COMPUTED_TORQUE, PD, PD_BSNN, PID, pd_torque, pdbsnn_torque, pid_torque
from .model_based import model_torque
from .passive import passive_damping
from .simplified import plant_step as simplified_step
from .summary import accumulate

__all__ = [
    "RUNNING",
    "DONE",
    "TRACKING",
    "STATE",
    "TORQUE",
    "JOINT_RANGE",
    "KINEMATICS",
    "CONTROLLER",
    "REASONS",
    "HELPERS",
    "friction_torque",
    "full_rk4",
    "full_step",
    "FULL",
    "SIMPLIFIED",
    "plant_period",
    "positions",
]

RUNNING, DONE, TRACKING, STATE, TORQUE, JOINT_RANGE, KINEMATICS, CONTROLLER = range(8)
#: The plants the loop runs: the full plant's reduced dynamics, the paper's model.
FULL, SIMPLIFIED = 0, 1
#: What each status means (the row's reason; the numbers are the run's own).
REASONS: dict[int, str] = {
    RUNNING: "not run",
    DONE: "complete",
    TRACKING: "joint tracking error |q_d - q| exceeds max_error",
    STATE: "the plant's state is not finite",
    TORQUE: "the controller returned a non-finite torque",
    JOINT_RANGE: "a motor angle left the arms' range",
    KINEMATICS: "the state left the region where the kinematics exist",
    CONTROLLER: "the controller refused a non-finite state",
}
#: Friction parameters of one robot, shape (8,): the motors' viscous (3) [N m s/rad] and
#: Coulomb (3) [N m] friction, its smoothing [rad/s], the passive joints' viscous friction
#: [N m s/rad] (the full plant's).
FRICTION_SIZE = 8


def friction_torque(fric: np.ndarray, dq: np.ndarray, out: np.ndarray) -> None:
    """The motors' friction torques [N m] at dq [rad/s]: -c_v w - c_c tanh(w / s), as
    :meth:`~delta_pin.dynamics.Friction.torque`."""
    s = fric[6]
    for j in range(3):
        w = dq[j]
        out[j] = -fric[j] * w - fric[3 + j] * math.tanh(w / s)


def frictional_row(fric: np.ndarray) -> bool:
    """Whether a friction row (8,) (:func:`~.lockstep.run_loop`'s ``fric[i]``) has a term: a motor's
    viscous or Coulomb coefficient, or the passive joints' viscous one (index 6 is the
    smoothing velocity). Typed ``bool`` at its callers from the start: a local first bound
    to the literal ``False`` had every callee it was passed to compiled once more for
    ``Literal[bool](False)`` (tests/batch/test_kernels.py)."""
    active: bool = (fric[0] != 0.0 or fric[1] != 0.0 or fric[2] != 0.0 or fric[3] != 0.0
                    or fric[4] != 0.0 or fric[5] != 0.0 or fric[7] != 0.0)  # fmt: skip
    return active


def _held(
    robot: np.ndarray,
    q: np.ndarray,
    dq: np.ndarray,
    tau: np.ndarray,
    fric: np.ndarray,
    frictional: bool,
    w: np.ndarray,
) -> int:
    """The torques [N m] the dynamics see at (q, dq) into w[7]: the held torques tau plus
    the friction at dq, the motors' and, with fric[7] > 0, the passive joints'
    (-fric[7] D(q) dq, :func:`~delta_pin.batch.passive.passive_damping`); the status of the
    damping (OK without it). ``w`` (23, 3) the scratch (rows 6-7: the friction and the
    torques; 19-21: D; 22: zeros)."""
    t = w[7]
    for j in range(3):
        t[j] = tau[j]
    if frictional:
        friction_torque(fric, dq, w[6])
        for j in range(3):
            t[j] = tau[j] + w[6, j]
        cp = fric[7]
        if cp > 0.0:
            dmat = w[19:22]
            for j in range(3):
                w[22, j] = 0.0
            st = passive_damping(robot, q, w[22], dmat)
            if st != OK:
                return st
            for j in range(3):
                t[j] -= cp * (dmat[j, 0] * dq[0] + dmat[j, 1] * dq[1] + dmat[j, 2] * dq[2])
    return OK


def _acc(
    robot: np.ndarray,
    q: np.ndarray,
    dq: np.ndarray,
    tau: np.ndarray,
    fric: np.ndarray,
    frictional: bool,
    ddq: np.ndarray,
    w: np.ndarray,
) -> int:
    """ddq [rad/s^2] under the held torques tau plus the friction at dq (:func:`_held`);
    ``w`` (23, 3) the scratch (rows 0-4: M, c, G; 5: X; 6-7, 19-22: :func:`_held`'s)."""
    if not frictional:  # tau as it is (_held would copy it)
        return forward_dynamics_into(robot, q, dq, tau, ddq, w[5], w[0:3], w[3], w[4])
    st = _held(robot, q, dq, tau, fric, frictional, w)
    if st != OK:
        for j in range(3):
            ddq[j] = math.nan
        return st
    return forward_dynamics_into(robot, q, dq, w[7], ddq, w[5], w[0:3], w[3], w[4])


def _stage_state(
    q: np.ndarray,
    dq: np.ndarray,
    c: float,
    kp: np.ndarray,
    vp: np.ndarray,
    qs: np.ndarray,
    vs: np.ndarray,
) -> None:
    """An RK4 stage's state: vs = dq + c kp, qs = q + c vp (c: dt / 2 or dt; kp, vp: the
    previous stage's acceleration and velocity)."""
    for j in range(3):
        vs[j] = dq[j] + c * kp[j]
        qs[j] = q[j] + c * vp[j]


def _combine(
    q: np.ndarray,
    dq: np.ndarray,
    dt: float,
    w: np.ndarray,
    q_out: np.ndarray,
    dq_out: np.ndarray,
) -> None:
    """RK4's step from the four stages' accelerations k1..k4 (``w`` rows 8-11)."""
    k1, k2, k3, k4 = w[8], w[9], w[10], w[11]
    sixth = dt / 6.0
    for j in range(3):
        k23 = k2[j] + 1.0 * k3[j]
        q_out[j] = q[j] + dt * (dq[j] + sixth * (k1[j] + 1.0 * k23))
        dq_out[j] = dq[j] + sixth * ((k1[j] + 2.0 * k23) + 1.0 * k4[j])


def full_rk4(
    robot: np.ndarray,
    q: np.ndarray,
    dq: np.ndarray,
    tau: np.ndarray,
    fric: np.ndarray,
    frictional: bool,
    dt: float,
    q_out: np.ndarray,
    dq_out: np.ndarray,
    w: np.ndarray,
) -> int:
    """One RK4 step of dt [s] of the reduced dynamics (the plants' scheme, the same
    operations in the same order as :func:`~delta_pin.dynamics.schemes.rk4` on three
    floats) into q_out, dq_out; the status of the dynamics. ``w`` (23, 3) the scratch."""
    k1, k2, k3, k4 = w[8], w[9], w[10], w[11]
    qs, v2, v3, v4 = w[12], w[13], w[14], w[15]
    h = 0.5 * dt
    st = _acc(robot, q, dq, tau, fric, frictional, k1, w)
    if st != OK:
        return st
    _stage_state(q, dq, h, k1, dq, qs, v2)
    st = _acc(robot, qs, v2, tau, fric, frictional, k2, w)
    if st != OK:
        return st
    _stage_state(q, dq, h, k2, v2, qs, v3)
    st = _acc(robot, qs, v3, tau, fric, frictional, k3, w)
    if st != OK:
        return st
    _stage_state(q, dq, dt, k3, v3, qs, v4)
    st = _acc(robot, qs, v4, tau, fric, frictional, k4, w)
    if st != OK:
        return st
    _combine(q, dq, dt, w, q_out, dq_out)
    return OK


def full_step(
    robot: np.ndarray,
    q: np.ndarray,
    dq: np.ndarray,
    tau: np.ndarray,
    limit: float,
    fric: np.ndarray,
    frictional: bool,
    dt: float,
    q_lo: float,
    q_hi: float,
    limited: bool,
    w: np.ndarray,
) -> int:
    """One plant step of the full plant in place (q, dq): the torque limit's clip (inf:
    none), RK4, the finiteness and the joint-range checks of
    :meth:`~delta_pin.dynamics.FullPlant.step`; a status of this module. ``w`` (23, 3) the
    scratch."""
    t, qn, dqn = w[16], w[17], w[18]
    _clip(tau, limit, t)
    st = full_rk4(robot, q, dq, t, fric, frictional, dt, qn, dqn, w)
    if st != OK:
        return KINEMATICS
    return _settle(q, dq, qn, dqn, q_lo, q_hi, limited)


def _clip(tau: np.ndarray, limit: float, t: np.ndarray) -> None:
    """t = tau clipped to +-limit [N m] (inf: none)."""
    for j in range(3):
        t[j] = min(max(tau[j], -limit), limit)


def _settle(
    q: np.ndarray,
    dq: np.ndarray,
    qn: np.ndarray,
    dqn: np.ndarray,
    q_lo: float,
    q_hi: float,
    limited: bool,
) -> int:
    """A plant step's end: the finiteness check of (qn, dqn) (:data:`STATE`, the state left
    as it was), the joint-range check (:data:`JOINT_RANGE`, the state moved), else
    :data:`RUNNING` and (q, dq) = (qn, dqn)."""
    if not math.isfinite(qn[0] + qn[1] + qn[2] + dqn[0] + dqn[1] + dqn[2]):
        return STATE
    if limited:
        for j in range(3):
            if not q_lo <= qn[j] <= q_hi:
                for i in range(3):
                    q[i], dq[i] = qn[i], dqn[i]
                return JOINT_RANGE
    for j in range(3):
        q[j], dq[j] = qn[j], dqn[j]
    return RUNNING


def simplified_code(status: int) -> int:
    """This module's status of a :func:`~delta_pin.batch.simplified.plant_step` status."""
    if status == sp.OK:
        return RUNNING
    if status == sp.JOINT_LIMIT:
        return JOINT_RANGE
    if status == sp.BAD_TORQUE:
        return TORQUE
    if status == sp.NOT_FINITE or status == sp.NOT_FINITE_INPUT or status == sp.OVERFLOW:
        return STATE
    return KINEMATICS


def plant_period(
    plant_kind: int,
    robot: np.ndarray,
    pa: np.ndarray,
    q: np.ndarray,
    dq: np.ndarray,
    tau: np.ndarray,
    n_sub: int,
    limit: float,
    fric: np.ndarray,
    frictional: bool,
    dt: float,
    lo: float,
    hi: float,
    checked: bool,
    work: np.ndarray,
    out9: np.ndarray,
    t_plant: float,
) -> tuple[int, float, float]:
    """``n_sub`` plant steps under the held torques tau [N m], (q, dq) in place: the full
    plant (:func:`full_step`) or the simplified one
    (:func:`~delta_pin.batch.simplified.plant_step`, the state its errors report kept).
    Returns (a status of this module, the plant's time [s] after the steps it counts, the
    time of the error when the plant reports another one, else -1)."""
    code = RUNNING
    t_fail = -1.0
    for _ in range(n_sub):
        if plant_kind == FULL:
            code = full_step(robot, q, dq, tau, limit, fric, frictional, dt, lo, hi, checked,
                             work)  # fmt: skip
            if code == RUNNING or code == JOINT_RANGE or code == STATE:
                t_plant += dt  # the full plant counts the failing step
        else:
            st = simplified_step(pa, q, dq, tau, out9)
            code = simplified_code(st)
            if st == sp.OK or st == sp.JOINT_LIMIT or st == sp.NOT_FINITE:
                for j in range(3):  # the state these report
                    q[j], dq[j] = out9[j], out9[3 + j]
            if code == RUNNING:
                t_plant += dt
            elif code == JOINT_RANGE:
                t_fail = t_plant + dt  # its error's time (the plant's own is not)
        if code != RUNNING:
            break
    return code, t_plant, t_fail


def positions(
    robots: np.ndarray, loaded: np.ndarray, q: np.ndarray, alive: np.ndarray, x_out: np.ndarray
) -> None:
    """The platform centre X [m] of each live robot i at q[i] into x_out[i] (N, 3), from
    its robot array with or without the payload (``loaded[i]``); :func:`run_with`'s record
    of a control period (:func:`delta_pin.batch.engine.run_with`)."""
    zero = np.zeros(3)
    for i in prange(q.shape[0]):
        if alive[i]:
            position_into(robots[i, loaded[i]], q[i], zero, x_out[i])


def _run_one(
    i: int,
    scratch: np.ndarray,
    plant_kind: int,
    robots: np.ndarray,
    plants: np.ndarray,
    q0: np.ndarray,
    ref_q: np.ndarray,
    ref_dq: np.ndarray,
    ref_of: np.ndarray,
    n_periods: np.ndarray,
    on: np.ndarray,
    dt: np.ndarray,
    substeps: np.ndarray,
    limit: np.ndarray,
    fric: np.ndarray,
    q_range: np.ndarray,
    max_error: np.ndarray,
    resolution: np.ndarray,
    noisy: bool,
    noise_q: np.ndarray,
    noise_dq: np.ndarray,
    kind: np.ndarray,
    gains: np.ndarray,
    state: np.ndarray,
    knots: np.ndarray,
    start: np.ndarray,
    inv_h: np.ndarray,
    coef: np.ndarray,
    active: np.ndarray,
    rec_q: np.ndarray,
    rec_qt: np.ndarray,
    rec_dq: np.ndarray,
    rec_tau: np.ndarray,
    rec_x: np.ndarray,
    rec_terms: np.ndarray,
    status: np.ndarray,
    n_done: np.ndarray,
    q_end: np.ndarray,
    t_end: np.ndarray,
    ref_ddq: np.ndarray,
    model: np.ndarray,
    summary: bool,
    ref_x: np.ndarray,
    win: np.ndarray,
    n_win: np.ndarray,
    acc: np.ndarray,
) -> None:
    """Robot i of :func:`~.lockstep.run_loop` (its arguments), in the robot's ``scratch``
    (44, 3): rows 0-1 the true angles and velocities (q0[i] and zeros at the start), then
    the readings, errors, torque, the controller's terms, X, the plant's and the model's
    work, zeros (compiled without numba's runtime: no array here is reference counted,
    :mod:`.kernels`)."""
    q, dq = scratch[0], scratch[1]
    out9 = scratch[10:13].reshape(9)
    work = scratch[13:36]
    r = ref_of[i]
    n = n_periods[i]
    loaded = on[i, 0]
    side = 1 if loaded else 0
    robot = robots[i, side]
    pa = plants[i, side]
    lim2 = max_error[i] * max_error[i]
    frictional = frictional_row(fric[i])
    code = RUNNING
    t_plant, t_fail = 0.0, -1.0
    k = np.int64(0)  # not the literal 0: accumulate(..., k) would compile for both
    while k < n:
        code = _control(
            i, k, r, scratch, plant_kind, robot, lim2, ref_q, ref_dq, resolution, noisy,
            noise_q, noise_dq, kind, gains, state, knots, start, inv_h, coef, active, ref_ddq,
            model, summary, ref_x, win, n_win, acc, rec_q, rec_qt, rec_dq, rec_tau, rec_x,
            rec_terms,
        )  # fmt: skip
        if code != RUNNING:
            break
        k += 1
        if k == n:
            break
        lo, hi, checked = q_range[i, 0], q_range[i, 1], q_range[i, 2] == 1.0
        code, t_plant, t_fail = plant_period(
            plant_kind, robot, pa, q, dq, scratch[6], substeps[i], limit[i], fric[i],
            frictional, dt[i], lo, hi, checked, work, out9, t_plant,
        )  # fmt: skip
        if code != RUNNING:
            break
        if on[i, k] != loaded:
            loaded = on[i, k]
            side = 1 if loaded else 0
            robot = robots[i, side]
            pa = plants[i, side]
    _finish(i, code, k, q, dq, t_plant, t_fail, status, n_done, q_end, t_end)


def _finish(
    i: int,
    code: int,
    k: int,
    q: np.ndarray,
    dq: np.ndarray,
    t_plant: float,
    t_fail: float,
    status: np.ndarray,
    n_done: np.ndarray,
    q_end: np.ndarray,
    t_end: np.ndarray,
) -> None:
    """Robot i's run ended after k control periods with ``code`` (:data:`RUNNING`: it
    completed): its status, periods done, final state and the plant's time [s]."""
    n_done[i] = k
    status[i] = DONE if code == RUNNING else code
    for j in range(3):
        q_end[i, j], q_end[i, 3 + j] = q[j], dq[j]
    t_end[i] = t_fail if t_fail >= 0.0 else t_plant


def _control(
    i: int,
    k: int,
    r: int,
    scratch: np.ndarray,
    plant_kind: int,
    robot: np.ndarray,
    lim2: float,
    ref_q: np.ndarray,
    ref_dq: np.ndarray,
    resolution: np.ndarray,
    noisy: bool,
    noise_q: np.ndarray,
    noise_dq: np.ndarray,
    kind: np.ndarray,
    gains: np.ndarray,
    state: np.ndarray,
    knots: np.ndarray,
    start: np.ndarray,
    inv_h: np.ndarray,
    coef: np.ndarray,
    active: np.ndarray,
    ref_ddq: np.ndarray,
    model: np.ndarray,
    summary: bool,
    ref_x: np.ndarray,
    win: np.ndarray,
    n_win: np.ndarray,
    acc: np.ndarray,
    rec_q: np.ndarray,
    rec_qt: np.ndarray,
    rec_dq: np.ndarray,
    rec_tau: np.ndarray,
    rec_x: np.ndarray,
    rec_terms: np.ndarray,
) -> int:
    """Control instant k of robot i (its reference r, its ``scratch`` as in
    :func:`_run_one`, ``robot`` its robot array now, lim2 the squared divergence threshold
    [rad^2]): the encoder's reading, the divergence check, the controller into
    scratch[6], the torque check, the record or the metrics. :data:`RUNNING`, or the
    status that ends the run."""
    q, dq = scratch[0], scratch[1]
    qm, dqm, e, de = scratch[2], scratch[3], scratch[4], scratch[5]
    tau, terms, x = scratch[6], scratch[7:9], scratch[9]
    mwork = scratch[36:43]
    zero = scratch[43]
    for j in range(3):
        qm[j], dqm[j] = q[j], dq[j]
        if noisy:
            qm[j] += noise_q[i, k, j]
            dqm[j] += noise_dq[i, k, j]
        if resolution[i] > 0.0:
            qm[j] = np.round(qm[j] / resolution[i]) * resolution[i]
    err = 0.0
    for j in range(3):
        d = ref_q[r, k, j] - q[j]
        err += d * d
    if not err <= lim2:
        return STATE if not math.isfinite(q[0] + q[1] + q[2]) else TRACKING
    for j in range(3):
        e[j] = ref_q[r, k, j] - qm[j]
        de[j] = ref_dq[r, k, j] - dqm[j]
    ok = True
    if kind[i] == PD:
        pd_torque(e, de, gains[i], tau, terms)
    elif kind[i] == PID:
        ok = pid_torque(e, de, gains[i], state[i], tau, terms)
    elif kind[i] == PD_BSNN:
        ok = pdbsnn_torque(e, de, gains[i], state[i], knots, start, inv_h, coef, active, tau,
                           terms)  # fmt: skip
    elif model_torque(kind[i] == COMPUTED_TORQUE, gains[i], model[i], qm, dqm, e, de,
                      ref_ddq[r, k], tau, terms, mwork) != OK:  # fmt: skip
        return KINEMATICS  # the controller's model left its kinematics
    if not ok:
        return CONTROLLER
    if not math.isfinite(tau[0] * tau[0] + tau[1] * tau[1] + tau[2] * tau[2]):
        return TORQUE
    if plant_kind == FULL or summary:
        position_into(robot, q, zero, x)
    if summary:
        accumulate(acc[i], ref_x[r, k], ref_q[r, k], q, x, tau, win[r], n_win[r], k)
    else:
        for j in range(3):
            rec_q[i, k, j], rec_qt[i, k, j], rec_dq[i, k, j] = qm[j], q[j], dqm[j]
            rec_tau[i, k, j], rec_x[i, k, j] = tau[j], x[j]
            rec_terms[i, k, 0, j], rec_terms[i, k, 1, j] = terms[0, j], terms[1, j]
    return RUNNING


#: ``range`` here; ``numba.prange`` in the compiled loop.
prange = range

#: The functions :mod:`.kernels` compiles, in order (each may call the ones before).
HELPERS: tuple[str, ...] = (
    "friction_torque", "frictional_row", "_held", "_acc", "_stage_state", "_combine",
    "full_rk4", "_clip", "_settle", "full_step", "simplified_code", "plant_period", "_finish",
    "_control", "_run_one", "positions",
)  # fmt: skip
