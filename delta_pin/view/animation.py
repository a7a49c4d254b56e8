"""A recorded run on the scene: its checked arrays, resampling, and the Meshcat animation
(one clip per moving body, the payload's visibility as a step track)."""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray

from ..errors import InvalidInputError, InvalidParameterError
from ..robot.model import DeltaModel
from ..typing import Array
from ..validation import array, flags, positive, positive_int, positive_or_none
from ._meshcat import Animation, AnimationClip, AnimationTrack
from .scene import ACTUAL_COLOR, DESIRED_COLOR, MAX_PATH_POINTS, ROOT, Scene, decimate

#: Most frames an animation gets unless told otherwise (``max_frames``; docs/meshcat.md;
#: its cost per frame: docs/viewer.md).
MAX_FRAMES = 36_000

__all__ = [
    "MAX_FRAMES",
    "robot_model",
    "Run",
    "checked_times",
    "whole_fps",
    "frame_count",
    "resample",
    "sample_flags",
    "draw_paths",
    "load_run",
]


def robot_model(model: DeltaModel | None) -> DeltaModel:
    """``model``, or ``DeltaModel.load()`` for None."""
    if model is None:
        return DeltaModel.load()
    if not isinstance(model, DeltaModel):
        raise InvalidParameterError("model", model, "a DeltaModel, or None for DeltaModel.load()")
    return model


def checked_times(value: ArrayLike, name: str = "times") -> Array:
    """Non-decreasing finite times [s], shape (N,), N >= 1."""
    t = array(name, value, (None,), "s")
    if np.any(np.diff(t) < 0):
        raise InvalidInputError(name, t, "times [s] must be non-decreasing")
    return t


def whole_fps(fps: float) -> float:
    """An animation's frame rate [1/s]: a whole number > 0."""
    rate = positive("fps", fps, "1/s")
    if abs(rate - round(rate)) > 1e-9:
        raise InvalidParameterError("fps", fps, "a whole number of frames per second")
    return float(round(rate))


def frame_count(times: Array, fps: float, max_frames: int = MAX_FRAMES) -> int:
    """Frames of the run ``times`` [s] resampled at ``fps`` [1/s], both ends included;
    :class:`~delta_pin.errors.InvalidParameterError` beyond ``max_frames``."""
    max_frames = positive_int("max_frames", max_frames)
    duration = float(times[-1] - times[0])
    frames = math.floor(duration * fps + 1e-9) + 1.0 if math.isfinite(duration * fps) else math.inf
    if frames > max_frames:
        raise InvalidParameterError(
            "fps",
            fps,
            f"the run lasts {duration:.6g} s, which at {fps:g} frames/s is {frames:.6g} frames, "
            f"more than max_frames={max_frames}: lower fps, cut the run, or raise max_frames",
        )
    return int(frames)


@dataclass
class Run:
    """A run checked at the boundary: times (N,) [s], full configurations (N, nq), paths
    (M, 3) [m] or None, payload flags (N,) or None, and the payload's mass [kg] or None."""

    times: Array
    qs: Array
    desired: Array | None
    actual: Array | None
    payload: NDArray[np.bool_] | None
    payload_mass: float | None

    @classmethod
    def check(
        cls,
        model: DeltaModel,
        times: ArrayLike,
        qs: ArrayLike,
        desired_path: ArrayLike | None,
        actual_path: ArrayLike | None,
        payload: ArrayLike | None,
        payload_mass: float | None,
        payload_name: str = "payload_active",
    ) -> Run:
        """Check the arrays (errors name them as the public functions do)."""
        t = checked_times(times)

        def path(name: str, value: ArrayLike | None) -> Array | None:
            return None if value is None else array(name, value, (None, 3), "m")

        return cls(
            times=t,
            qs=array("qs", qs, (t.size, model.model.nq)),
            desired=path("desired_path", desired_path),
            actual=path("actual_path", actual_path),
            payload=None if payload is None else flags(payload_name, payload, t.size),
            payload_mass=positive_or_none("payload_mass", payload_mass, "kg"),
        )


def resample(t: Array, qs: Array, at: Array) -> Array:
    """Configurations at times ``at`` by linear interpolation (every Delta joint is one-dof)."""
    if t.size == 1:
        return np.repeat(qs[:1], at.size, axis=0)
    return np.column_stack([np.interp(at, t, qs[:, j]) for j in range(qs.shape[1])])


def sample_flags(t: Array, values: NDArray[np.bool_], at: Array) -> NDArray[np.bool_]:
    """Zero-order hold: the last recorded value at or before each time."""
    idx = np.clip(np.searchsorted(t, at, side="right") - 1, 0, t.size - 1)
    return values[idx]


