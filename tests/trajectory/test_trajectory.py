"""Tests of delta_pin.trajectory: quintic moves (Eqs. 17-18), cycles, joint
references, the workspace check and cycle files."""

from __future__ import annotations

import json
import math
import re
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from pages import flat, section

from delta_pin import kinematics
from delta_pin.errors import (
    DefaultCycleError,
    DeltaError,
    InvalidInputError,
    InvalidParameterError,
    TrajectoryError,
    WorkspaceViolationError,
)
from delta_pin.robot.parameters import DeltaParameters
from delta_pin.trajectory import (
    DEFAULT_JOINT_MARGIN,
    DEFAULT_MARGIN,
    DEFAULT_MIN_MEASURE,
    CartesianTrajectory,
    CycleFormatError,
    Move,
    PickAndPlaceCycle,
    Rest,
    check_workspace,
    cycle_from_dict,
    default_cycle,
    load_cycle,
    quintic,
    quintic_point_to_point,
    save_cycle,
)

ROOT = Path(__file__).resolve().parents[2]
PACKAGE = ROOT / "delta_pin"
HOME = (0.0, 0.0, -0.62)


@pytest.fixture(scope="module")
def cycle() -> CartesianTrajectory:
    return default_cycle()


def _interior_times(traj: CartesianTrajectory, n: int = 400, pad: float = 1e-3) -> np.ndarray:
    """Times inside the moves, away from their ends (where the jerk jumps)."""
    out = [np.linspace(m.t_start + pad, m.t_end - pad, n) for m in traj.moves]
    return np.concatenate(out)


# --------------------------------------------------------------------------------------
# Quintic (Eqs. 17-18)


def test_quintic_end_conditions() -> None:
    r, r1, r2, _ = quintic(np.array([0.0, 1.0]))
    np.testing.assert_array_equal(r, [0.0, 1.0])
    np.testing.assert_allclose(r1, 0.0, atol=1e-15)
    np.testing.assert_allclose(r2, 0.0, atol=1e-15)
    assert float(quintic(0.5)[0]) == pytest.approx(0.5)
    # Peak speed 15/8 and peak acceleration 10 sqrt(3)/3 of the quintic blend.
    s = np.linspace(0.0, 1.0, 200001)
    _, r1, r2, _ = quintic(s)
    assert r1.max() == pytest.approx(15.0 / 8.0, rel=1e-9)
    assert r2.max() == pytest.approx(10.0 * math.sqrt(3.0) / 3.0, rel=1e-6)


def test_quintic_holds_outside_unit_interval() -> None:
    r, r1, r2, r3 = quintic(np.array([-0.5, 1.5]))
    np.testing.assert_array_equal(r, [0.0, 1.0])
    for d in (r1, r2, r3):
        np.testing.assert_array_equal(d, 0.0)


def test_quintic_derivatives_match_finite_differences() -> None:
    s = np.linspace(0.01, 0.99, 99)
    h = 1e-5
    r, r1, r2, r3 = quintic(s)
    rp, r1p, r2p, _ = quintic(s + h)
    rm, r1m, r2m, _ = quintic(s - h)
    np.testing.assert_allclose((rp - rm) / (2 * h), r1, rtol=1e-8, atol=1e-9)
    np.testing.assert_allclose((r1p - r1m) / (2 * h), r2, rtol=1e-8, atol=1e-8)
    np.testing.assert_allclose((r2p - r2m) / (2 * h), r3, rtol=1e-8, atol=1e-7)
    np.testing.assert_allclose((rp - 2 * r + rm) / h**2, r2, rtol=1e-4, atol=1e-4)


@given(st.floats(0.0, 1.0))
def test_quintic_symmetric_and_monotonic(s: float) -> None:
    r, r1, _, _ = quintic(s)
    r_mirror = quintic(1.0 - s)[0]
    assert float(r + r_mirror) == pytest.approx(1.0, abs=1e-15)
    assert 0.0 <= float(r) <= 1.0
    assert float(r1) >= 0.0


