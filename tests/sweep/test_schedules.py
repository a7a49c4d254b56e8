"""Payload schedules: each one's on-intervals on the default cycle against its definition
(written out from the default cycle's table, docs/reproducing.md), the scenario's own
intervals against the trajectory's flags, and the sweep knob that selects them."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from delta_pin import default_cycle
from delta_pin.errors import DeltaError, InvalidParameterError
from delta_pin.sim import get_scenario
from delta_pin.sim.schedules import (
    PAYLOAD_SCHEDULES,
    SCHEDULE_NAMES,
    covers,
    schedule_intervals,
)
from delta_pin.sweep import parse_spec, plan_cases, scaled_cycle
from delta_pin.sweep.worker import build_case
from delta_pin.trajectory import cycle_from_dict

ROOT = Path(__file__).resolve().parents[2]

#: The default cycle's segments (docs/reproducing.md's table): moves 0-0.5, 0.5-0.9, the pick
#: rest 0.9-3.9, moves 3.9-4.3 (lift), 4.3-5.0, 5.0-5.4 (descent), the place rest 5.4-8.4,
#: moves 8.4-8.8, 8.8-9.3, the end rest 9.3-9.8; the payload segments are 3 to 6.
EXPECTED = {
    "cycle": [(3.9, 8.4)],
    "always": [(0.0, math.inf)],
    "moves": [(0.0, 0.9), (3.9, 5.4), (8.4, 9.3)],
    "transfer": [(3.9, 5.4)],
    "mid-move": [(4.1, 5.2)],  # middle of the pick lift, middle of the place descent
    "intervals": [(1.225, 2.45), (3.675, 4.9), (6.125, 7.35), (8.575, 9.8)],  # 9.8 / 8
}


@pytest.fixture(scope="module")
def cycle():  # noqa: ANN201
    return default_cycle()


@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_schedule_intervals_on_the_default_cycle(cycle, name: str) -> None:
    got = schedule_intervals(name, cycle)
    assert len(got) == len(EXPECTED[name])
    for (a, b), (ea, eb) in zip(got, EXPECTED[name], strict=True):
        assert a == pytest.approx(ea, abs=1e-12)
        assert b == pytest.approx(eb, abs=1e-12) if math.isfinite(eb) else b == math.inf


def test_random_schedule_is_seeded_sorted_and_inside_the_cycle(cycle) -> None:
    seen = set()
    for seed in range(40):
        on = schedule_intervals("random", cycle, seed)
        assert on == schedule_intervals("random", cycle, seed)  # reproducible
        assert 1 <= len(on) <= 4
        ends = [t for ab in on for t in ab]
        assert ends == sorted(ends) and len(set(ends)) == len(ends)  # sorted, disjoint
        assert 0.0 <= ends[0] and ends[-1] < cycle.duration
        seen.add(on)
    assert len(seen) == 40  # the seed matters
    assert PAYLOAD_SCHEDULES["random"].seeded
    assert not any(s.seeded for n, s in PAYLOAD_SCHEDULES.items() if n != "random")


def test_explicit_intervals_reproduce_the_cycles_flags(cycle) -> None:
    """The scenario's own intervals follow the same rule at their ends as the flags: the
    ``cycle`` and ``always`` schedules give today's payload exactly on the 1 kHz grid."""
    ref = cycle.precompute(1e-3)
    sc = get_scenario(2)
    flags = sc.schedule(ref.t, ref.payload, cycle.payload_intervals)
    explicit = sc.with_intervals(schedule_intervals("cycle", cycle))
    assert np.array_equal(explicit.schedule(ref.t, ref.payload), flags)
    on = sc.with_intervals(schedule_intervals("always", cycle)).schedule(ref.t, ref.payload)
    assert on.all()
    # mid-move: on from sample 4100 (4.1 s) up to, not including, 5200
    mid = sc.with_intervals(schedule_intervals("mid-move", cycle)).schedule(ref.t, ref.payload)
    assert np.flatnonzero(mid).tolist() == list(range(4100, 5200))
    # scenario 1 never carries, whatever the intervals
    assert not get_scenario(1).with_intervals([(0.0, 1.0)]).schedule(ref.t, ref.payload).any()


