"""Reference trajectories of the Delta: quintic point-to-point moves in Cartesian
space (paper Eqs. 17-18), pick-and-place cycles made of moves and rests, the
joint references they induce (inverse kinematics and the analytic Jacobian) and
a workspace check run before a simulation.

Units are SI throughout: positions [m], times [s], angles [rad].

A cycle is a start point followed by segments:

* :class:`Move` -- a quintic move (Eqs. 17-18) from the current point to ``to``
  in ``duration`` seconds, zero velocity and acceleration at both ends;
* :class:`Rest` -- the platform holds the current point for ``duration`` seconds.

Each segment may carry the payload (``payload=True``): scenario 2 of the paper
adds 1 kg to the platform "at different intervals of the trajectory", i.e.
while the object travels from pick to place. The flag is only a label here;
the simulator decides what mass it adds.

Cycles are :class:`CartesianTrajectory` objects (alias :data:`PickAndPlaceCycle`),
built in code, by :func:`default_cycle` (the paper's Fig. 4 task) or from a
TOML / JSON file by :func:`load_cycle` (format below). Building one runs
:func:`check_workspace` unless ``check=False``.

File format (TOML shown; JSON has the same structure)::

    name = "my cycle"                 # optional
    description = "free text"         # optional
    start = [0.0, 0.0, -0.62]         # [m], required

    [[segments]]
    type = "move"                     # "move" or "rest", required
    to = [-0.15, 0.0, -0.62]          # [m], required for a move, not allowed for a rest
    duration = 0.5                    # [s], > 0, required
    payload = false                   # optional (default false)
    name = "above_pick"               # optional, unique, not "start"

    [[segments]]
    type = "rest"
    duration = 3.0
    name = "pick"

Every bad input raises :class:`CycleFormatError` (a
:class:`~delta_pin.errors.TrajectoryError`) naming the file, the segment index
(``segments[i]``, 0-based) and the field.
"""

from __future__ import annotations

import json
import math
import sys
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import InvalidInputError, TrajectoryError, WorkspaceViolationError
from ..robot import kinematics
from ..robot.parameters import DeltaParameters
from ..typing import Array, Point

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - Python 3.10
    import tomli as tomllib

__all__ = [
    "CycleFormatError",
    "Move",
    "Rest",
    "Segment",
    "TimedSegment",
    "CartesianTrajectory",
    "PickAndPlaceCycle",
    "SampledReference",
    "quintic",
    "quintic_point_to_point",
    "check_workspace",
    "default_cycle",
    "cycle_from_dict",
    "load_cycle",
    "save_cycle",
    "DEFAULT_MARGIN",
    "DEFAULT_JOINT_MARGIN",
    "DEFAULT_MIN_MEASURE",
    "DEFAULT_CHECK_DT",
]


#: Default reachability margin of :func:`check_workspace` (dimensionless, see
#: :func:`delta_pin.kinematics.reachability`): every chain keeps
#: |C| / sqrt(A^2 + B^2) <= 1 - 0.05, i.e. each arm stays at least
#: acos(0.95) = 18.2 deg away from being aligned with its forearm.
DEFAULT_MARGIN = 0.05
#: Default joint margin of :func:`check_workspace` [rad] (2 deg inside [q_min, q_max]).
DEFAULT_JOINT_MARGIN = math.radians(2.0)
#: Default lower bound of both normalised singularity measures (see
#: :func:`delta_pin.kinematics.singularity_measures`; 1 = far from singular, 0 = singular).
DEFAULT_MIN_MEASURE = 0.05
#: Default sampling step of :func:`check_workspace` [s].
DEFAULT_CHECK_DT = 1e-3


class CycleFormatError(TrajectoryError):
    """A cycle description (file, dictionary or constructor argument) is invalid.

    Attributes:
        reason: what is wrong.
        path: the file, or ``None`` for a cycle built in code.
        segment: the 0-based index of the offending segment, or ``None`` for a
            top-level field (``start``, ``segments``, ...) or the file itself.
        field: the offending field (``"duration"``, ``"to"``, ...), or ``None``.
    """

    def __init__(
        self,
        reason: str,
        *,
        path: str | Path | None = None,
        segment: int | None = None,
        field: str | None = None,
    ) -> None:
        self.reason = reason
        self.path = None if path is None else str(path)
        self.segment = segment
        self.field = field
        where = []
        if self.path is not None:
            where.append(self.path)
        loc = "" if segment is None else f"segments[{segment}]"
        if field is not None:
            loc = f"{loc}.{field}" if loc else field
        if loc:
            where.append(loc)
        prefix = ": ".join(where)
        super().__init__(f"{prefix}: {reason}" if prefix else reason)


# --------------------------------------------------------------------------------------
# Quintic point-to-point motion (Eqs. 17-18)


