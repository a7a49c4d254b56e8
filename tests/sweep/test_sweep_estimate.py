"""``--dry-run`` (delta_pin.sweep.dryrun): it counts only the cases a resume would run and
estimates each on the engine that will run it (the batch engine where it covers the case)."""

from __future__ import annotations

from pathlib import Path

import pytest

from delta_pin.sweep import dryrun, estimate, plan_cases, run_sweep
from delta_pin.sweep.driver import as_spec
from delta_pin.sweep.store import read_rows

DURATION_S = 0.2
SPEC = {
    "sweep": {"name": "estimate"},
    "base": {"plant": "simplified", "scenario": 1, "speed_scale": 4.0, "duration_s": DURATION_S},
    "grid": {"controller": ["pd", "pid", "pd-gravity"], "seed": [1, 2]},
}


def test_after_a_resume_only_the_cases_left_are_counted_and_estimated(tmp_path: Path) -> None:
    out = tmp_path / "out"
    run_sweep(SPEC, out, workers=1, progress=False)
    rows = (out / "rows.jsonl").read_text(encoding="utf-8").splitlines(keepends=True)
    (out / "rows.jsonl").write_text("".join(rows[:4]), encoding="utf-8")  # as if killed
    kept = {r["case_id"] for r in read_rows(out / "rows.jsonl")}
    est = estimate(SPEC, out, workers=1)
    assert (est.n_cases, est.done) == (6, 4)
    assert sum(p["cases"] for p in est.probe.values()) == 2
    assert est.robot_time_s == pytest.approx(2 * DURATION_S)
    left = [c for c in plan_cases(as_spec(SPEC)).cases() if c.case_id not in kept]
    by_kind = {}
    for c in left:
        by_kind[c.config["controller"]] = by_kind.get(c.config["controller"], 0) + 1
    counted = {key.split("/")[2]: p["cases"] for key, p in est.probe.items()}
    assert counted == by_kind
    assert "(4 already done, 2 to run)" in est.summary() and est.wall_s > 0


#: One controller on the full plant under two schemes: RK4 runs on the batch engine, the
#: midpoint scheme on the single path.
ENGINES = {
    "sweep": {"name": "engines"},
    "base": {"plant": "full", "controller": "pd-gravity", "scenario": 1, "speed_scale": 4.0,
             "duration_s": DURATION_S},
    "grid": {"integrator": ["rk4", "midpoint"]},
}  # fmt: skip


def test_each_case_is_estimated_on_the_engine_that_will_run_it(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """The full plant's RK4 runs on the batch engine, its midpoint scheme on the single path
    (every built-in controller is batched); without batch (or without numba) every case is
    the single path's."""
    keys = [k.split("/") for k in estimate(ENGINES, workers=1).probe]
    assert {(k[1], k[3]) for k in keys} == {("rk4", "batch"), ("midpoint", "single")}
    assert {k.split("/")[3] for k in estimate(SPEC, workers=1).probe} == {"batch"}
    single = {k.split("/")[3] for k in estimate(SPEC, workers=1, batch=False).probe}
    assert single == {"single"}
    monkeypatch.setattr(dryrun, "batch_available", lambda: False)
    assert {k.split("/")[3] for k in estimate(SPEC, workers=1).probe} == {"single"}


def test_a_finished_folder_has_nothing_to_run(tmp_path: Path) -> None:
    """No case left: no probe runs, the wall time is zero and the summary says so."""
    out = tmp_path / "out"
    spec = dict(SPEC, grid={"controller": ["pd"]})
    run_sweep(spec, out, workers=1, progress=False, batch=False)
    est = estimate(spec, out)
    assert (est.n_cases, est.done, est.wall_s, est.probe) == (1, 1, 0.0, {})
    assert est.summary().endswith("nothing to run")
