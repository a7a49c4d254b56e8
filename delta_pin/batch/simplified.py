"""The paper's simplified plant (Eq. 12, :class:`~delta_pin.dynamics.SimplifiedPlant`) as
compiled leaves for the batch engine: one robot per call, a flat float64 array of its numbers
(:func:`paper_array`, :func:`plant_array`, read off the parameters and the plant, never
retyped) and three-float tuples for the states.

The functions below are written in the subset of Python that numba compiles (the batch loop
compiles :data:`HELPERS` in order, over a copy of this module's globals); as plain Python they
are the twins the compiled builds equal. Each repeats, operation for operation and in the same
order, the single-case code it stands for, so that both equal it to the last bit
(tests/batch/test_simplified.py):

* :func:`terms`: :func:`delta_pin.robot.kinematics_one.terms_one` (X, J, dJ/dt dq);
* :func:`forward`: :meth:`delta_pin.dynamics.PaperModel.forward_floats` (its Cramer solve,
  :func:`delta_pin.robot.kinematics._solve3`, included);
* :func:`friction_torque`: :meth:`delta_pin.dynamics.Friction.torque`;
* :func:`semi_implicit`, :func:`midpoint`, :func:`rk4`: the schemes of
  :mod:`delta_pin.dynamics.schemes` on three floats;
* :func:`plant_step`: one :meth:`~delta_pin.dynamics.SimplifiedPlant.step` (torque limit,
  scheme, finiteness check, joint-range check).

The arrays' numbers are read through ``float()`` (a no-op compiled): the plain-Python twin then
computes on Python floats, as the single case does (numpy scalars give the same bits but warn
on an overflow).

No exceptions: a status code says what the single case would have raised. Any status in
:data:`DIVERGED` is a step the plant refuses with
:class:`~delta_pin.errors.SimulationDivergedError` (the code tells the reasons apart);
:data:`JOINT_LIMIT` is its :class:`~delta_pin.errors.JointLimitError`; :data:`BAD_TORQUE`
its :class:`~delta_pin.errors.InvalidInputError` for a non-finite torque.

Squares: the single case writes ``x**2``, which CPython computes with the C library's
``pow(|x|, 2.0)``; a product ``x * x`` differs from it in the last bit about once in 1200, and
numba (LLVM) rewrites ``x ** 2`` and ``pow(x, 2.0)`` into that product. :func:`_square` calls
``math.pow`` with the exponent read from the robot array (:data:`TWO_AT`), which LLVM cannot
fold, so the compiled build calls the very ``pow`` CPython calls.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ..robot import kinematics_one as _one
from ..robot.parameters import DeltaParameters
from ..typing import Array

__all__ = [
    "OK",
    "NO_ASSEMBLY",
    "SERIAL",
    "PARALLEL",
    "NOT_FINITE_INPUT",
    "OVERFLOW",
    "SINGULAR_MASS",
    "NOT_FINITE",
    "JOINT_LIMIT",
    "BAD_TORQUE",
    "DIVERGED",
    "SEMI_IMPLICIT",
    "MIDPOINT",
    "RK4",
    "SCHEME_CODES",
    "PAPER_SIZE",
    "PLANT_SIZE",
    "paper_array",
    "plant_array",
    "terms",
    "forward",
    "friction_torque",
    "acceleration",
    "semi_implicit",
    "midpoint",
    "rk4",
    "plant_step",
    "model_terms",
    "model_gravity",
    "HELPERS",
]

Float3 = tuple[float, float, float]
Float9 = tuple[float, float, float, float, float, float, float, float, float]

# ------------------------------------------------------------------------------ statuses
#: Status codes. The kinematics (numbered as in the full plant's delta_pin.batch.closed_form): OK;
#: the spheres do not meet (AssemblyError); a serial or parallel singularity
#: (SingularityError); then: a non-finite q or dq reached the kinematics (InvalidInputError);
#: dJ/dt dq overflows (InvalidInputError); the mass matrix's determinant is zero
#: (ZeroDivisionError); the step's new state is not finite; a motor left its range
#: (JointLimitError); a non-finite motor torque (check_torque's InvalidInputError).
OK, NO_ASSEMBLY, SERIAL, PARALLEL = 0, 1, 2, 3
NOT_FINITE_INPUT, OVERFLOW, SINGULAR_MASS, NOT_FINITE = 4, 5, 6, 7
JOINT_LIMIT, BAD_TORQUE = 8, 9
#: The statuses SimplifiedPlant.step turns into SimulationDivergedError.
DIVERGED: frozenset[int] = frozenset(
    {NO_ASSEMBLY, SERIAL, PARALLEL, NOT_FINITE_INPUT, OVERFLOW, SINGULAR_MASS, NOT_FINITE}
)

#: The schemes by code (the plant's ``integrator`` names).
SEMI_IMPLICIT, MIDPOINT, RK4 = 0, 1, 2
SCHEME_CODES: dict[str, int] = {"semi-implicit": SEMI_IMPLICIT, "midpoint": MIDPOINT, "rk4": RK4}

# -------------------------------------------------------------------------------- layout
#: Offsets in a paper array: lengths [m] L, l, Rb, Rp; I_aa [kg m^2], m_t [kg] (no payload),
#: m_ra [kg m], g [m/s^2]; the arms' range q_min, q_max [rad]; the chains' azimuth unit
#: vectors, x (3) then y (3), as the kinematics hold them; l**3 [m^3] (CPython's, for the
#: parallel-singularity threshold); the exponent 2.0 of :func:`_square`.
L_AT, LL_AT, RB_AT, RP_AT = 0, 1, 2, 3
IAA_AT, MT_AT, MRA_AT, G_AT = 4, 5, 6, 7
QMIN_AT, QMAX_AT = 8, 9
UX_AT, UY_AT = 10, 13
LL3_AT, TWO_AT = 16, 17
#: Length of a paper array.
PAPER_SIZE = 18
#: Offsets in a plant array (a paper array, then): the platform mass m_t [kg], payload in;
#: dt [s]; the scheme's code; 1.0 when torques are limited, and the limit [N m]; 1.0 when
#: the joint range is enforced ("error"); 1.0 when friction acts, its viscous (3)
#: [N m s/rad] and Coulomb (3) [N m] coefficients and its smoothing [rad/s].
PM_T_AT = PAPER_SIZE
DT_AT = PAPER_SIZE + 1
SCHEME_AT = PAPER_SIZE + 2
LIMITED_TAU_AT, TAU_LIMIT_AT = PAPER_SIZE + 3, PAPER_SIZE + 4
RANGE_AT = PAPER_SIZE + 5
FRICTION_AT, VISCOUS_AT, COULOMB_AT, SMOOTHING_AT = (
    PAPER_SIZE + 6,
    PAPER_SIZE + 7,
    PAPER_SIZE + 10,
    PAPER_SIZE + 13,
)
#: Length of a plant array.
PLANT_SIZE = PAPER_SIZE + 14

#: Threshold of the normalised singularity measures (the kinematics' own, read from it).
SINGULAR_TOL: float = _one.SINGULAR_TOL


def paper_array(params: DeltaParameters) -> Array:
    """The numbers :class:`~delta_pin.dynamics.PaperModel` reads, flat (layout above)."""
    out = np.zeros(PAPER_SIZE)
    out[L_AT], out[LL_AT], out[RB_AT], out[RP_AT] = params.L, params.l, params.Rb, params.Rp
    out[IAA_AT], out[MT_AT], out[MRA_AT], out[G_AT] = params.I_aa, params.m_t, params.m_ra, params.g
    out[QMIN_AT], out[QMAX_AT] = params.q_min, params.q_max
    out[UX_AT : UX_AT + 3] = _one._UX
    out[UY_AT : UY_AT + 3] = _one._UY
    out[LL3_AT] = params.l**3  # as terms_one's threshold SINGULAR_TOL * ll**3
    out[TWO_AT] = 2.0
    return out


def plant_array(plant: Any) -> Array:
    """A :class:`~delta_pin.dynamics.SimplifiedPlant` as numbers, flat (layout above): its
    robot, the platform mass with its payload (as ``set_payload`` sums it), dt, scheme,
    torque limit, joint range and friction, read off the plant."""
    from ..dynamics.simplified_plant import SimplifiedPlant

    if not isinstance(plant, SimplifiedPlant):
        from ..errors import InvalidParameterError

        raise InvalidParameterError("plant", plant, "a SimplifiedPlant")
    out = np.zeros(PLANT_SIZE)
    out[:PAPER_SIZE] = paper_array(plant.params)
    payload = plant.payload
    out[PM_T_AT] = plant.params.m_t + (0.0 if payload is None else payload.mass)
    out[DT_AT] = plant.dt
    out[SCHEME_AT] = SCHEME_CODES[plant.integrator]
    if plant.torque_limit is not None:
        out[LIMITED_TAU_AT], out[TAU_LIMIT_AT] = 1.0, plant.torque_limit
    out[RANGE_AT] = 1.0 if plant.joint_range == "error" else 0.0
    friction = plant.friction
    if friction is not None:
        out[FRICTION_AT] = 1.0
        out[VISCOUS_AT : VISCOUS_AT + 3] = np.broadcast_to(np.asarray(friction.viscous, float), 3)
        out[COULOMB_AT : COULOMB_AT + 3] = np.broadcast_to(np.asarray(friction.coulomb, float), 3)
        out[SMOOTHING_AT] = friction.smoothing
    return out


# ---------------------------------------------------------------------------- kinematics
def _square(x: float, two: float) -> float:
    """x**2 as CPython computes it: the C library's pow(|x|, 2.0) (``two`` is 2.0, passed as
    data so that the compiled build keeps the call)."""
    return math.pow(abs(x), two)


def terms(pa: Array, q: Float3, dq: Float3) -> tuple[int, Float3, Float9, Float3]:
    """(status, X [m], J row-major, dJ/dt dq [m/s^2]) of one state: the arithmetic of
    :func:`~delta_pin.robot.kinematics_one.terms_one`, its checks in its order (on failure
    the outputs are NaN; X is kept after a singularity)."""
    big_l, rb, rp, ll = float(pa[L_AT]), float(pa[RB_AT]), float(pa[RP_AT]), float(pa[LL_AT])
    two = float(pa[TWO_AT])
    nan = math.nan
    bad3 = (nan, nan, nan)
    bad9 = (nan, nan, nan, nan, nan, nan, nan, nan, nan)
    q1, q2, q3 = q[0], q[1], q[2]
    if not (math.isfinite(q1) and math.isfinite(q2) and math.isfinite(q3)):
        return NOT_FINITE_INPUT, bad3, bad9, bad3
    ux0, ux1, ux2 = float(pa[UX_AT]), float(pa[UX_AT + 1]), float(pa[UX_AT + 2])
    uy0, uy1, uy2 = float(pa[UY_AT]), float(pa[UY_AT + 1]), float(pa[UY_AT + 2])
    s0, s1, s2 = math.sin(q1), math.sin(q2), math.sin(q3)
    c0, c1, c2 = math.cos(q1), math.cos(q2), math.cos(q3)
    r0, r1, r2 = rb + big_l * c0, rb + big_l * c1, rb + big_l * c2
    ax0, ax1, ax2 = r0 * ux0, r1 * ux1, r2 * ux2
    ay0, ay1, ay2 = r0 * uy0, r1 * uy1, r2 * uy2
    az0, az1, az2 = -big_l * s0, -big_l * s1, -big_l * s2
    cx0, cx1, cx2 = ax0 - rp * ux0, ax1 - rp * ux1, ax2 - rp * ux2
    cy0, cy1, cy2 = ay0 - rp * uy0, ay1 - rp * uy1, ay2 - rp * uy2
    d12x, d12y, d12z = cx1 - cx0, cy1 - cy0, az1 - az0
    d = math.sqrt(_square(d12x, two) + _square(d12y, two) + _square(d12z, two))
    if d < 1e-12 * ll:
        return NO_ASSEMBLY, bad3, bad9, bad3
    exx, exy, exz = d12x / d, d12y / d, d12z / d
    d13x, d13y, d13z = cx2 - cx0, cy2 - cy0, az2 - az0
    i = exx * d13x + exy * d13y + exz * d13z
    eyx, eyy, eyz = d13x - i * exx, d13y - i * exy, d13z - i * exz
    j = math.sqrt(_square(eyx, two) + _square(eyy, two) + _square(eyz, two))
    if j < 1e-12 * ll:
        return NO_ASSEMBLY, bad3, bad9, bad3
    eyx, eyy, eyz = eyx / j, eyy / j, eyz / j
    ezx = exy * eyz - exz * eyy
    ezy = exz * eyx - exx * eyz
    ezz = exx * eyy - exy * eyx
    xs = 0.5 * d
    ys = (i * i + j * j - 2.0 * i * xs) / (2.0 * j)
    h2 = ll * ll - xs * xs - ys * ys
    if h2 < 0.0:
        return NO_ASSEMBLY, bad3, bad9, bad3
    h = math.sqrt(h2) * (-1.0 if ezz >= 0.0 else 1.0)
    x0 = cx0 + xs * exx + ys * eyx + h * ezx
    x1 = cy0 + xs * exy + ys * eyy + h * ezy
    x2 = az0 + xs * exz + ys * eyz + h * ezz
    x = (x0, x1, x2)
    n00, n01, n02 = x0 + rp * ux0 - ax0, x1 + rp * uy0 - ay0, x2 - az0
    n10, n11, n12 = x0 + rp * ux1 - ax1, x1 + rp * uy1 - ay1, x2 - az1
    n20, n21, n22 = x0 + rp * ux2 - ax2, x1 + rp * uy2 - ay2, x2 - az2
    da00, da01, da02 = -big_l * s0 * ux0, -big_l * s0 * uy0, -big_l * c0
    da10, da11, da12 = -big_l * s1 * ux1, -big_l * s1 * uy1, -big_l * c1
    da20, da21, da22 = -big_l * s2 * ux2, -big_l * s2 * uy2, -big_l * c2
    jq0 = n00 * da00 + n01 * da01 + n02 * da02
    jq1 = n10 * da10 + n11 * da11 + n12 * da12
    jq2 = n20 * da20 + n21 * da21 + n22 * da22
    smallest = abs(jq0)  # min(): a later item replaces the kept one when strictly less
    if abs(jq1) < smallest:
        smallest = abs(jq1)
    if abs(jq2) < smallest:
        smallest = abs(jq2)
    if smallest < SINGULAR_TOL * ll * big_l:
        return SERIAL, x, bad9, bad3
    a11, a12, a13, a21, a22, a23, a31, a32, a33 = n00, n01, n02, n10, n11, n12, n20, n21, n22
    k11, k12, k13 = a22 * a33 - a23 * a32, a23 * a31 - a21 * a33, a21 * a32 - a22 * a31
    det = a11 * k11 + a12 * k12 + a13 * k13
    if abs(det) < SINGULAR_TOL * float(pa[LL3_AT]):
        return PARALLEL, x, bad9, bad3
    i11, i12, i13 = k11 / det, (a13 * a32 - a12 * a33) / det, (a12 * a23 - a13 * a22) / det
    i21, i22, i23 = k12 / det, (a11 * a33 - a13 * a31) / det, (a13 * a21 - a11 * a23) / det
    i31, i32, i33 = k13 / det, (a12 * a31 - a11 * a32) / det, (a11 * a22 - a12 * a21) / det
    j11, j12, j13 = i11 * jq0, i12 * jq1, i13 * jq2
    j21, j22, j23 = i21 * jq0, i22 * jq1, i23 * jq2
    j31, j32, j33 = i31 * jq0, i32 * jq1, i33 * jq2
    jac = (j11, j12, j13, j21, j22, j23, j31, j32, j33)
    dq1, dq2, dq3 = dq[0], dq[1], dq[2]
    if not (math.isfinite(dq1) and math.isfinite(dq2) and math.isfinite(dq3)):
        return NOT_FINITE_INPUT, x, bad9, bad3
    xd0 = j11 * dq1 + j12 * dq2 + j13 * dq3
    xd1 = j21 * dq1 + j22 * dq2 + j23 * dq3
    xd2 = j31 * dq1 + j32 * dq2 + j33 * dq3
    dd00, dd01, dd02 = -big_l * c0 * ux0, -big_l * c0 * uy0, big_l * s0
    dd10, dd11, dd12 = -big_l * c1 * ux1, -big_l * c1 * uy1, big_l * s1
    dd20, dd21, dd22 = -big_l * c2 * ux2, -big_l * c2 * uy2, big_l * s2
    e0, e1, e2 = xd0 - da00 * dq1, xd1 - da01 * dq1, xd2 - da02 * dq1
    djq = e0 * da00 + e1 * da01 + e2 * da02
    djq += (n00 * dd00 + n01 * dd01 + n02 * dd02) * dq1
    h0 = djq * dq1 - (e0 * xd0 + e1 * xd1 + e2 * xd2)
    e0, e1, e2 = xd0 - da10 * dq2, xd1 - da11 * dq2, xd2 - da12 * dq2
    djq = e0 * da10 + e1 * da11 + e2 * da12
    djq += (n10 * dd10 + n11 * dd11 + n12 * dd12) * dq2
    h1 = djq * dq2 - (e0 * xd0 + e1 * xd1 + e2 * xd2)
    e0, e1, e2 = xd0 - da20 * dq3, xd1 - da21 * dq3, xd2 - da22 * dq3
    djq = e0 * da20 + e1 * da21 + e2 * da22
    djq += (n20 * dd20 + n21 * dd21 + n22 * dd22) * dq3
    h2 = djq * dq3 - (e0 * xd0 + e1 * xd1 + e2 * xd2)
    djdq = (
        i11 * h0 + i12 * h1 + i13 * h2,
        i21 * h0 + i22 * h1 + i23 * h2,
        i31 * h0 + i32 * h1 + i33 * h2,
    )
    if not math.isfinite(djdq[0] + djdq[1] + djdq[2]):
        return OVERFLOW, x, jac, bad3
    return OK, x, jac, djdq


# ------------------------------------------------------------------------------ dynamics
def forward(pa: Array, m_t: float, q: Float3, dq: Float3, tau: Float3) -> tuple[int, Float3]:
    """(status, ddq [rad/s^2]): :meth:`~delta_pin.dynamics.PaperModel.forward_floats` with
    the platform mass m_t [kg] (payload in); M = I_aa 1 + m_t J^T J and
    rhs = tau - m_t J^T (dJ dq + g z) + m_ra g cos q solved by Cramer's rule, as
    :func:`~delta_pin.robot.kinematics._solve3` (a zero determinant, its ZeroDivisionError,
    is :data:`SINGULAR_MASS`)."""
    nan = math.nan
    status, _, jac, djdq = terms(pa, q, dq)
    if status != OK:
        return status, (nan, nan, nan)
    a0, b0, c0, a1, b1, c1, a2, b2, c2 = jac
    d0, d1, d2 = djdq
    g = float(pa[G_AT])
    d2g = d2 + g
    iaa, mra_g = float(pa[IAA_AT]), float(pa[MRA_AT]) * g
    maa = iaa + m_t * (a0 * a0 + a1 * a1 + a2 * a2)
    mbb = iaa + m_t * (b0 * b0 + b1 * b1 + b2 * b2)
    mcc = iaa + m_t * (c0 * c0 + c1 * c1 + c2 * c2)
    mab = m_t * (a0 * b0 + a1 * b1 + a2 * b2)
    mac = m_t * (a0 * c0 + a1 * c1 + a2 * c2)
    mbc = m_t * (b0 * c0 + b1 * c1 + b2 * c2)
    ra = tau[0] - m_t * (a0 * d0 + a1 * d1 + a2 * d2g) + mra_g * math.cos(q[0])
    rb = tau[1] - m_t * (b0 * d0 + b1 * d1 + b2 * d2g) + mra_g * math.cos(q[1])
    rc = tau[2] - m_t * (c0 * d0 + c1 * d1 + c2 * d2g) + mra_g * math.cos(q[2])
    # _solve3([[maa, mab, mac], [mab, mbb, mbc], [mac, mbc, mcc]], [ra, rb, rc])
    a11, a12, a13, a21, a22, a23, a31, a32, a33 = maa, mab, mac, mab, mbb, mbc, mac, mbc, mcc
    k11 = a22 * a33 - a23 * a32
    k12 = a23 * a31 - a21 * a33
    k13 = a21 * a32 - a22 * a31
    det = a11 * k11 + a12 * k12 + a13 * k13
    if det == 0.0:
        return SINGULAR_MASS, (nan, nan, nan)
    x1 = (ra * k11 + rb * (a13 * a32 - a12 * a33) + rc * (a12 * a23 - a13 * a22)) / det
    x2 = (ra * k12 + rb * (a11 * a33 - a13 * a31) + rc * (a13 * a21 - a11 * a23)) / det
    x3 = (ra * k13 + rb * (a12 * a31 - a11 * a32) + rc * (a11 * a22 - a12 * a21)) / det
    return OK, (x1, x2, x3)


def friction_torque(pa: Array, dq: Float3) -> Float3:
    """:meth:`~delta_pin.dynamics.Friction.torque`: -viscous dq - coulomb tanh(dq / smoothing)
    [N m] per motor, with the plant array's coefficients."""
    s = float(pa[SMOOTHING_AT])
    v, c = VISCOUS_AT, COULOMB_AT
    cv0, cv1, cv2 = float(pa[v]), float(pa[v + 1]), float(pa[v + 2])
    cc0, cc1, cc2 = float(pa[c]), float(pa[c + 1]), float(pa[c + 2])
    return (
        -cv0 * dq[0] - cc0 * math.tanh(dq[0] / s),
        -cv1 * dq[1] - cc1 * math.tanh(dq[1] / s),
        -cv2 * dq[2] - cc2 * math.tanh(dq[2] / s),
    )


