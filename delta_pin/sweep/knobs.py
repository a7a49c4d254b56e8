"""The registry of what a sweep can vary: one :class:`Knob` per setting of a case.

A case is a flat mapping ``knob name -> value``: the flat form of a
:class:`~delta_pin.sim.config.RunConfig`, whose fields are the one home of every setting
(default, check, help). Every knob has a default, so a case always holds all of them; two
open groups add keys of their own: ``controller_options.<name>`` (a keyword of the
controller's class, checked by :func:`controllers.make_controller`) and
``model_error.<field>`` (the relative error of a :class:`~delta_pin.robot.DeltaParameters`
field in the model that the model-based controllers use). The spec parser, docs/sweeps.md's
table and the tests all read this registry.
"""

from __future__ import annotations

from typing import Any

from ..dynamics.registry import CONTROLLER_MODELS as _CONTROLLER_MODELS
from ..dynamics.registry import PLANT_NAMES
from ..sim.config import GROUPS, MODEL_ERROR_FIELDS, SETTINGS, relative_error
from ..sim.config import Setting as Knob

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
PLANTS: tuple[str, ...] = PLANT_NAMES
#: Models of the model-based controllers: the paper's Eq. 12, or the full closed loop.
CONTROLLER_MODELS: tuple[str, ...] = tuple(_CONTROLLER_MODELS)
#: The knobs by name, in the order of docs/sweeps.md's table (the settings of a case).
KNOBS: dict[str, Knob] = SETTINGS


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
        return relative_error(name, value)
    return value
