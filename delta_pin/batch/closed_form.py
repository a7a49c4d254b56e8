"""The full plant's reduced dynamics in closed form, on plain floats and float64 arrays: the
plain-Python twin of the compiled kernels (:mod:`delta_pin.batch.kernels` compiles these very
functions with numba; run here by CPython they are the reference the compiled ones must equal
bit for bit).

One robot is a flat float64 array (:func:`delta_pin.batch.robot.robot_array`; its layout:
:mod:`.layout`); one state is the three motor angles q [rad] and velocities dq [rad/s]. The
closed loop's equations of motion in the motor angles (the paper's Eq. 12 form, on the full
plant's bodies)

    M(q) ddq + c(q, dq) + G(q) = tau

are summed body by body (Kane's form of Pinocchio's S^T (M_tree a + b_tree)): for a body of
mass m, centre of mass r (from its frame origin), world inertia I_w about r, whose angular
velocity is omega = sum_j w_j dq_j and whose centre of mass moves with v = sum_j jv_j dq_j,

    M_ab += m jv_a . jv_b + w_a . I_w w_b
    c_a  += m jv_a . a_c + w_a . (I_w alpha + omega x I_w omega)
    G_a  -= m jv_a . g

(a_c, alpha: the accelerations at ddq = 0). The bodies: each arm (a rotation about its motor
axis v_i), each rod pair (the two rods of a parallelogram move alike, so their inertias add
in their own frames) and its Hooke joint's cross link, and the platform stages (translation
only: the platform's rotation stays the identity, so a payload's centre of mass and inertia
never act). docs/batch.md has the derivation and why it equals Pinocchio's. The kinematics are
:mod:`.chain_kinematics`'s, the bodies' sums :mod:`.bodies`'; this module holds the kernels.

Every function is numba-compatible (no Python objects, no exceptions): a status code says
whether the state assembles (:data:`OK`, :data:`NO_ASSEMBLY`, :data:`SERIAL`,
:data:`PARALLEL`; on failure the outputs are NaN) or the arrays are not the kernel's shapes
(:data:`SHAPE`; nothing written).
"""

from __future__ import annotations

import math

import numpy as np

from .bodies import _chain
from .chain_kinematics import _kinematics, _vector
from .layout import (
    ARM_AT,
    ARMATURE_AT,
    BODY_SIZE,
    CHAIN_SIZE,
    CHAINS_AT,
    CROSS_AT,
    GRAVITY_AT,
    L_AT,
    LL_AT,
    NO_ASSEMBLY,
    OK,
    PARALLEL,
    PLATFORM_AT,
    RB_AT,
    ROBOT_SIZE,
    ROD_AT,
    RP_AT,
    SERIAL,
    SHAPE,
    SINGULAR_TOL,
)

__all__ = [
    "L_AT",
    "LL_AT",
    "RB_AT",
    "RP_AT",
    "GRAVITY_AT",
    "PLATFORM_AT",
    "ARMATURE_AT",
    "CHAINS_AT",
    "BODY_SIZE",
    "ARM_AT",
    "CROSS_AT",
    "ROD_AT",
    "CHAIN_SIZE",
    "OK",
    "NO_ASSEMBLY",
    "SERIAL",
    "PARALLEL",
    "SHAPE",
    "ROBOT_SIZE",
    "SINGULAR_TOL",
    "KERNELS",
    "HELPERS",
    "platform_position",
    "dynamics",
    "mass_matrix",
    "bias",
    "gravity",
    "forward_dynamics",
    "dynamics_batch",
    "forward_dynamics_batch",
]

#: The public kernels and the helpers they call (the order :mod:`.kernels` compiles them in).
KERNELS = (
    "platform_position",
    "dynamics",
    "mass_matrix",
    "bias",
    "gravity",
    "forward_dynamics",
    "dynamics_batch",
    "forward_dynamics_batch",
)
HELPERS = ("_rows", "_states", "_forward_shapes", "_stage", "_platform", "_solve", "position_into")

#: ``range`` here; ``numba.prange`` in the compiled batch kernels.
prange = range


# ------------------------------------------------------------------------------ kernels
def platform_position(robot: np.ndarray, q: np.ndarray, x_out: np.ndarray) -> int:
    """The platform centre X [m] (3,) into ``x_out`` for motor angles q [rad] (3,) (the
    three spheres' intersection below the base); the status (NaN on failure)."""
    if not (robot.shape[0] == ROBOT_SIZE and _vector(q) and _vector(x_out)):
        return SHAPE
    return position_into(robot, q, np.zeros(3), x_out)