def acceleration(pa: Array, q: Float3, dq: Float3, held: Float3) -> tuple[int, Float3]:
    """(status, ddq [rad/s^2]) under the held torques [N m], friction included when the
    plant array says it acts (SimplifiedPlant._acceleration)."""
    m_t = float(pa[PM_T_AT])
    if pa[FRICTION_AT] == 1.0:
        f0, f1, f2 = friction_torque(pa, dq)
        return forward(pa, m_t, q, dq, (held[0] + f0, held[1] + f1, held[2] + f2))
    return forward(pa, m_t, q, dq, held)


# ------------------------------------------------------------------------------- schemes
def _axpy(x: Float3, h: float, y: Float3) -> Float3:
    """x + h y (schemes._axpy_floats3)."""
    return (x[0] + h * y[0], x[1] + h * y[1], x[2] + h * y[2])


def semi_implicit(
    pa: Array, q: Float3, v: Float3, dt: float, held: Float3
) -> tuple[int, Float3, Float3]:
    """(status, q', v'): symplectic Euler, as :func:`delta_pin.dynamics.schemes.semi_implicit`."""
    status, a = acceleration(pa, q, v, held)
    if status != OK:
        return status, q, v
    v_new = _axpy(v, dt, a)
    return OK, _axpy(q, dt, v_new), v_new


