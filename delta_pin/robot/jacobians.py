"""Velocity-level kinematics of the Delta: singularity measures, the Jacobian J (the paper's
"J_inv", Eq. 3-4, 11), its inverse and time derivative, joint velocities and accelerations.

Every function takes one state (3,) or a batch (N, 3) and returns finite numbers of the
matching shape, or raises a :class:`~delta_pin.errors.DeltaError`: velocities or
accelerations so large that the result overflows are refused naming the input.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike

from ..errors import InvalidInputError, SingularityError
from ..typing import Array
from ..validation import finite_result
from .kinematics_one import SINGULAR_TOL, terms_one
from .parameters import DeltaParameters, as_params
from .positions import (
    _Z,
    _ZERO3,
    _as_batch,
    _out,
    _refuse_far,
    chain_axes,
    elbow_positions,
    forward_kinematics,
)

__all__ = [
    "SingularityMeasures",
    "singularity_measures",
    "jacobian",
    "inverse_jacobian",
    "jacobian_derivative",
    "joint_velocity",
    "joint_acceleration",
    "joint_rates",
]

#: A given platform position x must put each ball point at l (1 +- X_TOLERANCE) from its
#: elbow to count as the position of q.
X_TOLERANCE = 1e-6


class SingularityMeasures(NamedTuple):
    """Normalised distances from singularity, each in [0, 1] (0 = singular).

    serial: per chain |n_i . dA_i/dq_i| / (l L), shape (3,) or (N, 3).
    parallel: |det [n_1 n_2 n_3]| / l^3, shape () or (N,).
    """

    serial: Array
    parallel: Array


def _geometry(qb: Array, xb: Array, p: DeltaParameters) -> tuple[Array, Array, Array]:
    """n_i = P_i - A_i (N, 3, 3), dA_i/dq_i (N, 3, 3), d2A_i/dq_i^2 (N, 3, 3)."""
    u, _ = chain_axes()
    a = elbow_positions(qb, p)
    n = xb[:, None, :] + p.Rp * u[None] - a
    s, c = np.sin(qb)[:, :, None], np.cos(qb)[:, :, None]
    da = -p.L * s * u[None] - p.L * c * _Z
    dda = -p.L * c * u[None] + p.L * s * _Z
    return n, da, dda


def _det3(a: Array) -> Array:
    """The determinants (N,) of N 3 x 3 matrices (N, 3, 3), by cofactors along the first row
    (numpy's batched LU costs about ten times more on 3 x 3 blocks)."""
    out: Array = (
        a[:, 0, 0] * (a[:, 1, 1] * a[:, 2, 2] - a[:, 1, 2] * a[:, 2, 1])
        + a[:, 0, 1] * (a[:, 1, 2] * a[:, 2, 0] - a[:, 1, 0] * a[:, 2, 2])
        + a[:, 0, 2] * (a[:, 1, 0] * a[:, 2, 1] - a[:, 1, 1] * a[:, 2, 0])
    )
    return out


def _positions(qb: Array, x: ArrayLike | None, p: DeltaParameters, single: bool) -> Array:
    """The platform positions of qb: FK, or the given x checked against qb."""
    if x is None:
        xb = forward_kinematics(qb, p)
        return xb[None] if xb.ndim == 1 else xb
    xb, _ = _as_batch(x, "x")
    if xb.shape != qb.shape:
        raise InvalidInputError("x", xb, f"one position per row of q, shape {qb.shape}")
    _refuse_far(xb, p, single)
    u, _ = chain_axes()
    length = np.linalg.norm(xb[:, None, :] + p.Rp * u[None] - elbow_positions(qb, p), axis=2)
    off = (np.abs(length - p.l) > X_TOLERANCE * p.l).any(axis=1)
    if off.any():
        k = int(np.argmax(off))
        where = "" if single else f" (batch index {k})"
        raise InvalidInputError(
            "x",
            xb[k],
            f"the platform position of q{where}: its forearms would be "
            f"{np.array2string(length[k], precision=6)} m long, not l = {p.l:g} m",
        )
    return xb


def singularity_measures(
    q: ArrayLike, params: DeltaParameters | None = None, x: ArrayLike | None = None
) -> SingularityMeasures:
    """The serial and parallel singularity measures at q (X from FK unless given; a given X
    must be the platform position of q)."""
    p = as_params(params)
    qb, single = _as_batch(q, "q")
    xb = _positions(qb, x, p, single)
    n, da, _ = _geometry(qb, xb, p)
    serial = np.abs(np.einsum("nij,nij->ni", n, da)) / (p.l * p.L)
    parallel = np.abs(_det3(n)) / p.l**3
    if single:
        return SingularityMeasures(serial[0], parallel[0])
    return SingularityMeasures(serial, parallel)


def _check_singular(qb: Array, jq: Array, jx: Array, p: DeltaParameters, single: bool) -> None:
    serial = np.abs(jq) / (p.l * p.L)
    parallel = np.abs(_det3(jx)) / p.l**3
    bad_s = (serial < SINGULAR_TOL).any(axis=1)
    if bad_s.any():
        k = int(np.argmax(bad_s))
        raise SingularityError(qb[k], "serial", float(serial[k].min()), None if single else k)
    bad_p = parallel < SINGULAR_TOL
    if bad_p.any():
        k = int(np.argmax(bad_p))
        raise SingularityError(qb[k], "parallel", float(parallel[k]), None if single else k)


def _jacobian_parts(
    q: ArrayLike, p: DeltaParameters, x: ArrayLike | None
) -> tuple[Array, Array, Array, Array, Array, bool]:
    qb, single = _as_batch(q, "q")
    xb = _positions(qb, x, p, single)
    n, da, _ = _geometry(qb, xb, p)
    jx = n  # rows n_i^T: Jx Xdot = Jq qdot
    jq = np.einsum("nij,nij->ni", n, da)
    _check_singular(qb, jq, jx, p, single)
    return qb, xb, jx, jq, da, single


def _rates(name: str, value: ArrayLike, n: int) -> Array:
    """A velocity-like input: one row (3,) for every state, or one per state (n, 3)."""
    vb, _ = _as_batch(value, name)
    if vb.shape[0] not in (1, n):
        raise InvalidInputError(name, vb, f"one row (3,) or one per state, shape ({n}, 3)")
    return np.broadcast_to(vb, (n, 3))


def jacobian(
    q: ArrayLike, params: DeltaParameters | None = None, x: ArrayLike | None = None
) -> Array:
    """J(q) with dX/dt = J dq/dt [m/rad], shape (3, 3) or (N, 3, 3).

    This is the paper's "J_inv" (Eq. 3-4, 11). From n_i . (dX/dt - dA_i/dq_i dq_i/dt) = 0,
    J = Jx^-1 Jq with Jx rows n_i = P_i - A_i and Jq = diag(n_i . dA_i/dq_i).
    Raises :class:`SingularityError` near a serial or parallel singularity.
    ``x`` (the platform position for these q) skips the FK when already known.
    """
    p = as_params(params)
    if x is None:
        qb, single = _as_batch(q, "q")
        if single:  # the lean float path (same checks, same thresholds)
            return np.array(terms_one(qb[0], _ZERO3, p)[0])
    _, _, jx, jq, _, single = _jacobian_parts(q, p, x)
    jac = np.asarray(np.linalg.solve(jx, jq[:, :, None] * np.eye(3)[None]), dtype=np.float64)
    return _out(jac, single)


def inverse_jacobian(
    q: ArrayLike, params: DeltaParameters | None = None, x: ArrayLike | None = None
) -> Array:
    """J^-1 with dq/dt = J^-1 dX/dt [rad/m]: Jq^-1 Jx. Shape (3, 3) or (N, 3, 3)."""
    p = as_params(params)
    _, _, jx, jq, _, single = _jacobian_parts(q, p, x)
    return _out(jx / jq[:, :, None], single)


def jacobian_derivative(
    q: ArrayLike,
    dq: ArrayLike,
    params: DeltaParameters | None = None,
    x: ArrayLike | None = None,
) -> Array:
    """dJ/dt [m/rad/s] along (q, dq), shape (3, 3) or (N, 3, 3); ``dq`` [rad/s] one row or
    one per state.

    Differentiating Jx J = Jq: dJ/dt = Jx^-1 (dJq/dt - dJx/dt J) with
    dn_i/dt = dX/dt - dA_i/dq_i dq_i and
    dJq_ii/dt = dn_i/dt . dA_i/dq_i + n_i . d2A_i/dq_i^2 dq_i.
    """
    p = as_params(params)
    qb, xb, jx, jq, da, single = _jacobian_parts(q, p, x)
    dqb = _rates("dq", dq, qb.shape[0])
    _, _, dda = _geometry(qb, xb, p)
    return _out(_derivative(jx, jq, da, dda, dqb, dq), single)


def _inverse3(a: Array) -> Array:
    """The inverses (N, 3, 3) of N 3 x 3 matrices, their adjugates over their determinants
    (a batched LAPACK solve costs about ten times more on 3 x 3 blocks; the callers have
    checked the matrices away from singular, :func:`_check_singular`)."""
    a00, a01, a02 = a[:, 0, 0], a[:, 0, 1], a[:, 0, 2]
    a10, a11, a12 = a[:, 1, 0], a[:, 1, 1], a[:, 1, 2]
    a20, a21, a22 = a[:, 2, 0], a[:, 2, 1], a[:, 2, 2]
    adj = np.empty_like(a)
    adj[:, 0, 0] = a11 * a22 - a12 * a21
    adj[:, 0, 1] = a02 * a21 - a01 * a22
    adj[:, 0, 2] = a01 * a12 - a02 * a11
    adj[:, 1, 0] = a12 * a20 - a10 * a22
    adj[:, 1, 1] = a00 * a22 - a02 * a20
    adj[:, 1, 2] = a02 * a10 - a00 * a12
    adj[:, 2, 0] = a10 * a21 - a11 * a20
    adj[:, 2, 1] = a01 * a20 - a00 * a21
    adj[:, 2, 2] = a00 * a11 - a01 * a10
    det = a00 * adj[:, 0, 0] + a01 * adj[:, 1, 0] + a02 * adj[:, 2, 0]
    out: Array = adj / det[:, None, None]
    return out


def _derivative(jx: Array, jq: Array, da: Array, dda: Array, dqb: Array, dq: ArrayLike) -> Array:
    """dJ/dt (N, 3, 3) from the Jacobian's parts (:func:`jacobian_derivative`)."""
    with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
        inv = _inverse3(jx)
        jac = inv * jq[:, None, :]
        xdot = np.einsum("nij,nj->ni", jac, dqb)
        dn = xdot[:, None, :] - da * dqb[:, :, None]
        djq = np.einsum("nij,nij->ni", dn, da) + np.einsum("nij,nij->ni", jx, dda) * dqb
        rhs = djq[:, :, None] * np.eye(3)[None] - dn @ jac
        out = inv @ rhs
    return finite_result(out, "dq", dq, "dJ/dt")


def joint_velocity(q: ArrayLike, xdot: ArrayLike, params: DeltaParameters | None = None) -> Array:
    """dq/dt [rad/s] for a platform velocity dX/dt [m/s] (one row or one per state) at q."""
    jinv = inverse_jacobian(q, params)
    jinv_b = jinv[None] if jinv.ndim == 2 else jinv
    out = _velocity(jinv_b, xdot)
    return out[0] if jinv.ndim == 2 else out


def _velocity(jinv_b: Array, xdot: ArrayLike) -> Array:
    xd = _rates("xdot", xdot, jinv_b.shape[0])
    with np.errstate(over="ignore", invalid="ignore"):
        return finite_result(np.einsum("nij,nj->ni", jinv_b, xd), "xdot", xdot, "J^-1 dX/dt")


def _acceleration(
    jinv_b: Array, djac_b: Array, dqb: Array, xdd: Array, dq: ArrayLike, xddot: ArrayLike
) -> Array:
    with np.errstate(over="ignore", invalid="ignore"):
        drift = finite_result(np.einsum("nij,nj->ni", djac_b, dqb), "dq", dq, "dJ/dt dq/dt")
        rhs = finite_result(xdd - drift, "xddot", xddot, "d2X/dt2 - dJ/dt dq/dt")
        return finite_result(np.einsum("nij,nj->ni", jinv_b, rhs), "xddot", xddot, "d2q/dt2")


def joint_rates(
    q: ArrayLike, xdot: ArrayLike, xddot: ArrayLike, params: DeltaParameters | None = None
) -> tuple[Array, Array]:
    """(dq/dt [rad/s], d2q/dt2 [rad/s^2]) of N states (N, 3) at once: :func:`joint_velocity`
    then :func:`joint_acceleration` with the forward kinematics, the geometry and the
    singularity checks of q computed once instead of three times (the same numbers to the
    bit); ``xdot`` [m/s] and ``xddot`` [m/s^2] one row or one per state."""
    p = as_params(params)
    qb, single = _as_batch(q, "q")
    if single:
        dq1 = joint_velocity(q, xdot, p)
        return dq1, joint_acceleration(q, dq1, xddot, p)
    xb = _positions(qb, None, p, single)
    n_i, da, dda = _geometry(qb, xb, p)
    jq = np.einsum("nij,nij->ni", n_i, da)
    _check_singular(qb, jq, n_i, p, single)
    jinv_b = n_i / jq[:, :, None]
    dq = _velocity(jinv_b, xdot)
    n = qb.shape[0]
    dqb, xdd = _rates("dq", dq, n), _rates("xddot", xddot, n)
    djac_b = _derivative(n_i, jq, da, dda, dqb, dqb)
    return dq, _acceleration(jinv_b, djac_b, dqb, xdd, dqb, xddot)


def joint_acceleration(
    q: ArrayLike, dq: ArrayLike, xddot: ArrayLike, params: DeltaParameters | None = None
) -> Array:
    """d2q/dt2 [rad/s^2] = J^-1 (d2X/dt2 - dJ/dt dq/dt) (inverting paper Eq. 11); ``dq``
    [rad/s] and ``xddot`` [m/s^2] one row or one per state."""
    jinv = inverse_jacobian(q, params)
    jinv_b = jinv[None] if jinv.ndim == 2 else jinv
    n = jinv_b.shape[0]
    dqb, xdd = _rates("dq", dq, n), _rates("xddot", xddot, n)
    djac = jacobian_derivative(q, dqb[0] if jinv.ndim == 2 else dqb, params)
    djac_b = djac[None] if djac.ndim == 2 else djac
    out = _acceleration(jinv_b, djac_b, dqb, xdd, dq, xddot)
    return out[0] if jinv.ndim == 2 else out
