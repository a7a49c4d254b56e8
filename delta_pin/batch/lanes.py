"""The full plant's forward dynamics for a block of :data:`LANES` robots at once, one robot per
SIMD lane: the arithmetic of :func:`~delta_pin.batch.closed_form.forward_dynamics_into` (the
same helpers, the same operations in the same order, so the same bits) on robots whose rod
pairs are solids of revolution about the rods and whose cross links are massless
(:func:`lane_ready`: every robot this package writes, both mass models). Plain Python here,
the twin of the build :mod:`.kernels` compiles.

A block is two flat float64 arrays, row r of lane ln at ``r * LANES + ln``: the robots
(ROBOT_SIZE rows, :mod:`.layout`; packed by :func:`pack_robot`) and the states
(:data:`STATE_ROWS` rows: the sines and cosines of q, dq [rad/s], tau [N m] in; ddq
[rad/s^2], X [m] and the status out). Laid out so, each of the kernel's loads and stores is
one vector across the lanes and LLVM vectorises the lane loop (no branch left in it, the
status a select; the sines and cosines are computed before it, as no vector sine is linked);
docs/batch.md has the measured gain and why it is built so.
"""

from __future__ import annotations

import math

import numpy as np

from .bodies import _arm_at, _axial, _axial_terms, _empty, _rates_at, _rod_at
from .chain_kinematics import _kinematics_at
from .closed_form import Acc, _forward_shapes, _platform, _solve, forward_dynamics_into
from .layout import CHAIN_SIZE, CHAINS_AT, CROSS_AT, OK, ROBOT_SIZE, ROD_AT, SHAPE

__all__ = [
    "LANES",
    "SC_AT",
    "DQ_AT",
    "TAU_AT",
    "DDQ_AT",
    "X_AT",
    "STATUS_AT",
    "STATE_ROWS",
    "HELPERS",
    "lane_ready",
    "pack_robot",
    "forward_lanes",
    "forward_dynamics_lanes",
]

#: Robots in a block: 16 float64 lanes, two AVX-512 vectors (a loop of fewer than 16
#: iterations LLVM will not vectorise with the aliasing checks it needs).
LANES = 16
#: Rows of a state block: sin q_1..3, cos q_1..3; dq; tau; then out: ddq, X, the status.
SC_AT, DQ_AT, TAU_AT, DDQ_AT, X_AT, STATUS_AT = 0, 6, 9, 12, 15, 18
STATE_ROWS = 19


def lane_ready(robot: np.ndarray) -> bool:
    """Whether a robot array's chains all have axial rod pairs
    (:func:`~delta_pin.batch.bodies._axial`) and massless cross links: the bodies the lane
    kernel sums. Any other robot runs on the one-state kernel."""
    ready = True
    for k in range(3):
        base = CHAINS_AT + k * CHAIN_SIZE
        ready = ready and _axial(robot, base + ROD_AT) and _empty(robot, base + CROSS_AT)
    return ready


def pack_robot(robot: np.ndarray, rblk: np.ndarray, ln: int) -> None:
    """Write one robot array (ROBOT_SIZE,) into lane ``ln`` of a robot block."""
    for j in range(ROBOT_SIZE):
        rblk[j * LANES + ln] = robot[j]


