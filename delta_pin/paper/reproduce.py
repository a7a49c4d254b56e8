"""The reproduction of the paper's Section IV: Tables IV-V and Figs. 4-9.

:func:`reproduce` runs scenarios 1 and 2 x {PD, PD + BSNN} on the simplified
plant (the paper's model, as the paper did) and on the full closed-loop plant,
prints Tables IV and V beside the paper's numbers (one pair per plant), the
steady-state error at the end of every rest, the acceptance checks of the
project, and writes into an output folder::

    results.json        all metrics, configuration, versions, wall times, checks
    tables.md           the tables in Markdown (ready for the README)
    runs/<name>.json    per run: metrics and configuration
    runs/<name>.csv     per run: the time series
    runs/<name>.npz     per run: arrays for the Meshcat playback (delta-pin play)
    fig4_trajectory.png, fig5_3d.png
    fig6_errors_scenario1_<plant>.png, fig7_torques_scenario1_<plant>.png
    fig8_errors_scenario2_<plant>.png, fig9_torques_scenario2_<plant>.png

Every file is written to a temporary name and renamed. :func:`study` is the
longer comparison of the README (BSNN orders 1-4 and both training signals
against PD, PID and the model-based baselines, on both plants), written to
``study.md`` and ``study.json``.
"""

from __future__ import annotations

import datetime as _dt
import math
import os
import platform as _platform
import sys
import time
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO, Any

from ..errors import InvalidParameterError, SimulationDivergedError
from ..robot.parameters import DeltaParameters
from ..sim.metrics import improvement_percent
from ..sim.runner import (
    DEFAULT_CONTROL_DT,
    PLANT_KINDS,
    RunResult,
    Scenario,
    atomic_write,
    default_plant_dt,
    get_scenario,
    make_model,
    make_plant,
    run_closed_loop,
    run_name,
    write_json,
)
from ..trajectory.cycle import CartesianTrajectory, SampledReference, default_cycle

__all__ = [
    "PaperRow",
    "PAPER_TABLES",
    "TABLE_NAMES",
    "CONTROLLER_LABELS",
    "Check",
    "Reproduction",
    "reproduce",
    "table_rows",
    "rest_rows",
    "acceptance_checks",
    "format_table",
    "format_rest_table",
    "StudyCase",
    "STUDY_CASES",
    "study",
]


@dataclass(frozen=True)
class PaperRow:
    """One row of the paper's Tables IV-V: RMSE_C [cm], its improvement over PD [%],
    RMSE_J [deg], its improvement [%]."""

    rmse_c_cm: float
    improvement_c: float
    rmse_j_deg: float
    improvement_j: float


#: The paper's Tables IV (scenario 1) and V (scenario 2).
PAPER_TABLES: dict[int, dict[str, PaperRow]] = {
    1: {
        "pd": PaperRow(0.0239, 0.0, 0.0614, 0.0),
        "pd-bsnn": PaperRow(0.0067, 71.81, 0.0138, 77.61),
    },
    2: {
        "pd": PaperRow(0.0343, 0.0, 0.0674, 0.0),
        "pd-bsnn": PaperRow(0.0214, 37.67, 0.0450, 33.16),
    },
}
#: The paper's table of each scenario.
TABLE_NAMES: dict[int, str] = {1: "Table IV", 2: "Table V"}
#: Display names of the controllers.
CONTROLLER_LABELS: dict[str, str] = {
    "pd": "PD",
    "pd-bsnn": "PD BSNN",
    "pid": "PID",
    "pd-gravity": "PD + gravity",
    "computed-torque": "Computed torque",
}
#: Acceptance thresholds (issue 4): PD's RMSE_J within this factor of the paper's ...
PD_FACTOR = 3.0
#: ... and PD + BSNN's improvements [%] at least these, per scenario.
MIN_IMPROVEMENT: dict[int, float] = {1: 60.0, 2: 30.0}
#: Rests at least this long [s] must see PD + BSNN halve PD's steady-state error.
LONG_REST = 3.0


def _label(ctrl: str) -> str:
    return CONTROLLER_LABELS.get(ctrl, ctrl)