def position_into(robot: np.ndarray, q: np.ndarray, zero: np.ndarray, x_out: np.ndarray) -> int:
    """:func:`platform_position` (no shape check) with the caller's ``zero`` (3,) of zeros:
    nothing allocated, for the loop's every control period."""
    status, x, _, _, _ = _kinematics(robot, q, zero)
    if status == NO_ASSEMBLY:
        x = (math.nan, math.nan, math.nan)
    x_out[0], x_out[1], x_out[2] = x[0], x[1], x[2]
    return status


def dynamics(
    robot: np.ndarray,
    q: np.ndarray,
    dq: np.ndarray,
    m_out: np.ndarray,
    b_out: np.ndarray,
    g_out: np.ndarray,
    x_out: np.ndarray,
) -> int:
    """At motor angles q [rad] and velocities dq [rad/s] (3,): the reduced mass matrix
    M (3, 3) [kg m^2], the bias c = C(q, dq) dq (3,) [N m] (Coriolis and centrifugal),
    gravity G (3,) [N m] (the holding torque) and the platform centre X (3,) [m], written
    into the outputs (Eq. 12's M, C dq and G on the full plant's bodies). Returns the
    status; on failure every output is NaN (:data:`SHAPE`: nothing written)."""
    if not (
        robot.shape[0] == ROBOT_SIZE
        and _vector(q)
        and _vector(dq)
        and m_out.shape[0] == 3
        and m_out.shape[1] == 3
        and _vector(b_out)
        and _vector(g_out)
        and _vector(x_out)
    ):
        return SHAPE
    status, x, jac, djdq, sc = _kinematics(robot, q, dq)
    x_out[0], x_out[1], x_out[2] = x[0], x[1], x[2]
    if status != OK:
        for a in range(3):
            x_out[a] = math.nan
            b_out[a] = math.nan
            g_out[a] = math.nan
            for c in range(3):
                m_out[a, c] = math.nan
        return status
    for a in range(3):
        b_out[a] = 0.0
        g_out[a] = 0.0
        for c in range(3):
            m_out[a, c] = 0.0
    for k in range(3):
        _chain(robot, k, sc[k], sc[3 + k], dq, x, jac, djdq, m_out, b_out, g_out)
    acc = (m_out[0, 0], m_out[0, 1], m_out[0, 2], m_out[1, 1], m_out[1, 2], m_out[2, 2],
           b_out[0], b_out[1], b_out[2], g_out[0], g_out[1], g_out[2])  # fmt: skip
    acc = _platform(robot, 1, 0, jac, djdq, acc)
    m_out[0, 0], m_out[0, 1], m_out[0, 2] = acc[0], acc[1], acc[2]
    m_out[1, 1], m_out[1, 2], m_out[2, 2] = acc[3], acc[4], acc[5]
    b_out[0], b_out[1], b_out[2] = acc[6], acc[7], acc[8]
    g_out[0], g_out[1], g_out[2] = acc[9], acc[10], acc[11]
    # the bodies filled the upper triangle (the mass matrix is symmetric): mirror it
    for a in range(3):
        for c in range(a + 1, 3):
            m_out[c, a] = m_out[a, c]
    return status


def mass_matrix(robot: np.ndarray, q: np.ndarray, m_out: np.ndarray) -> int:
    """M(q) (3, 3) [kg m^2] into ``m_out`` (see :func:`dynamics`); the status."""
    zero = np.zeros(3)
    b, g, x = np.empty(3), np.empty(3), np.empty(3)
    return dynamics(robot, q, zero, m_out, b, g, x)


def bias(robot: np.ndarray, q: np.ndarray, dq: np.ndarray, b_out: np.ndarray) -> int:
    """c = C(q, dq) dq (3,) [N m] into ``b_out`` (see :func:`dynamics`); the status."""
    m, g, x = np.empty((3, 3)), np.empty(3), np.empty(3)
    return dynamics(robot, q, dq, m, b_out, g, x)


def gravity(robot: np.ndarray, q: np.ndarray, g_out: np.ndarray) -> int:
    """G(q) (3,) [N m] into ``g_out``: the motor torques that hold the robot still (see
    :func:`dynamics`); the status."""
    zero = np.zeros(3)
    m, b, x = np.empty((3, 3)), np.empty(3), np.empty(3)
    return dynamics(robot, q, zero, m, b, g_out, x)


