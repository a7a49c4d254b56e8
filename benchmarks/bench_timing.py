"""Cost of the time-optimal planner (delta_pin.timing): wall time against the path's grid
samples, on both models, and the cost split between the torque constraint (our inverse
dynamics, three calls a grid point) and toppra's own passes.

Run: PYTHONPATH=. python benchmarks/bench_timing.py [--grids 10 20 40 80 160] [--repeat 2]
    [--json PATH]
Prints, per model and grid (intervals a move), the grid samples of the test path (six
moves), the best wall time [s] of a plan, the time per sample [ms] and the local scaling
exponent d log(time) / d log(samples) (1: linear); the cost of one inverse dynamics call
of each model; then toppra's two discretisations of the torque constraint (Interpolation,
the planner's, and Collocation): cycle time and the full model's torques past the limits
on the 10x finer grid. The machine is noisy: compare within one run. ``--json PATH`` also
writes the figures (docs/results/bench_timing.json is the file the timing page's tables are
written from by scripts/tables.py).
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

import numpy as np

from delta_pin.timing import plan_timing, verify
from delta_pin.timing.models import inverse_dynamics
from delta_pin.timing.path import lines
from delta_pin.timing.planner import LinePath


def best(fn, repeat: int) -> float:
    out = math.inf
    for _ in range(repeat):
        t = time.perf_counter()
        fn()
        out = min(out, time.perf_counter() - t)
    return out


def plan_cost(model: str, grid: int, repeat: int) -> float:
    """The best wall time [s] of one plan of the test path."""
    return best(lambda: plan_timing("test", model=model, torque_limit_N_m=10.0, grid=grid), repeat)


def call_cost(model: str, q: np.ndarray, dq: np.ndarray, ddq: np.ndarray, repeat: int) -> float:
    """The best time [s] of one inverse dynamics call, in the pattern toppra calls it."""
    inv = inverse_dynamics(model, payload_kg=1.0)
    zero = np.zeros(3)

    def calls() -> None:
        for a, b, c in zip(q, dq, ddq, strict=True):
            inv(a, zero, zero)
            inv(a, zero, b)
            inv(a, b, c)

    return best(calls, repeat) / (3 * len(q))


def schemes(grids: list[int]) -> list[dict]:
    """toppra's two discretisations of the torque constraint: the plan's cycle time and its
    torques recomputed by the full model on the 10x finer grid (12 N m, 1 kg)."""
    import toppra.constraint as tc

    out = []

    ours = tc.JointTorqueConstraint
    print(f"{'scheme':14s} {'grid':>5s} {'cycle [s]':>10s} {'peak over [%]':>14s} {'over [%]':>9s}")
    try:
        for scheme in ("interpolation", "collocation"):
            if scheme == "collocation":  # the planner's constraint, discretised the other way
                tc.JointTorqueConstraint = lambda f, lim, fs, _: ours(  # type: ignore[misc]
                    f, lim, fs, tc.DiscretizationType.Collocation
                )
            for grid in grids:
                tm = plan_timing("test", torque_limit_N_m=12.0, payload_kg=1.0, grid=grid)
                c = verify(tm)
                print(
                    f"{scheme:14s} {grid:5d} {tm.duration_s:10.5f} {c.peak_over_percent:14.4f} "
                    f"{100 * c.over_fraction():9.2f}"
                )
                out.append(
                    {
                        "scheme": scheme,
                        "grid_intervals_per_move": grid,
                        "cycle_s": tm.duration_s,
                        "peak_over_limit_percent": c.peak_over_percent,
                        "samples_over_limit_fraction": c.over_fraction(),
                    }
                )
    finally:
        tc.JointTorqueConstraint = ours
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--grids", type=int, nargs="+", default=[10, 20, 40, 80, 160])
    parser.add_argument("--repeat", type=int, default=2)
    parser.add_argument("--json", type=Path, metavar="PATH", help="write the figures here too")
    args = parser.parse_args()
    plans: dict[str, list[dict]] = {"full": [], "paper": []}
    calls: dict[str, dict] = {}
    first = plan_timing("test", grid=4)  # loads the model once, not timed
    head = ("model", "grid", "samples", "plan [s]", "ms/sample", "exponent")
    print("{:6s} {:>5s} {:>8s} {:>9s} {:>10s} {:>9s}".format(*head))
    for model in ("full", "paper"):
        prev = None
        for grid in args.grids:
            samples = 6 * (grid + 1)  # six moves
            wall = plan_cost(model, grid, args.repeat)
            slope = math.log(wall / prev[1]) / math.log(samples / prev[0]) if prev else math.nan
            per = 1e3 * wall / samples
            print(f"{model:6s} {grid:5d} {samples:8d} {wall:9.3f} {per:10.3f} {slope:9.2f}")
            prev = (samples, wall)
            plans[model].append(
                {"grid_intervals_per_move": grid, "samples_per_plan": samples, "plan_s": wall}
            )
    line = lines(first.path)[1]
    path = LinePath(line, first.params)
    s = np.linspace(0.0, line.length, args.grids[-1] + 1)
    for model in ("full", "paper"):
        per = call_cost(model, path(s, 0), path(s, 1), path(s, 2), args.repeat)
        print(
            f"{model} inverse dynamics: {1e6 * per:.1f} us a call, "
            f"{3e3 * per:.3f} ms a grid point (3 calls)"
        )
        calls[model] = {"call_us": 1e6 * per, "calls_per_grid_point": 3}
    scheme_rows = schemes([20, 50])
    if args.json:
        sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "scripts"))
        from results_file import write_results

        write_results(
            args.json,
            {
                "path": "test",
                "plan_torque_limit_N_m": 10.0,
                "plan_payload_kg": 0.0,
                "repeat_calls": args.repeat,
                "plans_best_wall": plans,
                "inverse_dynamics": calls,
                "inverse_dynamics_payload_kg": 1.0,
                "schemes_torque_limit_N_m": 12.0,
                "schemes_payload_kg": 1.0,
                "schemes": scheme_rows,
            },
            extra=("toppra",),
        )


if __name__ == "__main__":
    main()
