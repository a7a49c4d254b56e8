"""Runs refused before they start: sizes checked before anything is allocated (the memory
limit, its environment variable and keyword), and control periods that cannot resolve the
trajectory (every segment and the run at least MIN_PERIODS_PER_SEGMENT periods)."""

from __future__ import annotations

import re
import time

import numpy as np
import pytest
from pages import flat, page

import controllers as ctl
from delta_pin.dynamics import SimplifiedPlant
from delta_pin.errors import InvalidParameterError, SizeLimitError
from delta_pin.sim import run_closed_loop, simulate
from delta_pin.sim.plan import (
    MIN_PERIODS_PER_SEGMENT,
    RUN_BYTES,
    check_control_dt,
    max_control_dt,
    run_periods,
)
from delta_pin.trajectory import CartesianTrajectory, Move, Rest, default_cycle
from delta_pin.trajectory.cycle import REFERENCE_BYTES
from delta_pin.validation import MAX_BYTES, allocation, max_bytes


def cycle(rest: float = 0.2, move: float = 0.2) -> CartesianTrajectory:
    return CartesianTrajectory(
        (0.0, 0.0, -0.62), [Move((0.03, 0.0, -0.64), move, name="go"), Rest(rest, name="hold")]
    )


# --------------------------------------------------------------------------------------
# Sizes


