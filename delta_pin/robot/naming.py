"""The Delta's layout and names: three chains of two rods, and the names of every link,
joint and frame of its description files."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["AZIMUTHS", "CHAINS", "SIDES", "PLATFORM_JOINTS", "Naming", "NAMES"]

#: The chains, numbered as in the paper.
CHAINS = (1, 2, 3)
#: The two rods of a chain's parallelogram.
SIDES = ("a", "b")
#: Azimuth of chains 1, 2, 3 about the base's z axis [rad].
AZIMUTHS = np.deg2rad([0.0, 120.0, 240.0])
AZIMUTHS.flags.writeable = False
#: The platform's six joints, from the base, in tree order: three slides, three hinges.
PLATFORM_JOINTS = (
    "platform_x",
    "platform_y",
    "platform_z",
    "platform_rx",
    "platform_ry",
    "platform_rz",
)


@dataclass(frozen=True)
class Naming:
    """Names of the links, joints and frames of the description."""

    base: str = "base_link"
    platform: str = "platform"

    def motor(self, i: int) -> str:
        """The motor (actuated revolute joint) of chain i."""
        return f"motor_{i}"

    def arm(self, i: int) -> str:
        """The arm link of chain i."""
        return f"arm_{i}"

    def elbow(self, i: int, side: str, k: int) -> str:
        """Joint k (1: about the chain tangent, 2: the rod's cross axis) of a universal joint."""
        return f"elbow_{i}{side}_{k}"

    def rod(self, i: int, side: str) -> str:
        """The rod link of one side of chain i's parallelogram."""
        return f"rod_{i}{side}"

    def rod_tip(self, i: int, side: str) -> str:
        """The rod-side frame of a cut ball joint."""
        return f"rod_{i}{side}_tip"

    def ball(self, i: int, side: str) -> str:
        """The platform-side frame of a cut ball joint."""
        return f"platform_ball_{i}{side}"

    @property
    def motors(self) -> tuple[str, ...]:
        """The three motor joints, chain order."""
        return tuple(self.motor(i) for i in CHAINS)

    @property
    def closures(self) -> tuple[tuple[str, str], ...]:
        """(rod-side frame, platform-side frame) of each cut, chain-major."""
        return tuple((self.rod_tip(i, s), self.ball(i, s)) for i in CHAINS for s in SIDES)


NAMES = Naming()