def forward_dynamics(
    robot: np.ndarray,
    q: np.ndarray,
    dq: np.ndarray,
    tau: np.ndarray,
    ddq_out: np.ndarray,
    x_out: np.ndarray,
) -> int:
    """ddq = M^-1 (tau - C dq - G) [rad/s^2] (3,) under motor torques tau [N m] (3,), by the
        adjugate of M over its determinant, into ``ddq_out``; the platform centre X [m] into
        ``x_out``; the status (NaN on failure; NaN and the status OK where M is not positive
    definite, which no physical robot's is)."""
    m = np.empty((3, 3))
    b, g = np.empty(3), np.empty(3)
    return forward_dynamics_into(robot, q, dq, tau, ddq_out, x_out, m, b, g)


def forward_dynamics_into(
    robot: np.ndarray,
    q: np.ndarray,
    dq: np.ndarray,
    tau: np.ndarray,
    ddq_out: np.ndarray,
    x_out: np.ndarray,
    m: np.ndarray,
    b: np.ndarray,
    g: np.ndarray,
) -> int:
    """:func:`forward_dynamics` with the caller's scratch M (3, 3), c and G (3,) (a loop
    that calls it at every stage allocates nothing)."""
    if not (_vector(tau) and _vector(ddq_out)):
        return SHAPE
    status = dynamics(robot, q, dq, m, b, g, x_out)
    if status == SHAPE:
        return status
    if status != OK:
        ddq_out[0], ddq_out[1], ddq_out[2] = math.nan, math.nan, math.nan
        return status
    z0, z1, z2 = _solve(
        (m[0, 0], m[0, 1], m[0, 2], m[1, 1], m[1, 2], m[2, 2]),
        (tau[0] - b[0] - g[0], tau[1] - b[1] - g[1], tau[2] - b[2] - g[2]),
    )
    ddq_out[0], ddq_out[1], ddq_out[2] = z0, z1, z2
    return status


Acc = tuple[float, float, float, float, float, float, float, float, float, float, float, float]


def _platform(
    rs: np.ndarray,
    st: int,
    ln: int,
    jac: tuple[float, float, float, float, float, float, float, float, float],
    djdq: tuple[float, float, float],
    acc: Acc,
) -> Acc:
    """``acc`` = (M_00, M_01, M_02, M_11, M_12, M_22, c_0..2, G_0..2) plus the platform's
    stages, of the robot whose entry i is ``rs[i * st + ln]``: they translate with X (x),
    (X, Y) or X, on J and dJ/dt dq (each stage in turn, as :func:`dynamics` adds them)."""
    # unrolled: a block's lane loop (:mod:`.lanes`) vectorises only without inner loops
    acc = _stage(rs[PLATFORM_AT * st + ln], rs[GRAVITY_AT * st + ln], jac[0], jac[1], jac[2],
                 djdq[0], acc)  # fmt: skip
    acc = _stage(rs[(PLATFORM_AT + 1) * st + ln], rs[(GRAVITY_AT + 1) * st + ln], jac[3],
                 jac[4], jac[5], djdq[1], acc)  # fmt: skip
    return _stage(rs[(PLATFORM_AT + 2) * st + ln], rs[(GRAVITY_AT + 2) * st + ln], jac[6],
                  jac[7], jac[8], djdq[2], acc)  # fmt: skip


def _stage(mr: float, gr: float, j0: float, j1: float, j2: float, dj: float, acc: Acc) -> Acc:
    """``acc`` plus one platform stage of mass mr [kg] under gravity gr [m/s^2] along its
    axis, whose velocity is (j0, j1, j2) . dq and acceleration at ddq = 0 dj."""
    m00, m01, m02, m11, m12, m22, b0, b1, b2, g0, g1, g2 = acc
    jr0, jr1, jr2 = mr * j0, mr * j1, mr * j2
    return (m00 + jr0 * j0, m01 + jr0 * j1, m02 + jr0 * j2, m11 + jr1 * j1, m12 + jr1 * j2,
            m22 + jr2 * j2, b0 + jr0 * dj, b1 + jr1 * dj, b2 + jr2 * dj, g0 - jr0 * gr,
            g1 - jr1 * gr, g2 - jr2 * gr)  # fmt: skip


