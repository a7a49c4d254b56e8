"""A timing checked, not trusted: its torques recomputed by the full model on a grid
finer than the planner's (:func:`verify`), and the best uniform time scaling of the same
path within the same limits (:func:`uniform_scaling`, by bisection). Torques [N m],
times [s], lengths [m]."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..errors import InfeasibleTimingError, InvalidParameterError
from ..trajectory.cycle import CartesianTrajectory
from ..trajectory.segments import Move, Rest, quintic
from ..typing import Array
from ..validation import positive_int
from .models import inverse_dynamics
from .path import lines
from .planner import LinePath, Timing

__all__ = ["Check", "verify", "UniformScaling", "uniform_scaling", "REFINE", "ACTIVE"]

#: The check's grid: this many samples per interval of the planner's grid.
REFINE = 10
#: Samples of a quintic move in :func:`uniform_scaling` when none is given (its torque
#: peaks are smooth in time: 201 samples find them to 1e-4 of the duration).
UNIFORM_SAMPLES = 201
#: A limit counts as active at a sample when the torque is within this fraction of it, or
#: the path speed within it of the limit curve.
ACTIVE = 0.02


@dataclass(frozen=True)
class Check:
    """The torques of a timed cycle recomputed on the check's grid.

    Attributes:
        model: the model that recomputed them (``"full"``: the plant's).
        t_s: sample times [s] (moves only), (M,).
        segment: each sample's segment index in the cycle, (M,).
        s_m: each sample's position along its move [m], (M,).
        tau_N_m: the torques [N m], (M, 3), from the cycle as it samples
            (:meth:`~delta_pin.trajectory.CartesianTrajectory.joint_reference`).
        limit_N_m: the limits (3,) [N m].
        speed_ratio: path speed over the limit curve at each sample (the curve
            interpolated linearly between grid points), (M,).
    """

    model: str
    t_s: Array = field(repr=False)
    segment: Array = field(repr=False)
    s_m: Array = field(repr=False)
    tau_N_m: Array = field(repr=False)
    limit_N_m: Array
    speed_ratio: Array = field(repr=False)

    @property
    def ratio(self) -> Array:
        """|tau| / limit per sample and motor, (M, 3)."""
        r: Array = np.abs(self.tau_N_m) / self.limit_N_m
        return r

    @property
    def peak_ratio(self) -> float:
        """The largest |tau| / limit (1: at the limit)."""
        return float(self.ratio.max())

    @property
    def peak_over_percent(self) -> float:
        """How far the largest torque goes past its limit [% of the limit] (<= 0: within)."""
        return 100.0 * (self.peak_ratio - 1.0)

    def over_fraction(self, tolerance: float = 0.0) -> float:
        """The fraction of samples with a torque beyond its limit times 1 + ``tolerance``."""
        return float((self.ratio.max(axis=1) > 1.0 + tolerance).mean())

    def active_fraction(self, active: float = ACTIVE) -> float:
        """The fraction of samples where a limit is active: a torque within ``active`` of its
        limit or the speed within it of the limit curve (time-optimality's signature:
        on a time-optimal timing one of them holds almost everywhere)."""
        torque = self.ratio.max(axis=1) >= 1.0 - active
        speed = self.speed_ratio >= 1.0 - active
        return float((torque | speed).mean())

    def worst(self) -> dict[str, Any]:
        """Where the largest torque ratio is: time [s], segment, position [m], motor."""
        k, j = np.unravel_index(int(np.argmax(self.ratio)), self.ratio.shape)
        return {
            "t_s": float(self.t_s[k]),
            "segment": int(self.segment[k]),
            "s_m": float(self.s_m[k]),
            "motor": int(j) + 1,
            "tau_N_m": float(self.tau_N_m[k, j]),
        }

    def summary(self) -> dict[str, Any]:
        """JSON-ready figures of the check (units in the keys)."""
        return {
            "model": self.model,
            "samples": int(self.t_s.size),
            "peak_torque_ratio": self.peak_ratio,
            "peak_over_limit_percent": self.peak_over_percent,
            "samples_over_limit_fraction": self.over_fraction(),
            "limit_active_fraction": self.active_fraction(),
            "worst": self.worst(),
        }


def verify(timing: Timing, *, refine: int = REFINE, model: str = "full") -> Check:
    """Recompute the torques of ``timing``'s cycle with ``model``'s inverse dynamics (the
    full model's by default, whatever the timing was planned on) at ``refine`` samples per
    interval of the planner's grid, from the cycle as every run samples it (joint
    references of :class:`~delta_pin.trajectory.CartesianTrajectory`)."""
    k = positive_int("refine", refine)
    dyn = {
        flag: inverse_dynamics(model, timing.params, timing.mass_model, timing.payload_kg * flag)
        for flag in (False, True)
    }
    frac = np.arange(k) / k
    times, segs, where, taus, speed = [], [], [], [], []
    for plan in timing.plans:
        t0 = timing.cycle.timeline[plan.line.index].t_start
        # the move's end is the next segment's start (the later segment applies there)
        t = (plan.t_s[:-1, None] + np.diff(plan.t_s)[:, None] * frac).reshape(-1)
        q, dq, ddq = timing.cycle.joint_reference(t0 + t)
        inv = dyn[plan.line.payload]
        taus.append(np.array([inv(a, b, c) for a, b, c in zip(q, dq, ddq, strict=True)]))
        x, dx, _ = timing.cycle.sample(t0 + t)
        u = (np.array(plan.line.end) - np.array(plan.line.start)) / plan.line.length
        s = (x - np.array(plan.line.start)) @ u
        sd = np.linalg.norm(dx, axis=1)
        cap = np.interp(s, plan.s_m, plan.sd_max_m_per_s)
        speed.append(np.where(cap > 0.0, sd / np.where(cap > 0.0, cap, 1.0), 1.0))
        times.append(t0 + t)
        segs.append(np.full(t.size, plan.line.index))
        where.append(s)
    return Check(
        model,
        np.concatenate(times),
        np.concatenate(segs),
        np.concatenate(where),
        np.concatenate(taus),
        timing.torque_limit_N_m,
        np.concatenate(speed),
    )


@dataclass(frozen=True)
class UniformScaling:
    """The best uniform time scaling of a path's quintic moves within the limits.

    Attributes:
        durations_s: each move's shortest duration [s] (its segment index: key).
        cycle: the path with those durations (rests kept).
        peak_ratio: the largest |tau| / limit of that cycle at the samples.
    """

    durations_s: dict[int, float]
    cycle: CartesianTrajectory
    peak_ratio: float

    @property
    def duration_s(self) -> float:
        """The scaled cycle's time [s], rests included."""
        return self.cycle.duration

    @property
    def motion_s(self) -> float:
        """The time of the moves alone [s]."""
        return sum(self.durations_s.values())


def uniform_scaling(
    timing: Timing, *, samples: int | None = None, tol: float = 1e-6
) -> UniformScaling:
    """The shortest duration of each move of ``timing``'s path as a quintic (Eqs. 17-18,
    the path's own time law), scaled uniformly in time, whose torques on the full model
    (and speeds) stay within the same limits at ``samples`` points per move (default
    :data:`UNIFORM_SAMPLES`), found by bisection on the duration to a relative ``tol``
    (0 < tol < 1).

    Scaling t by 1/k multiplies the joint velocities by k and the accelerations by k^2,
    so along a fixed path tau(T) = g + (tau(1 s) - g) / T^2 exactly (g the holding torque):
    two inverse dynamics calls a sample, then the bisection is free (the identity is
    tested against direct calls in tests/timing).

    Raises:
        InfeasibleTimingError: the limits do not hold the platform at a sample (no
            duration is slow enough)."""
    n = UNIFORM_SAMPLES if samples is None else positive_int("samples", samples, minimum=3)
    if not (isinstance(tol, float) and 0.0 < tol < 1.0):
        raise InvalidParameterError("tol", tol, "a float in (0, 1): the relative tolerance")
    tau = timing.torque_limit_N_m
    vel = timing.velocity_limit_rad_per_s
    best: dict[int, float] = {}
    peak = 0.0
    for line in lines(timing.path):
        inv = inverse_dynamics(
            "full", timing.params, timing.mass_model, timing.payload_kg * line.payload
        )
        path = LinePath(line, timing.params)
        r, r1, r2, _ = quintic(np.linspace(0.0, 1.0, n))
        s = r * line.length
        q, dq1, ddq1 = _quintic_joints(path, s, r1 * line.length, r2 * line.length)
        zero = np.zeros(3)
        hold = np.array([inv(a, zero, zero) for a in q])
        unit = np.array([inv(a, b, c) for a, b, c in zip(q, dq1, ddq1, strict=True)]) - hold

        if (np.abs(hold) > tau).any():
            need = float(np.abs(hold).max())
            raise InfeasibleTimingError(
                tau.tolist(),
                line.index,
                need,
                f"needs at least {need:.4g} N m to hold the platform (uniform scaling)",
            )
        hi = _shortest(hold, unit, np.abs(dq1), tau, vel, tol)
        best[line.index] = hi
        peak = max(peak, float((np.abs(hold + unit / hi**2) / tau).max()))
    segments = [
        Move(seg.to, best[i], seg.payload, seg.name) if i in best and isinstance(seg, Move) else seg
        for i, seg in enumerate(timing.path.segments)
    ]
    assert all(isinstance(s, (Move, Rest)) for s in segments)
    cycle = CartesianTrajectory(
        timing.path.start, segments, timing.params, name=timing.path.name, check=False
    )
    return UniformScaling(best, cycle, peak if math.isfinite(peak) else math.inf)


def _shortest(
    hold: Array, unit: Array, speed: Array, tau: Array, vel: Array | None, tol: float
) -> float:
    """The shortest duration T [s] with |hold + unit / T^2| <= tau and speed / T <= vel
    everywhere, by bisection to a relative ``tol`` (feasibility is monotone in T: the
    torques move on a straight line towards the holding torque as 1 / T^2 falls; the
    holding torque is within the limits, so a long enough T passes)."""

    def ok(duration: float) -> bool:
        torques = bool((np.abs(hold + unit / duration**2) <= tau).all())
        return torques and (vel is None or bool((speed / duration <= vel).all()))

    lo, hi = 0.0, 1.0
    while not ok(hi):
        lo, hi = hi, 2.0 * hi
    while hi - lo > tol * hi:
        mid = 0.5 * (lo + hi)
        lo, hi = (lo, mid) if ok(mid) else (mid, hi)
    return hi


def _quintic_joints(path: Any, s: Array, sd: Array, sdd: Array) -> tuple[Array, Array, Array]:
    """q [rad], dq [rad/s], ddq [rad/s^2] along ``path`` at positions ``s`` [m] with the
    path speed ``sd`` [m/s] and acceleration ``sdd`` [m/s^2] (a 1 s move)."""
    q = path(s, 0)
    qs = path(s, 1)
    qss = path(s, 2)
    return q, qs * sd[:, None], qs * sdd[:, None] + qss * (sd**2)[:, None]
