"""The pieces of a cycle: the quintic blend (paper Eqs. 17-18), moves, rests, and a
segment placed on the time line. Positions [m], times [s]."""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np
from numpy.typing import ArrayLike

from ..errors import CycleFormatError, InvalidParameterError, shown
from ..typing import Array, Point
from ..validation import flag, positive, real, samples, vector

__all__ = [
    "CycleFormatError",
    "Move",
    "Rest",
    "TimedSegment",
    "quintic",
    "quintic_point_to_point",
]


# --------------------------------------------------------------------------------------
# Quintic point-to-point motion (Eqs. 17-18)


def quintic(s: ArrayLike) -> tuple[Array, Array, Array, Array]:
    """The blend r(s) = 10 s^3 - 15 s^4 + 6 s^5 of Eq. 18 and its first three
    derivatives in the normalised time s = t / t_f (dimensionless, shape of ``s``).

    r(0) = 0, r(1) = 1 with zero first and second derivatives at both ends; outside
    [0, 1] the end value holds with zero derivatives.
    """
    s_arr = np.asarray(s, dtype=float)
    inside = (s_arr >= 0.0) & (s_arr <= 1.0)
    sc = np.clip(s_arr, 0.0, 1.0)
    # Evaluated from the nearer end so that r(s) + r(1 - s) = 1 and 0 <= r <= 1 exactly.
    u = np.where(sc <= 0.5, sc, 1.0 - sc)
    ru = u**3 * (10.0 + u * (-15.0 + 6.0 * u))
    r = np.where(sc <= 0.5, ru, 1.0 - ru)
    r1 = 30.0 * sc**2 * (1.0 - sc) ** 2
    r2 = 60.0 * sc * (1.0 - sc) * (1.0 - 2.0 * sc)
    r3 = 60.0 * (1.0 - 6.0 * sc + 6.0 * sc**2)
    zero = np.zeros_like(sc)
    return r, np.where(inside, r1, zero), np.where(inside, r2, zero), np.where(inside, r3, zero)


def quintic_point_to_point(
    t: ArrayLike, x_i: ArrayLike, x_f: ArrayLike, t_f: float
) -> tuple[Array, Array, Array]:
    """X(t) = x_i + r(t / t_f) (x_f - x_i) (Eq. 17) and its first two derivatives.

    Args:
        t: time(s) since the start of the move [s], scalar or (N,).
        x_i, x_f: initial and final points [m], (3,).
        t_f: the move's duration [s], > 0.

    Returns:
        X [m], dX/dt [m/s], d2X/dt2 [m/s^2]: (3,) for a scalar t, else (N, 3); the end
        points hold, at rest, before 0 and after t_f.
    """
    tf = positive("t_f", t_f, "s")
    xi = vector("x_i", x_i, unit="m")
    xf = vector("x_f", x_f, unit="m")
    tb, scalar = samples("t", t, "s")
    r, r1, r2, _ = quintic(tb / tf)
    d = xf - xi
    x = xi + r[:, None] * d
    dx = (r1 / tf)[:, None] * d
    ddx = (r2 / tf**2)[:, None] * d
    if scalar:
        return x[0], dx[0], ddx[0]
    return x, dx, ddx


# --------------------------------------------------------------------------------------
# Segments


def _field(check: Callable[..., Any], field: str, value: Any, *args: Any) -> Any:
    """``check(field, value, *args)`` (a :mod:`delta_pin.validation` function), its
    error restated as a :class:`CycleFormatError` on ``field``."""
    try:
        return check(field, value, *args)
    except InvalidParameterError as exc:
        raise CycleFormatError(
            f"must be {exc.valid}, got {shown(value)} ({type(value).__name__})", field=field
        ) from None


def point_field(value: Any, field: str) -> Point:
    """Three finite coordinates [m] (numbers, not strings or booleans)."""
    if isinstance(value, (str, bytes, Mapping)) or not isinstance(value, (Sequence, np.ndarray)):
        raise CycleFormatError(
            f"must be a list of 3 coordinates [m], got {shown(value)} ({type(value).__name__})",
            field=field,
        )
    items = list(value)
    if len(items) != 3:
        raise CycleFormatError(
            f"must have 3 coordinates [x, y, z] [m], got {len(items)}: {shown(value)}", field=field
        )
    out = []
    for k, v in enumerate(items):
        try:
            out.append(real(field, v, "m"))
        except InvalidParameterError as exc:
            raise CycleFormatError(
                f"coordinate {k} must be {exc.valid}, got {shown(v)} ({type(v).__name__})",
                field=field,
            ) from None
    return (out[0], out[1], out[2])


def _name(value: Any) -> str | None:
    if value is None:
        return None
    if not isinstance(value, str) or not value.strip():
        raise CycleFormatError(f"must be a non-empty string, got {shown(value)}", field="name")
    if value == "start":
        raise CycleFormatError("'start' is reserved for the start point", field="name")
    return value


def _common(seg: Move | Rest) -> None:
    object.__setattr__(seg, "duration", _field(positive, "duration", seg.duration, "s"))
    object.__setattr__(seg, "payload", _field(flag, "payload", seg.payload))
    object.__setattr__(seg, "name", _name(seg.name))


@dataclass(frozen=True)
class Move:
    """A quintic move (Eqs. 17-18) from the current point to ``to``.

    Attributes:
        to: the target point [m], stored as a tuple of floats.
        duration: t_f [s], > 0.
        payload: whether the platform carries the payload during the move.
        name: optional label; it also names the target in
            :attr:`CartesianTrajectory.poses`.
    """

    to: Point
    duration: float
    payload: bool = False
    name: str | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "to", point_field(self.to, "to"))
        _common(self)

    @property
    def kind(self) -> Literal["move"]:
        """``"move"``."""
        return "move"


@dataclass(frozen=True)
class Rest:
    """The platform holds the current point for ``duration`` [s] (> 0).

    ``payload`` and ``name`` as for :class:`Move` (the name labels the rest point).
    """

    duration: float
    payload: bool = False
    name: str | None = None

    def __post_init__(self) -> None:
        _common(self)

    @property
    def kind(self) -> Literal["rest"]:
        """``"rest"``."""
        return "rest"


@dataclass(frozen=True)
class TimedSegment:
    """A segment placed on the cycle's time line.

    Attributes:
        index: 0-based position in the cycle.
        kind: ``"move"``, ``"rest"`` or ``"sampled"``.
        name: the segment's label or ``None``.
        t_start, t_end: its half-open interval [t_start, t_end) [s].
        x_start, x_end: the platform position at its start and end [m].
        payload: whether the payload is carried.
    """

    index: int
    kind: Literal["move", "rest", "sampled"]
    name: str | None
    t_start: float
    t_end: float
    x_start: Point
    x_end: Point
    payload: bool

    @property
    def duration(self) -> float:
        """t_end - t_start [s]."""
        return self.t_end - self.t_start

    @property
    def distance(self) -> float:
        """Straight-line length ``|x_end - x_start|`` [m] (0 for a rest; a sampled segment's
        path may be longer)."""
        return float(math.dist(self.x_end, self.x_start))
