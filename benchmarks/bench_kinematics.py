"""Cost of the closed-form kinematics per point: one point at a time and vectorised.

Run: python benchmarks/bench_kinematics.py [--points 100000] [--json PATH]
Prints microseconds per point (best of several repeats; the machine is noisy,
so compare the ratios printed in one run, not figures across runs); ``--json PATH`` also
writes them (docs/results/bench_kinematics.json is the file the kinematics page's table is
written from, by scripts/tables.py).
"""

from __future__ import annotations

import argparse
import sys
import timeit
from pathlib import Path

import numpy as np

from delta_pin import kinematics as kin


def best(fn, number: int, repeat: int = 5) -> float:
    return min(timeit.repeat(fn, number=number, repeat=repeat)) / number


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--points", type=int, default=100_000)
    parser.add_argument("--json", type=Path, metavar="PATH", help="write the figures here too")
    args = parser.parse_args()
    x = kin.sample_workspace(args.points, seed=0)
    q = kin.inverse_kinematics(x)
    one_x, one_q = x[0], q[0]
    rows = [
        ("IK, one point", best(lambda: kin.inverse_kinematics(one_x), 2000)),
        ("FK, one point", best(lambda: kin.forward_kinematics(one_q), 2000)),
        ("FK, one point (lean float path)", best(lambda: kin.forward_kinematics_one(one_q), 2000)),
        ("Jacobian, one point", best(lambda: kin.jacobian(one_q), 2000)),
        (
            f"IK, vectorised over {args.points}",
            best(lambda: kin.inverse_kinematics(x), 1, 3) / len(x),
        ),
        (
            f"FK, vectorised over {args.points}",
            best(lambda: kin.forward_kinematics(q), 1, 3) / len(x),
        ),
        (f"Jacobian, vectorised over {args.points}", best(lambda: kin.jacobian(q), 1, 3) / len(x)),
    ]
    # a trajectory's joint reference: IK, dq/dt, d2q/dt2 of Cartesian samples (2000: a
    # two-second case at 1 kHz), chain by chain against IK then joint_rates (3 x 3 inverses)
    m = min(2000, len(x))
    rng = np.random.default_rng(0)
    xs, xd, xdd = x[:m], rng.normal(0, 1.5, (m, 3)), rng.normal(0, 40.0, (m, 3))

    def ik_then_rates() -> object:
        return kin.joint_rates(kin.inverse_kinematics(xs), xd, xdd)

    rows += [
        (
            f"joint reference, {m} samples",
            best(lambda: kin.joint_reference(xs, xd, xdd), 1, 20) / m,
        ),
        (f"IK then joint_rates, {m} samples", best(ik_then_rates, 1, 20) / m),
    ]
    print(f"{'operation':45s} {'us/point':>10s}")
    for name, seconds in rows:
        print(f"{name:45s} {seconds * 1e6:10.3f}")
    ik, fk = rows[0][1] / rows[4][1], rows[1][1] / rows[5][1]
    print(f"vectorised speed-up, IK: {ik:.0f}x, FK: {fk:.0f}x; the joint reference "
          f"{rows[8][1] / rows[7][1]:.1f}x faster than IK then joint_rates")  # fmt: skip
    if args.json:
        sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "scripts"))
        from results_file import write_results

        us = [round(seconds * 1e6, 4) for _, seconds in rows]
        operations = {
            "inverse_kinematics": {"one_point_us": us[0], "vectorised_us_per_point": us[4]},
            "forward_kinematics": {
                "one_point_us": us[1],
                "one_point_lean_float_path_us": us[2],
                "vectorised_us_per_point": us[5],
            },
            "jacobian": {"one_point_us": us[3], "vectorised_us_per_point": us[6]},
            "joint_reference": {
                "points": m,
                "us_per_sample": us[7],
                "ik_then_joint_rates_us_per_sample": us[8],
            },
        }
        write_results(
            args.json,
            {"points": args.points, "one_point_calls": 2000, "operations": operations},
        )


if __name__ == "__main__":
    main()
