"""reproduce's check of the batch engine: its full-plant runs again on run_batch, the
largest motor angle difference printed beside the tables and kept in results.json (the
tables stay Pinocchio's); the difference itself on hand-made angles."""

from __future__ import annotations

import io
import json
from pathlib import Path

import numpy as np

from delta_pin.paper.batch_check import batch_check_line, largest_difference
from delta_pin.paper.reproduce import reproduce
from delta_pin.trajectory import default_cycle
from delta_pin.trajectory.cycle import cycle_from_dict


def test_reproduce_prints_the_batch_engines_difference(tmp_path: Path) -> None:
    data = default_cycle().to_dict()
    for seg in data["segments"]:
        if seg["type"] == "rest":
            seg["duration"] = 0.1
    out = io.StringIO()
    rep = reproduce(
        tmp_path / "r", plants=("full",), scenarios=(2,), controllers=("pd", "pd-bsnn"),
        progress=False, stream=out, figures=False, html=False, workers=1,
        trajectory=cycle_from_dict(data),
    )  # fmt: skip
    assert "Batch engine check: the 2 full-plant runs" in rep.text
    check = json.loads((tmp_path / "r" / "results.json").read_text())["batch_check"]
    assert 0.0 <= check["largest_angle_difference_rad"] < 1e-8  # issue 18: 1e-9 rad a run
    assert "Batch engine check" not in rep.markdown  # tables.md is the tables only


class _Res:
    def __init__(self, q: np.ndarray) -> None:
        self.q_true = q


def test_the_largest_difference_and_a_stopped_run() -> None:
    q = np.zeros((5, 3))
    results = {("full", 1, "pd"): _Res(q), ("full", 2, "pd"): _Res(q)}
    other = q.copy()
    other[3, 1] = -2.5e-10
    angles = {"full-s1-pd": q, "full-s2-pd": other}
    assert largest_difference(results, angles) == 2.5e-10  # type: ignore[arg-type]
    assert largest_difference(results, {"full-s1-pd": q[:4]}) == np.inf  # type: ignore[arg-type]
    line = batch_check_line(results, ({"full-s1-pd": "SimulationDivergedError: x"}, 0.5))  # type: ignore[arg-type]
    assert "inf rad" in line and "Stopped in the batch: full-s1-pd" in line