def test_bad_intervals_and_names_are_refused() -> None:
    sc = get_scenario(2)
    for bad in ([(1.0, 0.5)], [(0.0, 2.0), (1.0, 3.0)], [(-1.0, 1.0)], [(math.nan, 1.0)], 3):
        with pytest.raises(InvalidParameterError):
            sc.with_intervals(bad)  # type: ignore[arg-type]
    with pytest.raises(InvalidParameterError, match="mid-move"):
        schedule_intervals("pick-to-place", default_cycle())
    assert sc.with_intervals([(0.0, math.inf)]).to_dict()["intervals_s"] == [[0.0, None]]
    assert "intervals_s" not in sc.to_dict()  # the default record is unchanged


def test_covers() -> None:
    on = ((1.0, 2.0), (3.0, math.inf))
    assert covers(on, 1.0, 2.0) and covers(on, 3.0, 9.0)
    assert not covers(on, 0.5, 1.5) and not covers(on, 1.5, 3.5)


def test_sweep_knob_takes_every_schedule_and_scales_it() -> None:
    """A case's payload array is the schedule on the scaled cycle (every time / s)."""
    spec = parse_spec(
        {
            "base": {"scenario": 2, "speed_scale": 2.0, "payload_seed": 5},
            "grid": {"payload_schedule": list(SCHEDULE_NAMES)},
        }
    )
    for case in plan_cases(spec).cases():
        parts = build_case(case)
        traj, sc = parts["trajectory"], parts["scenario"]
        name = case.config["payload_schedule"]
        fast = cycle_from_dict(scaled_cycle(case.cycle, 2.0, False), check=False)
        expected = schedule_intervals(name, fast, 5)
        if name == "cycle":
            assert sc.intervals is None
        else:
            assert sc.intervals == expected
        if name in EXPECTED:
            slow = [(a, b) for a, b in EXPECTED[name]]
            assert [a for a, _ in expected] == pytest.approx([a / 2.0 for a, _ in slow])
        # the segments the schedule covers whole are flagged (the rests' metrics)
        for seg in traj.timeline:
            assert seg.payload == covers(expected, seg.t_start, seg.t_end)
    with pytest.raises(DeltaError, match="mid-move"):
        parse_spec({"base": {"payload_schedule": "pick"}})


@pytest.mark.parametrize("name", SCHEDULE_NAMES)
@pytest.mark.parametrize("speed", [1.0, 0.8])
def test_a_case_s_path_flags_the_segments_its_schedule_covers(name: str, speed: float) -> None:
    """case_path's cycle (CartesianTrajectory.with_payload on the scaled cycle) against the
    cycle file written out with the flags and read back, for every schedule."""
    from delta_pin.sim.building import case_path
    from delta_pin.sim.config import RunConfig

    config = RunConfig(scenario=2, payload_schedule=name, speed_scale=speed, payload_seed=3)
    traj, on = case_path(config, None, None, True)
    data = scaled_cycle(default_cycle().to_dict(), speed, False)
    plain = cycle_from_dict(data, check=False)
    if name == "cycle":
        assert on is None and traj.to_dict() == plain.to_dict()
        return
    assert on == schedule_intervals(name, plain, 3)
    data["segments"] = [
        {**seg, "payload": covers(on, t.t_start, t.t_end)}
        for seg, t in zip(data["segments"], plain.timeline, strict=True)
    ]
    read = cycle_from_dict(data, check=False)
    assert traj.to_dict() == read.to_dict()
    t = np.linspace(-0.5, traj.duration + 0.5, 777)
    assert np.array_equal(traj.payload_active(t), read.payload_active(t))
    for a, b in zip(traj.sample(t), read.sample(t), strict=True):
        assert np.array_equal(a, b)


def test_with_payload_wants_a_flag_a_segment() -> None:
    cycle = default_cycle()
    with pytest.raises(InvalidParameterError, match="one payload flag a segment"):
        cycle.with_payload([True])
    flipped = cycle.with_payload([not s.payload for s in cycle.segments])
    assert [s.payload for s in flipped.segments] == [not s.payload for s in cycle.segments]
    assert flipped.duration == cycle.duration and flipped.name == cycle.name
