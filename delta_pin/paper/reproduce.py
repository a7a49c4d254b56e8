"""The reproduction of the paper's Section IV (Tables IV-V, Figs. 4-9): :func:`reproduce`.

It runs scenarios 1 and 2 x {PD, PD + BSNN} on the simplified plant (the paper's model) and
on the full closed-loop plant, prints the tables beside the paper's numbers, the errors at
the end of every rest and the acceptance checks, and writes into an output folder::

    results.json        all metrics, configuration, versions, wall times, checks
    tables.md           the tables in Markdown (ready for a page)
    runs/<name>.json    per run: metrics and configuration
    runs/<name>.csv     per run: the time series
    runs/<name>.npz     per run: arrays for the Meshcat playback (delta-pin play)
    runs/<name>.html    per run: a self-contained Meshcat animation
    fig4_trajectory.png, fig5_3d.png
    fig6_errors_scenario1_<plant>.png, fig7_torques_scenario1_<plant>.png
    fig8_errors_scenario2_<plant>.png, fig9_torques_scenario2_<plant>.png
    manifest.json       written last: every file's size and SHA-256, "complete": true

The folder is built in a staging folder beside it and swapped in whole
(:func:`delta_pin.files.staged_folder`). The runs and figures run on a process pool.
"""

from __future__ import annotations

import datetime as _dt
import os
import platform as _platform
import sys
import time
from collections.abc import Callable, Mapping, Sequence
from concurrent.futures import Future, as_completed
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO, Any

from ..dynamics.registry import PAPER_PLANTS as PLANT_KINDS
from ..dynamics.registry import default_plant_dt
from ..errors import InvalidParameterError
from ..files import MANIFEST, check_results_folder, staged_folder, write_text_atomic
from ..progress import ProgressBar
from ..provenance import provenance
from ..robot.parameters import DeltaParameters
from ..schema import metric_columns
from ..sim.jsonfile import write_json
from ..sim.plan import check_control_dt
from ..sim.results import RunResult, run_name
from ..sim.runner import DEFAULT_CONTROL_DT
from ..sim.scenarios import get_scenario
from ..trajectory.cycle import CartesianTrajectory, SampledReference, default_cycle
from ..validation import choices
from .batch_check import BatchAngles, batch_check_line, batch_job, largest_difference
from .checks import Check
from .data import PAPER_TABLES, paper_row_dict
from .jobs import RunDone, figure_job, group_figures, html_job, run_job
from .parallel import job_pool, raise_if_diverged, resolve_workers
from .report import report
from .tables import Key

__all__ = ["Reproduction", "reproduce"]


@dataclass
class Reproduction:
    """What :func:`reproduce` did.

    Attributes:
        out_dir: the output folder.
        results: every run, keyed (plant, scenario, controller).
        text: the printed report (tables, rest errors, checks).
        markdown: the content of ``tables.md``.
        checks: the acceptance checks per plant.
        files: every file written.
        wall_time: total wall-clock time [s]; run_times: per run [s].
        mass_model: the full plant's mass model.
    """

    out_dir: Path
    results: dict[Key, RunResult]
    text: str
    markdown: str
    checks: dict[str, list[Check]]
    files: list[Path] = field(default_factory=list)
    wall_time: float = 0.0
    run_times: dict[str, float] = field(default_factory=dict)
    mass_model: str = "distributed"

    def rows(self) -> list[dict[str, Any]]:
        """One row per run in the schema of every table (:mod:`delta_pin.schema`): ``plant``,
        ``scenario``, ``controller``, ``mass_model``, ``n_samples``, ``simulated_s`` and the
        run's :func:`~delta_pin.schema.metric_columns`; with a sweep's table they form one
        table (``pyarrow.concat_tables(..., promote_options="default")``)."""
        out = []
        for (plant, scenario, controller), run in self.results.items():
            row: dict[str, Any] = {
                "plant": plant,
                "scenario": int(scenario),
                "controller": controller,
                "mass_model": self.mass_model if plant == "full" else None,
                "n_samples": len(run),
                "simulated_s": float(run.t[-1]) if len(run) else 0.0,
            }
            row.update(metric_columns(run.metrics))
            out.append(row)
        return out

    @property
    def passed(self) -> bool:
        """Whether every check on the simplified plant holds (the binding ones)."""
        return all(c.passed for c in self.checks.get("simplified", []))


