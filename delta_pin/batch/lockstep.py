"""The batch engine's closed loop for N robots: :func:`run_loop`, by blocks of 16 robots in
lockstep on the lane kernel (:mod:`.lanes`) where they fit, else one robot per thread
(:func:`~delta_pin.batch.loop._run_one`); each robot's run is the same either way, to the
bit (tests/batch/test_lockstep.py). In the subset of Python that numba compiles
(:mod:`.kernels` compiles it; as plain Python it is the twin the compiled build equals).
docs/batch.md says why the blocks are built so and what they gain.
"""

from __future__ import annotations

import math

import numpy as np

from .closed_form import OK
from .lanes import (
    DDQ_AT,
    DQ_AT,
    LANES,
    SC_AT,
    STATE_ROWS,
    STATUS_AT,
    TAU_AT,
    forward_lanes,
    lane_ready,
    pack_robot,
)
from .layout import ROBOT_SIZE
from .loop import (
    FULL,
    JOINT_RANGE,
    KINEMATICS,
    RUNNING,
    STATE,
    _clip,
    _combine,
    _control,
    _finish,
    _held,
    _run_one,
    _settle,
    _stage_state,
    frictional_row,
    plant_period,
)

__all__ = ["LANE_MIN", "HELPERS", "advance", "run_loop"]


#: Fewest robots :func:`run_loop` runs on the lanes: with fewer, the lane kernel's 16 lanes
#: cost more than one-state kernels on two threads (docs/batch.md). The robots are spread
#: over as few blocks as hold them, evenly: every block then holds 8 to 16.
LANE_MIN = 8


def _lanes_fit(plant_kind: int, robots: np.ndarray, n_rob: int) -> bool:
    """Whether :func:`run_loop` runs its robots by blocks on the lanes: the full plant, at
    least :data:`LANE_MIN` robots (fewer run one per thread), and every robot array,
    without and with the payload, :func:`~.lanes.lane_ready`."""
    if plant_kind != FULL or n_rob < LANE_MIN:
        return False
    for i in range(n_rob):
        if not (lane_ready(robots[i, 0]) and lane_ready(robots[i, 1])):
            return False
    return True


