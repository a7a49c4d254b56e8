"""Study 5's page (``timing.md``) and figures (``timing_*.png``), drawn from the results
:func:`~.study.run_study` returns (every number on the page is read from them)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from ..files import atomic_write, write_text_atomic

__all__ = ["write_page", "markdown"]

_COLOURS = {"full": "tab:blue", "paper": "tab:orange"}


def _save(fig: Any, path: Path) -> Path:
    import matplotlib.pyplot as plt

    with atomic_write(path, "wb") as fh:
        fig.savefig(fh, format="png", dpi=110, bbox_inches="tight")
    plt.close(fig)
    return path


def _figures(results: dict[str, Any], out: Path) -> list[Path]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    prof = results["profiles"]
    limit, payload = prof["torque_limit_N_m"], prof["payload_kg"]
    case = f"{limit:g} N m limits, {payload:g} kg payload"
    paths = []

    fig, ax = plt.subplots(figsize=(8.0, 3.8), layout="constrained")
    top = 0.0
    for model in ("full", "paper"):
        for k, move in enumerate(prof[model]["moves"]):
            s = np.array(move["s_m"])
            sd = np.array(move["sd_m_per_s"])
            cap = np.array(move["sd_max_m_per_s"])
            stop = np.array(move["sd_stop_m_per_s"])
            top = max(top, float(sd.max()))
            c = _COLOURS[model]
            first = k == 0
            ax.plot(s, sd, color=c, label=f"{model} model: plan" if first else None)
            ax.plot(s, stop, color=c, ls=":", lw=1.0, label="braking curve" if first else None)
            ax.plot(
                s, cap, color=c, ls="--", lw=0.8, label="max. velocity curve" if first else None
            )
    ax.set_ylim(0.0, 1.6 * top)
    ax.set_xlabel("path length along the test path [m]")
    ax.set_ylabel("path speed ds/dt [m/s]")
    ax.set_title(f"Path speed against the limit curves ({case})")
    ax.legend(loc="upper right", fontsize=8)
    paths.append(_save(fig, out / "timing_speed.png"))

    fig, axes = plt.subplots(2, 1, figsize=(8.0, 5.5), sharex=False, layout="constrained")
    for ax, model in zip(axes, ("full", "paper"), strict=True):
        t = np.array(prof[model]["t_s"])
        tau = np.array(prof[model]["tau_full_N_m"])
        for j in range(3):
            ax.plot(t, tau[:, j], lw=0.9, label=f"motor {j + 1}")
        for sign in (-1, 1):
            ax.axhline(sign * limit, color="k", ls="--", lw=0.8)
        ax.set_ylabel("full-model torque [N m]")
        ax.set_title(f"{model}-model plan, torques recomputed by the full model")
        ax.legend(loc="lower right", fontsize=7, ncol=3)
    axes[-1].set_xlabel("time [s]")
    paths.append(_save(fig, out / "timing_torques.png"))

    fig, ax = plt.subplots(figsize=(7.0, 3.8), layout="constrained")
    cases = [c for c in results["cases"] if "infeasible" not in c]
    for payload_kg, marker in zip(results["spec"]["payloads_kg"], "osd^v", strict=False):
        rows = [c for c in cases if c["payload_kg"] == payload_kg]
        lim = [c["torque_limit_N_m"] for c in rows]
        for model in ("full", "paper"):
            ax.plot(
                lim,
                [c[f"cycle_time_{model}_s"] for c in rows],
                marker=marker,
                color=_COLOURS[model],
                label=f"{model}, {payload_kg:g} kg",
            )
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("torque limit [N m]")
    ax.set_ylabel("planned cycle time [s]")
    ax.set_title("Time-optimal cycle time of the test path")
    ax.legend(fontsize=7, ncol=2)
    paths.append(_save(fig, out / "timing_cycle_times.png"))
    return paths


def _pct(v: float) -> str:
    return f"{v:+.1f} %"


def _replay(head: dict[str, Any]) -> str:
    """The headline on the paper plans replayed through the full model."""
    most, least = (
        head["paper_plan_peak_over_limit_percent"],
        head["paper_plan_least_peak_over_limit_percent"],
    )
    own = head["full_plan_peak_over_limit_percent"]
    span = f"their peak |tau| / limit - 1 runs from {least:+.2f} % to {most:+.2f} %"
    if most <= 0.05:
        what = (
            "the paper's plans stay within the limits: the paper's model overestimates the "
            "torques along this path, so its plans are too slow rather than too fast"
        )
    else:
        what = f"the paper's plans pass the limits by up to {most:.2f} %"
    return (
        f"- Replayed through the full model, {what} ({span}); the full model's own plans "
        f"pass them by at most {own:.3f} % between the planner's grid points."
    )


def _default_headline(dp: dict[str, Any] | None) -> list[str]:
    """The headline on the default cycle's moves: the fastest plan within the torque its
    own timing needs, against that timing."""
    if dp is None:
        return []
    need = dp["default_timing_peak_torque_N_m"]
    rows = [r for r in dp["rows"] if "infeasible" not in r and r["torque_limit_N_m"] <= need]
    if not rows:
        return []
    best = max(rows, key=lambda r: r["torque_limit_N_m"])
    speed_up = dp["default_motion_time_s"] / best["motion_time_full_s"]
    return [
        f"- The default cycle's moves, with their own quintic timing, take "
        f"{dp['default_motion_time_s']:.3g} s and need {need:.3g} N m on the full model; "
        f"within {best['torque_limit_N_m']:g} N m the time-optimal timing runs them in "
        f"{best['motion_time_full_s']:.3f} s ({speed_up:.1f} times as fast, rests and "
        "payload schedule kept)."
    ]


def _default_section(dp: dict[str, Any] | None) -> list[str]:
    """The default cycle's moves planned on both models (when the results have them)."""
    if dp is None:
        return []
    out = [
        "",
        "## The default cycle's moves",
        "",
        f"The default cycle's seven moves with its rests ({dp['default_rests_s']:g} s) and "
        f"payload schedule ({dp['payload_kg']:g} kg from pick to place) kept, planned at the "
        f"planner's default grid: the default timing's moves take "
        f"{dp['default_motion_time_s']:.3g} s and need {dp['default_timing_peak_torque_N_m']:.3g} "
        "N m at their peak on the full model.",
        "",
        "| limit [N m] | moves, full [s] | moves, paper [s] | paper plan: peak over limit |",
        "|---|---|---|---|",
    ]
    for r in dp["rows"]:
        if "infeasible" in r:
            out.append(f"| {r['torque_limit_N_m']:g} | infeasible: the motors cannot hold | | |")
            continue
        out.append(
            f"| {r['torque_limit_N_m']:g} | {r['motion_time_full_s']:.4f} | "
            f"{r['motion_time_paper_s']:.4f} | {_pct(r['paper_plan_peak_over_limit_percent'])} |"
        )
    return out


