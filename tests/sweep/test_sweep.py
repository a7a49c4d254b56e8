"""Sweeps: specs refused before anything runs, the expansion's arithmetic, one case's row
against a run built by hand, the folder's resume after a real SIGKILL (driver and worker),
and identical rows from the process pool and a real Dask scheduler + workers on 127.0.0.1."""

from __future__ import annotations

import argparse
import json
import math
import os
import re
import signal
import socket
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from delta_pin.errors import DeltaError, SweepSpecError
from delta_pin.sweep import (
    KNOBS,
    VOLATILE_COLUMNS,
    Case,
    case_id,
    example_spec,
    load_results,
    load_spec,
    parse_spec,
    plan_cases,
    replay_case,
    run_case,
    run_sweep,
    scaled_cycle,
)
from delta_pin.sweep.__main__ import main as sweep_main
from delta_pin.sweep.command import add_parser
from delta_pin.sweep.store import FORMAT, SweepStore, read_rows, rows_table

ROOT = Path(__file__).resolve().parents[2]
EXAMPLE = example_spec("small")

#: 12 short cases; those limited to 0.5 N m cannot hold the arms against gravity and diverge,
#: so both kinds of row are compared between the engines.
FAST_TOML = """
[sweep]
name = "fast"
[base]
plant = "simplified"
scenario = 2
speed_scale = 4.0
duration_s = 0.5
[grid]
controller = ["pd", "pd-bsnn"]
torque_limit_Nm = [100.0, 0.5]
[random]
samples = 3
seed = 7
payload_mass_kg = { uniform = [0.5, 1.5] }
encoder.noise_rad = { uniform = [0.0, 1e-5] }
"""


def fast_spec(tmp_path: Path) -> Path:
    path = tmp_path / "fast.toml"
    path.write_text(FAST_TOML)
    return path


#: The kill tests' spec: the same cases on the full plant for 1 s each, run on the single-case
#: path (``--no-batch``): each case takes a few tenths of a second, so a worker killed after
#: the first row still holds cases (on the batch engine the whole sweep ends within the
#: driver's first poll, and the kill would find nothing left to lose).
KILL_TOML = FAST_TOML.replace('plant = "simplified"', 'plant = "full"').replace(
    "duration_s = 0.5", "duration_s = 1.0"
)


def kill_spec(tmp_path: Path) -> Path:
    path = tmp_path / "kill.toml"
    path.write_text(KILL_TOML)
    return path


@pytest.fixture(scope="module")
def kill_run(tmp_path_factory: pytest.TempPathFactory) -> list[dict[str, Any]]:
    """The kill spec's rows from an undisturbed run on the single-case path."""
    tmp = tmp_path_factory.mktemp("kill")
    run_sweep(kill_spec(tmp), tmp / "out", workers=2, progress=False, batch=False)
    return read_rows(tmp / "out" / "rows.jsonl")


def stable(rows: list[dict[str, Any]]) -> dict[str, dict[str, Any]]:
    return {r["case_id"]: {k: v for k, v in r.items() if k not in VOLATILE_COLUMNS} for r in rows}


# --------------------------------------------------------------------------------------
# Specs and their cases


def test_the_example_is_small() -> None:
    plan = plan_cases(load_spec(EXAMPLE))
    assert 1 <= plan.n_cases <= 16 and len(set(plan.ids)) == plan.n_cases
    for case in plan.cases():
        duration = sum(s["duration"] for s in case.cycle["segments"])
        assert duration / case.config["speed_scale"] <= 2.0


def refused(data: dict[str, Any]) -> SweepSpecError:
    with pytest.raises(SweepSpecError) as info:
        plan_cases(parse_spec(data))
    return info.value