def midpoint(
    pa: Array, q: Float3, v: Float3, dt: float, held: Float3
) -> tuple[int, Float3, Float3]:
    """(status, q', v'): explicit midpoint, as :func:`delta_pin.dynamics.schemes.midpoint`."""
    h = 0.5 * dt
    status, k1 = acceleration(pa, q, v, held)
    if status != OK:
        return status, q, v
    v2 = _axpy(v, h, k1)
    status, k2 = acceleration(pa, _axpy(q, h, v), v2, held)
    if status != OK:
        return status, q, v
    return OK, _axpy(q, dt, v2), _axpy(v, dt, k2)


def rk4(pa: Array, q: Float3, v: Float3, dt: float, held: Float3) -> tuple[int, Float3, Float3]:
    """(status, q', v'): classical RK4, as :func:`delta_pin.dynamics.schemes.rk4`."""
    h = 0.5 * dt
    status, k1 = acceleration(pa, q, v, held)
    if status != OK:
        return status, q, v
    v2 = _axpy(v, h, k1)
    status, k2 = acceleration(pa, _axpy(q, h, v), v2, held)
    if status != OK:
        return status, q, v
    v3 = _axpy(v, h, k2)
    status, k3 = acceleration(pa, _axpy(q, h, v2), v3, held)
    if status != OK:
        return status, q, v
    v4 = _axpy(v, dt, k3)
    status, k4 = acceleration(pa, _axpy(q, dt, v3), v4, held)
    if status != OK:
        return status, q, v
    k23 = _axpy(k2, 1.0, k3)
    sixth = dt / 6.0
    q_new = _axpy(q, dt, _axpy(v, sixth, _axpy(k1, 1.0, k23)))
    v_new = _axpy(v, sixth, _axpy(_axpy(k1, 2.0, k23), 1.0, k4))
    return OK, q_new, v_new


