"""The dynamics a timing is planned on (the registry :data:`MODELS`), the payload the full
model carries, and the motors' limits. Torques [N m], angles [rad], masses [kg]."""

from __future__ import annotations

import dataclasses
import functools
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from types import MappingProxyType
from typing import Any

import numpy as np

from ..dynamics.paper_model import PaperModel
from ..dynamics.payload import Payload
from ..errors import InvalidParameterError
from ..robot.model import DeltaModel
from ..robot.parameters import DeltaParameters, as_params
from ..robot.wrench import payload_inertia
from ..typing import Array
from ..validation import non_negative

__all__ = [
    "InverseDynamics",
    "ModelKind",
    "MODELS",
    "inverse_dynamics",
    "motor_limits",
    "payload_of",
    "full_model",
    "urdf_effort",
]

#: ``inv_dyn(q, dq, ddq) -> tau``: motor angles [rad], velocities [rad/s], accelerations
#: [rad/s^2] (3,) each, to motor torques [N m] (3,).
InverseDynamics = Callable[[Array, Array, Array], Array]


@functools.lru_cache(maxsize=8)
def full_model(params: DeltaParameters, mass_model: str) -> DeltaModel:
    """The closed-loop model of ``params`` (loaded once per robot and mass model)."""
    return DeltaModel.load(params, mass_model)  # type: ignore[arg-type]


def payload_of(mass_kg: float) -> Payload | None:
    """Scenario 2's load (a 6 cm cube, its centre of mass 3.5 cm under the platform) with
    the mass ``mass_kg`` [kg], its inertia scaled (what the full plant carries in a run
    with that mass, :func:`~delta_pin.sim.building.case_scenario`); ``None`` for 0 kg."""
    from ..sim.building import case_scenario
    from ..sim.config import RunConfig

    m = non_negative("payload_kg", mass_kg, "kg")
    if m == 0.0:
        return None
    scenario = case_scenario(RunConfig(scenario=2, payload_mass_kg=m))
    return scenario.payload


def _full(params: DeltaParameters, mass_model: str, payload_kg: float) -> InverseDynamics:
    model = full_model(params, mass_model)
    load = payload_of(payload_kg)
    if load is not None:  # the load joins the platform's body once, not at every call
        heavier = model.model.copy()
        heavier.inertias[model.platform_joint] = heavier.inertias[
            model.platform_joint
        ] + payload_inertia(load)
        model = dataclasses.replace(model, model=heavier)

    def inv_dyn(q: Array, dq: Array, ddq: Array) -> Array:
        tau: Array = model.inverse_dynamics(q, dq, ddq).tau
        return tau

    return inv_dyn


def _paper(params: DeltaParameters, mass_model: str, payload_kg: float) -> InverseDynamics:
    model = PaperModel(params)
    mass = non_negative("payload_kg", payload_kg, "kg")

    def inv_dyn(q: Array, dq: Array, ddq: Array) -> Array:
        return model.inverse_dynamics(q, dq, ddq, mass)

    return inv_dyn


@dataclass(frozen=True)
class ModelKind:
    """One entry of :data:`MODELS`: its name, one line of help and
    ``make(params, mass_model, payload_kg) -> inv_dyn``."""

    name: str
    help: str
    make: Callable[[DeltaParameters, str, float], InverseDynamics]


#: The models a timing is planned on (the CLI's ``--model`` choices).
MODELS: Mapping[str, ModelKind] = MappingProxyType(
    {
        "full": ModelKind(
            "full",
            "the closed-loop multibody model (DeltaModel.inverse_dynamics, the full plant's)",
            _full,
        ),
        "paper": ModelKind(
            "paper", "the paper's simplified model (Eq. 12, PaperModel), payload as a mass", _paper
        ),
    }
)


def inverse_dynamics(
    model: str,
    params: DeltaParameters | None = None,
    mass_model: str = "distributed",
    payload_kg: float = 0.0,
) -> InverseDynamics:
    """``inv_dyn(q, dq, ddq) -> tau`` [N m] of ``model`` (a name of :data:`MODELS`) for the
    robot ``params`` carrying ``payload_kg`` [kg] (:func:`payload_of` on the full model, a
    point mass on the paper's)."""
    if not isinstance(model, str) or model not in MODELS:
        raise InvalidParameterError("model", model, f"one of {', '.join(MODELS)}")
    return MODELS[model].make(as_params(params), mass_model, payload_kg)


def motor_limits(name: str, value: Any, default: Array | None, unit: str) -> Array | None:
    """Per-motor limits (3,) [``unit``]: one number for all three, three numbers, or
    ``None`` (``default``). Each must be finite and > 0."""
    if value is None:
        return None if default is None else np.array(default, dtype=float)
    valid = f"a number > 0 [{unit}] or three of them (one per motor)"
    if isinstance(value, (bool, str, bytes, Mapping)):
        raise InvalidParameterError(name, value, valid)
    try:
        arr = np.array(value, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        raise InvalidParameterError(name, value, valid) from None
    if arr.size == 1:
        arr = np.repeat(arr, 3)
    if arr.size != 3 or not (np.isfinite(arr).all() and (arr > 0.0).all()):
        raise InvalidParameterError(name, value, valid)
    return arr


def urdf_effort(params: DeltaParameters | None = None, mass_model: str = "distributed") -> Array:
    """The motors' effort limits [N m] in the robot's URDF (the default torque limits)."""
    model = full_model(as_params(params), mass_model)
    return np.array(model.model.effortLimit[model.motor_v], dtype=float)
