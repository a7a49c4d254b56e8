"""The check run on a path before a simulation: it stays reachable, inside the joint
range and away from singularities, with margins."""

from __future__ import annotations

import math
from typing import Protocol

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..defaults import CONTROL_DT_S
from ..errors import WorkspaceViolationError
from ..robot import kinematics
from ..robot.parameters import DeltaParameters
from ..typing import Array
from ..validation import allocation, positive, real
from .segments import TimedSegment

__all__ = [
    "check_workspace",
    "DEFAULT_MARGIN",
    "DEFAULT_JOINT_MARGIN",
    "DEFAULT_MIN_MEASURE",
    "DEFAULT_CHECK_DT",
]

#: Reachability margin (dimensionless, :func:`delta_pin.kinematics.reachability`): each
#: chain keeps |C| / sqrt(A^2 + B^2) <= 0.95, its arm 18.2 deg from its forearm's line.
DEFAULT_MARGIN = 0.05
#: Joint margin inside [q_min, q_max] [rad] (2 deg).
DEFAULT_JOINT_MARGIN = math.radians(2.0)
#: Lower bound of both normalised singularity measures
#: (:func:`delta_pin.kinematics.singularity_measures`: 1 far from singular, 0 singular).
DEFAULT_MIN_MEASURE = 0.05
#: Sampling step of :func:`check_workspace` [s].
DEFAULT_CHECK_DT = CONTROL_DT_S
#: Peak memory of :func:`check_workspace` per sample [bytes] (measured: 540), for the size
#: check before it allocates.
CHECK_BYTES = 600.0


class _Path(Protocol):
    """What the check reads of a trajectory (a :class:`CartesianTrajectory`)."""

    params: DeltaParameters
    timeline: tuple[TimedSegment, ...]

    @property
    def duration(self) -> float: ...

    def sample(self, t: ArrayLike) -> tuple[Array, Array, Array]: ...


def _point_ok(
    x: Array, p: DeltaParameters, margin: float, joint_margin: float, min_measure: float
) -> NDArray[np.bool_]:
    """Per point (N, 3): reachable with margins and far enough from singularities."""
    ok: NDArray[np.bool_] = np.asarray(
        kinematics.is_reachable(x, p, margin=margin, joint_margin=joint_margin)
    )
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


def _check_times(traj: _Path, step: float) -> Array:
    """The sample times of the check: k dt within each move, and every segment boundary
    (a rest holds one point, so its ends stand for it: a long rest costs nothing)."""
    moves = [s for s in traj.timeline if s.kind != "rest"]
    with np.errstate(over="ignore", invalid="ignore"):  # t / dt overflowing: counted as NaN
        lo = np.ceil(np.array([s.t_start for s in moves]) / step)
        hi = np.floor(np.array([s.t_end for s in moves]) / step)
        count = float(np.maximum(hi - lo + 1.0, 0.0).sum()) + len(traj.timeline) + 1.0
    if moves:
        longest = max(moves, key=lambda s: s.duration)
        what = f"segments[{longest.index}], a move of {longest.duration:g} s"
        detail = f"for the workspace check of the moves (the longest: {what})"
        allocation("dt", step, count, CHECK_BYTES, None, detail)
    grids = [np.arange(a, b + 1.0) * step for a, b in zip(lo, hi, strict=True) if b >= a]
    boundaries = [0.0] + [s.t_end for s in traj.timeline]
    t = np.union1d(np.concatenate([np.asarray(boundaries), *grids]), boundaries)
    return t[t <= traj.duration]


def check_workspace(
    traj: _Path,
    params: DeltaParameters | None = None,
    margin: float = DEFAULT_MARGIN,
    dt: float = DEFAULT_CHECK_DT,
    *,
    joint_margin: float = DEFAULT_JOINT_MARGIN,
    min_measure: float = DEFAULT_MIN_MEASURE,
    time_tol: float = 1e-9,
) -> None:
    """Check that the whole path stays in the workspace with margins.

    The path is sampled every ``dt`` [s], at every segment boundary and at its end. A
    point passes when :func:`delta_pin.kinematics.is_reachable` holds with ``margin``
    (dimensionless) and ``joint_margin`` [rad] and both normalised singularity measures
    are >= ``min_measure``. The first failing sample is located by bisection against
    the last passing one, to ``time_tol`` [s].

    Args:
        traj: the trajectory.
        params: the robot; ``None`` uses ``traj.params``.

    Raises:
        WorkspaceViolationError: at the first offending time [s] and point [m], with
            the reason (unreachable chain, joint range, singularity).
        InvalidParameterError: a bad ``dt``, ``margin`` or ``joint_margin``.
    """
    p = traj.params if params is None else params
    step = positive("dt", dt, "s")
    margin = real("margin", margin)
    joint_margin = real("joint_margin", joint_margin, "rad")
    t = _check_times(traj, step)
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