def _solve(
    m: tuple[float, float, float, float, float, float], r: tuple[float, float, float]
) -> tuple[float, float, float]:
    """M^-1 r for M = (M_00, M_01, M_02, M_11, M_12, M_22) symmetric: its adjugate over its
    determinant (one division and no square root on the critical path, where a Cholesky
    solve chains three of each); NaN where M is not positive definite (Sylvester), which no
    physical robot's is."""
    m00, m01, m02, m11, m12, m22 = m
    r0, r1, r2 = r
    a00 = m11 * m22 - m12 * m12
    a01 = m02 * m12 - m01 * m22
    a02 = m01 * m12 - m02 * m11
    a11 = m00 * m22 - m02 * m02
    a12 = m01 * m02 - m00 * m12
    a22 = m00 * m11 - m01 * m01
    det = m00 * a00 + m01 * a01 + m02 * a02
    if not (m00 > 0.0 and a22 > 0.0 and det > 0.0):
        return math.nan, math.nan, math.nan
    rd = 1.0 / det
    z0 = (a00 * r0 + a01 * r1 + a02 * r2) * rd
    z1 = (a01 * r0 + a11 * r1 + a12 * r2) * rd
    z2 = (a02 * r0 + a12 * r1 + a22 * r2) * rd
    return z0, z1, z2


def dynamics_batch(
    robots: np.ndarray,
    q: np.ndarray,
    dq: np.ndarray,
    m_out: np.ndarray,
    b_out: np.ndarray,
    g_out: np.ndarray,
    x_out: np.ndarray,
    status_out: np.ndarray,
) -> int:
    """:func:`dynamics` for N states: robots (1 or N, ROBOT_SIZE), q, dq (N, 3); outputs
    M (N, 3, 3), c and G (N, 3) [N m], X (N, 3) [m], status (N,) int. One state per
    parallel iteration (``prange``). Returns :data:`SHAPE` (nothing written) unless the
    shapes agree, else :data:`OK` (each state's status in ``status_out``)."""
    n = q.shape[0]
    if not (
        _rows(robots, n)
        and _states(q, n)
        and _states(dq, n)
        and m_out.shape[0] == n
        and m_out.shape[1] == 3
        and m_out.shape[2] == 3
        and _states(b_out, n)
        and _states(g_out, n)
        and _states(x_out, n)
        and status_out.shape[0] == n
    ):
        return SHAPE
    shared = robots.shape[0] == 1
    for i in prange(n):
        robot = robots[0] if shared else robots[i]
        status_out[i] = dynamics(robot, q[i], dq[i], m_out[i], b_out[i], g_out[i], x_out[i])
    return OK


def forward_dynamics_batch(
    robots: np.ndarray,
    q: np.ndarray,
    dq: np.ndarray,
    tau: np.ndarray,
    ddq_out: np.ndarray,
    x_out: np.ndarray,
    status_out: np.ndarray,
) -> int:
    """:func:`forward_dynamics` for N states: robots (1 or N, ROBOT_SIZE), q, dq, tau (N, 3);
    outputs ddq and X (N, 3), status (N,) int. One state per parallel iteration. Returns
    :data:`SHAPE` (nothing written) unless the shapes agree, else :data:`OK`."""
    n = q.shape[0]
    if not _forward_shapes(robots, q, dq, tau, ddq_out, x_out, status_out):
        return SHAPE
    shared = robots.shape[0] == 1
    for i in prange(n):
        robot = robots[0] if shared else robots[i]
        status_out[i] = forward_dynamics(robot, q[i], dq[i], tau[i], ddq_out[i], x_out[i])
    return OK


def _rows(robots: np.ndarray, n: int) -> bool:
    """``robots`` is (1, ROBOT_SIZE) or (n, ROBOT_SIZE)."""
    rows: int = robots.shape[0]
    return bool(robots.shape[1] == ROBOT_SIZE and (rows == 1 or rows == n))


def _states(a: np.ndarray, n: int) -> bool:
    """``a`` is (n, 3)."""
    return bool(a.shape[0] == n and a.shape[1] == 3)


def _forward_shapes(
    robots: np.ndarray,
    q: np.ndarray,
    dq: np.ndarray,
    tau: np.ndarray,
    ddq_out: np.ndarray,
    x_out: np.ndarray,
    status_out: np.ndarray,
) -> bool:
    """The arguments of :func:`forward_dynamics_batch` (and of the lane kernel's) agree:
    robots (1 or N, ROBOT_SIZE), the states and outputs (N, 3), the status (N,)."""
    n = q.shape[0]
    return bool(
        _rows(robots, n)
        and _states(q, n)
        and _states(dq, n)
        and _states(tau, n)
        and _states(ddq_out, n)
        and _states(x_out, n)
        and status_out.shape[0] == n
    )
