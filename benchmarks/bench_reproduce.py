"""Wall time of the main job, ``delta-pin reproduce``, on 1 and on 2 workers (issue 12's
target: at most 10 s on 2 cores).

Each run is the README's command, ``python -m delta_pin reproduce --out DIR --workers N``, in a
fresh process and a fresh folder (imports, the worker pool's start, the runs, the figures,
the HTML animations and the files all count), best of ``--repeats`` (default 2) after one
unmeasured warm-up run that fills the file caches. Printed per run: the wall time from the
outside, the job's own split (runs and figures summed over the jobs, from the report's last
line), the machine's load average before and after; then the 2-vs-1 ratio. All runs must give
the same tables (checked).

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


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=2)
    args = ap.parse_args()
    print(f"{os.cpu_count()} CPUs; load average {os.getloadavg()[0]:.1f}")
    best: dict[int, float] = {}
    tables: set[str] = set()
    with tempfile.TemporaryDirectory(prefix="bench-reproduce-") as tmp:
        one_run(2, Path(tmp) / "warm-up")
        for workers in (1, 2):
            for k in range(args.repeats):
                load = os.getloadavg()[0]
                wall, split, table = one_run(workers, Path(tmp) / f"w{workers}-{k}")
                tables.add(table)
                best[workers] = min(best.get(workers, wall), wall)
                print(
                    f"{workers} worker{'s' if workers > 1 else ' '}: {wall:5.1f} s wall "
                    f"({split}, summed over the jobs); load {load:.1f} -> "
                    f"{os.getloadavg()[0]:.1f}"
                )
    print(f"best: 1 worker {best[1]:.1f} s, 2 workers {best[2]:.1f} s (target <= 10 s); "
          f"2 vs 1: {best[1] / best[2]:.2f} x")  # fmt: skip
    print(f"identical tables in all runs: {len(tables) == 1}")
    if len(tables) != 1:
        sys.exit(1)


if __name__ == "__main__":
    main()
