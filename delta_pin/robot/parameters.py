"""The Delta's geometric and inertial parameters (paper Tables I-II), with the physical bounds
every field must respect and the geometry the robot needs."""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, fields, replace
from typing import Any

from ..errors import InvalidParameterError
from ..validation import known_keys, real

__all__ = [
    "DeltaParameters",
    "GRAVITY",
    "BOUNDS",
    "HOME_MIN_MEASURE",
    "as_params",
    "bound_text",
    "workspace_scale",
]

#: Standard gravity used by the paper [m/s^2] (Eq. 1: g = 9.81).
GRAVITY = 9.81

_LENGTH = (1e-3, 100.0, "m")
_MASS = (1e-6, 1e4, "kg")
_INERTIA = (0.0, 1e8, "kg m^2")
#: The physical bounds of each field, (lowest, highest, unit), inclusive. L_c lies in
#: (0, L] and I_arm is at least m_a L_c^2 besides (see :class:`DeltaParameters`).
BOUNDS: dict[str, tuple[float, float, str]] = {
    "L": _LENGTH,
    "l": _LENGTH,
    "Rb": _LENGTH,
    "Rp": _LENGTH,
    "rod_spacing": _LENGTH,
    "m_p": _MASS,
    "m_a": _MASS,
    "m_fa": _MASS,
    "I_arm": _INERTIA,
    "I_act": _INERTIA,
    "L_c": (0.0, 100.0, "m"),
    "rod_radius": _LENGTH,
    "q_min": (-math.pi, 0.0, "rad"),
    "q_max": (0.0, math.pi, "rad"),
    "g": (0.0, 1e3, "m/s^2"),
}
#: Open ends of :data:`BOUNDS` (home is q = 0, strictly inside the range; L_c > 0).
_OPEN_LOW = frozenset({"L_c", "q_max"})
_OPEN_HIGH = frozenset({"q_min"})

#: Both singularity measures of the home pose (arms horizontal) must reach this (see
#: :func:`~delta_pin.robot.kinematics.singularity_measures`): the robot is assembled there.
HOME_MIN_MEASURE = 0.01


def _number(v: float) -> str:
    return {math.pi: "pi", -math.pi: "-pi"}.get(v, f"{v:g}")


def bound_text(name: str) -> str:
    """The bounds of field ``name`` as an interval with its unit, e.g. ``[0.001, 100] m``."""
    lo, hi, unit = BOUNDS[name]
    left = "(" if name in _OPEN_LOW else "["
    right = ")" if name in _OPEN_HIGH else "]"
    return f"{left}{_number(lo)}, {_number(hi)}{right} {unit}"


def _bounded(name: str, value: Any) -> float:
    lo, hi, unit = BOUNDS[name]
    valid = f"a number in {bound_text(name)}"
    try:
        v = real(name, value, unit)
    except InvalidParameterError:
        raise InvalidParameterError(name, value, valid) from None
    low_ok = v > lo if name in _OPEN_LOW else v >= lo
    high_ok = v < hi if name in _OPEN_HIGH else v <= hi
    if not (low_ok and high_ok):
        raise InvalidParameterError(name, value, valid)
    return v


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

    Each field is a real number (Python, numpy or ``numbers.Real``) within its physical
    bounds, :data:`BOUNDS` (lengths 1 mm to 100 m, masses 1 mg to 10 t, inertias up to
    1e8 kg m^2, q_min in [-pi, 0), q_max in (0, pi], g in [0, 1000] m/s^2), and the
    robot must exist: L_c in (0, L], I_arm >= m_a L_c^2, rod_radius < rod_spacing / 2,
    ``|Rb + L - Rp|`` < l (the home pose, arms horizontal, assembles with the platform
    below the base) and both singularity measures of the home pose >= ``HOME_MIN_MEASURE``.
    Anything else raises :class:`~delta_pin.errors.InvalidParameterError` naming the field
    (an unknown keyword names the valid ones).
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

    def __new__(cls, *args: Any, **kwargs: Any) -> DeltaParameters:
        names = tuple(BOUNDS)
        if len(args) > len(names):
            raise InvalidParameterError(
                "DeltaParameters", args, f"at most {len(names)} values, in the order {names}"
            )
        known_keys("DeltaParameters", kwargs, names)
        return super().__new__(cls)

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            if f.name == "L_c" and value is None:
                value = 0.5 * self.L  # L, checked first: fields are in order
            object.__setattr__(self, f.name, _bounded(f.name, value))
        self._check_geometry()

    def _check_geometry(self) -> None:
        assert self.L_c is not None
        if not self.L_c <= self.L:
            raise InvalidParameterError("L_c", self.L_c, f"must be in (0, L={self.L:g}] m")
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
        if not abs(reach) < self.l:
            raise InvalidParameterError(
                "l",
                self.l,
                f"must exceed |Rb + L - Rp| = {abs(reach):.6g} m, else the platform cannot hang "
                "below the base with the arms horizontal (home pose)",
            )
        serial, parallel = self.home_measures
        if min(serial, parallel) < HOME_MIN_MEASURE:
            kind = "serial (forearms in line with the arms)" if serial < parallel else (
                "parallel (forearms nearly parallel)"
            )  # fmt: skip
            raise InvalidParameterError(
                "l",
                self.l,
                f"the home pose (arms horizontal) is too close to a {kind} singularity: "
                f"measures serial {serial:.3g}, parallel {parallel:.3g}, need both >= "
                f"{HOME_MIN_MEASURE} (change l, or Rb + L - Rp = {reach:.6g} m)",
            )

    @classmethod
    def paper(cls) -> DeltaParameters:
        """The robot of the paper (Tables I-II, L_c = L / 2)."""
        return cls()

    def replace(self, **changes: Any) -> DeltaParameters:
        """A copy with some fields changed (validated again; unknown names are refused)."""
        known_keys("DeltaParameters.replace", changes, BOUNDS)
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

    @property
    def home_measures(self) -> tuple[float, float]:
        """The serial and parallel singularity measures at home (q = 0), closed form: with
        s = (Rb + L - Rp) / l and c = sqrt(1 - s^2), serial c and parallel 3 sqrt(3)/2 s^2 c."""
        s = (self.Rb + self.L - self.Rp) / self.l
        c = math.sqrt(max(0.0, 1.0 - s * s))
        return c, 1.5 * math.sqrt(3.0) * s * s * c

    @property
    def size(self) -> float:
        """Rb + L + l + Rp [m]: no platform position is farther from the base centre."""
        return self.Rb + self.L + self.l + self.Rp


def as_params(value: Any) -> DeltaParameters:
    """``value`` if it is a :class:`DeltaParameters`, the paper's robot for ``None``."""
    if value is None:
        return _PAPER
    if not isinstance(value, DeltaParameters):
        raise InvalidParameterError("params", value, "a DeltaParameters or None")
    return value


_PAPER = DeltaParameters()


def workspace_scale(params: DeltaParameters | None = None) -> float:
    """s = (L + l) / (L + l of the paper's robot), dimensionless, > 0: the factor by which
    the named poses (:func:`~delta_pin.robot.named_poses`) and the default cycle
    (:func:`~delta_pin.trajectory.default_cycle`) scale the paper's positions [m] for this
    robot. Exactly 1.0 for the paper's arm and forearm lengths (the rule and its reason:
    ``docs/trajectory.md``)."""
    p = as_params(params)
    return (p.L + p.l) / (_PAPER.L + _PAPER.l)
