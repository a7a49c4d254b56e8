"""Study 3, the reading of scenario 2: which payload schedule brings PD + BSNN's improvement
and PD's RMSE near the paper's Table V (PD RMSE_J 0.0674 deg; improvement 33.2 % RMSE_J,
37.7 % RMSE_C), every other setting at its default."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

from .common import Row, figure, fmt, improvement, save, table, write_text

#: Table IV (scenario 1) and Table V (scenario 2) of the paper: RMSE_J [deg], RMSE_C [cm].
PAPER = {
    1: {"pd": (0.0614, 0.0239), "pd-bsnn": (0.0138, 0.0067)},
    2: {"pd": (0.0674, 0.0343), "pd-bsnn": (0.0450, 0.0214)},
}
PAPER_IMPROVEMENT = (33.2, 37.7)  # RMSE_J, RMSE_C [%], Table V


def _key(row: Row) -> str:
    if row["scenario"] == 1:
        return "scenario 1"
    name = row["payload_schedule"]
    return f"random (seed {row['payload_seed']})" if name == "random" else name


def _load(row: Row) -> tuple[float, int]:
    """The fraction of the (scaled) cycle with the load on, and the number of switches."""
    from delta_pin import default_cycle
    from delta_pin.sim.schedules import schedule_intervals

    cycle = default_cycle()
    if row["scenario"] == 1:
        return 0.0, 0
    on = schedule_intervals(row["payload_schedule"], cycle, row["payload_seed"])
    total = sum(min(b, cycle.duration) - a for a, b in on)
    switches = sum((a > 0.0) + (b < cycle.duration) for a, b in on)
    return total / cycle.duration, switches


def report(rows: Sequence[Row], out: Path) -> dict[str, Any]:
    groups: dict[tuple[str, str], dict[str, Row]] = {}
    for r in rows:
        groups.setdefault((r["plant"], _key(r)), {})[r["controller"]] = r
    plants = [p for p in ("simplified", "full") if any(k[0] == p for k in groups)]
    lines = []
    summary: dict[str, Any] = {}
    for plant in plants:
        s1 = groups.get((plant, "scenario 1"), {}).get("pd")
        base = s1["rmse_joint_deg"] if s1 else None
        body = []
        keys = [k for p, k in groups if p == plant]
        for key in sorted(keys, key=lambda k: (k != "scenario 1", k)):
            g = groups[(plant, key)]
            pd, nn = g.get("pd"), g.get("pd-bsnn")
            if pd is None or nn is None:
                continue
            frac, switches = _load(pd)
            imp_j = improvement(pd["rmse_joint_deg"], nn["rmse_joint_deg"])
            imp_c = improvement(pd["rmse_cartesian_cm"], nn["rmse_cartesian_cm"])
            ratio = pd["rmse_joint_deg"] / base if base else None
            summary[f"{plant}/{key}"] = {
                "pd_rmse_joint_deg": pd["rmse_joint_deg"],
                "improvement_joint_percent": imp_j,
                "improvement_cartesian_percent": imp_c,
                "pd_ratio_to_scenario1": ratio,
                "load_fraction": frac,
            }
            body.append(
                [
                    key,
                    f"{100 * frac:.0f} %",
                    switches,
                    fmt(pd["rmse_joint_deg"]),
                    "-" if ratio is None else f"{ratio:.3f}",
                    fmt(pd["rmse_cartesian_cm"]),
                    fmt(nn["rmse_joint_deg"]),
                    fmt(nn["rmse_cartesian_cm"]),
                    f"{imp_j:.1f} %",
                    f"{imp_c:.1f} %",
                ]
            )
        p1, p2 = PAPER[1]["pd"][0], PAPER[2]["pd"]
        body.append(
            [
                "**paper** (Tables IV, V)",
                "?",
                "?",
                fmt(p2[0]),
                f"{p2[0] / p1:.3f}",
                fmt(p2[1]),
                fmt(PAPER[2]["pd-bsnn"][0]),
                fmt(PAPER[2]["pd-bsnn"][1]),
                f"{PAPER_IMPROVEMENT[0]} %",
                f"{PAPER_IMPROVEMENT[1]} %",
            ]
        )
        lines.append(f"## {plant} plant\n")
        lines.append(
            table(
                [
                    "schedule",
                    "load on",
                    "switches",
                    "PD RMSE_J [deg]",
                    "PD / scenario 1",
                    "PD RMSE_C [cm]",
                    "PD + BSNN RMSE_J [deg]",
                    "PD + BSNN RMSE_C [cm]",
                    "improvement RMSE_J",
                    "improvement RMSE_C",
                ],
                body,
            )
        )
    _figure(summary, plants, out)
    lines.append(_answer(summary, plants))
    text = (
        "# Study 3: the reading of scenario 2\n\n"
        "PD and PD + BSNN with every setting at its default (Table III gains, K = 3, "
        "k_e = 3, the default cycle), 1 kg on the platform on each payload schedule "
        "(`delta_pin.sim.schedules`); 'PD / scenario 1' is PD's RMSE_J over its scenario-1 "
        "value (the paper: 1.098).\n\n" + "\n".join(lines)
    )
    write_text(out / "scenario2.md", text)
    return summary


def _answer(summary: dict[str, Any], plants: list[str]) -> str:
    """The schedules closest to the paper, by improvement and by PD's scenario-2 increase."""
    out = ["## Closest to the paper\n"]
    target_ratio = PAPER[2]["pd"][0] / PAPER[1]["pd"][0]
    for plant in plants:
        s2 = {k.split("/", 1)[1]: v for k, v in summary.items() if k.startswith(plant + "/")}
        s2.pop("scenario 1", None)
        low = min(s2, key=lambda k: s2[k]["improvement_joint_percent"])
        near = min(s2, key=lambda k: abs(s2[k]["pd_ratio_to_scenario1"] - target_ratio))
        out.append(
            f"- {plant}: the smallest improvement is the {low} schedule's "
            f"({s2[low]['improvement_joint_percent']:.1f} % RMSE_J, "
            f"{s2[low]['improvement_cartesian_percent']:.1f} % RMSE_C; the paper 33.2 % and "
            f"37.7 %); PD's increase over scenario 1 is nearest the paper's "
            f"({target_ratio:.3f}) with {near} ({s2[near]['pd_ratio_to_scenario1']:.3f}), "
            f"whose improvement is {s2[near]['improvement_joint_percent']:.1f} %."
        )
    return "\n".join(out) + "\n"


