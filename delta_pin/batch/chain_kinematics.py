"""The closed form's 3-vector helpers on float tuples and its kinematics: the platform centre
X, the Jacobian J (dX/dt = J dq) and dJ/dt dq of one robot array (:mod:`.layout`) at the motor
angles, with the singularity checks (plain-Python twins; :mod:`.kernels` compiles them with
the dynamics of :mod:`.closed_form`)."""

from __future__ import annotations

import math

import numpy as np

from .layout import (
    CHAIN_SIZE,
    CHAINS_AT,
    L_AT,
    LL_AT,
    NO_ASSEMBLY,
    OK,
    PARALLEL,
    RB_AT,
    RP_AT,
    SERIAL,
    SINGULAR_TOL,
)

#: The functions :mod:`.kernels` compiles, in order (each may call the ones before).
HELPERS = ("_vector", "_dot", "_cross", "_axpy", "_frame", "_world_inertia", "_sym_times",
           "_kinematics_at", "_kinematics")  # fmt: skip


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
    cos q_1..3)) at motor angles q [rad] and velocities dq [rad/s] (3,) of one robot array:
    :func:`_kinematics_at` on its sines and cosines."""
    q1, q2, q3 = q[0], q[1], q[2]
    s0, s1, s2 = math.sin(q1), math.sin(q2), math.sin(q3)
    c0, c1, c2 = math.cos(q1), math.cos(q2), math.cos(q3)
    return _kinematics_at(robot, 1, 0, (s0, s1, s2, c0, c1, c2), dq[0], dq[1], dq[2])


def _kinematics_at(
    rs: np.ndarray,
    st: int,
    ln: int,
    sc: tuple[float, float, float, float, float, float],
    dq1: float,
    dq2: float,
    dq3: float,
) -> tuple[
    int,
    tuple[float, float, float],
    tuple[float, float, float, float, float, float, float, float, float],
    tuple[float, float, float],
    tuple[float, float, float, float, float, float],
]:
    """:func:`_kinematics` of the robot whose entry i is ``rs[i * st + ln]`` (one robot
    array: st = 1, ln = 0; lane ln of a block of st robots, :mod:`.lanes`), given
    sc = (sin q_1..3, cos q_1..3) and dq [rad/s]: the three spheres' intersection below the
    base, the arithmetic of :func:`delta_pin.robot.kinematics_one.terms_one` (its
    thresholds too) but for squares, written x * x: CPython's x ** 2 calls pow(), numba's
    multiplies, and they differ in the last bit now and then."""
    big_l, ll = rs[L_AT * st + ln], rs[LL_AT * st + ln]
    rb, rp = rs[RB_AT * st + ln], rs[RP_AT * st + ln]
    b0, b1, b2 = CHAINS_AT, CHAINS_AT + CHAIN_SIZE, CHAINS_AT + 2 * CHAIN_SIZE
    ux0, ux1, ux2 = rs[b0 * st + ln], rs[b1 * st + ln], rs[b2 * st + ln]
    uy0, uy1, uy2 = rs[(b0 + 1) * st + ln], rs[(b1 + 1) * st + ln], rs[(b2 + 1) * st + ln]
    nan = math.nan
    bad3 = (nan, nan, nan)
    bad9 = (nan, nan, nan, nan, nan, nan, nan, nan, nan)
    s0, s1, s2, c0, c1, c2 = sc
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
