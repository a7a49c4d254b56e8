"""The reproduce job's check of the batch engine: its full-plant runs again on
:func:`delta_pin.batch.engine.run_batch` (the closed-form reduced dynamics, compiled), the
largest difference of the motor angles from Pinocchio's runs printed beside the tables. The
tables themselves stay Pinocchio's."""

from __future__ import annotations

import time
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from ..robot.parameters import DeltaParameters
from ..sim.config import RunConfig
from ..sim.results import RunResult, run_name
from ..trajectory.cycle import CartesianTrajectory
from .tables import Key

__all__ = ["BatchAngles", "batch_job", "batch_check_line", "largest_difference"]

#: Per run name, the batch engine's true motor angles (N, 3) [rad] (``None``: it stopped or
#: failed, with the reason), and the wall time of the batch [s].
BatchAngles = tuple[dict[str, "np.ndarray | str"], float]


def batch_job(
    keys: Sequence[Key],
    trajectory: CartesianTrajectory,
    control_dt: float,
    mass_model: str,
    params: DeltaParameters | None,
    options: Mapping[str, Mapping[str, Any]],
) -> BatchAngles:
    """The cases ``keys`` = (plant, scenario, controller) as one batch; each case as
    :func:`~delta_pin.paper.running.run_case` configures it."""
    from ..batch.engine import run_batch

    t0 = time.perf_counter()
    configs = [
        RunConfig(
            controller=c,
            plant=p,
            scenario=s,
            mass_model=mass_model,
            control_rate_hz=1.0 / control_dt,
            controller_options=dict(options.get(c) or {}),
        )
        for p, s, c in keys
    ]
    names = [run_name(*k) for k in keys]
    outcomes = run_batch(configs, trajectory, params, names=names)
    angles: dict[str, np.ndarray | str] = {}
    for name, out in zip(names, outcomes, strict=True):
        if out.error is not None or not isinstance(out.result, RunResult):
            angles[name] = f"{type(out.error).__name__}: {out.error}"
        else:  # recorded (run_batch's default): a RunResult
            angles[name] = out.result.q_true
    return angles, time.perf_counter() - t0


def largest_difference(results: Mapping[Key, RunResult], angles: Mapping[str, Any]) -> float:
    """The largest |q_batch - q| [rad] over the runs of ``angles`` and their samples (inf if
    a run stopped on one side only or the lengths differ)."""
    worst = 0.0
    for key, res in results.items():
        name = run_name(*key)
        if name not in angles:
            continue
        q = angles[name]
        if isinstance(q, str) or np.shape(q) != res.q_true.shape:
            return float("inf")
        diff = float(np.max(np.abs(np.asarray(q) - res.q_true), initial=0.0))
        worst = max(worst, diff if np.isfinite(diff) else float("inf"))
    return worst


def batch_check_line(results: Mapping[Key, RunResult], batch: BatchAngles) -> str:
    """The report's line: the largest angle difference and what the batch took."""
    angles, seconds = batch
    stops = [f"{n} ({q})" for n, q in angles.items() if isinstance(q, str)]
    line = (
        f"Batch engine check: the {len(angles)} full-plant runs again on the compiled batch "
        f"engine (closed-form reduced dynamics, {seconds:.2f} s): largest motor angle "
        f"difference from Pinocchio's {largest_difference(results, angles):.3e} rad."
    )
    if stops:
        line += " Stopped in the batch: " + "; ".join(stops) + "."
    return line + "\n"
