"""A planned timing is a cycle every run reads: its file round trip, ``simulate``, a case's
``cycle`` knob and ``speed_scale``, the batch engine, the closed loop on the full plant, and
``delta-pin optimize``'s files and one-line errors."""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from delta_pin.batch.engine import run_batch
from delta_pin.cli.main import main
from delta_pin.sim.building import case_cycle
from delta_pin.sim.config import RunConfig
from delta_pin.sim.runner import simulate
from delta_pin.timing import plan_timing, run_timing
from delta_pin.trajectory import load_cycle, save_cycle

pytest.importorskip("toppra")


@pytest.fixture(scope="module")
def timed(tmp_path_factory: pytest.TempPathFactory) -> tuple[Any, Path]:
    tm = plan_timing("test", torque_limit_N_m=10.0, grid=12, payload_kg=1.0)
    return tm, save_cycle(tm.cycle, tmp_path_factory.mktemp("c") / "timed.toml")


def test_the_planned_cycle_round_trips_through_its_file(timed: tuple[Any, Path]) -> None:
    tm, path = timed
    back = load_cycle(path)
    assert back.segments == tm.cycle.segments
    t = np.linspace(0.0, tm.duration_s, 3001)
    for a, b in zip(tm.cycle.joint_reference(t), back.joint_reference(t), strict=True):
        assert np.array_equal(a, b)
    assert np.array_equal(tm.cycle.payload_active(t), back.payload_active(t))


def test_a_case_reads_it_and_speed_scale_slows_it(timed: tuple[Any, Path]) -> None:
    tm, path = timed
    slow, _ = case_cycle(RunConfig(cycle=str(path), speed_scale=0.5), None, None)
    assert slow.duration == pytest.approx(2.0 * tm.duration_s, rel=1e-12)
    t = np.linspace(0.0, tm.duration_s, 101)
    np.testing.assert_allclose(slow.sample(2.0 * t)[0], tm.cycle.sample(t)[0], atol=1e-12)


@pytest.mark.slow
def test_simulate_and_the_batch_engine_run_it_alike(timed: tuple[Any, Path]) -> None:
    tm, path = timed
    single = simulate("pd", "simplified", 2, path)
    assert single.complete and single.t[-1] >= tm.duration_s - 1e-3
    (out,) = run_batch([RunConfig(controller="pd", scenario=2, cycle=str(path))])
    assert out.engine == "batch" and out.error is None and out.result is not None
    m, s = out.result.metrics, single.metrics
    assert m.rmse_cartesian_cm == pytest.approx(s.rmse_cartesian_cm, rel=1e-6)
    assert m.rmse_joint_deg == pytest.approx(s.rmse_joint_deg, rel=1e-6)


def test_computed_torque_on_the_full_plant_tracks_it_within_the_limits() -> None:
    tm = plan_timing("test", torque_limit_N_m=10.0, grid=12, payload_kg=0.0)
    run = run_timing(tm, "computed-torque")
    assert run.complete
    assert run.rmse_cartesian_cm < 0.05  # exact model, exact feedforward: 0.5 mm at most
    assert run.peak_over_percent < 15.0  # the feedback at the acceleration switches
    clipped = run_timing(tm, "computed-torque", saturate=True)
    assert clipped.complete and clipped.saturated


def _cli(argv: list[str], capsys: pytest.CaptureFixture[str]) -> tuple[int, str, str]:
    code = main(argv)
    out, err = capsys.readouterr()
    return code, out, err


@pytest.mark.slow
def test_optimize_writes_a_cycle_and_its_report(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "opt"
    argv = ["optimize", "--path", "test", "--torque-limit", "10", "--grid", "8", "--out", str(out)]
    code, text, err = _cli([*argv, "--closed-loop", "--payload-mass", "0"], capsys)
    assert code == 0, err
    assert "optimal / uniform" in text
    report = json.loads((out / "timing.json").read_text())
    runs = report["closed_loop"]
    assert [(r["controller"], r["saturated"]) for r in runs] == [
        ("computed-torque", False),
        ("computed-torque", True),
        ("pd-bsnn", False),
        ("pd-bsnn", True),
    ]
    assert all(r["complete"] for r in runs) and runs[0]["rmse_cartesian_cm"] < 0.1
    assert report["check"]["within_tolerance"] is True
    assert report["uniform_scaling"]["motion_time_ratio"] < 1.0
    cycle = load_cycle(out / "cycle.toml")
    assert cycle.duration == pytest.approx(report["plan"]["cycle_time_s"], rel=1e-12)
    code, _, _ = _cli(argv, capsys)  # its own folder: replaced
    assert code == 0


def test_optimize_refuses_a_folder_it_did_not_write(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    (tmp_path / "mine.txt").write_text("keep")
    code, _, err = _cli(["optimize", "--path", "test", "--out", str(tmp_path)], capsys)
    assert code == 1 and err.count("\n") == 1 and "refused results folder" in err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["mine.txt"]


@pytest.mark.parametrize(
    ("argv", "words"),
    [
        (["--torque-limit", "0.5"], "too low for the path"),
        (["--torque-limit", "1", "2"], "one per motor"),
        (["--cycle", "/no/such.toml"], "such.toml"),
    ],
)
def test_optimize_bad_input_is_one_line(
    argv: list[str], words: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "never"
    code, _, err = _cli(["optimize", "--grid", "4", *argv, "--out", str(out)], capsys)
    assert code == 1 and err.count("\n") == 1 and words in err and "Traceback" not in err
    assert not out.exists()


def test_optimize_without_toppra_names_the_extra(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    for name in [m for m in sys.modules if m == "toppra" or m.startswith("toppra.")]:
        monkeypatch.delitem(sys.modules, name)
    monkeypatch.setitem(sys.modules, "toppra", None)
    code, _, err = _cli(["optimize"], capsys)
    assert code == 1 and err.count("\n") == 1
    assert 'pip install "delta-pin[timing]"' in err


@pytest.mark.slow
def test_a_sweeps_cycle_knob_and_reproduce_take_it(
    timed: tuple[Any, Path], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    tm, path = timed
    (tmp_path / "timed.toml").write_bytes(path.read_bytes())
    spec = tmp_path / "spec.toml"
    spec.write_text(
        '[sweep]\nname = "timed"\n[base]\nscenario = 2\ncycle = "timed.toml"\n'
        '[grid]\ncontroller = ["pd", "pd-bsnn"]\nspeed_scale = [1.0, 0.5]\n'
    )
    code, _, err = _cli(
        ["sweep", str(spec), "--out", str(tmp_path / "sw"), "--workers", "1"], capsys
    )
    assert code == 0, err
    rows = [json.loads(line) for line in (tmp_path / "sw" / "rows.jsonl").read_text().splitlines()]
    assert len(rows) == 4 and all(r["status"] == "ok" and r["engine"] == "batch" for r in rows)
    times = sorted(r["simulated_s"] for r in rows)
    assert times[-1] == pytest.approx(2.0 * times[0], rel=1e-2)  # speed_scale 0.5: twice as long
    # a cycle without rests: reproduce's rest table has no rows (it crashed on that before)
    argv = ["reproduce", "--quick", "--trajectory", str(path), "--out", str(tmp_path / "r")]
    code, out, err = _cli([*argv, "--no-progress"], capsys)
    assert code in (0, 3), err  # 3: the paper's acceptance checks do not fit another cycle
    assert "internal error" not in err and (tmp_path / "r" / "results.json").exists()