# ---------------------------------------------------------------------------- the step
def plant_step(pa: Array, q: Array, dq: Array, tau: Array, out: Array) -> int:
    """One :meth:`~delta_pin.dynamics.SimplifiedPlant.step` of the plant array ``pa`` from
    the state q [rad], dq [rad/s] (3,) under the motor torques tau [N m] (3,).

    ``out`` (9,): [6:9] the torques applied (after the limit: the plant's ``last_tau``)
    once they are finite; [0:6] the new q and dq once the scheme has completed (under
    :data:`OK`, :data:`NOT_FINITE` and :data:`JOINT_LIMIT`: the state these errors report).
    q and dq are not written: on any status but :data:`OK` the plant keeps its state, the
    caller commits ``out`` on :data:`OK`.
    """
    t0, t1, t2 = float(tau[0]), float(tau[1]), float(tau[2])
    if not (math.isfinite(t0) and math.isfinite(t1) and math.isfinite(t2)):
        return BAD_TORQUE
    if pa[LIMITED_TAU_AT] == 1.0:  # np.clip(t, -limit, limit) on finite torques
        lim = float(pa[TAU_LIMIT_AT])
        t0 = min(max(t0, -lim), lim)
        t1 = min(max(t1, -lim), lim)
        t2 = min(max(t2, -lim), lim)
    out[6], out[7], out[8] = t0, t1, t2
    held = (t0, t1, t2)
    q0 = (float(q[0]), float(q[1]), float(q[2]))
    v0 = (float(dq[0]), float(dq[1]), float(dq[2]))
    dt = float(pa[DT_AT])
    scheme = pa[SCHEME_AT]
    if scheme == RK4:
        status, qn, vn = rk4(pa, q0, v0, dt, held)
    elif scheme == MIDPOINT:
        status, qn, vn = midpoint(pa, q0, v0, dt, held)
    else:
        status, qn, vn = semi_implicit(pa, q0, v0, dt, held)
    if status != OK:
        return status
    out[0], out[1], out[2] = qn[0], qn[1], qn[2]
    out[3], out[4], out[5] = vn[0], vn[1], vn[2]
    for k in range(3):
        if not (math.isfinite(qn[k]) and math.isfinite(vn[k])):
            return NOT_FINITE
    if pa[RANGE_AT] == 1.0:
        lo, hi = float(pa[QMIN_AT]), float(pa[QMAX_AT])
        for k in range(3):
            if not lo <= qn[k] <= hi:
                return JOINT_LIMIT
    return OK


