"""One shape for the results files the benchmarks and scripts/agreements.py write with
``--json PATH`` (``docs/results/*.json``, read by scripts/tables.py): the figures, with their
units in their keys, beside what made them (the command line, the machine's CPU count and
load average, the versions and the source commit)."""

from __future__ import annotations

import json
import os
import shlex
import sys
from pathlib import Path
from typing import Any

#: The keys every results file carries beside its figures.
MADE_BY_KEYS = ("command", "cpu_count", "load_average_1_5_15_min", "versions", "commit")


def made_by(extra: tuple[str, ...] = ()) -> dict[str, Any]:
    """The command line (as run from the repository root), the machine, the versions."""
    from delta_pin.provenance import provenance

    root = Path(__file__).resolve().parent.parent
    script = Path(sys.argv[0]).resolve()
    try:
        first = str(script.relative_to(root))
    except ValueError:
        first = sys.argv[0]
    return {
        "command": shlex.join(["python", first, *sys.argv[1:]]),
        "cpu_count": os.cpu_count(),
        "load_average_1_5_15_min": [round(x, 2) for x in os.getloadavg()],
        **provenance(extra),
    }


def write_results(path: Path, figures: dict[str, Any], extra: tuple[str, ...] = ()) -> None:
    """Write ``{"made_by": made_by(), **figures}`` to ``path`` (indented, one trailing line)."""
    data = {"made_by": made_by(extra), **figures}
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(data, indent=1) + "\n", encoding="utf-8")
    print(f"wrote {path}")
