"""One closed-loop case as one typed object: :class:`RunConfig`.

Every setting of a case is a field with its unit in the name; the field's metadata is the
registry the sweep's knob table, the spec check and docs/sweeps.md read (:data:`SETTINGS`).
A case has one validation (:meth:`RunConfig.check`, the rules across settings included),
one build (:func:`~delta_pin.sim.building.build_run`: the plant, the controller, the cycle
and the scenario)
and a round trip to and from a flat mapping whose keys are the sweep's knob names
(:meth:`RunConfig.to_dict`, :meth:`RunConfig.from_dict`). ``simulate()``, ``delta-pin
simulate`` and the sweep cases all go through it.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field, fields, replace
from types import MappingProxyType
from typing import Any

from ..defaults import CONTROL_DT_S, MAX_ERROR_RAD
from ..dynamics.registry import CONTROLLER_MODELS, PLANT_NAMES, default_plant_dt
from ..dynamics.schemes import INTEGRATORS
from ..errors import ControllerConfigError, InvalidParameterError
from ..robot.model import MASS_MODELS
from ..robot.parameters import DeltaParameters
from ..validation import (
    choice,
    known_keys,
    non_negative,
    positive,
    positive_int,
    positive_or_none,
    real,
)
from .plan import plant_substeps
from .scenarios import SCENARIOS

__all__ = [
    "RunConfig",
    "RunParts",
    "Setting",
    "SETTINGS",
    "GROUPS",
    "MODEL_ERROR_FIELDS",
    "MUJOCO_DT",
    "model_parameters",
    "plant_step",
    "scaled_cycle",
]

#: MuJoCo's plant step [s] when none is given (the MJCF's own, 0.1 ms).
MUJOCO_DT = 1e-4
#: DeltaParameters fields whose relative error a case may set for the controllers' model:
#: every field but the joint range and the rods' spacing and radius (read from the class).
MODEL_ERROR_FIELDS: tuple[str, ...] = tuple(
    f.name
    for f in fields(DeltaParameters)
    if f.name not in ("rod_spacing", "rod_radius", "q_min", "q_max")
)
#: Settings the MuJoCo plant does not have (they must stay none or 0).
_NOT_ON_MUJOCO: tuple[str, ...] = (
    "torque_limit_Nm",
    "encoder.resolution_rad",
    "encoder.bits",
    "encoder.noise_rad",
    "encoder.velocity_noise_rad_s",
    "friction.viscous_Nms_rad",
    "friction.coulomb_Nm",
    "friction.passive_viscous_Nms_rad",
)
#: The controller's arguments a case sets itself, and the setting that does.
_RESERVED_OPTIONS = {
    "model": "controller_model and model_error.*",
    "dt": "control_rate_hz",
    "name": "controller",
}
#: Open groups of settings: any ``<group>.<name>`` is one (``controller_options.order``).
GROUPS: tuple[str, ...] = ("controller_options", "model_error")


@dataclass(frozen=True)
class Setting:
    """One setting of a case (a knob of a sweep).

    Attributes:
        name: its key in a flat mapping, a spec and the results table (units in the name).
        attr: the :class:`RunConfig` field that holds it.
        default: its value when nothing sets it.
        check: ``check(name, value) -> clean value``; raises a DeltaError naming what is valid.
        help: one line for the table of knobs (docs/sweeps.md, scripts/tables.py).
        numeric: whether a random distribution may draw it.
    """

    name: str
    attr: str
    default: Any
    check: Callable[[str, Any], Any]
    help: str
    numeric: bool = True


def _one_of(valid: Any) -> Callable[[str, Any], Any]:
    def check(name: str, value: Any) -> Any:
        return choice(name, value, tuple(valid))

    return check


def _controller(name: str, value: Any) -> str:
    """A controller name, normalised as :func:`controllers.make_controller` does; an
    unknown one is its :class:`~delta_pin.errors.ControllerConfigError`."""
    import controllers

    key = value.strip().lower().replace("_", "-") if isinstance(value, str) else value
    if key not in controllers.CONTROLLER_NAMES:
        valid = f"one of {', '.join(controllers.CONTROLLER_NAMES)}"
        raise ControllerConfigError(name, value, valid)
    return str(key)


def _scenario(name: str, value: Any) -> int:
    if isinstance(value, bool) or value not in SCENARIOS:
        raise InvalidParameterError(name, value, "1 (no payload) or 2 (the cycle's payload)")
    return int(value)


def _seed(name: str, value: Any) -> int:
    return positive_int(name, value, minimum=0)


def _bits(name: str, value: Any) -> int | None:
    if value is None:
        return None
    bits = positive_int(name, value)
    if bits > 64:
        raise InvalidParameterError(name, value, "an integer from 1 to 64 (or none)")
    return bits


def _schedule(name: str, value: Any) -> str:
    from .schedules import SCHEDULE_NAMES

    return str(choice(name, value, SCHEDULE_NAMES))


def _cycle(name: str, value: Any) -> str:
    if not isinstance(value, str) or not value.strip():
        raise InvalidParameterError(
            name, value, '"default" or the path of a cycle file (.toml / .json)'
        )
    return value.strip()


def relative_error(name: str, value: Any) -> float:
    """A model error: a real > -1 (the model's value times 1 + error stays > 0)."""
    valid = "a relative error > -1 (the model's value times 1 + error stays > 0)"
    try:
        v = real(name, value)
    except InvalidParameterError:
        raise InvalidParameterError(name, value, valid) from None
    if not v > -1.0:
        raise InvalidParameterError(name, value, valid)
    return v


def _s(
    name: str, default: Any, check: Callable[[str, Any], Any], help: str, numeric: bool = True
) -> Any:
    """A :class:`RunConfig` field whose metadata is its :class:`Setting` (``attr`` filled in
    from the field's name)."""
    return field(default=default, metadata={"setting": (name, check, help, numeric)})


def _none_or(check: Callable[[str, Any], Any]) -> Callable[[str, Any], Any]:
    return lambda n, v: None if v is None else check(n, v)


@dataclass(frozen=True)
class RunConfig:
    """Every setting of one closed-loop case (the fields' units are in their names).

    Build one with keywords (``RunConfig(controller="pid", scenario=2)``) or from a flat
    mapping of knob names (:meth:`from_dict`); both are checked (:meth:`check`) and hold
    clean values. ``controller_options`` are keywords of the controller's class (its own
    checks run at :meth:`build`); ``model_error`` maps :data:`MODEL_ERROR_FIELDS` to the
    relative errors of the controllers' model; ``plant_options``: other keywords of the
    plant's class (not a knob of a sweep).
    """

    controller: str = _s(
        "controller", "pd-bsnn", _controller, "controller name (`make_controller`)", False
    )
    controller_model: str = _s(
        "controller_model",
        "paper",
        _one_of(CONTROLLER_MODELS),
        "the model-based controllers' model: paper (Eq. 12, `PaperModel`) or full (the "
        "closed-loop multibody model with `mass_model`'s rods, `FullModel`)",
        False,
    )
    plant: str = _s(
        "plant", "simplified", _one_of(PLANT_NAMES), "simplified, full or mujoco", False
    )
    mass_model: str = _s(
        "mass_model",
        "distributed",
        _one_of(MASS_MODELS),
        "full plant's rods: distributed (with inertia) or lumped (the paper's)",
        False,
    )
    integrator: str = _s(
        "integrator", "rk4", _one_of(INTEGRATORS), "plant integrator (MuJoCo: rk4 only)", False
    )
    scenario: int = _s(
        "scenario", 1, _scenario, "1: no payload; 2: the payload on `payload_schedule`"
    )
    payload_mass_kg: float | None = _s(
        "payload_mass_kg",
        None,
        _none_or(lambda n, v: non_negative(n, v, "kg")),
        "scenario 2's payload mass [kg] (none: 1 kg), a 6 cm cube 3.5 cm under the platform",
    )
    payload_schedule: str = _s(
        "payload_schedule",
        "cycle",
        _schedule,
        "scenario 2: when the load is on, a name of `PAYLOAD_SCHEDULES` (cycle: the cycle's "
        "payload segments; always: the whole run; see the table of schedules)",
        False,
    )
    payload_seed: int = _s(
        "payload_seed", 0, _seed, "seed of the `random` payload schedule (integer >= 0)"
    )
    cycle: str = _s(
        "cycle", "default", _cycle, '"default" or a cycle file (relative to the spec)', False
    )
    speed_scale: float = _s(
        "speed_scale",
        1.0,
        lambda n, v: positive(n, v),
        "s: every duration of the cycle / s (speeds x s, accelerations x s^2)",
    )
    control_rate_hz: float = _s(
        "control_rate_hz",
        1.0 / CONTROL_DT_S,
        lambda n, v: positive(n, v, "Hz"),
        "controller rate [Hz]",
    )
    plant_dt_s: float | None = _s(
        "plant_dt_s",
        None,
        lambda n, v: positive_or_none(n, v, "s"),
        "plant step [s] (none: the largest <= 1 ms dividing the control period; MuJoCo 0.1 ms)",
    )
    duration_s: float | None = _s(
        "duration_s",
        None,
        lambda n, v: positive_or_none(n, v, "s"),
        "simulated time [s] (none: the scaled cycle's)",
    )
    seed: int = _s("seed", 0, _seed, "seed of the encoder noise (integer >= 0)")
    max_error_rad: float = _s(
        "max_error_rad",
        MAX_ERROR_RAD,
        lambda n, v: positive(n, v, "rad"),
        "divergence threshold on the norm of q_d - q [rad]",
    )
    torque_limit_Nm: float | None = _s(
        "torque_limit_Nm",
        None,
        lambda n, v: positive_or_none(n, v, "N m"),
        "symmetric motor torque saturation [N m] (none: off)",
    )
    encoder_resolution_rad: float | None = _s(
        "encoder.resolution_rad",
        None,
        lambda n, v: positive_or_none(n, v, "rad"),
        "encoder quantisation step [rad] (none: exact)",
    )
    encoder_bits: int | None = _s(
        "encoder.bits", None, _bits, "encoder resolution as 2 pi / 2^bits (none: exact)"
    )
    encoder_seed: int | None = _s(
        "encoder.seed",
        None,
        _none_or(_seed),
        "seed of the encoder noise (none: `seed`; a [random] table can draw this one)",
    )
    encoder_noise_rad: float = _s(
        "encoder.noise_rad",
        0.0,
        lambda n, v: non_negative(n, v, "rad"),
        "std of the angle noise [rad]",
    )
    encoder_velocity_noise_rad_s: float = _s(
        "encoder.velocity_noise_rad_s",
        0.0,
        lambda n, v: non_negative(n, v, "rad/s"),
        "std of the velocity noise [rad/s]",
    )
    friction_viscous_Nms_rad: float = _s(
        "friction.viscous_Nms_rad",
        0.0,
        lambda n, v: non_negative(n, v, "N m s/rad"),
        "motor viscous friction [N m s/rad]",
    )
    friction_coulomb_Nm: float = _s(
        "friction.coulomb_Nm",
        0.0,
        lambda n, v: non_negative(n, v, "N m"),
        "motor Coulomb friction (smooth, tanh) [N m]",
    )
    friction_smoothing_rad_s: float = _s(
        "friction.smoothing_rad_s",
        1e-2,
        lambda n, v: positive(n, v, "rad/s"),
        "velocity scale of the smooth Coulomb law [rad/s]",
    )
    friction_passive_viscous_Nms_rad: float = _s(
        "friction.passive_viscous_Nms_rad",
        0.0,
        lambda n, v: non_negative(n, v, "N m s/rad"),
        "full plant: viscous friction of the passive joints [N m s/rad]",
    )
    controller_options: Mapping[str, Any] = field(default_factory=dict)
    model_error: Mapping[str, float] = field(default_factory=dict)
    plant_options: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        for s in SETTINGS.values():
            object.__setattr__(self, s.attr, s.check(s.name, getattr(self, s.attr)))
        for group in ("controller_options", "model_error", "plant_options"):
            value = getattr(self, group)
            if not isinstance(value, Mapping) or not all(isinstance(k, str) for k in value):
                raise InvalidParameterError(group, value, "a mapping of names to values")
        for key in _RESERVED_OPTIONS.keys() & set(self.controller_options):
            raise InvalidParameterError(
                f"controller_options.{key}",
                self.controller_options[key],
                f"not a controller option here: the case sets it ({_RESERVED_OPTIONS[key]})",
            )
        errors = {}
        for key, value in self.model_error.items():
            name = f"model_error.{key}"
            choice(name, key, MODEL_ERROR_FIELDS)
            errors[key] = relative_error(name, value)
        object.__setattr__(self, "model_error", MappingProxyType(errors))
        object.__setattr__(
            self, "controller_options", MappingProxyType(dict(self.controller_options))
        )
        object.__setattr__(self, "plant_options", MappingProxyType(dict(self.plant_options)))
        self.check()

    # -- the rules across settings ------------------------------------------------------
    def check(self) -> None:
        """The rules a single setting cannot make (run at construction). Raises
        :class:`~delta_pin.errors.InvalidParameterError` naming the setting and what is valid."""
        if self.payload_mass_kg is not None and not SCENARIOS[self.scenario].carries:
            raise InvalidParameterError(
                "payload_mass_kg",
                self.payload_mass_kg,
                "none unless scenario = 2 (scenario 1 carries no payload)",
            )
        if self.encoder_bits is not None and self.encoder_resolution_rad is not None:
            raise InvalidParameterError(
                "encoder.bits", self.encoder_bits, "none when encoder.resolution_rad is given"
            )
        if self.plant == "simplified" and self.friction_passive_viscous_Nms_rad > 0.0:
            raise InvalidParameterError(
                "friction.passive_viscous_Nms_rad",
                self.friction_passive_viscous_Nms_rad,
                "0 on the simplified plant (it has no passive joint)",
            )
        if self.plant == "mujoco":
            self._check_mujoco()
        plant_substeps(self.plant_step_s, self.control_dt_s)

    def _check_mujoco(self) -> None:
        for name in _NOT_ON_MUJOCO:
            value = getattr(self, SETTINGS[name].attr)
            if value not in (None, 0.0):
                raise InvalidParameterError(
                    name, value, "none or 0: the MuJoCo plant has no friction, encoder or limit"
                )
        for name in ("integrator", "mass_model"):
            if getattr(self, name) != SETTINGS[name].default:
                raise InvalidParameterError(
                    name,
                    getattr(self, name),
                    "rk4 and distributed: the MuJoCo plant integrates with its RK4 and has "
                    "distributed rods",
                )

    # -- derived values -----------------------------------------------------------------
    @property
    def control_dt_s(self) -> float:
        """The control period [s]: 1 / ``control_rate_hz``."""
        return 1.0 / self.control_rate_hz

    @property
    def plant_step_s(self) -> float:
        """The plant step [s] (:func:`plant_step` of the control period)."""
        return plant_step(self.plant, self.plant_dt_s, self.control_dt_s)

    @property
    def encoder_step_rad(self) -> float | None:
        """The encoder's quantisation step [rad]: 2 pi / 2^bits, else ``encoder.resolution_rad``
        (``None``: exact angles)."""
        if self.encoder_bits is not None:
            return 2.0 * math.pi / 2.0**self.encoder_bits
        return self.encoder_resolution_rad

    @property
    def encoder_seed_used(self) -> int:
        """The encoder's seed: ``encoder.seed``, else ``seed``."""
        return self.seed if self.encoder_seed is None else self.encoder_seed

    # -- the flat mapping ---------------------------------------------------------------
    def to_dict(self) -> dict[str, Any]:
        """Every setting by knob name, then ``controller_options.<k>`` and
        ``model_error.<field>`` (what :meth:`from_dict` reads back). ``plant_options`` are
        not knobs and are left out."""
        out = {s.name: getattr(self, s.attr) for s in SETTINGS.values()}
        out.update({f"controller_options.{k}": v for k, v in self.controller_options.items()})
        out.update({f"model_error.{k}": v for k, v in self.model_error.items()})
        return out

    @classmethod
    def from_dict(cls, data: Mapping[str, Any], **extra: Any) -> RunConfig:
        """The case of a flat mapping of knob names (missing ones take their defaults;
        ``extra``: :class:`RunConfig` keywords such as ``plant_options``). Raises
        :class:`~delta_pin.errors.InvalidParameterError` on an unknown name, listing the
        valid ones."""
        if not isinstance(data, Mapping):
            raise InvalidParameterError("config", data, "a mapping of knob names to values")
        kwargs: dict[str, Any] = {}
        groups: dict[str, dict[str, Any]] = {"controller_options": {}, "model_error": {}}
        for key, value in data.items():
            group, dot, member = str(key).partition(".")
            if key in SETTINGS:
                kwargs[SETTINGS[key].attr] = value
            elif dot and group in groups and member:
                groups[group][member] = value
            else:
                valid = sorted(SETTINGS) + [f"{g}.<name>" for g in GROUPS]
                raise InvalidParameterError("config", key, f"a knob name, one of {valid}")
        kwargs.update(groups)
        known_keys("RunConfig.from_dict", extra, ("plant_options",))
        return cls(**kwargs, **extra)

    def replace(self, **changes: Any) -> RunConfig:
        """A copy with ``changes`` (field names), checked again; an unknown name is refused
        with the valid ones."""
        known_keys("RunConfig.replace", changes, [f.name for f in fields(self)])
        return replace(self, **changes)


@dataclass(frozen=True)
class RunParts:
    """What :func:`~delta_pin.sim.building.build_run` makes: a plant, a controller, the
    cycle to track (scaled and on the payload schedule), the scenario, the control period
    [s], the simulated time [s] (``None``: the cycle's) and the divergence threshold [rad]."""

    plant: Any
    controller: Any
    trajectory: Any
    scenario: Any
    control_dt: float
    duration: float | None
    max_error: float


def _settings() -> dict[str, Setting]:
    out: dict[str, Setting] = {}
    for f in fields(RunConfig):
        if "setting" in f.metadata:
            name, check, help, numeric = f.metadata["setting"]
            out[name] = Setting(name, f.name, f.default, check, help, numeric)
    return out


#: Every setting of a case by knob name, in the table's order (derived from the fields).
SETTINGS: dict[str, Setting] = _settings()


def plant_step(plant: str, plant_dt_s: float | None, control_dt: float) -> float:
    """The plant step [s] of a case: ``plant_dt_s``, else MuJoCo's 0.1 ms (the MJCF's
    own), else the largest step <= 1 ms that divides the control period ``control_dt`` [s]."""
    if plant_dt_s is not None:
        return float(plant_dt_s)
    if plant == "mujoco":
        return MUJOCO_DT
    return default_plant_dt(control_dt)


def model_parameters(model_error: Mapping[str, float], params: Any = None) -> Any:
    """The :class:`~delta_pin.robot.DeltaParameters` of the controllers' model: ``params``
    (default the paper's robot) with each ``<field>: r`` applied as field x (1 + r)."""
    from ..robot import DeltaParameters

    p = DeltaParameters.paper() if params is None else params
    changes: dict[str, float] = {}
    for fld, r in model_error.items():
        value = p.lc if fld == "L_c" else float(getattr(p, fld))
        changes[fld] = value * (1.0 + float(r))
    return p.replace(**changes) if changes else p


def scaled_cycle(cycle: Mapping[str, Any], speed_scale: float, always: bool) -> dict[str, Any]:
    """The cycle (file format) with every duration divided by ``speed_scale`` (a quintic
    move of duration T / s has s times the speed and s^2 times the acceleration along the
    same path), and the payload flag on every segment when ``always``. A sampled segment's
    times [s] are divided and its velocities [m/s] multiplied by ``speed_scale`` (the same
    path, s times as fast)."""
    out = dict(cycle)
    segs = []
    for seg in cycle["segments"]:
        s = dict(seg)
        key = "duration" if "duration" in seg else "duration_s"  # both spellings are read
        s[key] = float(seg[key]) / speed_scale
        for times in ("times", "times_s"):
            if times in seg:
                s[times] = [float(t) / speed_scale for t in seg[times]]
        for vel in ("velocities", "velocities_m_per_s"):
            if vel in seg:
                s[vel] = [[float(c) * speed_scale for c in row] for row in seg[vel]]
        if always:
            s["payload"] = True
        segs.append(s)
    out["segments"] = segs
    return out
