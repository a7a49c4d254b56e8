"""The batch engine's throughput (issue 18, item 8), all in one run: simulated robot-seconds per
wall second of PD + BSNN on the full plant (distributed rods, scenario 2 with the payload on
the whole run) for N cases at once, beside the single-case loop (``run_closed_loop`` on
``FullPlant``), the bare ``pin.constraintDynamics`` floor of that loop (its RK4's four calls
a period, one thread) and MuJoCo's own C rollout (``mujoco.rollout``, open loop, the
package's MJCF, N = 100, on the threads given), plus the first-use compile time (in a fresh
process with an empty cache), the batch's memory per case and the ratios the issue's
targets are stated in.

The cases differ (payload 0.5 to 1.5 kg, the BSNN's input scale 80 to 120), so the batch
cannot share work between them. Each rate is the best of a few runs on new cases (seven at
N = 1, three up to N = 100, two at N = 1000, one beyond; the machine is shared: a run of
N = 1 takes about 10 ms, as long as a pause of the host), the single-case loop's and
its floor's the best of three. ``--duration`` s of the default cycle each (default 2).

N = 1 is measured twice: the first case of its cycle (its reference sampled: what one case
costs) and a second case of the same cycle (the reference from the process's store, as
every case after the first of a sweep). The sweeps record nothing per step: the rates
without recording (metrics accumulated in the loop) are printed beside the recorded ones.

Run: python benchmarks/bench_batch.py [--n 1,10,100,1000,10000] [--duration 2] [--threads 2]
[--json PATH] (docs/results/bench_batch.json is the file the sweeps page's table is written
from, by scripts/tables.py)
"""

from __future__ import annotations

import argparse
import math
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent


def configs(n: int, duration: float) -> list:
    from delta_pin.sim.config import RunConfig

    return [
        RunConfig(
            plant="full",
            controller="pd-bsnn",
            scenario=2,
            payload_schedule="always",
            payload_mass_kg=0.5 + (i % 101) / 100.0,
            controller_options={"input_scale": 80.0 + (i % 41)},
            duration_s=duration,
        )
        for i in range(n)
    ]


def batch_rate(n: int, duration: float, record: bool = True, shift: int = 0) -> float:
    """Robot-s per wall-s of N cases on the batch (its Python preparation included); with
    ``record`` every signal kept, else the metrics accumulated in the loop; ``shift``: the
    cases' payloads and input scales from that index on (new cases, the same cycle)."""
    from delta_pin.batch.engine import run_batch

    cfgs = configs(n + shift, duration)[shift:]
    t0 = time.perf_counter()
    outs = run_batch(cfgs, record=record)
    wall = time.perf_counter() - t0
    bad = [o.error for o in outs if o.error is not None]
    if bad:
        raise SystemExit(f"bench_batch: {len(bad)} cases failed: {bad[0]}")
    return n * duration / wall


def batch_memory(n: int, duration: float, record: bool = True) -> float:
    """Peak memory per case [bytes] of N cases on the batch, results kept (numpy's and
    Python's allocations, traced by tracemalloc in a run of its own: tracing slows it;
    the configs are made before), with every signal recorded or (``record=False``) the
    metrics accumulated in the loop, every case's metrics then read."""
    import tracemalloc

    from delta_pin.batch.engine import run_batch

    cfgs = configs(n, duration)
    tracemalloc.start()
    outs = run_batch(cfgs, record=record)
    for o in outs:
        assert o.result is not None and o.result.metrics.n_samples > 0
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    return peak / n


