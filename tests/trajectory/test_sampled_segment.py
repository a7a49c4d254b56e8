"""The sampled segment of the cycle format: its cubic Hermite pieces, its file round trip,
its validation and its speed scaling (what a planned timing is written as)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from delta_pin.errors import CycleFormatError
from delta_pin.sim.config import scaled_cycle
from delta_pin.trajectory import (
    CartesianTrajectory,
    Rest,
    Sampled,
    cycle_from_dict,
    load_cycle,
    save_cycle,
)

START = (-0.1, 0.0, -0.65)
U = np.array([1.0, 0.0, 0.0])


def bang_bang(n: int = 8, length: float = 0.2, acc: float = 20.0) -> Sampled:
    """A straight move of constant acceleration +acc then -acc [m/s^2], sampled at n
    uneven times per half: the motion a time-optimal timing has between grid points."""
    t_half = float(np.sqrt(length / acc))
    half = np.sort(np.concatenate([[0.0, t_half], np.linspace(0, t_half, n)[1:-1] ** 1.1]))
    half = t_half * half / half[-1]
    t = np.concatenate([half, 2 * t_half - half[::-1][1:]])
    s = np.where(t <= t_half, 0.5 * acc * t**2, length - 0.5 * acc * (2 * t_half - t) ** 2)
    v = np.where(t <= t_half, acc * t, acc * (2 * t_half - t))
    x = np.array(START) + s[:, None] * U
    return Sampled(tuple(t), tuple(map(tuple, x)), tuple(map(tuple, v[:, None] * U)), True, "go")


def exact(t: np.ndarray, seg: Sampled, acc: float = 20.0, length: float = 0.2) -> np.ndarray:
    t_half = seg.duration / 2
    return np.where(t <= t_half, 0.5 * acc * t**2, length - 0.5 * acc * (2 * t_half - t) ** 2)


def test_hermite_pieces_reproduce_a_motion_of_piecewise_constant_acceleration() -> None:
    seg = bang_bang()
    traj = CartesianTrajectory(START, [seg, Rest(0.1)])
    t = np.linspace(0.0, seg.duration, 997)
    x, dx, ddx = traj.sample(t)
    np.testing.assert_allclose(x[:, 0] - START[0], exact(t, seg), atol=1e-13)
    half = t < seg.duration / 2 - 1e-9
    np.testing.assert_allclose(ddx[half, 0], 20.0, rtol=1e-9)
    late = (t > seg.duration / 2 + 1e-9) & (t < seg.duration)  # at its end the rest applies
    np.testing.assert_allclose(ddx[late, 0], -20.0, rtol=1e-9)
    np.testing.assert_allclose(dx[:, 1:], 0.0, atol=0.0)
    assert traj.sample(seg.duration + 0.05)[1].tolist() == [0.0, 0.0, 0.0]  # the rest after
    assert traj.payload_active(0.5 * seg.duration) is True
    assert traj.payload_active(seg.duration + 0.05) is False


@pytest.mark.parametrize("suffix", [".toml", ".json"])
def test_file_round_trip_samples_equal(tmp_path: Path, suffix: str) -> None:
    traj = CartesianTrajectory(START, [Rest(0.2), bang_bang(), Rest(0.3, True)], name="bb")
    path = save_cycle(traj, tmp_path / f"c{suffix}")
    back = load_cycle(path)
    assert back.segments == traj.segments
    t = np.linspace(-0.1, traj.duration + 0.1, 1501)
    for a, b in zip(traj.sample(t), back.sample(t), strict=True):
        assert np.array_equal(a, b)
    assert np.array_equal(traj.jerk(t), back.jerk(t))
    assert [s.kind for s in back.timeline] == ["rest", "sampled", "rest"]
    assert len(back.moves) == 1
    units = cycle_from_dict(traj.to_dict(units=True))  # the spelling results files embed
    assert units.segments == traj.segments


def test_speed_scale_divides_times_and_multiplies_velocities() -> None:
    traj = CartesianTrajectory(START, [bang_bang()])
    fast = cycle_from_dict(scaled_cycle(traj.to_dict(), 2.0, False))
    assert fast.duration == pytest.approx(traj.duration / 2, rel=1e-15)
    t = np.linspace(0.0, fast.duration, 301)
    x, dx, ddx = fast.sample(t)
    x0, dx0, ddx0 = traj.sample(2 * t)
    np.testing.assert_allclose(x, x0, atol=1e-14)
    np.testing.assert_allclose(dx, 2 * dx0, atol=1e-12)
    np.testing.assert_allclose(ddx, 4 * ddx0, rtol=1e-9, atol=1e-9)


def _segment(**change: object) -> dict[str, object]:
    seg = bang_bang()
    d: dict[str, object] = {
        "type": "sampled",
        "duration": seg.duration,
        "times": list(seg.times),
        "points": [list(p) for p in seg.points],
        "velocities": [list(v) for v in seg.velocities],
    }
    d.update(change)
    return {"start": list(START), "segments": [d]}


@pytest.mark.parametrize(
    ("change", "field"),
    [
        ({"times": [0.0, 0.1, 0.1]}, "times"),
        ({"times": [0.01, 0.1]}, "times"),
        ({"times": [0.0]}, "times"),
        ({"times": "0 1"}, "times"),
        ({"points": [[0.0, 0.0, -0.6]]}, "points"),
        ({"velocities": [[0.0, 0.0]] * 15}, "velocities"),
        ({"duration": 1.0}, "duration"),
        ({"to": [0.0, 0.0, -0.6]}, "to"),
        ({"payload": "yes"}, "payload"),
    ],
)
def test_bad_sampled_segments_name_their_field(change: dict[str, object], field: str) -> None:
    with pytest.raises(CycleFormatError) as err:
        cycle_from_dict(_segment(**change))
    assert err.value.field == field
    assert err.value.segment == 0


def test_a_sampled_segment_starts_where_the_cycle_is() -> None:
    data = _segment()
    data["start"] = [0.0, 0.0, -0.65]
    with pytest.raises(CycleFormatError, match="first point") as err:
        cycle_from_dict(data)
    assert (err.value.segment, err.value.field) == (0, "points")


@settings(max_examples=60, deadline=None)
@given(st.lists(st.floats(allow_nan=True, allow_infinity=True), min_size=0, max_size=6))
def test_any_times_are_taken_or_refused_with_a_cycle_format_error(times: list[float]) -> None:
    n = len(times)
    data = {
        "start": list(START),
        "segments": [
            {
                "type": "sampled",
                "duration": times[-1] if times else 1.0,
                "times": times,
                "points": [list(START)] * n,
                "velocities": [[0.0, 0.0, 0.0]] * n,
            }
        ],
    }
    try:
        traj = cycle_from_dict(data, check=False)
    except CycleFormatError as exc:
        assert exc.field in ("times", "duration")
    else:
        assert np.all(np.diff(traj.segments[0].times) > 0) and traj.segments[0].times[0] == 0.0
