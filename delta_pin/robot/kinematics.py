"""Closed-form kinematics of the Delta (Clavel; R. L. Williams II, "The Delta
Parallel Robot: Kinematics Solutions").

Conventions (README, "Modelling choices"): base frame at the centre of the base triangle, z up,
platform below (z < 0). Chain i = 1, 2, 3 at azimuth 0, 120, 240 degrees with
radial unit vector u_i. Actuated angle q_i = 0 with arm i horizontal pointing
outwards, positive when it swings down. The elbow is

    A_i = (Rb + L cos q_i) u_i - L sin q_i z,

the platform ball point is P_i = X + Rp u_i, and each chain closes with
|A_i - P_i| = l.

Every function accepts one point, shape (3,), or a batch, shape (N, 3), and
returns the matching shape. ``params=None`` means the paper's robot.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import (
    AssemblyError,
    InvalidInputError,
    SingularityError,
    UnreachablePoseError,
)
from ..typing import Array
from ..validation import rows
from .kinematics_one import SINGULAR_TOL, forward_kinematics_one, terms_one
from .kinematics_one import _solve3 as _solve3  # used by dynamics.paper_model
from .naming import AZIMUTHS
from .parameters import DeltaParameters

__all__ = [
    "AZIMUTHS",
    "chain_axes",
    "elbow_positions",
    "ball_positions",
    "inverse_kinematics",
    "forward_kinematics",
    "jacobian",
    "inverse_jacobian",
    "jacobian_derivative",
    "joint_velocity",
    "joint_acceleration",
    "reachability",
    "is_reachable",
    "sample_workspace",
    "singularity_measures",
    "SingularityMeasures",
    "terms_one",
    "forward_kinematics_one",
]

_Z = np.array([0.0, 0.0, 1.0])

_PAPER = DeltaParameters.paper()  # immutable: the default robot, validated once


def _params(params: DeltaParameters | None) -> DeltaParameters:
    return _PAPER if params is None else params


def _make_axes() -> tuple[Array, Array]:
    c, s = np.cos(AZIMUTHS), np.sin(AZIMUTHS)
    u = np.stack([c, s, np.zeros(3)], axis=1)
    v = np.stack([-s, c, np.zeros(3)], axis=1)
    u.flags.writeable = False
    v.flags.writeable = False
    return u, v


_AXES = _make_axes()
_ZERO3 = np.zeros(3)
_ZERO3.flags.writeable = False


def chain_axes() -> tuple[Array, Array]:
    """Radial unit vectors u_i and tangent unit vectors v_i = z x u_i, each (3, 3), row i
    (read-only arrays)."""
    return _AXES


def _as_batch(value: ArrayLike, name: str) -> tuple[Array, bool]:
    return rows(name, value, 3)


def _out(arr: Array, single: bool) -> Array:
    return arr[0] if single else arr


def elbow_positions(q: ArrayLike, params: DeltaParameters | None = None) -> Array:
    """Elbow points A_i [m] for actuated angles q [rad]: shape (3, 3) or (N, 3, 3), row i."""
    p = _params(params)
    qb, single = _as_batch(q, "q")
    u, _ = chain_axes()
    radial = p.Rb + p.L * np.cos(qb)  # (N, 3)
    a = radial[:, :, None] * u[None] - (p.L * np.sin(qb))[:, :, None] * _Z
    return _out(a, single)


def ball_positions(x: ArrayLike, params: DeltaParameters | None = None) -> Array:
    """Platform ball points P_i = X + Rp u_i [m]: shape (3, 3) or (N, 3, 3), row i."""
    p = _params(params)
    xb, single = _as_batch(x, "x")
    u, _ = chain_axes()
    return _out(xb[:, None, :] + p.Rp * u[None], single)


def _ik_coefficients(xb: Array, p: DeltaParameters) -> tuple[Array, Array, Array]:
    """Coefficients of A cos q + B sin q + C = 0 per chain, each (N, 3)."""
    u, v = chain_axes()
    xi = xb @ u.T  # X . u_i
    yi = xb @ v.T  # X . v_i
    z = xb[:, 2:3]
    a = p.Rb - p.Rp - xi
    big_a = 2.0 * a * p.L
    big_b = 2.0 * z * p.L * np.ones_like(a)
    big_c = a**2 + p.L**2 + yi**2 + z**2 - p.l**2
    return big_a, big_b, big_c


def reachability(x: ArrayLike, params: DeltaParameters | None = None) -> Array:
    """Reachability margin of each chain, |C| / sqrt(A^2 + B^2) - 1 (< 0 inside).

    Shape (3,) or (N, 3). Zero on the workspace boundary (an arm aligned with its
    forearm); positive where chain i cannot reach.
    """
    p = _params(params)
    xb, single = _as_batch(x, "x")
    big_a, big_b, big_c = _ik_coefficients(xb, p)
    return _out(np.abs(big_c) / np.hypot(big_a, big_b) - 1.0, single)


def is_reachable(
    x: ArrayLike,
    params: DeltaParameters | None = None,
    margin: float = 0.0,
    joint_margin: float = 0.0,
) -> NDArray[np.bool_] | bool:
    """Whether the robot reaches X [m] in its working assembly mode.

    True when every chain reaches X with reachability margin ``margin`` (see
    :func:`reachability`), the IK angles lie within [q_min + joint_margin,
    q_max - joint_margin], and the forward kinematics returns X (the platform is
    below the plane of the three sphere centres, the robot's assembly mode).
    """
    p = _params(params)
    xb, single = _as_batch(x, "x")
    ok = (reachability(xb, p) <= -margin).all(axis=1) & (xb[:, 2] < 0.0)
    if ok.any():
        q = inverse_kinematics(xb[ok], p)
        inside = ((q >= p.q_min + joint_margin) & (q <= p.q_max - joint_margin)).all(axis=1)
        try:
            same = np.linalg.norm(forward_kinematics(q, p) - xb[ok], axis=1) < 1e-9
        except AssemblyError:  # pragma: no cover - IK solutions always assemble
            same = np.zeros(len(q), dtype=bool)
        ok[np.flatnonzero(ok)] = inside & same
    return bool(ok[0]) if single else ok


def inverse_kinematics(x: ArrayLike, params: DeltaParameters | None = None) -> Array:
    """Actuated angles q [rad] that put the platform centre at X [m].

    Each chain solves A cos q + B sin q + C = 0 in closed form and takes the
    elbow-out branch (q = 0 with arms horizontal at the home pose). Raises
    :class:`UnreachablePoseError` with the point and the first failing chain.
    """
    p = _params(params)
    xb, single = _as_batch(x, "x")
    big_a, big_b, big_c = _ik_coefficients(xb, p)
    radius = np.hypot(big_a, big_b)
    ratio = -big_c / radius
    above = xb[:, 2] >= 0.0
    bad = (np.abs(ratio) > 1.0 + 1e-12) | above[:, None]
    if bad.any():
        k, chain = np.argwhere(bad)[0]
        detail = (
            "the platform must hang below the base (z < 0)"
            if above[k]
            else f"distance to the shoulder exceeds L + l (margin {abs(ratio[k, chain]) - 1:.3e})"
        )
        raise UnreachablePoseError(xb[k], int(chain) + 1, None if single else int(k), detail)
    q = np.arctan2(big_b, big_a) + np.arccos(np.clip(ratio, -1.0, 1.0))
    q = (q + np.pi) % (2.0 * np.pi) - np.pi
    return _out(q, single)


def forward_kinematics(q: ArrayLike, params: DeltaParameters | None = None) -> Array:
    """Platform centre X [m] for actuated angles q [rad] (three spheres' intersection).

    Of the two intersections the one below (lower z) is the assembly mode of the
    robot. Raises :class:`AssemblyError` if the spheres do not meet.
    """
    p = _params(params)
    qb, single = _as_batch(q, "q")
    if single:  # the lean float path: same mathematics, no batch overhead
        return np.array(terms_one(qb[0], _ZERO3, p, with_jacobian=False)[2])
    u, _ = chain_axes()
    centres = elbow_positions(qb, p) - p.Rp * u[None]  # (N, 3, 3)
    c1, c2, c3 = centres[:, 0], centres[:, 1], centres[:, 2]
    d12 = c2 - c1
    d = np.linalg.norm(d12, axis=1)
    ex = d12 / d[:, None]
    d13 = c3 - c1
    i = np.einsum("ij,ij->i", ex, d13)
    ey_raw = d13 - i[:, None] * ex
    j = np.linalg.norm(ey_raw, axis=1)
    if (j < 1e-12).any():
        k = int(np.argmax(j < 1e-12))
        raise AssemblyError(qb[k], "the three sphere centres are collinear", None if single else k)
    ey = ey_raw / j[:, None]
    ez = np.cross(ex, ey)
    xs = 0.5 * d
    ys = (i**2 + j**2 - 2.0 * i * xs) / (2.0 * j)
    h2 = p.l**2 - xs**2 - ys**2
    if (h2 < 0.0).any():
        k = int(np.argmax(h2 < 0.0))
        raise AssemblyError(
            qb[k], f"the forearms cannot meet (gap {np.sqrt(-h2[k]):.3e} m)", None if single else k
        )
    base = c1 + xs[:, None] * ex + ys[:, None] * ey
    sign = -np.sign(ez[:, 2])
    sign[sign == 0.0] = -1.0
    x = base + (sign * np.sqrt(h2))[:, None] * ez
    return _out(x, single)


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


def singularity_measures(
    q: ArrayLike, params: DeltaParameters | None = None, x: ArrayLike | None = None
) -> SingularityMeasures:
    """The serial and parallel singularity measures at q (X from FK unless given)."""
    p = _params(params)
    qb, single = _as_batch(q, "q")
    xb = _as_batch(forward_kinematics(qb, p) if x is None else x, "x")[0]
    n, da, _ = _geometry(qb, xb, p)
    serial = np.abs(np.einsum("nij,nij->ni", n, da)) / (p.l * p.L)
    parallel = np.abs(np.linalg.det(n)) / p.l**3
    if single:
        return SingularityMeasures(serial[0], parallel[0])
    return SingularityMeasures(serial, parallel)


def _check_singular(qb: Array, jq: Array, jx: Array, p: DeltaParameters, single: bool) -> None:
    serial = np.abs(jq) / (p.l * p.L)
    parallel = np.abs(np.linalg.det(jx)) / p.l**3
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
    if x is None:
        xb = forward_kinematics(qb, p)
        xb = xb[None] if xb.ndim == 1 else xb
    else:
        xb, _ = _as_batch(x, "x")
    n, da, dda = _geometry(qb, xb, p)
    jx = n  # rows n_i^T: Jx Xdot = Jq qdot
    jq = np.einsum("nij,nij->ni", n, da)
    _check_singular(qb, jq, jx, p, single)
    return qb, xb, jx, jq, da, single


def jacobian(
    q: ArrayLike, params: DeltaParameters | None = None, x: ArrayLike | None = None
) -> Array:
    """J(q) with dX/dt = J dq/dt [m/rad], shape (3, 3) or (N, 3, 3).

    This is the paper's "J_inv" (Eq. 3-4, 11). From n_i . (dX/dt - dA_i/dq_i dq_i/dt) = 0,
    J = Jx^-1 Jq with Jx rows n_i = P_i - A_i and Jq = diag(n_i . dA_i/dq_i).
    Raises :class:`SingularityError` near a serial or parallel singularity.
    ``x`` (the platform position for these q) skips the FK when already known.
    """
    p = _params(params)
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
    p = _params(params)
    _, _, jx, jq, _, single = _jacobian_parts(q, p, x)
    return _out(jx / jq[:, :, None], single)


def jacobian_derivative(
    q: ArrayLike,
    dq: ArrayLike,
    params: DeltaParameters | None = None,
    x: ArrayLike | None = None,
) -> Array:
    """dJ/dt [m/rad/s] along (q, dq), shape (3, 3) or (N, 3, 3).

    Differentiating Jx J = Jq: dJ/dt = Jx^-1 (dJq/dt - dJx/dt J) with
    dn_i/dt = dX/dt - dA_i/dq_i dq_i and
    dJq_ii/dt = dn_i/dt . dA_i/dq_i + n_i . d2A_i/dq_i^2 dq_i.
    """
    p = _params(params)
    qb, xb, jx, jq, da, single = _jacobian_parts(q, p, x)
    dqb, _ = _as_batch(dq, "dq")
    if dqb.shape[0] != qb.shape[0]:
        raise InvalidInputError("dq", dq, f"expected {qb.shape[0]} rows like q")
    _, _, dda = _geometry(qb, xb, p)
    jac = np.linalg.solve(jx, jq[:, :, None] * np.eye(3)[None])
    xdot = np.einsum("nij,nj->ni", jac, dqb)
    dn = xdot[:, None, :] - da * dqb[:, :, None]
    djq = np.einsum("nij,nij->ni", dn, da) + np.einsum("nij,nij->ni", jx, dda) * dqb
    rhs = djq[:, :, None] * np.eye(3)[None] - dn @ jac
    return _out(np.linalg.solve(jx, rhs), single)


def joint_velocity(q: ArrayLike, xdot: ArrayLike, params: DeltaParameters | None = None) -> Array:
    """dq/dt [rad/s] for a platform velocity dX/dt [m/s] at q."""
    xd, _ = _as_batch(xdot, "xdot")
    jinv = inverse_jacobian(q, params)
    jinv_b = jinv[None] if jinv.ndim == 2 else jinv
    out = np.einsum("nij,nj->ni", jinv_b, xd)
    return out[0] if jinv.ndim == 2 else out


def joint_acceleration(
    q: ArrayLike, dq: ArrayLike, xddot: ArrayLike, params: DeltaParameters | None = None
) -> Array:
    """d2q/dt2 [rad/s^2] = J^-1 (d2X/dt2 - dJ/dt dq/dt) (inverting paper Eq. 11)."""
    xdd, _ = _as_batch(xddot, "xddot")
    dqb, _ = _as_batch(dq, "dq")
    jinv = inverse_jacobian(q, params)
    djac = jacobian_derivative(q, dq, params)
    jinv_b = jinv[None] if jinv.ndim == 2 else jinv
    djac_b = djac[None] if djac.ndim == 2 else djac
    rhs = xdd - np.einsum("nij,nj->ni", djac_b, dqb)
    out = np.einsum("nij,nj->ni", jinv_b, rhs)
    return out[0] if jinv.ndim == 2 else out


def sample_workspace(
    n: int,
    params: DeltaParameters | None = None,
    seed: int | np.random.Generator | None = 0,
    margin: float = 0.05,
    min_measure: float = 0.05,
) -> Array:
    """n platform positions [m] drawn uniformly in the reachable workspace, shape (n, 3).

    Rejection sampling in the bounding box of the workspace; a point is kept when
    :func:`is_reachable` holds with reachability margin ``margin`` (joint range and
    assembly mode included) and both singularity measures exceed ``min_measure``
    (well-conditioned points).
    """
    if n < 0:
        raise InvalidInputError("n", n, "must be >= 0")
    p = _params(params)
    rng = seed if isinstance(seed, np.random.Generator) else np.random.default_rng(seed)
    reach = p.L + p.l
    lo = np.array([-reach, -reach, -reach])
    hi = np.array([reach, reach, -1e-3])
    out: list[Array] = []
    count = 0
    while count < n:
        cand = rng.uniform(lo, hi, size=(max(4 * (n - count), 64), 3))
        cand = cand[is_reachable(cand, p, margin=margin)]
        if len(cand):
            q = inverse_kinematics(cand, p)
            m = singularity_measures(q, p, x=cand)
            cand = cand[(m.serial > min_measure).all(axis=1) & (m.parallel > min_measure)]
        out.append(cand)
        count += len(cand)
    return np.concatenate(out)[:n] if n else np.zeros((0, 3))
