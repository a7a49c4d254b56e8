"""The plants, and the models a model-based controller may be given, by name: the registries
that :func:`make_plant`, :func:`make_controller_model`, the command line, the sweeps and the
run files read."""

from __future__ import annotations

import importlib.util
import inspect
import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, cast

from ..defaults import PLANT_DT_MAX_S
from ..robot.model import MASS_MODELS
from ..robot.parameters import DeltaParameters
from ..validation import choice, known_keys, positive
from .base import Plant
from .full_model import FullModel
from .full_plant import FullPlant
from .mujoco_plant import MujocoPlant
from .paper_model import PaperModel
from .simplified_plant import SimplifiedPlant

__all__ = [
    "PlantEntry",
    "PLANTS",
    "PLANT_NAMES",
    "PAPER_PLANTS",
    "plant_entry",
    "make_plant",
    "plant_name",
    "plant_config",
    "default_plant_dt",
    "CONTROLLER_MODELS",
    "make_controller_model",
]

#: The models of the model-based controllers, by name: what each is.
CONTROLLER_MODELS: dict[str, str] = {
    "paper": "the paper's Eq. 12 (PaperModel)",
    "full": "the closed-loop multibody model with the mass model's rods (FullModel)",
}


def make_controller_model(
    kind: str = "paper",
    params: DeltaParameters | None = None,
    mass_model: str = "distributed",
) -> PaperModel | FullModel:
    """The model a model-based controller is given: ``kind`` of :data:`CONTROLLER_MODELS`,
    of the robot ``params`` (``None``: the paper's); ``mass_model`` ("distributed" or
    "lumped") for ``"full"``. :class:`InvalidParameterError` for another kind."""
    choice("controller_model", kind, CONTROLLER_MODELS)
    if kind == "full":
        return FullModel(params=params, mass_model=choice("mass_model", mass_model, MASS_MODELS))
    return PaperModel(params)


@dataclass(frozen=True)
class PlantEntry:
    """One plant of the registry.

    Attributes:
        name: its name (:func:`make_plant`'s first argument, ``--plant`` on the command line).
        build: its class; every keyword of its constructor is an option.
        description: one line.
        requires: the optional package it needs (``None``: none).
        install: the command that installs ``requires``.
    """

    name: str
    build: Callable[..., Plant]
    description: str
    requires: str | None = None
    install: str | None = None

    @property
    def options(self) -> tuple[str, ...]:
        """The keyword options of the plant's constructor, sorted."""
        params = inspect.signature(self.build).parameters.values()
        kinds = (inspect.Parameter.POSITIONAL_OR_KEYWORD, inspect.Parameter.KEYWORD_ONLY)
        return tuple(sorted(p.name for p in params if p.kind in kinds))

    @property
    def available(self) -> bool:
        """Whether the package it requires is installed (found, not imported)."""
        return self.requires is None or importlib.util.find_spec(self.requires) is not None

    @property
    def help(self) -> str:
        """The description, with what to install when the plant needs more."""
        return self.description if self.install is None else f"{self.description} ({self.install})"


#: Every plant, by name.
PLANTS: dict[str, PlantEntry] = {
    entry.name: entry
    for entry in (
        PlantEntry(
            "simplified",
            SimplifiedPlant,
            "the paper's model (Eq. 12) on the three motor angles",
        ),
        PlantEntry(
            "full",
            FullPlant,
            "the closed-loop multibody plant (Pinocchio's constrained dynamics)",
        ),
        PlantEntry(
            "mujoco",
            # its dt and time are read-only properties, which Plant declares as attributes
            cast("Callable[..., Plant]", MujocoPlant),
            "the same robot in MuJoCo",
            requires="mujoco",
            install="pip install 'delta-pin[mujoco]'",
        ),
    )
}
#: The names of :data:`PLANTS`, in order.
PLANT_NAMES: tuple[str, ...] = tuple(PLANTS)
#: The plants of the paper's comparison (reproduce and the study run these).
PAPER_PLANTS: tuple[str, ...] = ("simplified", "full")


def plant_entry(name: str) -> PlantEntry:
    """The registry's entry ``name`` (case and surrounding spaces do not matter).

    Raises:
        InvalidParameterError: an unknown name; the message lists the registry's.
    """
    key = name.strip().lower() if isinstance(name, str) else name
    return PLANTS[choice("plant", key, PLANT_NAMES)]


def make_plant(
    kind: str,
    *,
    dt: float | None = None,
    integrator: str | None = None,
    mass_model: str | None = None,
    params: DeltaParameters | None = None,
    **options: Any,
) -> Plant:
    """The plant ``kind`` of :data:`PLANTS`, built with the given options.

    Args:
        kind: a name of :data:`PLANT_NAMES`.
        dt: integration step [s] (``None``: the plant's default, 1 ms for ours).
        integrator: the plant's integrator (``None``: its default, RK4).
        mass_model: ``"distributed"`` or ``"lumped"`` rods; used by the plants that
            have one (the full plant), ignored by the others.
        params: the robot (``None``: the paper's).
        **options: other keywords of the plant's class (:attr:`PlantEntry.options`).

    Raises:
        InvalidParameterError: an unknown kind, an option the plant lacks (the message
            lists its options) or an invalid value.
        OptionalDependencyError: the plant needs a package that is not installed
            (:attr:`PlantEntry.install` says which).
    """
    entry = plant_entry(kind)
    if mass_model is not None:
        choice("mass_model", mass_model, MASS_MODELS)
    known_keys(f"{entry.name} plant option", options, entry.options)
    common = {"dt": dt, "integrator": integrator, "mass_model": mass_model, "params": params}
    kwargs = {k: v for k, v in common.items() if v is not None and k in entry.options}
    return entry.build(**kwargs, **options)


def plant_name(plant: object) -> str:
    """The registry name of ``plant``'s class, else its class name in lower case."""
    for entry in PLANTS.values():
        if isinstance(entry.build, type) and isinstance(plant, entry.build):
            return entry.name
    return type(plant).__name__.lower()


def plant_config(plant: object) -> dict[str, Any]:
    """How ``plant`` is set up, JSON-ready (the ``config.plant`` of a run's file)."""
    out: dict[str, Any] = {
        "kind": plant_name(plant),
        "class": type(plant).__name__,
        "dt_s": float(getattr(plant, "dt", math.nan)),
    }
    for attr in ("integrator", "coordinates", "mass_model"):
        if hasattr(plant, attr):
            out[attr] = getattr(plant, attr)
    if hasattr(plant, "torque_limit"):
        out["torque_limit_N_m"] = plant.torque_limit
    if hasattr(plant, "baumgarte"):  # (Kp [1/s^2], Kd [1/s])
        kp, kd = plant.baumgarte
        out["baumgarte_kp_per_s2"], out["baumgarte_kd_per_s"] = kp, kd
    for attr in ("friction", "encoder"):
        if getattr(plant, attr, None) is not None:
            out[attr] = repr(getattr(plant, attr))
    return out


def default_plant_dt(control_dt: float, max_dt: float = PLANT_DT_MAX_S) -> float:
    """The largest plant step [s] <= ``max_dt`` [s] that divides ``control_dt`` [s]."""
    period = positive("control_dt", control_dt, "s")
    n = max(1, math.ceil(period / positive("max_dt", max_dt, "s") - 1e-9))
    return period / n