def test_bad_specs_are_refused_with_the_reason_and_the_count() -> None:
    grid = {"controller": ["pd", "pid"]}
    e = refused({"grid": grid, "sweeps": {}})
    assert e.where == "sweeps" and "sweep" in e.reason and e.n_cases == 2
    e = refused({"grid": {**grid, "payload_mas_kg": [1.0]}})
    assert "payload_mass_kg" in e.reason and e.n_cases == 2  # the hint names the right knob
    e = refused({"grid": {**grid, "speed_scale": []}})
    assert e.where == "grid.speed_scale" and "empty" in e.reason and e.n_cases == 0
    for knob, value in [
        ("payload_mass_kg", -0.1),
        ("speed_scale", 0.0),
        ("control_rate_hz", -1e3),
        ("encoder.noise_rad", -1e-6),
        ("friction.coulomb_Nm", math.inf),
        ("model_error.m_p", -1.0),
        ("scenario", 3),
    ]:
        e = refused({"grid": {**grid, knob: [value]}})
        assert e.where == f"grid.{knob}[0]" and e.n_cases == 2, (knob, e)
    values = [float(v) for v in range(1, 1001)]
    big = {"grid": {"speed_scale": values, "payload_mass_kg": values, "seed": list(range(1000))}}
    e = refused(big)
    assert e.n_cases == 10**9 and "1000000000" in str(e) and "max_cases" in str(e)
    e = refused({"grid": {"speed_scale": [1.0, 1.0]}})
    assert "repeated" in e.reason
    e = refused({"base": {"seed": 1}, "grid": {"seed": [1, 2]}})
    assert "one place" in e.reason


def test_refusals_that_need_the_whole_case() -> None:
    e = refused({"random": {"samples": 50, "payload_mass_kg": {"normal": [0.2, 1.0]}}})
    assert e.where.startswith("case ") and "payload_mass_kg" in e.where and e.n_cases == 50
    e = refused({"grid": {"controller": ["pd"], "controller_options.kq": [1.0]}})
    assert "kq" in str(e) and "kp" in str(e)  # the controller names its options
    e = refused({"random": {"samples": 2, "controller_options": {"gamma": {"uniform": [1, 3]}}}})
    assert "gamma" in str(e)  # a drawn option is checked at the ends of its range
    e = refused({"base": {"controller": "pd-gravity"}, "grid": {"model_error.I_arm": [-0.9]}})
    assert "I_arm" in str(e)  # the model's arm inertia would fall under m_a L_c^2
    e = refused({"base": {"plant": "mujoco", "friction.viscous_Nms_rad": 0.1}})
    assert "MuJoCo" in str(e)
    e = refused({"random": {"samples": 4, "controller": {"choice": ["pd", "pid"]}}})
    assert "identical" in e.reason


def test_nothing_runs_for_a_refused_spec(tmp_path: Path) -> None:
    with pytest.raises(SweepSpecError):
        run_sweep({"grid": {"speed_scale": []}}, tmp_path / "out", workers=1, progress=False)
    assert not (tmp_path / "out").exists()


def test_expansion_order_count_and_common_random_numbers() -> None:
    spec = parse_spec(
        {
            "base": {"scenario": 2},  # a payload mass needs the payload's scenario
            "grid": {"controller": ["pd", "pd-bsnn", "pid"], "speed_scale": [1.0, 2.0]},
            "random": {
                "samples": 4,
                "seed": 3,
                "payload_mass_kg": {"uniform": [0.5, 1.5]},
                "encoder": {"noise_rad": {"loguniform": [1e-6, 1e-4]}},
            },
        }
    )
    cases = list(plan_cases(spec).cases())
    assert len(cases) == spec.n_cases == 3 * 2 * 4
    assert [c.index for c in cases] == list(range(24))
    assert [c.config["controller"] for c in cases[:8]] == ["pd"] * 8
    assert [c.config["speed_scale"] for c in cases[:8]] == [1.0] * 4 + [2.0] * 4
    draws = [(c.config["payload_mass_kg"], c.config["encoder.noise_rad"]) for c in cases]
    assert draws[:4] == draws[4:8] == draws[20:24]  # each grid point sees the same draws
    assert len(set(draws[:4])) == 4
    m = np.array([d[0] for d in draws])
    n = np.array([d[1] for d in draws])
    assert ((m >= 0.5) & (m <= 1.5)).all() and ((n >= 1e-6) & (n <= 1e-4)).all()
    more = parse_spec({**spec.raw, "random": {**spec.raw["random"], "samples": 6}})
    ids = plan_cases(more).ids
    assert ids[:4] == [c.case_id for c in cases[:4]]  # more samples keep the earlier ones