def test_point_to_point_eq17() -> None:
    xi, xf, tf = np.array([0.1, -0.2, -0.6]), np.array([-0.1, 0.05, -0.7]), 0.8
    t = np.linspace(0.0, tf, 81)
    x, dx, ddx = quintic_point_to_point(t, xi, xf, tf)
    s = t / tf
    r = 10 * s**3 - 15 * s**4 + 6 * s**5
    np.testing.assert_allclose(x, xi + r[:, None] * (xf - xi), atol=1e-15)
    np.testing.assert_allclose(x[0], xi)
    np.testing.assert_allclose(x[-1], xf)
    np.testing.assert_allclose(dx[[0, -1]], 0.0, atol=1e-15)
    np.testing.assert_allclose(ddx[[0, -1]], 0.0, atol=1e-14)
    h = 1e-6
    tm = t[1:-1]
    xp, dxp, _ = quintic_point_to_point(tm + h, xi, xf, tf)
    xm, dxm, _ = quintic_point_to_point(tm - h, xi, xf, tf)
    np.testing.assert_allclose((xp - xm) / (2 * h), dx[1:-1], rtol=1e-6, atol=1e-9)
    np.testing.assert_allclose((dxp - dxm) / (2 * h), ddx[1:-1], rtol=1e-6, atol=1e-7)
    # A scalar time gives (3,) arrays; times outside [0, t_f] hold the ends.
    x0, dx0, _ = quintic_point_to_point(-1.0, xi, xf, tf)
    assert x0.shape == (3,)
    np.testing.assert_array_equal(x0, xi)
    np.testing.assert_array_equal(dx0, 0.0)
    np.testing.assert_allclose(quintic_point_to_point(5.0, xi, xf, tf)[0], xf)


@pytest.mark.parametrize("tf", [0.0, -1.0, math.nan, math.inf])
def test_point_to_point_rejects_bad_duration(tf: float) -> None:
    with pytest.raises(InvalidParameterError, match="t_f"):
        quintic_point_to_point(0.1, [0, 0, -0.6], [0, 0, -0.7], tf)


def test_point_to_point_rejects_bad_points() -> None:
    with pytest.raises(InvalidInputError):
        quintic_point_to_point(0.1, [0, 0], [0, 0, -0.7], 1.0)
    with pytest.raises(InvalidInputError):
        quintic_point_to_point(0.1, [0, math.nan, -0.6], [0, 0, -0.7], 1.0)
    with pytest.raises(InvalidInputError):
        quintic_point_to_point([[0.1]], [0, 0, -0.6], [0, 0, -0.7], 1.0)


# --------------------------------------------------------------------------------------
# The cycle


def test_sample_shapes_and_holds(cycle: CartesianTrajectory) -> None:
    x, dx, ddx = cycle.sample(1.234)
    assert x.shape == dx.shape == ddx.shape == (3,)
    x, dx, ddx = cycle.sample(np.linspace(0, 1, 7))
    assert x.shape == dx.shape == ddx.shape == (7, 3)
    for t, point in ((-3.0, cycle.start), (0.0, cycle.start), (cycle.duration + 5.0, cycle.end)):
        x, dx, ddx = cycle.sample(t)
        np.testing.assert_allclose(x, point, atol=1e-15)
        np.testing.assert_array_equal(dx, 0.0)
        np.testing.assert_array_equal(ddx, 0.0)
    with pytest.raises(InvalidInputError):
        cycle.sample(math.nan)


def test_segment_ends_reach_their_targets(cycle: CartesianTrajectory) -> None:
    for seg in cycle.timeline:
        np.testing.assert_allclose(cycle.sample(seg.t_start)[0], seg.x_start, atol=1e-15)
        np.testing.assert_allclose(cycle.sample(seg.t_end)[0], seg.x_end, atol=1e-15)
        # Zero velocity and acceleration at every boundary, from both sides.
        for t in (seg.t_start, seg.t_end, np.nextafter(seg.t_end, 0.0)):
            _, dx, ddx = cycle.sample(t)
            np.testing.assert_allclose(dx, 0.0, atol=1e-12)
            np.testing.assert_allclose(ddx, 0.0, atol=1e-9)


def test_rests_hold_still(cycle: CartesianTrajectory) -> None:
    for seg in cycle.rests:
        t = np.linspace(seg.t_start, seg.t_end, 50)
        x, dx, ddx = cycle.sample(t)
        np.testing.assert_allclose(x, np.broadcast_to(seg.x_start, x.shape), atol=1e-15)
        np.testing.assert_array_equal(dx, 0.0)
        np.testing.assert_array_equal(ddx, 0.0)


