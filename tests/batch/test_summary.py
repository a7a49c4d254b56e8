"""Metrics accumulated in the loop (``run_batch(..., record=False)``) against the metrics of
the recorded signals (``compute_metrics``), and the compiled accumulators against their
plain-Python twin."""

from __future__ import annotations

import math

import numpy as np
import pytest

from delta_pin.batch import summary
from delta_pin.batch.engine import run_batch
from delta_pin.sim.config import RunConfig


def _close(a: float, b: float, rel: float = 1e-12) -> bool:
    if math.isnan(a) or math.isnan(b):
        return math.isnan(a) and math.isnan(b)
    return abs(a - b) <= rel * max(abs(a), abs(b), 1e-300)


def _same_metrics(m1, m2) -> None:  # type: ignore[no-untyped-def]
    for name in ("rmse_cartesian_cm", "rmse_joint_deg", "max_cartesian_error_cm", "duration"):
        assert _close(getattr(m1, name), getattr(m2, name)), name
    assert m1.n_samples == m2.n_samples
    for name in ("max_joint_error_deg", "torque_rms", "torque_max"):
        for a, b in zip(getattr(m1, name), getattr(m2, name), strict=True):
            assert _close(a, b), name
    assert len(m1.steady_state) == len(m2.steady_state)
    for r1, r2 in zip(m1.steady_state, m2.steady_state, strict=True):
        assert (r1.index, r1.n_samples, r1.window) == (r2.index, r2.n_samples, r2.window)
        assert _close(r1.joint_error_deg, r2.joint_error_deg, 1e-11)
        assert _close(r1.cartesian_error_cm, r2.cartesian_error_cm, 1e-11)
    assert len(m1.settling) == len(m2.settling)
    for s1, s2 in zip(m1.settling, m2.settling, strict=True):
        assert (s1.index, s1.status, s1.band, s1.window_end) == (
            s2.index, s2.status, s2.band, s2.window_end
        )  # fmt: skip
        assert _close(s1.settling_time, s2.settling_time)


CASES = [
    RunConfig(plant="full", controller="pd-bsnn", scenario=2, duration_s=1.5),
    RunConfig(plant="full", controller="pd", scenario=1),
    RunConfig(plant="simplified", controller="pd-bsnn", scenario=2, payload_schedule="random",
              payload_seed=3),
    RunConfig(plant="simplified", controller="pid", scenario=1, duration_s=2.2),
    RunConfig(plant="full", controller="computed-torque", scenario=1, duration_s=1.0,
              speed_scale=2.0),
    # diverge: a partial run's metrics too (the tracking error, the joint range)
    RunConfig(plant="full", controller="pd", scenario=2, max_error_rad=0.0035),
    RunConfig(plant="simplified", controller="pd", scenario=2, max_error_rad=0.0035),
]  # fmt: skip


@pytest.mark.parametrize("config", CASES, ids=lambda c: f"{c.plant}-{c.controller}")
def test_accumulated_metrics_equal_the_recorded_ones(config: RunConfig) -> None:
    """Every field of Metrics (RMSEs, maxima, torques, each rest's steady-state error,
    each move's settling time and status) to 1e-12 relative (the sums run in sample order,
    numpy's means pairwise); the same stop, the same length."""
    (full,) = run_batch([config])
    (lean,) = run_batch([config], record=False)
    assert isinstance(lean.result, summary.RunSummary)
    assert lean.engine == full.engine == "batch"
    assert full.result is not None
    assert len(lean.result) == len(full.result)
    assert lean.result.t_last == full.result.t_last
    assert lean.result.complete == full.result.complete
    assert type(lean.error) is type(full.error)
    if config.max_error_rad < 0.01:
        assert full.error is not None and not full.result.complete
    if full.error is not None:
        assert str(lean.error) == str(full.error)
        assert lean.error.partial is lean.result  # type: ignore[attr-defined]
    _same_metrics(lean.result.metrics, full.result.metrics)


def test_the_compiled_accumulators_are_their_twin_over_the_recorded_signals() -> None:
    """The loop's accumulators equal :func:`summary.accumulate` run by CPython over the
    signals the recording loop wrote (full plant: the same platform centre), to the bit."""
    from delta_pin.batch import engine

    config = RunConfig(plant="full", controller="pd-bsnn", scenario=2, duration_s=1.2)
    (full,) = run_batch([config])
    (lean,) = run_batch([config], record=False)
    res = full.result
    assert res is not None and isinstance(lean.result, summary.RunSummary)
    win = lean.result.window
    twin = summary.empty_row(win)
    for k in range(len(res)):
        summary.accumulate(twin, res.x_desired[k], res.q_desired[k], res.q_true[k], res.x[k],
                           res.tau[k], win, len(win), k)  # fmt: skip
    assert twin.tobytes() == lean.result.accumulators.tobytes()
    assert engine is not None


def test_windows_select_the_samples_compute_metrics_selects() -> None:
    """The rests' and moves' sample ranges, against the masks of steady_state_errors and
    settling_times on the default cycle at 1 kHz and at an uneven rate."""
    from delta_pin.sim.metrics import _TIME_TOL, DEFAULT_STEADY_WINDOW
    from delta_pin.trajectory.cycle import default_cycle

    traj = default_cycle()
    for dt in (1e-3, 1.0 / 777.0):
        t = traj.precompute(dt).t
        win = summary.windows(t, traj)
        for w, seg in enumerate(traj.rests):
            wd = min(DEFAULT_STEADY_WINDOW, seg.duration)
            sel = np.flatnonzero((t >= seg.t_end - wd - _TIME_TOL) & (t <= seg.t_end + _TIME_TOL))
            assert (win[w, 1], win[w, 2]) == (sel[0], sel[-1])
        assert (win[: len(traj.rests), 0] == summary.REST).all()
        assert (win[len(traj.rests) :, 0] == summary.MOVE).all()


def test_a_summary_refuses_what_compute_metrics_refuses() -> None:
    """No sample, or non-finite sums (a run that left the workspace): InvalidInputError."""
    from delta_pin.errors import InvalidInputError
    from delta_pin.trajectory.cycle import default_cycle

    traj = default_cycle()
    t = traj.precompute(1e-3, 0.5).t
    win = summary.windows(t, traj)
    row = summary.empty_row(win)
    with pytest.raises(InvalidInputError):
        summary.metrics_of(row, 0, t, traj, win)
    row[0] = math.nan
    with pytest.raises(InvalidInputError):
        summary.metrics_of(row, 10, t, traj, win)


def test_record_must_be_a_bool() -> None:
    from delta_pin.errors import InvalidParameterError

    with pytest.raises(InvalidParameterError, match="record"):
        run_batch([RunConfig(duration_s=0.1)], record="no")  # type: ignore[arg-type]
