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
    s = (math.sin(q1), math.sin(q2), math.sin(q3))
    c = (math.cos(q1), math.cos(q2), math.cos(q3))
    ax = [(rb + big_l * c[k]) * _UX[k] for k in range(3)]
    ay = [(rb + big_l * c[k]) * _UY[k] for k in range(3)]
    az = [-big_l * s[k] for k in range(3)]
    # sphere centres A_i - Rp u_i
    cx = [ax[k] - rp * _UX[k] for k in range(3)]
    cy = [ay[k] - rp * _UY[k] for k in range(3)]
    cz = az
    d12 = (cx[1] - cx[0], cy[1] - cy[0], cz[1] - cz[0])
    d = math.sqrt(d12[0] ** 2 + d12[1] ** 2 + d12[2] ** 2)
    if d < 1e-12 * ll:
        raise AssemblyError(q, "the sphere centres of chains 1 and 2 coincide")
    ex = (d12[0] / d, d12[1] / d, d12[2] / d)
    d13 = (cx[2] - cx[0], cy[2] - cy[0], cz[2] - cz[0])
    i = ex[0] * d13[0] + ex[1] * d13[1] + ex[2] * d13[2]
    ey = (d13[0] - i * ex[0], d13[1] - i * ex[1], d13[2] - i * ex[2])
    j = math.sqrt(ey[0] ** 2 + ey[1] ** 2 + ey[2] ** 2)
    if j < 1e-12 * ll:
        raise AssemblyError(q, "the three sphere centres are collinear")
    ey = (ey[0] / j, ey[1] / j, ey[2] / j)
    ez = (
        ex[1] * ey[2] - ex[2] * ey[1],
        ex[2] * ey[0] - ex[0] * ey[2],
        ex[0] * ey[1] - ex[1] * ey[0],
    )
    xs = 0.5 * d
    ys = (i * i + j * j - 2.0 * i * xs) / (2.0 * j)
    h2 = ll * ll - xs * xs - ys * ys
    if h2 < 0.0:
        raise AssemblyError(q, f"the forearms cannot meet (gap {math.sqrt(-h2):.3e} m)")
    h = math.sqrt(h2) * (-1.0 if ez[2] >= 0.0 else 1.0)
    c1 = (cx[0], cy[0], cz[0])
    x = [c1[k] + xs * ex[k] + ys * ey[k] + h * ez[k] for k in range(3)]
    if not with_jacobian:
        return [], [], x
    # n_i = P_i - A_i; dA_i/dq_i; d2A_i/dq_i^2
    n = [[x[0] + rp * _UX[k] - ax[k], x[1] + rp * _UY[k] - ay[k], x[2] - az[k]] for k in range(3)]
    da = [[-big_l * s[k] * _UX[k], -big_l * s[k] * _UY[k], -big_l * c[k]] for k in range(3)]
    dda = [[-big_l * c[k] * _UX[k], -big_l * c[k] * _UY[k], big_l * s[k]] for k in range(3)]
    jq = [n[k][0] * da[k][0] + n[k][1] * da[k][1] + n[k][2] * da[k][2] for k in range(3)]
    if min(abs(v) for v in jq) < SINGULAR_TOL * ll * big_l:
        raise SingularityError(q, "serial", min(abs(v) for v in jq) / (ll * big_l))
    # J = Jx^-1 diag(jq), with Jx^-1 from the adjugate of the rows n_i
    (a11, a12, a13), (a21, a22, a23), (a31, a32, a33) = n
    c11, c12, c13 = a22 * a33 - a23 * a32, a23 * a31 - a21 * a33, a21 * a32 - a22 * a31
    det = a11 * c11 + a12 * c12 + a13 * c13
    if abs(det) < SINGULAR_TOL * ll**3:
        raise SingularityError(q, "parallel", abs(det) / ll**3)
    inv = (
        (c11 / det, (a13 * a32 - a12 * a33) / det, (a12 * a23 - a13 * a22) / det),
        (c12 / det, (a11 * a33 - a13 * a31) / det, (a13 * a21 - a11 * a23) / det),
        (c13 / det, (a12 * a31 - a11 * a32) / det, (a11 * a22 - a12 * a21) / det),
    )
    j1, j2, j3 = jq
    jac = [[r[0] * j1, r[1] * j2, r[2] * j3] for r in inv]
    dq1, dq2, dq3 = _three("dq", dq)
    dqs = (dq1, dq2, dq3)
    xd0 = jac[0][0] * dq1 + jac[0][1] * dq2 + jac[0][2] * dq3
    xd1 = jac[1][0] * dq1 + jac[1][1] * dq2 + jac[1][2] * dq3
    xd2 = jac[2][0] * dq1 + jac[2][1] * dq2 + jac[2][2] * dq3
    rhs = []
    for k in range(3):
        dak, ddak, nk, dqk = da[k], dda[k], n[k], dqs[k]
        dn0, dn1, dn2 = xd0 - dak[0] * dqk, xd1 - dak[1] * dqk, xd2 - dak[2] * dqk
        djq = dn0 * dak[0] + dn1 * dak[1] + dn2 * dak[2]
        djq += (nk[0] * ddak[0] + nk[1] * ddak[1] + nk[2] * ddak[2]) * dqk
        # row k of (dJq dq - dJx J dq) = djq_k dq_k - dn_k . Xdot
        rhs.append(djq * dqk - (dn0 * xd0 + dn1 * xd1 + dn2 * xd2))
    r0, r1, r2 = rhs
    djdq = [row[0] * r0 + row[1] * r1 + row[2] * r2 for row in inv]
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
