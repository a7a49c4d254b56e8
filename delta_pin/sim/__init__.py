"""Closed-loop simulation: scenarios, the runner, run results and their files, metrics."""

from __future__ import annotations

from .metrics import Metrics, compute_metrics
from .record import RunRecord
from .runner import (
    SCENARIOS,
    RunResult,
    Scenario,
    get_scenario,
    make_plant,
    run_closed_loop,
    simulate,
)

__all__ = [
    "Scenario",
    "SCENARIOS",
    "get_scenario",
    "RunResult",
    "RunRecord",
    "make_plant",
    "run_closed_loop",
    "simulate",
    "Metrics",
    "compute_metrics",
]
