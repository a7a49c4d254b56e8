"""The default cycle scales with the robot (issue 17, item 3): every position of the packaged
file times s = workspace_scale(params) = (L + l) / 0.924, durations kept. The paper's robot
gets today's cycle bit for bit; other sizes stay inside their workspace at every 1 ms
sample, or the cycle is refused with a DefaultCycleError naming the robot."""

from __future__ import annotations

import math
import sys
from dataclasses import fields
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from delta_pin import kinematics
from delta_pin.errors import DefaultCycleError, InvalidParameterError, WorkspaceViolationError
from delta_pin.robot import named_poses
from delta_pin.robot.parameters import BOUNDS, DeltaParameters, workspace_scale
from delta_pin.trajectory import (
    DEFAULT_JOINT_MARGIN,
    DEFAULT_MARGIN,
    DEFAULT_MIN_MEASURE,
    CartesianTrajectory,
    Move,
    SampledReference,
    check_workspace,
    cycle_from_dict,
    default_cycle,
)
from delta_pin.trajectory.cycle import DEFAULT_CYCLE_FILE

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - Python 3.10
    import tomli as tomllib

DT = 1e-3  # [s], the sampling of every check here
ARRAYS = ("t", "x", "dx", "ddx", "q", "dq", "ddq", "payload")

#: Robots of other sizes. FlexPicker-sized: the geometry of an ABB IRB 360 CAD model as a
#: public Isaac Sim articulation reads it (motor axes at 175 mm from the centre, elbows at
#: 682 mm at home: a 508 mm arm; 1046 mm rods; ball joints 76 mm from the plate's centre),
#: a long-reach (1600 mm working diameter) size. ABB's datasheets give the working range,
#: not the link lengths. Small: a desktop delta with 62 mm arms and 150 mm rods.
ROBOTS = {
    "flexpicker": DeltaParameters(Rb=0.175, L=0.508, l=1.046, Rp=0.076),
    "L0.2-l0.45": DeltaParameters(L=0.2, l=0.45),
    "small": DeltaParameters(Rb=0.03, L=0.062, l=0.15, Rp=0.013),
    "half paper": DeltaParameters(Rb=0.06335, L=0.15, l=0.312, Rp=0.02485),
}


def _packaged_as_written(params: DeltaParameters | None = None) -> CartesianTrajectory:
    """The packaged file loaded as an ordinary cycle file (today's default_cycle route)."""
    from importlib import resources

    text = resources.files("delta_pin.trajectory").joinpath(DEFAULT_CYCLE_FILE).read_text()
    return cycle_from_dict(tomllib.loads(text), params)


def _bits(ref: SampledReference) -> dict[str, bytes]:
    return {k: np.asarray(getattr(ref, k)).tobytes() for k in ARRAYS}


def _inside(traj: CartesianTrajectory, p: DeltaParameters) -> SampledReference:
    """The cycle sampled every 1 ms, checked point by point against the robot: the inverse
    kinematics solves every sample, the angles keep the check's joint margin, every chain
    its reachability margin, both singularity measures their bound, and the forward
    kinematics returns the point (the robot's assembly mode)."""
    ref = traj.precompute(DT)  # raises UnreachablePoseError on a sample out of reach
    assert np.isfinite(ref.q).all() and np.isfinite(ref.dq).all() and np.isfinite(ref.ddq).all()
    assert (ref.q >= p.q_min + DEFAULT_JOINT_MARGIN).all()
    assert (ref.q <= p.q_max - DEFAULT_JOINT_MARGIN).all()
    assert (ref.x[:, 2] < 0.0).all()
    assert kinematics.reachability(ref.x, p).max() <= -DEFAULT_MARGIN
    assert np.asarray(
        kinematics.is_reachable(ref.x, p, margin=DEFAULT_MARGIN, joint_margin=DEFAULT_JOINT_MARGIN)
    ).all()
    m = kinematics.singularity_measures(ref.q, p, x=ref.x)
    assert m.serial.min() >= DEFAULT_MIN_MEASURE and m.parallel.min() >= DEFAULT_MIN_MEASURE
    back = kinematics.forward_kinematics(ref.q, p)
    assert np.abs(back - ref.x).max() <= 1e-9 * p.size
    check_workspace(traj)  # the package's own check, again
    return ref