def test_cycle_derivatives_match_finite_differences(cycle: CartesianTrajectory) -> None:
    t = _interior_times(cycle, 200)
    h = 1e-6
    x, dx, ddx = cycle.sample(t)
    xp, dxp, ddxp = cycle.sample(t + h)
    xm, dxm, ddxm = cycle.sample(t - h)
    scale_v = np.abs(dx).max()
    scale_a = np.abs(ddx).max()
    np.testing.assert_allclose((xp - xm) / (2 * h), dx, rtol=1e-6, atol=1e-6 * scale_v)
    np.testing.assert_allclose((dxp - dxm) / (2 * h), ddx, rtol=1e-6, atol=1e-6 * scale_a)
    jerk = cycle.jerk(t)
    np.testing.assert_allclose(
        (ddxp - ddxm) / (2 * h), jerk, rtol=1e-5, atol=1e-5 * np.abs(jerk).max()
    )
    assert cycle.jerk(0.3).shape == (3,)


def test_payload_flags(cycle: CartesianTrajectory) -> None:
    assert len(cycle.payload_intervals) == 1
    a, b = cycle.payload_intervals[0]
    assert a == pytest.approx(3.9)
    assert b == pytest.approx(8.4)
    t = np.array([0.0, a - 1e-6, a, a + 1e-6, 0.5 * (a + b), b - 1e-6, b, b + 1e-6, 9.8])
    expected = [False, False, True, True, True, True, False, False, False]
    np.testing.assert_array_equal(cycle.payload_active(t), expected)
    assert cycle.payload_active(4.0) is True
    assert cycle.payload_active(1.0) is False
    carried = [s.name for s in cycle.timeline if s.payload]
    assert carried == ["pick_lift", "above_place", "place_descent", "place"]


def test_payload_intervals_merge_and_split() -> None:
    traj = CartesianTrajectory(
        HOME,
        [
            Rest(1.0, payload=True),
            Move((0.05, 0.0, -0.62), 1.0, payload=True),
            Rest(1.0),
            Rest(0.5, payload=True),
        ],
    )
    assert traj.payload_intervals == [(0.0, 2.0), (3.0, 3.5)]
    # Past the end the last segment's flag holds (the load stays on the platform).
    assert traj.payload_active(10.0) is True
    assert traj.payload_active(2.5) is False


def test_named_poses(cycle: CartesianTrajectory) -> None:
    assert cycle.start == cycle.home == HOME
    assert cycle.pick == (-0.15, 0.0, -0.70)
    assert cycle.place == (0.15, 0.0, -0.70)
    assert cycle.poses["above_pick"] == (-0.15, 0.0, -0.62)
    assert cycle.end == HOME
    assert PickAndPlaceCycle is CartesianTrajectory
    bare = CartesianTrajectory(HOME, [Rest(1.0)])
    assert bare.pick is None and bare.place is None
    assert "segments" in repr(cycle)


# --------------------------------------------------------------------------------------
# The default cycle's documented constraints


def test_default_cycle_constraints(cycle: CartesianTrajectory) -> None:
    assert 6.0 <= cycle.duration <= 10.0
    assert cycle.duration == pytest.approx(9.8)
    assert cycle.pick is not None and cycle.place is not None
    assert np.linalg.norm(np.subtract(cycle.place, cycle.pick)) >= 0.2
    long_rests = [r for r in cycle.rests if r.duration >= 3.0]
    assert len(long_rests) >= 2
    assert {r.name for r in long_rests} >= {"pick", "place"}
    assert cycle.start == cycle.end  # a cycle returns home
    # Lifts: vertical moves away from pick and place, 0.05 - 0.1 m.
    by_name = {s.name: s for s in cycle.timeline}
    for name in ("pick_descent", "pick_lift", "place_descent", "place_lift"):
        seg = by_name[name]
        d = np.subtract(seg.x_end, seg.x_start)
        np.testing.assert_allclose(d[:2], 0.0, atol=1e-15)
        assert 0.05 <= abs(d[2]) <= 0.1
    # The pick and place rests sit at the pick and place points.
    assert by_name["pick"].x_start == cycle.pick
    assert by_name["place"].x_start == cycle.place
    assert not by_name["pick"].payload and by_name["place"].payload
    # Passes the workspace check (it ran at construction; run it again explicitly).
    check_workspace(cycle)


def test_default_cycle_points_reachable_with_margin(cycle: CartesianTrajectory) -> None:
    pts = np.array([cycle.start, cycle.pick, cycle.place, *[s.x_end for s in cycle.timeline]])
    assert np.all(kinematics.is_reachable(pts, margin=0.3, joint_margin=math.radians(10)))