def test_case_id_is_the_hash_of_the_full_configuration() -> None:
    a = parse_spec({"base": {"controller": "pd", "scenario": 2}})
    b = parse_spec({"base": {"scenario": 2, "controller": "PD"}})
    (ca,) = plan_cases(a).cases()
    (cb,) = plan_cases(b).cases()
    assert ca.case_id == cb.case_id == case_id(ca.config)
    assert set(KNOBS) <= set(ca.config)
    for knob, value in [("seed", 1), ("speed_scale", 1.5), ("payload_mass_kg", 0.7)]:
        only = {"controller": "pd", "scenario": 2, knob: value}
        (cc,) = plan_cases(parse_spec({"base": only})).cases()
        assert cc.case_id != ca.case_id


def test_speed_scale_divides_durations_and_scales_speeds_and_accelerations() -> None:
    from delta_pin.trajectory import cycle_from_dict, default_cycle

    slow = default_cycle()
    s = 2.5
    fast = cycle_from_dict(scaled_cycle(slow.to_dict(), s, False), check=False)
    assert fast.duration == pytest.approx(slow.duration / s, rel=1e-14)
    t = np.linspace(0.0, slow.duration, 777)
    x0, v0, a0 = slow.sample(t)
    x1, v1, a1 = fast.sample(t / s)
    np.testing.assert_allclose(x1, x0, atol=1e-12)
    np.testing.assert_allclose(v1, s * v0, atol=1e-10)
    np.testing.assert_allclose(a1, s * s * a0, atol=1e-8)
    always = cycle_from_dict(scaled_cycle(slow.to_dict(), 1.0, True), check=False)
    assert always.payload_intervals == [(0.0, pytest.approx(slow.duration))]


# --------------------------------------------------------------------------------------
# One case


def one_case(**base: Any) -> Case:
    (case,) = plan_cases(parse_spec({"base": base})).cases()
    return case


def test_a_row_equals_the_same_run_built_by_hand() -> None:
    import controllers
    from delta_pin.dynamics import Encoder, PaperModel, Payload
    from delta_pin.robot import DeltaParameters
    from delta_pin.sim import get_scenario, make_plant, run_closed_loop
    from delta_pin.trajectory import cycle_from_dict, default_cycle

    case = one_case(
        controller="pd-gravity",
        plant="full",
        scenario=2,
        payload_mass_kg=0.6,
        duration_s=0.4,
        speed_scale=2.0,
        seed=5,
        **{"encoder.bits": 16, "encoder.noise_rad": 2e-6, "model_error.m_p": 0.2},
        **{"controller_options.kp": 900.0, "control_rate_hz": 2000.0, "plant_dt_s": 2.5e-4},
    )
    row = run_case(case)
    assert row["status"] == "ok", row["error"]
    d = default_cycle().to_dict()
    for seg in d["segments"]:
        seg["duration"] /= 2.0
    traj = cycle_from_dict(d)
    model = PaperModel(DeltaParameters(m_p=0.19 * 1.2))
    plant = make_plant(
        "full", dt=2.5e-4, encoder=Encoder(2 * np.pi / 2**16, 2e-6, 0.0, seed=5)
    )  # 2 kHz: two plant steps a control period
    ctrl = controllers.make_controller("pd-gravity", model, dt=5e-4, kp=900.0)
    box = Payload.box(0.6, (0.06, 0.06, 0.06), com=(0.0, 0.0, -0.035))
    scenario = get_scenario(2).with_payload(box)
    ref = run_closed_loop(plant, ctrl, traj, scenario, 5e-4, duration=0.4)
    m = ref.metrics
    # the sweep scales the 1 kg cube's inertia by the mass: the same box up to rounding
    same = {"rel": 1e-12, "abs": 0.0}
    assert row["rmse_joint_deg"] == pytest.approx(m.rmse_joint_deg, **same)
    assert row["rmse_cartesian_cm"] == pytest.approx(m.rmse_cartesian_cm, **same)
    assert row["torque_max_2_N_m"] == pytest.approx(m.torque_max[1], **same)
    assert row["torque_rms_3_N_m"] == pytest.approx(m.torque_rms[2], **same)
    assert row["max_joint_error_1_deg"] == pytest.approx(m.max_joint_error_deg[0], **same)
    assert row["n_samples"] == len(ref) == 801 and row["simulated_s"] == pytest.approx(0.4)
    assert row["wall_time_s"] > 0.0 and json.loads(row["config_json"]) == dict(case.config)


