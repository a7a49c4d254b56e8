"""The closed loop's Python overhead over the bare ``pin.constraintDynamics`` floor, for this
checkout and, with ``--against REV``, for another commit in the same window (issue 12, item 5).

The task is ``bench_mujoco.py``'s selected run, shortened: PD + BSNN at 1 kHz on the full plant,
midpoint at 1 ms (two dynamics calls a period), scenario 1, the first ``--duration`` s (default
3) of the default cycle, ``run_closed_loop`` with every signal recorded. The floor is a bare
loop of as many ``pin.constraintDynamics`` calls on states of the run. Each measurement is
one fresh process (best of 5 runs and 5 floor loops); with ``--against`` the two checkouts
alternate for ``--rounds`` rounds (default 3), so that both see the same host: on this shared
machine the host's speed moves by a factor 2 between hours, and the Python parts more than
the C++ floor. Printed per process: the run and the floor per control period [us] and the
overhead run / floor - 1, also from the process's CPU time (less moved by other processes
on a loaded host). With ``--against``, the recorded arrays of both (angles,
velocities, platform positions, torques, over the same window, on both plants with PD, PD +
BSNN, PID and computed torque on the paper's model) are compared and must be equal to the
last bit (the exit status is 1 if not).

Run: python benchmarks/bench_overhead.py [--against REV] [--rounds 3] [--duration 3]
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent
CASES = (("full", "pd-bsnn"), ("full", "pd"), ("full", "pid"), ("full", "computed-torque"),
         ("simplified", "pd-bsnn"), ("simplified", "computed-torque"))  # fmt: skip


def measure(duration: float) -> dict[str, Any]:
    """In this process: the best run and floor [s] and a digest of the recorded arrays."""
    import numpy as np
    import pinocchio as pin

    import controllers as ctl
    from delta_pin.dynamics import FullPlant
    from delta_pin.dynamics.registry import make_plant
    from delta_pin.sim.runner import make_model, run_closed_loop
    from delta_pin.trajectory.cycle import default_cycle

    traj = default_cycle()
    ref = traj.precompute(1e-3, duration)
    plant = FullPlant(dt=1e-3, integrator="midpoint")
    m, d = plant.model, plant.data
    cms, cds, prox = plant.constraint_models, plant.constraint_datas, plant.proximal
    runs, floors, seq = [], [], []
    cpu_runs, cpu_floors = [], []
    cpu = time.process_time
    for rep in range(5):
        ctrl = ctl.make_controller("pd-bsnn", dt=1e-3)
        t0, c0 = time.perf_counter(), cpu()
        res = run_closed_loop(plant, ctrl, traj, 1, 1e-3, duration=duration, reference=ref)
        runs.append(time.perf_counter() - t0)
        cpu_runs.append(cpu() - c0)
        if rep == 0:  # states along the run, cycled for the floor's 2 (N - 1) calls
            qs = [plant.delta.assemble(q) for q in res.q_true[::50]]
            dqs = res.dq[::50]
            states = [
                (q, plant.delta.assemble_velocity(q, dq)) for q, dq in zip(qs, dqs, strict=True)
            ]
            seq = (states * (2 * len(ref) // len(states) + 1))[: 2 * (len(ref) - 1)]
        tau = np.zeros(m.nv)
        t0, c0 = time.perf_counter(), cpu()
        for q, v in seq:
            pin.constraintDynamics(m, d, q, v, tau, cms, cds, prox)
        floors.append(time.perf_counter() - t0)
        cpu_floors.append(cpu() - c0)
    digest = hashlib.sha256()
    for kind, name in CASES:
        p = make_plant(kind, dt=1e-3)
        c = ctl.make_controller(name, make_model(None), dt=1e-3)
        r = run_closed_loop(p, c, traj, 2, 1e-3, duration=duration, reference=ref)
        for arr in (r.q_true, r.q, r.dq, r.x, r.tau):
            digest.update(np.ascontiguousarray(arr).tobytes())
    return {
        "run": min(runs),
        "floor": min(floors),
        "cpu_run": min(cpu_runs),
        "cpu_floor": min(cpu_floors),
        "periods": len(ref),
        "digest": digest.hexdigest(),
    }


def child(root: Path, duration: float) -> dict[str, Any]:
    env = dict(os.environ, PYTHONPATH=str(root))
    cmd = [sys.executable, str(Path(__file__).resolve()), "--child", "--duration", str(duration)]
    out = subprocess.run(cmd, env=env, capture_output=True, text=True, check=False)
    if out.returncode != 0:
        sys.exit(f"measurement in {root} failed: {out.stderr.strip().splitlines()[-1:]}")
    result: dict[str, Any] = json.loads(out.stdout.strip().splitlines()[-1])
    return result


def show(label: str, r: dict[str, Any]) -> None:
    n = r["periods"]
    print(
        f"{label}: run {r['run'] / n * 1e6:6.1f} us a period, floor {r['floor'] / n * 1e6:5.1f} us "
        f"(2 calls), beyond the floor {(r['run'] - r['floor']) / n * 1e6:5.1f} us, "
        f"overhead {100 * (r['run'] / r['floor'] - 1):.0f} % (CPU time: "
        f"{100 * (r['cpu_run'] / r['cpu_floor'] - 1):.0f} %)"
    )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--against", metavar="REV", help="also measure this commit, alternated")
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--duration", type=float, default=3.0)
    ap.add_argument("--child", action="store_true", help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.child:
        print(json.dumps(measure(args.duration)))
        return
    print(f"{os.cpu_count()} CPUs; load average {os.getloadavg()[0]:.1f}")
    if args.against is None:
        show("this checkout", child(ROOT, args.duration))
        return
    with tempfile.TemporaryDirectory(prefix="bench-overhead-") as tmp:
        other = Path(tmp) / "other"
        git = ["git", "-C", str(ROOT)]
        subprocess.run([*git, "worktree", "add", "--detach", str(other), args.against],
                       check=True, capture_output=True)  # fmt: skip
        try:
            digests = set()
            for k in range(args.rounds):
                for label, root in ((args.against, other), ("this checkout", ROOT)):
                    r = child(root, args.duration)
                    digests.add(r["digest"])
                    show(f"round {k + 1}, {label}", r)
        finally:
            subprocess.run([*git, "worktree", "remove", "--force", str(other)], check=False)
    print(f"recorded arrays equal to the last bit in both: {len(digests) == 1}")
    if len(digests) != 1:
        sys.exit(1)


if __name__ == "__main__":
    main()
