"""Wall time of the main job, ``delta-pin reproduce``, on 1 and on 2 workers, against its floor
(issue 18's target: at most three times the floor on 2 workers).

Each run is the README's command, ``python -m delta_pin reproduce --out DIR --workers N``, in a
fresh process and a fresh folder (imports, the worker pool's start, the runs, the figures,
the HTML animations and the files all count), best of ``--repeats`` (default 2) after one
unmeasured warm-up run that fills the file caches. Printed per run: the wall time from the
outside, the job's own split (runs and figures summed over the jobs, from the report's last
line), the machine's load average before and after; then the 2-vs-1 ratio. All runs must give
the same tables (checked).

The floor: the wall time of the bare ``pin.constraintDynamics`` calls that the job's
full-plant runs make (their count read off results.json: periods x plant steps x the
scheme's evaluations), shared over two cores; measured in a fresh process after each
2-worker run, on states of a full-plant run (cycled), with the job's model and closures.
Printed: the best 2-worker wall time over the smallest floor.

Run: python benchmarks/bench_reproduce.py [--repeats 2]
"""

from __future__ import annotations

import argparse
import os
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
_SPLIT = re.compile(r"runs ([0-9.]+) s, figures ([0-9.]+) s")


def one_run(workers: int, folder: Path) -> tuple[float, str, str]:
    """(wall [s], the report's split line, tables.md) of one reproduce in a new process."""
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    cmd = [sys.executable, "-m", "delta_pin", "reproduce", "--out", str(folder)]
    t0 = time.perf_counter()
    proc = subprocess.run(
        [*cmd, "--workers", str(workers), "--no-progress"],
        env=env, capture_output=True, text=True, check=False,
    )  # fmt: skip
    wall = time.perf_counter() - t0
    if proc.returncode != 0:
        sys.exit(f"reproduce failed ({proc.returncode}): {proc.stderr.strip()}")
    split = _SPLIT.search(proc.stdout)
    text = f"runs {split.group(1)} s, figures {split.group(2)} s" if split else "?"
    return wall, text, (folder / "tables.md").read_text()


def floor(folder: Path) -> tuple[float, int]:
    """(the floor [s], the number of calls) of the reproduce that wrote ``folder``, measured
    in a new process."""
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    cmd = [sys.executable, str(Path(__file__).resolve()), "--floor", str(folder)]
    out = subprocess.run(cmd, env=env, capture_output=True, text=True, check=False)
    if out.returncode != 0:
        sys.exit(f"floor measurement failed: {out.stderr.strip().splitlines()[-1:]}")
    seconds, calls = out.stdout.split()
    return float(seconds), int(calls)


def measure_floor(folder: Path) -> None:
    """Print the floor [s] (shared over two cores) and the call count of ``folder``'s job."""
    import json

    import numpy as np
    import pinocchio as pin

    import controllers as ctl
    from delta_pin.dynamics import FullPlant
    from delta_pin.dynamics.schemes import EVALUATIONS
    from delta_pin.sim.runner import run_closed_loop
    from delta_pin.trajectory.cycle import default_cycle

    runs = json.loads((folder / "results.json").read_text())["runs"].values()
    full = [r for r in runs if r["plant"] == "full"]
    calls = sum(
        (r["n_samples"] - 1)
        * r["config"]["plant_substeps"]
        * EVALUATIONS[r["config"]["plant"]["integrator"]]
        for r in full
    )
    cfg = full[0]["config"]
    plant = FullPlant(mass_model=cfg["plant"]["mass_model"], dt=cfg["plant"]["dt_s"],
                      integrator=cfg["plant"]["integrator"])  # fmt: skip
    ctrl = ctl.make_controller("pd-bsnn", dt=cfg["control_dt_s"])
    res = run_closed_loop(plant, ctrl, default_cycle(), 2, cfg["control_dt_s"])
    states = []
    for q, dq in zip(res.q_true[::50], res.dq[::50], strict=True):
        qf = plant.delta.assemble(q)
        states.append((qf, plant.delta.assemble_velocity(qf, dq)))
    m, d = plant.model, plant.data
    cms, cds, prox = plant.constraint_models, plant.constraint_datas, plant.proximal
    tau = np.zeros(m.nv)
    seq = (states * (calls // len(states) + 1))[:calls]
    cd = pin.constraintDynamics
    t0 = time.perf_counter()
    for q, v in seq:
        cd(m, d, q, v, tau, cms, cds, prox)
    print(f"{(time.perf_counter() - t0) / 2.0} {calls}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=2)
    ap.add_argument("--floor", type=Path, help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.floor is not None:
        measure_floor(args.floor)
        return
    print(f"{os.cpu_count()} CPUs; load average {os.getloadavg()[0]:.1f}")
    best: dict[int, float] = {}
    tables: set[str] = set()
    floors: list[float] = []
    with tempfile.TemporaryDirectory(prefix="bench-reproduce-") as tmp:
        one_run(2, Path(tmp) / "warm-up")
        for workers in (2, 1):
            for k in range(args.repeats):
                load = os.getloadavg()[0]
                folder = Path(tmp) / f"w{workers}-{k}"
                wall, split, table = one_run(workers, folder)
                tables.add(table)
                best[workers] = min(best.get(workers, wall), wall)
                print(
                    f"{workers} worker{'s' if workers > 1 else ' '}: {wall:5.1f} s wall "
                    f"({split}, summed over the jobs); load {load:.1f} -> "
                    f"{os.getloadavg()[0]:.1f}"
                )
                if workers == 2:
                    seconds, calls = floor(folder)
                    floors.append(seconds)
                    print(f"  its floor: {calls} constraintDynamics calls, {seconds:.2f} s "
                          f"over two cores ({2e6 * seconds / calls:.1f} us a call)")  # fmt: skip
    low = min(floors)
    print(f"best: 1 worker {best[1]:.1f} s, 2 workers {best[2]:.1f} s; "
          f"2 vs 1: {best[1] / best[2]:.2f} x")  # fmt: skip
    print(f"floor {low:.2f} s; 2 workers / floor: {best[2] / low:.1f} x (target <= 3)")
    print(f"identical tables in all runs: {len(tables) == 1}")
    if len(tables) != 1:
        sys.exit(1)


if __name__ == "__main__":
    main()