def test_the_limit_comes_from_keyword_environment_or_default(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    monkeypatch.delenv("DELTA_PIN_MAX_BYTES", raising=False)
    assert max_bytes() == MAX_BYTES == 2 * 1024**3
    monkeypatch.setenv("DELTA_PIN_MAX_BYTES", "5e6")
    assert max_bytes() == 5_000_000 and max_bytes(1234) == 1234
    for bad in ("abc", "-1", "0", "nan", "inf"):
        monkeypatch.setenv("DELTA_PIN_MAX_BYTES", bad)
        with pytest.raises(InvalidParameterError, match="DELTA_PIN_MAX_BYTES"):
            max_bytes()
    with pytest.raises(InvalidParameterError, match="max_bytes"):
        max_bytes(-5)


def test_allocation_names_the_input_and_the_memory() -> None:
    assert allocation("n", 3, 1000, 8.0, limit=8000) == 1000
    with pytest.raises(SizeLimitError) as info:
        allocation("dt", 1e-9, 1e10, 900.0, limit=10**9, detail="over 10 s")
    err = info.value
    assert (err.name, err.value, err.count, err.nbytes, err.limit) == ("dt", 1e-9, 1e10, 9e12, 1e9)
    assert "over 10 s" in str(err) and "9 TB" in str(err) and "1 GB" in str(err)
    assert "DELTA_PIN_MAX_BYTES" in str(err)
    with pytest.raises(SizeLimitError, match="more samples than can be counted"):
        allocation("dt", 5e-324, float("inf"), 8.0)


@pytest.mark.parametrize(
    ("args", "name"),
    [((1e-9,), "dt"), ((1e-3, 1e12), "dt"), ((5e-324,), "dt"), ((1e-300, 1e300), "dt")],
)
def test_precompute_refuses_before_allocating(args: tuple[float, ...], name: str) -> None:
    traj = default_cycle()
    start = time.perf_counter()
    with pytest.raises(SizeLimitError) as info:
        traj.precompute(*args)
    assert time.perf_counter() - start < 0.5  # nothing was allocated
    assert info.value.name == name
    with pytest.raises(SizeLimitError):
        traj.time_grid(*args)


def test_precompute_sizes_count_exactly() -> None:
    """The checked count is the grid's length: a limit of exactly its memory passes."""
    traj = cycle()
    n = len(traj.time_grid(1e-3))
    assert n == 401
    assert len(traj.precompute(1e-3, max_bytes=int(n * REFERENCE_BYTES))) == n
    with pytest.raises(SizeLimitError):
        traj.precompute(1e-3, max_bytes=int(n * REFERENCE_BYTES) - 1)


def test_a_long_rest_costs_the_workspace_check_nothing() -> None:
    start = time.perf_counter()
    traj = cycle(rest=1e9)  # checked on construction
    assert time.perf_counter() - start < 1.0
    assert traj.duration == pytest.approx(1e9 + 0.2)
    with pytest.raises(SizeLimitError, match="trajectory.duration"):
        run_periods(traj, 1e-3)
    with pytest.raises(SizeLimitError, match="segments\\[0\\], a move of 1e\\+06 s"):
        cycle(move=1e6)  # a move is sampled every millisecond: too many samples


def test_runs_are_refused_before_the_plant_is_built(monkeypatch: pytest.MonkeyPatch) -> None:
    built = []
    monkeypatch.setattr(
        "delta_pin.sim.building.make_plant", lambda *a, **k: built.append(1)
    )  # would be called only after the checks
    with pytest.raises(SizeLimitError, match="duration"):
        simulate("pd", "simplified", 1, cycle(), duration=1e12)
    with pytest.raises(SizeLimitError, match="trajectory.duration"):
        simulate("pd", "simplified", 1, cycle(rest=1e9))
    with pytest.raises(SizeLimitError):
        simulate("pd", "simplified", 1, cycle(), max_bytes=1000)
    monkeypatch.setenv("DELTA_PIN_MAX_BYTES", "1000")
    with pytest.raises(SizeLimitError):
        simulate("pd", "simplified", 1, cycle())
    assert built == []


def test_run_closed_loop_checks_its_size(monkeypatch: pytest.MonkeyPatch) -> None:
    traj = cycle()
    n = run_periods(traj, 1e-3)
    assert n == 401
    ok = int(n * RUN_BYTES)
    res = run_closed_loop(SimplifiedPlant(), ctl.make_controller("pd"), traj, max_bytes=ok)
    assert len(res) == n and res.complete
    with pytest.raises(SizeLimitError):
        run_closed_loop(SimplifiedPlant(), ctl.make_controller("pd"), traj, max_bytes=ok - 1)


# --------------------------------------------------------------------------------------
# Control periods that cannot resolve the trajectory


def test_the_rule_is_ten_periods_per_segment() -> None:
    traj = cycle(rest=0.05, move=0.2)
    assert MIN_PERIODS_PER_SEGMENT == 10
    assert max_control_dt(traj) == pytest.approx(0.005)
    assert check_control_dt(traj, 0.005) == 0.005  # exactly ten: allowed
    with pytest.raises(InvalidParameterError) as info:
        check_control_dt(traj, 0.0051)
    err = info.value
    assert err.name == "control_dt" and err.value == 0.0051
    assert "segments[1] 'hold', a rest of 0.05 s" in str(err)
    assert "control_dt <= 0.005 s" in str(err)


@pytest.mark.parametrize("control_dt", [1000.0, 0.05, 0.021])
def test_a_period_that_skips_moves_is_refused(control_dt: float) -> None:
    """1000 s is the period of a rate of 0.001 Hz (a period typed as a rate): the whole
    cycle would be one sample with RMSE 0; 0.05 s gets four samples of a 0.2 s move."""
    traj = cycle()
    plant, pd = SimplifiedPlant(dt=1e-3), ctl.make_controller("pd")
    with pytest.raises(InvalidParameterError, match="control_dt"):
        run_closed_loop(plant, pd, traj, control_dt=control_dt)
    with pytest.raises(InvalidParameterError, match="control_dt"):  # a reference given too
        run_closed_loop(plant, pd, traj, control_dt=0.05, reference=traj.precompute(0.05))
    with pytest.raises(InvalidParameterError, match="control_dt"):
        simulate("pd", "simplified", 1, traj, control_dt=control_dt)


def test_a_run_shorter_than_ten_periods_is_refused() -> None:
    with pytest.raises(InvalidParameterError, match="duration >= 0.01 s"):
        simulate("pd", "simplified", 1, cycle(), duration=0.0005)
    res = simulate("pd", "simplified", 1, cycle(), duration=0.01)
    assert len(res) == 11 and res.complete


def test_the_longest_period_allowed_runs_and_tracks() -> None:
    """At exactly ten periods a segment the run is commanded: a non-zero, bounded error
    (gains for a 5 ms period: Table III's, made for 1 ms, are unstable there)."""
    traj = cycle(rest=0.05)
    dt = max_control_dt(traj)
    gains = {"kp": 100.0, "kd": 5.0}
    res = simulate("pd", "simplified", 1, traj, control_dt=dt, controller_options=gains)
    assert res.complete and len(res) == round(traj.duration / dt) + 1
    assert 0.0 < res.metrics.rmse_joint_deg < 5.0
    assert np.ptp(res.q_desired[:, 0]) > 0.0  # the move was commanded


def test_the_page_states_the_limit_and_the_rule() -> None:
    text = flat(page("reproducing.md"))
    m = re.search(
        r"under a limit, (\d+) GiB by default \(about (\d+) minutes of a run at 1 kHz", text
    )
    assert m, "docs/reproducing.md no longer states the memory limit"
    assert int(m.group(1)) * 1024**3 == MAX_BYTES
    assert int(m.group(2)) == round(MAX_BYTES / RUN_BYTES / 1000.0 / 60.0)
    assert f"at least {MIN_PERIODS_PER_SEGMENT} control periods" in text
