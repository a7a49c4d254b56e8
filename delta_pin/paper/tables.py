"""Tables IV-V and the end-of-rest errors: rows from the runs, then text or Markdown."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

from ..sim.metrics import improvement_percent
from ..sim.results import RunResult
from .data import PAPER_TABLES, label, paper_row_dict

__all__ = ["Key", "table_rows", "rest_rows", "format_table", "format_rest_table", "render", "cell"]

Key = tuple[str, int, str]  # (plant, scenario, controller)


def table_rows(
    results: Mapping[Key, RunResult], plant: str, scenario: int, controllers: Sequence[str]
) -> list[dict[str, Any]]:
    """The rows of Table IV / V for one plant: per controller, RMSE_C [cm],
    RMSE_J [deg], their improvements over PD [%] (``None`` without a PD run), the
    maxima, the torque RMS per motor [N m] and the paper's values (``None`` where the
    paper has none); each key ends in its unit."""
    base = results.get((plant, scenario, "pd"))
    rows: list[dict[str, Any]] = []
    for ctrl in controllers:
        res = results.get((plant, scenario, ctrl))
        if res is None:
            continue
        m = res.metrics
        imp_c = imp_j = None
        if base is not None:
            imp_c = improvement_percent(base.metrics.rmse_cartesian_cm, m.rmse_cartesian_cm)
            imp_j = improvement_percent(base.metrics.rmse_joint_deg, m.rmse_joint_deg)
        paper = PAPER_TABLES.get(scenario, {}).get(ctrl)
        rows.append(
            {
                "controller": ctrl,
                "label": label(ctrl),
                "rmse_c_cm": m.rmse_cartesian_cm,
                "improvement_c_percent": imp_c,
                "rmse_j_deg": m.rmse_joint_deg,
                "improvement_j_percent": imp_j,
                "paper": None if paper is None else paper_row_dict(paper),
                "max_cartesian_error_cm": m.max_cartesian_error_cm,
                "max_joint_error_deg": max(m.max_joint_error_deg),
                "torque_rms_N_m": None if m.torque_rms is None else list(m.torque_rms),
            }
        )
    return rows


def cell(value: float | None, fmt: str) -> str:
    """``value`` formatted, or "-" for None, NaN and inf."""
    if value is None or not math.isfinite(value):
        return "-"
    return format(value, fmt)


def format_table(rows: Sequence[Mapping[str, Any]], title: str, markdown: bool = False) -> str:
    """Table IV / V with the paper's numbers beside ours, as fixed-width text or Markdown."""
    head = [
        "Controller",
        "RMSE_C (cm)",
        "paper",
        "Cart. improvement",
        "paper",
        "RMSE_J (deg)",
        "paper",
        "Art. improvement",
        "paper",
    ]
    body: list[list[str]] = []
    for r in rows:
        p = r["paper"] or {}
        body.append(
            [
                r["label"],
                cell(r["rmse_c_cm"], ".4f"),
                cell(p.get("rmse_c_cm"), ".4f"),
                cell(r["improvement_c_percent"], ".2f")
                + (" %" if r["improvement_c_percent"] is not None else ""),
                cell(p.get("improvement_c_percent"), ".2f") + (" %" if p else ""),
                cell(r["rmse_j_deg"], ".4f"),
                cell(p.get("rmse_j_deg"), ".4f"),
                cell(r["improvement_j_percent"], ".2f")
                + (" %" if r["improvement_j_percent"] is not None else ""),
                cell(p.get("improvement_j_percent"), ".2f") + (" %" if p else ""),
            ]
        )
    return render(title, head, body, markdown)


def render(title: str, head: list[str], body: list[list[str]], markdown: bool) -> str:
    """A titled table as fixed-width text or Markdown (first column left-aligned)."""
    if markdown:

        def cells(row: list[str]) -> str:  # a "|" inside a cell must be escaped
            return "| " + " | ".join(c.replace("|", "\\|") for c in row) + " |"

        lines = [f"**{title}**", "", cells(head)]
        lines.append("|" + "|".join(":---" if i == 0 else "---:" for i in range(len(head))) + "|")
        lines += [cells(row) for row in body]
        return "\n".join(lines) + "\n"
    # a table may have no rows (a cycle without rests has no rest table's rows)
    widths = [max([len(h), *(len(row[i]) for row in body)]) for i, h in enumerate(head)]
    fmt = "  ".join(f"{{:<{w}}}" if i == 0 else f"{{:>{w}}}" for i, w in enumerate(widths))
    lines = [title, fmt.format(*head), fmt.format(*("-" * w for w in widths))]
    lines += [fmt.format(*row) for row in body]
    return "\n".join(lines) + "\n"


def rest_rows(
    results: Mapping[Key, RunResult], plant: str, scenario: int, controllers: Sequence[str]
) -> list[dict[str, Any]]:
    """Steady-state error at the end of every rest (mean of |e_q| [deg] and |e_x| [cm]
    over the last 50 ms), per controller, with the ratio PD + BSNN / PD."""
    runs = {
        c: results[(plant, scenario, c)] for c in controllers if (plant, scenario, c) in results
    }
    if not runs:
        return []
    first = next(iter(runs.values()))
    rows: list[dict[str, Any]] = []
    for i, rest in enumerate(first.trajectory.rests):
        row: dict[str, Any] = {
            "rest": rest.name or f"segment {rest.index}",
            "t_end_s": rest.t_end,
            "duration_s": rest.duration,
            "payload": bool(rest.payload and first.scenario.carries),
            "joint_error_deg": {},
            "cartesian_error_cm": {},
        }
        for ctrl, res in runs.items():
            se = res.metrics.steady_state[i]
            row["joint_error_deg"][ctrl] = se.joint_error_deg
            row["cartesian_error_cm"][ctrl] = se.cartesian_error_cm
        pd_e = row["joint_error_deg"].get("pd")
        bs_e = row["joint_error_deg"].get("pd-bsnn")
        row["ratio_joint"] = (
            bs_e / pd_e if pd_e is not None and bs_e is not None and pd_e > 0.0 else None
        )
        rows.append(row)
    return rows


def format_rest_table(
    rows: Sequence[Mapping[str, Any]],
    title: str,
    controllers: Sequence[str],
    markdown: bool = False,
) -> str:
    """The end-of-rest errors as text or Markdown."""
    ctrls = [c for c in controllers if rows and c in rows[0]["joint_error_deg"]]
    head = ["Rest", "ends at (s)", "length (s)", "payload"]
    head += [f"{label(c)} |e_q| (deg)" for c in ctrls]
    head += [f"{label(c)} |e_x| (cm)" for c in ctrls]
    head += ["BSNN / PD"]
    body = []
    for r in rows:
        line = [
            r["rest"],
            f"{r['t_end_s']:.2f}",
            f"{r['duration_s']:.1f}",
            "yes" if r["payload"] else "no",
        ]
        line += [cell(r["joint_error_deg"][c], ".2e") for c in ctrls]
        line += [cell(r["cartesian_error_cm"][c], ".2e") for c in ctrls]
        line += [cell(r["ratio_joint"], ".2e")]
        body.append(line)
    return render(title, head, body, markdown)