def _run_block(
    i0: int,
    nl: int,
    scratch: np.ndarray,
    rblk: np.ndarray,
    sblk: np.ndarray,
    flags: np.ndarray,
    t_plant: np.ndarray,
    plant_kind: int,
    robots: np.ndarray,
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
    """Robots i0 to i0 + nl - 1 of :func:`run_loop` (its arguments; the full plant) in
    lockstep, period by period: each does what :func:`_run_one` does with it (its control,
    checks, record and plant steps, in the same order), but the RK4 stages of the plant
    steps are computed for all of them by one call of :func:`~.lanes.forward_lanes` each
    (the bits of the one-state forward dynamics). A robot that ends (its status set) leaves
    the block; the others go on. Borrowed scratch: ``scratch`` (LANES, 44, 3) each robot's
    as :func:`_run_one`'s, the lane blocks ``rblk`` and ``sblk``, ``flags`` (6, LANES) (the
    payload side, running, in this plant step, its stages fine, the period's status, a
    friction term) and
    ``t_plant`` (LANES,) the plants' times [s]."""
    side, live = flags[0], flags[1]
    for ln in range(LANES):  # the spare lanes of the last block hold its last robot
        i = i0 + min(ln, nl - 1)
        for j in range(3):
            scratch[ln, 0, j] = q0[i, j]
        side[ln] = 1 if on[i, 0] else 0
        pack_robot(robots[i, side[ln]], rblk, ln)
        flags[5, ln] = 1 if frictional_row(fric[i]) else 0
    # np.int64: variables, not literals (each literal argument compiles a callee once more)
    k, running = np.int64(0), np.int64(RUNNING)
    n_live = 0
    for ln in range(nl):
        if n_periods[i0 + ln] > 0:
            live[ln] = 1
            n_live += 1
        else:  # nothing to run: complete at once, as _run_one
            _finish(i0 + ln, running, k, scratch[ln, 0], scratch[ln, 1], t_plant[ln], -1.0,
                    status, n_done, q_end, t_end)  # fmt: skip
    while n_live > 0:
        for ln in range(nl):
            if live[ln] == 0:
                continue
            i = i0 + ln
            w = scratch[ln]
            lim2 = max_error[i] * max_error[i]
            code = _control(
                i, k, ref_of[i], w, plant_kind, robots[i, side[ln]], lim2, ref_q, ref_dq,
                resolution, noisy, noise_q, noise_dq, kind, gains, state, knots, start, inv_h,
                coef, active, ref_ddq, model, summary, ref_x, win, n_win, acc, rec_q, rec_qt,
                rec_dq, rec_tau, rec_x, rec_terms,
            )  # fmt: skip
            if code != RUNNING or k + 1 == n_periods[i]:
                _finish(i, code, k if code != RUNNING else k + 1, w[0], w[1], t_plant[ln],
                        -1.0, status, n_done, q_end, t_end)  # fmt: skip
                live[ln] = 0
                n_live -= 1
        _block_period(i0, scratch, rblk, sblk, flags, t_plant, robots, substeps, dt, limit,
                      fric, q_range)  # fmt: skip
        for ln in range(nl):
            if flags[4, ln] != RUNNING:
                i = i0 + ln
                _finish(i, flags[4, ln], k + 1, scratch[ln, 0], scratch[ln, 1], t_plant[ln],
                        -1.0, status, n_done, q_end, t_end)  # fmt: skip
                n_live -= 1
        k += 1
        for ln in range(nl):  # the payload switch to period k
            i = i0 + ln
            if live[ln] == 1 and on[i, k] != side[ln]:
                side[ln] = 1 if on[i, k] else 0
                pack_robot(robots[i, side[ln]], rblk, ln)


def _block_period(
    i0: int,
    scratch: np.ndarray,
    rblk: np.ndarray,
    sblk: np.ndarray,
    flags: np.ndarray,
    t_plant: np.ndarray,
    robots: np.ndarray,
    substeps: np.ndarray,
    dt: np.ndarray,
    limit: np.ndarray,
    fric: np.ndarray,
    q_range: np.ndarray,
) -> None:
    """One control period's plant steps of the block's running robots (flags[1, ln] = 1;
    robot i0 + ln in lane ln, its state and held torques in scratch[ln], as
    :func:`~delta_pin.batch.loop.plant_period` takes them on the full plant): the steps of
    every robot on the lanes at once. On return flags[4, ln] is :data:`RUNNING` or the
    status that ended the robot's run in this period (then flags[1, ln] = 0), and
    t_plant[ln] [s] has counted its steps as the full plant counts them."""
    live, part, fine, codes = flags[1], flags[2], flags[3], flags[4]
    max_sub = 0
    for ln in range(LANES):
        codes[ln] = RUNNING
        if live[ln] == 1:
            max_sub = max(max_sub, substeps[i0 + ln])
    for sub in range(max_sub):
        for ln in range(LANES):
            part[ln] = 1 if live[ln] == 1 and sub < substeps[i0 + ln] else 0
        _block_step(i0, rblk, sblk, scratch, part, fine, robots, flags[0], flags[5], fric,
                    limit, dt)  # fmt: skip
        for ln in range(LANES):
            if part[ln] == 0:
                continue
            i = i0 + ln
            w = scratch[ln]
            code = KINEMATICS
            if fine[ln] == 1:
                _combine(w[0], w[1], dt[i], w[13:36], w[30], w[31])
                code = _settle(w[0], w[1], w[30], w[31], q_range[i, 0], q_range[i, 1],
                               q_range[i, 2] == 1.0)  # fmt: skip
            if code == RUNNING or code == JOINT_RANGE or code == STATE:
                t_plant[ln] += dt[i]  # the full plant counts the failing step
            if code != RUNNING:
                codes[ln] = code
                live[ln] = 0


def _block_step(
    i0: int,
    rblk: np.ndarray,
    sblk: np.ndarray,
    scratch: np.ndarray,
    part: np.ndarray,
    fine: np.ndarray,
    robots: np.ndarray,
    side: np.ndarray,
    frictional: np.ndarray,
    fric: np.ndarray,
    limit: np.ndarray,
    dt: np.ndarray,
) -> None:
    """One RK4 plant step of every robot of a block with ``part[ln]`` (its state
    scratch[ln, 0:2], the held torques scratch[ln, 6], :func:`full_rk4`'s stages in its
    work rows scratch[ln, 13:36]; ``frictional[ln]`` 1 when its friction row has a term):
    the torque limit's clip and, with friction, the four stages' torques robot by robot
    (:func:`_held`), the four stages' dynamics on the lanes. ``fine[ln]``: whether
    every stage's dynamics returned OK (else the step is :data:`KINEMATICS`); the stages'
    accelerations in rows 8-11 of the work rows, as :func:`_combine` reads them."""
    for ln in range(LANES):
        fine[ln] = part[ln]
        if part[ln] == 1:
            _clip(scratch[ln, 6], limit[i0 + ln], scratch[ln, 29])
    for stage in range(4):
        for ln in range(LANES):
            if fine[ln] == 0:
                continue
            i = i0 + ln
            q, dq = scratch[ln, 0], scratch[ln, 1]
            w = scratch[ln, 13:36]
            qs, vs = q, dq
            if stage > 0:
                c = 0.5 * dt[i] if stage < 3 else dt[i]
                vp = dq if stage == 1 else w[11 + stage]
                qs, vs = w[12], w[12 + stage]
                _stage_state(q, dq, c, w[7 + stage], vp, qs, vs)
            t = w[16]  # the clipped held torques, or with friction _held's sum
            with_friction = frictional[ln] == 1
            if with_friction:
                if _held(robots[i, side[ln]], qs, vs, w[16], fric[i], with_friction, w) != OK:
                    fine[ln] = 0
                    continue
                t = w[7]
            for j in range(3):
                a = qs[j]  # one load for both: LLVM makes them one sincos call
                sblk[(SC_AT + j) * LANES + ln] = math.sin(a)
                sblk[(SC_AT + 3 + j) * LANES + ln] = math.cos(a)
                sblk[(DQ_AT + j) * LANES + ln] = vs[j]
                sblk[(TAU_AT + j) * LANES + ln] = t[j]
        forward_lanes(rblk, sblk)
        for ln in range(LANES):
            if fine[ln] == 0:
                continue
            if sblk[STATUS_AT * LANES + ln] != OK:
                fine[ln] = 0
                continue
            for j in range(3):
                scratch[ln, 21 + stage, j] = sblk[(DDQ_AT + j) * LANES + ln]


def run_loop(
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
    """N closed-loop runs on the full plant (``plant_kind`` :data:`FULL`) or the simplified
    plant (:data:`SIMPLIFIED`), one robot per parallel iteration.

    Per robot i: robots[i, 0 / 1] the full plant's robot arrays without / with the payload
    (:mod:`.closed_form`), plants[i, 0 / 1] the simplified plant's arrays
    (:func:`~delta_pin.batch.simplified.plant_array`; then dt, the torque limit, friction
    and the joint range are read from them, not from dt, limit, fric, q_range); q0[i] the
    start (at rest); ref_q, ref_dq[ref_of[i]] the reference [rad], [rad/s] on the control
    grid, n_periods[i] of its samples used; on[i, k] the payload flag of period k; dt[i]
    the plant step [s], substeps[i] plant steps a period; limit[i] the torque limit [N m]
    (inf: none); fric[i] (8,) the friction (all zero: none); q_range[i] = (q_min, q_max,
    1.0 when checked) [rad]; max_error[i] the divergence threshold [rad] (inf: none);
    resolution[i] the encoder step [rad] (0: exact), with ``noisy`` noise_q[i, k] and
    noise_dq[i, k] its noise [rad], [rad/s] (N, periods, 3); kind[i], gains[i], state[i] the
    controller (:mod:`.control`), the BSNN tables shared; for the model-based ones
    (:mod:`.model_based`) model[i] their model's array and ref_ddq[ref_of[i]] the
    reference's accelerations [rad/s^2]. Outputs per period k < n_done[i]:
    the measured angles rec_q and velocities rec_dq, the true angles rec_qt, the torque
    rec_tau, the platform centre rec_x and the controller's two terms rec_terms[i, k, 0/1]
    (feedback, then compensation, integral or the model's term); status[i] a code of this
    module; q_end[i] the true angles and velocities (6,) [rad, rad/s] where the run
    stopped, t_end[i] the plant's time there [s] (the plant steps' dt summed, as the plants
    count it).

    With ``summary`` nothing is recorded (the rec_* arrays may be of any size): instead
    acc[i] accumulates the metrics (:func:`~delta_pin.batch.summary.accumulate`, the
    reference's platform centre ref_x [m] and its windows win[r] (W, 4), n_win[r] of them;
    the platform centre of the simplified plant's angles from robots[i, 0]'s lengths).
    """
    n_rob = q0.shape[0]
    blocks = _lanes_fit(plant_kind, robots, n_rob)
    # one parallel loop over blocks or robots (two loops compiled numba's parallel code twice)
    n_units = (n_rob + LANES - 1) // LANES if blocks else n_rob
    for u in prange(n_units):
        # np.int64: numba types u as int64 when it types the loop, then as uint64 in the
        # parallel body it outlines (and would compile the callees twice, tests/batch)
        i0, nl = _unit(np.int64(u), n_units, n_rob, blocks)
        scratch = np.zeros((LANES if blocks else 1, 44, 3))  # each robot's, as _run_one's
        if blocks:  # blocks of as many robots as can be (8 to 16 each)
            rblk = np.empty(ROBOT_SIZE * LANES)
            sblk = np.zeros(STATE_ROWS * LANES)
            flags = np.zeros((6, LANES), dtype=np.int64)
            t_plant = np.zeros(LANES)
            _run_block(
                i0, nl, scratch, rblk, sblk, flags, t_plant, plant_kind, robots, q0, ref_q,
                ref_dq, ref_of, n_periods, on, dt, substeps, limit, fric, q_range, max_error,
                resolution, noisy, noise_q, noise_dq, kind, gains, state, knots, start, inv_h,
                coef, active, rec_q, rec_qt, rec_dq, rec_tau, rec_x, rec_terms, status, n_done,
                q_end, t_end, ref_ddq, model, summary, ref_x, win, n_win, acc,
            )  # fmt: skip
        else:
            for j in range(3):  # the true angles (row 1, the velocities: zeros), one by one:
                scratch[0, 0, j] = q0[i0, j]  # an array assignment compiles numba's strings
            _run_one(
                i0, scratch[0], plant_kind, robots, plants, q0, ref_q, ref_dq, ref_of,
                n_periods, on, dt, substeps, limit, fric, q_range, max_error, resolution,
                noisy, noise_q, noise_dq, kind, gains, state, knots, start, inv_h, coef,
                active, rec_q, rec_qt, rec_dq, rec_tau, rec_x, rec_terms, status, n_done,
                q_end, t_end, ref_ddq, model, summary, ref_x, win, n_win, acc,
            )  # fmt: skip


def _unit(u: int, n_units: int, n_rob: int, blocks: bool) -> tuple[int, int]:
    """(first robot, robots) of parallel unit u: a block of the n_rob robots spread evenly
    over n_units blocks, or robot u alone."""
    if not blocks:
        return u, 1
    i0 = (u * n_rob) // n_units
    return i0, ((u + 1) * n_rob) // n_units - i0


def _advance_block(
    i0: int,
    nl: int,
    scratch: np.ndarray,
    rblk: np.ndarray,
    sblk: np.ndarray,
    flags: np.ndarray,
    t_lane: np.ndarray,
    robots: np.ndarray,
    q: np.ndarray,
    dq: np.ndarray,
    tau: np.ndarray,
    alive: np.ndarray,
    loaded: np.ndarray,
    k: int,
    on: np.ndarray,
    substeps: np.ndarray,
    dt: np.ndarray,
    limit: np.ndarray,
    fric: np.ndarray,
    q_range: np.ndarray,
    status: np.ndarray,
    t_plant: np.ndarray,
    t_end: np.ndarray,
) -> None:
    """:func:`advance` for robots i0 to i0 + nl - 1 on the lanes (the borrowed scratch as
    :func:`_run_block`'s; ``t_lane`` (LANES,) their plants' times)."""
    side, live = flags[0], flags[1]
    for ln in range(LANES):  # the spare lanes of the last block hold its last robot
        i = i0 + min(ln, nl - 1)
        side[ln] = 1 if loaded[i] else 0
        pack_robot(robots[i, side[ln]], rblk, ln)
        live[ln] = 1 if ln < nl and alive[i] else 0
        flags[5, ln] = 1 if frictional_row(fric[i]) else 0
        for j in range(3):
            scratch[ln, 0, j], scratch[ln, 1, j], scratch[ln, 6, j] = q[i, j], dq[i, j], tau[i, j]
        t_lane[ln] = t_plant[i]
    _block_period(i0, scratch, rblk, sblk, flags, t_lane, robots, substeps, dt, limit, fric,
                  q_range)  # fmt: skip
    for ln in range(nl):
        i = i0 + ln
        if not alive[i]:
            continue
        for j in range(3):
            q[i, j], dq[i, j] = scratch[ln, 0, j], scratch[ln, 1, j]
        t_plant[i] = t_lane[ln]
        code = flags[4, ln]
        if code != RUNNING:
            status[i] = code
            alive[i] = False
            t_end[i] = t_lane[ln]
        elif k + 1 < on.shape[1] and on[i, k + 1] != loaded[i]:
            loaded[i] = on[i, k + 1]


def advance(
    plant_kind: int,
    robots: np.ndarray,
    plants: np.ndarray,
    q: np.ndarray,
    dq: np.ndarray,
    tau: np.ndarray,
    alive: np.ndarray,
    loaded: np.ndarray,
    k: int,
    on: np.ndarray,
    substeps: np.ndarray,
    dt: np.ndarray,
    limit: np.ndarray,
    fric: np.ndarray,
    q_range: np.ndarray,
    work: np.ndarray,
    status: np.ndarray,
    t_plant: np.ndarray,
    t_end: np.ndarray,
) -> None:
    """One control period of N robots under the torques tau (N, 3) [N m] (q, dq (N, 3)
    in place; :func:`run_loop`'s arrays): the plant steps of each live robot, its status
    and times when it fails (then ``alive[i]`` is cleared), the payload switch to period
    k + 1 (``loaded[i]``). Used by :func:`delta_pin.batch.engine.run_with` between two
    calls of a controller written in numpy. By blocks on the lanes where :func:`run_loop`
    would run them so, the same bits."""
    n_rob = q.shape[0]
    blocks = _lanes_fit(plant_kind, robots, n_rob)
    n_units = (n_rob + LANES - 1) // LANES if blocks else n_rob
    for u in prange(n_units):  # as run_loop's units
        i0, nl = _unit(np.int64(u), n_units, n_rob, blocks)
        if blocks:
            scratch = np.zeros((LANES, 44, 3))
            rblk = np.empty(ROBOT_SIZE * LANES)
            sblk = np.zeros(STATE_ROWS * LANES)
            flags = np.zeros((6, LANES), dtype=np.int64)
            t_lane = np.zeros(LANES)
            _advance_block(
                i0, nl, scratch, rblk, sblk, flags, t_lane, robots, q, dq, tau, alive, loaded,
                k, on, substeps, dt, limit, fric, q_range, status, t_plant, t_end,
            )  # fmt: skip
        elif alive[i0]:
            i = i0
            side = loaded[i]
            out9 = np.empty(9)
            frictional = frictional_row(fric[i])
            code, t, t_fail = plant_period(
                plant_kind, robots[i, side], plants[i, side], q[i], dq[i], tau[i],
                substeps[i], limit[i], fric[i], frictional, dt[i], q_range[i, 0],
                q_range[i, 1], q_range[i, 2] == 1.0, work[i], out9, t_plant[i],
            )  # fmt: skip
            t_plant[i] = t
            if code != RUNNING:
                status[i] = code
                alive[i] = False
                t_end[i] = t_fail if t_fail >= 0.0 else t
            elif k + 1 < on.shape[1] and on[i, k + 1] != loaded[i]:
                loaded[i] = on[i, k + 1]


#: ``range`` here; ``numba.prange`` in the compiled loop.
prange = range

#: The functions :mod:`.kernels` compiles, in order (each may call the ones before).
HELPERS: tuple[str, ...] = ("_lanes_fit", "_unit", "_block_step", "_block_period", "_run_block",
                            "_advance_block", "advance", "run_loop")  # fmt: skip