def _chain_acc(
    rs: np.ndarray,
    ln: int,
    k: int,
    sc: tuple[float, float, float, float, float, float],
    dq: tuple[float, float, float],
    x: tuple[float, float, float],
    jac: tuple[float, float, float, float, float, float, float, float, float],
    djdq: tuple[float, float, float],
    acc: Acc,
) -> Acc:
    """``acc`` plus chain k's arm and rod pair, in the order
    :func:`~delta_pin.batch.bodies._chain` adds them."""
    s, c = sc[k], sc[3 + k]
    geo = _rod_at(rs, LANES, ln, k, s, c, x, jac)
    m_kk, g_k = _arm_at(rs, LANES, ln, k, s, c)
    m00, m01, m02, m11, m12, m22, b0, b1, b2, g0, g1, g2 = acc
    if k == 0:
        m00, g0 = m00 + m_kk, g0 - g_k
    elif k == 1:
        m11, g1 = m11 + m_kk, g1 - g_k
    else:
        m22, g2 = m22 + m_kk, g2 - g_k
    rates = _rates_at(rs, LANES, ln, k, s, c, dq, jac, djdq, geo)
    t = _axial_terms(rs, LANES, ln, CHAINS_AT + k * CHAIN_SIZE + ROD_AT, k, geo, rates)
    return (m00 + t[0], m01 + t[1], m02 + t[2], m11 + t[3], m12 + t[4], m22 + t[5],
            b0 + t[6], b1 + t[7], b2 + t[8], g0 - t[9], g1 - t[10], g2 - t[11])  # fmt: skip


def forward_lanes(rblk: np.ndarray, sblk: np.ndarray) -> None:
    """The forward dynamics of each lane of a block (robots ``rblk``, states ``sblk``, the
    module's layout): ddq = M^-1 (tau - C dq - G) [rad/s^2], X [m] and the status (as a
    float) of :func:`~delta_pin.batch.closed_form.forward_dynamics_into`, NaN where it
    writes NaN. No shape check: the caller's blocks are (ROBOT_SIZE * LANES,) and
    (STATE_ROWS * LANES,)."""
    nan = math.nan
    for ln in range(LANES):
        sc = (sblk[SC_AT * LANES + ln], sblk[(SC_AT + 1) * LANES + ln],
              sblk[(SC_AT + 2) * LANES + ln], sblk[(SC_AT + 3) * LANES + ln],
              sblk[(SC_AT + 4) * LANES + ln], sblk[(SC_AT + 5) * LANES + ln])  # fmt: skip
        dq = (sblk[DQ_AT * LANES + ln], sblk[(DQ_AT + 1) * LANES + ln],
              sblk[(DQ_AT + 2) * LANES + ln])  # fmt: skip
        status, x, jac, djdq, _ = _kinematics_at(rblk, LANES, ln, sc, dq[0], dq[1], dq[2])
        acc = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
        acc = _chain_acc(rblk, ln, 0, sc, dq, x, jac, djdq, acc)
        acc = _chain_acc(rblk, ln, 1, sc, dq, x, jac, djdq, acc)
        acc = _chain_acc(rblk, ln, 2, sc, dq, x, jac, djdq, acc)
        acc = _platform(rblk, LANES, ln, jac, djdq, acc)
        z = _solve(
            (acc[0], acc[1], acc[2], acc[3], acc[4], acc[5]),
            (sblk[TAU_AT * LANES + ln] - acc[6] - acc[9],
             sblk[(TAU_AT + 1) * LANES + ln] - acc[7] - acc[10],
             sblk[(TAU_AT + 2) * LANES + ln] - acc[8] - acc[11]),
        )  # fmt: skip
        ok = status == OK
        sblk[DDQ_AT * LANES + ln] = z[0] if ok else nan
        sblk[(DDQ_AT + 1) * LANES + ln] = z[1] if ok else nan
        sblk[(DDQ_AT + 2) * LANES + ln] = z[2] if ok else nan
        sblk[X_AT * LANES + ln] = x[0] if ok else nan
        sblk[(X_AT + 1) * LANES + ln] = x[1] if ok else nan
        sblk[(X_AT + 2) * LANES + ln] = x[2] if ok else nan
        sblk[STATUS_AT * LANES + ln] = float(status)