# --------------------------------------------------------------------------------------
# The paper's robot: today's cycle, to the bit


def test_paper_robot_gets_todays_cycle_bit_for_bit() -> None:
    assert workspace_scale() == 1.0 and workspace_scale(DeltaParameters()) == 1.0
    today = _packaged_as_written()
    expected = _bits(today.precompute(DT))
    for params in (None, DeltaParameters(), DeltaParameters.paper()):
        traj = default_cycle(params)
        assert traj.to_dict() == today.to_dict()
        assert _bits(traj.precompute(DT)) == expected
        assert traj.jerk(traj.time_grid(DT)).tobytes() == today.jerk(today.time_grid(DT)).tobytes()
    d = default_cycle().to_dict()  # today's numbers, literally
    assert d["start"] == [0.0, 0.0, -0.62]
    assert [s.get("to") for s in d["segments"]] == [
        [-0.15, 0.0, -0.62],
        [-0.15, 0.0, -0.70],
        None,
        [-0.15, 0.0, -0.62],
        [0.15, 0.0, -0.62],
        [0.15, 0.0, -0.70],
        None,
        [0.15, 0.0, -0.62],
        [0.0, 0.0, -0.62],
        None,
    ]
    durations = [0.5, 0.4, 3.0, 0.4, 0.7, 0.4, 3.0, 0.4, 0.5, 0.5]
    assert [s["duration"] for s in d["segments"]] == durations
    assert "Scaled" not in d["description"]


def test_paper_lengths_with_other_fields_are_not_scaled() -> None:
    """s depends on L and l only: masses or a joint range leave the positions as written."""
    p = DeltaParameters(m_p=0.5, q_min=-0.5, Rb=0.12)
    assert workspace_scale(p) == 1.0
    assert default_cycle(p).to_dict() == _packaged_as_written().to_dict()


# --------------------------------------------------------------------------------------
# Other sizes: inside the workspace at every 1 ms sample


@pytest.mark.parametrize("name", sorted(ROBOTS))
def test_scaled_cycle_stays_in_the_workspace(name: str) -> None:
    p = ROBOTS[name]
    s = workspace_scale(p)
    assert s != 1.0
    traj = default_cycle(p)
    _inside(traj, p)
    paper = default_cycle()
    # every position is the paper's times s, exactly; the time line and flags are the paper's
    assert traj.start == tuple(s * v for v in paper.start)
    for seg, ref in zip(traj.segments, paper.segments, strict=True):
        assert type(seg) is type(ref)
        assert (seg.duration, seg.payload, seg.name) == (ref.duration, ref.payload, ref.name)
        if isinstance(seg, Move) and isinstance(ref, Move):
            assert seg.to == tuple(s * v for v in ref.to)
    assert [(a.t_start, a.t_end) for a in traj.timeline] == [
        (b.t_start, b.t_end) for b in paper.timeline
    ]
    assert traj.payload_intervals == paper.payload_intervals
    # the pick and place are the robot's named poses
    poses = named_poses(p)
    assert np.array_equal(poses["pick"], traj.pick) and np.array_equal(poses["place"], traj.place)
    assert traj.name == paper.name
    assert traj.description is not None and f"s = {s:.6g}" in traj.description


@pytest.mark.parametrize("name", sorted(ROBOTS))
def test_scaled_speeds_and_accelerations_are_the_papers_times_s(name: str) -> None:
    """Durations kept: the velocity and acceleration profiles keep their shape, times s."""
    p = ROBOTS[name]
    s = workspace_scale(p)
    ref, paper = default_cycle(p).precompute(DT), default_cycle().precompute(DT)
    for k in ("x", "dx", "ddx"):
        np.testing.assert_allclose(getattr(ref, k), s * getattr(paper, k), rtol=1e-12, atol=1e-15)
    assert np.array_equal(ref.payload, paper.payload)


