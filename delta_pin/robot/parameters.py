"""The Delta's geometric and inertial parameters (paper Tables I-II)."""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, fields, replace
from typing import Any

from ..errors import InvalidParameterError
from ..validation import non_negative, positive, real

__all__ = ["DeltaParameters", "GRAVITY"]

#: Standard gravity used by the paper [m/s^2] (Eq. 1: g = 9.81).
GRAVITY = 9.81


_UNITS = {
    "L": "m",
    "l": "m",
    "Rb": "m",
    "Rp": "m",
    "rod_spacing": "m",
    "m_p": "kg",
    "m_a": "kg",
    "m_fa": "kg",
    "I_arm": "kg m^2",
    "I_act": "kg m^2",
    "L_c": "m",
    "rod_radius": "m",
    "q_min": "rad",
    "q_max": "rad",
    "g": "m/s^2",
}
_POSITIVE = (
    "L",
    "l",
    "Rb",
    "Rp",
    "rod_spacing",
    "m_p",
    "m_a",
    "m_fa",
    "I_arm",
    "L_c",
    "rod_radius",
)
_CHECKS = {name: positive for name in _POSITIVE} | {"I_act": non_negative, "g": non_negative}


@dataclass(frozen=True)
class DeltaParameters:
    """Geometry and inertia of a Delta robot, in SI units.

    Defaults are the paper's robot (Escorcia-Hernandez et al. 2019, Tables I-II),
    plus the values the paper does not give, each marked below.

    Geometry:
        L: arm length, motor axis to elbow [m] (Table I: 0.3).
        l: forearm (rod) length, elbow to platform ball joint [m] (Table I: 0.624).
        Rb: base radius, base centre to motor axis [m] (Table I: 0.1267).
        Rp: platform radius, platform centre to the middle of a ball-joint pair [m]
            (Table I: 0.0497).
        rod_spacing: distance between the two rods of one parallelogram [m].
            Not in the paper; 0.05 m. It does not change the dynamics (both rods of
            a parallelogram move alike), only the drawing and constraint forces.

    Inertia:
        m_p: platform mass [kg] (Table II: 0.19).
        m_a: arm mass [kg] (Table II: 0.29).
        m_fa: mass of one forearm, i.e. one parallelogram of two rods [kg]
            (Table II: 0.28). Each rod weighs m_fa / 2.
        I_arm: arm inertia about the motor axis [kg m^2] (Table II: 0.0213).
        I_act: motor rotor inertia [kg m^2] (Table II: 3.8e-6).
        L_c: distance from the motor axis to the arm's centre of mass [m].
            The paper uses it (Eq. 9) but never gives it; default L / 2 (a
            uniform arm). Pass another value to explore the choice.

    Joint range and environment:
        rod_radius: radius of a rod for inertia and drawing [m] (not in the paper; 5 mm).
        q_min, q_max: the arms' range [rad] (not in the paper; -45 to +90 degrees,
            arms between 45 degrees up and straight down). Written as URDF limits and
            used by the workspace checks.
        g: gravity [m/s^2] (paper: 9.81).

    Invalid values raise :class:`~delta_pin.errors.InvalidParameterError` naming the field.
    """

    L: float = 0.3
    l: float = 0.624  # noqa: E741 - the paper's name
    Rb: float = 0.1267
    Rp: float = 0.0497
    rod_spacing: float = 0.05
    m_p: float = 0.19
    m_a: float = 0.29
    m_fa: float = 0.28
    I_arm: float = 0.0213
    I_act: float = 3.8e-6
    L_c: float | None = None
    rod_radius: float = 0.005
    q_min: float = -0.7853981633974483
    q_max: float = 1.5707963267948966
    g: float = GRAVITY

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            if f.name == "L_c" and value is None:
                value = 0.5 * self.L  # L, checked first: fields are in order
            check = _CHECKS.get(f.name, real)
            object.__setattr__(self, f.name, check(f.name, value, _UNITS[f.name]))
        if not self.q_min < 0.0 < self.q_max:
            raise InvalidParameterError(
                "q_min/q_max", (self.q_min, self.q_max), "need q_min < 0 < q_max (home is q = 0)"
            )
        assert self.L_c is not None
        if not 0.0 < self.L_c <= self.L:
            raise InvalidParameterError("L_c", self.L_c, f"must be in (0, L={self.L}]")
        if self.I_arm < self.m_a * self.L_c**2:
            raise InvalidParameterError(
                "I_arm",
                self.I_arm,
                f"must be >= m_a * L_c^2 = {self.m_a * self.L_c**2:.6g} kg m^2 (the arm's "
                "inertia about the motor axis includes its mass at L_c)",
            )
        if self.rod_radius >= 0.5 * self.rod_spacing:
            raise InvalidParameterError(
                "rod_radius", self.rod_radius, f"must be < rod_spacing / 2 = {self.rod_spacing / 2}"
            )
        reach = self.Rb + self.L - self.Rp
        if reach >= self.l:
            raise InvalidParameterError(
                "l",
                self.l,
                f"must exceed Rb + L - Rp = {reach:.6g} m, else the platform cannot hang "
                "below the base with the arms horizontal (home pose)",
            )

    @classmethod
    def paper(cls) -> DeltaParameters:
        """The robot of the paper (Tables I-II, L_c = L / 2)."""
        return cls()

    def replace(self, **changes: Any) -> DeltaParameters:
        """A copy with some fields changed (validated again)."""
        if "L" in changes and "L_c" not in changes and self.L_c == 0.5 * self.L:
            changes["L_c"] = None
        return replace(self, **changes)

    def to_dict(self) -> dict[str, float]:
        """The fields as a plain dictionary (for JSON or YAML)."""
        return {k: float(v) for k, v in asdict(self).items()}

    # Derived quantities of the paper's simplified model -------------------------

    @property
    def lc(self) -> float:
        """The arm's centre-of-mass distance L_c [m] (never ``None``)."""
        assert self.L_c is not None
        return float(self.L_c)

    @property
    def m_t(self) -> float:
        """Lumped platform mass m_t = m_p + 3 m_fa / 2 [kg] (paper Eq. 1)."""
        return self.m_p + 1.5 * self.m_fa

    @property
    def m_ra(self) -> float:
        """Arm gravity moment m_ra = m_a L_c + m_fa L / 2 [kg m] (paper Eq. 9)."""
        return self.m_a * self.lc + 0.5 * self.m_fa * self.L

    @property
    def I_aa(self) -> float:
        """Lumped arm inertia I_act + I_arm + L^2 m_fa / 2 [kg m^2] (paper Eq. 6)."""
        return self.I_act + self.I_arm + 0.5 * self.L**2 * self.m_fa

    @property
    def home_height(self) -> float:
        """Platform height z0 [m] (< 0) with all arms horizontal (q = 0)."""
        reach = self.Rb + self.L - self.Rp
        return -math.sqrt(self.l**2 - reach**2)
