"""A timing with its checks as one results folder (``delta-pin optimize --out``):
``cycle.toml`` (the timed cycle, for ``simulate --trajectory``, a sweep's ``cycle`` knob
and the batch engine) and ``timing.json`` (the plan, the check, the uniform-scaling
baseline; units in the keys), written whole or not at all."""

from __future__ import annotations

import datetime as _dt
import json
from pathlib import Path
from typing import Any

from ..files import staged_folder, write_text_atomic
from ..provenance import provenance
from ..trajectory.fileformat import encode
from .check import REFINE, Check, UniformScaling
from .planner import Timing

__all__ = ["CYCLE_FILE", "REPORT_FILE", "report", "write_results", "TOLERANCE"]

#: The timed cycle's file in a results folder.
CYCLE_FILE = "cycle.toml"
#: The plan and its checks.
REPORT_FILE = "timing.json"
#: The check's tolerance on the torques of a timing planned on the full model: |tau| may
#: pass its limit by this fraction between the planner's grid points (measured: below
#: 0.5 %, docs/timing.md).
TOLERANCE = 0.01


def report(timing: Timing, check: Check | None, uniform: UniformScaling | None) -> dict[str, Any]:
    """The plan, its check on the finer grid and the baseline, JSON-ready."""
    out: dict[str, Any] = {"plan": timing.summary()}
    if check is not None:
        out["check"] = {
            **check.summary(),
            "refine": REFINE,
            "tolerance_fraction": TOLERANCE,
            "within_tolerance": check.peak_ratio <= 1.0 + TOLERANCE,
        }
    if uniform is not None:
        out["uniform_scaling"] = {
            "cycle_time_s": uniform.duration_s,
            "motion_time_s": uniform.motion_s,
            "peak_torque_ratio": uniform.peak_ratio,
            "durations_s": {str(k): v for k, v in uniform.durations_s.items()},
            "motion_time_ratio": timing.motion_s / uniform.motion_s,
            "cycle_time_ratio": timing.duration_s / uniform.duration_s,
        }
    return out


def write_results(out: str | Path, timing: Timing, summary: dict[str, Any]) -> list[Path]:
    """Write ``cycle.toml`` and ``timing.json`` into the results folder ``out``
    (:func:`~delta_pin.files.staged_folder`: a new folder, or one delta-pin's staged jobs
    wrote and nothing else; swapped in whole). Returns the final paths."""
    created = _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds")
    about = {"job": "optimize", "created_utc": created, **provenance(("toppra",))}
    with staged_folder(out, about) as stage:
        write_text_atomic(stage / CYCLE_FILE, encode(timing.cycle.to_dict(), CYCLE_FILE))
        text = json.dumps({**summary, "created_utc": created}, indent=2) + "\n"
        write_text_atomic(stage / REPORT_FILE, text)
    return [Path(out) / CYCLE_FILE, Path(out) / REPORT_FILE]