def _figure(summary: dict[str, Any], plants: list[str], out: Path) -> None:
    fig, axes = figure(1, 2, (11.0, 4.2))
    plant = "full" if "full" in plants else plants[0]
    keys = [k.split("/", 1)[1] for k in summary if k.startswith(plant + "/")]
    keys = [k for k in keys if k != "scenario 1"]
    x = range(len(keys))
    imp_j = [summary[f"{plant}/{k}"]["improvement_joint_percent"] for k in keys]
    imp_c = [summary[f"{plant}/{k}"]["improvement_cartesian_percent"] for k in keys]
    ax = axes[0][0]
    ax.bar([i - 0.2 for i in x], imp_j, 0.4, label="RMSE_J")
    ax.bar([i + 0.2 for i in x], imp_c, 0.4, label="RMSE_C")
    ax.axhline(PAPER_IMPROVEMENT[0], color="C0", ls="--", lw=1, label="paper, RMSE_J (33.2 %)")
    ax.axhline(PAPER_IMPROVEMENT[1], color="C1", ls="--", lw=1, label="paper, RMSE_C (37.7 %)")
    ax.set_xticks(list(x), keys, rotation=35, ha="right")
    ax.set_ylabel("PD + BSNN improvement over PD [%]")
    ax.set_ylim(0, 110)
    ax.set_title(f"scenario 2 schedules, {plant} plant")
    ax.legend(fontsize=8, loc="upper center", ncol=2)
    ax = axes[0][1]
    ratio = [summary[f"{plant}/{k}"]["pd_ratio_to_scenario1"] for k in keys]
    ax.bar(list(x), ratio, 0.6, color="C2")
    ax.axhline(PAPER[2]["pd"][0] / PAPER[1]["pd"][0], color="k", ls="--", lw=1, label="paper")
    ax.set_xticks(list(x), keys, rotation=35, ha="right")
    ax.set_ylabel("PD RMSE_J, scenario 2 / scenario 1")
    ax.set_ylim(0.9, max(ratio) * 1.1)
    ax.legend(fontsize=8)
    save(fig, out / "scenario2_schedules.png")