def markdown(results: dict[str, Any]) -> str:
    """The page's Markdown, every number from ``results``."""
    spec, head = results["spec"], results["headline"]
    cases = results["cases"]
    lo, hi = head["cycle_time_range_full_s"]
    u_lo, u_hi = head["full_over_uniform_range"]
    lines = [
        "# Study 5: the price of the simplified model at speed",
        "",
        "The standard pick-and-place test path (25 mm up, 305 mm across, 25 mm down with the "
        "payload, and back without it; every move from rest to rest) timed time-optimally "
        "by `delta_pin.timing` (toppra's TOPP-RA, "
        f"{spec['grid']} grid intervals a move) under torque limits "
        f"{', '.join(f'{v:g}' for v in spec['torque_limits_N_m'])} N m on every motor and "
        f"payloads {', '.join(f'{v:g}' for v in spec['payloads_kg'])} kg (scenario 2's "
        "cube), once on the full closed-loop model and once on the paper's simplified model "
        "(Eq. 12, the payload a point mass). Each plan is replayed through the full model's "
        "inverse dynamics on a grid ten times finer than the planner's, and run on the full "
        "plant (computed torque on the full model and PD + BSNN; neither knows the payload, "
        "as in study 1, so the 0 kg rows show the timing alone). Made by "
        "`python -m delta_pin.timing.study --out docs/studies` "
        f"({results['wall_time_s']:.0f} s of wall time); the numbers are in `timing.json`.",
        "",
        "## Headline",
        "",
        f"- The full model's plans run the path in {lo:.3f} s to {hi:.3f} s over the grid; "
        f"each is {100 * (1 - u_hi):.0f} to {100 * (1 - u_lo):.0f} % faster than the best "
        "uniform time scaling of the quintic moves within the same limits (bisection).",
        f"- The full model's plans are {head['smallest_time_gained_percent']:.1f} to "
        f"{head['largest_time_gained_percent']:.1f} % shorter than the paper model's plans of "
        "the same path and limits: the time the full model gains back.",
        _replay(head),
        *_default_headline(results.get("default_path")),
        "",
        "## Cycle times and the paper plan on the full model",
        "",
        "| limit [N m] | payload [kg] | full [s] | paper [s] | gained | uniform [s] | "
        "full / uniform | paper plan: peak over limit | where | samples over |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for c in cases:
        if "infeasible" in c:
            lines.append(
                f"| {c['torque_limit_N_m']:g} | {c['payload_kg']:g} | infeasible: the "
                "motors cannot hold the platform | | | | | | | |"
            )
            continue
        pp = c["paper_plan_on_full_model"]
        w = pp["where"]
        uni = c["cycle_time_uniform_s"]
        u_text = "none holds" if uni is None else f"{uni:.4f}"
        ratio = "" if uni is None else f"{c['full_over_uniform']:.3f}"
        lines.append(
            f"| {c['torque_limit_N_m']:g} | {c['payload_kg']:g} | "
            f"{c['cycle_time_full_s']:.4f} | {c['cycle_time_paper_s']:.4f} | "
            f"{c['time_gained_percent']:.1f} % | {u_text} | "
            f"{ratio} | {_pct(pp['peak_over_limit_percent'])} | "
            f"{w['move']} at {100 * w['fraction_of_move']:.0f} %, motor {w['motor']} | "
            f"{100 * pp['samples_over_limit_fraction']:.1f} % |"
        )
    runs = [f"{c}{' (saturated)' if s else ''}" for c, s in spec["runs"]]
    lines += [
        "",
        "Gained: (paper - full) / paper. Uniform: the quintic moves (Eqs. 17-18) each scaled to "
        'its shortest duration within the limits; "none holds": at its 201 samples a move '
        "the holding torque alone passes a limit (the planner sees its grid points only; the "
        "full plan's check says by how much, below). Where: the move, the fraction of its "
        "length and the motor of the paper plan's largest |tau| / limit on the full model.",
        "",
        "The full model's plans on the full model, peak |tau| / limit - 1 on the check's grid: "
        + ", ".join(
            f"{c['torque_limit_N_m']:g} N m {c['payload_kg']:g} kg "
            f"{c['full_plan_check']['peak_over_limit_percent']:+.3f} %"
            for c in cases
            if "infeasible" not in c
        )
        + ".",
        "",
        "## On the full plant",
        "",
        "RMSE_C [cm] of the platform, and the share of control periods whose commanded "
        "torque passes a limit / its peak past the limit, per plan and run "
        f"({', '.join(runs)}; saturated: the plant clips the torque at the limit).",
        "",
        "| limit [N m] | payload [kg] | run | full plan: RMSE_C | over | peak over | paper plan: "
        "RMSE_C | over | peak over |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for c in cases:
        if "infeasible" in c:
            continue
        for k, name in enumerate(runs):
            f, p = c["closed_loop"]["full"][k], c["closed_loop"]["paper"][k]
            lines.append(
                f"| {c['torque_limit_N_m']:g} | {c['payload_kg']:g} | {name} | "
                f"{f['rmse_cartesian_cm']:.4f} | {100 * f['over_fraction']:.0f} % | "
                f"{_pct(f['peak_over_percent'])} | {p['rmse_cartesian_cm']:.4f} | "
                f"{100 * p['over_fraction']:.0f} % | {_pct(p['peak_over_percent'])} |"
            )
    lines += _default_section(results.get("default_path"))
    prof = results["profiles"]
    lines += [
        "",
        "## Figures",
        "",
        f"Path speed against the limit curves of both models ({prof['torque_limit_N_m']:g} N m, "
        f"{prof['payload_kg']:g} kg). Dotted, each model's braking curve (the largest speed "
        "from which the move still stops at its end within the limits: toppra's "
        "controllable sets); dashed, its maximum velocity curve (the largest speed the "
        "limits allow at a point on its own: toppra's feasible sets; on these straight "
        "moves it mostly lies above the figure). A time-optimal plan accelerates at a torque "
        "limit until it meets its braking curve, then rides it down; the paper's curves "
        "are not the full model's.",
        "",
        "![path speed](timing_speed.png)",
        "",
        "The torques of both plans recomputed by the full model, against the limits (motors 2 "
        "and 3 coincide: the test path lies in chain 1's vertical plane):",
        "",
        "![torques](timing_torques.png)",
        "",
        "![cycle times](timing_cycle_times.png)",
        "",
        f"delta-pin {results['versions'].get('delta-pin', '?')}, toppra "
        f"{results['versions'].get('toppra', '?')} (the source commit is in `timing.json`).",
        "",
    ]
    return "\n".join(lines)


def write_page(results: dict[str, Any], out: Path) -> list[Path]:
    """Write ``timing.md`` and the figures into ``out``; returns their paths."""
    figures = _figures(results, out)
    return [write_text_atomic(out / "timing.md", markdown(results)), *figures]
