"""A sampled segment: the platform's positions [m] and velocities [m/s] at given times [s],
joined by cubic Hermite pieces (C1: position and velocity continuous, acceleration
piecewise linear). A time-optimal timing (:mod:`delta_pin.timing`) is written this way;
the reason for the representation is in ``docs/timing.md``."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np

from ..errors import CycleFormatError, InvalidParameterError, shown
from ..typing import Array, Point
from ..validation import flag, real
from .segments import Move, Rest, _name, point_field

__all__ = ["Sampled", "Segment", "TIME_TOLERANCE", "hermite"]

#: How far the last time may differ from the segment's ``duration`` [s] (relative to the
#: duration, at least this in seconds): the two are written from one float.
TIME_TOLERANCE = 1e-9


def _points(value: Any, field_name: str) -> tuple[Point, ...]:
    if isinstance(value, (str, bytes, Mapping)) or not isinstance(value, (Sequence, np.ndarray)):
        raise CycleFormatError(
            f"must be a list of [x, y, z] rows, got {shown(value)}", field=field_name
        )
    out = []
    for k, row in enumerate(value):
        try:
            out.append(point_field(row, field_name))
        except CycleFormatError as exc:
            raise CycleFormatError(f"row {k}: {exc.reason}", field=field_name) from None
    return tuple(out)


def _times(value: Any) -> tuple[float, ...]:
    if isinstance(value, (str, bytes, Mapping)) or not isinstance(value, (Sequence, np.ndarray)):
        raise CycleFormatError(f"must be a list of times [s], got {shown(value)}", field="times")
    out = []
    for k, v in enumerate(value):
        try:
            out.append(real("times", v, "s"))
        except InvalidParameterError as exc:
            raise CycleFormatError(f"entry {k} must be {exc.valid}", field="times") from None
    if len(out) < 2:
        raise CycleFormatError(f"needs at least 2 times, got {len(out)}", field="times")
    if out[0] != 0.0:
        raise CycleFormatError(
            f"must start at 0 s (the segment's start), got {out[0]!r}", field="times"
        )
    steps = np.diff(out)
    if not (steps > 0.0).all():
        k = int(np.argmin(steps > 0.0))
        raise CycleFormatError(
            f"must increase strictly: entry {k + 1} ({out[k + 1]!r} s) follows {out[k]!r} s",
            field="times",
        )
    return tuple(out)


@dataclass(frozen=True)
class Sampled:
    """A segment given by samples: the platform at ``points`` [m] with ``velocities``
    [m/s] at ``times`` [s] from the segment's start (0 first, strictly increasing; the
    last is the segment's duration). Between samples a cubic Hermite piece matches both
    ends' position and velocity, so a motion of piecewise constant acceleration sampled at
    its switching times (what :mod:`delta_pin.timing` writes) is reproduced exactly.

    The first point must be where the cycle is when the segment starts (checked by the
    cycle, to 1e-9 m). ``payload`` and ``name`` as for :class:`~.segments.Move`.
    """

    times: tuple[float, ...] = field(repr=False)
    points: tuple[Point, ...] = field(repr=False)
    velocities: tuple[Point, ...] = field(repr=False)
    payload: bool = False
    name: str | None = None

    def __post_init__(self) -> None:
        times = _times(self.times)
        points = _points(self.points, "points")
        velocities = _points(self.velocities, "velocities")
        for label, rows in (("points", points), ("velocities", velocities)):
            if len(rows) != len(times):
                raise CycleFormatError(
                    f"needs one row per time: {len(times)} times, {len(rows)} rows",
                    field=label,
                )
        try:
            payload = flag("payload", self.payload)
        except InvalidParameterError as exc:
            raise CycleFormatError(f"must be {exc.valid}", field="payload") from None
        object.__setattr__(self, "times", times)
        object.__setattr__(self, "points", points)
        object.__setattr__(self, "velocities", velocities)
        object.__setattr__(self, "payload", payload)
        object.__setattr__(self, "name", _name(self.name))

    @property
    def kind(self) -> Literal["sampled"]:
        """``"sampled"``."""
        return "sampled"

    @property
    def duration(self) -> float:
        """The last time [s]."""
        return self.times[-1]

    @property
    def to(self) -> Point:
        """The last point [m] (where the segment ends)."""
        return self.points[-1]

    def arrays(self) -> tuple[Array, Array, Array]:
        """times (n,) [s], points (n, 3) [m], velocities (n, 3) [m/s] as arrays."""
        return np.array(self.times), np.array(self.points), np.array(self.velocities)

    def check_duration(self, duration: Any) -> None:
        """Refuse a file's ``duration`` [s] that is not this segment's last time."""
        d = real("duration", duration, "s") if not isinstance(duration, bool) else math.nan
        if not abs(d - self.duration) <= TIME_TOLERANCE * max(1.0, abs(self.duration)):
            raise CycleFormatError(
                f"must equal the last of 'times' ({self.duration!r} s), got {shown(duration)}",
                field="duration",
            )


#: A segment of a cycle.
Segment = Move | Rest | Sampled


def hermite(seg: tuple[Array, Array, Array], tau: Array) -> tuple[Array, Array, Array, Array]:
    """Position [m], velocity [m/s], acceleration [m/s^2] and jerk [m/s^3] of the cubic
    Hermite pieces through ``seg`` = (times, points, velocities) at local times ``tau``
    [s] (N,), each (N, 3). Before 0 the first point holds at rest, after the last time
    the last point."""
    t, p, v = seg
    j = np.clip(np.searchsorted(t, tau, side="right") - 1, 0, t.size - 2)
    h = (t[j + 1] - t[j])[:, None]
    u = np.clip((tau - t[j]) / h[:, 0], 0.0, 1.0)[:, None]
    p0, p1, m0, m1 = p[j], p[j + 1], v[j] * h, v[j + 1] * h
    u2, u3 = u * u, u * u * u
    x = (2 * u3 - 3 * u2 + 1) * p0 + (u3 - 2 * u2 + u) * m0 + (3 * u2 - 2 * u3) * p1
    x = x + (u3 - u2) * m1
    dx = ((6 * u2 - 6 * u) * (p0 - p1) + (3 * u2 - 4 * u + 1) * m0 + (3 * u2 - 2 * u) * m1) / h
    ddx = ((12 * u - 6) * (p0 - p1) + (6 * u - 4) * m0 + (6 * u - 2) * m1) / h**2
    jx = (12 * (p0 - p1) + 6 * m0 + 6 * m1) / h**3
    outside = ((tau < 0.0) | (tau > t[-1]))[:, None]
    zero = np.zeros_like(x)
    return x, np.where(outside, zero, dx), np.where(outside, zero, ddx), np.where(outside, zero, jx)
