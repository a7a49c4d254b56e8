"""A study's sweep on the batch engine against the per-case path, on the same sample of cases.

``k`` cases drawn at random (seeded) from the spec's plan run twice on the same local process
pool of ``--workers`` fresh processes: in chunks on the batch engine (as ``delta-pin sweep``
does by default, with the chunk size the driver would give the whole study) and one case at
a time on the single-case path (as ``delta-pin sweep --no-batch`` does). Printed for each:
the wall time (the pool's start included), the wall time per case, the extrapolation to the
study's case count (the per-case wall time times the count); then the ratio, the largest
relative difference of the two paths' metrics on the sample, the engine counts and the load
average before and after each run (other jobs on a shared machine take cores away). With
``--full``, the whole spec then runs on the batch engine as ``delta-pin sweep`` runs it (into
a temporary folder), and its real wall time is set against the per-case path's extrapolation.
``--exact-encoder`` runs the sample without the encoders' quantisation (every other knob
kept): a quantised reading at a step's edge turns the two paths' 1e-9 rad difference into a
whole step, so this shows the agreement of the dynamics themselves.

Run: python benchmarks/bench_studies.py [SPEC.toml (default: the shipped robustness.toml)]
[--cases 32] [--workers 2]
[--full] [--exact-encoder] [--json PATH] (docs/results/bench_studies.json, written with
``--full``, is the file study 2's page's speed table is written from, by scripts/tables.py)
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import tempfile
import time
from collections import Counter
from pathlib import Path
from typing import Any

import numpy as np

from delta_pin.schema import METRIC_COLUMNS
from delta_pin.sweep import load_spec, plan_cases, run_sweep
from delta_pin.sweep.driver import DEFAULT_CHUNK, threads_per_worker
from delta_pin.sweep.engines import LocalEngine
from delta_pin.sweep.planning import Case
from delta_pin.sweep.worker import Chunk, run_case, run_chunk

ROOT = Path(__file__).resolve().parent.parent


def _failed(item: Any, reason: str) -> Any:
    raise RuntimeError(f"a worker lost {item.case_id}: {reason}")


def run(cases: list[Any], workers: int, chunk: int | None) -> tuple[float, list[dict[str, Any]]]:
    """Wall time [s] and rows of ``cases`` on a fresh pool: chunks of ``chunk`` cases on the
    batch engine, or (``None``) one case per task on the single-case path."""
    engine = LocalEngine(workers)
    t0 = time.perf_counter()
    if chunk is None:
        rows = list(engine.map_unordered(run_case, cases, (None,), _failed))
    else:  # the compiled loop's threads per worker as the sweep sets them
        tasks = [Chunk(tuple(cases[i : i + chunk])) for i in range(0, len(cases), chunk)]
        args = (None, threads_per_worker(engine))
        rows = [r for block in engine.map_unordered(run_chunk, tasks, args, _failed)
                for r in block]  # fmt: skip
    return time.perf_counter() - t0, rows


def largest_difference(a: list[dict[str, Any]], b: list[dict[str, Any]]) -> tuple[float, str]:
    """The largest relative difference of the metric columns of the same cases."""
    other = {r["case_id"]: r for r in b}
    worst, where = 0.0, "-"
    for row in a:
        twin = other[row["case_id"]]
        if row["status"] != twin["status"]:
            return math.inf, f"status of {row['case_id']}"
        for col in METRIC_COLUMNS:
            x, y = row.get(col), twin.get(col)
            if x is None or y is None or not (math.isfinite(x) and math.isfinite(y)):
                if x != y:
                    return math.inf, f"{col} of {row['case_id']}"
                continue
            rel = abs(x - y) / max(abs(y), 1e-300)
            if rel > worst:
                worst, where = rel, f"{col} of {row['case_id']}"
    return worst, where


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("spec", nargs="?", default=None, help="default: the shipped robustness")
    parser.add_argument("--cases", type=int, default=32, help="the sample's size k")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--full", action="store_true", help="then the whole spec on the batch")
    parser.add_argument("--exact-encoder", action="store_true", help="no quantisation")
    parser.add_argument("--json", type=Path, metavar="PATH", help="write the figures here too")
    args = parser.parse_args()

    if args.spec is None:
        from delta_pin.sweep import example_spec

        args.spec = str(example_spec("robustness"))
    plan = plan_cases(load_spec(args.spec))
    n = plan.n_cases
    pick = set(np.random.default_rng(args.seed).choice(n, size=min(args.cases, n), replace=False))
    cases = [c for c in plan.cases() if c.index in pick]
    if args.exact_encoder:
        exact = {"encoder.bits": None, "encoder.resolution_rad": None}
        cases = [Case(c.index, c.case_id, {**c.config, **exact}, c.cycle) for c in cases]
    # the chunk size the sweep's driver gives the whole study (every worker four chunks)
    chunk = max(1, min(DEFAULT_CHUNK, -(-n // (4 * args.workers))))
    kinds = Counter(f"{c.config['plant']}/{c.config['controller']}" for c in cases)
    print(f"{args.spec}: {len(cases)} of its {n} cases (seed {args.seed}), {args.workers} workers")
    if args.exact_encoder:
        print("  without the encoders' quantisation")
    print("  " + ", ".join(f"{k}: {v}" for k, v in sorted(kinds.items())))
    print(f"  batch chunks of {chunk} cases (as the sweep gives the {n} cases)")

    results = {}
    figures: dict[str, Any] = {
        "spec": Path(args.spec).stem,
        "cases": n,
        "sample_cases": len(cases),
        "sample_seed": args.seed,
        "workers": args.workers,
        "chunk_cases": chunk,
        "exact_encoder": args.exact_encoder,
    }
    for label, size in (("batch", chunk), ("per-case (--no-batch)", None)):
        load0 = os.getloadavg()[0]
        wall, rows = run(cases, args.workers, size)
        load1 = os.getloadavg()[0]
        results[label] = (wall, rows)
        key = "sample_batch" if size else "sample_per_case"
        figures[f"{key}_wall_s"] = round(wall, 3)
        figures[f"{key}_load_average_before_after"] = f"{load0:.2f} -> {load1:.2f}"
        per = wall / len(cases)
        engines = dict(Counter(r["engine"] for r in rows))
        print(
            f"{label:>22}: {wall:8.1f} s wall, {per:8.3f} s a case, {n} cases -> "
            f"{per * n / 60:7.1f} min; engines {engines}; load {load0:.1f} -> {load1:.1f}"
        )
    (t_batch, rows_batch), (t_single, rows_single) = results.values()
    print(f"{'ratio':>22}: per-case / batch = {t_single / t_batch:.1f}")
    worst, where = largest_difference(rows_batch, rows_single)
    print(f"{'agreement':>22}: largest relative metric difference {worst:.2e} ({where})")
    figures["sample_per_case_over_batch"] = round(t_single / t_batch, 2)
    figures["largest_relative_metric_difference"] = worst
    figures["largest_difference_where"] = where
    if args.full:
        load0 = os.getloadavg()[0]
        with tempfile.TemporaryDirectory() as tmp:
            t0 = time.perf_counter()
            report = run_sweep(args.spec, Path(tmp) / "out", workers=args.workers, progress=False)
            wall = time.perf_counter() - t0
        load1 = os.getloadavg()[0]
        print(
            f"{'whole spec, batch':>22}: {wall:8.1f} s wall for its {report.ran} cases "
            f"({report.counts['ok']} ok, {report.counts['diverged']} diverged); "
            f"load {load0:.1f} -> {load1:.1f}"
        )
        print(
            f"{'ratio':>22}: per-case extrapolated / whole spec on the batch = "
            f"{t_single / len(cases) * n / wall:.1f}"
        )
        figures.update(
            {
                "whole_spec_batch_wall_s": round(wall, 2),
                "whole_spec_robot_time_s": round(plan.robot_time_s, 3),
                "whole_spec_rows_by_status": dict(report.counts),
                "whole_spec_load_average_before_after": f"{load0:.2f} -> {load1:.2f}",
                "per_case_extrapolated_wall_s": round(t_single / len(cases) * n, 1),
                "per_case_extrapolated_over_whole_spec_batch": round(
                    t_single / len(cases) * n / wall, 2
                ),
            }
        )
    if args.json:
        sys.path.insert(0, str(ROOT / "scripts"))
        from results_file import write_results

        write_results(args.json, figures)


if __name__ == "__main__":
    main()