def test_the_issue_robot_needed_the_scaling() -> None:
    """L = 0.2, l = 0.45: the paper's positions as written leave its workspace at t = 0.23 s
    (the issue's report); scaled, the pick is at z = 0.70 * 0.65 / 0.924 = 0.492 m down."""
    p = ROBOTS["L0.2-l0.45"]
    with pytest.raises(WorkspaceViolationError) as info:
        _packaged_as_written(p)
    assert info.value.time == pytest.approx(0.23, abs=0.005)
    pick = default_cycle(p).pick
    assert pick is not None and pick[2] == pytest.approx(-0.70 * 0.65 / 0.924, rel=1e-15)


@settings(max_examples=25, deadline=None)
@given(k=st.floats(0.025, 150.0))
def test_similar_robots_get_the_papers_joint_motion(k: float) -> None:
    """A robot with every length times k is the paper's, scaled: s = k (to rounding) and the
    joint references are the paper's, whatever k (the timing stays as feasible)."""
    base = DeltaParameters()
    lengths = {f: k * getattr(base, f) for f in ("L", "l", "Rb", "Rp")}
    p = DeltaParameters(**lengths, I_arm=max(base.I_arm, 1.01 * base.m_a * (lengths["L"] / 2) ** 2))
    assert workspace_scale(p) == pytest.approx(k, rel=1e-15)
    ref, paper = _inside(default_cycle(p), p), default_cycle().precompute(DT)
    np.testing.assert_allclose(ref.q, paper.q, rtol=0, atol=1e-12)
    np.testing.assert_allclose(ref.dq, paper.dq, rtol=0, atol=1e-11)
    np.testing.assert_allclose(ref.ddq, paper.ddq, rtol=0, atol=1e-9)


@st.composite
def _usual_robots(draw: st.DrawFn) -> DeltaParameters:
    """Robots of the usual proportions at any size: l / L in [1.3, 3.5], Rb - Rp in
    [0, 0.8] L, Rp in [0.05, 0.4] L, L in [0.01, 20] m, the default joint range."""
    L = draw(st.floats(math.log(0.01), math.log(20.0)).map(math.exp))
    l, d, Rp = (L * draw(st.floats(a, b)) for a, b in ((1.3, 3.5), (0.0, 0.8), (0.05, 0.4)))  # noqa: E741
    try:
        return DeltaParameters(L=L, l=l, Rb=d + Rp, Rp=Rp, I_arm=max(0.0213, 0.073 * L * L))
    except InvalidParameterError:  # l <= L + Rb - Rp: no home pose
        assume(False)
        raise AssertionError("unreachable") from None


@settings(max_examples=40, deadline=None)
@given(p=_usual_robots())
def test_robots_of_usual_proportions_always_fit(p: DeltaParameters) -> None:
    _inside(default_cycle(p), p)


# --------------------------------------------------------------------------------------
# Any valid robot: inside its workspace, or a typed error naming it


def _log_uniform(name: str) -> st.SearchStrategy[float]:
    lo, hi, _ = BOUNDS[name]
    return st.floats(math.log(lo), math.log(hi)).map(math.exp)


@st.composite
def _robots(draw: st.DrawFn) -> DeltaParameters:
    """Valid robots over the bounds: lengths log-uniform, l from the ratio
    |Rb + L - Rp| / l in (0, 1) the home pose needs, any joint range."""
    L, Rb, Rp = draw(_log_uniform("L")), draw(_log_uniform("Rb")), draw(_log_uniform("Rp"))
    ratio = draw(st.floats(0.01, 0.9999))
    reach = abs(Rb + L - Rp)
    l = reach / ratio if reach > 0.0 else draw(_log_uniform("l"))  # noqa: E741
    q_min = draw(st.floats(-math.pi, 0.0, exclude_max=True))
    q_max = draw(st.floats(0.0, math.pi, exclude_min=True))
    try:
        return DeltaParameters(
            L=L, l=l, Rb=Rb, Rp=Rp, q_min=q_min, q_max=q_max, I_arm=max(0.0213, 0.073 * L * L)
        )
    except InvalidParameterError:
        assume(False)
        raise AssertionError("unreachable") from None


