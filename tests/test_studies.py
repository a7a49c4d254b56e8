"""The studies never rot: every full spec shipped in delta_pin/specs/ plans, each small sibling
runs through the real ``delta-pin sweep --example NAME-small`` and ``python
studies/report.py``, and the report's own
mathematics (the model gap, the predicted border) checks against independent facts."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from pages import flat, page

from delta_pin.sweep import example_spec, load_spec, plan_cases

ROOT = Path(__file__).resolve().parent.parent
STUDIES = ROOT / "studies"
NAMES = ("speed", "robustness", "scenario2", "border")
sys.path.insert(0, str(STUDIES))


def _run(*args: str, cwd: Path = ROOT) -> subprocess.CompletedProcess[str]:
    env = dict(os.environ, PYTHONPATH=str(ROOT), MPLBACKEND="Agg")
    proc = subprocess.run(
        [sys.executable, *args], cwd=cwd, env=env, capture_output=True, text=True, timeout=900
    )
    assert proc.returncode == 0, proc.stdout + proc.stderr
    return proc


def _given(spec_path: Path) -> set[str]:
    spec = load_spec(spec_path)
    keys = set(spec.base) | set(spec.random)
    for grid in spec.grids:
        keys |= set(grid) - {"variants"}
        keys |= {k for v in grid.get("variants", ()) for k in v}
    return keys


@pytest.mark.parametrize("name", NAMES)
def test_full_spec_plans_and_its_sibling_varies_the_same_things(name: str) -> None:
    full = plan_cases(load_spec(example_spec(name)))
    assert full.n_cases >= {"speed": 60, "robustness": 1000, "scenario2": 40, "border": 100}[name]
    small = plan_cases(load_spec(example_spec(f"{name}-small")))
    assert small.n_cases <= 16 and small.robot_time_s <= 10.0
    # the sibling keeps the kinds of knob of its study (it may add speed_scale, duration_s)
    missing = _given(example_spec(name)) - _given(example_spec(f"{name}-small"))
    allowed = {"model_error.m_a", "model_error.m_fa", "model_error.I_act"}
    allowed |= {"encoder.velocity_noise_rad_s", "mass_model"}
    assert missing <= allowed, missing


@pytest.mark.slow
@pytest.mark.parametrize("name", NAMES)
def test_small_sibling_runs_through_the_commands(name: str, tmp_path: Path) -> None:
    results, out = tmp_path / "results", tmp_path / "docs"
    spec = str(example_spec(f"{name}-small"))
    example = ["--example", f"{name}-small", "--workers", "2", "--no-progress"]
    _run("-m", "delta_pin", "sweep", *example, "--out", str(results))
    _run(str(STUDIES / "report.py"), name, "--results", str(results), "--out", str(out))
    md = (out / f"{name}.md").read_text()
    n = plan_cases(load_spec(spec)).n_cases
    assert f"{n} cases (" in md
    pngs = sorted(out.glob(f"{name}_*.png"))
    assert pngs and all(p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" for p in pngs)
    summary = json.loads((out / f"{name}.json").read_text())
    assert summary


def test_the_model_gap_is_inertial() -> None:
    """The paper's and the full model share gravity exactly (payload included), so their gap
    is the inertia's alone, s^2 times larger on a cycle s times faster (the same points of
    the path)."""
    from reports.speed import model_gap

    a, b = model_gap(1.0, 2, per_move=8), model_gap(3.0, 2, per_move=8)
    assert b["gap_N_m"] / a["gap_N_m"] == pytest.approx(9.0, rel=1e-9)
    assert b["peak_acceleration_m_s2"] / a["peak_acceleration_m_s2"] == pytest.approx(9.0)
    assert b["peak_speed_m_s"] / a["peak_speed_m_s"] == pytest.approx(3.0)


def test_the_discrete_border_tends_to_routh() -> None:
    """The discrete loop's border gamma k_e tends to Routh's dt Kp Kd / mu as dt -> 0, and is
    lower at 1 kHz (the zero-order hold's delay)."""
    from reports.border import _discrete_border

    kp, kd, mu = 1045.0, 63.0, 0.12
    for dt in (1e-5, 1e-6):
        assert _discrete_border(mu, kp, kd, dt) == pytest.approx(dt * kp * kd / mu, rel=2e-2)
    assert _discrete_border(mu, kp, kd, 1e-3) < 1e-3 * kp * kd / mu


def test_robustness_statistics() -> None:
    from reports.robustness import _stats

    values = list(np.random.default_rng(0).lognormal(size=201))
    s = _stats(values)
    assert s["median"] == pytest.approx(float(np.median(values)))
    assert s["p5"] < s["median"] < s["p95"] < s["max"] == max(values)


# --- the study pages quote the reports (docs/studies/*.json) ------------------------------
# (their summary tables are written from the reports by scripts/tables.py, tests/test_docs.py)

DOCS = ROOT / "docs" / "studies"


def test_study_4_page_figures_are_the_report() -> None:
    data = json.loads((DOCS / "border.json").read_text())
    text = flat(page("studies/study4-border.md"))
    routh, discrete = (
        data["predicted_border_gamma_ke_routh"],
        data["predicted_border_gamma_ke_discrete"],
    )
    assert f"gamma k_e = {routh:.0f} (Routh) or {discrete:.0f} (the discrete loop" in text
    quiet, ringing = data["measured_ringing_gamma_ke"]
    stable, diverged = data["measured_border_gamma_ke"]
    assert (
        f"quiet up to gamma k_e = {quiet:.0f}, rings from {ringing:.0f} and diverges from "
        f"{diverged:.0f} (not up to {stable:.0f})" in text
    )
    lo, hi = data["slices"]["input scale 10"]["ringing"]
    assert f"quiet up to {lo:.0f} and rings from {hi:.0f}" in text
    assert f"agree to {data['product_only_spread']:.1e} in RMSE_J" in text
