"""The time-optimal timing checked, not trusted: its torques recomputed by the full model
on a grid ten times finer stay within the limits; it beats the best uniform time scaling;
a limit is active almost everywhere (time optimality's signature); rests and payload flags
keep their meaning; bad limits are typed errors."""

from __future__ import annotations

import sys
from typing import Any

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from delta_pin.errors import (
    CycleFormatError,
    InfeasibleTimingError,
    InvalidParameterError,
    OptionalDependencyError,
)
from delta_pin.timing import (
    REFINE,
    inverse_dynamics,
    plan_timing,
    uniform_scaling,
    verify,
)
from delta_pin.timing.check import _quintic_joints
from delta_pin.timing.path import lines
from delta_pin.timing.planner import LinePath
from delta_pin.timing.results import TOLERANCE
from delta_pin.trajectory import CartesianTrajectory, Move, Rest, Sampled

pytest.importorskip("toppra")

LIMIT = 8.0  # [N m]
GRID = 16


def small_path() -> CartesianTrajectory:
    """Two straight moves around a rest, the second carrying the payload."""
    return CartesianTrajectory(
        (-0.1, 0.0, -0.68),
        [
            Move((-0.1, 0.0, -0.65), 0.3, False, "lift"),
            Rest(0.2, False, "wait"),
            Move((0.1, 0.0, -0.65), 0.5, True, "across"),
        ],
    )


@pytest.fixture(scope="module")
def full() -> Any:
    return plan_timing(small_path(), torque_limit_N_m=LIMIT, grid=GRID, payload_kg=1.0)


@pytest.fixture(scope="module")
def full_check(full: Any) -> Any:
    return verify(full)


def test_torques_on_the_ten_times_finer_grid_stay_within_the_limits(
    full: Any, full_check: Any
) -> None:
    assert full_check.t_s.size == REFINE * GRID * 2  # two moves, ten samples an interval
    assert full_check.peak_ratio <= 1.0 + TOLERANCE
    assert full_check.peak_ratio > 0.99  # and it uses them: the limit is reached


def test_a_limit_is_active_along_most_of_the_path(full_check: Any) -> None:
    # time optimality's signature: at every point a torque at its limit, or the speed on
    # the limit curve (the few samples between switches are the exception)
    assert full_check.active_fraction() >= 0.85


def test_faster_than_the_best_uniform_time_scaling_by_bisection(full: Any) -> None:
    uni = uniform_scaling(full)
    assert uni.peak_ratio <= 1.0 + 1e-9
    assert uni.peak_ratio >= 1.0 - 1e-4  # bisection: tight
    assert full.motion_s < 0.95 * uni.motion_s
    assert full.duration_s - full.motion_s == pytest.approx(uni.duration_s - uni.motion_s)


def test_uniform_scalings_torque_identity_matches_direct_inverse_dynamics(full: Any) -> None:
    # tau(T) = hold + (tau(1 s) - hold) / T^2 along a fixed quintic path: the structure the
    # bisection relies on, against direct calls at another duration
    line = lines(full.path)[1]
    inv = inverse_dynamics("full", payload_kg=1.0)
    from delta_pin.trajectory.segments import quintic

    r, r1, r2, _ = quintic(np.linspace(0.0, 1.0, 7))
    path = LinePath(line, full.params)
    q, dq1, ddq1 = _quintic_joints(path, r * line.length, r1 * line.length, r2 * line.length)
    zero = np.zeros(3)
    for k in range(7):
        hold = inv(q[k], zero, zero)
        unit = inv(q[k], dq1[k], ddq1[k]) - hold
        direct = inv(q[k], dq1[k] / 0.37, ddq1[k] / 0.37**2)
        np.testing.assert_allclose(direct, hold + unit / 0.37**2, rtol=1e-9, atol=1e-9)


def test_rests_names_and_payload_flags_keep_their_meaning(full: Any) -> None:
    path, cycle = full.path, full.cycle
    assert [s.kind for s in cycle.segments] == ["sampled", "rest", "sampled"]
    assert cycle.segments[1] == path.segments[1]  # the rest, as it was
    assert [s.name for s in cycle.segments] == [s.name for s in path.segments]
    assert [s.payload for s in cycle.segments] == [s.payload for s in path.segments]
    for before, after in zip(path.timeline, cycle.timeline, strict=True):
        assert after.x_start == pytest.approx(before.x_start, abs=1e-12)
        assert after.x_end == before.x_end
    mid = cycle.timeline[2]
    assert cycle.payload_active(0.5 * (mid.t_start + mid.t_end)) is True
    assert cycle.payload_active(0.5 * cycle.timeline[0].t_end) is False
    # the moves stay on their straight lines
    t = np.linspace(0.0, cycle.duration, 400)
    x = cycle.sample(t)[0]
    assert np.abs(x[:, 1]).max() < 1e-12


def test_the_paper_plan_is_within_its_own_model_but_not_the_full_one() -> None:
    paper = plan_timing(small_path(), model="paper", torque_limit_N_m=LIMIT, grid=GRID)
    own = verify(paper, model="paper")
    assert own.peak_ratio <= 1.0 + TOLERANCE
    replay = verify(paper)  # the full model's torques of the same timing
    assert abs(replay.peak_ratio - own.peak_ratio) > 0.01


def test_velocity_limits_hold_and_become_active() -> None:
    vel = 2.0  # [rad/s]
    tm = plan_timing(small_path(), torque_limit_N_m=LIMIT, velocity_limit_rad_per_s=vel, grid=GRID)
    t = np.linspace(0.0, tm.duration_s, 2000)
    dq = tm.cycle.joint_reference(t)[1]
    assert np.abs(dq).max() <= vel * (1.0 + TOLERANCE)  # held at the grid points, 0.05 % between
    assert np.abs(dq).max() >= vel * 0.99


