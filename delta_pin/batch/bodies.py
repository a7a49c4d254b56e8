"""The closed form's bodies: each chain's arm, rod pair and cross link added to M, the bias
and gravity (Kane's form, :mod:`.closed_form`'s docstring; docs/batch.md has the derivation),
on the kinematics of :mod:`.chain_kinematics` (plain-Python twins; :mod:`.kernels` compiles
them)."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from .chain_kinematics import _axpy, _cross, _dot, _frame, _sym_times, _world_inertia
from .layout import (
    ARM_AT,
    ARMATURE_AT,
    CHAIN_SIZE,
    CHAINS_AT,
    CROSS_AT,
    GRAVITY_AT,
    L_AT,
    LL_AT,
    RB_AT,
    ROD_AT,
    RP_AT,
)

#: The functions :mod:`.kernels` compiles, in order (each may call the ones before).
HELPERS = ("_column", "_rod_at", "_rod", "_arm_at", "_rates_at", "_row", "_row_terms", "_empty",
           "_axial", "_body", "_axial_terms", "_add", "_chain")  # fmt: skip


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
    empty: bool = robot[o] == 0.0
    for t in range(9):
        empty = empty and robot[o + 4 + t] == 0.0
    return empty


def _axial(robot: np.ndarray, o: int) -> bool:
    """The body at ``o`` (a rod pair, its frame's z axis along the rods) has mass, its centre
    of mass on its z axis and an inertia diag(I_t, I_t, I_a) in its frame: the URDF's solid
    cylinders, whose terms :func:`_axial_terms` sums without the frame."""
    axial: bool = (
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
    return axial


def _axial_terms(
    rs: np.ndarray,
    st: int,
    ln: int,
    o: int,
    k: int,
    geo: tuple[Any, ...],
    rates: tuple[Any, ...],
) -> tuple[float, float, float, float, float, float, float, float, float, float, float, float]:
    """The terms of a rod pair that :func:`_axial` accepts (its block at ``o`` of the robot
    whose entry i is ``rs[i * st + ln]``; ``geo``: :func:`_rod_at`'s, ``rates``:
    :func:`_rates_at`'s): (M_00, M_01, M_02, M_11, M_12, M_22, c_0..2, the gravity terms
    0..2 to subtract from G). d: the rods' unit direction, the frame's -z; its centre of
    mass is at s d from the elbow (s = -c_z), so it moves with dA_k/dq_k + s d d / d q_j and
    accelerates with ao + s d''; I_w = I_t 1 + (I_a - I_t) d d^T, and
    omega x I_w omega = (I_a - I_t) spin d' (omega x d = d', as d . d' = 0; spin = d . omega
    = (d.v) psi')."""
    _, _, da, d, col0, col1, col2, _, dv, _, _, _, psi_j = geo
    dd, ddd, psi_d, _, w0, w1, w2, _, al, ao = rates
    dw = (dv * psi_j[0], dv * psi_j[1], dv * psi_j[2])
    spin = dv * psi_d
    mass, s = rs[o * st + ln], -rs[(o + 3) * st + ln]
    it, ia = rs[(o + 4) * st + ln], rs[(o + 12) * st + ln]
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
    grav = (rs[GRAVITY_AT * st + ln], rs[(GRAVITY_AT + 1) * st + ln],
            rs[(GRAVITY_AT + 2) * st + ln])  # fmt: skip
    iw0 = _axpy(da_ * dw[0], d, (it * w0[0], it * w0[1], it * w0[2]))
    iw1 = _axpy(da_ * dw[1], d, (it * w1[0], it * w1[1], it * w1[2]))
    iw2 = _axpy(da_ * dw[2], d, (it * w2[0], it * w2[1], it * w2[2]))
    m00, m01, m02, b0, g0 = _row_terms(mass, v0, w0, v0, v1, v2, iw0, iw1, iw2, ac, moment, grav)
    _, m11, m12, b1, g1 = _row_terms(mass, v1, w1, v0, v1, v2, iw0, iw1, iw2, ac, moment, grav)
    _, _, m22, b2, g2 = _row_terms(mass, v2, w2, v0, v1, v2, iw0, iw1, iw2, ac, moment, grav)
    return m00, m01, m02, m11, m12, m22, b0, b1, b2, g0, g1, g2


def _row_terms(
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
) -> tuple[float, float, float, float, float]:
    """Row a of one body's terms: (M_a0, M_a1, M_a2, c_a, the gravity term to subtract from
    G_a), M_ac = m jv_a . jv_c + w_a . I_w w_c, c_a = m jv_a . a_c + w_a . (moment),
    m jv_a . g."""
    return (
        mass * _dot(va, v0) + _dot(wa, iw0),
        mass * _dot(va, v1) + _dot(wa, iw1),
        mass * _dot(va, v2) + _dot(wa, iw2),
        mass * _dot(va, ac) + _dot(wa, moment),
        mass * _dot(va, grav),
    )


def _add(
    m_out: np.ndarray,
    b_out: np.ndarray,
    g_out: np.ndarray,
    t: tuple[float, float, float, float, float, float, float, float, float, float, float, float],
) -> None:
    """Add :func:`_axial_terms`' t to M's upper triangle, c and G."""
    m_out[0, 0] += t[0]
    m_out[0, 1] += t[1]
    m_out[0, 2] += t[2]
    m_out[1, 1] += t[3]
    m_out[1, 2] += t[4]
    m_out[2, 2] += t[5]
    b_out[0] += t[6]
    b_out[1] += t[7]
    b_out[2] += t[8]
    g_out[0] -= t[9]
    g_out[1] -= t[10]
    g_out[2] -= t[11]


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
    """:func:`_rod_at` of one robot array."""
    return _rod_at(robot, 1, 0, k, s, c, x, jac)


def _rod_at(
    rs: np.ndarray,
    st: int,
    ln: int,
    k: int,
    s: float,
    c: float,
    x: tuple[float, float, float],
    jac: tuple[float, float, float, float, float, float, float, float, float],
) -> tuple[Any, ...]:
    """Chain k's rod geometry of the robot whose entry i is ``rs[i * st + ln]`` (s, c:
    sin q_k, cos q_k; X [m]; J): u, v (its radial and tangent axes), dA_k/dq_k, the rods'
    direction d = (P_k - A_k) / l, its columns d d / d q_j, d.u, d.v, d.z,
    1 / cos^2 theta_2, d psi / d d and d psi / d q_j (psi = atan2(-d.u, -d.z), the rod's
    angle about v: elbow joint 1 + q_k + the hang angle; sin theta_2 = d.v, elbow joint 2)."""
    base = CHAINS_AT + k * CHAIN_SIZE
    big_l, ll = rs[L_AT * st + ln], rs[LL_AT * st + ln]
    rb, rp = rs[RB_AT * st + ln], rs[RP_AT * st + ln]
    ux, uy = rs[base * st + ln], rs[(base + 1) * st + ln]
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
    # d d / d q_j; the indices as int64 variables: numba compiles a callee once for each
    # literal argument (12 copies of _column, one a column and chain index, before)
    kk = np.int64(k)
    col0 = _column(jac, np.int64(0), kk, da, inv)
    col1 = _column(jac, np.int64(1), kk, da, inv)
    col2 = _column(jac, np.int64(2), kk, da, inv)
    du, dv, dz = _dot(d, u), _dot(d, v), d[2]
    c2sq = du * du + dz * dz
    rc = 1.0 / c2sq
    avec = (dz * ux * rc, dz * uy * rc, -du * rc)
    psi_j = (_dot(avec, col0), _dot(avec, col1), _dot(avec, col2))
    return u, v, da, d, col0, col1, col2, du, dv, dz, rc, avec, psi_j


def _arm_at(rs: np.ndarray, st: int, ln: int, k: int, s: float, c: float) -> tuple[float, float]:
    """Arm k of the robot whose entry i is ``rs[i * st + ln]`` (s, c: sin q_k, cos q_k):
    (its M_kk, the gravity term to subtract from G_k). Its frame R_z(phi) R_y(q_k) turns
    about its own y axis v: its inertia about the motor axis I_yy + m (c_x^2 + c_z^2) and
    the armature; no bias (a fixed axis); the gravity of its centre of mass r = R c, moving
    with v x r."""
    base = CHAINS_AT + k * CHAIN_SIZE
    ux, uy = rs[base * st + ln], rs[(base + 1) * st + ln]
    v = (-uy, ux, 0.0)
    o = base + ARM_AT
    mass, cx = rs[o * st + ln], rs[(o + 1) * st + ln]
    cy, cz = rs[(o + 2) * st + ln], rs[(o + 3) * st + ln]
    m_kk = rs[(o + 8) * st + ln] + mass * (cx * cx + cz * cz) + rs[(ARMATURE_AT + k) * st + ln]
    r = _frame((c * ux, c * uy, -s), v, (s * ux, s * uy, c), (cx, cy, cz))
    grav = (rs[GRAVITY_AT * st + ln], rs[(GRAVITY_AT + 1) * st + ln],
            rs[(GRAVITY_AT + 2) * st + ln])  # fmt: skip
    return m_kk, mass * _dot(_cross(v, r), grav)


def _rates_at(
    rs: np.ndarray,
    st: int,
    ln: int,
    k: int,
    s: float,
    c: float,
    dq: tuple[float, float, float],
    jac: tuple[float, float, float, float, float, float, float, float, float],
    djdq: tuple[float, float, float],
    geo: tuple[Any, ...],
) -> tuple[Any, ...]:
    """Chain k's rod rates at dq [rad/s] (``geo``: :func:`_rod_at`'s): d', d'' (at
    ddq = 0), psi', psi'', the rod pair's angular velocity per unit dq_j w_0..2 (omega =
    d x d' + (d.v) psi' d: its spin about d is the Hooke joint's), omega and alpha at
    ddq = 0, and the elbow's acceleration at ddq = 0."""
    base = CHAINS_AT + k * CHAIN_SIZE
    big_l = rs[L_AT * st + ln]
    ux, uy = rs[base * st + ln], rs[(base + 1) * st + ln]
    u, v, da, d, col0, col1, col2, du, dv, dz, rc, avec, psi_j = geo
    dqk = dq[0] if k == 0 else (dq[1] if k == 1 else dq[2])
    dda = (-big_l * c * ux, -big_l * c * uy, big_l * s)  # d2A_k / dq_k^2
    inv = 1.0 / rs[LL_AT * st + ln]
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
    w0 = _axpy(dv * psi_j[0], d, _cross(d, col0))
    w1 = _axpy(dv * psi_j[1], d, _cross(d, col1))
    w2 = _axpy(dv * psi_j[2], d, _cross(d, col2))
    om = _axpy(dv * psi_d, d, _cross(d, dd))
    al = _axpy(dv * psi_d, dd, _axpy(dv_d * psi_d + dv * psi_dd, d, _cross(d, ddd)))
    ao = (dqk * dqk * dda[0], dqk * dqk * dda[1], dqk * dqk * dda[2])
    return dd, ddd, psi_d, psi_dd, w0, w1, w2, om, al, ao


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
    ux, uy = robot[base], robot[base + 1]
    geo = _rod_at(robot, 1, 0, k, s, c, x, jac)
    u, v, da, d, col0, col1, col2, du, dv, dz, rc, avec, psi_j = geo
    m_kk, g_k = _arm_at(robot, 1, 0, k, s, c)
    m_out[k, k] += m_kk
    g_out[k] -= g_k
    rates = _rates_at(robot, 1, 0, k, s, c, (dq[0], dq[1], dq[2]), jac, djdq, geo)
    dd, ddd, psi_d, psi_dd, w0, w1, w2, om, al, ao = rates
    rods = base + ROD_AT
    axial = _axial(robot, rods)
    if axial:  # the rods' inertia symmetric about their own axis: no frame needed
        _add(m_out, b_out, g_out, _axial_terms(robot, 1, 0, rods, k, geo, rates))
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
