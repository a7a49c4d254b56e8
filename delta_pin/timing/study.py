"""Study 5, the price of the simplified model at speed: the standard pick-and-place test
path timed on each model for a range of torque limits [N m] and payloads [kg]; the paper
plan replayed through the full model's inverse dynamics and on the full plant; the time
the full model gains back. The numbers go to ``timing.json``, the page and its figures are
drawn from it (:mod:`.page`).

    python -m delta_pin.timing.study --out docs/studies [--small] [--page-only]
"""

from __future__ import annotations

import argparse
import json
import math
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import InfeasibleTimingError, InvalidParameterError
from ..files import write_text_atomic
from ..provenance import provenance
from .check import Check, uniform_scaling, verify
from .closed_loop import run_timing
from .planner import Timing, plan_timing

__all__ = ["STUDY", "SMALL", "run_study", "main", "JSON_FILE", "MARK"]

#: The study's grid: torque limits [N m] (the same on the three motors), payloads [kg],
#: planner intervals per move, the closed-loop runs (controller, plant saturation on?) and
#: the case whose profiles the figures draw (limit [N m], payload [kg]).
STUDY: dict[str, Any] = {
    "path": "test",
    "torque_limits_N_m": [4.0, 5.0, 6.0, 8.0, 12.0, 20.0, 35.0, 50.0],
    "payloads_kg": [0.0, 1.0, 2.0],
    "grid": 40,
    "runs": [["computed-torque", False], ["computed-torque", True], ["pd-bsnn", False]],
    "figure_case": [12.0, 1.0],
    "default_path": {"payload_kg": 1.0, "torque_limits_N_m": [4.0, 5.0, 6.0, 8.0, 12.0, 50.0]},
}
#: The small sibling a test runs (same code, a corner of the grid).
SMALL: dict[str, Any] = {
    "path": "test",
    "torque_limits_N_m": [8.0, 20.0],
    "payloads_kg": [0.0, 2.0],
    "grid": 10,
    "runs": [["computed-torque", False]],
    "figure_case": [8.0, 2.0],
    "default_path": {"payload_kg": 1.0, "torque_limits_N_m": [8.0]},
}
#: The study's results file, and the mark that says this package wrote it.
JSON_FILE = "timing.json"
MARK = "delta-pin study 5: the price of the simplified model at speed"


def _plans(spec: dict[str, Any], limit: float, payload: float) -> dict[str, Timing]:
    return {
        model: plan_timing(
            spec["path"],
            model=model,
            torque_limit_N_m=limit,
            payload_kg=payload,
            grid=spec["grid"],
        )
        for model in ("full", "paper")
    }


def _where(timing: Timing, check: Check) -> dict[str, Any]:
    worst = check.worst()
    seg = timing.cycle.timeline[worst["segment"]]
    length = math.dist(seg.x_start, seg.x_end)
    return {**worst, "move": seg.name, "fraction_of_move": worst["s_m"] / length}


def _case(spec: dict[str, Any], limit: float, payload: float) -> dict[str, Any]:
    try:
        plans = _plans(spec, limit, payload)
    except InfeasibleTimingError as exc:
        return {"torque_limit_N_m": limit, "payload_kg": payload, "infeasible": str(exc)}
    checks = {m: verify(t) for m, t in plans.items()}
    full, paper = plans["full"], plans["paper"]
    runs = {
        m: [run_timing(t, c, saturate=s).summary() for c, s in spec["runs"]]
        for m, t in plans.items()
    }
    try:
        uni: float | None = uniform_scaling(full).duration_s
    except InfeasibleTimingError:  # the holding torque passes a limit between grid points
        uni = None
    return {
        "torque_limit_N_m": limit,
        "payload_kg": payload,
        "cycle_time_full_s": full.duration_s,
        "cycle_time_paper_s": paper.duration_s,
        "cycle_time_uniform_s": uni,
        "time_gained_s": paper.duration_s - full.duration_s,
        "time_gained_percent": 100.0 * (paper.duration_s - full.duration_s) / paper.duration_s,
        "full_over_uniform": None if uni is None else full.duration_s / uni,
        "full_plan_check": checks["full"].summary(),
        "paper_plan_on_full_model": {
            **checks["paper"].summary(),
            "where": _where(paper, checks["paper"]),
        },
        "paper_plan_on_paper_model_peak_ratio": verify(paper, model="paper").peak_ratio,
        "closed_loop": runs,
    }


def _rounded(values: Any, digits: int = 5) -> list[Any]:
    """``values`` (an array) as nested lists of floats to ``digits`` significant digits."""
    return np.vectorize(lambda v: float(f"{v:.{digits}g}"))(np.asarray(values)).tolist()  # type: ignore[no-any-return]


def _default_path(spec: dict[str, Any]) -> dict[str, Any]:
    """The default cycle's moves (its rests and payload schedule kept) planned on both
    models: the time of its moves [s] against the default timing's, the full model's peak
    torque of the default timing [N m], and the paper plans on the full model."""
    from ..trajectory.cycle import default_cycle
    from .models import inverse_dynamics

    conf = spec["default_path"]
    payload = float(conf["payload_kg"])
    cycle = default_cycle()
    dyn = {flag: inverse_dynamics("full", payload_kg=payload * flag) for flag in (False, True)}
    peak = 0.0
    for seg in cycle.moves:  # the default timing's torques, 100 instants a move
        t = seg.t_start + (np.arange(100) + 0.5) / 100 * seg.duration
        for q, dq, ddq in zip(*cycle.joint_reference(t), strict=True):
            peak = max(peak, float(np.abs(dyn[seg.payload](q, dq, ddq)).max()))
    rows = []
    for limit in conf["torque_limits_N_m"]:
        row: dict[str, Any] = {"torque_limit_N_m": float(limit)}
        try:
            plans = {
                m: plan_timing("default", model=m, torque_limit_N_m=limit, payload_kg=payload)
                for m in ("full", "paper")
            }
        except InfeasibleTimingError as exc:
            rows.append({**row, "infeasible": str(exc)})
            continue
        replay = verify(plans["paper"])
        rows.append(
            {
                **row,
                "motion_time_full_s": plans["full"].motion_s,
                "motion_time_paper_s": plans["paper"].motion_s,
                "paper_plan_peak_over_limit_percent": replay.peak_over_percent,
            }
        )
    return {
        "payload_kg": payload,
        "default_motion_time_s": sum(seg.duration for seg in cycle.moves),
        "default_rests_s": sum(seg.duration for seg in cycle.rests),
        "default_timing_peak_torque_N_m": peak,
        "rows": rows,
    }


