"""Study 5's small sibling runs and writes its page from its json; the committed page is
its committed json; a timing.json the study did not write is never replaced."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from delta_pin.errors import InvalidParameterError
from delta_pin.timing.page import markdown
from delta_pin.timing.results import TOLERANCE
from delta_pin.timing.study import MARK, SMALL, main

pytest.importorskip("toppra")

DOCS = Path(__file__).resolve().parents[2] / "docs" / "studies"


@pytest.mark.slow
def test_the_small_sibling_writes_its_page_from_its_json(tmp_path: Path) -> None:
    assert main(["--small", "--out", str(tmp_path)]) == 0
    data = json.loads((tmp_path / "timing.json").read_text())
    assert data["study"] == MARK and data["spec"] == SMALL
    assert len(data["cases"]) == len(SMALL["torque_limits_N_m"]) * len(SMALL["payloads_kg"])
    assert (tmp_path / "timing.md").read_text() == markdown(data)
    for name in ("speed", "torques", "cycle_times"):
        assert (tmp_path / f"timing_{name}.png").stat().st_size > 10_000
    for c in data["cases"]:
        assert c["full_plan_check"]["peak_torque_ratio"] <= 1.0 + TOLERANCE
        assert c["paper_plan_on_paper_model_peak_ratio"] <= 1.0 + TOLERANCE
        assert c["full_over_uniform"] < 1.0
        # optimality: a paper plan within the full model's limits is no faster than the
        # full model's own plan (up to the grid)
        if c["paper_plan_on_full_model"]["peak_torque_ratio"] <= 1.0:
            assert c["cycle_time_full_s"] <= c["cycle_time_paper_s"] * (1.0 + 1e-3)
        for run in c["closed_loop"]["full"] + c["closed_loop"]["paper"]:
            assert run["complete"]
    default = data["default_path"]
    assert default["default_motion_time_s"] == pytest.approx(3.3)  # the default cycle's moves
    for row in default["rows"]:
        assert row["motion_time_full_s"] < default["default_motion_time_s"]  # 8 N m > its peak
        if row["paper_plan_peak_over_limit_percent"] <= 0.0:
            assert row["motion_time_full_s"] <= row["motion_time_paper_s"] * (1.0 + 1e-3)


def test_a_timing_json_the_study_did_not_write_is_kept(tmp_path: Path) -> None:
    (tmp_path / "timing.json").write_text('{"mine": true}\n')
    with pytest.raises(InvalidParameterError, match="this study wrote"):
        main(["--small", "--out", str(tmp_path)])
    assert (tmp_path / "timing.json").read_text() == '{"mine": true}\n'
    assert sorted(p.name for p in tmp_path.iterdir()) == ["timing.json"]


def test_the_committed_page_is_drawn_from_the_committed_json() -> None:
    data = json.loads((DOCS / "timing.json").read_text())
    assert data["study"] == MARK
    assert (DOCS / "timing.md").read_text() == markdown(data)
