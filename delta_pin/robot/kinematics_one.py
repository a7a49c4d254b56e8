"""Kinematics of ONE state on Python floats: the lean path of the dynamics loops.

The same mathematics as :func:`~delta_pin.robot.kinematics.forward_kinematics`,
:func:`~delta_pin.robot.kinematics.jacobian` and
:func:`~delta_pin.robot.kinematics.jacobian_derivative` (tested equal), without numpy
overhead: a 3x3 problem costs more in numpy calls than in arithmetic. The inputs are checked
on a fast path (a float64 array or a list of three floats) and the results are finite or a
:class:`~delta_pin.errors.DeltaError` is raised.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike

from ..errors import AssemblyError, InvalidInputError, SingularityError
from ..typing import Array
from ..validation import vector
from .naming import AZIMUTHS
from .parameters import DeltaParameters, as_params

__all__ = ["SINGULAR_TOL", "terms_one", "forward_kinematics_one"]

#: Threshold of the normalised singularity measures (see
#: :func:`~delta_pin.robot.kinematics.singularity_measures`).
SINGULAR_TOL = 1e-7

_UX = tuple(float(c) for c in np.cos(AZIMUTHS))
_UY = tuple(float(c) for c in np.sin(AZIMUTHS))
_ZERO3 = (0.0, 0.0, 0.0)


def _solve3(m: list[list[float]], b: list[float]) -> list[float]:
    """x with m x = b for a 3x3 system (Cramer's rule on Python floats)."""
    (a11, a12, a13), (a21, a22, a23), (a31, a32, a33) = m
    c11 = a22 * a33 - a23 * a32
    c12 = a23 * a31 - a21 * a33
    c13 = a21 * a32 - a22 * a31
    det = a11 * c11 + a12 * c12 + a13 * c13
    b1, b2, b3 = b
    x1 = (b1 * c11 + b2 * (a13 * a32 - a12 * a33) + b3 * (a12 * a23 - a13 * a22)) / det
    x2 = (b1 * c12 + b2 * (a11 * a33 - a13 * a31) + b3 * (a13 * a21 - a11 * a23)) / det
    x3 = (b1 * c13 + b2 * (a12 * a31 - a11 * a32) + b3 * (a11 * a22 - a12 * a21)) / det
    return [x1, x2, x3]


def _three(name: str, value: ArrayLike) -> tuple[float, float, float]:
    """Three finite floats from a float64 array (3,) or a list or tuple of three floats,
    else through :func:`~delta_pin.validation.vector` (which names what is wrong)."""
    if isinstance(value, np.ndarray) and value.shape == (3,) and value.dtype == np.float64:
        a, b, c = value.tolist()
    elif (
        isinstance(value, (list, tuple))
        and len(value) == 3
        and all(type(v) is float for v in value)
    ):
        a, b, c = value
    else:
        a, b, c = vector(name, value, 3).tolist()
    if not (math.isfinite(a) and math.isfinite(b) and math.isfinite(c)):
        vector(name, value, 3)  # raises, naming the input
    return a, b, c


def terms_one(
    q: ArrayLike, dq: ArrayLike, params: DeltaParameters | None, with_jacobian: bool = True
) -> tuple[list[list[float]], list[float], list[float]]:
    """X, J and dJ/dt dq for ONE state on Python floats: the lean path of dynamics loops.

    Same mathematics as :func:`forward_kinematics`, :func:`jacobian` and
    :func:`jacobian_derivative` (tested equal), without validation or numpy
    overhead (a 3x3 problem costs more in numpy calls than in arithmetic).
    Returns (J as nested lists, row-major; dJ/dt dq; X). ``q`` [rad] and ``dq`` [rad/s]:
    three finite numbers each (else :class:`InvalidInputError`, as for a ``dq`` so large
    that dJ/dt dq overflows). Raises :class:`SingularityError` or :class:`AssemblyError`.
    ``with_jacobian=False`` returns only X (empty lists for J and dJ/dt dq).
    """
    p = as_params(params)
    big_l, rb, rp, ll = p.L, p.Rb, p.Rp, p.l
    q1, q2, q3 = _three("q", q)
    # unrolled over the three chains (a loop or comprehension per quantity costs more than
    # its arithmetic); chain k at azimuth k * 120 deg, u_k = (_UX[k], _UY[k], 0)
    ux0, ux1, ux2 = _UX
    uy0, uy1, uy2 = _UY
    s0, s1, s2 = math.sin(q1), math.sin(q2), math.sin(q3)
    c0, c1, c2 = math.cos(q1), math.cos(q2), math.cos(q3)
    r0, r1, r2 = rb + big_l * c0, rb + big_l * c1, rb + big_l * c2
    ax0, ax1, ax2 = r0 * ux0, r1 * ux1, r2 * ux2  # elbows A_k
    ay0, ay1, ay2 = r0 * uy0, r1 * uy1, r2 * uy2
    az0, az1, az2 = -big_l * s0, -big_l * s1, -big_l * s2
    # sphere centres A_k - Rp u_k (z: az)
    cx0, cx1, cx2 = ax0 - rp * ux0, ax1 - rp * ux1, ax2 - rp * ux2
    cy0, cy1, cy2 = ay0 - rp * uy0, ay1 - rp * uy1, ay2 - rp * uy2
    d12x, d12y, d12z = cx1 - cx0, cy1 - cy0, az1 - az0
    d = math.sqrt(d12x**2 + d12y**2 + d12z**2)
    if d < 1e-12 * ll:
        raise AssemblyError(q, "the sphere centres of chains 1 and 2 coincide")
    exx, exy, exz = d12x / d, d12y / d, d12z / d
    d13x, d13y, d13z = cx2 - cx0, cy2 - cy0, az2 - az0
    i = exx * d13x + exy * d13y + exz * d13z
    eyx, eyy, eyz = d13x - i * exx, d13y - i * exy, d13z - i * exz
    j = math.sqrt(eyx**2 + eyy**2 + eyz**2)
    if j < 1e-12 * ll:
        raise AssemblyError(q, "the three sphere centres are collinear")
    eyx, eyy, eyz = eyx / j, eyy / j, eyz / j
    ezx = exy * eyz - exz * eyy
    ezy = exz * eyx - exx * eyz
    ezz = exx * eyy - exy * eyx
    xs = 0.5 * d
    ys = (i * i + j * j - 2.0 * i * xs) / (2.0 * j)
    h2 = ll * ll - xs * xs - ys * ys
    if h2 < 0.0:
        raise AssemblyError(q, f"the forearms cannot meet (gap {math.sqrt(-h2):.3e} m)")
    h = math.sqrt(h2) * (-1.0 if ezz >= 0.0 else 1.0)
    x0 = cx0 + xs * exx + ys * eyx + h * ezx
    x1 = cy0 + xs * exy + ys * eyy + h * ezy
    x2 = az0 + xs * exz + ys * eyz + h * ezz
    x = [x0, x1, x2]
    if not with_jacobian:
        return [], [], x
    # n_k = P_k - A_k; dA_k/dq_k = da; d2A_k/dq_k^2 = dda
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
    if smallest < SINGULAR_TOL * ll * big_l:
        raise SingularityError(q, "serial", smallest / (ll * big_l))
    # J = Jx^-1 diag(jq), with Jx^-1 from the adjugate of the rows n_k
    a11, a12, a13, a21, a22, a23, a31, a32, a33 = n00, n01, n02, n10, n11, n12, n20, n21, n22
    k11, k12, k13 = a22 * a33 - a23 * a32, a23 * a31 - a21 * a33, a21 * a32 - a22 * a31
    det = a11 * k11 + a12 * k12 + a13 * k13
    if abs(det) < SINGULAR_TOL * ll**3:
        raise SingularityError(q, "parallel", abs(det) / ll**3)
    i11, i12, i13 = k11 / det, (a13 * a32 - a12 * a33) / det, (a12 * a23 - a13 * a22) / det
    i21, i22, i23 = k12 / det, (a11 * a33 - a13 * a31) / det, (a13 * a21 - a11 * a23) / det
    i31, i32, i33 = k13 / det, (a12 * a31 - a11 * a32) / det, (a11 * a22 - a12 * a21) / det
    j11, j12, j13 = i11 * jq0, i12 * jq1, i13 * jq2
    j21, j22, j23 = i21 * jq0, i22 * jq1, i23 * jq2
    j31, j32, j33 = i31 * jq0, i32 * jq1, i33 * jq2
    jac = [[j11, j12, j13], [j21, j22, j23], [j31, j32, j33]]
    dq1, dq2, dq3 = _three("dq", dq)
    xd0 = j11 * dq1 + j12 * dq2 + j13 * dq3
    xd1 = j21 * dq1 + j22 * dq2 + j23 * dq3
    xd2 = j31 * dq1 + j32 * dq2 + j33 * dq3
    # row k of (dJq dq - dJx J dq) = djq_k dq_k - dn_k . Xdot, dn_k = Xdot - da_k dq_k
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
    djdq = [
        i11 * h0 + i12 * h1 + i13 * h2,
        i21 * h0 + i22 * h1 + i23 * h2,
        i31 * h0 + i32 * h1 + i33 * h2,
    ]
    if not math.isfinite(djdq[0] + djdq[1] + djdq[2]):
        raise InvalidInputError("dq", dq, "too large: dJ/dt dq overflows")
    return jac, djdq, x


def forward_kinematics_one(q: ArrayLike, params: DeltaParameters | None = None) -> Array:
    """Platform centre X [m] for ONE configuration, on Python floats (see :func:`terms_one`).

    Same result as :func:`forward_kinematics`, for hot loops; ``q``: three finite numbers
    [rad] (else :class:`InvalidInputError`).
    """
    _, _, x = terms_one(q, _ZERO3, as_params(params), with_jacobian=False)
    return np.array(x)