def _versions() -> dict[str, str]:
    import matplotlib
    import numpy
    import pinocchio

    from .._version import __version__

    return {
        "delta_pin": __version__,
        "python": _platform.python_version(),
        "numpy": numpy.__version__,
        "pinocchio": pinocchio.__version__,
        "matplotlib": matplotlib.__version__,
    }


# --------------------------------------------------------------------------------------
# Tables


Key = tuple[str, int, str]  # (plant, scenario, controller)


def table_rows(
    results: Mapping[Key, RunResult], plant: str, scenario: int, controllers: Sequence[str]
) -> list[dict[str, Any]]:
    """The rows of Table IV / V for one plant: per controller, RMSE_C [cm],
    RMSE_J [deg], their improvements over PD [%] (``None`` without a PD run) and
    the paper's values (``None`` where the paper has none)."""
    base = results.get((plant, scenario, "pd"))
    rows: list[dict[str, Any]] = []
    for ctrl in controllers:
        res = results.get((plant, scenario, ctrl))
        if res is None:
            continue
        m = res.metrics
        imp_c = imp_j = None
        if base is not None:
            imp_c = improvement_percent(base.metrics.rmse_cartesian_cm, m.rmse_cartesian_cm)
            imp_j = improvement_percent(base.metrics.rmse_joint_deg, m.rmse_joint_deg)
        paper = PAPER_TABLES.get(scenario, {}).get(ctrl)
        rows.append(
            {
                "controller": ctrl,
                "label": _label(ctrl),
                "rmse_c_cm": m.rmse_cartesian_cm,
                "improvement_c": imp_c,
                "rmse_j_deg": m.rmse_joint_deg,
                "improvement_j": imp_j,
                "paper": None if paper is None else paper.__dict__.copy(),
                "max_cartesian_error_cm": m.max_cartesian_error_cm,
                "max_joint_error_deg": max(m.max_joint_error_deg),
                "torque_rms_nm": None if m.torque_rms is None else list(m.torque_rms),
            }
        )
    return rows


def _num(value: float | None, fmt: str) -> str:
    if value is None or not math.isfinite(value):
        return "-"
    return format(value, fmt)


def format_table(rows: Sequence[Mapping[str, Any]], title: str, markdown: bool = False) -> str:
    """Table IV / V with the paper's numbers beside ours, as fixed-width text or Markdown."""
    head = [
        "Controller",
        "RMSE_C (cm)",
        "paper",
        "Cart. improvement",
        "paper",
        "RMSE_J (deg)",
        "paper",
        "Art. improvement",
        "paper",
    ]
    body: list[list[str]] = []
    for r in rows:
        p = r["paper"] or {}
        body.append(
            [
                r["label"],
                _num(r["rmse_c_cm"], ".4f"),
                _num(p.get("rmse_c_cm"), ".4f"),
                _num(r["improvement_c"], ".2f") + (" %" if r["improvement_c"] is not None else ""),
                _num(p.get("improvement_c"), ".2f") + (" %" if p else ""),
                _num(r["rmse_j_deg"], ".4f"),
                _num(p.get("rmse_j_deg"), ".4f"),
                _num(r["improvement_j"], ".2f") + (" %" if r["improvement_j"] is not None else ""),
                _num(p.get("improvement_j"), ".2f") + (" %" if p else ""),
            ]
        )
    return _render(title, head, body, markdown)


def _render(title: str, head: list[str], body: list[list[str]], markdown: bool) -> str:
    if markdown:

        def cells(row: list[str]) -> str:  # a "|" inside a cell must be escaped
            return "| " + " | ".join(c.replace("|", "\\|") for c in row) + " |"

        lines = [f"**{title}**", "", cells(head)]
        lines.append("|" + "|".join(":---" if i == 0 else "---:" for i in range(len(head))) + "|")
        lines += [cells(row) for row in body]
        return "\n".join(lines) + "\n"
    widths = [max(len(h), *(len(row[i]) for row in body)) for i, h in enumerate(head)]
    fmt = "  ".join(f"{{:<{w}}}" if i == 0 else f"{{:>{w}}}" for i, w in enumerate(widths))
    lines = [title, fmt.format(*head), fmt.format(*("-" * w for w in widths))]
    lines += [fmt.format(*row) for row in body]
    return "\n".join(lines) + "\n"


