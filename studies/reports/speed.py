"""Study 1, where the simplified model breaks: the model gap between the paper's Eq. 12 and
the full closed-loop model along the cycle sped up s times, and the tracking of five
controllers on the full plant (computed torque on either model) against s."""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from .common import (
    ORDER,
    Row,
    figure,
    fmt,
    label,
    max_joint_error,
    save,
    table,
    tau_max,
    write_text,
)


def _loaded(model: Any, payload: Any) -> Any:
    """The DeltaModel with ``payload`` (a ``Payload``) fixed to its platform."""
    m = model.model.copy()
    j = model.platform_joint
    m.inertias[j] = m.inertias[j] + payload.pin_inertia()
    return dataclasses.replace(model, model=m)


def model_gap(
    speed: float, scenario: int, mass_model: str = "distributed", per_move: int = 100
) -> dict[str, float]:
    """Along the default cycle sped up ``speed`` times: the largest |tau_paper - tau_full|
    [N m] over the motors and ``per_move`` instants of each move (the same points of the
    path at every speed, mid-intervals), plus one instant of each rest; the peak |tau_full|
    [N m], the peak platform speed [m/s] and acceleration [m/s^2] (at those instants)."""
    from delta_pin import default_cycle
    from delta_pin.dynamics import FullModel, PaperModel
    from delta_pin.robot import DeltaModel
    from delta_pin.sim import get_scenario
    from delta_pin.sweep import scaled_cycle
    from delta_pin.trajectory import cycle_from_dict

    traj = cycle_from_dict(scaled_cycle(default_cycle().to_dict(), speed, False), check=False)
    u = (np.arange(per_move) + 0.5) / per_move
    t = np.concatenate(
        [seg.t_start + u * seg.duration for seg in traj.moves]
        + [np.array([0.5 * (seg.t_start + seg.t_end)]) for seg in traj.rests]
    )
    x, dx, ddx = traj.sample(t)
    q, dq, ddq = traj.joint_reference(t)
    sc = get_scenario(scenario)
    on = sc.schedule(t, np.asarray(traj.payload_active(t)), traj.payload_intervals)
    delta = DeltaModel.load(None, mass_model)
    full = {False: FullModel(delta)}
    if sc.payload is not None:
        full[True] = FullModel(_loaded(delta, sc.payload))
    paper = PaperModel()
    gap, peak = 0.0, 0.0
    for k in range(len(t)):
        loaded = bool(on[k])
        tau_f = full[loaded].inverse_dynamics(q[k], dq[k], ddq[k])
        tau_p = paper.inverse_dynamics(q[k], dq[k], ddq[k], sc.payload_mass if loaded else 0.0)
        gap = max(gap, float(np.abs(tau_p - tau_f).max()))
        peak = max(peak, float(np.abs(tau_f).max()))
    return {
        "gap_N_m": gap,
        "peak_torque_N_m": peak,
        "gap_relative_percent": 100.0 * gap / peak,
        "peak_speed_m_s": float(np.linalg.norm(dx, axis=1).max()),
        "peak_acceleration_m_s2": float(np.linalg.norm(ddx, axis=1).max()),
    }


