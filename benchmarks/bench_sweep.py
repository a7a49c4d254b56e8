"""Throughput of a sweep with 1 and 2 workers, on the process pool and on Dask.

The same spec (``--cases`` cases of ``--robot-time`` s each: PD and PD + BSNN on both plants,
seeded random payload masses) runs four times into fresh folders: the local pool with 1 and 2
workers, then a real Dask scheduler on 127.0.0.1 with one ``dask worker`` process of 1 and
then 2 single-threaded workers. Printed per run: the wall time of the whole session (start of
the workers included), cases per minute over it, and cases per minute in the steady state
(from the first row of each worker to the last row, from the rows' own finish times); then the
2-vs-1 ratios (the target is >= 1.8 on 2 cores), the CPU time the workers got (cores used on
average) and the load average of the machine before and after each run, since other jobs on a
shared machine take cores away. The four runs must
give the same rows (checked).

Run: python benchmarks/bench_sweep.py [--cases 12] [--robot-time 1.5] [--single-case] [--json PATH]

``--single-case`` runs every case on the single-case path (``run_sweep(batch=False)``): the
compiled batch engine, the default, makes these cases so cheap that the workers' start-up
dominates the session (its throughput is bench_batch.py's).

``--json PATH`` also writes the figures (docs/results/bench_sweep.json is the file the sweeps
page's throughput table is written from, by scripts/tables.py).
"""

from __future__ import annotations

import argparse
import os
import resource
import signal
import socket
import subprocess
import sys
import tempfile
import time
from datetime import datetime
from pathlib import Path
from typing import Any

from delta_pin.sweep import VOLATILE_COLUMNS, parse_spec, run_sweep
from delta_pin.sweep.store import read_rows

ROOT = Path(__file__).resolve().parent.parent