def rest_rows(
    results: Mapping[Key, RunResult], plant: str, scenario: int, controllers: Sequence[str]
) -> list[dict[str, Any]]:
    """Steady-state error at the end of every rest (mean of |e_q| [deg] and |e_x| [cm]
    over the last 50 ms), per controller, with the ratio PD + BSNN / PD."""
    runs = {
        c: results[(plant, scenario, c)] for c in controllers if (plant, scenario, c) in results
    }
    if not runs:
        return []
    first = next(iter(runs.values()))
    rows: list[dict[str, Any]] = []
    for i, rest in enumerate(first.trajectory.rests):
        row: dict[str, Any] = {
            "rest": rest.name or f"segment {rest.index}",
            "t_end_s": rest.t_end,
            "duration_s": rest.duration,
            "payload": bool(rest.payload and first.scenario.carries),
            "joint_error_deg": {},
            "cartesian_error_cm": {},
        }
        for ctrl, res in runs.items():
            se = res.metrics.steady_state[i]
            row["joint_error_deg"][ctrl] = se.joint_error_deg
            row["cartesian_error_cm"][ctrl] = se.cartesian_error_cm
        pd_e = row["joint_error_deg"].get("pd")
        bs_e = row["joint_error_deg"].get("pd-bsnn")
        row["ratio_joint"] = (
            bs_e / pd_e if pd_e is not None and bs_e is not None and pd_e > 0.0 else None
        )
        rows.append(row)
    return rows


def format_rest_table(
    rows: Sequence[Mapping[str, Any]],
    title: str,
    controllers: Sequence[str],
    markdown: bool = False,
) -> str:
    """The end-of-rest errors as text or Markdown."""
    ctrls = [c for c in controllers if rows and c in rows[0]["joint_error_deg"]]
    head = ["Rest", "ends at (s)", "length (s)", "payload"]
    head += [f"{_label(c)} |e_q| (deg)" for c in ctrls]
    head += [f"{_label(c)} |e_x| (cm)" for c in ctrls]
    head += ["BSNN / PD"]
    body = []
    for r in rows:
        line = [
            r["rest"],
            f"{r['t_end_s']:.2f}",
            f"{r['duration_s']:.1f}",
            "yes" if r["payload"] else "no",
        ]
        line += [_num(r["joint_error_deg"][c], ".2e") for c in ctrls]
        line += [_num(r["cartesian_error_cm"][c], ".2e") for c in ctrls]
        line += [_num(r["ratio_joint"], ".2e")]
        body.append(line)
    return _render(title, head, body, markdown)


# --------------------------------------------------------------------------------------
# Acceptance


@dataclass(frozen=True)
class Check:
    """One acceptance criterion: what, on which plant and scenario, our value, the
    bound and whether it holds."""

    name: str
    plant: str
    scenario: int
    value: float
    bound: str
    passed: bool

    def line(self) -> str:
        mark = "PASS" if self.passed else "FAIL"
        return (
            f"[{mark}] {self.plant} s{self.scenario}: {self.name}: {self.value:.4g} ({self.bound})"
        )