def report(rows: Sequence[Row], out: Path) -> dict[str, Any]:
    speeds = sorted({r["speed_scale"] for r in rows})
    scenarios = sorted({r["scenario"] for r in rows})
    labels = [c for c in ORDER if any(label(r) == c for r in rows)]
    by = {(r["scenario"], r["speed_scale"], label(r)): r for r in rows}
    mass_model = rows[0]["mass_model"]
    gaps = {(sc, s): model_gap(s, sc, mass_model) for sc in scenarios for s in speeds}
    summary: dict[str, Any] = {"model_gap": {}, "tracking": {}}
    parts = ["# Study 1: where the simplified model breaks\n"]
    parts.append(
        "The default cycle sped up s times (every duration / s) on the full plant "
        f"({mass_model} rods). The model gap is the largest |tau_paper - tau_full| of the "
        "inverse dynamics along the cycle (the paper's Eq. 12 against the closed-loop "
        "multibody model, scenario 2's cube included; 100 instants of each move, one of "
        "each rest), relative to the peak |tau_full|. CT-paper and CT-full: computed torque "
        "on the paper's and on the full model; neither knows scenario 2's payload (their "
        "`payload` option is 0), as the paper's PD + BSNN does not.\n"
    )
    for sc in scenarios:
        body = []
        for s in speeds:
            g = gaps[(sc, s)]
            summary["model_gap"][f"s{sc}/{s:g}"] = g
            body.append(
                [
                    f"{s:g}",
                    f"{g['peak_acceleration_m_s2']:.1f}",
                    f"{g['peak_speed_m_s']:.2f}",
                    f"{g['peak_torque_N_m']:.2f}",
                    f"{g['gap_N_m']:.3f}",
                    f"{g['gap_relative_percent']:.1f} %",
                ]  # fmt: skip
            )
        parts.append(f"## Scenario {sc}: the model gap\n")
        parts.append(
            table(
                [
                    "s",
                    "peak acc. [m/s^2]",
                    "peak speed [m/s]",
                    "peak torque [N m]",
                    "model gap [N m]",
                    "gap / peak",
                ],  # fmt: skip
                body,
            )
        )
        for what, get, unit in (
            ("RMSE_J [deg]", lambda r: r["rmse_joint_deg"], "rmse"),
            ("maximum joint error [deg]", max_joint_error, "max"),
            ("peak motor torque [N m]", tau_max, "tau"),
        ):
            body = []
            for s in speeds:
                cells = [f"{s:g}"]
                for c in labels:
                    r = by.get((sc, s, c))
                    value = None if r is None else get(r)
                    tag = "" if r is None or r["status"] == "ok" else f" ({r['status']})"
                    cells.append(fmt(value) + tag)
                    summary["tracking"].setdefault(f"s{sc}/{s:g}/{c}", {})[unit] = value
                if unit == "rmse" and "CT-paper" in labels and "CT-full" in labels:
                    a, b = by.get((sc, s, "CT-paper")), by.get((sc, s, "CT-full"))
                    ratio = (
                        a["rmse_joint_deg"] / b["rmse_joint_deg"]
                        if a and b and a["rmse_joint_deg"] and b["rmse_joint_deg"]
                        else None
                    )
                    cells.append(fmt(ratio, 3))
                body.append(cells)
            extra = ["CT-paper / CT-full"] if unit == "rmse" and "CT-full" in labels else []
            parts.append(f"### Scenario {sc}: {what}\n")
            parts.append(table(["s", *labels, *extra], body))
    _figures(speeds, scenarios, labels, by, gaps, out)
    write_text(out / "speed.md", "\n".join(parts))
    return summary


def _figures(
    speeds: list[float],
    scenarios: list[int],
    labels: list[str],
    by: dict[tuple[int, float, str], Row],
    gaps: dict[tuple[int, float], dict[str, float]],
    out: Path,
) -> None:
    fig, axes = figure(1, 2, (11.0, 4.0))
    for sc in scenarios:
        g = [gaps[(sc, s)] for s in speeds]
        axes[0][0].plot(speeds, [x["gap_N_m"] for x in g], "o-", label=f"gap, scenario {sc}")
        axes[0][0].plot(speeds, [x["peak_torque_N_m"] for x in g], "s--", ms=4,
                        label=f"peak torque, scenario {sc}")  # fmt: skip
        relative = [x["gap_relative_percent"] for x in g]
        axes[0][1].plot(speeds, relative, "o-", label=f"scenario {sc}")
    axes[0][0].set_yscale("log")
    axes[0][0].set_ylabel("[N m]")
    axes[0][0].set_title("model gap max |tau_paper - tau_full| and peak torque")
    axes[0][1].set_ylabel("model gap / peak torque [%]")
    axes[0][1].set_title("relative model gap")
    for ax in axes[0]:
        ax.set_xlabel("speed scale s (peak acceleration 3.5 s^2 m/s^2)")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8)
    save(fig, out / "speed_model_gap.png")

    fig, axes = figure(2, len(scenarios), (5.5 * len(scenarios), 7.5))
    for j, sc in enumerate(scenarios):
        for c in labels:
            rs = [by.get((sc, s, c)) for s in speeds]
            pts = [(s, r) for s, r in zip(speeds, rs, strict=True) if r and r["status"] == "ok"]
            axes[0][j].plot([s for s, _ in pts], [r["rmse_joint_deg"] for _, r in pts], "o-",
                            label=c)  # fmt: skip
            axes[1][j].plot([s for s, _ in pts], [max_joint_error(r) for _, r in pts], "o-",
                            label=c)  # fmt: skip
        axes[0][j].set_title(f"scenario {sc}: RMSE_J")
        axes[1][j].set_title(f"scenario {sc}: maximum joint error")
        for i in (0, 1):
            axes[i][j].set_yscale("log")
            axes[i][j].set_ylabel("[deg]")
            axes[i][j].set_xlabel("speed scale s")
            axes[i][j].grid(True, alpha=0.3, which="both")
        axes[0][j].legend(fontsize=8)
    save(fig, out / "speed_tracking.png")
