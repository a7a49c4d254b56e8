"""A PID baseline with an anti-windup clamp (not in the paper's comparison).

The paper (Section IV) remarks that a PD cannot remove the static error due to
gravity "unless ... [one] add[s] an integral action at the PD controller"; this
is that controller, to compare the network of Eq. 13 against the classical fix.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from .base import Array, Controller, gain_vector, raise_not_finite, real_number
from .pd import KD_PAPER, KP_PAPER

__all__ = ["PID", "KI_DEFAULT", "INTEGRAL_LIMIT_DEFAULT"]

#: Default integral gain [N m/(rad s)]: Kp^2 / (4 Kd) with Table III's Kp, Kd.
#: With an inertia M small against Kd^2 / Kp (the Delta: M < 0.2 kg m^2 vs 3.8),
#: the closed loop M s^3 + Kd s^2 + Kp s + Ki has one fast pole near -Kd/M and a
#: pair near the roots of Kd s^2 + Kp s + Ki, which this Ki makes a double pole
#: at -Kp / (2 Kd) = -8.3 rad/s: the static error decays without overshoot in
#: about 0.5 s, and Routh's condition Kd Kp > M Ki holds with a wide margin.
KI_DEFAULT = KP_PAPER**2 / (4.0 * KD_PAPER)
#: Default bound on the integral torque |Ki int e dt| [N m]: about 7 times the
#: 1.4 N m of gravity on the unloaded robot, enough for the 1 kg payload of the
#: paper's scenario 2, small enough to limit windup after a long saturation.
INTEGRAL_LIMIT_DEFAULT = 10.0


class PID(Controller):
    """tau = Kp e + Kd de + I, with I = clamp(I + Ki e dt, -limit, limit).

    Args:
        kp: proportional gain [N m/rad], scalar or 3 values. Default 1045 (Table III).
        kd: derivative gain [N m s/rad], scalar or 3 values. Default 63 (Table III).
        ki: integral gain [N m/(rad s)], scalar or 3 values. Default
            :data:`KI_DEFAULT` = Kp^2/(4 Kd) = 4333 (a critically damped pair of
            slow poles at -8.3 rad/s, see the constant). ``0`` gives a PD.
        dt: control period [s] (the time between two calls of :meth:`step`),
            > 0. Default 1e-3 (1 kHz).
        integral_limit: anti-windup clamp: the integral torque I [N m] is kept in
            [-limit, limit] per joint (scalar or 3 values, > 0). ``None`` disables
            the clamp. Default :data:`INTEGRAL_LIMIT_DEFAULT` = 10 N m.

    The integral is a backward-Euler (right rectangle) sum: each call adds
    Ki e(t) dt, then clamps, then uses it, so the current error already counts.
    Clamping the integrator state itself (not only its output) is what stops the
    windup. ``terms`` = {"feedback": Kp e + Kd de, "integral": I}.
    """

    name = "pid"
    term_names = ("feedback", "integral")

    def __init__(
        self,
        kp: Any = KP_PAPER,
        kd: Any = KD_PAPER,
        ki: Any = KI_DEFAULT,
        dt: float = 1e-3,
        integral_limit: Any = INTEGRAL_LIMIT_DEFAULT,
    ) -> None:
        self.kp: Array = gain_vector("kp", kp)
        self.kd: Array = gain_vector("kd", kd)
        self.ki: Array = gain_vector("ki", ki)
        self.dt: float = real_number("dt", dt, low=0.0, low_open=True)
        self.integral_limit: Array | None = (
            None
            if integral_limit is None
            else gain_vector("integral_limit", integral_limit, positive=True)
        )
        self._ki_dt = self.ki * self.dt
        self._limit = self.integral_limit
        self._neg_limit = None if self._limit is None else -self._limit
        self._integral = np.zeros(3)
        super().__init__()

    @property
    def integral(self) -> Array:
        """The integral torque I [N m] after the last step (a copy), shape (3,)."""
        return self._integral.copy()

    def reset(self) -> None:
        """Zero the integral (and the terms)."""
        super().reset()
        self._integral = np.zeros(3)

    def step(
        self,
        t: float,
        q: Array,
        dq: Array,
        q_d: Array,
        dq_d: Array,
        ddq_d: Array,
    ) -> Array:
        """tau = Kp e + Kd de + I [N m], after I += Ki e dt and the clamp; shape (3,)."""
        e = q_d - q
        de = dq_d - dq
        feedback = self.kp * e + self.kd * de
        integral = self._integral + self._ki_dt * e  # a new array: terms keep the old one
        if not math.isfinite(integral.sum()):  # keep NaN and inf out of the integral
            raise_not_finite(("q", "q_d"), (q, q_d))
        if self._limit is not None:
            integral.clip(self._neg_limit, self._limit, out=integral)
        self._integral = integral
        self._terms = {"feedback": feedback, "integral": integral}
        return feedback + integral

    def _describe(self) -> str:
        limit = None if self.integral_limit is None else self.integral_limit.tolist()
        return (
            f"kp={self.kp.tolist()}, kd={self.kd.tolist()}, ki={self.ki.tolist()}, "
            f"dt={self.dt}, integral_limit={limit}"
        )