def quintic(s: ArrayLike) -> tuple[Array, Array, Array, Array]:
    """The quintic blend r(s) of Eq. 18 and its derivatives with respect to s.

    r(s) = 10 s^3 - 15 s^4 + 6 s^5 for the normalised time s = t / t_f in [0, 1]:
    r(0) = 0, r(1) = 1, zero first and second derivatives at both ends.

    Returns (r, dr/ds, d2r/ds2, d3r/ds3), each with the shape of ``s``
    (dimensionless). Outside [0, 1] the blend holds its end value (r = 0 before,
    r = 1 after) with zero derivatives.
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
    """Position, velocity and acceleration of the quintic move of Eqs. 17-18.

    X(t) = x_i + r(t) (x_f - x_i) with r(t) = 10 s^3 - 15 s^4 + 6 s^5, s = t / t_f.

    Args:
        t: time(s) since the start of the move [s], scalar or shape (N,).
        x_i: initial point [m], shape (3,).
        x_f: final point [m], shape (3,).
        t_f: duration of the move [s], > 0.

    Returns:
        X [m], dX/dt [m/s], d2X/dt2 [m/s^2], each (3,) for a scalar t or (N, 3).
        Before 0 and after t_f the end points are held with zero velocity.
    """
    if isinstance(t_f, bool) or not (
        isinstance(t_f, (int, float)) and math.isfinite(t_f) and t_f > 0.0
    ):
        raise InvalidInputError("t_f", t_f, "must be a finite duration > 0 [s]")
    xi = _point_array(x_i, "x_i")
    xf = _point_array(x_f, "x_f")
    tb, scalar = _times(t)
    r, r1, r2, _ = quintic(tb / t_f)
    d = xf - xi
    x = xi + r[:, None] * d
    dx = (r1 / t_f)[:, None] * d
    ddx = (r2 / t_f**2)[:, None] * d
    if scalar:
        return x[0], dx[0], ddx[0]
    return x, dx, ddx


def _point_array(value: ArrayLike, name: str) -> Array:
    arr = np.asarray(value, dtype=float)
    if arr.shape != (3,) or not np.isfinite(arr).all():
        raise InvalidInputError(name, value, "expected 3 finite coordinates [m]")
    return arr


def _times(t: ArrayLike) -> tuple[Array, bool]:
    """Validate times [s]: a scalar or a 1-D array of finite numbers -> ((N,), scalar?)."""
    try:
        arr = np.asarray(t, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InvalidInputError("t", t, "expected real times [s]") from exc
    if arr.ndim > 1:
        raise InvalidInputError("t", t, f"expected a scalar or shape (N,), got {arr.shape}")
    if not np.isfinite(arr).all():
        raise InvalidInputError("t", t, "times must be finite")
    return np.atleast_1d(arr), arr.ndim == 0


# --------------------------------------------------------------------------------------
# Segments


def _check_duration(value: Any, field: str = "duration") -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.floating, np.integer)):
        raise CycleFormatError(
            f"must be a number of seconds, got {value!r} ({type(value).__name__})", field=field
        )
    v = float(value)
    if not math.isfinite(v):
        raise CycleFormatError(f"must be finite, got {v!r}", field=field)
    if v <= 0.0:
        raise CycleFormatError(f"must be > 0 [s], got {v!r}", field=field)
    return v


def _check_point(value: Any, field: str) -> Point:
    if isinstance(value, (str, bytes, Mapping)) or not isinstance(value, (Sequence, np.ndarray)):
        raise CycleFormatError(
            f"must be a list of 3 coordinates [m], got {value!r} ({type(value).__name__})",
            field=field,
        )
    items = list(np.asarray(value).tolist()) if isinstance(value, np.ndarray) else list(value)
    if len(items) != 3:
        raise CycleFormatError(
            f"must have 3 coordinates [x, y, z] [m], got {len(items)}: {value!r}", field=field
        )
    out: list[float] = []
    for k, item in enumerate(items):
        if isinstance(item, bool) or not isinstance(item, (int, float)):
            raise CycleFormatError(
                f"coordinate {k} must be a number [m], got {item!r} ({type(item).__name__})",
                field=field,
            )
        v = float(item)
        if not math.isfinite(v):
            raise CycleFormatError(f"coordinate {k} must be finite, got {v!r}", field=field)
        out.append(v)
    return (out[0], out[1], out[2])


def _check_payload(value: Any) -> bool:
    if not isinstance(value, (bool, np.bool_)):
        raise CycleFormatError(
            f"must be true or false, got {value!r} ({type(value).__name__})", field="payload"
        )
    return bool(value)


def _check_name(value: Any) -> str | None:
    if value is None:
        return None
    if not isinstance(value, str) or not value.strip():
        raise CycleFormatError(f"must be a non-empty string, got {value!r}", field="name")
    if value == "start":
        raise CycleFormatError("'start' is reserved for the start point", field="name")
    return value


@dataclass(frozen=True)
class Move:
    """A quintic move (Eqs. 17-18) from the current point to ``to``.

    Attributes:
        to: the target point [m] (x, y, z), stored as a tuple of floats.
        duration: the move's duration t_f [s], > 0.
        payload: whether the platform carries the payload during the move.
        name: optional label; it also names the target in
            :attr:`CartesianTrajectory.poses`.
    """

    to: Point
    duration: float
    payload: bool = False
    name: str | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "to", _check_point(self.to, "to"))
        object.__setattr__(self, "duration", _check_duration(self.duration))
        object.__setattr__(self, "payload", _check_payload(self.payload))
        object.__setattr__(self, "name", _check_name(self.name))

    @property
    def kind(self) -> Literal["move"]:
        """``"move"``."""
        return "move"


@dataclass(frozen=True)
class Rest:
    """The platform holds the current point for ``duration`` seconds.

    Attributes:
        duration: [s], > 0.
        payload: whether the platform carries the payload during the rest.
        name: optional label; it also names the rest point in
            :attr:`CartesianTrajectory.poses`.
    """

    duration: float
    payload: bool = False
    name: str | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "duration", _check_duration(self.duration))
        object.__setattr__(self, "payload", _check_payload(self.payload))
        object.__setattr__(self, "name", _check_name(self.name))

    @property
    def kind(self) -> Literal["rest"]:
        """``"rest"``."""
        return "rest"


Segment = Move | Rest


@dataclass(frozen=True)
class TimedSegment:
    """A segment placed on the cycle's time line.

    Attributes:
        index: 0-based position in the cycle.
        kind: ``"move"`` or ``"rest"``.
        name: the segment's label or ``None``.
        t_start, t_end: the segment's time interval [s] (half-open [t_start, t_end)).
        x_start, x_end: the platform position at its start and end [m].
        payload: whether the payload is carried.
    """

    index: int
    kind: Literal["move", "rest"]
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
        """Straight-line length |x_end - x_start| [m] (0 for a rest)."""
        return float(np.linalg.norm(np.subtract(self.x_end, self.x_start)))


# --------------------------------------------------------------------------------------
# The trajectory


@dataclass(frozen=True)
class SampledReference:
    """A trajectory precomputed on a uniform time grid (see
    :meth:`CartesianTrajectory.precompute`).

    Attributes:
        t: sample times [s], shape (N,), t[k] = k dt.
        dt: the grid step [s].
        x, dx, ddx: Cartesian position [m], velocity [m/s], acceleration [m/s^2], (N, 3).
        q, dq, ddq: joint references [rad], [rad/s], [rad/s^2], (N, 3).
        payload: whether the payload is carried, (N,) bool.
    """

    t: Array
    dt: float
    x: Array
    dx: Array
    ddx: Array
    q: Array
    dq: Array
    ddq: Array
    payload: NDArray[np.bool_]

    def __len__(self) -> int:
        return int(self.t.shape[0])

    def index(self, t: float) -> int:
        """The grid index nearest to time t [s], clipped to [0, N - 1]."""
        return int(np.clip(round(float(t) / self.dt), 0, len(self) - 1))


class CartesianTrajectory:
    """A cycle of quintic moves and rests in Cartesian space (Eqs. 17-18).

    Args:
        start: the platform position at t = 0 [m], (x, y, z).
        segments: the :class:`Move` and :class:`Rest` segments, in order (at least one).
        params: the robot (``None``: the paper's), used for the joint references
            and the workspace check.
        name, description: optional labels.
        check: run :func:`check_workspace` with its defaults (raises
            :class:`~delta_pin.errors.WorkspaceViolationError`); pass ``False`` to skip.

    Times before 0 hold the start point and times after :attr:`duration` the final
    point, with zero velocity and acceleration (a simulation may run longer than
    the cycle). At a segment boundary the later segment applies (intervals are
    half-open); position, velocity and acceleration are continuous there anyway.
    """

    def __init__(
        self,
        start: ArrayLike,
        segments: Sequence[Segment],
        params: DeltaParameters | None = None,
        *,
        name: str | None = None,
        description: str | None = None,
        check: bool = True,
    ) -> None:
        self.params: DeltaParameters = DeltaParameters.paper() if params is None else params
        self.start: Point = _check_point(start, "start")
        if isinstance(segments, (str, bytes)) or not isinstance(segments, Sequence):
            raise CycleFormatError("must be a list of Move / Rest segments", field="segments")
        if len(segments) == 0:
            raise CycleFormatError("a cycle needs at least one segment", field="segments")
        for i, seg in enumerate(segments):
            if not isinstance(seg, (Move, Rest)):
                raise CycleFormatError(
                    f"must be a Move or a Rest, got {type(seg).__name__}", segment=i
                )
        self.segments: tuple[Segment, ...] = tuple(segments)
        self.name = name
        self.description = description

        k = len(self.segments)
        durations = np.array([s.duration for s in self.segments])
        t_end = np.cumsum(durations)
        t_start = np.concatenate([[0.0], t_end[:-1]])
        p0 = np.empty((k, 3))
        p1 = np.empty((k, 3))
        current = np.array(self.start)
        timeline: list[TimedSegment] = []
        poses: dict[str, Point] = {"start": self.start}
        for i, seg in enumerate(self.segments):
            p0[i] = current
            if isinstance(seg, Move):
                current = np.array(seg.to)
            p1[i] = current
            end_point: Point = (float(current[0]), float(current[1]), float(current[2]))
            timeline.append(
                TimedSegment(
                    index=i,
                    kind=seg.kind,
                    name=seg.name,
                    t_start=float(t_start[i]),
                    t_end=float(t_end[i]),
                    x_start=(float(p0[i, 0]), float(p0[i, 1]), float(p0[i, 2])),
                    x_end=end_point,
                    payload=seg.payload,
                )
            )
            if seg.name is not None:
                if seg.name in poses:
                    raise CycleFormatError(
                        f"duplicate segment name {seg.name!r}", segment=i, field="name"
                    )
                poses[seg.name] = end_point
        self._t0 = t_start
        self._t1 = t_end
        self._durations = durations
        self._p0 = p0
        self._p1 = p1
        self._payload = np.array([s.payload for s in self.segments], dtype=bool)
        self.timeline: tuple[TimedSegment, ...] = tuple(timeline)
        self.poses: dict[str, Point] = poses
        if check:
            check_workspace(self)

    # -- description --------------------------------------------------------------

    def __repr__(self) -> str:
        label = f" {self.name!r}" if self.name else ""
        return (
            f"<CartesianTrajectory{label}: {len(self.segments)} segments, "
            f"{self.duration:.3f} s, start {self.start}>"
        )

    @property
    def duration(self) -> float:
        """Total duration of the cycle [s]."""
        return float(self._t1[-1])

    @property
    def home(self) -> Point:
        """The start (home) point [m]; same as :attr:`start`."""
        return self.start

    @property
    def pick(self) -> Point | None:
        """The point of the segment named ``"pick"`` [m], or ``None``."""
        return self.poses.get("pick")

    @property
    def place(self) -> Point | None:
        """The point of the segment named ``"place"`` [m], or ``None``."""
        return self.poses.get("place")

    @property
    def end(self) -> Point:
        """The final point [m]."""
        return self.timeline[-1].x_end

    @property
    def moves(self) -> tuple[TimedSegment, ...]:
        """The moves on the time line."""
        return tuple(s for s in self.timeline if s.kind == "move")

    @property
    def rests(self) -> tuple[TimedSegment, ...]:
        """The rests on the time line."""
        return tuple(s for s in self.timeline if s.kind == "rest")

    @property
    def payload_intervals(self) -> list[tuple[float, float]]:
        """Time intervals [s] during which the payload is carried, consecutive payload
        segments merged, each half-open [t_start, t_end)."""
        out: list[tuple[float, float]] = []
        for seg in self.timeline:
            if not seg.payload:
                continue
            if out and out[-1][1] == seg.t_start:
                out[-1] = (out[-1][0], seg.t_end)
            else:
                out.append((seg.t_start, seg.t_end))
        return out

    def to_dict(self) -> dict[str, Any]:
        """The cycle in the file format (see the module docstring), JSON/TOML-ready."""
        out: dict[str, Any] = {}
        if self.name is not None:
            out["name"] = self.name
        if self.description is not None:
            out["description"] = self.description
        out["start"] = list(self.start)
        segs: list[dict[str, Any]] = []
        for seg in self.segments:
            d: dict[str, Any] = {"type": seg.kind}
            if isinstance(seg, Move):
                d["to"] = list(seg.to)
            d["duration"] = seg.duration
            if seg.payload:
                d["payload"] = True
            if seg.name is not None:
                d["name"] = seg.name
            segs.append(d)
        out["segments"] = segs
        return out

    # -- sampling ------------------------------------------------------------------

    #: Times within this of a segment boundary [s] belong to the later segment: the
    #: boundaries are cumulative sums of durations (0.2 + 0.2 + 0.2 = 0.6000000000000001),
    #: and a sample at k dt = 0.6 must not fall one sample short of the switch.
    BOUNDARY_TOLERANCE = 1e-9

    def _segment_index(self, tb: Array) -> NDArray[np.intp]:
        k = np.searchsorted(self._t1, tb + self.BOUNDARY_TOLERANCE, side="right")
        return np.clip(k, 0, len(self.segments) - 1)

    def _blend(self, t: ArrayLike) -> tuple[Array, Array, Array, Array, Array, bool]:
        tb, scalar = _times(t)
        k = self._segment_index(tb)
        dur = self._durations[k]
        r, r1, r2, r3 = quintic((tb - self._t0[k]) / dur)
        delta = self._p1[k] - self._p0[k]
        x = self._p0[k] + r[:, None] * delta
        return (
            x,
            (r1 / dur)[:, None] * delta,
            (r2 / dur**2)[:, None] * delta,
            (r3 / dur**3)[:, None] * delta,
            tb,
            scalar,
        )

    def sample(self, t: ArrayLike) -> tuple[Array, Array, Array]:
        """Cartesian reference at time(s) t [s] (Eqs. 17-18 per move).

        Returns X [m], dX/dt [m/s], d2X/dt2 [m/s^2]: each (3,) for a scalar t,
        (N, 3) for t of shape (N,).
        """
        x, dx, ddx, _, _, scalar = self._blend(t)
        if scalar:
            return x[0], dx[0], ddx[0]
        return x, dx, ddx

    def jerk(self, t: ArrayLike) -> Array:
        """d3X/dt3 [m/s^3] at time(s) t [s], (3,) or (N, 3).

        The jerk of a quintic move is discontinuous at the move's ends (60 Delta / t_f^3
        inside, 0 outside); at a boundary the later segment's value is returned.
        """
        _, _, _, jx, _, scalar = self._blend(t)
        return jx[0] if scalar else jx

    def payload_active(self, t: ArrayLike) -> NDArray[np.bool_] | bool:
        """Whether the payload is carried at time(s) t [s]: bool, or (N,) bool.

        Segments are half-open [t_start, t_end); before 0 the first segment's flag
        holds and after :attr:`duration` the last one's (like :meth:`sample`).
        """
        tb, scalar = _times(t)
        active = self._payload[self._segment_index(tb)]
        return bool(active[0]) if scalar else active

    def joint_reference(self, t: ArrayLike) -> tuple[Array, Array, Array]:
        """Joint references q_d [rad], dq_d [rad/s], ddq_d [rad/s^2] at time(s) t [s].

        q_d = IK(X(t)) (closed form), dq_d = J^-1 dX/dt and
        ddq_d = J^-1 (d2X/dt2 - dJ/dt dq_d) (paper Eq. 11 inverted), with the analytic
        Jacobian of :mod:`delta_pin.kinematics` (no finite differences). Each (3,)
        for a scalar t, (N, 3) for t of shape (N,); vectorised over t.
        """
        x, dx, ddx = self.sample(t)
        q = kinematics.inverse_kinematics(x, self.params)
        dq = kinematics.joint_velocity(q, dx, self.params)
        ddq = kinematics.joint_acceleration(q, dq, ddx, self.params)
        return q, dq, ddq

    def time_grid(self, dt: float = 1e-3, t_end: float | None = None) -> Array:
        """Uniform times k dt [s], k = 0..round(t_end / dt), ``t_end`` default :attr:`duration`."""
        if isinstance(dt, bool) or not (
            isinstance(dt, (int, float)) and math.isfinite(dt) and dt > 0.0
        ):
            raise InvalidInputError("dt", dt, "must be a finite step > 0 [s]")
        end = self.duration if t_end is None else float(t_end)
        if not (math.isfinite(end) and end >= 0.0):
            raise InvalidInputError("t_end", t_end, "must be a finite time >= 0 [s]")
        n = int(round(end / dt)) + 1
        return np.arange(n) * float(dt)

    def precompute(self, dt: float = 1e-3, t_end: float | None = None) -> SampledReference:
        """Cartesian and joint references on the grid t_k = k dt [s] up to ``t_end``
        (default :attr:`duration`), in one vectorised pass (the fast path for a
        1 kHz simulation: 10^4 samples take well under 0.1 s)."""
        t = self.time_grid(dt, t_end)
        x, dx, ddx = self.sample(t)
        q = kinematics.inverse_kinematics(x, self.params)
        dq = kinematics.joint_velocity(q, dx, self.params)
        ddq = kinematics.joint_acceleration(q, dq, ddx, self.params)
        payload = np.asarray(self.payload_active(t), dtype=bool)
        return SampledReference(t, float(dt), x, dx, ddx, q, dq, ddq, payload)


#: The cycles of this package are pick-and-place cycles; same class.
PickAndPlaceCycle = CartesianTrajectory


# --------------------------------------------------------------------------------------
# Workspace check


def _point_ok(
    x: Array, p: DeltaParameters, margin: float, joint_margin: float, min_measure: float
) -> NDArray[np.bool_]:
    """Per point (N, 3): reachable with margins and far enough from singularities."""
    ok = np.asarray(kinematics.is_reachable(x, p, margin=margin, joint_margin=joint_margin))
    ok = np.atleast_1d(ok).copy()
    if ok.any():
        xs = x[ok]
        q = kinematics.inverse_kinematics(xs, p)
        m = kinematics.singularity_measures(q, p, x=xs)
        ok[np.flatnonzero(ok)] = (m.serial.min(axis=1) >= min_measure) & (m.parallel >= min_measure)
    return ok


def _reason(
    x: Array, p: DeltaParameters, margin: float, joint_margin: float, min_measure: float
) -> str:
    """Why the single point x (3,) fails the check."""
    if x[2] >= 0.0:
        return "the platform must stay below the base (z < 0)"
    reach = kinematics.reachability(x, p)
    if (reach > -margin).any():
        i = int(np.argmax(reach))
        what = "out of reach" if reach[i] > 0.0 else "too close to full extension"
        return (
            f"chain {i + 1} {what}: its reachability {reach[i]:.4f} reaches the limit "
            f"-{margin:g} of the margin (arm nearly aligned with its forearm: workspace "
            "boundary, serial singularity)"
        )
    q = kinematics.inverse_kinematics(x, p)
    lo, hi = p.q_min + joint_margin, p.q_max - joint_margin
    out = (q < lo) | (q > hi)
    if out.any():
        i = int(np.argmax(out))
        return (
            f"joint {i + 1} angle {math.degrees(q[i]):.3f} deg leaves the joint range with "
            f"margin [{math.degrees(lo):.3f}, {math.degrees(hi):.3f}] deg"
        )
    m = kinematics.singularity_measures(q, p, x=x)
    if (m.serial < min_measure).any():
        i = int(np.argmin(m.serial))
        return (
            f"near a serial singularity: chain {i + 1} measure {m.serial[i]:.4f} < {min_measure:g}"
        )
    if m.parallel < min_measure:
        return f"near a parallel singularity: measure {float(m.parallel):.4f} < {min_measure:g}"
    return "not in the robot's assembly mode (forward kinematics returns another point)"


def check_workspace(
    traj: CartesianTrajectory,
    params: DeltaParameters | None = None,
    margin: float = DEFAULT_MARGIN,
    dt: float = DEFAULT_CHECK_DT,
    *,
    joint_margin: float = DEFAULT_JOINT_MARGIN,
    min_measure: float = DEFAULT_MIN_MEASURE,
    time_tol: float = 1e-9,
) -> None:
    """Check that the whole path stays in the workspace with margins.

    The path is sampled every ``dt`` [s] (plus every segment boundary and the end).
    A point passes when :func:`delta_pin.kinematics.is_reachable` holds with the
    reachability ``margin`` (dimensionless, see
    :func:`~delta_pin.kinematics.reachability`) and ``joint_margin`` [rad], and both
    normalised singularity measures (:func:`~delta_pin.kinematics.singularity_measures`)
    are >= ``min_measure``. The first failing sample is then located by bisection
    against the last passing one, to ``time_tol`` [s].

    Args:
        traj: the trajectory.
        params: the robot; ``None`` uses ``traj.params``.

    Raises:
        WorkspaceViolationError: at the first offending time [s] and point [m],
            with the reason (unreachable chain, joint range, singularity).
    """
    p = traj.params if params is None else params
    if isinstance(dt, bool) or not (
        isinstance(dt, (int, float)) and math.isfinite(dt) and dt > 0.0
    ):
        raise InvalidInputError("dt", dt, "must be a finite step > 0 [s]")
    for name, value in (("margin", margin), ("joint_margin", joint_margin)):
        if not math.isfinite(value):
            raise InvalidInputError(name, value, "must be finite")
    boundaries = np.concatenate([[0.0], traj._t1])
    t = np.union1d(np.arange(int(math.ceil(traj.duration / dt)) + 1) * dt, boundaries)
    t = t[t <= traj.duration]
    x, _, _ = traj.sample(t)
    ok = _point_ok(x, p, margin, joint_margin, min_measure)
    if ok.all():
        return
    k = int(np.argmin(ok))
    t_bad, x_bad = float(t[k]), x[k]
    if k > 0:
        lo, hi = float(t[k - 1]), t_bad
        while hi - lo > time_tol:
            mid = 0.5 * (lo + hi)
            xm = traj.sample(mid)[0]
            if _point_ok(xm[None], p, margin, joint_margin, min_measure)[0]:
                lo = mid
            else:
                hi = mid
        t_bad, x_bad = hi, traj.sample(hi)[0]
    raise WorkspaceViolationError(
        t_bad, x_bad, _reason(x_bad, p, margin, joint_margin, min_measure)
    )


# --------------------------------------------------------------------------------------
# The default cycle (paper Fig. 4)

# The default pick-and-place cycle in the file format (see :func:`default_cycle`); private so
# that nobody mutates it: use ``default_cycle().to_dict()`` for a copy.
_DEFAULT_CYCLE: dict[str, Any] = {
    "name": "default pick-and-place",
    "description": (
        "Paper Fig. 4-like pick-and-place: home (0, 0, -0.62) m, pick (-0.15, 0, -0.70) m, "
        "place (0.15, 0, -0.70) m, 0.08 m lifts, 3 s rests at pick and place; the 1 kg "
        "payload of scenario 2 is carried from the end of the pick rest to the end of the "
        "place rest."
    ),
    "start": [0.0, 0.0, -0.62],
    "segments": [
        {"type": "move", "to": [-0.15, 0.0, -0.62], "duration": 0.5, "name": "above_pick"},
        {"type": "move", "to": [-0.15, 0.0, -0.70], "duration": 0.4, "name": "pick_descent"},
        {"type": "rest", "duration": 3.0, "name": "pick"},
        {
            "type": "move",
            "to": [-0.15, 0.0, -0.62],
            "duration": 0.4,
            "payload": True,
            "name": "pick_lift",
        },
        {
            "type": "move",
            "to": [0.15, 0.0, -0.62],
            "duration": 0.7,
            "payload": True,
            "name": "above_place",
        },
        {
            "type": "move",
            "to": [0.15, 0.0, -0.70],
            "duration": 0.4,
            "payload": True,
            "name": "place_descent",
        },
        {"type": "rest", "duration": 3.0, "payload": True, "name": "place"},
        {"type": "move", "to": [0.15, 0.0, -0.62], "duration": 0.4, "name": "place_lift"},
        {"type": "move", "to": [0.0, 0.0, -0.62], "duration": 0.5, "name": "home"},
        {"type": "rest", "duration": 0.5, "name": "end"},
    ],
}


def default_cycle(
    params: DeltaParameters | None = None, *, check: bool = True
) -> CartesianTrajectory:
    """The default pick-and-place cycle, shaped like the paper's Fig. 4.

    Points [m]: home/start H = (0, 0, -0.62), pick P = (-0.15, 0, -0.70),
    place D = (0.15, 0, -0.70); the lifts are 0.08 m (above pick (-0.15, 0, -0.62),
    above place (0.15, 0, -0.62)), pick and place are 0.30 m apart. Every move is a
    quintic (Eqs. 17-18):

    ====  =============  ====================  ========  ===============  =======
    #     name           to [m]                t_f [s]   interval [s]     payload
    ====  =============  ====================  ========  ===============  =======
    0     above_pick     (-0.15, 0, -0.62)     0.5       0.0 - 0.5        no
    1     pick_descent   (-0.15, 0, -0.70)     0.4       0.5 - 0.9        no
    2     pick (rest)    --                    3.0       0.9 - 3.9        no
    3     pick_lift      (-0.15, 0, -0.62)     0.4       3.9 - 4.3        yes
    4     above_place    (0.15, 0, -0.62)      0.7       4.3 - 5.0        yes
    5     place_descent  (0.15, 0, -0.70)      0.4       5.0 - 5.4        yes
    6     place (rest)   --                    3.0       5.4 - 8.4        yes
    7     place_lift     (0.15, 0, -0.62)      0.4       8.4 - 8.8        no
    8     home           (0, 0, -0.62)         0.5       8.8 - 9.3        no
    9     end (rest)     --                    0.5       9.3 - 9.8        no
    ====  =============  ====================  ========  ===============  =======

    Total 9.8 s. Payload (scenario 2): gripped at the end of the pick rest and
    released at the end of the place rest, i.e. carried on [3.9, 8.4) s (lift,
    transfer, descent and the place rest). The pick rest is thus a steady state
    without load and the place rest one with the load. Peak Cartesian speed
    0.80 m/s and acceleration 3.5 m/s^2 (transfer and home moves).

    Args:
        params: the robot (``None``: the paper's); the cycle is checked against it.
        check: run :func:`check_workspace`.
    """
    return cycle_from_dict(_DEFAULT_CYCLE, params, source=None, check=check)


# --------------------------------------------------------------------------------------
# Files

_TOP_KEYS = {"name", "description", "start", "segments"}
_SEGMENT_KEYS = {
    "move": {"type", "to", "duration", "payload", "name"},
    "rest": {"type", "duration", "payload", "name"},
}


def cycle_from_dict(
    data: Mapping[str, Any],
    params: DeltaParameters | None = None,
    *,
    source: str | Path | None = None,
    check: bool = True,
) -> CartesianTrajectory:
    """Build a cycle from its file-format dictionary (see the module docstring).

    ``source`` (a file name) is quoted in the errors. Raises :class:`CycleFormatError`
    for unknown keys, missing fields, wrong types, non-positive durations, vectors
    of the wrong length and NaN, naming the segment index and the field.
    """
    if not isinstance(data, Mapping):
        raise CycleFormatError(
            f"the top level must be a table / object, got {type(data).__name__}", path=source
        )
    unknown = sorted(set(data) - _TOP_KEYS)
    if unknown:
        raise CycleFormatError(
            f"unknown key(s) {unknown}; allowed: {sorted(_TOP_KEYS)}", path=source, field=unknown[0]
        )
    for key in ("start", "segments"):
        if key not in data:
            raise CycleFormatError("missing required field", path=source, field=key)
    for key in ("name", "description"):
        if key in data and not isinstance(data[key], str):
            raise CycleFormatError(f"must be a string, got {data[key]!r}", path=source, field=key)
    try:
        start = _check_point(data["start"], "start")
    except CycleFormatError as exc:
        raise CycleFormatError(exc.reason, path=source, field="start") from None
    raw = data["segments"]
    if isinstance(raw, (str, bytes, Mapping)) or not isinstance(raw, Sequence):
        raise CycleFormatError(
            "must be a list of segment tables ([[segments]] in TOML)", path=source, field="segments"
        )
    if len(raw) == 0:
        raise CycleFormatError("a cycle needs at least one segment", path=source, field="segments")
    segments: list[Segment] = []
    for i, item in enumerate(raw):
        segments.append(_segment_from_dict(item, i, source))
    try:
        traj = CartesianTrajectory(
            start,
            segments,
            params,
            name=data.get("name"),
            description=data.get("description"),
            check=False,
        )
    except CycleFormatError as exc:
        raise CycleFormatError(
            exc.reason, path=source, segment=exc.segment, field=exc.field
        ) from None
    if check:
        check_workspace(traj)
    return traj


def _segment_from_dict(item: Any, i: int, source: str | Path | None) -> Segment:
    if not isinstance(item, Mapping):
        raise CycleFormatError(
            f"must be a table / object, got {type(item).__name__}", path=source, segment=i
        )
    if "type" not in item:
        raise CycleFormatError(
            "missing required field ('move' or 'rest')", path=source, segment=i, field="type"
        )
    kind = item["type"]
    if kind not in _SEGMENT_KEYS:
        raise CycleFormatError(
            f"must be 'move' or 'rest', got {kind!r}", path=source, segment=i, field="type"
        )
    allowed = _SEGMENT_KEYS[kind]
    unknown = sorted(set(item) - allowed)
    if unknown:
        raise CycleFormatError(
            f"unknown key(s) {unknown} for a {kind}; allowed: {sorted(allowed)}",
            path=source,
            segment=i,
            field=unknown[0],
        )
    required = ("to", "duration") if kind == "move" else ("duration",)
    for key in required:
        if key not in item:
            raise CycleFormatError(
                f"missing required field of a {kind}", path=source, segment=i, field=key
            )
    try:
        if kind == "move":
            return Move(
                to=item["to"],
                duration=item["duration"],
                payload=item.get("payload", False),
                name=item.get("name"),
            )
        return Rest(
            duration=item["duration"], payload=item.get("payload", False), name=item.get("name")
        )
    except CycleFormatError as exc:
        raise CycleFormatError(exc.reason, path=source, segment=i, field=exc.field) from None


def load_cycle(
    path: str | Path, params: DeltaParameters | None = None, *, check: bool = True
) -> CartesianTrajectory:
    """Read a cycle from a ``.toml`` or ``.json`` file (format in the module docstring).

    Raises :class:`CycleFormatError` naming the file (and the segment index and
    field for a bad entry) and, unless ``check=False``,
    :class:`~delta_pin.errors.WorkspaceViolationError` for a path leaving the workspace.
    """
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in (".toml", ".json"):
        raise CycleFormatError(
            f"unsupported file type {path.suffix!r}; use .toml or .json", path=path
        )
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise CycleFormatError(f"cannot read the file: {exc}", path=path) from exc
    try:
        data = tomllib.loads(text) if suffix == ".toml" else json.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise CycleFormatError(f"invalid TOML: {exc}", path=path) from exc
    except json.JSONDecodeError as exc:
        raise CycleFormatError(
            f"invalid JSON at line {exc.lineno}, column {exc.colno}: {exc.msg}", path=path
        ) from exc
    return cycle_from_dict(data, params, source=path, check=check)


def _toml_value(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (int, float)):
        return repr(float(value))
    if isinstance(value, str):
        return json.dumps(value)
    if isinstance(value, list):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    raise TypeError(f"cannot write {value!r} to TOML")  # pragma: no cover


def save_cycle(traj: CartesianTrajectory, path: str | Path) -> Path:
    """Write a cycle to ``path`` (.toml or .json by suffix) in the format of
    :func:`load_cycle`; returns the path. Floats are written with ``repr``, so a
    round trip is exact."""
    path = Path(path)
    data = traj.to_dict()
    suffix = path.suffix.lower()
    if suffix == ".json":
        path.write_text(json.dumps(data, indent=2) + "\n", encoding="utf-8")
        return path
    if suffix != ".toml":
        raise CycleFormatError(
            f"unsupported file type {path.suffix!r}; use .toml or .json", path=path
        )
    lines = ["# delta-pin cycle. Units: positions [m], durations [s]."]
    for key in ("name", "description", "start"):
        if key in data:
            lines.append(f"{key} = {_toml_value(data[key])}")
    for seg in data["segments"]:
        lines.append("")
        lines.append("[[segments]]")
        lines.extend(f"{k} = {_toml_value(v)}" for k, v in seg.items())
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return path