def test_a_diverging_case_is_a_row_with_its_time() -> None:
    row = run_case(one_case(controller="pd", torque_limit_Nm=0.5, duration_s=0.5))  # cannot hold it
    assert row["status"] == "diverged" and row["diverged"] is True
    assert 0.0 < row["diverged_at_s"] < 0.5 and "max_error" in row["error"]
    assert row["simulated_s"] <= row["diverged_at_s"] + 1e-9 and row["wall_time_s"] > 0.0


def test_a_case_that_raises_is_a_row_with_its_error() -> None:
    case = one_case(controller="pd", duration_s=0.1)
    bad = Case(case.index, case.case_id, {**case.config, "controller_options.kq": 1.0}, case.cycle)
    row = run_case(bad)
    assert row["status"] == "error" and row["error_type"] == "ControllerConfigError"
    assert "kq" in row["error"] and row["rmse_joint_deg"] is None and row["wall_time_s"] > 0.0


def test_rows_table_and_a_torn_last_row(tmp_path: Path) -> None:
    a = {"case_id": "a", "case_index": 1, "status": "ok", "x": 1, "opt": 2.0}
    b = {"case_id": "b", "case_index": 0, "status": "ok", "x": 2.5, "opt": "text"}
    table = rows_table([a, b, dict(a, x=99)])  # the first row of a case wins
    assert table.column("case_id").to_pylist() == ["b", "a"]
    assert table.column("x").to_pylist() == [2.5, 1.0]
    assert table.column("opt").to_pylist() == ['"text"', "2.0"]  # no common type: JSON text
    rows = tmp_path / "rows.jsonl"
    rows.write_text(json.dumps(a) + "\n" + json.dumps(b)[:20])
    assert [r["case_id"] for r in read_rows(rows)] == ["a"]
    manifest = {"format": FORMAT, "cases_sha256": "digest"}  # the sweep writes it first
    (tmp_path / "manifest.json").write_text(json.dumps(manifest))
    with SweepStore(tmp_path, "digest") as store:
        assert list(store.done) == ["a"]
        store.append(b)
    assert [r["case_id"] for r in read_rows(rows)] == ["a", "b"]


@pytest.mark.parametrize("when", ["during the fsync", "after the write"])
def test_a_row_in_the_file_counts_when_a_signal_stops_its_append(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, when: str
) -> None:
    """SIGTERM or Ctrl-C raised while a row is made durable (the sweep's signal handlers
    raise): the row is in rows.jsonl, so the store counts it, and the manifest written on
    the way out says so (it had said 0 finished beside a finished row). A row cut short by
    a failing write is not counted."""
    import delta_pin.sweep.store as store_module

    manifest = {"format": FORMAT, "cases_sha256": "digest"}
    (tmp_path / "manifest.json").write_text(json.dumps(manifest))
    real_fsync = os.fsync

    def interrupted(fd: int) -> None:
        if when == "after the write":
            real_fsync(fd)
        raise KeyboardInterrupt

    row = {"case_id": "a", "case_index": 0, "status": "ok", "x": 1.0}
    with SweepStore(tmp_path, "digest") as store:
        monkeypatch.setattr(store_module.os, "fsync", interrupted)
        with pytest.raises(KeyboardInterrupt):
            store.append(row)
        monkeypatch.undo()
        assert store.counts(3) == {"cases": 3, "finished": 1, "ok": 1, "diverged": 0,
                                   "error": 0, "remaining": 2}  # fmt: skip
    assert [r["case_id"] for r in read_rows(tmp_path / "rows.jsonl")] == ["a"]

    def full(fd: int) -> None:
        raise OSError(28, "No space left on device")

    with SweepStore(tmp_path, "digest") as store:
        monkeypatch.setattr(store_module.os, "fsync", full)
        with pytest.raises(DeltaError):
            store.append({"case_id": "b", "case_index": 1, "status": "ok", "x": 2.0})
        monkeypatch.undo()
        assert store.counts(3)["finished"] == 1
    assert [r["case_id"] for r in read_rows(tmp_path / "rows.jsonl")] == ["a"]


# --------------------------------------------------------------------------------------
# Engines, folders and kills


