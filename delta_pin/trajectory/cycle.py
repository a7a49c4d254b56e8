"""A pick-and-place cycle in Cartesian space: quintic moves and rests (paper Eqs. 17-18)
on one time line, the joint references they induce, and the default cycle (the
packaged ``default_cycle.toml``, scaled to the robot). Positions [m], times [s], angles
[rad]."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from dataclasses import replace as dc_replace
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..defaults import CONTROL_DT_S
from ..errors import DefaultCycleError, InvalidParameterError, WorkspaceViolationError, shown
from ..robot.parameters import DeltaParameters, as_params, workspace_scale
from ..robot.reference import joint_reference
from ..typing import Array, Point
from ..validation import allocation, non_negative, positive, samples
from .fileformat import CycleSpec, cycle_dict, decode, parse_cycle
from .sampled import Sampled, Segment, hermite
from .segments import CycleFormatError, Move, Rest, TimedSegment, point_field, quintic
from .workspace import check_workspace

__all__ = [
    "CartesianTrajectory",
    "PickAndPlaceCycle",
    "SampledReference",
    "cycle_from_dict",
    "default_cycle",
    "DEFAULT_CYCLE_FILE",
    "REFERENCE_BYTES",
]

#: The default cycle's file, shipped inside the package.
DEFAULT_CYCLE_FILE = "default_cycle.toml"
#: Peak memory of :meth:`CartesianTrajectory.precompute` per sample [bytes] (measured:
#: 872; 153 of them kept), for the size check before it allocates.
REFERENCE_BYTES = 900.0


@dataclass(frozen=True)
class SampledReference:
    """A trajectory precomputed on a uniform time grid (:meth:`CartesianTrajectory.precompute`).

    Attributes:
        t: sample times [s], (N,), t[k] = k dt.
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
    """A cycle of quintic moves, rests and sampled segments in Cartesian space (Eqs. 17-18).

    Args:
        start: the platform position at t = 0 [m].
        segments: the :class:`Move`, :class:`Rest` and
            :class:`~delta_pin.trajectory.sampled.Sampled` segments, in order (at least one;
            a sampled one starts where the cycle is, to 1e-9 m).
        params: the robot (``None``: the paper's), for the joint references and the
            workspace check.
        name, description: optional labels.
        check: run :func:`check_workspace` with its defaults (raises
            :class:`~delta_pin.errors.WorkspaceViolationError`).

    Before 0 the start point holds, after :attr:`duration` the final point, at rest.
    Segments are half-open [t_start, t_end): at a boundary the later one applies
    (position, velocity and acceleration are continuous there).
    """

    #: Times within this of a segment boundary [s] belong to the later segment, so that
    #: a sum of durations rounded in floating point does not move a switch by a sample.
    BOUNDARY_TOLERANCE = 1e-9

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
        self.start: Point = point_field(start, "start")
        if isinstance(segments, (str, bytes)) or not isinstance(segments, Sequence):
            raise CycleFormatError(
                "must be a list of Move / Rest / Sampled segments", field="segments"
            )
        if len(segments) == 0:
            raise CycleFormatError("a cycle needs at least one segment", field="segments")
        for i, seg in enumerate(segments):
            if not isinstance(seg, (Move, Rest, Sampled)):
                raise CycleFormatError(
                    f"must be a Move, a Rest or a Sampled, got {type(seg).__name__}", segment=i
                )
        self.segments: tuple[Segment, ...] = tuple(segments)
        self.name = name
        self.description = description

        durations = np.array([s.duration for s in self.segments])
        t_end = np.cumsum(durations)
        t_start = np.concatenate([[0.0], t_end[:-1]])
        ends = []
        current = self.start
        for i, seg in enumerate(self.segments):
            if isinstance(seg, Sampled) and math.dist(seg.points[0], current) > 1e-9:
                raise CycleFormatError(
                    f"the first point {seg.points[0]} m must be where the cycle is when the "
                    f"segment starts, {current} m",
                    segment=i,
                    field="points",
                )
            current = current if isinstance(seg, Rest) else seg.to
            ends.append(current)
        starts = [self.start, *ends[:-1]]
        self.timeline: tuple[TimedSegment, ...] = tuple(
            TimedSegment(i, s.kind, s.name, float(a), float(b), x0, x1, s.payload)
            for i, (s, a, b, x0, x1) in enumerate(
                zip(self.segments, t_start, t_end, starts, ends, strict=True)
            )
        )
        self.poses: dict[str, Point] = {"start": self.start}
        for timed in self.timeline:
            if timed.name is not None:
                if timed.name in self.poses:
                    raise CycleFormatError(
                        f"duplicate segment name {shown(timed.name)}",
                        segment=timed.index,
                        field="name",
                    )
                self.poses[timed.name] = timed.x_end
        self._t0 = t_start
        self._t1 = t_end
        self._durations = durations
        self._p0 = np.array(starts, dtype=float)
        self._p1 = np.array(ends, dtype=float)
        self._payload = np.array([s.payload for s in self.segments], dtype=bool)
        self._sampled = {
            i: s.arrays() for i, s in enumerate(self.segments) if isinstance(s, Sampled)
        }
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
        """The moves on the time line (the quintic and the sampled ones)."""
        return tuple(s for s in self.timeline if s.kind != "rest")

    @property
    def rests(self) -> tuple[TimedSegment, ...]:
        """The rests on the time line."""
        return tuple(s for s in self.timeline if s.kind == "rest")

    @property
    def payload_intervals(self) -> list[tuple[float, float]]:
        """Half-open time intervals [s] during which the payload is carried
        (consecutive payload segments merged)."""
        out: list[tuple[float, float]] = []
        for seg in self.timeline:
            if not seg.payload:
                continue
            if out and out[-1][1] == seg.t_start:
                out[-1] = (out[-1][0], seg.t_end)
            else:
                out.append((seg.t_start, seg.t_end))
        return out

    def to_dict(self, *, units: bool = False) -> dict[str, Any]:
        """The cycle in the file format (:mod:`delta_pin.trajectory.fileformat`); with
        ``units``, its fields spelt with their unit (``start_m``, ``to_m``, ``duration_s``:
        how a results file embeds it; :func:`cycle_from_dict` reads both)."""
        spec = CycleSpec(self.start, self.segments, self.name, self.description)
        return cycle_dict(spec, units=units)

    def with_payload(self, flags: Sequence[bool]) -> CartesianTrajectory:
        """The same cycle with segment i's payload flag ``flags[i]`` (one a segment),
        unchecked (the path is this one's)."""
        if len(flags) != len(self.segments):
            raise InvalidParameterError(
                "flags", flags, f"one payload flag a segment ({len(self.segments)})"
            )
        pairs = zip(self.segments, flags, strict=True)
        segments = [dc_replace(seg, payload=bool(f)) for seg, f in pairs]
        return CartesianTrajectory(
            self.start, segments, self.params, name=self.name, description=self.description,
            check=False,
        )  # fmt: skip

    # -- sampling ------------------------------------------------------------------

    def _segment_index(self, tb: Array) -> NDArray[np.intp]:
        k = np.searchsorted(self._t1, tb + self.BOUNDARY_TOLERANCE, side="right")
        return np.clip(k, 0, len(self.segments) - 1)

    def _blend(self, t: ArrayLike) -> tuple[Array, Array, Array, Array, bool]:
        tb, scalar = samples("t", t, "s")
        k = self._segment_index(tb)
        dur = self._durations[k]
        r, r1, r2, r3 = quintic((tb - self._t0[k]) / dur)
        delta = self._p1[k] - self._p0[k]
        x = self._p0[k] + r[:, None] * delta
        dx = (r1 / dur)[:, None] * delta
        ddx = (r2 / dur**2)[:, None] * delta
        jx = (r3 / dur**3)[:, None] * delta
        for i, seg in self._sampled.items():
            at = k == i
            if at.any():
                x[at], dx[at], ddx[at], jx[at] = hermite(seg, tb[at] - self._t0[i])
        return x, dx, ddx, jx, scalar

    def sample(self, t: ArrayLike) -> tuple[Array, Array, Array]:
        """Cartesian reference at time(s) t [s] (Eqs. 17-18 per move, cubic Hermite pieces
        in a sampled segment): X [m],
        dX/dt [m/s], d2X/dt2 [m/s^2], each (3,) for a scalar t, else (N, 3)."""
        x, dx, ddx, _, scalar = self._blend(t)
        if scalar:
            return x[0], dx[0], ddx[0]
        return x, dx, ddx

    def jerk(self, t: ArrayLike) -> Array:
        """d3X/dt3 [m/s^3] at time(s) t [s], (3,) or (N, 3); it jumps at the ends of
        each move and between a sampled segment's samples (the later value at a boundary)."""
        _, _, _, jx, scalar = self._blend(t)
        return jx[0] if scalar else jx

    def payload_active(self, t: ArrayLike) -> NDArray[np.bool_] | bool:
        """Whether the payload is carried at time(s) t [s]: bool, or (N,) bool (before 0
        the first segment's flag holds, after :attr:`duration` the last one's)."""
        tb, scalar = samples("t", t, "s")
        active = self._payload[self._segment_index(tb)]
        return bool(active[0]) if scalar else active

    def joint_reference(self, t: ArrayLike) -> tuple[Array, Array, Array]:
        """Joint references q_d [rad], dq_d [rad/s], ddq_d [rad/s^2] at time(s) t [s].

        q_d = IK(X), dq_d = J^-1 dX/dt, ddq_d = J^-1 (d2X/dt2 - dJ/dt dq_d) (Eq. 11
        inverted), chain by chain (:func:`~delta_pin.robot.reference.joint_reference`);
        (3,) each for a scalar t, else (N, 3).
        """
        return self._joints(*self.sample(t))

    def _joints(self, x: Array, dx: Array, ddx: Array) -> tuple[Array, Array, Array]:
        return joint_reference(x, dx, ddx, self.params)

    def time_grid(
        self, dt: float = CONTROL_DT_S, t_end: float | None = None, *, max_bytes: int | None = None
    ) -> Array:
        """Times k dt [s], k = 0..round(t_end / dt), ``t_end`` [s] default :attr:`duration`.

        Raises :class:`~delta_pin.errors.SizeLimitError` before allocating a grid beyond
        :func:`~delta_pin.validation.max_bytes` (``max_bytes``)."""
        n = self._grid_size(dt, t_end, 8.0, max_bytes)
        return np.arange(n, dtype=float) * float(dt)

    def _grid_size(
        self, dt: float, t_end: float | None, bytes_each: float, limit: int | None
    ) -> int:
        step = positive("dt", dt, "s")
        end = self.duration if t_end is None else non_negative("t_end", t_end, "s")
        ratio = end / step
        count = float(round(ratio) + 1) if ratio < 1e300 else math.inf
        over = f"over t_end = {end:g} s" if t_end is not None else f"over the cycle's {end:g} s"
        return allocation("dt", step, count, bytes_each, limit, over)

    def precompute(
        self, dt: float = CONTROL_DT_S, t_end: float | None = None, *, max_bytes: int | None = None
    ) -> SampledReference:
        """Cartesian and joint references on :meth:`time_grid` in one vectorised pass.

        Its size is checked first (:data:`REFERENCE_BYTES` a sample, against
        :func:`~delta_pin.validation.max_bytes`; :class:`~delta_pin.errors.SizeLimitError`)."""
        self._grid_size(dt, t_end, REFERENCE_BYTES, max_bytes)
        t = self.time_grid(dt, t_end, max_bytes=max_bytes)
        x, dx, ddx = self.sample(t)
        q, dq, ddq = self._joints(x, dx, ddx)
        payload = np.asarray(self.payload_active(t), dtype=bool)
        return SampledReference(t, float(dt), x, dx, ddx, q, dq, ddq, payload)


