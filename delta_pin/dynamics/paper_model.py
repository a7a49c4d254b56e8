"""The paper's simplified Delta dynamics (Escorcia-Hernandez et al. 2019, Eqs. 1-12).

No friction; each forearm's inertia neglected and its mass m_fa split half at the elbow,
half on the platform (m_t = m_p + 3 m_fa / 2), which only translates. With J the Jacobian
dX/dt = J dq/dt (the paper's "J_inv"):

    M(q) ddq + C(q, dq) dq + G(q) = tau                                (Eq. 12)
    M = I_aa 1 + J^T M_p J                                             (Eqs. 5, 6, 11)
    C = J^T M_p dJ/dt                    (Eq. 11; the printed Eq. 12 drops the dJ/dt)
    G = m_t g J^T z_hat - m_ra g cos(q)                                (Eqs. 3, 7)

G is the holding torque in our axes (z up, README "Modelling choices"); the paper's
T_Gp = -J^T M_p G is the same physics in its own convention. A payload [kg] carried at
the platform centre adds to m_t (scenario 2).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import cast

import numpy as np
from numpy.typing import ArrayLike

from ..errors import InvalidInputError
from ..robot import kinematics as kin
from ..robot.parameters import DeltaParameters
from ..typing import Array
from ..validation import non_negative

__all__ = ["PaperModel"]

_Z = np.array([0.0, 0.0, 1.0])


class PaperModel:
    """The simplified model of Eqs. 1-12, closed form over :mod:`delta_pin.kinematics`.

    Every method takes one state (arrays of shape (3,)) or a batch ((N, 3)) and an
    optional ``payload`` mass [kg] at the platform centre.
    """

    def __init__(self, params: DeltaParameters | None = None) -> None:
        self.params = DeltaParameters.paper() if params is None else params

    def __repr__(self) -> str:
        return f"PaperModel(params={self.params!r})"

    # ----------------------------------------------------------- helpers

    def _mass(self, payload: float) -> float:
        return self.params.m_t + non_negative("payload", payload, "kg")

    @staticmethod
    def _batch(value: ArrayLike, name: str) -> tuple[Array, bool]:
        arr = np.asarray(value, dtype=float)
        if arr.shape == (3,):
            return arr[None], True
        if arr.ndim == 2 and arr.shape[1] == 3:
            return arr, False
        raise InvalidInputError(name, value, f"expected shape (3,) or (N, 3), got {arr.shape}")

    @staticmethod
    def _finite(arr: Array, name: str) -> None:
        if not np.isfinite(arr).all():
            raise InvalidInputError(name, arr, "must be finite (no NaN or inf)")

    def _same_rows(self, *named: tuple[ArrayLike, str]) -> tuple[list[Array], bool]:
        out, singles = [], []
        for value, name in named:
            arr, single = self._batch(value, name)
            self._finite(arr, name)
            out.append(arr)
            singles.append(single)
        n = out[0].shape[0]
        for arr, (value, name) in zip(out, named, strict=True):
            if arr.shape[0] != n:
                raise InvalidInputError(name, value, f"expected {n} rows like {named[0][1]}")
        return out, all(singles)

    # ----------------------------------------------------------- Eq. 12 terms

    def mass_matrix(self, q: ArrayLike, payload: float = 0.0) -> Array:
        """M(q) = I_aa 1 + J^T M_p J [kg m^2] (Eqs. 5, 6, 12)."""
        (qb,), single = self._same_rows((q, "q"))
        m_t = self._mass(payload)
        jac = kin.jacobian(qb, self.params)
        mm = self.params.I_aa * np.eye(3)[None] + m_t * np.einsum("nki,nkj->nij", jac, jac)
        return mm[0] if single else mm

    def coriolis_matrix(self, q: ArrayLike, dq: ArrayLike, payload: float = 0.0) -> Array:
        """C(q, dq) = J^T M_p dJ/dt [kg m^2/s] (Eq. 12 with the dJ/dt the text drops)."""
        (qb, dqb), single = self._same_rows((q, "q"), (dq, "dq"))
        m_t = self._mass(payload)
        jac = kin.jacobian(qb, self.params)
        djac = kin.jacobian_derivative(qb, dqb, self.params)
        cc = m_t * np.einsum("nki,nkj->nij", jac, djac)
        return cc[0] if single else cc

    def gravity(self, q: ArrayLike, payload: float = 0.0) -> Array:
        """G(q) = m_t g J^T z - m_ra g cos q [N m] (Eqs. 3, 7-9): the holding torque."""
        (qb,), single = self._same_rows((q, "q"))
        p = self.params
        m_t = self._mass(payload)
        jac = kin.jacobian(qb, p)
        gg = m_t * p.g * jac[:, 2, :] - p.m_ra * p.g * np.cos(qb)
        return gg[0] if single else gg

    def inverse_dynamics(
        self, q: ArrayLike, dq: ArrayLike, ddq: ArrayLike, payload: float = 0.0
    ) -> Array:
        """tau = M ddq + C dq + G [N m] (Eq. 12)."""
        (qb, dqb, ddqb), single = self._same_rows((q, "q"), (dq, "dq"), (ddq, "ddq"))
        mm = self.mass_matrix(qb, payload)
        cc = self.coriolis_matrix(qb, dqb, payload)
        gg = self.gravity(qb, payload)
        tau = np.einsum("nij,nj->ni", mm, ddqb) + np.einsum("nij,nj->ni", cc, dqb) + gg
        return tau[0] if single else tau

    def forward_dynamics(
        self, q: ArrayLike, dq: ArrayLike, tau: ArrayLike, payload: float = 0.0
    ) -> Array:
        """ddq = M^-1 (tau - C dq - G) [rad/s^2] (Eq. 12 solved for ddq).

        A single state takes :meth:`forward_floats`.
        """
        (qb, dqb, taub), single = self._same_rows((q, "q"), (dq, "dq"), (tau, "tau"))
        m_t = self._mass(payload)
        if single:
            return np.array(self.forward_floats(qb[0], dqb[0], taub[0], m_t))
        mm = self.mass_matrix(qb, payload)
        cc = self.coriolis_matrix(qb, dqb, payload)
        gg = self.gravity(qb, payload)
        rhs = taub - np.einsum("nij,nj->ni", cc, dqb) - gg
        return np.linalg.solve(mm, rhs[:, :, None])[:, :, 0]

    def forward_floats(
        self, q: Sequence[float], dq: Sequence[float], tau: Sequence[float], m_t: float
    ) -> list[float]:
        """ddq [rad/s^2] of one state on Python floats (the simplified plant's hot loop):
        q [rad], dq [rad/s], tau [N m], three finite values each (not checked); m_t [kg],
        the platform mass, payload included. M = I_aa 1 + m_t J^T J and
        rhs = tau - m_t J^T (dJ dq + g z) + m_ra g cos q, solved by Cramer's rule.
        """
        p = self.params
        # terms_one reads q[0], q[1], q[2] (its annotation says Array; floats are its use)
        jac, djdq, _ = kin.terms_one(cast(Array, q), cast(Array, dq), p)
        (a0, b0, c0), (a1, b1, c1), (a2, b2, c2) = jac  # rows of J; columns a, b, c
        d0, d1, d2 = djdq
        g = p.g
        d2g = d2 + g  # dJ dq + g z: the platform's inertial and gravity load per unit mass
        iaa, mra_g = p.I_aa, p.m_ra * g
        maa = iaa + m_t * (a0 * a0 + a1 * a1 + a2 * a2)
        mbb = iaa + m_t * (b0 * b0 + b1 * b1 + b2 * b2)
        mcc = iaa + m_t * (c0 * c0 + c1 * c1 + c2 * c2)
        mab = m_t * (a0 * b0 + a1 * b1 + a2 * b2)
        mac = m_t * (a0 * c0 + a1 * c1 + a2 * c2)
        mbc = m_t * (b0 * c0 + b1 * c1 + b2 * c2)
        ra = tau[0] - m_t * (a0 * d0 + a1 * d1 + a2 * d2g) + mra_g * math.cos(q[0])
        rb = tau[1] - m_t * (b0 * d0 + b1 * d1 + b2 * d2g) + mra_g * math.cos(q[1])
        rc = tau[2] - m_t * (c0 * d0 + c1 * d1 + c2 * d2g) + mra_g * math.cos(q[2])
        return kin._solve3([[maa, mab, mac], [mab, mbb, mbc], [mac, mbc, mcc]], [ra, rb, rc])