def acceptance_checks(results: Mapping[Key, RunResult], plant: str) -> list[Check]:
    """The issue's criteria on one plant (binding on the simplified one; reported on
    the full one): PD's RMSE_J within a factor 3 of the paper's; PD + BSNN's RMSE_J
    and RMSE_C improvements >= 60 % (scenario 1) / >= 30 % (scenario 2); at the end
    of every rest of at least 3 s, PD + BSNN's joint error <= half of PD's."""
    out: list[Check] = []
    for sc in (1, 2):
        pd = results.get((plant, sc, "pd"))
        bs = results.get((plant, sc, "pd-bsnn"))
        if pd is not None:
            paper = PAPER_TABLES[sc]["pd"].rmse_j_deg
            v = pd.metrics.rmse_joint_deg
            out.append(
                Check(
                    "PD RMSE_J / paper",
                    plant,
                    sc,
                    v / paper,
                    f"in [1/{PD_FACTOR:g}, {PD_FACTOR:g}]; ours {v:.4f} deg, paper {paper} deg",
                    1.0 / PD_FACTOR <= v / paper <= PD_FACTOR,
                )
            )
        if pd is None or bs is None:
            continue
        imp = bs.metrics.improvement_over(pd.metrics)
        need = MIN_IMPROVEMENT[sc]
        for key, what in (("joint", "RMSE_J"), ("cartesian", "RMSE_C")):
            out.append(
                Check(
                    f"PD BSNN {what} improvement [%]",
                    plant,
                    sc,
                    imp[key],
                    f">= {need:g} %",
                    imp[key] >= need,
                )
            )
        for a, b in zip(pd.metrics.steady_state, bs.metrics.steady_state, strict=True):
            if a.duration < LONG_REST - 1e-9:
                continue
            ratio = b.joint_error_deg / a.joint_error_deg if a.joint_error_deg > 0 else math.inf
            out.append(
                Check(
                    f"end of rest '{a.name or a.index}': BSNN |e_q| / PD |e_q|",
                    plant,
                    sc,
                    ratio,
                    f"<= 0.5; PD {a.joint_error_deg:.3e} deg, BSNN {b.joint_error_deg:.3e} deg",
                    ratio <= 0.5,
                )
            )
    return out


# --------------------------------------------------------------------------------------
# The job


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


def _check_choice(name: str, values: Iterable[Any], valid: Sequence[Any]) -> list[Any]:
    out = list(values)
    if not out:
        raise InvalidParameterError(name, out, f"at least one of {list(valid)}")
    for v in out:
        if v not in valid:
            raise InvalidParameterError(name, v, f"one of {list(valid)}")
    return list(dict.fromkeys(out))


def _out_dir(value: str | Path) -> Path:
    """The output folder (created); :class:`InvalidParameterError` if it is a file."""
    out = Path(value)
    if out.exists() and not out.is_dir():
        raise InvalidParameterError("out_dir", str(value), "a folder (this is a file)")
    out.mkdir(parents=True, exist_ok=True)
    return out


class _Progress:
    """A tqdm bar over all control periods of all runs (stderr), or nothing."""

    def __init__(self, total: int, enabled: bool) -> None:
        self.bar: Any = None
        if enabled:
            from tqdm import tqdm

            self.bar = tqdm(
                total=total, unit="step", unit_scale=True, file=sys.stderr, dynamic_ncols=True
            )
        self._last = 0

    def start(self, name: str) -> Callable[[int, int], None] | None:
        if self.bar is None:
            return None
        self.bar.set_description(name)
        self._last = 0

        def update(done: int, total: int) -> None:
            self.bar.update(done - self._last)
            self._last = done

        return update

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()