@pytest.fixture(scope="module")
def pool_run(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Any]:
    tmp = tmp_path_factory.mktemp("pool")
    out = tmp / "out"
    report = run_sweep(fast_spec(tmp), out, workers=2, progress=False)
    return {"out": out, "report": report, "rows": read_rows(out / "rows.jsonl")}


@pytest.mark.slow
def test_pool_writes_every_row_once_and_a_rerun_skips_them(pool_run: dict[str, Any]) -> None:
    out, report, rows = pool_run["out"], pool_run["report"], pool_run["rows"]
    assert report.ran == 12 and report.counts["finished"] == 12
    statuses = {(r["torque_limit_N_m"], r["status"]) for r in rows}
    assert statuses == {(100.0, "ok"), (0.5, "diverged")}
    assert len({r["case_id"] for r in rows}) == 12
    table = load_results(out)
    import pyarrow.parquet as pq

    assert pq.read_table(out / "results.parquet").num_rows == table.num_rows == 12
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["status"] == "complete" and manifest["counts"]["diverged"] == 6
    assert manifest["versions"]["delta-pin"] and manifest["spec"]["random"]["samples"] == 3
    again = run_sweep(manifest["spec"], out, workers=1, progress=False)  # the manifest's spec
    assert again.ran == 0 and again.skipped == 12
    assert len(read_rows(out / "rows.jsonl")) == 12
    case = next(r for r in rows if r["status"] == "ok")
    res = replay_case(out, case["case_id"])
    # the row's metrics were accumulated in the batch loop (sums in sample order), the
    # replay's computed from its signals (numpy's pairwise means): equal to rounding
    assert res.metrics.rmse_joint_deg == pytest.approx(case["rmse_joint_deg"], rel=1e-12)


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def stop(proc: subprocess.Popen[bytes]) -> None:
    """End the process group this test started (its leader may be dead already)."""
    for sig in (signal.SIGTERM, signal.SIGKILL):
        try:
            os.killpg(proc.pid, sig)
        except ProcessLookupError:
            break
        try:
            proc.wait(10)
        except subprocess.TimeoutExpired:
            continue
        if sig == signal.SIGTERM and not alive_group(proc.pid):
            break


def alive_group(pgid: int) -> bool:
    try:
        os.killpg(pgid, 0)
    except ProcessLookupError:
        return False
    return True


def env() -> dict[str, str]:
    return {**os.environ, "PYTHONPATH": str(ROOT)}


@pytest.fixture()
def dask_cluster() -> Iterator[str]:
    pytest.importorskip("distributed")
    port = free_port()
    address = f"tcp://127.0.0.1:{port}"
    common = {"env": env(), "start_new_session": True, "stdout": subprocess.DEVNULL}
    sched = subprocess.Popen(
        [sys.executable, "-m", "dask", "scheduler", "--host", "127.0.0.1", "--port", str(port),
         "--no-dashboard"], stderr=subprocess.DEVNULL, **common,
    )  # fmt: skip
    worker = None
    try:
        worker = subprocess.Popen(
            [sys.executable, "-m", "dask", "worker", address, "--nworkers", "2", "--nthreads",
             "1", "--host", "127.0.0.1", "--no-dashboard", "--death-timeout", "60"],
            stderr=subprocess.DEVNULL, **common,
        )  # fmt: skip
        yield address
    finally:
        if worker is not None:
            stop(worker)
        stop(sched)


@pytest.mark.slow
def test_dask_gives_the_rows_of_the_pool(
    pool_run: dict[str, Any], dask_cluster: str, tmp_path: Path
) -> None:
    report = run_sweep(fast_spec(tmp_path), tmp_path / "dask", engine="dask", address=dask_cluster)
    assert report.engine["engine"] == "dask" and report.engine["workers"] == 2
    rows = read_rows(tmp_path / "dask" / "rows.jsonl")
    assert {r["pid"] for r in rows}.isdisjoint({os.getpid()})
    assert stable(rows) == stable(pool_run["rows"])  # same seeds, equal metrics, same errors


def children(pid: int) -> list[int]:
    out = []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(fields[1]) == pid:
            out.append(int(stat.parent.name))
    return out


def cmdline(pid: int) -> str:
    try:
        return Path(f"/proc/{pid}/cmdline").read_bytes().replace(b"\0", b" ").decode()
    except OSError:
        return ""