#: The cycles of this package are pick-and-place cycles; same class.
PickAndPlaceCycle = CartesianTrajectory


def cycle_from_dict(
    data: Mapping[str, Any],
    params: DeltaParameters | None = None,
    *,
    source: str | Path | None = None,
    check: bool = True,
) -> CartesianTrajectory:
    """A cycle from its file-format dictionary (:mod:`delta_pin.trajectory.fileformat`).

    Raises:
        CycleFormatError: a bad field, naming ``source`` (a file), the segment and field.
        WorkspaceViolationError: unless ``check=False``, a path leaving the workspace.
    """
    spec = parse_cycle(data, source)
    try:
        traj = CartesianTrajectory(
            spec.start,
            spec.segments,
            params,
            name=spec.name,
            description=spec.description,
            check=False,
        )
    except CycleFormatError as exc:
        raise exc.located(source) from None
    if check:
        check_workspace(traj)
    return traj


def default_cycle(
    params: DeltaParameters | None = None, *, check: bool = True
) -> CartesianTrajectory:
    """The default pick-and-place cycle, shaped like the paper's Fig. 4, for the robot
    ``params``: the packaged ``default_cycle.toml`` (positions [m] for the paper's robot,
    durations [s]; its segments are tabled in docs/reproducing.md) with every position multiplied
    by s = :func:`~delta_pin.robot.parameters.workspace_scale` (``params``), the factor
    of the named poses. Durations, payload flags and names are kept, so the time line is
    the same for every robot and Cartesian velocities [m/s] and accelerations [m/s^2]
    scale by s (rule and reason: ``docs/trajectory.md``). For the paper's robot s = 1.0
    and the cycle is the file's, bit for bit; for another one the description says s.

    Args:
        params: the robot (``None``: the paper's); the cycle is checked against it.
        check: run :func:`check_workspace`.

    Raises:
        DefaultCycleError: with ``check``, the scaled cycle leaves this robot's workspace
            (a :class:`~delta_pin.errors.WorkspaceViolationError` naming the robot's
            geometry, joint range and s).
    """
    file = resources.files("delta_pin.trajectory").joinpath(DEFAULT_CYCLE_FILE)
    spec = parse_cycle(decode(file.read_text(encoding="utf-8"), DEFAULT_CYCLE_FILE))
    robot = as_params(params)
    s = workspace_scale(robot)
    if s != 1.0:
        spec = _scaled(spec, s, robot)
    traj = CartesianTrajectory(
        spec.start, spec.segments, params, name=spec.name, description=spec.description, check=False
    )
    if check:
        try:
            check_workspace(traj)
        except WorkspaceViolationError as exc:
            raise DefaultCycleError(exc.time, exc.point, exc.reason, robot, s) from None
    return traj


def _scaled(spec: CycleSpec, s: float, robot: DeltaParameters) -> CycleSpec:
    """``spec`` with every position [m] times ``s``; durations, flags and names kept."""

    def times(x: Point) -> Point:
        return (s * x[0], s * x[1], s * x[2])

    segments = tuple(
        Move(times(seg.to), seg.duration, seg.payload, seg.name) if isinstance(seg, Move) else seg
        for seg in spec.segments
    )
    note = (
        f"Scaled to this robot (L + l = {robot.L + robot.l:g} m): every position times "
        f"s = {s:.6g}, durations unchanged."
    )
    described = note if spec.description is None else f"{spec.description} {note}"
    return CycleSpec(times(spec.start), segments, spec.name, described)