def spec(cases: int, robot_time: float) -> Any:
    samples = max(1, cases // 4)
    return parse_spec(
        {
            "sweep": {"name": "bench"},
            "base": {"scenario": 2, "duration_s": robot_time},
            "grid": {"controller": ["pd", "pd-bsnn"], "plant": ["simplified", "full"]},
            "random": {"samples": samples, "seed": 1, "payload_mass_kg": {"uniform": [0.5, 1.5]}},
        }
    )


def steady_rate(rows: list[dict[str, Any]], workers: int) -> float:
    """Cases per minute between the first row of each worker and the last row."""
    t = sorted(datetime.fromisoformat(r["finished_utc"]).timestamp() for r in rows)
    if len(t) <= workers:
        return float("nan")
    return 60.0 * (len(t) - workers) / (t[-1] - t[workers - 1])


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def start(cmd: list[str]) -> subprocess.Popen[bytes]:
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    return subprocess.Popen(
        cmd,
        env=env,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        start_new_session=True,
    )


def stop(proc: subprocess.Popen[bytes]) -> None:
    for sig in (signal.SIGTERM, signal.SIGKILL):
        try:
            os.killpg(proc.pid, sig)
            proc.wait(10)
            return
        except ProcessLookupError:
            return
        except subprocess.TimeoutExpired:
            continue


def load() -> str:
    return "/".join(f"{v:.1f}" for v in os.getloadavg())


def children_cpu() -> float:
    """CPU seconds of the finished child processes (and theirs), user + system."""
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def run(
    label: str, the_spec: Any, workers: int, folder: Path, address: str | None, batch: bool
) -> dict:
    before = load()
    t0 = time.perf_counter()
    engine = "dask" if address else "local"
    report = run_sweep(
        the_spec,
        folder,
        workers if not address else None,
        engine,
        address,
        progress=False,
        batch=batch,
    )
    wall = time.perf_counter() - t0
    rows = read_rows(folder / "rows.jsonl")
    out = {
        "label": label,
        "workers": workers,
        "wall": wall,
        "rate": 60.0 * report.ran / wall,
        "steady": steady_rate(rows, workers),
        "load": f"{before} -> {load()}",
        "cpu_s": float("nan"),
        "statuses": {k: [r["status"] for r in rows].count(k) for k in {r["status"] for r in rows}},
        "rows": {
            r["case_id"]: {k: v for k, v in r.items() if k not in VOLATILE_COLUMNS} for r in rows
        },
    }
    return out


def show(r: dict) -> None:
    print(
        f"{r['label']:<5} {r['workers']} workers: {r['wall']:5.1f} s wall, {r['rate']:5.1f} "
        f"cases/min (steady {r['steady']:5.1f}), workers' CPU {r['cpu_s']:5.1f} s = "
        f"{r['cpu_s'] / r['wall']:.2f} cores on average, load {r['load']}, rows {r['statuses']}",
        flush=True,
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--cases", type=int, default=12, help="cases (a multiple of 4)")
    parser.add_argument("--robot-time", type=float, default=1.5, help="robot time a case [s]")
    parser.add_argument("--json", type=Path, metavar="PATH", help="write the figures here too")
    parser.add_argument(
        "--single-case", action="store_true", help="every case on the single-case path"
    )
    args = parser.parse_args()
    the_spec = spec(args.cases, args.robot_time)
    print(
        f"{the_spec.n_cases} cases of {args.robot_time} s of robot time; {os.cpu_count()} CPUs; "
        f"load average (1/5/15 min) {load()}",
        flush=True,
    )
    batch = not args.single_case
    results = []
    with tempfile.TemporaryDirectory() as tmp:
        for n in (1, 2):
            cpu = children_cpu()
            results.append(run("pool", the_spec, n, Path(tmp) / f"pool{n}", None, batch))
            results[-1]["cpu_s"] = children_cpu() - cpu  # the pool's workers are reaped
            show(results[-1])
        for n in (1, 2):
            port = free_port()
            address = f"tcp://127.0.0.1:{port}"
            sched = start(
                [sys.executable, "-m", "dask", "scheduler", "--host", "127.0.0.1", "--port",
                 str(port), "--no-dashboard"]
            )  # fmt: skip
            worker = start(
                [sys.executable, "-m", "dask", "worker", address, "--nworkers", str(n),
                 "--nthreads", "1", "--host", "127.0.0.1", "--no-dashboard"]
            )  # fmt: skip
            cpu = children_cpu()
            try:
                from distributed import Client

                with Client(address, timeout="30s") as client:
                    client.wait_for_workers(n, timeout=60)  # all of them, before the clock
                results.append(run("dask", the_spec, n, Path(tmp) / f"dask{n}", address, batch))
            finally:
                stop(worker)
                stop(sched)
            # the scheduler's and the workers' CPU, start-up included (reaped when stopped)
            results[-1]["cpu_s"] = children_cpu() - cpu
            show(results[-1])
    same = all(r["rows"] == results[0]["rows"] for r in results)
    print(f"identical rows in the four runs: {same}")
    engines = {}
    for engine in ("pool", "dask"):
        one, two = (r for r in results if r["label"] == engine)
        print(
            f"{engine}: 2 vs 1 workers {two['rate'] / one['rate']:.2f} x (whole session), "
            f"{two['steady'] / one['steady']:.2f} x (steady state)"
        )
        engines[engine] = {
            f"{r['workers']}_workers": {
                "wall_s": round(r["wall"], 2),
                "cases_per_min": round(r["rate"], 1),
                "steady_cases_per_min": round(r["steady"], 1),
                "workers_cpu_s": round(r["cpu_s"], 2),
                "cores_used": round(r["cpu_s"] / r["wall"], 2),
                "load_average_before_after": r["load"],
                "rows_by_status": r["statuses"],
            }
            for r in (one, two)
        }
        engines[engine]["2_vs_1_whole_session"] = round(two["rate"] / one["rate"], 3)
        engines[engine]["2_vs_1_steady_state"] = round(two["steady"] / one["steady"], 3)
    if args.json:
        sys.path.insert(0, str(ROOT / "scripts"))
        from results_file import write_results

        figures = {
            "cases": the_spec.n_cases,
            "robot_time_s": args.robot_time,
            "engine": "batch" if batch else "single-case",
            "identical_rows": same,
            "engines": engines,
        }
        write_results(args.json, figures, extra=("dask", "distributed"))


if __name__ == "__main__":
    main()