def test_default_cycle_other_robot() -> None:
    with pytest.raises(DefaultCycleError) as info:  # a WorkspaceViolationError naming the robot
        default_cycle(DeltaParameters(q_max=math.radians(30.0)))
    assert isinstance(info.value, WorkspaceViolationError) and "L=0.3, l=0.624" in str(info.value)
    traj = default_cycle(DeltaParameters(q_max=math.radians(30.0)), check=False)
    assert traj.duration == pytest.approx(9.8)


# --------------------------------------------------------------------------------------
# Joint references


def test_joint_reference_fk_matches_cartesian(cycle: CartesianTrajectory) -> None:
    t = np.linspace(-0.5, cycle.duration + 0.5, 3001)
    x, dx, _ = cycle.sample(t)
    q, dq, ddq = cycle.joint_reference(t)
    assert q.shape == dq.shape == ddq.shape == (t.size, 3)
    np.testing.assert_allclose(kinematics.forward_kinematics(q), x, atol=1e-10, rtol=0)
    # dX = J dq with the analytic Jacobian.
    jac = kinematics.jacobian(q)
    np.testing.assert_allclose(np.einsum("nij,nj->ni", jac, dq), dx, atol=1e-12)
    q1, dq1, ddq1 = cycle.joint_reference(2.0)
    assert q1.shape == dq1.shape == ddq1.shape == (3,)


def test_joint_reference_matches_finite_differences(cycle: CartesianTrajectory) -> None:
    t = _interior_times(cycle, 200)
    h = 1e-6
    q, dq, ddq = cycle.joint_reference(t)
    qp, dqp, _ = cycle.joint_reference(t + h)
    qm, dqm, _ = cycle.joint_reference(t - h)
    np.testing.assert_allclose((qp - qm) / (2 * h), dq, rtol=1e-6, atol=1e-6 * np.abs(dq).max())
    np.testing.assert_allclose((dqp - dqm) / (2 * h), ddq, rtol=1e-6, atol=1e-6 * np.abs(ddq).max())


def test_joint_acceleration_consistent_with_eq11(cycle: CartesianTrajectory) -> None:
    """ddX = J ddq + dJ dq (paper Eq. 11)."""
    t = _interior_times(cycle, 50)
    _, _, ddx = cycle.sample(t)
    q, dq, ddq = cycle.joint_reference(t)
    jac = kinematics.jacobian(q)
    djac = kinematics.jacobian_derivative(q, dq)
    lhs = np.einsum("nij,nj->ni", jac, ddq) + np.einsum("nij,nj->ni", djac, dq)
    np.testing.assert_allclose(lhs, ddx, atol=1e-10)


def test_precompute_matches_pointwise(cycle: CartesianTrajectory) -> None:
    ref = cycle.precompute(1e-3, 10.0)
    assert len(ref) == 10001
    np.testing.assert_allclose(np.diff(ref.t), 1e-3, atol=1e-12)
    assert ref.t[-1] == pytest.approx(10.0)
    idx = np.array([0, 1234, 4000, 6543, 9800, 10000])
    q, dq, ddq = cycle.joint_reference(ref.t[idx])
    np.testing.assert_array_equal(ref.q[idx], q)
    np.testing.assert_array_equal(ref.dq[idx], dq)
    np.testing.assert_array_equal(ref.ddq[idx], ddq)
    np.testing.assert_array_equal(ref.payload, cycle.payload_active(ref.t))
    assert ref.index(4.0) == 4000
    assert ref.index(-1.0) == 0 and ref.index(99.0) == 10000
    default = cycle.precompute()
    assert default.t[-1] == pytest.approx(cycle.duration)
    with pytest.raises(InvalidParameterError, match="dt"):
        cycle.precompute(0.0)
    with pytest.raises(InvalidParameterError, match="t_end"):
        cycle.precompute(1e-3, -1.0)


@settings(max_examples=25, deadline=None)
@given(st.integers(0, 10_000), st.floats(0.2, 2.0))
def test_random_moves_joint_reference(seed: int, tf: float) -> None:
    a, b = kinematics.sample_workspace(2, seed=seed, margin=0.1, min_measure=0.2)
    traj = CartesianTrajectory(a, [Move(b, tf)], check=False)
    t = np.linspace(0.0, tf, 101)
    x, dx, _ = traj.sample(t)
    q, dq, _ = traj.joint_reference(t)
    np.testing.assert_allclose(kinematics.forward_kinematics(q), x, atol=1e-10, rtol=0)
    np.testing.assert_allclose(np.einsum("nij,nj->ni", kinematics.jacobian(q), dq), dx, atol=1e-11)