def forward_dynamics_lanes(
    robots: np.ndarray,
    q: np.ndarray,
    dq: np.ndarray,
    tau: np.ndarray,
    ddq_out: np.ndarray,
    x_out: np.ndarray,
    status_out: np.ndarray,
) -> int:
    """:func:`~delta_pin.batch.closed_form.forward_dynamics_batch`, the same arguments and
    the same bits, by blocks of :data:`LANES` states (one block per parallel iteration; a
    block whose robots are not all :func:`lane_ready` runs state by state). Returns
    :data:`~delta_pin.batch.closed_form.SHAPE` (nothing written) unless the shapes agree,
    else :data:`~delta_pin.batch.closed_form.OK`."""
    n = q.shape[0]
    if not _forward_shapes(robots, q, dq, tau, ddq_out, x_out, status_out):
        return SHAPE
    shared = robots.shape[0] == 1
    template = np.empty(ROBOT_SIZE * LANES)  # the shared robot in every lane, packed once
    ready_all = False
    if shared:
        ready_all = lane_ready(robots[0])
        for ln in range(LANES):
            pack_robot(robots[0], template, ln)
    for b in prange((n + LANES - 1) // LANES):
        # the packed robot goes to the borrowing helper as it is: bound to a local here, its
        # reference count, touched by both threads at every block, cost the second thread
        # its gain (docs/batch.md)
        rblk = np.empty(ROBOT_SIZE * LANES)
        sblk = np.empty(STATE_ROWS * LANES)
        work = np.empty((5, 3))
        _block(b * LANES, robots, shared, ready_all, template, q, dq, tau, ddq_out, x_out,
               status_out, rblk, sblk, work)  # fmt: skip
    return OK


def _block(
    i0: int,
    robots: np.ndarray,
    shared: bool,
    ready_all: bool,
    template: np.ndarray,
    q: np.ndarray,
    dq: np.ndarray,
    tau: np.ndarray,
    ddq_out: np.ndarray,
    x_out: np.ndarray,
    status_out: np.ndarray,
    rblk: np.ndarray,
    sblk: np.ndarray,
    work: np.ndarray,
) -> None:
    """States i0 to i0 + 15 of :func:`forward_dynamics_lanes` (its arguments; ``template``
    the shared robot packed; ``rblk`` (each state's robot packed, unless shared), ``sblk``
    and ``work`` (5, 3) this block's scratch; borrowed arrays, nothing counted)."""
    n = q.shape[0]
    ready = ready_all
    if not shared:
        ready = True
        for ln in range(LANES):
            i = min(i0 + ln, n - 1)  # the last block's spare lanes repeat its last state
            ready = ready and lane_ready(robots[i])
            pack_robot(robots[i], rblk, ln)
    if not ready:
        for i in range(i0, min(i0 + LANES, n)):
            robot = robots[0] if shared else robots[i]
            m, b, g = work[0:3], work[3], work[4]
            status_out[i] = forward_dynamics_into(robot, q[i], dq[i], tau[i], ddq_out[i],
                                                  x_out[i], m, b, g)  # fmt: skip
        return
    for ln in range(LANES):
        i = min(i0 + ln, n - 1)
        for j in range(3):
            a = q[i, j]  # one load for both: LLVM makes them one sincos call
            sblk[(SC_AT + j) * LANES + ln] = math.sin(a)
            sblk[(SC_AT + 3 + j) * LANES + ln] = math.cos(a)
            sblk[(DQ_AT + j) * LANES + ln] = dq[i, j]
            sblk[(TAU_AT + j) * LANES + ln] = tau[i, j]
    forward_lanes(template if shared else rblk, sblk)
    for ln in range(min(LANES, n - i0)):
        i = i0 + ln
        for j in range(3):
            ddq_out[i, j] = sblk[(DDQ_AT + j) * LANES + ln]
            x_out[i, j] = sblk[(X_AT + j) * LANES + ln]
        status_out[i] = int(sblk[STATUS_AT * LANES + ln])


#: ``range`` here; ``numba.prange`` in the compiled driver.
prange = range

#: The functions :mod:`.kernels` compiles, in order (each may call the ones before).
HELPERS: tuple[str, ...] = ("lane_ready", "pack_robot", "_chain_acc", "forward_lanes", "_block")
