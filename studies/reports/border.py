"""Study 4, the BSNN's stability border: PD + BSNN's RMSE_J improvement over PD across
gamma x k_e (and k_e across input scales and orders), the divergence border beside the one
the integral-action reading predicts, and the distance of Table III's gamma = 0.53 to it.

The reading (docs/controllers.md, (b)): one NLMS step moves the output at the same input by
gamma k_e e, so the network is an integrator of gain g = gamma k_e per step (Ki = g / dt).
A mode of inertia mu of the PD loop then has mu s^3 + Kd s^2 + Kp s + Ki, stable while
Ki < Kp Kd / mu (Routh); the tightest mode is the largest eigenvalue of M(q) on the cycle.
The discrete loop (zero-order hold on the double integrator, the a-priori output, then the
update) is checked too. A run is *ringing* when its peak motor torque exceeds the PD's by
more than :data:`RINGING` (a sustained oscillation the divergence check, |q_d - q| > 0.5 rad,
does not catch), *diverged* when the sweep says so.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from .common import Row, figure, fmt, improvement, save, table, tau_max, write_text

#: Peak motor torque over the PD's above which a run is taken as ringing.
RINGING = 1.1


def _mass_range(plant: str, dt: float = 0.01) -> tuple[float, float]:
    """The smallest and largest eigenvalue of the joint-space mass matrix [kg m^2] along
    the default cycle, on the study's plant model."""
    from delta_pin import default_cycle
    from delta_pin.dynamics import FullModel, PaperModel

    model: Any = FullModel() if plant == "full" else PaperModel()
    ref = default_cycle().precompute(dt)
    eig = np.array([np.linalg.eigvalsh(model.mass_matrix(q)) for q in ref.q])
    return float(eig.min()), float(eig.max())


def _discrete_border(mu: float, kp: float, kd: float, dt: float) -> float:
    """The integrator gain per step g = gamma k_e [N m/rad] at which the discrete loop of a
    mode of inertia mu loses stability (bisection on the spectral radius)."""

    def radius(g: float) -> float:
        a = np.array(
            [
                [1.0 - kp * dt**2 / (2 * mu), dt - kd * dt**2 / (2 * mu), dt**2 / (2 * mu)],
                [-kp * dt / mu, 1.0 - kd * dt / mu, dt / mu],
                [-g, 0.0, 1.0],
            ]
        )
        return float(np.abs(np.linalg.eigvals(a)).max())

    lo, hi = 1e-3, 1e7
    for _ in range(200):
        mid = np.sqrt(lo * hi)
        lo, hi = (mid, hi) if radius(mid) < 1.0 else (lo, mid)
    return float(np.sqrt(lo * hi))


def _options(row: Row) -> tuple[float, float, float, int]:
    import controllers

    def get(name: str, default: float) -> float:
        value = row.get(f"controller_options_{name}")
        return default if value is None else value

    return (
        get("gamma", controllers.GAMMA_PAPER),
        get("error_gain", 3.0),
        get("input_scale", controllers.INPUT_SCALE_DEFAULT),
        int(get("order", controllers.ORDER_DEFAULT)),
    )


def _bracket(points: list[tuple[float, bool]]) -> tuple[float | None, float | None, bool]:
    """(largest stable product, smallest diverged product, whether they separate)."""
    stable = [p for p, d in points if not d]
    diverged = [p for p, d in points if d]
    s = max(stable) if stable else None
    d = min(diverged) if diverged else None
    return s, d, s is None or d is None or s < d