# --------------------------------------------------------------------------------------
# Workspace check


def _ok(x: np.ndarray) -> bool:
    """The documented default criterion, written independently of the module."""
    if not kinematics.is_reachable(x, margin=DEFAULT_MARGIN, joint_margin=DEFAULT_JOINT_MARGIN):
        return False
    m = kinematics.singularity_measures(kinematics.inverse_kinematics(x), x=x)
    return bool(m.serial.min() >= DEFAULT_MIN_MEASURE and m.parallel >= DEFAULT_MIN_MEASURE)


def _first_bad_time(traj: CartesianTrajectory, t0: float, t1: float) -> float:
    """Bisection for the first failing time of a move on [t0, t1] (t0 passes, t1 fails)."""
    assert _ok(traj.sample(t0)[0]) and not _ok(traj.sample(t1)[0])
    lo, hi = t0, t1
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if _ok(traj.sample(mid)[0]):
            lo = mid
        else:
            hi = mid
        if hi - lo < 1e-12:
            break
    return hi


def test_unreachable_target_reports_first_time() -> None:
    segments = [Rest(0.5), Move((0.0, 0.0, -1.0), 1.0), Rest(1.0)]
    with pytest.raises(WorkspaceViolationError) as info:
        CartesianTrajectory(HOME, segments)
    err = info.value
    traj = CartesianTrajectory(HOME, segments, check=False)
    # The straight descent leaves the workspace once; find the crossing independently.
    grid = np.linspace(0.5, 1.5, 100001)
    x = traj.sample(grid)[0]
    ok = np.array([_ok(p) for p in x[::100]])
    k = int(np.argmin(ok)) * 100
    expected = _first_bad_time(traj, float(grid[k - 100]), float(grid[k]))
    assert 0.5 < err.time < 1.5
    assert err.time == pytest.approx(expected, abs=1e-8)
    np.testing.assert_allclose(err.point, traj.sample(err.time)[0], atol=1e-15)
    assert not _ok(err.point)
    assert _ok(traj.sample(err.time - 1e-7)[0])
    assert isinstance(err, TrajectoryError) and isinstance(err, DeltaError)
    assert err.reason and f"{err.time:.4f}" in str(err)
    # The analytic view: along z only, r(s) = (z* - z0) / (z1 - z0) for the crossing z*.
    s = (err.time - 0.5) / 1.0
    r = 10 * s**3 - 15 * s**4 + 6 * s**5
    assert err.point[2] == pytest.approx(-0.62 + r * (-1.0 + 0.62), abs=1e-12)


def test_first_of_two_violations_is_reported() -> None:
    segments = [
        Move((0.0, 0.0, -0.70), 0.5),
        Move((0.9, 0.0, -0.70), 1.0),  # far out sideways: first violation
        Move((0.0, 0.0, -0.70), 1.0),
        Move((0.0, 0.0, -1.2), 1.0),  # straight down out of reach: second one
    ]
    with pytest.raises(WorkspaceViolationError) as info:
        CartesianTrajectory(HOME, segments)
    assert 0.5 < info.value.time < 1.5
    traj = CartesianTrajectory(HOME, segments, check=False)
    t = np.linspace(0.0, info.value.time, 2001)[:-1]
    assert all(_ok(p) for p in traj.sample(t)[0])


def test_violation_at_start() -> None:
    with pytest.raises(WorkspaceViolationError) as info:
        CartesianTrajectory((0.0, 0.0, 0.1), [Rest(1.0)])
    assert info.value.time == 0.0
    assert "below the base" in info.value.reason


def test_check_reasons(cycle: CartesianTrajectory) -> None:
    with pytest.raises(WorkspaceViolationError, match="reachability"):
        check_workspace(cycle, margin=0.7)
    with pytest.raises(WorkspaceViolationError, match="joint 1"):
        check_workspace(cycle, DeltaParameters(q_max=math.radians(45.0)))
    with pytest.raises(WorkspaceViolationError, match="singularity"):
        check_workspace(cycle, min_measure=0.8)
    with pytest.raises(InvalidParameterError, match="dt"):
        check_workspace(cycle, dt=0.0)


def test_check_opt_out() -> None:
    traj = CartesianTrajectory(HOME, [Move((0.0, 0.0, -1.0), 1.0)], check=False)
    with pytest.raises(WorkspaceViolationError):
        check_workspace(traj)