# ------------------------------------------------------------------ the model's terms
def model_terms(pa: Array, m_t: float, q: Float3, dq: Float3) -> tuple[int, Float9, Float3]:
    """(status, M(q) row-major [kg m^2], C(q, dq) dq + G(q) [N m]) of the paper's model
    (Eq. 12) with the platform mass m_t [kg] (payload in): what
    :meth:`~delta_pin.dynamics.PaperModel.inverse_dynamics` and ``mass_matrix`` compute on
    one state (its ``_mass_one`` and ``_load_one``, the same operations in the same order).
    M = I_aa 1 + m_t J^T J, C dq + G = m_t J^T (dJ/dt dq + g z) - m_ra g cos q. On a status
    of :func:`terms` other than OK (the model's AssemblyError, SingularityError or
    InvalidInputError) the outputs are NaN."""
    nan = math.nan
    status, _, jac, djdq = terms(pa, q, dq)
    if status != OK:
        return status, (nan, nan, nan, nan, nan, nan, nan, nan, nan), (nan, nan, nan)
    a0, b0, c0, a1, b1, c1, a2, b2, c2 = jac
    iaa = float(pa[IAA_AT])
    mab = m_t * (a0 * b0 + a1 * b1 + a2 * b2)
    mac = m_t * (a0 * c0 + a1 * c1 + a2 * c2)
    mbc = m_t * (b0 * c0 + b1 * c1 + b2 * c2)
    mm = (
        iaa + m_t * (a0 * a0 + a1 * a1 + a2 * a2), mab, mac,
        mab, iaa + m_t * (b0 * b0 + b1 * b1 + b2 * b2), mbc,
        mac, mbc, iaa + m_t * (c0 * c0 + c1 * c1 + c2 * c2),
    )  # fmt: skip
    return OK, mm, _load(pa, m_t, q, jac, djdq)


