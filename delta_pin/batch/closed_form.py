"""The full plant's reduced dynamics in closed form, on plain floats and float64 arrays: the
plain-Python twin of the compiled kernels (:mod:`delta_pin.batch.kernels` compiles these very
functions with numba; run here by CPython they are the reference the compiled ones must equal
bit for bit).

One robot is a flat float64 array (:func:`delta_pin.batch.robot.robot_array`, layout below);
one state is the three motor angles q [rad] and velocities dq [rad/s]. The closed loop's
equations of motion in the motor angles (the paper's Eq. 12 form, on the full plant's bodies)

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
never act). docs/batch.md has the derivation and why it equals Pinocchio's.

Every function is numba-compatible (no Python objects, no exceptions): a status code says
whether the state assembles (:data:`OK`, :data:`NO_ASSEMBLY`, :data:`SERIAL`,
:data:`PARALLEL`; on failure the outputs are NaN) or the arrays are not the kernel's shapes
(:data:`SHAPE`; nothing written).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

__all__ = [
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

# ----------------------------------------------------------------------------- layout
#: Offsets in a robot array: lengths [m] L, l, Rb, Rp; gravity (3,) [m/s^2], base axes.
L_AT, LL_AT, RB_AT, RP_AT = 0, 1, 2, 3
GRAVITY_AT = 4
#: Masses [kg] that move with the platform's x, y and z (the slides' stages, payload in).
PLATFORM_AT = 7
#: The motors' armature (rotor inertia) [kg m^2].
ARMATURE_AT = 10
#: First chain block; each holds u_i (x, y), then three bodies: arm, cross link, rod pair.
CHAINS_AT = 13
#: A body: mass [kg], centre of mass (3,) [m] and inertia about it (3x3 row-major) [kg m^2],
#: in the body's joint frame.
BODY_SIZE = 13
ARM_AT, CROSS_AT, ROD_AT = 2, 2 + BODY_SIZE, 2 + 2 * BODY_SIZE
CHAIN_SIZE = 2 + 3 * BODY_SIZE
#: Length of a robot array.
ROBOT_SIZE = CHAINS_AT + 3 * CHAIN_SIZE

#: Status codes: assembled; the three spheres do not meet; serial or parallel singularity;
#: the arrays' shapes are not the kernel's (nothing written: numba checks no bounds).
OK, NO_ASSEMBLY, SERIAL, PARALLEL, SHAPE = 0, 1, 2, 3, 4
#: Threshold of the normalised singularity measures, as
#: :data:`delta_pin.robot.kinematics_one.SINGULAR_TOL` (tests/batch checks they are equal).
SINGULAR_TOL = 1e-7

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
HELPERS = (
    "_vector",
    "_dot",
    "_cross",
    "_axpy",
    "_frame",
    "_world_inertia",
    "_sym_times",
    "_kinematics",
    "_column",
    "_rod",
    "_row",
    "_empty",
    "_axial",
    "_body",
    "_axial_body",
    "_chain",
    "_rows",
    "_states",
    "position_into",
)

#: ``range`` here; ``numba.prange`` in the compiled batch kernels.
prange = range


# ---------------------------------------------------------------------- 3-vector helpers
def _vector(a: np.ndarray) -> bool:
    """``a`` has shape (3,)."""
    return a.ndim == 1 and a.shape[0] == 3


def _dot(a: tuple[float, float, float], b: tuple[float, float, float]) -> float:
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def _cross(
    a: tuple[float, float, float], b: tuple[float, float, float]
) -> tuple[float, float, float]:
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def _axpy(
    s: float, a: tuple[float, float, float], b: tuple[float, float, float]
) -> tuple[float, float, float]:
    """s a + b."""
    return (s * a[0] + b[0], s * a[1] + b[1], s * a[2] + b[2])


def _frame(
    ex: tuple[float, float, float],
    ey: tuple[float, float, float],
    ez: tuple[float, float, float],
    c: tuple[float, float, float],
) -> tuple[float, float, float]:
    """R c with R = [ex ey ez] (a body frame's axes in the base frame)."""
    return (
        ex[0] * c[0] + ey[0] * c[1] + ez[0] * c[2],
        ex[1] * c[0] + ey[1] * c[1] + ez[1] * c[2],
        ex[2] * c[0] + ey[2] * c[1] + ez[2] * c[2],
    )


def _world_inertia(
    robot: np.ndarray,
    o: int,
    ex: tuple[float, float, float],
    ey: tuple[float, float, float],
    ez: tuple[float, float, float],
) -> tuple[float, float, float, float, float, float]:
    """I_w = R I R^T (xx, xy, xz, yy, yz, zz), I the body's inertia about its centre of mass
    (body frame, symmetric), R = [ex ey ez]."""
    i = o + 4
    i00, i01, i02 = robot[i], robot[i + 1], robot[i + 2]
    i11, i12, i22 = robot[i + 4], robot[i + 5], robot[i + 8]
    # rows p of R I: (sum_a R_pa I_a0, sum_a R_pa I_a1, sum_a R_pa I_a2), R_pa = axis_a[p]
    t0 = (
        ex[0] * i00 + ey[0] * i01 + ez[0] * i02,
        ex[0] * i01 + ey[0] * i11 + ez[0] * i12,
        ex[0] * i02 + ey[0] * i12 + ez[0] * i22,
    )
    t1 = (
        ex[1] * i00 + ey[1] * i01 + ez[1] * i02,
        ex[1] * i01 + ey[1] * i11 + ez[1] * i12,
        ex[1] * i02 + ey[1] * i12 + ez[1] * i22,
    )
    t2 = (
        ex[2] * i00 + ey[2] * i01 + ez[2] * i02,
        ex[2] * i01 + ey[2] * i11 + ez[2] * i12,
        ex[2] * i02 + ey[2] * i12 + ez[2] * i22,
    )
    r0, r1, r2 = (ex[0], ey[0], ez[0]), (ex[1], ey[1], ez[1]), (ex[2], ey[2], ez[2])
    return (_dot(t0, r0), _dot(t0, r1), _dot(t0, r2), _dot(t1, r1), _dot(t1, r2), _dot(t2, r2))


def _sym_times(
    iw: tuple[float, float, float, float, float, float], w: tuple[float, float, float]
) -> tuple[float, float, float]:
    """I_w w for I_w given as (xx, xy, xz, yy, yz, zz)."""
    return (
        iw[0] * w[0] + iw[1] * w[1] + iw[2] * w[2],
        iw[1] * w[0] + iw[3] * w[1] + iw[4] * w[2],
        iw[2] * w[0] + iw[4] * w[1] + iw[5] * w[2],
    )


# ---------------------------------------------------------------------------- kinematics
def _kinematics(
    robot: np.ndarray, q: np.ndarray, dq: np.ndarray
) -> tuple[
    int,
    tuple[float, float, float],
    tuple[float, float, float, float, float, float, float, float, float],
    tuple[float, float, float],
    tuple[float, float, float, float, float, float],
]:
    """(status, X [m], J row-major (dX/dt = J dq), dJ/dt dq [m/s^2], (sin q_1..3,
    cos q_1..3)): the three spheres' intersection below the base, the arithmetic of
    :func:`delta_pin.robot.kinematics_one.terms_one` (its thresholds too) but for squares,
    written x * x: CPython's x ** 2 calls pow(), numba's multiplies, and they differ in the
    last bit now and then."""
    big_l, ll, rb, rp = robot[L_AT], robot[LL_AT], robot[RB_AT], robot[RP_AT]
    b0, b1, b2 = CHAINS_AT, CHAINS_AT + CHAIN_SIZE, CHAINS_AT + 2 * CHAIN_SIZE
    ux0, ux1, ux2 = robot[b0], robot[b1], robot[b2]
    uy0, uy1, uy2 = robot[b0 + 1], robot[b1 + 1], robot[b2 + 1]
    nan = math.nan
    bad3 = (nan, nan, nan)
    bad9 = (nan, nan, nan, nan, nan, nan, nan, nan, nan)
    q1, q2, q3 = q[0], q[1], q[2]
    s0, s1, s2 = math.sin(q1), math.sin(q2), math.sin(q3)
    c0, c1, c2 = math.cos(q1), math.cos(q2), math.cos(q3)
    sc = (s0, s1, s2, c0, c1, c2)
    r0, r1, r2 = rb + big_l * c0, rb + big_l * c1, rb + big_l * c2
    ax0, ax1, ax2 = r0 * ux0, r1 * ux1, r2 * ux2
    ay0, ay1, ay2 = r0 * uy0, r1 * uy1, r2 * uy2
    az0, az1, az2 = -big_l * s0, -big_l * s1, -big_l * s2
    cx0, cx1, cx2 = ax0 - rp * ux0, ax1 - rp * ux1, ax2 - rp * ux2
    cy0, cy1, cy2 = ay0 - rp * uy0, ay1 - rp * uy1, ay2 - rp * uy2
    d12x, d12y, d12z = cx1 - cx0, cy1 - cy0, az1 - az0
    d = math.sqrt(d12x * d12x + d12y * d12y + d12z * d12z)
    if not d >= 1e-12 * ll:
        return NO_ASSEMBLY, bad3, bad9, bad3, sc
    exx, exy, exz = d12x / d, d12y / d, d12z / d
    d13x, d13y, d13z = cx2 - cx0, cy2 - cy0, az2 - az0
    i = exx * d13x + exy * d13y + exz * d13z
    eyx, eyy, eyz = d13x - i * exx, d13y - i * exy, d13z - i * exz
    j = math.sqrt(eyx * eyx + eyy * eyy + eyz * eyz)
    if not j >= 1e-12 * ll:
        return NO_ASSEMBLY, bad3, bad9, bad3, sc
    eyx, eyy, eyz = eyx / j, eyy / j, eyz / j
    ezx = exy * eyz - exz * eyy
    ezy = exz * eyx - exx * eyz
    ezz = exx * eyy - exy * eyx
    xs = 0.5 * d
    ys = (i * i + j * j - 2.0 * i * xs) / (2.0 * j)
    h2 = ll * ll - xs * xs - ys * ys
    if not h2 >= 0.0:
        return NO_ASSEMBLY, bad3, bad9, bad3, sc
    h = math.sqrt(h2) * (-1.0 if ezz >= 0.0 else 1.0)
    x0 = cx0 + xs * exx + ys * eyx + h * ezx
    x1 = cy0 + xs * exy + ys * eyy + h * ezy
    x2 = az0 + xs * exz + ys * eyz + h * ezz
    n00, n01, n02 = x0 + rp * ux0 - ax0, x1 + rp * uy0 - ay0, x2 - az0
    n10, n11, n12 = x0 + rp * ux1 - ax1, x1 + rp * uy1 - ay1, x2 - az1
    n20, n21, n22 = x0 + rp * ux2 - ax2, x1 + rp * uy2 - ay2, x2 - az2
    da00, da01, da02 = -big_l * s0 * ux0, -big_l * s0 * uy0, -big_l * c0
    da10, da11, da12 = -big_l * s1 * ux1, -big_l * s1 * uy1, -big_l * c1
    da20, da21, da22 = -big_l * s2 * ux2, -big_l * s2 * uy2, -big_l * c2
    jq0 = n00 * da00 + n01 * da01 + n02 * da02
    jq1 = n10 * da10 + n11 * da11 + n12 * da12
    jq2 = n20 * da20 + n21 * da21 + n22 * da22
    smallest = min(abs(jq0), abs(jq1), abs(jq2))
    if not smallest >= SINGULAR_TOL * ll * big_l:
        return SERIAL, (x0, x1, x2), bad9, bad3, sc
    a11, a12, a13, a21, a22, a23, a31, a32, a33 = n00, n01, n02, n10, n11, n12, n20, n21, n22
    k11, k12, k13 = a22 * a33 - a23 * a32, a23 * a31 - a21 * a33, a21 * a32 - a22 * a31
    det = a11 * k11 + a12 * k12 + a13 * k13
    if not abs(det) >= SINGULAR_TOL * (ll * ll * ll):
        return PARALLEL, (x0, x1, x2), bad9, bad3, sc
    rd = 1.0 / det
    i11, i12, i13 = k11 * rd, (a13 * a32 - a12 * a33) * rd, (a12 * a23 - a13 * a22) * rd
    i21, i22, i23 = k12 * rd, (a11 * a33 - a13 * a31) * rd, (a13 * a21 - a11 * a23) * rd
    i31, i32, i33 = k13 * rd, (a12 * a31 - a11 * a32) * rd, (a11 * a22 - a12 * a21) * rd
    j11, j12, j13 = i11 * jq0, i12 * jq1, i13 * jq2
    j21, j22, j23 = i21 * jq0, i22 * jq1, i23 * jq2
    j31, j32, j33 = i31 * jq0, i32 * jq1, i33 * jq2
    dq1, dq2, dq3 = dq[0], dq[1], dq[2]
    xd0 = j11 * dq1 + j12 * dq2 + j13 * dq3
    xd1 = j21 * dq1 + j22 * dq2 + j23 * dq3
    xd2 = j31 * dq1 + j32 * dq2 + j33 * dq3
    dd00, dd01, dd02 = -big_l * c0 * ux0, -big_l * c0 * uy0, big_l * s0
    dd10, dd11, dd12 = -big_l * c1 * ux1, -big_l * c1 * uy1, big_l * s1
    dd20, dd21, dd22 = -big_l * c2 * ux2, -big_l * c2 * uy2, big_l * s2
    e0, e1, e2 = xd0 - da00 * dq1, xd1 - da01 * dq1, xd2 - da02 * dq1
    djq = e0 * da00 + e1 * da01 + e2 * da02
    djq += (n00 * dd00 + n01 * dd01 + n02 * dd02) * dq1
    g0 = djq * dq1 - (e0 * xd0 + e1 * xd1 + e2 * xd2)
    e0, e1, e2 = xd0 - da10 * dq2, xd1 - da11 * dq2, xd2 - da12 * dq2
    djq = e0 * da10 + e1 * da11 + e2 * da12
    djq += (n10 * dd10 + n11 * dd11 + n12 * dd12) * dq2
    g1 = djq * dq2 - (e0 * xd0 + e1 * xd1 + e2 * xd2)
    e0, e1, e2 = xd0 - da20 * dq3, xd1 - da21 * dq3, xd2 - da22 * dq3
    djq = e0 * da20 + e1 * da21 + e2 * da22
    djq += (n20 * dd20 + n21 * dd21 + n22 * dd22) * dq3
    g2 = djq * dq3 - (e0 * xd0 + e1 * xd1 + e2 * xd2)
    djdq = (
        i11 * g0 + i12 * g1 + i13 * g2,
        i21 * g0 + i22 * g1 + i23 * g2,
        i31 * g0 + i32 * g1 + i33 * g2,
    )
    return OK, (x0, x1, x2), (j11, j12, j13, j21, j22, j23, j31, j32, j33), djdq, sc


# ------------------------------------------------------------------------------ bodies
def _column(
    jac: tuple[float, float, float, float, float, float, float, float, float],
    j: int,
    k: int,
    da: tuple[float, float, float],
    inv: float,
) -> tuple[float, float, float]:
    """d(d)/d(q_j) = (J e_j - [j == k] dA_k/dq_k) / l, d the rods' direction of chain k."""
    col = (jac[j], jac[3 + j], jac[6 + j])
    if j == k:
        col = _axpy(-1.0, da, col)
    return (col[0] * inv, col[1] * inv, col[2] * inv)


def _body(
    robot: np.ndarray,
    o: int,
    k: int,
    axes: tuple[tuple[float, float, float], tuple[float, float, float], tuple[float, float, float]],
    eo: tuple[float, float, float],
    ao: tuple[float, float, float],
    w0: tuple[float, float, float],
    w1: tuple[float, float, float],
    w2: tuple[float, float, float],
    om: tuple[float, float, float],
    al: tuple[float, float, float],
    m_out: np.ndarray,
    b_out: np.ndarray,
    g_out: np.ndarray,
) -> None:
    """Add one body's terms. ``o``: its block in ``robot``; ``axes``: its frame's axes (base
    frame); its frame origin moves with dq_k only, velocity ``eo`` per unit dq_k and
    acceleration ``ao`` at ddq = 0; w_j: angular velocity per unit dq_j; ``om``, ``al``:
    angular velocity and acceleration at ddq = 0."""
    if _empty(robot, o):
        return
    mass = robot[o]
    ex, ey, ez = axes
    r = _frame(ex, ey, ez, (robot[o + 1], robot[o + 2], robot[o + 3]))
    v0 = _cross(w0, r)
    v1 = _cross(w1, r)
    v2 = _cross(w2, r)
    if k == 0:
        v0 = _axpy(1.0, eo, v0)
    elif k == 1:
        v1 = _axpy(1.0, eo, v1)
    else:
        v2 = _axpy(1.0, eo, v2)
    ac = _axpy(1.0, ao, _axpy(1.0, _cross(al, r), _cross(om, _cross(om, r))))
    inertia = _world_inertia(robot, o, ex, ey, ez)
    iw0 = _sym_times(inertia, w0)
    iw1 = _sym_times(inertia, w1)
    iw2 = _sym_times(inertia, w2)
    iom = _sym_times(inertia, om)
    ial = _sym_times(inertia, al)
    moment = _axpy(1.0, ial, _cross(om, iom))
    grav = (robot[GRAVITY_AT], robot[GRAVITY_AT + 1], robot[GRAVITY_AT + 2])
    # unrolled (a tuple indexed by a loop variable costs more than the arithmetic)
    _row(m_out, b_out, g_out, 0, mass, v0, w0, v0, v1, v2, iw0, iw1, iw2, ac, moment, grav)
    _row(m_out, b_out, g_out, 1, mass, v1, w1, v0, v1, v2, iw0, iw1, iw2, ac, moment, grav)
    _row(m_out, b_out, g_out, 2, mass, v2, w2, v0, v1, v2, iw0, iw1, iw2, ac, moment, grav)


def _empty(robot: np.ndarray, o: int) -> bool:
    """The body at ``o`` has no mass and no inertia."""
    empty = robot[o] == 0.0
    for t in range(9):
        empty = empty and robot[o + 4 + t] == 0.0
    return empty


def _axial(robot: np.ndarray, o: int) -> bool:
    """The body at ``o`` (a rod pair, its frame's z axis along the rods) has mass, its centre
    of mass on its z axis and an inertia diag(I_t, I_t, I_a) in its frame: the URDF's solid
    cylinders, whose terms :func:`_axial_body` sums without the frame."""
    return (
        robot[o] != 0.0
        and robot[o + 1] == 0.0
        and robot[o + 2] == 0.0
        and robot[o + 5] == 0.0
        and robot[o + 6] == 0.0
        and robot[o + 7] == 0.0
        and robot[o + 9] == 0.0
        and robot[o + 10] == 0.0
        and robot[o + 11] == 0.0
        and robot[o + 4] == robot[o + 8]
    )


def _axial_body(
    robot: np.ndarray,
    o: int,
    k: int,
    d: tuple[float, float, float],
    col0: tuple[float, float, float],
    col1: tuple[float, float, float],
    col2: tuple[float, float, float],
    dw: tuple[float, float, float],
    ddd: tuple[float, float, float],
    da: tuple[float, float, float],
    ao: tuple[float, float, float],
    w0: tuple[float, float, float],
    w1: tuple[float, float, float],
    w2: tuple[float, float, float],
    al: tuple[float, float, float],
    spin: float,
    dd: tuple[float, float, float],
    m_out: np.ndarray,
    b_out: np.ndarray,
    g_out: np.ndarray,
) -> None:
    """:func:`_body` for a rod pair that :func:`_axial` accepts (d: the rods' unit direction,
    the frame's -z; col_j = d d / d q_j; dw_j = d . w_j; ddd = d'' and ``ao`` the elbow's
    acceleration at ddq = 0; ``spin`` = d . omega; dd = d'). Its centre of mass is at
    s d from the elbow (s = -c_z), so it moves with dA_k/dq_k + s col_j and accelerates with
    ao + s d''; I_w = I_t 1 + (I_a - I_t) d d^T, and omega x I_w omega = (I_a - I_t) spin d'
    (omega x d = d', as d . d' = 0)."""
    mass, s = robot[o], -robot[o + 3]
    it, ia = robot[o + 4], robot[o + 12]
    da_ = ia - it
    v0 = (s * col0[0], s * col0[1], s * col0[2])
    v1 = (s * col1[0], s * col1[1], s * col1[2])
    v2 = (s * col2[0], s * col2[1], s * col2[2])
    if k == 0:
        v0 = _axpy(1.0, da, v0)
    elif k == 1:
        v1 = _axpy(1.0, da, v1)
    else:
        v2 = _axpy(1.0, da, v2)
    ac = _axpy(s, ddd, ao)
    # I_w alpha + omega x I_w omega
    moment = _axpy(it, al, _axpy(da_ * _dot(d, al), d, (da_ * spin * dd[0], da_ * spin * dd[1],
                                                       da_ * spin * dd[2])))  # fmt: skip
    grav = (robot[GRAVITY_AT], robot[GRAVITY_AT + 1], robot[GRAVITY_AT + 2])
    iw0 = _axpy(da_ * dw[0], d, (it * w0[0], it * w0[1], it * w0[2]))
    iw1 = _axpy(da_ * dw[1], d, (it * w1[0], it * w1[1], it * w1[2]))
    iw2 = _axpy(da_ * dw[2], d, (it * w2[0], it * w2[1], it * w2[2]))
    _row(m_out, b_out, g_out, 0, mass, v0, w0, v0, v1, v2, iw0, iw1, iw2, ac, moment, grav)
    _row(m_out, b_out, g_out, 1, mass, v1, w1, v0, v1, v2, iw0, iw1, iw2, ac, moment, grav)
    _row(m_out, b_out, g_out, 2, mass, v2, w2, v0, v1, v2, iw0, iw1, iw2, ac, moment, grav)


def _row(
    m_out: np.ndarray,
    b_out: np.ndarray,
    g_out: np.ndarray,
    a: int,
    mass: float,
    va: tuple[float, float, float],
    wa: tuple[float, float, float],
    v0: tuple[float, float, float],
    v1: tuple[float, float, float],
    v2: tuple[float, float, float],
    iw0: tuple[float, float, float],
    iw1: tuple[float, float, float],
    iw2: tuple[float, float, float],
    ac: tuple[float, float, float],
    moment: tuple[float, float, float],
    grav: tuple[float, float, float],
) -> None:
    """Row a of one body's terms: M_ac += m jv_a . jv_c + w_a . I_w w_c for c >= a (the upper
    triangle: :func:`dynamics` mirrors it), c_a, G_a."""
    if a == 0:
        m_out[0, 0] += mass * _dot(va, v0) + _dot(wa, iw0)
    if a <= 1:
        m_out[a, 1] += mass * _dot(va, v1) + _dot(wa, iw1)
    m_out[a, 2] += mass * _dot(va, v2) + _dot(wa, iw2)
    b_out[a] += mass * _dot(va, ac) + _dot(wa, moment)
    g_out[a] -= mass * _dot(va, grav)


def _rod(
    robot: np.ndarray,
    k: int,
    s: float,
    c: float,
    x: tuple[float, float, float],
    jac: tuple[float, float, float, float, float, float, float, float, float],
) -> tuple[Any, ...]:
    """Chain k's rod geometry (s, c: sin q_k, cos q_k; X [m]; J): u, v (its radial and
    tangent axes), dA_k/dq_k, the rods' direction d = (P_k - A_k) / l, its columns
    d d / d q_j, d.u, d.v, d.z, 1 / cos^2 theta_2, d psi / d d and d psi / d q_j (psi =
    atan2(-d.u, -d.z), the rod's angle about v: elbow joint 1 + q_k + the hang angle;
    sin theta_2 = d.v, elbow joint 2)."""
    base = CHAINS_AT + k * CHAIN_SIZE
    big_l, ll, rb, rp = robot[L_AT], robot[LL_AT], robot[RB_AT], robot[RP_AT]
    ux, uy = robot[base], robot[base + 1]
    u = (ux, uy, 0.0)
    v = (-uy, ux, 0.0)
    rad = rb + big_l * c
    elbow = (rad * ux, rad * uy, -big_l * s)  # A_k
    da = (-big_l * s * ux, -big_l * s * uy, -big_l * c)  # dA_k / dq_k
    inv = 1.0 / ll
    d = (
        (x[0] + rp * ux - elbow[0]) * inv,
        (x[1] + rp * uy - elbow[1]) * inv,
        (x[2] - elbow[2]) * inv,
    )
    col0 = _column(jac, 0, k, da, inv)  # d d / d q_j
    col1 = _column(jac, 1, k, da, inv)
    col2 = _column(jac, 2, k, da, inv)
    du, dv, dz = _dot(d, u), _dot(d, v), d[2]
    c2sq = du * du + dz * dz
    rc = 1.0 / c2sq
    avec = (dz * ux * rc, dz * uy * rc, -du * rc)
    psi_j = (_dot(avec, col0), _dot(avec, col1), _dot(avec, col2))
    return u, v, da, d, col0, col1, col2, du, dv, dz, rc, avec, psi_j


def _chain(
    robot: np.ndarray,
    k: int,
    s: float,
    c: float,
    dq: np.ndarray,
    x: tuple[float, float, float],
    jac: tuple[float, float, float, float, float, float, float, float, float],
    djdq: tuple[float, float, float],
    m_out: np.ndarray,
    b_out: np.ndarray,
    g_out: np.ndarray,
) -> None:
    """Add chain k's arm, cross link and rod pair (s, c: sin q_k, cos q_k)."""
    base = CHAINS_AT + k * CHAIN_SIZE
    big_l = robot[L_AT]
    ux, uy = robot[base], robot[base + 1]
    dqk = dq[k]
    u, v, da, d, col0, col1, col2, du, dv, dz, rc, avec, psi_j = _rod(robot, k, s, c, x, jac)
    dda = (-big_l * c * ux, -big_l * c * uy, big_l * s)  # d2A_k / dq_k^2
    # the arm: frame R_z(phi) R_y(q_k), turning about its own y axis v: its inertia about
    # the motor axis I_yy + m (c_x^2 + c_z^2) and the armature; no bias (a fixed axis); the
    # gravity of its centre of mass r = R c, moving with v x r
    o = base + ARM_AT
    mass, cx, cy, cz = robot[o], robot[o + 1], robot[o + 2], robot[o + 3]
    m_out[k, k] += robot[o + 8] + mass * (cx * cx + cz * cz) + robot[ARMATURE_AT + k]
    r = _frame((c * ux, c * uy, -s), v, (s * ux, s * uy, c), (cx, cy, cz))
    grav = (robot[GRAVITY_AT], robot[GRAVITY_AT + 1], robot[GRAVITY_AT + 2])
    g_out[k] -= mass * _dot(_cross(v, r), grav)
    # the rods' direction's rates
    inv = 1.0 / robot[LL_AT]
    xd = (
        jac[0] * dq[0] + jac[1] * dq[1] + jac[2] * dq[2],
        jac[3] * dq[0] + jac[4] * dq[1] + jac[5] * dq[2],
        jac[6] * dq[0] + jac[7] * dq[1] + jac[8] * dq[2],
    )
    dd = _axpy(-dqk, da, xd)
    dd = (dd[0] * inv, dd[1] * inv, dd[2] * inv)  # d'
    ddd = _axpy(-dqk * dqk, dda, djdq)
    ddd = (ddd[0] * inv, ddd[1] * inv, ddd[2] * inv)  # d'' at ddq = 0
    psi_d = _dot(avec, dd)
    du_d, dv_d, dz_d = _dot(dd, u), _dot(dd, v), dd[2]
    du_dd, dz_dd = _dot(ddd, u), ddd[2]
    psi_dd = ((dz * du_dd - du * dz_dd) - 2.0 * psi_d * (du * du_d + dz * dz_d)) * rc
    # the rod pair: omega = d x d' + (d.v) psi' d (its spin about d is the Hooke joint's)
    w0 = _axpy(dv * psi_j[0], d, _cross(d, col0))
    w1 = _axpy(dv * psi_j[1], d, _cross(d, col1))
    w2 = _axpy(dv * psi_j[2], d, _cross(d, col2))
    om = _axpy(dv * psi_d, d, _cross(d, dd))
    al = _axpy(dv * psi_d, dd, _axpy(dv_d * psi_d + dv * psi_dd, d, _cross(d, ddd)))
    ao = (dqk * dqk * dda[0], dqk * dqk * dda[1], dqk * dqk * dda[2])
    rods = base + ROD_AT
    axial = _axial(robot, rods)
    if axial:  # the rods' inertia symmetric about their own axis: no frame needed
        dw = (dv * psi_j[0], dv * psi_j[1], dv * psi_j[2])
        _axial_body(
            robot, rods, k, d, col0, col1, col2, dw, ddd, da, ao, w0, w1, w2, al,
            dv * psi_d, dd, m_out, b_out, g_out,
        )  # fmt: skip
    if axial and _empty(robot, base + CROSS_AT):
        return
    rcos = math.sqrt(rc)
    sp, cp = -du * rcos, -dz * rcos
    ex = (cp * ux, cp * uy, -sp)
    if not axial:
        ez = (-d[0], -d[1], -d[2])
        ey = _cross(ez, ex)
        _body(
            robot, rods, k, (ex, ey, ez), da, ao, w0, w1, w2, om, al,
            m_out, b_out, g_out,
        )  # fmt: skip
    # the cross link: frame R_z(phi) R_y(psi), omega = psi' v
    w0 = (psi_j[0] * v[0], psi_j[0] * v[1], psi_j[0] * v[2])
    w1 = (psi_j[1] * v[0], psi_j[1] * v[1], psi_j[1] * v[2])
    w2 = (psi_j[2] * v[0], psi_j[2] * v[1], psi_j[2] * v[2])
    om = (psi_d * v[0], psi_d * v[1], psi_d * v[2])
    al = (psi_dd * v[0], psi_dd * v[1], psi_dd * v[2])
    ezc = (sp * ux, sp * uy, cp)
    _body(
        robot, base + CROSS_AT, k, (ex, v, ezc), da, ao, w0, w1, w2, om, al,
        m_out, b_out, g_out,
    )  # fmt: skip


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
    # the platform: its stages translate with X (x), (X, Y) or X, on J and dJ/dt dq
    for r in range(3):
        mr = robot[PLATFORM_AT + r]
        gr = robot[GRAVITY_AT + r]
        for a in range(3):
            jra = mr * jac[3 * r + a]
            for c in range(a, 3):
                m_out[a, c] += jra * jac[3 * r + c]
            b_out[a] += jra * djdq[r]
            g_out[a] -= jra * gr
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
    ``x_out``; the status (NaN on failure, or where det M <= 0)."""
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
    r0 = tau[0] - b[0] - g[0]
    r1 = tau[1] - b[1] - g[1]
    r2 = tau[2] - b[2] - g[2]
    # M symmetric positive definite, 3 x 3: its adjugate over its determinant (one division
    # and no square root on the critical path, where a Cholesky solve chains three of each)
    m00, m01, m02, m11, m12, m22 = m[0, 0], m[0, 1], m[0, 2], m[1, 1], m[1, 2], m[2, 2]
    a00 = m11 * m22 - m12 * m12
    a01 = m02 * m12 - m01 * m22
    a02 = m01 * m12 - m02 * m11
    a11 = m00 * m22 - m02 * m02
    a12 = m01 * m02 - m00 * m12
    a22 = m00 * m11 - m01 * m01
    det = m00 * a00 + m01 * a01 + m02 * a02
    if not det > 0.0:  # not positive definite (a model no physical robot has)
        ddq_out[0], ddq_out[1], ddq_out[2] = math.nan, math.nan, math.nan
        return status
    rd = 1.0 / det
    z0 = (a00 * r0 + a01 * r1 + a02 * r2) * rd
    z1 = (a01 * r0 + a11 * r1 + a12 * r2) * rd
    z2 = (a02 * r0 + a12 * r1 + a22 * r2) * rd
    ddq_out[0], ddq_out[1], ddq_out[2] = z0, z1, z2
    return status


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
    if not (
        _rows(robots, n)
        and _states(q, n)
        and _states(dq, n)
        and _states(tau, n)
        and _states(ddq_out, n)
        and _states(x_out, n)
        and status_out.shape[0] == n
    ):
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