# --------------------------------------------------------------------------------------
# Construction errors


def test_segment_validation() -> None:
    with pytest.raises(CycleFormatError, match="duration"):
        Rest(0.0)
    with pytest.raises(CycleFormatError, match="to"):
        Move((0.0, 0.0), 1.0)
    with pytest.raises(CycleFormatError, match="finite"):
        Move((0.0, math.nan, -0.6), 1.0)
    with pytest.raises(CycleFormatError, match="payload"):
        Rest(1.0, payload="yes")  # type: ignore[arg-type]
    with pytest.raises(CycleFormatError, match="segments"):
        CartesianTrajectory(HOME, [])
    with pytest.raises(CycleFormatError) as info:
        CartesianTrajectory(HOME, [Rest(1.0), "rest"])  # type: ignore[list-item]
    assert info.value.segment == 1
    with pytest.raises(CycleFormatError) as info:
        CartesianTrajectory(HOME, [Rest(1.0, name="a"), Rest(1.0, name="a")])
    assert (info.value.segment, info.value.field) == (1, "name")
    with pytest.raises(CycleFormatError, match="start"):
        CartesianTrajectory((0.0, 0.0, -0.6, 1.0), [Rest(1.0)])
    assert Move([0, 0, -0.6], 1).to == (0.0, 0.0, -0.6)  # type: ignore[arg-type]


# --------------------------------------------------------------------------------------
# Files


@pytest.mark.parametrize("suffix", [".toml", ".json"])
def test_round_trip(tmp_path: Path, cycle: CartesianTrajectory, suffix: str) -> None:
    path = save_cycle(cycle, tmp_path / f"cycle{suffix}")
    loaded = load_cycle(path)
    assert loaded.to_dict() == cycle.to_dict()
    assert loaded.segments == cycle.segments
    t = np.linspace(0, cycle.duration, 777)
    np.testing.assert_array_equal(loaded.sample(t)[0], cycle.sample(t)[0])
    assert loaded.payload_intervals == cycle.payload_intervals


def test_round_trip_odd_values(tmp_path: Path) -> None:
    traj = CartesianTrajectory(
        (1e-5, -0.0, -0.6),
        [Move((0.01, 1 / 3, -0.65), 0.7), Rest(2, payload=True)],
        name='quo"ted \\ name',
        check=False,
    )
    for suffix in (".toml", ".json"):
        loaded = load_cycle(save_cycle(traj, tmp_path / f"c{suffix}"), check=False)
        assert loaded.to_dict() == traj.to_dict()
        assert loaded.name == traj.name


def test_default_cycle_is_the_packaged_file() -> None:
    """default_cycle() is the data file; the file's comments state its times truly."""
    path = PACKAGE / "trajectory" / "default_cycle.toml"
    cycle = default_cycle()
    assert load_cycle(path).to_dict() == cycle.to_dict()
    text = path.read_text()
    stated = re.findall(r"^\[\[segments\]\] +# t = ([\d.]+) - ([\d.]+) s", text, re.MULTILINE)
    assert [(float(a), float(b)) for a, b in stated] == [
        (round(s.t_start, 6), round(s.t_end, 6)) for s in cycle.timeline
    ]
    (carried,) = cycle.payload_intervals
    assert f"t in [{carried[0]:.1f}, {carried[1]:.1f}) s" in text
    assert f"Total duration {cycle.duration:.1f} s" in text


def test_the_pages_sentences_about_the_default_cycle_are_the_data() -> None:
    """docs/reproducing.md's figures around the cycle's table (written by scripts/tables.py):
    the peak speed, acceleration and joints' range, the distances."""
    cycle = default_cycle()
    # The sentence under the table: peak speed, acceleration and the joints' range.
    x, dx, ddx = cycle.sample(cycle.time_grid(1e-4))
    q = kinematics.inverse_kinematics(x)
    speed = np.linalg.norm(dx, axis=1).max()
    accel = np.linalg.norm(ddx, axis=1).max()
    lo, hi = np.degrees(q.min()), np.degrees(q.max())
    stated = f"Peak speed {speed:.2f} m/s, acceleration {accel:.1f} m/s^2; joints between "
    prose = flat(section("reproducing.md", "The default cycle and the scenarios"))
    assert stated + f"{lo:.0f} and {hi:.0f} degrees." in prose
    apart = math.dist(cycle.pick, cycle.place)  # type: ignore[arg-type]
    lift = cycle.home[2] - cycle.pick[2]  # type: ignore[index]
    assert f"{apart:.2f} m apart, with {lift:.2f} m lifts" in prose