def report(rows: Sequence[Row], out: Path) -> dict[str, Any]:
    import controllers

    kp, kd, dt = controllers.KP_PAPER, controllers.KD_PAPER, 1.0 / rows[0]["control_rate_Hz"]
    plant = rows[0]["plant"]
    pd = next(r for r in rows if r["controller"] == "pd")
    base, pd_tau = pd["rmse_joint_deg"], tau_max(pd)
    nn = [r for r in rows if r["controller"] == "pd-bsnn"]
    cells = []
    for r in nn:
        gamma, ke, scale, order = _options(r)
        diverged = r["status"] != "ok"
        peak = tau_max(r)
        cells.append(
            {
                "gamma": gamma,
                "ke": ke,
                "scale": scale,
                "order": order,
                "product": gamma * ke,
                "diverged": diverged,
                "ringing": diverged or (peak is not None and peak > RINGING * pd_tau),
                "improvement": None if diverged else improvement(base, r["rmse_joint_deg"]),
                "rmse": r["rmse_joint_deg"],
                "at": r["diverged_at_s"],
                "tau_max": peak,
            }
        )
    mu_min, mu_max = _mass_range(plant)
    routh = dt * kp * kd / mu_max
    discrete = _discrete_border(mu_max, kp, kd, dt)
    default = [c for c in cells if c["scale"] == 100.0 and c["order"] == 3]
    slices: dict[str, list[dict[str, Any]]] = {}
    for c in cells:
        if c["order"] != 3:
            slices.setdefault(f"order {c['order']}", []).append(c)
        elif c["scale"] != 100.0:
            slices.setdefault(f"input scale {c['scale']:g}", []).append(c)
    slices["default (K = 3, scale 100)"] = [c for c in default if c["gamma"] == 0.53]
    brackets = {
        k: (
            _bracket([(c["product"], c["ringing"]) for c in v]),
            _bracket([(c["product"], c["diverged"]) for c in v]),
        )
        for k, v in slices.items()
    }
    main = _bracket([(c["product"], c["diverged"]) for c in default])
    ring = _bracket([(c["product"], c["ringing"]) for c in default])
    summary: dict[str, Any] = {
        "pd_rmse_joint_deg": base,
        "mass_eigen_range_kg_m2": [mu_min, mu_max],
        "predicted_border_gamma_ke_routh": routh,
        "predicted_border_gamma_ke_discrete": discrete,
        "pd_tau_max_N_m": pd_tau,
        "measured_border_gamma_ke": list(main[:2]),
        "measured_border_separates": main[2],
        "measured_ringing_gamma_ke": list(ring[:2]),
        "product_only_spread": _product_spread(default),
        "best": _best(default),
        "slices": {
            k: {"ringing": list(r[:2]), "diverged": list(d[:2])} for k, (r, d) in brackets.items()
        },
        "default_gamma_ke": 0.53 * 3.0,
    }
    _heatmap(
        default,
        routh,
        discrete,
        [(_middle(ring), "--", "ringing from"), (_middle(main), "-", "diverged from")],
        out,
    )
    _slices(slices, routh, discrete, out)
    write_text(out / "border.md", _text(summary, default, brackets, plant))
    return summary


def _middle(bracket: tuple[float | None, float | None, bool]) -> float | None:
    """The geometric middle of a border's bracket."""
    lo, hi, _ = bracket
    return None if lo is None or hi is None else float(np.sqrt(lo * hi))


def _best(cells: list[dict[str, Any]]) -> dict[str, float]:
    """The stable, non-ringing cell with the lowest RMSE_J."""
    fine = [c for c in cells if not c["ringing"]]
    c = min(fine, key=lambda c: c["rmse"])
    return {"gamma_ke": c["product"], "rmse_joint_deg": c["rmse"], "improvement": c["improvement"]}


def _product_spread(cells: list[dict[str, Any]]) -> float | None:
    """The largest relative RMSE_J difference between stable cells of equal gamma k_e."""
    groups: dict[float, list[float]] = {}
    for c in cells:
        if not c["diverged"]:
            groups.setdefault(round(c["product"], 9), []).append(c["rmse"])
    spreads = [(max(v) - min(v)) / min(v) for v in groups.values() if len(v) > 1]
    return max(spreads) if spreads else None


