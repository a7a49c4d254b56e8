"""Payload schedules: when scenario 2's load sits on the platform, as on-intervals of a cycle.

The paper adds its 1 kg "at different intervals of the trajectory" and its Fig. 5, which
would show them, is missing; each schedule below is one reading. A schedule maps a
:class:`~delta_pin.trajectory.CartesianTrajectory` (and a seed, for ``random``) to sorted,
disjoint half-open on-intervals [a, b) [s]; ``b = inf`` keeps the load on after the cycle's
end. :data:`PAYLOAD_SCHEDULES` is the registry that the sweep's ``payload_schedule`` knob, the
studies and the tests read. On the default cycle (docs/reproducing.md, "Payload schedules"):

========== ====================================================== =============================
name       on                                                     default cycle [s]
========== ====================================================== =============================
cycle      the cycle's payload segments (pick to place)           [3.9, 8.4)
always     the whole run                                          [0, inf)
moves      every move, off at every rest                          [0, 0.9) [3.9, 5.4) [8.4, 9.3)
transfer   the payload segments' moves (off in the place rest)    [3.9, 5.4)
mid-move   middle of the first to middle of the last payload move [4.1, 5.2)
           (one move: from its middle to the payload's end)
intervals  4 on/off intervals: the cycle in 8 equal slots, on in  [1.225, 2.45) ... [8.575, 9.8)
           the 2nd, 4th, 6th and 8th
random     1 to 4 intervals, ends uniform on [0, T), seeded       (drawn)
========== ====================================================== =============================
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ..errors import InvalidParameterError
from ..trajectory.cycle import CartesianTrajectory
from ..trajectory.segments import TimedSegment
from ..validation import positive_int

__all__ = [
    "Intervals",
    "PayloadSchedule",
    "PAYLOAD_SCHEDULES",
    "SCHEDULE_NAMES",
    "payload_schedule",
    "schedule_intervals",
    "covers",
]

#: Sorted, disjoint half-open intervals [a, b) [s].
Intervals = tuple[tuple[float, float], ...]

#: Slots of the ``intervals`` schedule (on in every second one: 4 on-intervals).
INTERVAL_SLOTS = 8
#: The ``random`` schedule draws from 1 to this many on-intervals.
RANDOM_MAX_INTERVALS = 4


@dataclass(frozen=True)
class PayloadSchedule:
    """One reading of when the load is on.

    Attributes:
        name: its key in :data:`PAYLOAD_SCHEDULES` (the sweep knob's value).
        description: one line (the table of schedules, scripts/tables.py).
        intervals: ``intervals(trajectory, seed) -> Intervals``.
        seeded: whether the seed changes the intervals.
    """

    name: str
    description: str
    intervals: Callable[[CartesianTrajectory, int], Intervals]
    seeded: bool = False


def _merge(parts: list[tuple[float, float]], tol: float = 1e-12) -> Intervals:
    out: list[tuple[float, float]] = []
    for a, b in sorted(parts):
        if b <= a:
            continue
        if out and a <= out[-1][1] + tol:
            out[-1] = (out[-1][0], max(out[-1][1], b))
        else:
            out.append((a, b))
    return tuple(out)


def _cycle(traj: CartesianTrajectory, seed: int) -> Intervals:
    return tuple(traj.payload_intervals)


def _always(traj: CartesianTrajectory, seed: int) -> Intervals:
    return ((0.0, math.inf),)


def _moves(traj: CartesianTrajectory, seed: int) -> Intervals:
    return _merge([(s.t_start, s.t_end) for s in traj.moves])


def _payload_groups(traj: CartesianTrajectory) -> list[list[TimedSegment]]:
    """The cycle's runs of consecutive payload segments."""
    groups: list[list[TimedSegment]] = []
    for seg in traj.timeline:
        if not seg.payload:
            continue
        if groups and groups[-1][-1].index == seg.index - 1:
            groups[-1].append(seg)
        else:
            groups.append([seg])
    return groups


def _transfer(traj: CartesianTrajectory, seed: int) -> Intervals:
    return _merge(
        [(s.t_start, s.t_end) for g in _payload_groups(traj) for s in g if s.kind == "move"]
    )


def _mid_move(traj: CartesianTrajectory, seed: int) -> Intervals:
    parts = []
    for group in _payload_groups(traj):
        moves = [s for s in group if s.kind == "move"]
        if moves:
            first, last = moves[0], moves[-1]
            a = 0.5 * (first.t_start + first.t_end)
            b = 0.5 * (last.t_start + last.t_end)
            parts.append((a, b) if len(moves) > 1 else (a, group[-1].t_end))
    return _merge(parts)


def _intervals(traj: CartesianTrajectory, seed: int) -> Intervals:
    slot = traj.duration / INTERVAL_SLOTS
    return tuple((k * slot, (k + 1) * slot) for k in range(1, INTERVAL_SLOTS, 2))


def _random(traj: CartesianTrajectory, seed: int) -> Intervals:
    rng = np.random.default_rng(seed)
    n = int(rng.integers(1, RANDOM_MAX_INTERVALS, endpoint=True))
    ends = np.sort(rng.uniform(0.0, traj.duration, 2 * n))
    return _merge([(float(ends[2 * k]), float(ends[2 * k + 1])) for k in range(n)])


_SCHEDULES: tuple[PayloadSchedule, ...] = (
    PayloadSchedule("cycle", "the cycle's payload segments: from pick to place", _cycle),
    PayloadSchedule("always", "the whole run", _always),
    PayloadSchedule("moves", "during every move, off at every rest", _moves),
    PayloadSchedule(
        "transfer", "the payload segments' moves: pick to place, off in the place rest", _transfer
    ),
    PayloadSchedule(
        "mid-move",
        "from the middle of the first to the middle of the last payload move",
        _mid_move,
    ),
    PayloadSchedule(
        "intervals",
        f"{INTERVAL_SLOTS // 2} on/off intervals: the cycle in {INTERVAL_SLOTS} equal slots, "
        "on in every second",
        _intervals,
    ),
    PayloadSchedule(
        "random",
        f"1 to {RANDOM_MAX_INTERVALS} intervals with ends uniform on the cycle, drawn from "
        "`payload_seed`",
        _random,
        seeded=True,
    ),
)

#: The payload schedules by name.
PAYLOAD_SCHEDULES: dict[str, PayloadSchedule] = {s.name: s for s in _SCHEDULES}
#: Their names, in the registry's order.
SCHEDULE_NAMES: tuple[str, ...] = tuple(PAYLOAD_SCHEDULES)


def payload_schedule(name: str) -> PayloadSchedule:
    """The schedule called ``name``; :class:`InvalidParameterError` names the valid ones."""
    if not isinstance(name, str) or name not in PAYLOAD_SCHEDULES:
        raise InvalidParameterError("payload_schedule", name, f"one of {list(SCHEDULE_NAMES)}")
    return PAYLOAD_SCHEDULES[name]


def schedule_intervals(name: str, trajectory: CartesianTrajectory, seed: int = 0) -> Intervals:
    """The on-intervals [s] of schedule ``name`` on ``trajectory`` (``seed``: integer >= 0,
    used by the seeded ones)."""
    sched = payload_schedule(name)
    if not isinstance(trajectory, CartesianTrajectory):
        raise InvalidParameterError("trajectory", trajectory, "a CartesianTrajectory")
    return sched.intervals(trajectory, positive_int("seed", seed, minimum=0))


def covers(intervals: Intervals, t_start: float, t_end: float, tol: float = 1e-9) -> bool:
    """Whether one of ``intervals`` holds the whole of [t_start, t_end)."""
    return any(a <= t_start + tol and b >= t_end - tol for a, b in intervals)
