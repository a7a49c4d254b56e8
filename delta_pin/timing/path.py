"""The geometric path a timing is planned along: the straight lines of a cycle's moves,
with its rests and payload flags kept, from the registry :data:`PATHS` or a cycle file.
Positions [m], times [s]."""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path
from types import MappingProxyType
from typing import Any

from ..errors import InvalidParameterError
from ..robot.parameters import DeltaParameters, as_params, workspace_scale
from ..trajectory.cycle import CartesianTrajectory, default_cycle
from ..trajectory.io import load_cycle
from ..trajectory.segments import Move, Rest
from ..typing import Point

__all__ = [
    "Line",
    "PathKind",
    "PATHS",
    "TEST_PATH_MM",
    "describe",
    "geometric_path",
    "lines",
    "test_path",
]

#: The standard pick-and-place test path [mm]: up, across, down (and back the same way).
TEST_PATH_MM = (25.0, 305.0, 25.0)


@dataclass(frozen=True)
class Line:
    """One straight move of a path: ``start`` to ``end`` [m], ``index`` of its segment in
    the cycle, the payload flag and the name of the move."""

    index: int
    start: Point
    end: Point
    payload: bool
    name: str | None

    @property
    def length(self) -> float:
        """|end - start| [m]."""
        return math.dist(self.start, self.end)


def test_path(params: DeltaParameters | None = None) -> CartesianTrajectory:
    """The standard pick-and-place test path: from the default cycle's pick point (scaled
    to the robot), 25 mm up, 305 mm across (+x), 25 mm down with the payload, then back
    the same way without it. The lengths are not scaled with the robot. The durations
    (0.2 s a lift, 0.5 s across) are only the quintic timing :func:`~.check.uniform_scaling`
    starts from; the planner replaces them."""
    robot = as_params(params)
    s = workspace_scale(robot)
    up, across, _ = (v / 1000.0 for v in TEST_PATH_MM)
    z = -0.70 * s
    x0 = -0.5 * across
    a, b = (x0, 0.0, z), (x0 + across, 0.0, z)
    a_up, b_up = (a[0], 0.0, z + up), (b[0], 0.0, z + up)
    segments = [
        Move(a_up, 0.2, True, "lift"),
        Move(b_up, 0.5, True, "across"),
        Move(b, 0.2, True, "place"),
        Move(b_up, 0.2, False, "lift_back"),
        Move(a_up, 0.5, False, "across_back"),
        Move(a, 0.2, False, "pick"),
    ]
    return CartesianTrajectory(
        a,
        segments,
        robot,
        name="pick-and-place test path",
        description="25 mm up, 305 mm across, 25 mm down with the payload, and back without it",
    )


@dataclass(frozen=True)
class PathKind:
    """One entry of :data:`PATHS`: a named path and how to build it for a robot."""

    name: str
    help: str
    build: Callable[[DeltaParameters | None], CartesianTrajectory]


#: The named paths (the CLI's ``--path`` choices); a cycle file is the other source.
PATHS: Mapping[str, PathKind] = MappingProxyType(
    {
        "default": PathKind(
            "default",
            "the default cycle's moves and rests (scaled to the robot)",
            lambda p: default_cycle(p),
        ),
        "test": PathKind(
            "test",
            "the standard test path: 25 mm up, 305 mm across, 25 mm down, and back",
            test_path,
        ),
    }
)


def geometric_path(
    path: str | Path | CartesianTrajectory, params: DeltaParameters | None = None
) -> CartesianTrajectory:
    """The cycle whose moves give the path: a name of :data:`PATHS`, a cycle file (.toml /
    .json) or a :class:`CartesianTrajectory` of moves and rests.

    Raises:
        InvalidParameterError: an unknown name, or a cycle with a sampled segment (its
            timing is already planned).
        CycleFormatError, WorkspaceViolationError: a bad cycle file.
    """
    if isinstance(path, CartesianTrajectory):
        cycle = path
    elif isinstance(path, str) and path in PATHS:
        cycle = PATHS[path].build(params)
    elif isinstance(path, (str, Path)) and Path(path).suffix.lower() in (".toml", ".json"):
        cycle = load_cycle(path, params)
    else:
        raise InvalidParameterError(
            "path", path, f"one of {sorted(PATHS)}, a cycle file (.toml / .json) or a cycle"
        )
    for i, seg in enumerate(cycle.segments):
        if not isinstance(seg, (Move, Rest)):
            raise InvalidParameterError(
                f"path segments[{i}]", seg.kind, "a move or a rest (a sampled segment is timed)"
            )
    return cycle


def lines(cycle: CartesianTrajectory) -> list[Line]:
    """The straight lines of ``cycle``'s moves, in order (a move of zero length is left
    out of the plan and kept as a rest of its duration)."""
    out = []
    for seg in cycle.timeline:
        if seg.kind == "move" and seg.distance > 0.0:
            out.append(Line(seg.index, seg.x_start, seg.x_end, seg.payload, seg.name))
    return out


def describe(cycle: CartesianTrajectory) -> dict[str, Any]:
    """The path's name, its number of lines and their total length [m]."""
    ls = lines(cycle)
    return {
        "name": cycle.name,
        "lines": len(ls),
        "length_m": sum(line.length for line in ls),
        "rests_s": sum(s.duration for s in cycle.rests),
    }