@settings(max_examples=80, deadline=None, suppress_health_check=[HealthCheck.filter_too_much])
@given(p=_robots())
def test_any_valid_robot_gets_a_cycle_in_its_workspace_or_a_typed_error(
    p: DeltaParameters,
) -> None:
    s = workspace_scale(p)
    assert 0.0 < s < math.inf
    try:
        traj = default_cycle(p)
    except DefaultCycleError as exc:
        assert isinstance(exc, WorkspaceViolationError)
        assert exc.params is p and exc.scale == s
        text = str(exc)
        for f in ("L", "l", "Rb", "Rp"):
            assert f"{f}={getattr(p, f):g}" in text
        assert f"s={s:.6g}" in text and exc.reason in text
        unchecked = default_cycle(p, check=False)  # the same cycle, refused by the check
        with pytest.raises(WorkspaceViolationError):
            check_workspace(unchecked)
        return
    _inside(traj, p)


def test_a_cycle_that_does_not_fit_is_refused_naming_the_robot() -> None:
    p = DeltaParameters(L=0.2, l=0.45, q_max=math.radians(30.0))
    with pytest.raises(DefaultCycleError) as info:
        default_cycle(p)
    err = info.value
    assert err.params is p and err.scale == workspace_scale(p)
    assert "L=0.2, l=0.45, Rb=0.1267, Rp=0.0497 m, joints in [-45, 30] deg" in str(err)
    assert "joint range" in err.reason and 0.0 < err.time < 1.0
    traj = default_cycle(p, check=False)  # asked for: no check, the scaled cycle
    assert traj.duration == default_cycle().duration


def test_only_the_arm_and_forearm_lengths_set_the_scale() -> None:
    """workspace_scale reads L and l only: every other field at either bound leaves it 1."""
    for f in fields(DeltaParameters):
        if f.name in ("L", "l", "L_c"):
            continue
        lo, hi, _ = BOUNDS[f.name]
        value = getattr(DeltaParameters(), f.name)
        for other in (lo, hi):
            try:
                p = DeltaParameters().replace(**{f.name: other})
            except InvalidParameterError:
                continue
            assert workspace_scale(p) == 1.0, (f.name, value, other)


#: The robots of docs/trajectory.md's table, by the name it shows.
TABLE_ROBOTS = {
    "paper": DeltaParameters(),
    "FlexPicker-sized": ROBOTS["flexpicker"],
    "L = 0.2, l = 0.45": ROBOTS["L0.2-l0.45"],
    "small": ROBOTS["small"],
}


def scaling_figures(p: DeltaParameters) -> dict[str, Any]:
    """The scaled default cycle of robot ``p``, sampled every 1 ms: s, the pick, the peak
    platform speed and joint rate, the joints' range (scripts/agreements.py writes these to
    docs/results/agreements.json, which docs/trajectory.md's table is written from)."""
    traj = default_cycle(p)
    ref = traj.precompute(DT)
    assert traj.pick is not None
    return {
        "lengths_L_l_Rb_Rp_m": [p.L, p.l, p.Rb, p.Rp],
        "scale": workspace_scale(p),
        "pick_m": [float(v) for v in traj.pick],
        "peak_speed_m_s": float(np.linalg.norm(ref.dx, axis=1).max()),
        "peak_joint_rate_rad_s": float(np.abs(ref.dq).max()),
        "joints_min_max_deg": [float(np.degrees(ref.q.min())), float(np.degrees(ref.q.max()))],
    }


def test_the_docs_table_is_measured() -> None:
    """docs/results/agreements.json's figures, which docs/trajectory.md's table shows, are the
    scaled cycles' sampled at 1 ms now (scripts/tables.py --check covers the table itself)."""
    import json

    path = Path(__file__).resolve().parents[2] / "docs" / "results" / "agreements.json"
    written = json.loads(path.read_text())["cycle_scaling"]
    assert list(written) == list(TABLE_ROBOTS)
    for name, p in TABLE_ROBOTS.items():
        now = scaling_figures(p)
        for key, value in now.items():
            np.testing.assert_allclose(written[name][key], value, rtol=1e-9, err_msg=key)
