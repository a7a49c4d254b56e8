"""``delta-pin sweep --dry-run``: the cases left to run and the wall time they will take, on the
engine that will run each (the compiled batch engine where it covers a case, the single-case
path elsewhere), measured on this machine.

The measurement runs in one fresh interpreter, as a worker of the pool is one: its start (the
imports, then a first shortened case of each kind, which loads the batch engine's compiled
kernels and builds the models), then each kind's first case cut to 0.1 and 0.3 s of robot time
(the difference gives the cost of a plant step, the rest the set-up of a case). The estimate is

    driver start + worker start + sum over the cases left of (set-up + steps x step cost) / workers
    + the closing writes,

the driver's start being the same imports as a worker's (they are the same modules) and the
closing writes the table's (pyarrow's import and write, when installed). Rationale and the
check against a measured run: docs/sweep-estimate.md.
"""

from __future__ import annotations

import json
import os
import pickle
import subprocess
import sys
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ..errors import SweepEngineError
from ..validation import file_path
from .driver import as_spec, batch_available, check_workers
from .planning import Case, plan_cases, plant_dt, robot_time
from .spec import SweepSpec
from .store import check_folder, done_rows, has_parquet

__all__ = ["Estimate", "estimate", "PROBE_DURATIONS_S"]

#: The robot times [s] each kind's first case is cut to, to separate set-up and step cost.
PROBE_DURATIONS_S = (0.1, 0.3)
#: The robot time [s] of the warm-up case of each kind (the worker's first).
_WARM_UP_S = 0.05


@dataclass
class Estimate:
    """``--dry-run``: the count (all, done, left), the robot time of the cases left, and the
    wall time on ``workers`` [s], with the probe of each (plant, integrator, controller,
    engine) and the measured starts [s]."""

    n_cases: int
    done: int
    robot_time_s: float
    workers: int
    wall_s: float
    probe: dict[str, dict[str, float]]
    worker_start_s: float = 0.0
    driver_start_s: float = 0.0
    closing_s: float = 0.0

    def summary(self) -> str:
        todo = self.n_cases - self.done
        if not todo:
            return f"{self.n_cases} cases ({self.done} already done, 0 to run): nothing to run"
        lines = [
            f"{self.n_cases} cases ({self.done} already done, {todo} to run), "
            f"{self.robot_time_s:.1f} s of robot time to run",
            f"estimated wall time {_duration(self.wall_s)} on {self.workers} workers (a probe "
            "of each plant, controller and engine on this machine, scaled by the plant steps, "
            f"plus {self.driver_start_s:.1f} s for the command to start, "
            f"{self.worker_start_s:.1f} s for a worker to start and "
            f"{self.closing_s:.1f} s for the closing writes)",
        ]
        for key, p in self.probe.items():
            lines.append(
                f"  {key}: {p['cases']:.0f} cases to run, {p['per_step_us']:.0f} us a plant "
                f"step, {p['setup_s']:.2f} s set-up a case"
            )
        return "\n".join(lines)


def _duration(s: float) -> str:
    if s < 10:
        return f"{s:.1f} s"
    if s < 120:
        return f"{s:.0f} s"
    if s < 7200:
        return f"{s / 60:.1f} min"
    return f"{s / 3600:.1f} h"


def _engine_of(case: Case, batch: bool) -> str:
    """The engine that will run ``case``: ``"batch"`` or ``"single"``."""
    if not batch:
        return "single"
    from ..batch.engine import unbatchable
    from .worker import case_config

    try:
        return "single" if unbatchable(case_config(case)) else "batch"
    except Exception:  # a case that cannot build: its error row comes from the single path
        return "single"


def _cut(case: Case, duration: float) -> Case:
    cfg = dict(case.config)
    cfg["duration_s"] = duration
    cfg["max_error_rad"] = 1e9  # a probe measures the cost, not the tracking
    return Case(case.index, case.case_id, cfg, case.cycle)


def estimate(
    spec: SweepSpec | Mapping[str, Any] | str | Path,
    out: str | Path | None = None,
    workers: int | None = None,
    *,
    batch: bool = True,
) -> Estimate:
    """Count the cases (and those already done in ``out``) and estimate the wall time of the
    cases left on ``workers``, each on the engine :func:`~delta_pin.sweep.run_sweep` will
    give it (``batch`` as there; without numba every case is the single path's). ``out`` is
    checked as :func:`run_sweep` checks it (the same errors), without writing anything.

    Raises:
        InvalidParameterError, SweepSpecError, SweepFolderError: as for :func:`run_sweep`.
        SweepEngineError: the measuring interpreter failed.
    """

    check_workers(workers)
    if out is not None:
        file_path("out", out)
    plan = plan_cases(as_spec(spec))
    done: set[str] = set()
    if out is not None and check_folder(out, plan.digest) is not None:
        done = set(done_rows(out, plan.ids))
    use_batch = batch and batch_available()
    groups: dict[tuple[str, ...], dict[str, float]] = {}
    first: dict[tuple[str, ...], Case] = {}
    left_time = 0.0
    for case in plan.cases():
        if case.case_id in done:
            continue
        c = case.config
        key: tuple[str, ...] = (c["plant"], c["integrator"], c["controller"])
        key += (_engine_of(case, use_batch),)
        t = robot_time(c, sum(float(s["duration"]) for s in case.cycle["segments"]))
        g = groups.setdefault(key, {"cases": 0, "steps": 0.0})
        g["cases"] += 1
        g["steps"] += t / plant_dt(c)
        left_time += t
        first.setdefault(key, case)
    left = plan.n_cases - len(done)
    n = check_workers(workers, left)
    if not left:
        return Estimate(plan.n_cases, len(done), 0.0, n, 0.0, {})
    measured = _measure(first, n)
    total = 0.0
    probe: dict[str, dict[str, float]] = {}
    for key, g in groups.items():
        (short, s_steps), (long_, l_steps) = measured["probes"]["/".join(key)]
        per_step = max(0.0, (long_ - short) / max(1, l_steps - s_steps))
        setup = max(0.0, short - per_step * s_steps)
        total += g["cases"] * setup + g["steps"] * per_step
        probe["/".join(key)] = {"cases": g["cases"], "per_step_us": per_step * 1e6}
        probe["/".join(key)]["setup_s"] = setup
    start, imports = measured["start_s"], measured["interpreter_s"] + measured["import_s"]
    closing = measured["closing_s"] + measured["exit_s"]
    wall = imports + start + total / n + closing
    return Estimate(plan.n_cases, len(done), left_time, n, wall, probe, start, imports, closing)