def _run_case(
    plant_kind: str,
    ctrl: str,
    scenario: Scenario,
    trajectory: CartesianTrajectory,
    ref: SampledReference,
    control_dt: float,
    mass_model: str,
    params: DeltaParameters | None,
    options: Mapping[str, Any] | None,
    progress: Callable[[int, int], None] | None,
    name: str,
) -> RunResult:
    import controllers as ctl

    plant = make_plant(
        plant_kind, dt=default_plant_dt(control_dt), mass_model=mass_model, params=params
    )
    controller = ctl.make_controller(ctrl, make_model(params), dt=control_dt, **dict(options or {}))
    return run_closed_loop(
        plant, controller, trajectory, scenario, control_dt, 1, progress, name=name, reference=ref
    )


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
    plant_list = _check_choice("plants", plants, PLANT_KINDS)
    scen_list = [get_scenario(s).number for s in scenarios]
    if not scen_list:
        raise InvalidParameterError("scenarios", scenarios, "at least one of 1, 2")
    scen_list = list(dict.fromkeys(scen_list))
    ctrl_list = _check_choice(
        "controllers", [str(c).strip().lower() for c in controllers], ctl.CONTROLLER_NAMES
    )
    out = _out_dir(out_dir)
    runs_dir = out / "runs"
    runs_dir.mkdir(parents=True, exist_ok=True)
    traj = default_cycle(params) if trajectory is None else trajectory
    ref = traj.precompute(control_dt)
    opts = dict(controller_options or {})
    stream = sys.stdout if stream is None else stream

    cases = [(p, s, c) for p in plant_list for s in scen_list for c in ctrl_list]
    bar = _Progress(len(cases) * len(ref), progress)
    results: dict[Key, RunResult] = {}
    files: list[Path] = []
    run_times: dict[str, float] = {}
    try:
        for p, s, c in cases:
            name = run_name(p, s, c)
            t0 = time.perf_counter()
            res = _run_case(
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
        "versions": _versions(),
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


# --------------------------------------------------------------------------------------
# The study


@dataclass(frozen=True)
class StudyCase:
    """One controller configuration of the study: a label, a controller name and
    its options."""

    label: str
    controller: str
    options: tuple[tuple[str, Any], ...] = ()

    @property
    def key(self) -> str:
        """A file-name-safe identifier."""
        extra = "-".join(f"{k}{v}" for k, v in self.options)
        return self.controller + (f"-{extra}" if extra else "")


#: The study's cases: the baselines, then PD + BSNN of orders 1-4 with each
#: training signal of Eq. 16 (the tracking error, scaled by Kp; the PD torque).
STUDY_CASES: tuple[StudyCase, ...] = (
    StudyCase("PD", "pd"),
    StudyCase("PID", "pid"),
    StudyCase("PD + gravity (paper model)", "pd-gravity"),
    StudyCase("Computed torque (paper model)", "computed-torque"),
    *(
        StudyCase(
            f"PD BSNN, K = {k}, training: {tr}",
            "pd-bsnn",
            (("order", k), ("training", tr)),
        )
        for tr in ("error", "feedback")
        for k in (1, 2, 3, 4)
    ),
)


def study(
    out_dir: str | Path,
    plants: Sequence[str] = PLANT_KINDS,
    scenarios: Sequence[int] = (1, 2),
    cases: Sequence[StudyCase] = STUDY_CASES,
    progress: bool = True,
    *,
    control_dt: float = DEFAULT_CONTROL_DT,
    mass_model: str = "distributed",
    trajectory: CartesianTrajectory | None = None,
    params: DeltaParameters | None = None,
    stream: IO[str] | None = None,
) -> dict[str, Any]:
    """The README's study: every case of ``cases`` on every plant and scenario.

    Writes ``study.md`` (one table per plant and scenario: RMSEs, improvements over
    PD, maximum errors, end-of-rest errors, torque RMS, wall time) and
    ``study.json`` into ``out_dir``, with each run's JSON in ``out_dir/study/``.
    A diverging case is reported as such (time and reason) and the study goes on.
    The model-based baselines use the paper's model without the payload (they do
    not know about it). Several minutes on two cores. Returns the JSON content.
    """
    import controllers as ctl

    t_start = time.perf_counter()
    plant_list = _check_choice("plants", plants, PLANT_KINDS)
    scen_list = list(dict.fromkeys(get_scenario(s).number for s in scenarios))
    for case in cases:
        if case.controller not in ctl.CONTROLLER_NAMES:
            raise InvalidParameterError("case.controller", case.controller, "a controller name")
    out = _out_dir(out_dir)
    runs_dir = out / "study"
    runs_dir.mkdir(parents=True, exist_ok=True)
    traj = default_cycle(params) if trajectory is None else trajectory
    ref = traj.precompute(control_dt)
    stream = sys.stdout if stream is None else stream
    combos = [(p, s, case) for p in plant_list for s in scen_list for case in cases]
    bar = _Progress(len(combos) * len(ref), progress)
    entries: list[dict[str, Any]] = []
    try:
        for p, s, case in combos:
            name = f"{p}-s{s}-{case.key}"
            t0 = time.perf_counter()
            entry: dict[str, Any] = {"plant": p, "scenario": s, "case": case.label, "name": name}
            try:
                res = _run_case(
                    p, case.controller, get_scenario(s), traj, ref, control_dt, mass_model,
                    params, dict(case.options), bar.start(name), name,
                )  # fmt: skip
            except SimulationDivergedError as exc:
                entry.update(diverged=True, time_s=exc.time, reason=exc.reason)
            else:
                m = res.metrics
                entry.update(
                    diverged=False,
                    rmse_c_cm=m.rmse_cartesian_cm,
                    rmse_j_deg=m.rmse_joint_deg,
                    max_cartesian_error_cm=m.max_cartesian_error_cm,
                    max_joint_error_deg=max(m.max_joint_error_deg),
                    torque_rms_nm=max(m.torque_rms or (math.nan,)),
                    rests={r.name or str(r.index): r.joint_error_deg for r in m.steady_state},
                )
                write_json(runs_dir / f"{name}.json", res.to_dict())
            entry["wall_time_s"] = time.perf_counter() - t0
            entries.append(entry)
    finally:
        bar.close()

    lines = [
        "# Study: BSNN orders and training signals against PD, PID and model-based control\n",
        f"Cycle: {traj.name or 'custom'} ({traj.duration:g} s), control at "
        f"{1.0 / control_dt:g} Hz, full plant mass model: {mass_model}. Improvements over "
        "PD [%]. End-of-rest errors: mean |e_q| over the last 50 ms of each rest [deg]. "
        "The model-based baselines use the paper's simplified model (Eq. 12) without the "
        "payload.\n",
    ]
    for p in plant_list:
        for s in scen_list:
            group = [e for e in entries if e["plant"] == p and e["scenario"] == s]
            base = next((e for e in group if e["case"] == "PD" and not e["diverged"]), None)
            rest_names = list(next((e["rests"] for e in group if not e["diverged"]), {}))
            head = ["Controller", "RMSE_C (cm)", "impr. C", "RMSE_J (deg)", "impr. J"]
            head += ["max abs e_x (cm)", "max abs e_q (deg)"]
            head += [f"rest '{r}' (deg)" for r in rest_names]
            head += ["torque RMS (N m)", "wall (s)"]
            body: list[list[str]] = []
            for e in group:
                if e["diverged"]:
                    row = [e["case"], f"diverged at {e['time_s']:.3f} s: {e['reason']}"]
                    row += [""] * (len(head) - 2)
                    body.append(row)
                    continue
                ic = ij = None
                if base is not None:
                    ic = improvement_percent(base["rmse_c_cm"], e["rmse_c_cm"])
                    ij = improvement_percent(base["rmse_j_deg"], e["rmse_j_deg"])
                e["improvement_c"], e["improvement_j"] = ic, ij
                row = [
                    e["case"],
                    _num(e["rmse_c_cm"], ".4f"),
                    _num(ic, ".1f") + (" %" if ic is not None else ""),
                    _num(e["rmse_j_deg"], ".4f"),
                    _num(ij, ".1f") + (" %" if ij is not None else ""),
                    _num(e["max_cartesian_error_cm"], ".4f"),
                    _num(e["max_joint_error_deg"], ".4f"),
                ]
                row += [_num(e["rests"].get(r), ".2e") for r in rest_names]
                row += [_num(e["torque_rms_nm"], ".3f"), f"{e['wall_time_s']:.1f}"]
                body.append(row)
            sc = get_scenario(s)
            lines.append(_render(f"Scenario {s} ({sc.name}), {p} plant", head, body, True))
    wall = time.perf_counter() - t_start
    lines.append(f"Total wall time {wall:.0f} s.\n")
    text = "\n".join(lines)
    with atomic_write(out / "study.md") as fh:
        fh.write(text)
    data = {
        "versions": _versions(),
        "config": {
            "plants": plant_list,
            "scenarios": scen_list,
            "control_dt_s": control_dt,
            "mass_model": mass_model,
            "cases": [
                {"label": c.label, "controller": c.controller, "options": dict(c.options)}
                for c in cases
            ],
        },
        "entries": entries,
        "wall_time_s": wall,
    }
    write_json(out / "study.json", data)
    print(text, file=stream, end="")
    return data