def single_rate(duration: float) -> tuple[float, float]:
    """(robot-s per wall-s of the single-case loop, of its bare constraintDynamics floor)."""
    import pinocchio as pin

    from delta_pin.sim.building import build_run
    from delta_pin.sim.runner import run_closed_loop

    (cfg,) = configs(1, duration)
    warm = build_run(cfg)  # the compiled single path loaded (or compiled) before the clock
    run_closed_loop(warm.plant, warm.controller, warm.trajectory, warm.scenario,
                    warm.control_dt, duration=0.02)  # fmt: skip
    wall = floor = math.inf
    for _ in range(3):  # best of three, as the batch's rates
        parts = build_run(cfg)
        t0 = time.perf_counter()
        res = run_closed_loop(parts.plant, parts.controller, parts.trajectory, parts.scenario,
                              parts.control_dt, duration=duration)  # fmt: skip
        wall = min(wall, time.perf_counter() - t0)
        plant = parts.plant
        m, d = plant.model, plant.data
        cms, cds, prox = plant.constraint_models, plant.constraint_datas, plant.proximal
        q, v, tau = plant.q.copy(), plant.v.copy(), np.zeros(m.nv)
        calls = 4 * (len(res) - 1)  # RK4: four calls a period at 1 ms
        cd = pin.constraintDynamics
        t0 = time.perf_counter()
        for _ in range(calls):
            cd(m, d, q, v, tau, cms, cds, prox)
        floor = min(floor, time.perf_counter() - t0)
    return duration / wall, duration / floor


def mujoco_rate(duration: float, threads: int, n: int = 100) -> float | None:
    """Robot-s per wall-s of mujoco.rollout (open loop) on N = 100 copies, or None."""
    try:
        import mujoco
        from mujoco import rollout
    except ImportError:
        return None
    from delta_pin.robot.mjcf import mjcf_string

    model = mujoco.MjModel.from_xml_string(mjcf_string())
    steps = int(round(duration / model.opt.timestep))
    datas = [mujoco.MjData(model) for _ in range(threads)]
    state_size = mujoco.mj_stateSize(model, mujoco.mjtState.mjSTATE_FULLPHYSICS)
    state = np.zeros((n, state_size))
    mujoco.mj_getState(model, datas[0], state[0], mujoco.mjtState.mjSTATE_FULLPHYSICS)
    state[:] = state[0]
    control = np.zeros((n, steps, model.nu))
    t0 = time.perf_counter()
    rollout.rollout(model, datas, state, control)
    return n * duration / (time.perf_counter() - t0)