def reproduce(
    out_dir: str | Path,
    plants: Sequence[str] = PLANT_KINDS,
    scenarios: Sequence[int] = (1, 2),
    controllers: Sequence[str] = ("pd", "pd-bsnn"),
    progress: bool = True,
    *,
    figures: bool = True,
    html: bool = True,
    control_dt: float = DEFAULT_CONTROL_DT,
    mass_model: str = "distributed",
    trajectory: CartesianTrajectory | None = None,
    params: DeltaParameters | None = None,
    controller_options: Mapping[str, Mapping[str, Any]] | None = None,
    stream: IO[str] | None = None,
    workers: int | None = None,
) -> Reproduction:
    """Run the paper's comparison and write tables, results and figures.

    Args:
        out_dir: output folder. It is built in a staging folder beside it and swapped in
            whole, with ``manifest.json`` written last (:func:`delta_pin.files.staged_folder`):
            an interrupted or diverging run leaves the folder as it was. An existing folder
            must be empty or one that reproduce or study wrote, unchanged and holding
            nothing else (:func:`delta_pin.files.check_results_folder`, before any work);
            the study's files there are kept.
        plants: among "simplified" (the paper's model) and "full".
        scenarios: among 1 (no payload) and 2 (1 kg from pick to place).
        controllers: names of :func:`controllers.make_controller`; improvements
            are over "pd" when it is among them.
        progress: show a progress bar on stderr.
        figures: write the PNG figures.
        html: write ``runs/<name>.html`` per run: a self-contained Meshcat animation
            of the motion with the desired and actual paths (plays offline).
        control_dt: control period [s] (1 ms: 1 kHz).
        mass_model: the full plant's mass model ("distributed" or "lumped").
        trajectory: the cycle (default :func:`~delta_pin.trajectory.default_cycle`).
        params: the robot (default: the paper's).
        controller_options: per controller name, keyword arguments of its class.
        stream: where the report is printed (default stdout; ``None`` there).
        workers: processes that run the cases and draw the figures (default: the CPUs
            this process may use; 1: all in this process). The results do not depend on it.

    Returns:
        A :class:`Reproduction`.

    Raises:
        InvalidParameterError: unknown plant, scenario or controller, a bad ``workers``,
            or a ``control_dt`` that cannot resolve the cycle (before anything is written).
        ModelFileError: a file stands where ``out_dir`` is to be.
        SimulationDivergedError: a run diverged (its ``partial`` result attached); the
            folder is left as it was.
    """
    import controllers as ctl

    t_start = time.perf_counter()
    plant_list = choices("plants", plants, PLANT_KINDS)
    scen_list = [get_scenario(s).number for s in scenarios]
    if not scen_list:
        raise InvalidParameterError("scenarios", scenarios, "at least one of 1, 2")
    scen_list = list(dict.fromkeys(scen_list))
    ctrl_list = choices(
        "controllers", [str(c).strip().lower() for c in controllers], ctl.CONTROLLER_NAMES
    )
    n_workers = resolve_workers(workers)
    out, _ = check_results_folder(out_dir, "reproduce")
    traj = default_cycle(params) if trajectory is None else trajectory
    control_dt = check_control_dt(traj, control_dt)
    ref = traj.precompute(control_dt)
    opts = dict(controller_options or {})
    stream = sys.stdout if stream is None else stream
    config = {
        "plants": plant_list,
        "scenarios": scen_list,
        "controllers": ctrl_list,
        "control_dt_s": control_dt,
        "control_rate_Hz": 1.0 / control_dt,
        "plant_dt_s": default_plant_dt(control_dt),
        "mass_model": mass_model,
        "controller_options": opts,
        "cycle": traj.to_dict(units=True),
        "scenario_definitions": {str(s): get_scenario(s).to_dict() for s in scen_list},
    }
    created = _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds")
    about = {"job": "reproduce", "created_utc": created, **provenance()}

    cases = [(p, s, c) for p in plant_list for s in scen_list for c in ctrl_list]
    with staged_folder(out, about) as stage:
        done = _run_all(
            stage, cases, traj, ref, control_dt, mass_model, params, opts, html, figures,
            n_workers, progress,
        )  # fmt: skip
        results = done.results
        text_parts, markdown, tables, rests, checks = report(
            results, traj, control_dt, mass_model, plant_list, scen_list, ctrl_list
        )
        if done.batch is not None:
            text_parts.append(batch_check_line(results, done.batch))
        files = [*done.files, write_text_atomic(stage / "tables.md", markdown)]
        wall = time.perf_counter() - t_start
        summary = {
            "paper": "Escorcia-Hernandez et al., CoDIT 2019: PD vs PD + B-spline neural network",
            "created_utc": created,
            "versions": about["versions"],
            "commit": about["commit"],
            "machine": {
                "platform": _platform.platform(),
                "cpu_count": os.cpu_count(),
                "workers": n_workers,
            },
            "config": config,
            "paper_tables": {
                str(s): {c: paper_row_dict(row) for c, row in rows.items()}
                for s, rows in PAPER_TABLES.items()
            },
            "tables": tables,
            "rest_errors": rests,
            "acceptance": {p: [c.to_dict() for c in cks] for p, cks in checks.items()},
            "runs": {res.name: res.to_dict() for res in results.values()},
            "batch_check": None
            if done.batch is None
            else {
                "largest_angle_difference_rad": largest_difference(results, done.batch[0]),
                "wall_time_s": done.batch[1],
            },
            "wall_time_s": {
                "total": wall,
                "figures": done.figure_time,
                "playbacks": done.playback_time,
                "runs": done.run_times,
            },
        }
        files.append(write_json(stage / "results.json", summary))
    files = [out / f.relative_to(stage) for f in files] + [out / MANIFEST]
    text_parts.append(
        f"Wrote {len(files)} files to {out}. Total wall time {wall:.1f} s on {n_workers} "
        f"worker{'s' if n_workers > 1 else ''} (runs {sum(done.run_times.values()):.1f} s, "
        f"figures {done.figure_time:.1f} s, playbacks {done.playback_time:.1f} s, summed over "
        "the jobs).\n"
    )
    text = "\n".join(text_parts)
    print(text, file=stream, end="")
    return Reproduction(
        out, results, text, markdown, checks, files, wall, done.run_times, mass_model
    )