GOOD_MOVE = '[[segments]]\ntype = "move"\nto = [0.0, 0.0, -0.65]\nduration = 1.0\n'

# (TOML text, segment index or None, field or None, fragment of the message)
BAD_TOML = [
    ("start = [0.0, 0.0, -0.62]\nspeed = 2\n" + GOOD_MOVE, None, "speed", "unknown"),
    (GOOD_MOVE, None, "start", "missing"),
    ("start = [0.0, 0.0, -0.62]\n", None, "segments", "missing"),
    ("start = [0.0, 0.0, -0.62]\nsegments = []\n", None, "segments", "at least one"),
    ("start = [0.0, 0.0]\n" + GOOD_MOVE, None, "start", "3 coordinates"),
    ("start = [0.0, nan, -0.62]\n" + GOOD_MOVE, None, "start", "finite"),
    ('start = "home"\n' + GOOD_MOVE, None, "start", "list"),
    ("name = 3\nstart = [0.0, 0.0, -0.62]\n" + GOOD_MOVE, None, "name", "string"),
    (
        "start = [0.0, 0.0, -0.62]\n" + GOOD_MOVE + '[[segments]]\ntype = "rest"\nduration = 1\n'
        "speed = 3\n",
        1,
        "speed",
        "unknown",
    ),
    ("start = [0.0, 0.0, -0.62]\n[[segments]]\nduration = 1.0\n", 0, "type", "missing"),
    ('start = [0.0, 0.0, -0.62]\n[[segments]]\ntype = "jump"\nduration = 1.0\n', 0, "type", "move"),
    (
        'start = [0.0, 0.0, -0.62]\n[[segments]]\ntype = "move"\nduration = 1.0\n',
        0,
        "to",
        "missing",
    ),
    (
        "start = [0.0, 0.0, -0.62]\n" + GOOD_MOVE + '[[segments]]\ntype = "rest"\n',
        1,
        "duration",
        "missing",
    ),
    (
        "start = [0.0, 0.0, -0.62]\n" + GOOD_MOVE.replace("1.0\n", "0.0\n"),
        0,
        "duration",
        "> 0",
    ),
    (
        "start = [0.0, 0.0, -0.62]\n" + GOOD_MOVE.replace("1.0\n", "-2\n"),
        0,
        "duration",
        "> 0",
    ),
    (
        "start = [0.0, 0.0, -0.62]\n" + GOOD_MOVE.replace("1.0\n", "nan\n"),
        0,
        "duration",
        "finite",
    ),
    (
        "start = [0.0, 0.0, -0.62]\n" + GOOD_MOVE.replace("1.0\n", '"1 s"\n'),
        0,
        "duration",
        "number",
    ),
    (
        "start = [0.0, 0.0, -0.62]\n" + GOOD_MOVE.replace("[0.0, 0.0, -0.65]", "[0.0, -0.65]"),
        0,
        "to",
        "3 coordinates",
    ),
    (
        "start = [0.0, 0.0, -0.62]\n" + GOOD_MOVE.replace("[0.0, 0.0, -0.65]", "[0.0, nan, -0.65]"),
        0,
        "to",
        "finite",
    ),
    (
        "start = [0.0, 0.0, -0.62]\n" + GOOD_MOVE.replace("[0.0, 0.0, -0.65]", '[0.0, "a", -0.6]'),
        0,
        "to",
        "number",
    ),
    (
        "start = [0.0, 0.0, -0.62]\n" + GOOD_MOVE + 'payload = "yes"\n',
        0,
        "payload",
        "true or false",
    ),
    (
        'start = [0.0, 0.0, -0.62]\n[[segments]]\ntype = "rest"\nduration = 1\nto = [0, 0, -0.6]\n',
        0,
        "to",
        "unknown",
    ),
    (
        "start = [0.0, 0.0, -0.62]\n" + GOOD_MOVE + 'name = "a"\n' + GOOD_MOVE + 'name = "a"\n',
        1,
        "name",
        "duplicate",
    ),
    ("start = [0.0, 0.0, -0.62]\n" + GOOD_MOVE + 'name = "start"\n', 0, "name", "reserved"),
    ("start = [0.0, 0.0, -0.62]\n" + GOOD_MOVE + 'name = ""\n', 0, "name", "non-empty"),
]


