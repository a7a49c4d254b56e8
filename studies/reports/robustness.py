"""Study 2, robustness (Monte Carlo): the distributions of RMSE_J and of the worst
end-of-rest error per controller over seeded perturbations, and the divergence rate."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from .common import ORDER, Row, figure, fmt, label, save, table, worst_rest_error, write_text


def _stats(values: list[float]) -> dict[str, float | None]:
    if not values:
        return {"median": None, "p5": None, "p95": None, "max": None}
    v = np.asarray(values)
    return {
        "median": float(np.median(v)),
        "p5": float(np.percentile(v, 5)),
        "p95": float(np.percentile(v, 95)),
        "max": float(v.max()),
    }


def report(rows: Sequence[Row], out: Path) -> dict[str, Any]:
    labels = [c for c in ORDER if any(label(r) == c for r in rows)]
    groups = {c: [r for r in rows if label(r) == c] for c in labels}
    summary: dict[str, Any] = {}
    body = []
    for c in labels:
        g = groups[c]
        fine = [r for r in g if r["status"] == "ok"]
        rmse = [r["rmse_joint_deg"] for r in fine]
        rest = [w for r in fine if (w := worst_rest_error(r)) is not None]
        n_div = sum(1 for r in g if r["status"] == "diverged")
        n_err = sum(1 for r in g if r["status"] == "error")
        s_rmse, s_rest = _stats(rmse), _stats(rest)
        summary[c] = {
            "cases": len(g),
            "diverged": n_div,
            "errors": n_err,
            "divergence_rate": n_div / len(g),
            "rmse_joint_deg": s_rmse,
            "worst_rest_error_deg": s_rest,
        }
        body.append(
            [c, len(g), f"{n_div} ({100 * n_div / len(g):.1f} %)", n_err,
             fmt(s_rmse["median"]), f"{fmt(s_rmse['p5'])} - {fmt(s_rmse['p95'])}",
             fmt(s_rmse["max"]), fmt(s_rest["median"]), fmt(s_rest["p95"]), fmt(s_rest["max"])]
        )  # fmt: skip
    _figure(groups, labels, summary, out)
    _scatter(groups, labels, out)
    text = (
        "# Study 2: robustness, Monte Carlo\n\n"
        "The full plant in scenario 2 on the `random` payload schedule, each case a seeded "
        "draw (the same draws for every controller): payload mass, schedule, the model-based "
        "controllers' model errors, encoder resolution and noise, motor friction "
        "(`delta-pin sweep --example robustness`). Statistics over the cases that did not "
        "diverge; the worst end-of-rest error is the largest of the three rests' (mean |e_q| "
        "over the last 50 ms of each rest).\n\n"
        + table(
            [
                "controller",
                "cases",
                "diverged",
                "errors",
                "RMSE_J median [deg]",
                "RMSE_J 5-95 % [deg]",
                "RMSE_J max [deg]",
                "worst rest error median [deg]",
                "worst rest error 95 % [deg]",
                "worst rest error max [deg]",
            ],  # fmt: skip
            body,
        )
    )
    write_text(out / "robustness.md", text)
    return summary


def _figure(
    groups: dict[str, list[Row]], labels: list[str], summary: dict[str, Any], out: Path
) -> None:
    fig, axes = figure(1, 2, (12.0, 4.5))
    data = {
        "RMSE_J [deg]": [
            [r["rmse_joint_deg"] for r in groups[c] if r["status"] == "ok"] for c in labels
        ],
        "worst end-of-rest error [deg]": [
            [w for r in groups[c] if r["status"] == "ok" and (w := worst_rest_error(r))]
            for c in labels
        ],
    }
    names = [
        f"{c}\n{summary[c]['cases']} cases\n{100 * summary[c]['divergence_rate']:.0f} % div."
        for c in labels
    ]
    for ax, (title, values) in zip(axes[0], data.items(), strict=True):
        keep = [i for i, v in enumerate(values) if v]
        ax.boxplot([values[i] for i in keep], whis=(5, 95), showfliers=True)
        ax.set_xticks(range(1, len(keep) + 1), [names[i] for i in keep], fontsize=8)
        ax.set_yscale("log")
        ax.set_title(title + ", whiskers 5-95 %")
        ax.grid(True, axis="y", alpha=0.3, which="both")
    save(fig, out / "robustness_boxplots.png")


def _scatter(groups: dict[str, list[Row]], labels: list[str], out: Path) -> None:
    fig, axes = figure(1, 1, (7.0, 4.2))
    ax = axes[0][0]
    for k, c in enumerate(labels):
        fine = [r for r in groups[c] if r["status"] == "ok"]
        ax.plot([r["payload_mass_kg"] for r in fine], [r["rmse_joint_deg"] for r in fine], ".",
                color=f"C{k}", label=c, alpha=0.7)  # fmt: skip
    ax.set_yscale("log")
    ax.set_xlabel("payload mass [kg]")
    ax.set_ylabel("RMSE_J [deg]")
    ax.set_title("RMSE_J against the payload mass")
    ax.legend(fontsize=8)
    ax.grid(True, alpha=0.3, which="both")
    save(fig, out / "robustness_payload.png")