def _keyframes(values: Array, tol: float = 1e-9) -> NDArray[np.intp]:
    """Indices of the keys to keep: inside a run of equal values (a dwell, or a
    coordinate that never moves) only the run's ends matter for linear interpolation."""
    n = len(values)
    if n <= 2:
        return np.arange(n)
    same = np.abs(np.diff(values, axis=0)).max(axis=1) <= tol  # same[k]: k+1 equals k
    keep = np.ones(n, dtype=bool)
    keep[1:-1] = ~(same[:-1] & same[1:])  # key k+1 equals both neighbours: dropped
    return np.nonzero(keep)[0]


def _continuous_quaternions(quats: Array) -> None:
    """Flip signs in place so that consecutive quaternions are on the same hemisphere."""
    for k in range(1, len(quats)):
        if float(quats[k] @ quats[k - 1]) < 0.0:
            quats[k] *= -1.0


def _animation(scene: Scene, run: Run, rate: float, n: int) -> Animation:
    """The Meshcat Animation of a run resampled at ``rate`` [1/s] in ``n`` frames."""
    frame_times = run.times[0] + np.arange(n) / rate
    fps = int(round(rate))
    positions = {j: np.empty((n, 3)) for j in scene.bodies}
    quats = {j: np.empty((n, 4)) for j in scene.bodies}
    for k, q in enumerate(resample(run.times, run.qs, frame_times)):
        for joint, placement in scene.placements(q).items():
            positions[joint][k] = placement.translation
            quats[joint][k] = pin.Quaternion(placement.rotation).coeffs()  # x, y, z, w
    anim = Animation(default_framerate=fps)
    robot = scene.vis[ROOT]["robot"]
    for joint, name in scene.bodies.items():
        pos, quat = positions[joint], quats[joint]
        if np.ptp(pos, axis=0).max() < 1e-12 and np.ptp(quat, axis=0).max() < 1e-12:
            continue  # a body that does not move (the base) needs no track
        _continuous_quaternions(quat)
        clip = AnimationClip(fps=fps)
        for prop, jstype, values in (
            ("position", "vector3", np.round(pos, 6)),
            ("quaternion", "quaternion", np.round(quat, 7)),
        ):
            keep = _keyframes(values)
            clip.tracks[prop] = AnimationTrack(prop, jstype, keep.tolist(), values[keep].tolist())
        anim.clips[robot[name].path] = clip
    if run.payload is not None:
        carried = sample_flags(run.times, run.payload, frame_times)
        # Only the changes (and both ends): a boolean track is a step function.
        changes = [k for k in range(1, n) if carried[k] != carried[k - 1]]
        keys = sorted({0, *changes, n - 1})
        clip = AnimationClip(fps=fps)
        clip.tracks["visible"] = AnimationTrack(
            "visible", "boolean", keys, [bool(carried[k]) for k in keys]
        )
        anim.clips[scene.payload_node().path] = clip
    return anim


def draw_paths(scene: Scene, run: Run, actual_from_qs: bool = True) -> None:
    """Size the payload, draw the desired path and the actual one (computed from ``qs``
    when not given, if ``actual_from_qs``)."""
    if run.payload_mass is not None:
        scene.set_payload(scene.payload_visible, run.payload_mass)
    if run.desired is not None:
        scene.draw_path("desired", run.desired, DESIRED_COLOR)
    actual = run.actual
    if actual is None and actual_from_qs:  # only the samples the drawn polyline keeps
        actual = np.array([scene.platform_position(q) for q in decimate(run.qs, MAX_PATH_POINTS)])
    if actual is not None:
        scene.draw_path("actual", actual, ACTUAL_COLOR)


def load_run(scene: Scene, run: Run, fps: float, play: bool, frames: int) -> int:
    """Draw the run's paths (:func:`draw_paths`), show its first frame and load its
    animation at ``fps`` (:func:`whole_fps`) in ``frames`` (:func:`frame_count`) frames;
    ``play``: start playing. Returns the number of frames."""
    draw_paths(scene, run)
    scene.display(run.qs[0])
    scene.set_payload(bool(run.payload[0]) if run.payload is not None else False)
    scene.vis.set_animation(_animation(scene, run, fps, frames), play=play, repetitions=1)
    return frames


def replay(scene: Scene, run: Run, speed: float, period: float) -> int:
    """Show the run at ``speed`` x real time, a frame every ``period`` [s] of wall time at
    most (interpolated; a slow link drops frames, never time). Returns the frames shown."""
    t = run.times
    shown = 0
    start = time.perf_counter()
    duration = float(t[-1] - t[0])
    while True:
        elapsed = (time.perf_counter() - start) * speed
        now = np.array([t[0] + min(elapsed, duration)])
        scene.display(resample(t, run.qs, now)[0])
        if run.payload is not None:
            carried = bool(sample_flags(t, run.payload, now)[0])
            if carried != scene.payload_visible:
                scene.set_payload(carried)
        shown += 1
        if elapsed >= duration:
            return shown
        next_wall = start + (elapsed + period * speed) / speed
        time.sleep(max(0.0, min(next_wall, start + duration / speed) - time.perf_counter()))