def start_driver(spec: Path, out: Path) -> subprocess.Popen[bytes]:
    return subprocess.Popen(
        [sys.executable, "-m", "delta_pin.sweep", str(spec), "--out", str(out), "--workers", "2",
         "--no-progress", "--no-batch"],
        env=env(), stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, start_new_session=True,
    )  # fmt: skip


def wait_rows(out: Path, n: int, proc: subprocess.Popen[bytes], timeout: float = 120.0) -> int:
    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout:
        rows = out / "rows.jsonl"
        k = rows.read_bytes().count(b"\n") if rows.is_file() else 0
        if k >= n or proc.poll() is not None:
            return k
        time.sleep(0.02)
    raise AssertionError(f"no {n} rows in {timeout} s")


@pytest.mark.slow
def test_sigkill_of_the_driver_loses_only_the_cases_in_flight(
    kill_run: list[dict[str, Any]], tmp_path: Path
) -> None:
    spec, out = kill_spec(tmp_path), tmp_path / "out"
    proc = start_driver(spec, out)
    try:
        wait_rows(out, 1, proc)
        mine = children(proc.pid)
        pool = [p for p in mine if re.search("spawn_main|resource_tracker", cmdline(p))]
        workers = [p for p in pool if "spawn_main" in cmdline(p)]
        os.kill(proc.pid, signal.SIGKILL)  # the driver only: its workers are orphaned
        proc.wait(10)
        before = len(read_rows(out / "rows.jsonl"))
        assert 1 <= before < 12, "the kill came too late to test anything"
        t0 = time.monotonic()  # an orphaned worker ends by itself, in the middle of its case
        while any(cmdline(p) for p in pool) and time.monotonic() - t0 < 10:
            time.sleep(0.1)
        assert len(workers) == 2 and len(pool) == 3, [cmdline(p) for p in pool]
        assert not any(cmdline(p) for p in pool), "orphaned workers or resource tracker still run"
    finally:
        stop(proc)
    report = run_sweep(spec, out, workers=2, progress=False, batch=False)
    assert report.skipped == before and report.ran == 12 - before
    rows = read_rows(out / "rows.jsonl")
    assert len(rows) == 12 and stable(rows) == stable(kill_run)


@pytest.mark.slow
def test_sigkill_of_a_worker_reruns_its_cases(
    kill_run: list[dict[str, Any]], tmp_path: Path
) -> None:
    spec, out = kill_spec(tmp_path), tmp_path / "out"
    proc = start_driver(spec, out)
    try:
        wait_rows(out, 1, proc)
        workers = [p for p in children(proc.pid) if "spawn_main" in cmdline(p)]
        assert workers, "no worker process found"
        os.kill(workers[0], signal.SIGKILL)
        assert proc.wait(120) == 0, proc.stderr.read() if proc.stderr else ""
    finally:
        stop(proc)
    session = json.loads((out / "manifest.json").read_text())["sessions"][-1]
    assert session["restarts"] >= 1 and session["ran"] == 12  # the pool was rebuilt
    rows = read_rows(out / "rows.jsonl")
    assert len(rows) == 12 and stable(rows) == stable(kill_run)


# --------------------------------------------------------------------------------------
# The command


def test_the_command_dry_run_and_its_errors(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    parser = argparse.ArgumentParser(prog="delta-pin")
    runner = add_parser(parser.add_subparsers(dest="command"))
    args = parser.parse_args(["sweep", str(fast_spec(tmp_path)), "--out", str(tmp_path / "o"),
                              "--workers", "2", "--dry-run"])  # fmt: skip
    assert runner(args) == 0
    text = capsys.readouterr().out
    assert text.startswith("12 cases (0 already done, 12 to run)")
    # the figure is a measurement (a probe): its unit follows its size, s or min
    assert re.search(r"estimated wall time \d+(\.\d)? (s|min) on 2 workers", text)
    assert not (tmp_path / "o").exists()
    bad = tmp_path / "bad.toml"
    bad.write_text("[grid]\nspeed_scale = []\ncontroller = ['pd']\n")
    assert sweep_main([str(bad), "--out", str(tmp_path / "o")]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "grid.speed_scale" in err[0] and "0 cases" in err[0]
    code = sweep_main([str(bad), "--out", str(tmp_path / "o"), "--address", "tcp://x:1"])
    assert code == 1 and "--engine dask" in capsys.readouterr().err
