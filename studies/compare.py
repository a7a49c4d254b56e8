"""How far a regenerated study moved: the largest relative difference of every number in
``docs/studies/NAME.json`` between a git revision (the previous report) and the working tree
(the new one), per study and per quantity, with the entry where it is largest.

A quantity is a leaf's own key (``rmse_joint_deg/median``, ``gap_N_m``, ...), whatever group
(controller, plant, speed) holds it. The relative difference of two numbers is
``|a - b| / max(|a|, |b|)`` (0 when both are 0); two entries that are not numbers (flags,
names) count as 0 when equal and infinite otherwise, as does an entry only one side has.
With ``--results DIR``, the rows of ``DIR/NAME/rows.jsonl`` are also counted by the engine
that ran them (``batch`` or ``single``).

Run: python studies/compare.py [NAME ...] [--rev HEAD] [--results /tmp/studies-results]
"""

from __future__ import annotations

import argparse
import json
import math
import subprocess
from collections import Counter
from collections.abc import Iterator
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent
NAMES = ("speed", "robustness", "scenario2", "border")
#: Leaf keys that only make sense with their parent's when that is a metric's name.
STATISTICS = {"median", "p5", "p95", "max", "min", "mean"}


def leaves(value: Any, path: tuple[str, ...] = ()) -> Iterator[tuple[tuple[str, ...], Any]]:
    """Every leaf of a JSON value with its path of keys (list positions as digits)."""
    if isinstance(value, dict):
        for key, item in value.items():
            yield from leaves(item, (*path, str(key)))
    elif isinstance(value, list):
        for i, item in enumerate(value):
            yield from leaves(item, (*path, str(i)))
    else:
        yield path, value


def quantity(path: tuple[str, ...]) -> str:
    """The name of what a leaf measures: its last key that is not a list position, with
    its parent's when it is a statistic of a metric (``rmse_joint_deg/median``, not the
    ``max`` error of a controller named ``PD``)."""
    keys = [k for k in path if not k.isdigit()] or ["(top)"]
    if keys[-1] in STATISTICS and len(keys) > 1 and "_" in keys[-2]:
        return f"{keys[-2]}/{keys[-1]}"
    return keys[-1]


def relative(a: Any, b: Any) -> float:
    numbers = (int, float)
    if isinstance(a, bool) or isinstance(b, bool) or not isinstance(a, numbers):
        return 0.0 if a == b else math.inf
    if not isinstance(b, numbers):
        return math.inf
    if math.isnan(a) and math.isnan(b):
        return 0.0
    scale = max(abs(a), abs(b))
    return 0.0 if scale == 0 else abs(a - b) / scale


def differences(old: Any, new: Any) -> dict[str, tuple[float, str, Any, Any]]:
    """Per quantity: (largest relative difference, its entry, old value, new value)."""
    a, b = dict(leaves(old)), dict(leaves(new))
    worst: dict[str, tuple[float, str, Any, Any]] = {}
    for path in sorted(set(a) | set(b)):
        x, y = a.get(path, "(missing)"), b.get(path, "(missing)")
        rel = relative(x, y)
        q = quantity(path)
        if q not in worst or rel > worst[q][0]:
            worst[q] = (rel, "/".join(path), x, y)
    return worst


def previous(name: str, rev: str) -> Any:
    text = subprocess.run(
        ["git", "show", f"{rev}:docs/studies/{name}.json"],
        cwd=ROOT,
        capture_output=True,
        text=True,
        check=True,
    ).stdout
    return json.loads(text)


def engines(results: Path, name: str) -> dict[str, int]:
    rows = results / name / "rows.jsonl"
    if not rows.exists():
        return {}
    return dict(Counter(json.loads(line)["engine"] for line in rows.read_text().splitlines()))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("names", nargs="*", default=list(NAMES))
    parser.add_argument("--rev", default="HEAD", help="the previous reports' git revision")
    parser.add_argument("--docs", type=Path, default=ROOT / "docs" / "studies")
    parser.add_argument("--results", type=Path, help="the sweeps' folders (NAME/rows.jsonl)")
    args = parser.parse_args()
    for name in args.names:
        worst = differences(
            previous(name, args.rev), json.loads((args.docs / f"{name}.json").read_text())
        )
        top = max(worst.values(), key=lambda w: w[0])
        print(
            f"{name}: largest relative difference {top[0]:.3g} "
            f"at {top[1]} ({top[2]!r} -> {top[3]!r})"
        )
        if args.results is not None:
            print(f"  rows by engine: {engines(args.results, name)}")
        for q, (rel, where, x, y) in sorted(worst.items(), key=lambda kv: -kv[1][0]):
            print(f"  {rel:10.3g}  {q:40s} at {where} ({x!r} -> {y!r})")


if __name__ == "__main__":
    main()
