"""The studies' reports: ``REPORTS[name](rows, out) -> summary`` writes ``out/name.md`` and
the figures ``out/name_*.png`` from the rows of the study's sweep."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from . import border, robustness, scenario2, speed

REPORTS: dict[str, Callable[[Sequence[dict[str, Any]], Path], dict[str, Any]]] = {
    "speed": speed.report,
    "robustness": robustness.report,
    "scenario2": scenario2.report,
    "border": border.report,
}
