"""The reproduction of the paper's Section IV (Tables IV-V, Figs. 4-9): :func:`reproduce`.

It runs scenarios 1 and 2 x {PD, PD + BSNN} on the simplified plant (the paper's model) and
on the full closed-loop plant, prints the tables beside the paper's numbers, the errors at
the end of every rest and the acceptance checks, and writes into an output folder::

    results.json        all metrics, configuration, versions, wall times, checks
    tables.md           the tables in Markdown (ready for the README)
    runs/<name>.json    per run: metrics and configuration
    runs/<name>.csv     per run: the time series
    runs/<name>.npz     per run: arrays for the Meshcat playback (delta-pin play)
    runs/<name>.html    per run: a self-contained Meshcat animation
    fig4_trajectory.png, fig5_3d.png
    fig6_errors_scenario1_<plant>.png, fig7_torques_scenario1_<plant>.png
    fig8_errors_scenario2_<plant>.png, fig9_torques_scenario2_<plant>.png

Every file is written to a temporary name and renamed.
"""

from __future__ import annotations

import datetime as _dt
import os
import platform as _platform
import sys
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO, Any

from ..dynamics.registry import PAPER_PLANTS as PLANT_KINDS
from ..dynamics.registry import default_plant_dt
from ..errors import InvalidParameterError
from ..files import atomic_write
from ..robot.parameters import DeltaParameters
from ..sim.jsonfile import write_json
from ..sim.results import RunResult, run_name
from ..sim.runner import DEFAULT_CONTROL_DT
from ..sim.scenarios import get_scenario
from ..trajectory.cycle import CartesianTrajectory, default_cycle
from ..validation import choices
from .checks import Check, acceptance_checks
from .data import PAPER_TABLES, TABLE_NAMES
from .running import Progress, output_folder, run_case, versions
from .tables import Key, format_rest_table, format_table, rest_rows, table_rows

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
    """

    out_dir: Path
    results: dict[Key, RunResult]
    text: str
    markdown: str
    checks: dict[str, list[Check]]
    files: list[Path] = field(default_factory=list)
    wall_time: float = 0.0
    run_times: dict[str, float] = field(default_factory=dict)

    @property
    def passed(self) -> bool:
        """Whether every check on the simplified plant holds (the binding ones)."""
        return all(c.passed for c in self.checks.get("simplified", []))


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
) -> Reproduction:
    """Run the paper's comparison and write tables, results and figures.

    Args:
        out_dir: output folder (created; existing files of the same names are replaced).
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

    Returns:
        A :class:`Reproduction`.

    Raises:
        InvalidParameterError: unknown plant, scenario or controller.
        SimulationDivergedError: a run diverged (its ``partial`` result attached;
            the runs finished before it are saved).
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
    out = output_folder(out_dir)
    runs_dir = out / "runs"
    runs_dir.mkdir(parents=True, exist_ok=True)
    traj = default_cycle(params) if trajectory is None else trajectory
    ref = traj.precompute(control_dt)
    opts = dict(controller_options or {})
    stream = sys.stdout if stream is None else stream

    cases = [(p, s, c) for p in plant_list for s in scen_list for c in ctrl_list]
    bar = Progress(len(cases) * len(ref), progress)
    results: dict[Key, RunResult] = {}
    files: list[Path] = []
    run_times: dict[str, float] = {}
    try:
        for p, s, c in cases:
            name = run_name(p, s, c)
            t0 = time.perf_counter()
            res = run_case(
                p, c, get_scenario(s), traj, ref, control_dt, mass_model, params,
                opts.get(c), bar.start(name), name,
            )  # fmt: skip
            results[(p, s, c)] = res
            files.extend(res.save(runs_dir).values())
            if html:
                files.append(_export_html(res, runs_dir / f"{name}.html"))
            run_times[name] = time.perf_counter() - t0
    finally:
        bar.close()

    # Report.
    text_parts: list[str] = []
    md_parts: list[str] = [
        "# Reproduction of Escorcia-Hernandez et al. (CoDIT 2019), Tables IV-V\n",
        f"Cycle: {traj.name or 'custom'} ({traj.duration:g} s), control at "
        f"{1.0 / control_dt:g} Hz; full plant mass model: {mass_model}. "
        "RMSE_C: Eq. 19 [cm]; RMSE_J: Eq. 20 over the three joints [deg]; improvement "
        "over PD [%]. Steady-state errors: mean norm over the last 50 ms of each rest.\n",
    ]
    tables: dict[str, dict[str, Any]] = {}
    rests: dict[str, dict[str, Any]] = {}
    checks: dict[str, list[Check]] = {}
    for p in plant_list:
        tables[p], rests[p] = {}, {}
        for s in scen_list:
            sc = get_scenario(s)
            title = f"{TABLE_NAMES.get(s, f'Scenario {s}')}: scenario {s} ({sc.name}), {p} plant"
            rows = table_rows(results, p, s, ctrl_list)
            tables[p][str(s)] = rows
            text_parts.append(format_table(rows, title))
            md_parts.append(format_table(rows, title, markdown=True))
            rrows = rest_rows(results, p, s, ctrl_list)
            rests[p][str(s)] = rrows
            rtitle = f"Steady-state error at the end of each rest: scenario {s}, {p} plant"
            text_parts.append(format_rest_table(rrows, rtitle, ctrl_list))
            md_parts.append(format_rest_table(rrows, rtitle, ctrl_list, markdown=True))
        checks[p] = acceptance_checks(results, p)
    for p, cks in checks.items():
        if not cks:
            continue
        kind = "binding" if p == "simplified" else "reported"
        text_parts.append(
            f"Acceptance checks, {p} plant ({kind}):\n" + "\n".join(c.line() for c in cks) + "\n"
        )
        md_parts.append(
            f"**Acceptance checks, {p} plant ({kind})**\n\n"
            + "\n".join(f"- {c.line()}" for c in cks)
            + "\n"
        )

    # Figures.
    t_fig = time.perf_counter()
    if figures:
        files.extend(_write_figures(out, traj, results, plant_list, scen_list, ctrl_list))
    fig_time = time.perf_counter() - t_fig

    markdown = "\n".join(md_parts)
    with atomic_write(out / "tables.md") as fh:
        fh.write(markdown)
    files.append(out / "tables.md")
    wall = time.perf_counter() - t_start
    summary = {
        "paper": "Escorcia-Hernandez et al., CoDIT 2019: PD vs PD + B-spline neural network",
        "created_utc": _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds"),
        "versions": versions(),
        "machine": {"platform": _platform.platform(), "cpu_count": os.cpu_count()},
        "config": {
            "plants": plant_list,
            "scenarios": scen_list,
            "controllers": ctrl_list,
            "control_dt_s": control_dt,
            "plant_dt_s": default_plant_dt(control_dt),
            "mass_model": mass_model,
            "controller_options": opts,
            "cycle": traj.to_dict(),
            "scenario_definitions": {str(s): get_scenario(s).to_dict() for s in scen_list},
        },
        "paper_tables": {
            str(s): {c: row.__dict__ for c, row in rows.items()} for s, rows in PAPER_TABLES.items()
        },
        "tables": tables,
        "rest_errors": rests,
        "acceptance": {p: [c.__dict__ for c in cks] for p, cks in checks.items()},
        "runs": {res.name: res.to_dict() for res in results.values()},
        "wall_time_s": {"total": wall, "figures": fig_time, "runs": run_times},
    }
    files.append(write_json(out / "results.json", summary))
    text_parts.append(
        f"Wrote {len(files)} files to {out}. Total wall time {wall:.1f} s "
        f"(runs {sum(run_times.values()):.1f} s, figures {fig_time:.1f} s).\n"
    )
    text = "\n".join(text_parts)
    print(text, file=stream, end="")
    return Reproduction(out, results, text, markdown, checks, files, wall, run_times)


def _write_figures(
    out: Path,
    traj: CartesianTrajectory,
    results: Mapping[Key, RunResult],
    plants: Sequence[str],
    scenarios: Sequence[int],
    controllers: Sequence[str],
) -> list[Path]:
    from . import figures as fg

    paths = [
        fg.save_figure(fg.trajectory_figure(traj), out / "fig4_trajectory.png"),
        fg.save_figure(fg.path_3d_figure(traj), out / "fig5_3d.png"),
    ]
    numbers = {1: (6, 7), 2: (8, 9)}
    for p in plants:
        for s in scenarios:
            runs = {c: results[(p, s, c)] for c in controllers if (p, s, c) in results}
            if not runs:
                continue
            n_err, n_tau = numbers.get(s, (0, 0))
            pre_e = f"fig{n_err}_" if n_err else ""
            pre_t = f"fig{n_tau}_" if n_tau else ""
            paths.append(
                fg.save_figure(
                    fg.tracking_error_figure(runs), out / f"{pre_e}errors_scenario{s}_{p}.png"
                )
            )
            paths.append(
                fg.save_figure(fg.torque_figure(runs), out / f"{pre_t}torques_scenario{s}_{p}.png")
            )
    return paths