# A measuring interpreter: argv = the pickled {name: (engine, case)} file, the wall clock at
# its launch, and "probe" for the one that probes (after the others have exited, it waits
# for a line on stdin). Prints its timings (JSON) and exits.
_MEASURE = r"""
import json, pickle, sys, time
launched = float(sys.argv[2])
t0 = time.perf_counter()
import controllers
from delta_pin.sweep.dryrun import measure_in_worker
imports = time.perf_counter() - t0
with open(sys.argv[1], "rb") as fh:
    cases = pickle.load(fh)
out = measure_in_worker(cases, sys.argv[3] == "probe", t0, imports)
out["interpreter_s"] = t0 - (time.perf_counter() - (time.time() - launched))
out["start_s"] += out["interpreter_s"]
out["done_at"] = time.time()
print(json.dumps(out), flush=True)
"""


def _measure(first: Mapping[tuple[str, ...], Case], workers: int) -> dict[str, Any]:
    """Start ``workers`` measuring interpreters at once (as the pool starts its workers, so
    that their starts share the machine as the pool's do): each imports what a worker does
    and runs a warm-up case of each kind; the slowest start is the worker start. Then one
    of them runs the probes alone, and its exit is timed (the pool waits for its workers to
    exit at the end)."""
    import tempfile
    import time

    cases = {"/".join(k): (k[-1], case) for k, case in first.items()}
    root = str(Path(__file__).resolve().parents[2])
    path = os.pathsep.join(p for p in (root, os.environ.get("PYTHONPATH")) if p)
    env = {**os.environ, "PYTHONPATH": path}
    with tempfile.TemporaryDirectory(prefix="delta-pin-dry-run-") as tmp:
        data = Path(tmp) / "cases.pickle"
        data.write_bytes(pickle.dumps(cases))
        procs = [
            subprocess.Popen(
                [sys.executable, "-c", _MEASURE, str(data), repr(time.time()), role],
                stdin=subprocess.PIPE,
                stdout=subprocess.PIPE,
                stderr=subprocess.PIPE,
                env=env,
            )
            for role in ["probe"] + ["start"] * (workers - 1)
        ]
        results = [_finish(p) for p in procs[1:]]  # the others first: the probe runs alone
        probed = _finish(procs[0], b"go\n")
    probed["start_s"] = max(r["start_s"] for r in [probed, *results])
    return probed


def _finish(proc: subprocess.Popen[bytes], say: bytes = b"") -> dict[str, Any]:
    """Wait for a measuring interpreter (after writing ``say`` on its stdin); its timings,
    with the time it took to exit after its work (``exit_s``)."""
    import time

    out, err = proc.communicate(say)
    ended = time.time()
    if proc.returncode:
        tail = (err or b"").decode(errors="replace").strip().splitlines()[-1:]
        raise SweepEngineError(f"the dry run's probe failed: {' '.join(tail) or proc.returncode}")
    data: dict[str, Any] = json.loads(out.decode().strip().splitlines()[-1])
    data["exit_s"] = max(0.0, ended - data["done_at"])
    return data


def measure_in_worker(
    cases: Mapping[str, tuple[str, Case]], probing: bool, t0: float, imports: float
) -> dict[str, Any]:
    """In a measuring interpreter: its start [s] (since ``t0``: its imports, then a warm-up
    case of each kind on its engine); when ``probing``, after a line on stdin (the others
    are gone), each kind's (wall [s], plant steps) at :data:`PROBE_DURATIONS_S` and the
    closing writes' cost [s]."""
    import time

    from .worker import Chunk, run_case, run_chunk

    def run(engine: str, case: Case) -> None:
        if engine == "batch":
            run_chunk(Chunk((case,)))
        else:
            run_case(case)

    for engine, case in cases.values():
        run(engine, _cut(case, _WARM_UP_S))
    out: dict[str, Any] = {"start_s": time.perf_counter() - t0, "import_s": imports}
    if not probing:
        return out
    sys.stdin.readline()
    probes = {}
    for name, (engine, case) in cases.items():
        timed = []
        for d in PROBE_DURATIONS_S:
            t = time.perf_counter()
            run(engine, _cut(case, d))
            timed.append((time.perf_counter() - t, round(d / plant_dt(case.config))))
        probes[name] = timed
    t = time.perf_counter()
    if has_parquet():
        import pyarrow.parquet  # noqa: F401  (the closing write's import)
    out.update(probes=probes, closing_s=time.perf_counter() - t)
    return out
