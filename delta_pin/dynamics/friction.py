"""Joint friction on the motors (off by default, as in the paper)."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

from ..validation import non_negative, numbers, positive

__all__ = ["Friction"]


@dataclass(frozen=True)
class Friction:
    """Motor friction tau_f = -viscous dq - coulomb tanh(dq / smoothing) [N m].

    viscous [N m s/rad] and coulomb [N m]: one number or three (per motor), >= 0;
    smoothing [rad/s] > 0: the velocity scale of the smooth Coulomb law (it keeps the
    dynamics Lipschitz for the fixed-step schemes); passive_viscous [N m s/rad] >= 0
    damps the passive joints of the full plant (elbows, platform joints).
    """

    viscous: float | tuple[float, float, float] = 0.0
    coulomb: float | tuple[float, float, float] = 0.0
    smoothing: float = 1e-2
    passive_viscous: float = 0.0
    _viscous: tuple[float, ...] = field(init=False, repr=False, compare=False)
    _coulomb: tuple[float, ...] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        for name in ("viscous", "coulomb"):
            arr = numbers(f"friction.{name}", getattr(self, name), 3, minimum=0.0, broadcast=True)
            object.__setattr__(self, f"_{name}", tuple(arr.tolist()))
        positive("friction.smoothing", self.smoothing, "rad/s")
        non_negative("friction.passive_viscous", self.passive_viscous, "N m s/rad")

    @property
    def active(self) -> bool:
        """Whether any coefficient is non-zero."""
        return any(self._viscous) or any(self._coulomb) or self.passive_viscous > 0.0

    def torque(self, dq: Sequence[float]) -> list[float]:
        """The three motor friction torques [N m] at the motor velocities dq [rad/s]
        (Python floats: this runs at every stage of the plants' schemes)."""
        s = self.smoothing
        return [
            -cv * w - cc * math.tanh(w / s)
            for cv, cc, w in zip(self._viscous, self._coulomb, dq, strict=True)
        ]
