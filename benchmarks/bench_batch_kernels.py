"""Cost of the batch engine's closed-form kernels (delta_pin.batch) against Pinocchio's reduced
dynamics of the full plant (FullModel, FullPlant) for the same quantities, in one run.

Run: python benchmarks/bench_batch_kernels.py [--states 20000] [--compile] [--json PATH]
``--compile`` first times a cold compile in a subprocess with an empty numba cache. Prints
microseconds per state (best of several repeats; the machine is noisy, compare the ratios
printed in one run) and the largest relative differences to Pinocchio on the states timed.
``--json PATH`` also writes the figures (docs/results/bench_batch_kernels.json is the file
the batch kernels page's cost table is written from, by scripts/tables.py).
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
import timeit
from pathlib import Path
from typing import Any

import numba
import numpy as np

from delta_pin import FullPlant
from delta_pin.batch import OK, robot_array
from delta_pin.batch import closed_form as cf
from delta_pin.batch import kernels as kn
from delta_pin.dynamics import FullModel

ROOT = Path(__file__).resolve().parent.parent


def best(fn, number: int, repeat: int = 5) -> float:
    return min(timeit.repeat(fn, number=number, repeat=repeat)) / number


def cold_compile() -> float:
    code = (
        "import time, numpy as np\n"
        "t = time.perf_counter()\n"
        "from delta_pin.batch import kernels as kn, robot_array\n"
        "r = robot_array(); n = 4; q = np.zeros((n, 3)); o = np.empty((n, 3))\n"
        "s = np.empty(n, dtype=np.int64); m = np.empty((n, 3, 3))\n"
        "kn.dynamics_batch(r[None], q, q, m, o, o.copy(), o.copy(), s)\n"
        "kn.forward_dynamics_batch(r[None], q, q, q, o, o.copy(), s)\n"
        "kn.forward_dynamics_lanes(r[None], q, q, q, o, o.copy(), s)\n"
        "kn.forward_dynamics(r, q[0], q[0], q[0], o[0], o[1])\n"
        "kn.mass_matrix(r, q[0], m[0]); kn.bias(r, q[0], q[0], o[0])\n"
        "kn.gravity(r, q[0], o[0]); kn.platform_position(r, q[0], o[0])\n"
        "print(time.perf_counter() - t)\n"
    )
    with tempfile.TemporaryDirectory() as cache:
        env = {**os.environ, "NUMBA_CACHE_DIR": cache, "PYTHONPATH": str(ROOT)}
        out = subprocess.run(
            [sys.executable, "-c", code], capture_output=True, text=True, env=env, check=True
        )
    return float(out.stdout.split()[-1])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--states", type=int, default=20_000)
    parser.add_argument("--compile", action="store_true")
    parser.add_argument("--json", type=Path, metavar="PATH", help="write the figures here too")
    args = parser.parse_args()
    compile_s = None
    if args.compile:
        compile_s = cold_compile()
        print(f"cold compile of every kernel (empty cache, import included): {compile_s:.1f} s")
    rng = np.random.default_rng(0)
    r = robot_array()
    n = args.states
    q = rng.uniform(0.0, 0.9, (n, 3))
    dq = rng.uniform(-3.0, 3.0, (n, 3))
    tau = rng.uniform(-3.0, 3.0, (n, 3))
    m, b, g, x = np.empty((n, 3, 3)), np.empty((n, 3)), np.empty((n, 3)), np.empty((n, 3))
    ddq, status = np.empty((n, 3)), np.empty(n, dtype=np.int64)
    t = time.perf_counter()
    kn.dynamics_batch(r[None], q[:2], dq[:2], m[:2], b[:2], g[:2], x[:2], status[:2])
    kn.forward_dynamics_batch(r[None], q[:2], dq[:2], tau[:2], ddq[:2], x[:2], status[:2])
    kn.forward_dynamics_lanes(r[None], q[:2], dq[:2], tau[:2], ddq[:2], x[:2], status[:2])
    kn.dynamics(r, q[0], dq[0], m[0], b[0], g[0], x[0])
    kn.forward_dynamics(r, q[0], dq[0], tau[0], ddq[0], x[0])
    print(f"first calls (cache load or compile): {time.perf_counter() - t:.2f} s")
    kn.dynamics_batch(r[None], q, dq, m, b, g, x, status)
    assert (status == OK).all()

    fm, plant = FullModel(), FullPlant()
    q0, dq0, tau0 = q[0], dq[0], tau[0]
    m0, b0, g0, x0, d0 = np.empty((3, 3)), np.empty(3), np.empty(3), np.empty(3), np.empty(3)

    def pin_terms() -> None:
        fm._key = None  # no cache between calls: every state new
        fm.mass_matrix(q0)
        fm.coriolis_matrix(q0, dq0) @ dq0
        fm.gravity(q0)

    def pin_forward() -> None:
        plant.forward_dynamics(q0, dq0, tau0)

    def pin_mass() -> None:
        fm._key = None
        fm.mass_matrix(q0)

    def pin_gravity() -> None:
        fm._key = None
        fm.gravity(q0)

    def one_thread(call: Any) -> float:
        threads = numba.get_num_threads()
        numba.set_num_threads(1)
        try:
            return best(call, 1, 5) / n
        finally:
            numba.set_num_threads(threads)

    def forward_batch() -> None:
        kn.forward_dynamics_batch(r[None], q, dq, tau, ddq, x, status)

    def forward_lanes() -> None:
        kn.forward_dynamics_lanes(r[None], q, dq, tau, ddq, x, status)

    rows = [
        (
            "kernel: M, C dq, G, X (one call)",
            best(lambda: kn.dynamics(r, q0, dq0, m0, b0, g0, x0), 20000),
        ),
        (
            "kernel: forward dynamics",
            best(lambda: kn.forward_dynamics(r, q0, dq0, tau0, d0, x0), 20000),
        ),
        ("kernel: M only", best(lambda: kn.mass_matrix(r, q0, m0), 20000)),
        ("kernel: G only", best(lambda: kn.gravity(r, q0, g0), 20000)),
        (
            f"kernel: dynamics_batch, N={n} (prange)",
            best(lambda: kn.dynamics_batch(r[None], q, dq, m, b, g, x, status), 1, 5) / n,
        ),
        (
            f"kernel: dynamics_batch, N={n}, 1 thread",
            one_thread(lambda: kn.dynamics_batch(r[None], q, dq, m, b, g, x, status)),
        ),
        (f"kernel: forward_dynamics_batch, N={n}", best(forward_batch, 1, 5) / n),
        (f"kernel: forward_dynamics_batch, N={n}, 1 thread", one_thread(forward_batch)),
        (f"kernel: forward_dynamics_lanes, N={n}", best(forward_lanes, 1, 5) / n),
        (f"kernel: forward_dynamics_lanes, N={n}, 1 thread", one_thread(forward_lanes)),
        ("python twin: M, C dq, G, X", best(lambda: cf.dynamics(r, q0, dq0, m0, b0, g0, x0), 200)),
        ("FullModel: M_r, C_r dq, G_r", best(pin_terms, 300)),
        ("FullModel: M_r only", best(pin_mass, 300)),
        ("FullModel: G_r only", best(pin_gravity, 300)),
        ("FullPlant.forward_dynamics", best(pin_forward, 300)),
    ]
    print(f"{'operation':45s} {'us/state':>10s}")
    for name, seconds in rows:
        print(f"{name:45s} {seconds * 1e6:10.3f}")
    one = rows[0][1]
    named = dict(rows)
    pin_terms_cost = named["FullModel: M_r, C_r dq, G_r"]
    print(f"FullModel / kernel (M, C dq, G), one call: {pin_terms_cost / one:.0f}x")
    plant_cost = named["FullPlant.forward_dynamics"]
    print(f"FullPlant.forward_dynamics / kernel forward dynamics: {plant_cost / rows[1][1]:.0f}x")
    lanes_gain = (named[f"kernel: forward_dynamics_batch, N={n}, 1 thread"]
                  / named[f"kernel: forward_dynamics_lanes, N={n}, 1 thread"])  # fmt: skip
    print(f"forward dynamics, one thread: state by state / 16 lanes: {lanes_gain:.1f}x")
    lanes_ddq = np.empty((n, 3))
    kn.forward_dynamics_lanes(r[None], q, dq, tau, lanes_ddq, x, status)
    kn.forward_dynamics_batch(r[None], q, dq, tau, ddq, x, status)
    assert np.array_equal(lanes_ddq, ddq)  # the same bits
    worst = [0.0, 0.0, 0.0]
    for i in range(0, n, max(1, n // 200)):
        ref = (fm.mass_matrix(q[i]), fm.coriolis_matrix(q[i], dq[i]) @ dq[i], fm.gravity(q[i]))
        for k, (got, want) in enumerate(zip((m[i], b[i], g[i]), ref, strict=True)):
            worst[k] = max(worst[k], float(np.abs(got - want).max() / np.abs(want).max()))
    print(f"max relative difference to FullModel on 200 of these states: M {worst[0]:.2g}, "
          f"C dq {worst[1]:.2g}, G {worst[2]:.2g}")  # fmt: skip
    if args.json:
        sys.path.insert(0, str(ROOT / "scripts"))
        from results_file import write_results

        figures = {
            "states": n,
            "cold_compile_s": None if compile_s is None else round(compile_s, 1),
            "operations": [{"name": k, "per_state_us": round(v * 1e6, 4)} for k, v in rows],
            "largest_relative_difference_to_full_model": {
                "M": worst[0], "C_dq": worst[1], "G": worst[2]
            },
        }  # fmt: skip
        write_results(args.json, figures)


if __name__ == "__main__":
    main()