def _text(
    s: dict[str, Any], cells: list[dict[str, Any]], brackets: dict[str, Any], plant: str
) -> str:
    lo, hi = s["measured_border_gamma_ke"]
    r_lo, r_hi = s["measured_ringing_gamma_ke"]
    gammas = sorted({c["gamma"] for c in cells})
    kes = sorted({c["ke"] for c in cells})
    grid = {(c["gamma"], c["ke"]): c for c in cells}
    body = []
    for g in gammas:
        row = [fmt(g, 3)]
        for k in kes:
            c = grid.get((g, k))
            row.append(
                "-" if c is None
                else f"div. {c['at']:.2f} s" if c["diverged"]
                else f"{c['improvement']:.1f} %" + (" (r)" if c["ringing"] else "")
            )  # fmt: skip
        body.append(row)
    best = s["best"]
    lines = [
        "# Study 4: the BSNN's stability border\n",
        f"PD + BSNN (error training) on the {plant} plant, scenario 1, the default cycle; "
        f"the improvement is 1 - RMSE_J / RMSE_J(PD), PD {s['pd_rmse_joint_deg']:.4f} deg. "
        "'div. t': the run diverged (|q_d - q| > 0.5 rad) at t; '(r)': ringing, a peak motor "
        f"torque above {RINGING:g} times the PD's ({s['pd_tau_max_N_m']:.2f} N m), i.e. a "
        "sustained oscillation that the divergence check does not catch.\n",
        "## gamma (rows) x k_e [N m/rad] (columns), K = 3, input scale 100 1/rad\n",
        table(["gamma \\ k_e"] + [f"{k:g}" for k in kes], body),
        "## The border in gamma k_e [N m/rad]\n",
        table(
            [
                "slice (gamma = 0.53)",
                "last quiet",
                "first ringing",
                "last not diverged",
                "first diverged",
            ],  # fmt: skip
            [
                [k, fmt(r[0], 4), fmt(r[1], 4), fmt(d[0], 4), fmt(d[1], 4)]
                for k, (r, d) in brackets.items()
            ],  # fmt: skip
        ),
        f"- Only the product gamma k_e matters: cells of equal product differ by at most "
        f"{s['product_only_spread'] or 0:.1e} (relative) in RMSE_J (one NLMS step moves the "
        "output by gamma k_e e).",
        f"- Predicted by the integral-action reading (Ki = gamma k_e / dt, mass-matrix "
        f"eigenvalues {s['mass_eigen_range_kg_m2'][0]:.4f} to "
        f"{s['mass_eigen_range_kg_m2'][1]:.4f} kg m^2 on the cycle): unstable above gamma k_e "
        f"= {s['predicted_border_gamma_ke_routh']:.0f} (Routh) or "
        f"{s['predicted_border_gamma_ke_discrete']:.0f} (the discrete loop at 1 kHz).",
        f"- Measured at the defaults (K = 3, input scale 100): ringing from gamma k_e = "
        f"{fmt(r_hi, 4)} (quiet up to {fmt(r_lo, 4)}), diverged from {fmt(hi, 4)} (not up to "
        f"{fmt(lo, 4)})"
        + ("" if s["measured_border_separates"] else "; the diverged and stable sets overlap")
        + ". The lowest RMSE_J without ringing is at gamma k_e = "
        f"{fmt(best['gamma_ke'], 4)}: {best['rmse_joint_deg']:.4f} deg "
        f"({best['improvement']:.1f} %).",
        "- Table III's gamma = 0.53 with the default k_e = 3 is gamma k_e = 1.59: "
        f"{(r_lo or 0) / 1.59:.0f} times below the last quiet product and "
        f"{(lo or 0) / 1.59:.0f} times below the last one that does not diverge; at k_e = 3 no "
        "gamma of the NLMS range (0, 2) reaches either. The k_e = Kp reading (1045) gives "
        f"gamma k_e = {0.53 * 1045:.0f}: beyond the predicted border, inside the measured "
        "one at the default input scale.",
    ]
    return "\n".join(lines) + "\n"


