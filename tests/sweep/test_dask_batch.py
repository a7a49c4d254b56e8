"""Scale-out on the batch engine: a sweep whose chunks run on the compiled batch engine gives
the same rows on a real ``dask scheduler`` + ``dask worker`` on 127.0.0.1 as on the local
process pool: the same case ids, every metric and knob column equal, and ``engine`` =
``batch`` for every case the batch engine covers (both plants, a diverging torque limit);
MuJoCo cases, which it does not cover, run on the single-case path within the chunks."""

from __future__ import annotations

import importlib.util
import os
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest
from test_sweep import free_port, stop  # the sweep tests' process helpers

from delta_pin.schema import METRIC_COLUMNS
from delta_pin.sweep import VOLATILE_COLUMNS, plan_cases, run_sweep
from delta_pin.sweep.spec import load_spec
from delta_pin.sweep.store import read_rows

pytest.importorskip("distributed")

ROOT = Path(__file__).resolve().parents[2]
HAS_MUJOCO = importlib.util.find_spec("mujoco") is not None

#: 16 short cases the batch engine covers (both plants, PD and PD + BSNN, a torque limit of
#: 0.5 N m that cannot hold the arms: diverged rows; seeded encoder noise), plus two on MuJoCo
#: (no encoder there) when it is installed.
SPEC = """
[sweep]
name = "dask-batch"
[base]
scenario = 2
speed_scale = 4.0
duration_s = 0.5
[[grid]]
plant = ["simplified", "full"]
controller = ["pd", "pd-bsnn"]
torque_limit_Nm = [100.0, 0.5]
encoder.noise_rad = [3e-6]
[random]
samples = 2
seed = 11
payload_mass_kg = { uniform = [0.5, 1.5] }
"""
MUJOCO_GRID = """
[[grid]]
plant = ["mujoco"]
controller = ["pd"]
"""


def spec_file(tmp_path: Path) -> Path:
    path = tmp_path / "dask-batch.toml"
    text = SPEC.replace("[random]", (MUJOCO_GRID if HAS_MUJOCO else "") + "[random]")
    path.write_text(text)
    return path


def start(cmd: list[str]) -> subprocess.Popen[bytes]:
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    return subprocess.Popen(
        cmd,
        env=env,
        start_new_session=True,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )


@pytest.fixture()
def scheduler() -> Iterator[str]:
    """A real scheduler and one ``dask worker`` process of two single-threaded workers."""
    port = free_port()
    address = f"tcp://127.0.0.1:{port}"
    sched = start(
        [sys.executable, "-m", "dask", "scheduler", "--host", "127.0.0.1", "--port", str(port),
         "--no-dashboard"]
    )  # fmt: skip
    worker = None
    try:
        worker = start(
            [sys.executable, "-m", "dask", "worker", address, "--nworkers", "2", "--nthreads",
             "1", "--host", "127.0.0.1", "--no-dashboard", "--death-timeout", "60"]
        )  # fmt: skip
        yield address
    finally:
        if worker is not None:
            stop(worker)
        stop(sched)


def by_case(rows: list[dict[str, Any]]) -> dict[str, dict[str, Any]]:
    return {r["case_id"]: {k: v for k, v in r.items() if k not in VOLATILE_COLUMNS} for r in rows}


@pytest.mark.slow
def test_a_batch_sweep_on_dask_gives_the_rows_of_the_pool(scheduler: str, tmp_path: Path) -> None:
    spec = spec_file(tmp_path)
    plan = plan_cases(load_spec(spec))
    pool = run_sweep(spec, tmp_path / "pool", workers=2, progress=False)
    dask = run_sweep(spec, tmp_path / "dask", engine="dask", address=scheduler, progress=False)
    assert pool.engine["engine"] == "local" and dask.engine["engine"] == "dask"
    assert dask.engine["workers"] == 2
    local_rows = read_rows(tmp_path / "pool" / "rows.jsonl")
    dask_rows = read_rows(tmp_path / "dask" / "rows.jsonl")
    assert {r["pid"] for r in dask_rows}.isdisjoint({os.getpid()})  # run by the workers
    a, b = by_case(local_rows), by_case(dask_rows)
    assert sorted(a) == sorted(b) == sorted(plan.ids)  # every case once, on both
    for case_id, row in a.items():
        assert row == b[case_id], case_id  # every metric and knob column, status, engine
    statuses = {(r["plant"], r["torque_limit_N_m"], r["status"]) for r in a.values()}
    assert ("full", 100.0, "ok") in statuses and ("simplified", 0.5, "diverged") in statuses
    finite = [r for r in a.values() if r["status"] == "ok"]
    missing = {(r["plant"], c) for r in finite for c in METRIC_COLUMNS if r[c] is None}
    assert finite and not missing, missing
    for row in a.values():
        assert row["engine"] == ("single" if row["plant"] == "mujoco" else "batch"), row
    assert any(r["plant"] == "mujoco" for r in a.values()) == HAS_MUJOCO
