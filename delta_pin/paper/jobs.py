"""The reproduce job's units of work, each a top-level function of picklable arguments (so a
spawn-started worker can run it): one closed-loop run with its files, one figure."""

from __future__ import annotations

import time
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

from ..errors import SimulationDivergedError
from ..robot.parameters import DeltaParameters
from ..sim.results import RunResult, run_name
from ..sim.scenarios import get_scenario
from ..trajectory.cycle import CartesianTrajectory, SampledReference
from .parallel import Diverged
from .running import run_case
from .tables import Key

__all__ = ["RunDone", "run_job", "html_job", "figure_job", "FIGURE_NUMBERS"]

#: The paper's figure numbers of the errors and torques, per scenario.
FIGURE_NUMBERS: dict[int, tuple[int, int]] = {1: (6, 7), 2: (8, 9)}

#: (key, result or its divergence, files written, wall time [s]).
RunDone = tuple[Key, "RunResult | Diverged", list[Path], float]


def _export_html(res: RunResult, path: Path) -> Path:
    """The run as an offline Meshcat animation (30 frames per second)."""
    from ..view import export_html

    arrays = res.replay_arrays()
    return export_html(
        path,
        arrays["t"],
        arrays["q"],
        arrays["x_desired"],
        arrays["x"],
        arrays["payload"],
        30.0,
        payload_mass=float(arrays["payload_mass"]) if "payload_mass" in arrays else None,
    )


def run_job(
    key: Key,
    trajectory: CartesianTrajectory,
    ref: SampledReference,
    control_dt: float,
    mass_model: str,
    params: DeltaParameters | None,
    options: Mapping[str, Any] | None,
    runs_dir: Path,
    progress: Callable[[int, int], None] | None = None,
) -> RunDone:
    """Run the case ``key`` = (plant, scenario, controller) and write its files into
    ``runs_dir`` (the playback is :func:`html_job`'s); a divergence comes back as a
    :class:`Diverged` (nothing written)."""
    p, s, c = key
    name = run_name(p, s, c)
    t0 = time.perf_counter()
    try:
        res = run_case(
            p, c, get_scenario(s), trajectory, ref, control_dt, mass_model, params,
            options, progress, name,
        )  # fmt: skip
    except SimulationDivergedError as exc:
        return key, Diverged(exc), [], time.perf_counter() - t0
    files = list(res.save(runs_dir).values())
    return key, res, files, time.perf_counter() - t0


def html_job(res: RunResult, path: Path) -> tuple[Path, float]:
    """Write the run's playback (a self-contained Meshcat animation) at ``path``; returns
    the path and the wall time [s]."""
    t0 = time.perf_counter()
    return _export_html(res, path), time.perf_counter() - t0


def figure_job(kind: str, path: Path, data: Any) -> tuple[Path, float]:
    """Draw and save one figure: ``kind`` "trajectory" or "path3d" (``data``: the cycle),
    "errors" or "torques" (``data``: the runs by controller). Returns the path and the wall
    time [s]."""
    from . import figures as fg

    t0 = time.perf_counter()
    draws: dict[str, Callable[[Any], Any]] = {
        "trajectory": fg.trajectory_figure,
        "path3d": fg.path_3d_figure,
        "errors": fg.tracking_error_figure,
        "torques": fg.torque_figure,
    }
    draw = draws[kind]
    fg.save_figure(draw(data), path)
    return path, time.perf_counter() - t0


def group_figures(out: Path, plant: str, scenario: int) -> list[tuple[str, Path]]:
    """The error and torque figures of one plant and scenario: (kind, path)."""
    n_err, n_tau = FIGURE_NUMBERS.get(scenario, (0, 0))
    pre_e = f"fig{n_err}_" if n_err else ""
    pre_t = f"fig{n_tau}_" if n_tau else ""
    return [
        ("errors", out / f"{pre_e}errors_scenario{scenario}_{plant}.png"),
        ("torques", out / f"{pre_t}torques_scenario{scenario}_{plant}.png"),
    ]
