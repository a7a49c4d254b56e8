"""The registry of what a sweep can vary: one :class:`Knob` per setting of a case.

A case is a flat mapping ``knob name -> value``. Every knob below has a default, so a case
always holds all of them; two open groups add keys of their own: ``controller_options.<name>``
(a keyword of the controller's class, checked by :func:`controllers.make_controller`) and
``model_error.<field>`` (the relative error of a :class:`~delta_pin.robot.DeltaParameters`
field in the model that the model-based controllers use). The spec parser, the README's
table and the tests all read this registry.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from ..dynamics.registry import CONTROLLER_MODELS as _CONTROLLER_MODELS
from ..errors import InvalidParameterError
from ..validation import choice, non_negative, positive, positive_int, positive_or_none, real

__all__ = [
    "Knob",
    "KNOBS",
    "GROUPS",
    "MODEL_ERROR_FIELDS",
    "PLANTS",
    "CONTROLLER_MODELS",
    "check_value",
    "is_knob",
]

#: Plant kinds of a sweep (``mujoco`` needs the optional MuJoCo package).
PLANTS: tuple[str, ...] = ("simplified", "full", "mujoco")
#: Models of the model-based controllers: the paper's Eq. 12, or the full closed loop.
CONTROLLER_MODELS: tuple[str, ...] = tuple(_CONTROLLER_MODELS)
#: DeltaParameters fields whose relative error a spec may set for the controllers' model.
MODEL_ERROR_FIELDS: tuple[str, ...] = (
    "L",
    "l",
    "Rb",
    "Rp",
    "m_p",
    "m_a",
    "m_fa",
    "I_arm",
    "I_act",
    "L_c",
    "g",
)
#: Open groups: any ``<group>.<name>`` is a knob (checked when the case is built).
GROUPS: tuple[str, ...] = ("controller_options", "model_error")


@dataclass(frozen=True)
class Knob:
    """One setting of a case.

    Attributes:
        name: its key in a spec and its column in the results table (units in the name).
        default: its value when the spec does not set it.
        check: ``check(name, value) -> clean value``; raises a DeltaError naming what is valid.
        help: one line for the README's table.
        numeric: whether a random distribution may draw it.
    """

    name: str
    default: Any
    check: Callable[[str, Any], Any]
    help: str
    numeric: bool = True


def _controller(name: str, value: Any) -> str:
    import controllers

    if not isinstance(value, str):
        raise InvalidParameterError(name, value, f"one of {list(controllers.CONTROLLER_NAMES)}")
    key = value.strip().lower().replace("_", "-")
    return str(choice(name, key, controllers.CONTROLLER_NAMES))


def _one_of(*valid: Any) -> Callable[[str, Any], Any]:
    def check(name: str, value: Any) -> Any:
        return choice(name, value, valid)

    return check


def _scenario(name: str, value: Any) -> int:
    if isinstance(value, bool) or value not in (1, 2):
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
    from ..sim.schedules import SCHEDULE_NAMES

    return str(choice(name, value, SCHEDULE_NAMES))


def _cycle(name: str, value: Any) -> str:
    if not isinstance(value, str) or not value.strip():
        raise InvalidParameterError(
            name, value, '"default" or the path of a cycle file (.toml / .json)'
        )
    return value.strip()


def _relative_error(name: str, value: Any) -> float:
    valid = "a relative error > -1 (the model's value times 1 + error stays > 0)"
    try:
        v = real(name, value)
    except InvalidParameterError:
        raise InvalidParameterError(name, value, valid) from None
    if not v > -1.0:
        raise InvalidParameterError(name, value, valid)
    return v


_KNOBS: tuple[Knob, ...] = (
    Knob("controller", "pd-bsnn", _controller, "controller name (`make_controller`)", False),
    Knob(
        "controller_model",
        "paper",
        _one_of(*CONTROLLER_MODELS),
        "the model-based controllers' model: paper (Eq. 12, `PaperModel`) or full (the "
        "closed-loop multibody model with `mass_model`'s rods, `FullModel`)",
        False,
    ),
    Knob("plant", "simplified", _one_of(*PLANTS), "simplified, full or mujoco", False),
    Knob(
        "mass_model",
        "distributed",
        _one_of("distributed", "lumped"),
        "full plant's rods: distributed (with inertia) or lumped (the paper's)",
        False,
    ),
    Knob(
        "integrator",
        "rk4",
        _one_of("rk4", "midpoint", "semi-implicit"),
        "plant integrator (MuJoCo: rk4 only)",
        False,
    ),
    Knob("scenario", 1, _scenario, "1: no payload; 2: the payload on `payload_schedule`"),
    Knob(
        "payload_mass_kg",
        None,
        lambda n, v: None if v is None else non_negative(n, v, "kg"),
        "scenario 2's payload mass [kg] (none: 1 kg), a 6 cm cube 3.5 cm under the platform",
    ),
    Knob(
        "payload_schedule",
        "cycle",
        _schedule,
        "scenario 2: when the load is on, a name of `PAYLOAD_SCHEDULES` (cycle: the cycle's "
        "payload segments; always: the whole run; see the table of schedules)",
        False,
    ),
    Knob("payload_seed", 0, _seed, "seed of the `random` payload schedule (integer >= 0)"),
    Knob("cycle", "default", _cycle, '"default" or a cycle file (relative to the spec)', False),
    Knob(
        "speed_scale",
        1.0,
        lambda n, v: positive(n, v),
        "s: every duration of the cycle / s (speeds x s, accelerations x s^2)",
    ),
    Knob("control_rate_hz", 1000.0, lambda n, v: positive(n, v, "Hz"), "controller rate [Hz]"),
    Knob(
        "plant_dt_s",
        None,
        lambda n, v: positive_or_none(n, v, "s"),
        "plant step [s] (none: the largest <= 1 ms dividing the control period; MuJoCo 0.1 ms)",
    ),
    Knob(
        "duration_s",
        None,
        lambda n, v: positive_or_none(n, v, "s"),
        "simulated time [s] (none: the scaled cycle's)",
    ),
    Knob("seed", 0, _seed, "seed of the encoder noise (integer >= 0)"),
    Knob(
        "max_error_rad",
        0.5,
        lambda n, v: positive(n, v, "rad"),
        "divergence threshold on the norm of q_d - q [rad]",
    ),
    Knob(
        "torque_limit_Nm",
        None,
        lambda n, v: positive_or_none(n, v, "N m"),
        "symmetric motor torque saturation [N m] (none: off)",
    ),
    Knob(
        "encoder.resolution_rad",
        None,
        lambda n, v: positive_or_none(n, v, "rad"),
        "encoder quantisation step [rad] (none: exact)",
    ),
    Knob("encoder.bits", None, _bits, "encoder resolution as 2 pi / 2^bits (none: exact)"),
    Knob(
        "encoder.seed",
        None,
        lambda n, v: None if v is None else _seed(n, v),
        "seed of the encoder noise (none: `seed`; a [random] table can draw this one)",
    ),
    Knob(
        "encoder.noise_rad",
        0.0,
        lambda n, v: non_negative(n, v, "rad"),
        "std of the angle noise [rad]",
    ),
    Knob(
        "encoder.velocity_noise_rad_s",
        0.0,
        lambda n, v: non_negative(n, v, "rad/s"),
        "std of the velocity noise [rad/s]",
    ),
    Knob(
        "friction.viscous_Nms_rad",
        0.0,
        lambda n, v: non_negative(n, v, "N m s/rad"),
        "motor viscous friction [N m s/rad]",
    ),
    Knob(
        "friction.coulomb_Nm",
        0.0,
        lambda n, v: non_negative(n, v, "N m"),
        "motor Coulomb friction (smooth, tanh) [N m]",
    ),
    Knob(
        "friction.smoothing_rad_s",
        1e-2,
        lambda n, v: positive(n, v, "rad/s"),
        "velocity scale of the smooth Coulomb law [rad/s]",
    ),
    Knob(
        "friction.passive_viscous_Nms_rad",
        0.0,
        lambda n, v: non_negative(n, v, "N m s/rad"),
        "full plant: viscous friction of the passive joints [N m s/rad]",
    ),
)

#: The knobs by name, in the README's order.
KNOBS: dict[str, Knob] = {k.name: k for k in _KNOBS}


def is_knob(name: str) -> bool:
    """Whether ``name`` is a knob or a member of an open group (``model_error.m_p``, ...)."""
    if name in KNOBS:
        return True
    group, _, member = name.partition(".")
    if group == "model_error":
        return member in MODEL_ERROR_FIELDS
    return group == "controller_options" and bool(member)


def check_value(name: str, value: Any) -> Any:
    """The clean value of knob ``name``; controller options pass through (their controller
    checks them). Raises the knob's DeltaError."""
    if name in KNOBS:
        return KNOBS[name].check(name, value)
    if name.startswith("model_error."):
        return _relative_error(name, value)
    return value