def _profiles(spec: dict[str, Any]) -> dict[str, Any]:
    """The figure case's path speed and limit curves per move, and its torques (full
    model, every other sample of the check) against time, for both plans; rounded to five
    significant digits (a figure's data)."""
    limit, payload = spec["figure_case"]
    plans = _plans(spec, limit, payload)
    out: dict[str, Any] = {"torque_limit_N_m": limit, "payload_kg": payload}
    for model, tm in plans.items():
        offset, moves = 0.0, []
        for p in tm.plans:
            moves.append(
                {
                    "name": p.line.name,
                    "s_m": _rounded(offset + p.s_m),
                    "sd_m_per_s": _rounded(p.sd_m_per_s),
                    "sd_max_m_per_s": _rounded(p.sd_max_m_per_s),
                    "sd_stop_m_per_s": _rounded(p.sd_stop_m_per_s),
                }
            )
            offset += p.line.length
        check = verify(tm)
        out[model] = {
            "moves": moves,
            "t_s": _rounded(check.t_s[::2]),
            "tau_full_N_m": _rounded(check.tau_N_m[::2]),
        }
    return out


def run_study(
    spec: dict[str, Any] | None = None, progress: Callable[[str], None] | None = None
) -> dict[str, Any]:
    """Run study 5 (``spec``: :data:`STUDY` by default, :data:`SMALL` for the sibling);
    returns its JSON-ready results (units in the keys)."""
    spec = dict(STUDY if spec is None else spec)
    start = time.perf_counter()
    cases = []
    for payload in spec["payloads_kg"]:
        for limit in spec["torque_limits_N_m"]:
            cases.append(_case(spec, float(limit), float(payload)))
            if progress is not None:
                progress(f"{limit:g} N m, {payload:g} kg done")
    feasible = [c for c in cases if "infeasible" not in c]
    headline = {
        "largest_time_gained_percent": max(c["time_gained_percent"] for c in feasible),
        "smallest_time_gained_percent": min(c["time_gained_percent"] for c in feasible),
        "paper_plan_peak_over_limit_percent": max(
            c["paper_plan_on_full_model"]["peak_over_limit_percent"] for c in feasible
        ),
        "paper_plan_least_peak_over_limit_percent": min(
            c["paper_plan_on_full_model"]["peak_over_limit_percent"] for c in feasible
        ),
        "full_plan_peak_over_limit_percent": max(
            c["full_plan_check"]["peak_over_limit_percent"] for c in feasible
        ),
        "cycle_time_range_full_s": [
            min(c["cycle_time_full_s"] for c in feasible),
            max(c["cycle_time_full_s"] for c in feasible),
        ],
        "full_over_uniform_range": [
            min(c["full_over_uniform"] for c in feasible if c["full_over_uniform"] is not None),
            max(c["full_over_uniform"] for c in feasible if c["full_over_uniform"] is not None),
        ],
    }
    return {
        "study": MARK,
        "spec": spec,
        "headline": headline,
        "cases": cases,
        "profiles": _profiles(spec),
        "default_path": _default_path(spec),
        "wall_time_s": time.perf_counter() - start,
        **provenance(("toppra",)),
    }


def _own(out: Path) -> None:
    """Refuse to replace a ``timing.json`` this study did not write."""
    file = out / JSON_FILE
    if not file.exists():
        return
    try:
        mine = json.loads(file.read_text(encoding="utf-8")).get("study") == MARK
    except (OSError, ValueError, AttributeError):
        mine = False
    if not mine:
        raise InvalidParameterError(
            "--out", str(out), f"a folder whose {JSON_FILE} (if any) this study wrote"
        )


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m delta_pin.timing.study --out DIR [--small] [--page-only]``: run the
    study and write ``timing.json``, ``timing.md`` and the figures ``timing_*.png`` into
    DIR (``--page-only``: the page and figures again from DIR's ``timing.json``)."""
    from .page import write_page

    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--out", type=Path, default=Path("docs/studies"), metavar="DIR")
    parser.add_argument("--small", action="store_true", help="the small sibling")
    parser.add_argument(
        "--page-only",
        action="store_true",
        help=f"draw the page and figures again from DIR/{JSON_FILE}, running nothing",
    )
    args = parser.parse_args(argv)
    _own(args.out)
    if args.page_only:
        results = json.loads((args.out / JSON_FILE).read_text(encoding="utf-8"))
        written = write_page(results, args.out)
    else:
        results = run_study(SMALL if args.small else STUDY, progress=print)
        args.out.mkdir(parents=True, exist_ok=True)
        text = json.dumps(results, indent=1) + "\n"
        written = [write_text_atomic(args.out / JSON_FILE, text), *write_page(results, args.out)]
    for path in written:
        print(f"wrote {path}")
    return 0


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