def _heatmap(
    cells: list[dict[str, Any]],
    routh: float,
    discrete: float,
    measured: list[tuple[float | None, str, str]],
    out: Path,
) -> None:
    gammas = sorted({c["gamma"] for c in cells})
    kes = sorted({c["ke"] for c in cells})
    z = np.full((len(gammas), len(kes)), np.nan)
    for c in cells:
        if not c["diverged"]:
            z[gammas.index(c["gamma"]), kes.index(c["ke"])] = c["improvement"]
    fig, axes = figure(1, 1, (9.0, 6.0))
    ax = axes[0][0]
    im = ax.imshow(z, origin="lower", cmap="viridis", vmin=0.0, vmax=100.0, aspect="auto")
    for c in cells:
        i, j = gammas.index(c["gamma"]), kes.index(c["ke"])
        if c["diverged"]:
            ax.add_patch(_box(j, i, "0.6"))
            ax.text(j, i, "x", ha="center", va="center", color="k", fontsize=12)
        else:
            text = f"{c['improvement']:.0f}" + ("\nr" if c["ringing"] else "")
            ax.text(j, i, text, ha="center", va="center", fontsize=7,
                    color="w" if c["improvement"] < 60 else "k")  # fmt: skip
    # borders gamma k_e = const, in grid coordinates (log-interpolated)
    xs = np.linspace(0, len(kes) - 1, 200)
    ke_x = np.exp(np.interp(xs, range(len(kes)), np.log(kes)))
    for value, style, name in ((routh, "--", "Routh"), (discrete, ":", "discrete loop")):
        g = value / ke_x
        ys = np.interp(np.log(g), np.log(gammas), range(len(gammas)), left=np.nan, right=np.nan)
        ax.plot(xs, ys, "r" + style, lw=1.8, label=f"predicted: gamma k_e = {value:.0f} ({name})")
    for value, style, name in measured:
        if value is None:
            continue
        g = value / ke_x
        ys = np.interp(np.log(g), np.log(gammas), range(len(gammas)), left=np.nan, right=np.nan)
        ax.plot(xs, ys, "k" + style, lw=1.8, label=f"measured: {name} (gamma k_e ~ {value:.0f})")
    if 3.0 in kes and 0.53 in gammas:
        ax.plot(kes.index(3.0), gammas.index(0.53), "w*", ms=14, mec="k",
                label="Table III gamma, default k_e = 3")  # fmt: skip
    ax.set_xticks(range(len(kes)), [f"{k:g}" for k in kes])
    ax.set_yticks(range(len(gammas)), [fmt(g, 3) for g in gammas])
    ax.set_xlabel("k_e (error_gain) [N m/rad]")
    ax.set_ylabel("gamma")
    ax.set_title(f"PD + BSNN: RMSE_J improvement over PD [%]; r: ringing (peak torque > "
                 f"{RINGING:g} x PD's); x: diverged", fontsize=9)  # fmt: skip
    ax.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.13), ncol=2)
    fig.colorbar(im, ax=ax, label="improvement [%]")
    save(fig, out / "border_heatmap.png")


def _box(x: float, y: float, color: str) -> Any:
    from matplotlib.patches import Rectangle

    return Rectangle((x - 0.5, y - 0.5), 1.0, 1.0, color=color)


def _slices(
    slices: dict[str, list[dict[str, Any]]], routh: float, discrete: float, out: Path
) -> None:
    fig, axes = figure(1, 2, (12.0, 4.5))
    series = sorted(slices.items())
    keys = ("rmse", "tau_max")
    for k, (name, cells) in enumerate(series):
        fine = sorted((c for c in cells if not c["diverged"]), key=lambda c: c["product"])
        for ax, key in zip(axes[0], keys, strict=True):
            ax.plot([c["product"] for c in fine], [c[key] for c in fine], "o-", ms=4,
                    color=f"C{k}", label=name)  # fmt: skip
    for ax, key in zip(axes[0], keys, strict=True):
        values = [c[key] for _, cells in series for c in cells if not c["diverged"]]
        floor = min(v for v in values if v and v > 0) / 2.0
        for k, (_, cells) in enumerate(series):
            bad = [c["product"] for c in cells if c["diverged"]]
            ax.plot(bad, [floor * 0.85**k] * len(bad), "x", color=f"C{k}", ms=7)
    for ax, what in zip(axes[0], ("RMSE_J [deg]", "peak motor torque [N m]"), strict=True):
        ax.axvline(routh, color="r", ls="--", lw=1, label=f"predicted, Routh ({routh:.0f})")
        ax.axvline(discrete, color="r", ls=":", lw=1, label=f"predicted, discrete ({discrete:.0f})")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("gamma k_e [N m/rad] (the integrator gain per step)")
        ax.set_ylabel(what)
        ax.grid(True, alpha=0.3, which="both")
    axes[0][0].set_title("k_e across the border at gamma = 0.53 (x, at the bottom: diverged)",
                         fontsize=9)  # fmt: skip
    axes[0][1].set_title("peak torque: ringing where it leaves the PD's", fontsize=9)
    axes[0][0].legend(fontsize=7, loc="upper left")
    save(fig, out / "border_slices.png")
