"""The joint reference of Cartesian samples: q = IK(X), dq/dt and d2q/dt2 chain by chain
(:func:`joint_reference`; why chain by chain: docs/kinematics.md)."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from ..typing import Array
from ..validation import finite_result
from .jacobians import _check_singular, _rates
from .parameters import DeltaParameters, as_params
from .positions import _as_batch, _out, chain_axes, inverse_kinematics

__all__ = ["joint_reference"]


def joint_reference(
    x: ArrayLike, xdot: ArrayLike, xddot: ArrayLike, params: DeltaParameters | None = None
) -> tuple[Array, Array, Array]:
    """(q [rad], dq/dt [rad/s], d2q/dt2 [rad/s^2]) at platform positions X [m] moving with
    dX/dt [m/s] and d2X/dt2 [m/s^2]: (3,) each for one point, else (N, 3); ``xdot`` and
    ``xddot`` one row or one per point.

    q is :func:`~delta_pin.robot.positions.inverse_kinematics`'s. Chain by chain, at the
    given X, with n_i = X + Rp u_i - A_i(q_i) and dA_i = dA_i/dq_i:
    n_i . dX/dt = (n_i . dA_i) dq_i/dt (Eq. 3-4), and once more differentiated (Eq. 11)

        (n_i . dA_i) d2q_i/dt2 = n_i . d2X/dt2 + |dX/dt - dA_i dq_i/dt|^2
                                 - (n_i . d2A_i/dq_i^2) (dq_i/dt)^2:

    :func:`~delta_pin.robot.jacobians.joint_rates`' J^-1 dX/dt and
    J^-1 (d2X/dt2 - dJ/dt dq/dt) at IK(X). Raises what inverse_kinematics raises, an
    :class:`~delta_pin.errors.InvalidInputError` for rates of the wrong shape or so large
    that a result overflows (naming the rate), and
    :class:`~delta_pin.errors.SingularityError` at the Jacobians' thresholds."""
    p = as_params(params)
    xb, single = _as_batch(x, "x")
    qb = inverse_kinematics(xb, p)
    n = xb.shape[0]
    vb, ab = _rates("xdot", xdot, n), _rates("xddot", xddot, n)
    u, _ = chain_axes()
    big_l = p.L
    s, c = np.sin(qb), np.cos(qb)
    ni = xb[:, None, :] + (p.Rp - p.Rb - big_l * c)[:, :, None] * u[None]
    ni[:, :, 2] += big_l * s
    radial = ni[:, :, 0] * u[None, :, 0] + ni[:, :, 1] * u[None, :, 1]  # n_i . u_i
    jq = -big_l * s * radial - big_l * c * ni[:, :, 2]  # n_i . dA_i
    _check_singular(qb, jq, ni, p, single)
    with np.errstate(over="ignore", invalid="ignore"):
        dq = finite_result(np.einsum("nij,nj->ni", ni, vb) / jq, "xdot", xdot, "dq/dt")
        # e_i = dX/dt - dA_i dq_i/dt with dA_i = (-L s u_i, -L c); u_i has no z
        e = vb[:, None, :] + (big_l * s * dq)[:, :, None] * u[None]
        e[:, :, 2] = vb[:, None, 2] + big_l * c * dq
        curv = big_l * (s * ni[:, :, 2] - c * radial)  # n_i . d2A_i/dq_i^2
        drift = (np.einsum("nij,nij->ni", e, e) - curv * dq * dq) / jq
        finite_result(drift, "xdot", xdot, "d2q/dt2 (its velocity term)")
        ddq = np.einsum("nij,nj->ni", ni, ab) / jq + drift
        finite_result(ddq, "xddot", xddot, "d2q/dt2")
    return _out(qb, single), _out(dq, single), _out(ddq, single)