def test_limits_too_low_to_hold_the_platform_name_the_segment_and_the_torque() -> None:
    with pytest.raises(InfeasibleTimingError) as err:
        plan_timing(small_path(), torque_limit_N_m=0.3, grid=4)
    assert err.value.segment == 0
    assert err.value.needed > 0.3
    assert err.value.name == "torque_limit_N_m" and err.value.value == [0.3, 0.3, 0.3]


limit_values = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.lists(st.floats(allow_nan=True, allow_infinity=True), min_size=0, max_size=5),
    st.text(max_size=3),
    st.booleans(),
)


@settings(max_examples=80, deadline=None)
@given(limit_values)
def test_any_limit_is_taken_or_refused_with_a_typed_error(value: Any) -> None:
    from delta_pin.timing.models import motor_limits

    try:
        arr = motor_limits("torque_limit_N_m", value, None, "N m")
    except InvalidParameterError as exc:
        assert exc.name == "torque_limit_N_m" and "one per motor" in exc.valid
    else:
        assert arr is not None and arr.shape == (3,)
        assert np.isfinite(arr).all() and (arr > 0).all()


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"model": "exact"}, "model"),
        ({"payload_kg": -1.0}, "payload_kg"),
        ({"grid": 1}, "grid"),
        ({"grid": 10**9}, "grid"),
        ({"grid": 2.5}, "grid"),
        ({"velocity_limit_rad_per_s": [1.0, 0.0, 1.0]}, "velocity_limit_rad_per_s"),
        # positive, but so low that the path's speed rounds to zero (found by hypothesis)
        ({"velocity_limit_rad_per_s": 1e-100}, "velocity_limit_rad_per_s"),
        ({"velocity_limit_rad_per_s": 1e-320}, "velocity_limit_rad_per_s"),
        ({"coulomb_N_m": float("nan")}, "coulomb_N_m"),
    ],
)
def test_bad_arguments_name_themselves(kwargs: dict[str, Any], name: str) -> None:
    with pytest.raises(InvalidParameterError) as err:
        plan_timing(small_path(), **kwargs)
    assert err.value.name == name


def test_a_timed_cycle_is_not_a_path() -> None:
    seg = Sampled((0.0, 0.1), ((0.0, 0.0, -0.65),) * 2, ((0.0, 0.0, 0.0),) * 2)
    timed = CartesianTrajectory((0.0, 0.0, -0.65), [seg])
    with pytest.raises(InvalidParameterError, match="sampled"):
        plan_timing(timed)


def test_without_toppra_the_error_names_the_extra(monkeypatch: pytest.MonkeyPatch) -> None:
    for name in [m for m in sys.modules if m == "toppra" or m.startswith("toppra.")]:
        monkeypatch.delitem(sys.modules, name)
    monkeypatch.setitem(sys.modules, "toppra", None)
    with pytest.raises(OptionalDependencyError) as err:
        plan_timing(small_path())
    assert err.value.hint == 'pip install "delta-pin[timing]"'


def test_the_default_path_scales_with_the_robot() -> None:
    import dataclasses

    from delta_pin import DeltaParameters, default_cycle

    paper = DeltaParameters.paper()
    big = dataclasses.replace(paper, L=1.2 * paper.L, l=1.2 * paper.l)
    tm = plan_timing("default", params=big, grid=6, torque_limit_N_m=20.0)
    scaled = default_cycle(big)
    assert tm.path.segments == scaled.segments  # the scaled default cycle's moves and rests
    assert tm.cycle.end == scaled.end and tm.params == big
    assert verify(tm).peak_ratio <= 1.0 + TOLERANCE  # on the bigger robot's own full model


@settings(max_examples=40, deadline=None)
@given(
    st.one_of(
        st.text(max_size=12),
        st.integers(),
        st.none(),
        st.lists(st.floats(), max_size=3),
        st.sampled_from(["defaults", "TEST", "cycle.csv", "x.toml", "/no/such.json"]),
    )
)
def test_any_path_is_taken_or_refused_with_a_typed_error(value: Any) -> None:
    from delta_pin.errors import DeltaError
    from delta_pin.timing import PATHS, geometric_path

    try:
        cycle = geometric_path(value)
    except DeltaError as exc:
        assert isinstance(exc, (InvalidParameterError, CycleFormatError))
    else:
        assert value in PATHS and isinstance(cycle, CartesianTrajectory)


@pytest.mark.slow
@settings(max_examples=8, deadline=None)
@given(
    st.tuples(*(st.floats(-0.12, 0.12) for _ in range(2)), st.floats(-0.72, -0.6)),
    st.tuples(*(st.floats(-0.12, 0.12) for _ in range(2)), st.floats(-0.72, -0.6)),
    st.floats(6.0, 30.0),
    st.booleans(),
)
def test_any_line_in_the_workspace_is_timed_within_the_limits(
    a: tuple[float, float, float], b: tuple[float, float, float], limit: float, load: bool
) -> None:
    from hypothesis import assume

    assume(float(np.linalg.norm(np.subtract(a, b))) > 0.01)
    path = CartesianTrajectory(a, [Move(b, 0.5, load, "go"), Rest(0.1)])
    tm = plan_timing(path, torque_limit_N_m=limit, grid=32, payload_kg=1.0)
    check = verify(tm)
    assert check.peak_ratio <= 1.0 + TOLERANCE
    # each switch of the active limit (from one motor's torque to another's, or accelerating
    # to braking) leaves one grid interval whose finer samples are inside: up to four a
    # move, 1 - 4 / 32 (at grid 16 a short move gave 0.744: hypothesis found it)
    assert check.active_fraction() >= 0.85
    assert tm.motion_s < uniform_scaling(tm, samples=41).motion_s