def _load(pa: Array, m_t: float, q: Float3, jac: Float9, djdq: Float3) -> Float3:
    """m_t J^T (dJ/dt dq + g z) - m_ra g cos q [N m] (PaperModel._load_one)."""
    a0, b0, c0, a1, b1, c1, a2, b2, c2 = jac
    d0, d1, d2 = djdq
    g = float(pa[G_AT])
    d2g = d2 + g
    mra_g = float(pa[MRA_AT]) * g
    return (
        m_t * (a0 * d0 + a1 * d1 + a2 * d2g) - mra_g * math.cos(q[0]),
        m_t * (b0 * d0 + b1 * d1 + b2 * d2g) - mra_g * math.cos(q[1]),
        m_t * (c0 * d0 + c1 * d1 + c2 * d2g) - mra_g * math.cos(q[2]),
    )


def model_gravity(pa: Array, m_t: float, q: Float3) -> tuple[int, Float3]:
    """(status, G(q) [N m]) of the paper's model (Eqs. 3, 7-9) with the platform mass m_t
    [kg]: :meth:`~delta_pin.dynamics.PaperModel.gravity` on one state (the Jacobian at
    dq = 0, the load with dJ/dt dq = 0); NaN on a status other than OK."""
    nan = math.nan
    zero = (0.0, 0.0, 0.0)
    status, _, jac, _ = terms(pa, q, zero)
    if status != OK:
        return status, (nan, nan, nan)
    return OK, _load(pa, m_t, q, jac, zero)


#: The functions the batch loop compiles (in this order: each may call the ones before).
HELPERS: tuple[str, ...] = (
    "_square",
    "terms",
    "forward",
    "friction_torque",
    "acceleration",
    "_axpy",
    "semi_implicit",
    "midpoint",
    "rk4",
    "plant_step",
    "_load",
    "model_terms",
    "model_gravity",
)
