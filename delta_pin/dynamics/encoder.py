"""Motor encoders: quantisation and white noise on the measured motor state."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..typing import Array
from ..validation import non_negative, positive_or_none

__all__ = ["Encoder"]


@dataclass
class Encoder:
    """resolution [rad]: the quantisation step of the angles (``None``: exact), e.g.
    2 pi / 2**17 for 17 bits; noise [rad] and velocity_noise [rad/s]: standard
    deviations of Gaussian noise on angles and velocities; ``seed`` makes runs
    repeatable (:meth:`reset` restarts the sequence). Off by default."""

    resolution: float | None = None
    noise: float = 0.0
    velocity_noise: float = 0.0
    seed: int = 0
    _rng: np.random.Generator = field(init=False, repr=False)

    def __post_init__(self) -> None:
        positive_or_none("encoder.resolution", self.resolution, "rad")
        non_negative("encoder.noise", self.noise, "rad")
        non_negative("encoder.velocity_noise", self.velocity_noise, "rad/s")
        self.reset()

    def reset(self) -> None:
        """Restart the noise sequence from ``seed``."""
        self._rng = np.random.default_rng(self.seed)

    def __call__(self, q: Array, dq: Array) -> tuple[Array, Array]:
        """(angles [rad], velocities [rad/s]) as measured from the true q, dq (3,)."""
        qm = q.copy()
        dqm = dq.copy()
        if self.noise > 0.0:
            qm += self._rng.normal(0.0, self.noise, 3)
        if self.velocity_noise > 0.0:
            dqm += self._rng.normal(0.0, self.velocity_noise, 3)
        if self.resolution is not None:
            qm = np.round(qm / self.resolution) * self.resolution
        return qm, dqm
