"""The study of docs/reproducing.md: BSNN orders 1-4 and both training signals of Eq. 16
against PD, PID and the model-based baselines, on both plants and scenarios."""

from __future__ import annotations

import datetime as _dt
import math
import sys
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import IO, Any

from ..dynamics.registry import PAPER_PLANTS as PLANT_KINDS
from ..errors import SimulationDivergedError
from ..files import check_results_folder, staged_folder, write_text_atomic
from ..progress import ProgressBar
from ..provenance import provenance
from ..robot.parameters import DeltaParameters
from ..sim.jsonfile import write_json
from ..sim.metrics import improvement_percent
from ..sim.plan import check_control_dt
from ..sim.runner import DEFAULT_CONTROL_DT
from ..sim.scenarios import get_scenario
from ..trajectory.cycle import CartesianTrajectory, default_cycle
from ..validation import choice, choices
from .running import run_case
from .tables import cell, render

__all__ = ["StudyCase", "STUDY_CASES", "study"]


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
    """The study of docs/reproducing.md: every case of ``cases`` on every plant and scenario.

    Writes ``study.md`` (one table per plant and scenario: RMSEs, improvements over
    PD, maximum errors, end-of-rest errors, torque RMS, wall time) and
    ``study.json`` into ``out_dir``, with each run's JSON in ``out_dir/study/``. The
    folder is staged and swapped in whole (:func:`delta_pin.files.staged_folder`: the
    reproduce job's files there are kept, an earlier study's replaced, a folder holding
    anything else refused before any work), so an interrupted study leaves it as it was.
    A diverging case is reported as such (time and reason) and the study goes on.
    The model-based baselines use the paper's model without the payload (they do
    not know about it). Returns the JSON content.
    """
    import controllers as ctl

    t_start = time.perf_counter()
    plant_list = choices("plants", plants, PLANT_KINDS)
    scen_list = list(dict.fromkeys(get_scenario(s).number for s in scenarios))
    for case in cases:
        choice("case.controller", case.controller, ctl.CONTROLLER_NAMES)
    out, _ = check_results_folder(out_dir, "study")
    traj = default_cycle(params) if trajectory is None else trajectory
    control_dt = check_control_dt(traj, control_dt)
    ref = traj.precompute(control_dt)
    stream = sys.stdout if stream is None else stream
    combos = [(p, s, case) for p in plant_list for s in scen_list for case in cases]
    about = {
        "job": "study",
        "created_utc": _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds"),
        **provenance(),
    }
    with staged_folder(out, about) as stage:
        runs_dir = stage / "study"
        runs_dir.mkdir()
        bar = ProgressBar("step", len(combos) * len(ref), enabled=progress, unit_scale=True)
        entries: list[dict[str, Any]] = []
        try:
            for p, s, case in combos:
                name = f"{p}-s{s}-{case.key}"
                t0 = time.perf_counter()
                entry: dict[str, Any] = {
                    "plant": p,
                    "scenario": s,
                    "case": case.label,
                    "name": name,
                }
                try:
                    res = run_case(
                        p, case.controller, get_scenario(s), traj, ref, control_dt, mass_model,
                        params, dict(case.options), bar.part(name), name,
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
                        torque_rms_N_m=max(m.torque_rms or (math.nan,)),
                        rest_errors_deg={
                            r.name or str(r.index): r.joint_error_deg for r in m.steady_state
                        },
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
                rest_names = list(
                    next((e["rest_errors_deg"] for e in group if not e["diverged"]), {})
                )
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
                    e["improvement_c_percent"], e["improvement_j_percent"] = ic, ij
                    row = [
                        e["case"],
                        cell(e["rmse_c_cm"], ".4f"),
                        cell(ic, ".1f") + (" %" if ic is not None else ""),
                        cell(e["rmse_j_deg"], ".4f"),
                        cell(ij, ".1f") + (" %" if ij is not None else ""),
                        cell(e["max_cartesian_error_cm"], ".4f"),
                        cell(e["max_joint_error_deg"], ".4f"),
                    ]
                    row += [cell(e["rest_errors_deg"].get(r), ".2e") for r in rest_names]
                    row += [cell(e["torque_rms_N_m"], ".3f"), f"{e['wall_time_s']:.1f}"]
                    body.append(row)
                sc = get_scenario(s)
                lines.append(render(f"Scenario {s} ({sc.name}), {p} plant", head, body, True))
        wall = time.perf_counter() - t_start
        lines.append(f"Total wall time {wall:.0f} s.\n")
        text = "\n".join(lines)
        write_text_atomic(stage / "study.md", text)
        data = {
            **provenance(),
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
        write_json(stage / "study.json", data)
    print(text, file=stream, end="")
    return data
