"""The reproduce job's report: Tables IV-V beside the paper's numbers, the end-of-rest errors
and the acceptance checks, as text (printed) and Markdown (``tables.md``)."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

from ..sim.results import RunResult
from ..sim.scenarios import get_scenario
from ..trajectory.cycle import CartesianTrajectory
from .checks import Check, acceptance_checks
from .data import TABLE_NAMES
from .tables import Key, format_rest_table, format_table, rest_rows, table_rows

__all__ = ["Report", "report"]

#: (text parts, Markdown, table rows, rest rows, checks), each per plant where it applies.
Report = tuple[
    list[str],
    str,
    dict[str, dict[str, Any]],
    dict[str, dict[str, Any]],
    dict[str, list[Check]],
]


def report(
    results: Mapping[Key, RunResult],
    traj: CartesianTrajectory,
    control_dt: float,
    mass_model: str,
    plants: Sequence[str],
    scenarios: Sequence[int],
    controllers: Sequence[str],
) -> Report:
    """The tables, rest errors and checks of ``results`` as text and Markdown."""
    text_parts: list[str] = []
    md_parts: list[str] = [
        "# Reproduction of Escorcia-Hernandez et al. (CoDIT 2019), Tables IV-V\n",
        f"Cycle: {traj.name or 'custom'} ({traj.duration:g} s), control at "
        f"{1.0 / control_dt:g} Hz; full plant mass model: {mass_model}. "
        "RMSE_C: Eq. 19 [cm]; RMSE_J: Eq. 20 over the three joints [deg]; improvement "
        "over PD [%]. Steady-state errors: mean norm over the last 50 ms of each rest.\n",
    ]
    tables: dict[str, dict[str, Any]] = {}
    rests: dict[str, dict[str, Any]] = {}
    checks: dict[str, list[Check]] = {}
    for p in plants:
        tables[p], rests[p] = {}, {}
        for s in scenarios:
            sc = get_scenario(s)
            title = f"{TABLE_NAMES.get(s, f'Scenario {s}')}: scenario {s} ({sc.name}), {p} plant"
            rows = table_rows(results, p, s, controllers)
            tables[p][str(s)] = rows
            text_parts.append(format_table(rows, title))
            md_parts.append(format_table(rows, title, markdown=True))
            rrows = rest_rows(results, p, s, controllers)
            rests[p][str(s)] = rrows
            rtitle = f"Steady-state error at the end of each rest: scenario {s}, {p} plant"
            text_parts.append(format_rest_table(rrows, rtitle, controllers))
            md_parts.append(format_rest_table(rrows, rtitle, controllers, markdown=True))
        checks[p] = acceptance_checks(results, p)
    for p, cks in checks.items():
        if not cks:
            continue
        kind = "binding" if p == "simplified" else "reported"
        text_parts.append(
            f"Acceptance checks, {p} plant ({kind}):\n" + "\n".join(c.line() for c in cks) + "\n"
        )
        md_parts.append(
            f"**Acceptance checks, {p} plant ({kind})**\n\n"
            + "\n".join(f"- {c.line()}" for c in cks)
            + "\n"
        )
    return text_parts, "\n".join(md_parts), tables, rests, checks
