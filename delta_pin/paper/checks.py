"""The acceptance checks of the reproduction (issue 4's criteria)."""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

from ..sim.results import RunResult
from .data import PAPER_TABLES
from .tables import Key

__all__ = ["Check", "acceptance_checks", "PD_FACTOR", "MIN_IMPROVEMENT", "LONG_REST"]

#: Acceptance thresholds (issue 4): PD's RMSE_J within this factor of the paper's ...
PD_FACTOR = 3.0
#: ... and PD + BSNN's improvements [%] at least these, per scenario.
MIN_IMPROVEMENT: dict[int, float] = {1: 60.0, 2: 30.0}
#: Rests at least this long [s] must see PD + BSNN halve PD's steady-state error.
LONG_REST = 3.0


@dataclass(frozen=True)
class Check:
    """One acceptance criterion: what, on which plant and scenario, our value, the
    bound and whether it holds; ``unit``: the value's ("%", or "1" for a ratio)."""

    name: str
    plant: str
    scenario: int
    value: float
    bound: str
    passed: bool
    unit: str = "1"

    def to_dict(self) -> dict[str, object]:
        """The check as ``results.json`` holds it (the value's unit beside it)."""
        return {
            "name": self.name,
            "plant": self.plant,
            "scenario": self.scenario,
            "value": self.value,
            "unit": self.unit,
            "bound": self.bound,
            "passed": self.passed,
        }

    def line(self) -> str:
        mark = "PASS" if self.passed else "FAIL"
        return (
            f"[{mark}] {self.plant} s{self.scenario}: {self.name}: {self.value:.4g} ({self.bound})"
        )


def acceptance_checks(results: Mapping[Key, RunResult], plant: str) -> list[Check]:
    """The issue's criteria on one plant (binding on the simplified one; reported on
    the full one): PD's RMSE_J within a factor 3 of the paper's; PD + BSNN's RMSE_J
    and RMSE_C improvements >= 60 % (scenario 1) / >= 30 % (scenario 2); at the end
    of every rest of at least 3 s, PD + BSNN's joint error <= half of PD's."""
    out: list[Check] = []
    for sc in (1, 2):
        pd = results.get((plant, sc, "pd"))
        bs = results.get((plant, sc, "pd-bsnn"))
        if pd is not None:
            paper = PAPER_TABLES[sc]["pd"].rmse_j_deg
            v = pd.metrics.rmse_joint_deg
            out.append(
                Check(
                    "PD RMSE_J / paper",
                    plant,
                    sc,
                    v / paper,
                    f"in [1/{PD_FACTOR:g}, {PD_FACTOR:g}]; ours {v:.4f} deg, paper {paper} deg",
                    1.0 / PD_FACTOR <= v / paper <= PD_FACTOR,
                )
            )
        if pd is None or bs is None:
            continue
        imp = bs.metrics.improvement_over(pd.metrics)
        need = MIN_IMPROVEMENT[sc]
        for key, what in (("joint", "RMSE_J"), ("cartesian", "RMSE_C")):
            out.append(
                Check(
                    f"PD BSNN {what} improvement [%]",
                    plant,
                    sc,
                    imp[key],
                    f">= {need:g} %",
                    imp[key] >= need,
                    "%",
                )
            )
        for a, b in zip(pd.metrics.steady_state, bs.metrics.steady_state, strict=True):
            if a.duration < LONG_REST - 1e-9:
                continue
            ratio = b.joint_error_deg / a.joint_error_deg if a.joint_error_deg > 0 else math.inf
            out.append(
                Check(
                    f"end of rest '{a.name or a.index}': BSNN |e_q| / PD |e_q|",
                    plant,
                    sc,
                    ratio,
                    f"<= 0.5; PD {a.joint_error_deg:.3e} deg, BSNN {b.joint_error_deg:.3e} deg",
                    ratio <= 0.5,
                )
            )
    return out