@pytest.mark.parametrize(("text", "segment", "field", "fragment"), BAD_TOML)
def test_malformed_toml(
    tmp_path: Path, text: str, segment: int | None, field: str | None, fragment: str
) -> None:
    path = tmp_path / "bad.toml"
    path.write_text(text)
    with pytest.raises(CycleFormatError) as info:
        load_cycle(path)
    err = info.value
    assert isinstance(err, TrajectoryError)
    assert (err.segment, err.field) == (segment, field)
    assert err.path == str(path)
    msg = str(err)
    assert str(path) in msg and fragment in msg
    if field is not None:
        assert field in msg
    if segment is not None:
        assert f"segments[{segment}]" in msg


def test_malformed_json(tmp_path: Path) -> None:
    good = {"start": [0, 0, -0.62], "segments": [{"type": "rest", "duration": 1}]}
    path = tmp_path / "c.json"
    cases: list[tuple[object, int | None, str | None]] = [
        ({**good, "start": [0, 0, float("nan")]}, None, "start"),
        ({**good, "segments": [{"type": "rest", "duration": float("nan")}]}, 0, "duration"),
        ({**good, "segments": [{"type": "rest", "duration": 1}, "rest"]}, 1, None),
        ({**good, "segments": {"type": "rest"}}, None, "segments"),
        ([good], None, None),
        ({**good, "segments": [{"type": "move", "to": [0, 0, -0.6, 0], "duration": 1}]}, 0, "to"),
        ({**good, "segments": [{"type": "rest", "duration": True}]}, 0, "duration"),
    ]
    for data, segment, field in cases:
        path.write_text(json.dumps(data))
        with pytest.raises(CycleFormatError) as info:
            load_cycle(path)
        assert (info.value.segment, info.value.field) == (segment, field), data
        assert "c.json" in str(info.value)
    path.write_text(json.dumps(good))
    assert load_cycle(path).duration == 1.0


def test_unreadable_files(tmp_path: Path) -> None:
    bad_toml = tmp_path / "x.toml"
    bad_toml.write_text("start = [0, 0,\n")
    with pytest.raises(CycleFormatError, match="invalid TOML"):
        load_cycle(bad_toml)
    bad_json = tmp_path / "x.json"
    bad_json.write_text('{"start": [0, 0, -0.6], }')
    with pytest.raises(CycleFormatError, match="invalid JSON at line 1"):
        load_cycle(bad_json)
    with pytest.raises(CycleFormatError, match="unsupported"):
        load_cycle(tmp_path / "x.yaml")
    with pytest.raises(CycleFormatError, match="cannot read"):
        load_cycle(tmp_path / "missing.toml")
    with pytest.raises(CycleFormatError, match="unsupported"):
        save_cycle(default_cycle(), tmp_path / "x.txt")


def test_file_workspace_violation(tmp_path: Path) -> None:
    path = tmp_path / "far.toml"
    path.write_text("start = [0.0, 0.0, -0.62]\n" + GOOD_MOVE.replace("-0.65", "-1.1"))
    with pytest.raises(WorkspaceViolationError):
        load_cycle(path)
    assert load_cycle(path, check=False).duration == 1.0


def test_cycle_from_dict_direct() -> None:
    traj = cycle_from_dict({"start": [0, 0, -0.62], "segments": [{"type": "rest", "duration": 2}]})
    assert traj.duration == 2.0
    with pytest.raises(CycleFormatError) as info:
        cycle_from_dict({"start": [0, 0, -0.62], "segments": [{"type": "rest", "duration": 0}]})
    assert info.value.path is None and "segments[0].duration" in str(info.value)


def test_segment_boundaries_are_not_shifted_by_rounding() -> None:
    """0.2 + 0.2 + 0.2 s is 0.6000000000000001 in floats: the switch must still happen at
    the sample t = 0.6 s, not one sample later."""
    traj = CartesianTrajectory(
        [0.0, 0.0, -0.62],
        [
            Move((0.0, 0.0, -0.65), 0.2),
            Move((0.0, 0.0, -0.62), 0.2),
            Rest(0.2),
            Rest(0.3, payload=True),
        ],
    )
    assert traj.payload_active(0.6) and not traj.payload_active(0.6 - 1e-6)
    ref = traj.precompute(1e-3)
    assert ref.t[int(np.argmax(ref.payload))] == pytest.approx(0.6)