@dataclass
class _Done:
    results: dict[Key, RunResult]
    files: list[Path]
    run_times: dict[str, float]
    figure_time: float
    playback_time: float = 0.0
    batch: BatchAngles | None = None


def _run_all(
    stage: Path,
    cases: Sequence[Key],
    traj: CartesianTrajectory,
    ref: SampledReference,
    control_dt: float,
    mass_model: str,
    params: DeltaParameters | None,
    opts: Mapping[str, Any],
    html: bool,
    figures: bool,
    workers: int,
    progress: bool,
) -> _Done:
    """Every run, figure and playback on ``workers`` processes, their files in ``stage``. The
    runs are submitted first (the full plant's, the longest, before the others); a plant and
    scenario's figures, and each run's playback, as soon as its runs are back (with one
    worker, after the last run). The bar counts the runs' steps, then shows the stage
    "figures and playbacks k/N" until the last file is written."""
    runs_dir = stage / "runs"
    runs_dir.mkdir(parents=True, exist_ok=True)
    bar = ProgressBar("step", len(cases) * len(ref), enabled=progress, unit_scale=True)
    serial = workers == 1
    order = sorted(cases, key=lambda k: k[0] != "full") if not serial else list(cases)
    results: dict[Key, RunResult] = {}
    files: list[Path] = []
    run_times: dict[str, float] = {}
    groups = {k[:2] for k in cases}
    n_outputs = (2 + 2 * len(groups) if figures else 0) + (len(cases) if html else 0)
    times = {"figure": 0.0, "playback": 0.0}
    try:
        with job_pool(workers) as pool:
            runs: list[Future[RunDone]] = []
            for key in order:
                name = run_name(*key)
                runs.append(
                    pool.submit(
                        run_job,
                        key,
                        traj,
                        ref,
                        control_dt,
                        mass_model,
                        params,
                        opts.get(key[2]),
                        runs_dir,
                        bar.part(name) if serial else None,
                    )  # fmt: skip
                )
                if serial:
                    bar.finish_part(name, len(ref))
            full = [k for k in cases if k[0] == "full"]
            check = (
                pool.submit(batch_job, full, traj, control_dt, mass_model, params, opts)
                if full
                else None
            )
            outputs: dict[Future[tuple[Path, float]], str] = {}
            later: list[tuple[str, Callable[..., tuple[Path, float]], tuple[Any, ...]]] = []

            def output(kind: str, fn: Callable[..., tuple[Path, float]], *args: Any) -> None:
                """Submit a file's job now, or (one worker) after the runs."""
                if serial:
                    later.append((kind, fn, args))
                else:
                    outputs[pool.submit(fn, *args)] = kind

            if figures:
                output("figure", figure_job, "trajectory", stage / "fig4_trajectory.png", traj)
                output("figure", figure_job, "path3d", stage / "fig5_3d.png", traj)
            for fut in as_completed(runs):
                key, res, written, seconds = fut.result()
                results[key] = raise_if_diverged(res)
                files.extend(written)
                run_times[run_name(*key)] = seconds
                if not serial:
                    bar.finish_part(run_name(*key), len(ref))
                if html:
                    output("playback", html_job, res, runs_dir / f"{run_name(*key)}.html")
                p, s, _ = key
                if figures and all(k in results for k in cases if k[:2] == (p, s)):
                    group = {c: results[(p, s, c)] for pp, ss, c in cases if (pp, ss) == (p, s)}
                    for kind, path in group_figures(stage, p, s):
                        output("figure", figure_job, kind, path, group)
            written_files = 0

            def show() -> None:
                if n_outputs:
                    bar.stage(f"figures and playbacks {written_files}/{n_outputs}")

            show()
            for kind, fn, args in later:  # one worker: each job runs as it is submitted
                outputs[pool.submit(fn, *args)] = kind
                written_files += 1
                show()
            for out_fut in as_completed(outputs):
                path, seconds = out_fut.result()
                files.append(path)
                times[outputs[out_fut]] += seconds
                if not serial:
                    written_files += 1
                    show()
            batch = None if check is None else check.result()
    finally:
        bar.close()
    results = {k: results[k] for k in cases}  # the order of the cases, whatever the finish
    ordered_times = {run_name(*k): run_times[run_name(*k)] for k in cases}
    return _Done(results, files, ordered_times, times["figure"], times["playback"], batch)
