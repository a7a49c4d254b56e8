"""A timed cycle run on the full closed-loop plant (:func:`run_timing`): tracking error,
and how often and by how much the controller's torque exceeds the motors' limits, with
the plant's torque saturation off or on. Errors [cm], torques [N m], times [s]."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..sim.building import build_run
from ..sim.config import RunConfig
from ..sim.runner import run_closed_loop
from ..validation import choice
from .planner import Timing

__all__ = ["TrackedRun", "run_timing", "CONTROLLERS"]

#: The controllers a timing is run with: name -> (controller, its model).
CONTROLLERS: Mapping[str, tuple[str, str]] = {
    "computed-torque": ("computed-torque", "full"),
    "pd-bsnn": ("pd-bsnn", "paper"),
}


@dataclass(frozen=True)
class TrackedRun:
    """One closed-loop run of a timed cycle on the full plant.

    Attributes:
        controller: the controller's name. saturated: whether the plant clipped the torque.
        complete: whether the run reached its end (``False``: it diverged; the figures are
            those of the part run).
        rmse_cartesian_cm, max_cartesian_error_cm: the platform's tracking error [cm].
        over_fraction: the fraction of control periods whose commanded torque exceeds a
            limit (any motor).
        peak_over_percent: the largest commanded |tau| past its limit [% of the limit]
            (<= 0: within).
        peak_torque_N_m: the largest commanded |tau| [N m].
    """

    controller: str
    saturated: bool
    complete: bool
    rmse_cartesian_cm: float
    max_cartesian_error_cm: float
    over_fraction: float
    peak_over_percent: float
    peak_torque_N_m: float

    def summary(self) -> dict[str, Any]:
        """JSON-ready figures (units in the keys)."""
        return dict(self.__dict__)


def run_timing(
    timing: Timing,
    controller: str = "computed-torque",
    *,
    saturate: bool = False,
    control_rate_hz: float = 1000.0,
) -> TrackedRun:
    """Run ``timing``'s cycle on the full plant (its robot and rods) carrying the timing's
    payload on the payload's segments, with ``controller`` (:data:`CONTROLLERS`:
    computed torque on the full model, or PD + BSNN; neither knows the payload, as in
    study 1: computed torque's ``payload`` option is 0), the plant's torque saturation at the
    smallest of the timing's limits when ``saturate``; the run is a
    :class:`~delta_pin.sim.config.RunConfig` case, as ``simulate`` builds one."""
    choice("controller", controller, tuple(CONTROLLERS))
    name, model = CONTROLLERS[controller]
    carries = timing.payload_kg > 0.0
    limit = float(timing.torque_limit_N_m.min())
    config = RunConfig(
        controller=name,
        controller_model=model,
        plant="full",
        mass_model=timing.mass_model,
        scenario=2 if carries else 1,
        payload_mass_kg=timing.payload_kg if carries else None,
        control_rate_hz=control_rate_hz,
        torque_limit_Nm=limit if saturate else None,
    )
    parts = build_run(config, timing.cycle, timing.params)
    res = run_closed_loop(
        parts.plant,
        parts.controller,
        parts.trajectory,
        parts.scenario,
        parts.control_dt,
        duration=parts.duration,
        max_error=parts.max_error,
    )
    e = np.linalg.norm(res.x - res.x_desired, axis=1) * 100.0
    ratio = np.abs(res.tau) / timing.torque_limit_N_m
    return TrackedRun(
        controller,
        saturate,
        bool(res.complete),
        float(np.sqrt(np.mean(e**2))),
        float(e.max()),
        float((ratio.max(axis=1) > 1.0).mean()),
        float(100.0 * (ratio.max() - 1.0)),
        float(np.abs(res.tau).max()),
    )