def compile_time() -> float:
    """Wall [s] of the first use in a fresh process with an empty numba cache."""
    cache = Path(tempfile.mkdtemp(prefix="delta-pin-numba-"))
    env = dict(os.environ, NUMBA_CACHE_DIR=str(cache), PYTHONPATH=str(ROOT))
    code = (
        "import time; t = time.perf_counter(); import delta_pin.batch.kernels; "
        "from delta_pin.batch.engine import run_batch; from delta_pin.sim.config import "
        "RunConfig; run_batch([RunConfig(plant='full', controller='pd-bsnn', duration_s=0.01)]);"
        " print(time.perf_counter() - t)"
    )
    try:
        out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True,
                             text=True, check=True, timeout=600)  # fmt: skip
        return float(out.stdout.strip().splitlines()[-1])
    finally:
        shutil.rmtree(cache, ignore_errors=True)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", default="1,10,100,1000,10000", help="batch sizes (comma-separated)")
    ap.add_argument("--duration", type=float, default=2.0, help="robot time of a case [s]")
    ap.add_argument("--threads", type=int, default=os.cpu_count() or 1, help="threads")
    ap.add_argument("--no-compile", action="store_true", help="skip the first-use compile")
    ap.add_argument("--memory-n", type=int, default=100000, help="largest N of the memory run")
    ap.add_argument("--json", type=Path, metavar="PATH", help="write the figures here too")
    args = ap.parse_args()
    import numba

    numba.set_num_threads(min(args.threads, numba.config.NUMBA_NUM_THREADS))
    from delta_pin.batch.engine import run_batch

    run_batch(configs(1, 0.01))  # loads the compiled kernels (from the disk cache),
    run_batch(configs(1, 0.01), record=False)  # both kinds of call
    single, floor = single_rate(args.duration)
    mj = mujoco_rate(args.duration, args.threads)
    print(f"threads: {numba.get_num_threads()}; robot time per case {args.duration:g} s")
    print(f"single-case loop (FullPlant, one process):  {single:9.2f} robot-s per wall-s")
    print(f"its bare constraintDynamics floor:          {floor:9.2f} robot-s per wall-s")
    if mj is not None:
        print(f"MuJoCo rollout, open loop, N = 100:         {mj:9.2f} robot-s per wall-s")
    print("N      batch robot-s/wall-s   x single   x MuJoCo   not recorded   peak memory per case")
    rows = []
    sizes = [int(x) for x in args.n.split(",")]
    for n in sizes:
        # best of a few runs (the machine is shared); each run new cases (new payloads and
        # input scales), and at N = 1 a new reference too (a duration 1 ms longer each time:
        # another reference to sample, as the first case of a cycle has)
        # (N = 1: seven, each about 10 ms, as short as a pause of the shared host)
        reps = 7 if n == 1 else 3 if n <= 100 else 2 if n <= 1000 else 1
        dur = [args.duration + (1e-3 * k if n == 1 else 0.0) for k in range(2 * reps)]
        # every signal of N > 1000 cases recorded would not fit (about 0.5 MB a case)
        rate = (max(batch_rate(n, dur[k], shift=k * n) for k in range(reps))
                if n <= 1000 else None)  # fmt: skip
        bare = max(batch_rate(n, dur[k], record=False, shift=k * n) for k in range(reps, 2 * reps))
        mem = batch_memory(min(n, 100), args.duration)
        shown = rate if rate is not None else bare
        vs_mj = f"{shown / mj:8.1f}" if mj else "     n/a"
        print(f"{n:<6d} {rate or float('nan'):18.1f}   {shown / single:8.1f}   {vs_mj}   "
              f"{bare:12.1f}   {mem / 1e3:10.1f} kB")  # fmt: skip
        rows.append({"n_cases": n,
                     "recorded_robot_s_per_s": None if rate is None else round(rate, 2),
                     "not_recorded_robot_s_per_s": round(bare, 2),
                     "recorded_peak_memory_per_case_kB_n_le_100": round(mem / 1e3, 2)})  # fmt: skip
    again = None
    if 1 in sizes:  # a second case of the same cycle: its reference from the store
        again = max(batch_rate(1, args.duration, shift=7 + k) for k in range(3))
        print(f"N = 1, a second case of the same cycle: {again:.1f} robot-s per wall-s "
              f"({again / single:.1f} x single)")  # fmt: skip
    print("memory per case without recording (metrics accumulated in the loop, all read):")
    memory = []
    for n, dur in ((1000, args.duration), (10000, 0.2), (int(args.memory_n), 0.2)):
        kb = batch_memory(n, dur, record=False) / 1e3
        print(f"  N = {n:<7d} {dur:4g} s each: {kb:8.2f} kB")
        memory.append({"n_cases": n, "duration_s": dur, "kB_per_case": round(kb, 3)})
    compile_s = None
    if not args.no_compile:
        compile_s = compile_time()
        print(f"first-use compile (fresh process, empty cache): {compile_s:.1f} s")
    if args.json:
        sys.path.insert(0, str(ROOT / "scripts"))
        from results_file import write_results

        write_results(args.json, {
            "threads": numba.get_num_threads(),
            "case_duration_s": args.duration,
            "single_case_loop_robot_s_per_s": round(single, 3),
            "constraint_dynamics_floor_robot_s_per_s": round(floor, 3),
            "mujoco_rollout_robot_s_per_s": None if mj is None else round(mj, 3),
            "batch": rows,
            "n1_second_case_robot_s_per_s": None if again is None else round(again, 2),
            "memory_not_recorded": memory,
            "first_use_compile_s": None if compile_s is None else round(compile_s, 1),
        })  # fmt: skip


if __name__ == "__main__":
    main()
