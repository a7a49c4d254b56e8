"""The paper's simplified Delta dynamics (Escorcia-Hernandez et al. 2019, Eqs. 1-12).

No friction; each forearm's inertia neglected and its mass m_fa split half at the elbow,
half on the platform (m_t = m_p + 3 m_fa / 2), which only translates. With J the Jacobian
dX/dt = J dq/dt (the paper's "J_inv"):

    M(q) ddq + C(q, dq) dq + G(q) = tau                                (Eq. 12)
    M = I_aa 1 + J^T M_p J                                             (Eqs. 5, 6, 11)
    C = J^T M_p dJ/dt                    (Eq. 11; the printed Eq. 12 drops the dJ/dt)
    G = m_t g J^T z_hat - m_ra g cos(q)                                (Eqs. 3, 7)

G is the holding torque in our axes (z up, docs/model.md, "Modelling choices"); the paper's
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
from ..validation import _floats as _reals
from ..validation import non_negative, rows

__all__ = ["PaperModel"]

_Z = np.array([0.0, 0.0, 1.0])
_UNITS = {"q": "rad", "dq": "rad/s", "ddq": "rad/s^2", "tau": "N m"}


class PaperModel:
    """The simplified model of Eqs. 1-12, closed form over :mod:`delta_pin.kinematics`.

    Every method takes one state (arrays of shape (3,)) or a batch ((N, 3)) and an
    optional ``payload`` mass [kg] at the platform centre. Inputs must be finite
    (:class:`InvalidInputError`); a finite input whose result overflows raises
    :class:`InvalidInputError` too, never returns inf or NaN. One state takes a lean
    path on Python floats (same mathematics, tests/dynamics/test_dynamics.py checks it equal).
    """

    def __init__(self, params: DeltaParameters | None = None) -> None:
        self.params = DeltaParameters.paper() if params is None else params
        # the last one-state kinematics: (q, dq, J, dJ/dt dq), shared by consecutive calls
        self._last: tuple[list[float], list[float], list[list[float]], list[float]] | None = None

    def __repr__(self) -> str:
        return f"PaperModel(params={self.params!r})"

    # ----------------------------------------------------------- helpers

    def _mass(self, payload: float) -> float:
        if type(payload) is float and 0.0 <= payload < math.inf:  # the common case, fast
            return self.params.m_t + payload
        return self.params.m_t + non_negative("payload", payload, "kg")

    @staticmethod
    def _batch(value: ArrayLike, name: str) -> tuple[Array, bool]:
        """One state (3,) or a batch (N, 3) of finite real numbers, as (batch, single)."""
        unit = _UNITS.get(name, "")
        return rows(name, value, 3, unit)

    def _same_rows(self, *named: tuple[ArrayLike, str]) -> tuple[list[Array], bool]:
        out, singles = [], []
        for value, name in named:
            arr, single = self._batch(value, name)
            out.append(arr)
            singles.append(single)
        n = out[0].shape[0]
        for arr, (value, name) in zip(out, named, strict=True):
            if arr.shape[0] != n:
                raise InvalidInputError(name, value, f"expected {n} rows like {named[0][1]}")
        return out, all(singles)

    @staticmethod
    def _checked(out: Array, names: str, *values: ArrayLike) -> Array:
        """``out`` if finite, else :class:`InvalidInputError` naming the inputs."""
        if not np.isfinite(out).all():
            raise InvalidInputError(
                names,
                np.concatenate([np.ravel(np.asarray(v, dtype=float)) for v in values]),
                "too large for finite dynamics (the result overflows)",
            )
        return out

    @staticmethod
    def _floats(value: ArrayLike, name: str) -> list[float] | None:
        """One state's three finite floats, or ``None`` when ``value`` is not three real
        numbers of shape (3,): the batch path then says what is wrong."""
        if type(value) is np.ndarray:
            arr = value
        else:
            try:
                arr = np.asarray(value)
            except (TypeError, ValueError):  # a ragged list
                return None
        if arr.shape != (3,):
            return None
        if arr.dtype.kind not in "biuf":
            try:  # Python objects (Fractions, ints beyond int64), checked as the batch path
                arr = _reals(arr)
            except (TypeError, ValueError, OverflowError):
                return None
        out: list[float] = arr.astype(float, copy=False).tolist()
        if not (math.isfinite(out[0]) and math.isfinite(out[1]) and math.isfinite(out[2])):
            raise InvalidInputError(name, value, "must be finite (no NaN or inf)")
        return out

    def _terms(self, q: list[float], dq: list[float]) -> tuple[list[list[float]], list[float]]:
        """(J rows, dJ/dt dq) of one state, reused when the state repeats."""
        last = self._last
        if last is not None and last[0] == q and last[1] == dq:
            return last[2], last[3]
        jac, djdq, _ = kin.terms_one(cast(Array, q), cast(Array, dq), self.params)
        self._last = (q, dq, jac, djdq)
        return jac, djdq

    def _jacobian_one(self, q: list[float]) -> list[list[float]]:
        last = self._last
        if last is not None and last[0] == q:
            return last[2]
        return self._terms(q, [0.0, 0.0, 0.0])[0]

    def _mass_one(self, jac: list[list[float]], m_t: float) -> list[list[float]]:
        iaa = self.params.I_aa
        (a0, b0, c0), (a1, b1, c1), (a2, b2, c2) = jac
        mab = m_t * (a0 * b0 + a1 * b1 + a2 * b2)
        mac = m_t * (a0 * c0 + a1 * c1 + a2 * c2)
        mbc = m_t * (b0 * c0 + b1 * c1 + b2 * c2)
        return [
            [iaa + m_t * (a0 * a0 + a1 * a1 + a2 * a2), mab, mac],
            [mab, iaa + m_t * (b0 * b0 + b1 * b1 + b2 * b2), mbc],
            [mac, mbc, iaa + m_t * (c0 * c0 + c1 * c1 + c2 * c2)],
        ]

    def _load_one(
        self, q: list[float], jac: list[list[float]], djdq: list[float], m_t: float
    ) -> list[float]:
        """C dq + G of one state: m_t J^T (dJ/dt dq + g z) - m_ra g cos q [N m]."""
        p = self.params
        d0, d1, d2 = djdq
        d2g = d2 + p.g
        mra_g = p.m_ra * p.g
        (a0, b0, c0), (a1, b1, c1), (a2, b2, c2) = jac
        return [
            m_t * (a0 * d0 + a1 * d1 + a2 * d2g) - mra_g * math.cos(q[0]),
            m_t * (b0 * d0 + b1 * d1 + b2 * d2g) - mra_g * math.cos(q[1]),
            m_t * (c0 * d0 + c1 * d1 + c2 * d2g) - mra_g * math.cos(q[2]),
        ]

    # ----------------------------------------------------------- Eq. 12 terms

    def mass_matrix(self, q: ArrayLike, payload: float = 0.0) -> Array:
        """M(q) = I_aa 1 + J^T M_p J [kg m^2] (Eqs. 5, 6, 12)."""
        qf = self._floats(q, "q")
        if qf is not None:
            m_t = self._mass(payload)
            mm1 = self._mass_one(self._jacobian_one(qf), m_t)
            if not math.isfinite(sum(mm1[0]) + sum(mm1[1]) + sum(mm1[2])):
                self._checked(np.array(mm1), "q, payload", q, [payload])
            return np.array(mm1)
        with np.errstate(all="ignore"):  # an overflow is refused by _checked
            (qb,), single = self._same_rows((q, "q"))
            m_t = self._mass(payload)
            jac = kin.jacobian(qb, self.params)
            mm = self.params.I_aa * np.eye(3)[None] + m_t * np.einsum("nki,nkj->nij", jac, jac)
            return self._checked(mm[0] if single else mm, "q, payload", q, [payload])

    def coriolis_matrix(self, q: ArrayLike, dq: ArrayLike, payload: float = 0.0) -> Array:
        """C(q, dq) = J^T M_p dJ/dt [kg m^2/s] (Eq. 12 with the dJ/dt the text drops)."""
        with np.errstate(all="ignore"):  # an overflow is refused by _checked
            (qb, dqb), single = self._same_rows((q, "q"), (dq, "dq"))
            m_t = self._mass(payload)
            jac = kin.jacobian(qb, self.params)
            djac = kin.jacobian_derivative(qb, dqb, self.params)
            cc = m_t * np.einsum("nki,nkj->nij", jac, djac)
            return self._checked(cc[0] if single else cc, "q, dq, payload", q, dq, [payload])

    def gravity(self, q: ArrayLike, payload: float = 0.0) -> Array:
        """G(q) = m_t g J^T z - m_ra g cos q [N m] (Eqs. 3, 7-9): the holding torque."""
        qf = self._floats(q, "q")
        if qf is not None:
            m_t = self._mass(payload)
            gg1 = self._load_one(qf, self._jacobian_one(qf), [0.0, 0.0, 0.0], m_t)
            if not math.isfinite(gg1[0] + gg1[1] + gg1[2]):
                self._checked(np.array(gg1), "q, payload", q, [payload])
            return np.array(gg1)
        with np.errstate(all="ignore"):  # an overflow is refused by _checked
            (qb,), single = self._same_rows((q, "q"))
            p = self.params
            m_t = self._mass(payload)
            jac = kin.jacobian(qb, p)
            gg = m_t * p.g * jac[:, 2, :] - p.m_ra * p.g * np.cos(qb)
            return self._checked(gg[0] if single else gg, "q, payload", q, [payload])

    def inverse_dynamics(
        self, q: ArrayLike, dq: ArrayLike, ddq: ArrayLike, payload: float = 0.0
    ) -> Array:
        """tau = M ddq + C dq + G [N m] (Eq. 12)."""
        qf, dqf, ddqf = self._floats(q, "q"), self._floats(dq, "dq"), self._floats(ddq, "ddq")
        if qf is not None and dqf is not None and ddqf is not None:
            m_t = self._mass(payload)
            jac, djdq = self._terms(qf, dqf)
            mm1 = self._mass_one(jac, m_t)
            load = self._load_one(qf, jac, djdq, m_t)
            x, y, z = ddqf
            tau1 = [load[i] + (mm1[i][0] * x + mm1[i][1] * y + mm1[i][2] * z) for i in range(3)]
            if not math.isfinite(tau1[0] + tau1[1] + tau1[2]):
                self._checked(np.array(tau1), "q, dq, ddq", q, dq, ddq)
            return np.array(tau1)
        with np.errstate(all="ignore"):  # an overflow is refused by _checked
            (qb, dqb, ddqb), single = self._same_rows((q, "q"), (dq, "dq"), (ddq, "ddq"))
            mm = self.mass_matrix(qb, payload)
            cc = self.coriolis_matrix(qb, dqb, payload)
            gg = self.gravity(qb, payload)
            tau = np.einsum("nij,nj->ni", mm, ddqb) + np.einsum("nij,nj->ni", cc, dqb) + gg
            return self._checked(tau[0] if single else tau, "q, dq, ddq", q, dq, ddq)

    def forward_dynamics(
        self, q: ArrayLike, dq: ArrayLike, tau: ArrayLike, payload: float = 0.0
    ) -> Array:
        """ddq = M^-1 (tau - C dq - G) [rad/s^2] (Eq. 12 solved for ddq).

        A single state takes :meth:`forward_floats`.
        """
        with np.errstate(all="ignore"):  # an overflow is refused by _checked
            (qb, dqb, taub), single = self._same_rows((q, "q"), (dq, "dq"), (tau, "tau"))
            m_t = self._mass(payload)
            if single:
                ddq1 = np.array(
                    self.forward_floats(qb[0].tolist(), dqb[0].tolist(), taub[0].tolist(), m_t)
                )
                return self._checked(ddq1, "q, dq, tau", q, dq, tau)
            mm = self.mass_matrix(qb, payload)
            cc = self.coriolis_matrix(qb, dqb, payload)
            gg = self.gravity(qb, payload)
            rhs = taub - np.einsum("nij,nj->ni", cc, dqb) - gg
            return self._checked(
                np.linalg.solve(mm, rhs[:, :, None])[:, :, 0], "q, dq, tau", q, dq, tau
            )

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
