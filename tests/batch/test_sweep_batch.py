"""Sweeps run on the batch engine by default: the same rows as the single-case path (the
metrics to 1e-6 relative), an ``engine`` column that says which ran each case, and a
sample re-run on the single path recorded in the manifest."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from delta_pin.sweep import run_sweep
from delta_pin.sweep.store import load_results

pytest.importorskip("numba")

SPEC = {
    "base": {"scenario": 2, "payload_schedule": "always", "duration_s": 0.4},
    "grid": {
        "controller": ["pd", "pd-bsnn", "pid", "computed-torque"],
        "plant": ["simplified", "full"],
        "payload_mass_kg": [0.5, 1.5],
    },
}
METRICS = ("rmse_joint_deg", "rmse_cartesian_cm", "max_joint_error_1_deg", "torque_rms_2_N_m")


def rows(folder: Path) -> dict[str, dict[str, object]]:
    return {r["case_id"]: r for r in load_results(folder).to_pylist()}


def test_batch_and_single_rows_agree_and_say_their_engine(tmp_path: Path) -> None:
    run_sweep(SPEC, tmp_path / "batch", workers=1, progress=False, check_sample=2)
    run_sweep(SPEC, tmp_path / "single", workers=1, progress=False, batch=False)
    batch, single = rows(tmp_path / "batch"), rows(tmp_path / "single")
    assert batch.keys() == single.keys() and len(batch) == 16
    for cid, b in batch.items():
        s = single[cid]
        assert b["status"] == s["status"] == "ok"
        assert b["engine"] == "batch"  # computed torque too
        assert s["engine"] == "single"
        for col in METRICS:
            assert b[col] == pytest.approx(s[col], rel=1e-6), (cid, col)
    manifest = json.loads((tmp_path / "batch" / "manifest.json").read_text())
    check = manifest["sessions"][-1]["batch_check"]
    assert len(check["cases"]) == 2 and check["largest_relative_difference"] < 1e-6
