"""Time-optimal timing of a path under the motors' torque (and optional velocity) limits:
toppra's reachability analysis (TOPP-RA) on each straight move, our inverse dynamics as its
torque constraint, rests and payload flags kept. Lengths [m], times [s], torques [N m].

toppra is an optional dependency (``pip install "delta-pin[timing]"``); it is imported
when a timing is planned. The choices where toppra meets this package are in
``docs/timing.md``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import InfeasibleTimingError, InvalidParameterError, OptionalDependencyError
from ..robot import kinematics
from ..robot.parameters import DeltaParameters, as_params
from ..trajectory.cycle import CartesianTrajectory
from ..trajectory.sampled import Sampled, Segment
from ..trajectory.segments import Move, Rest
from ..typing import Array
from ..validation import choice, non_negative, positive_int
from .models import MODELS, InverseDynamics, inverse_dynamics, motor_limits, urdf_effort
from .path import Line, geometric_path, lines

__all__ = ["LinePlan", "Timing", "plan_timing", "import_toppra", "DEFAULT_GRID", "MAX_GRID"]

#: Grid intervals along each straight move (uniform in path length) when none is given.
DEFAULT_GRID = 50
#: The most grid intervals a move (a plan costs about 3 ms of inverse dynamics a grid
#: point on the full model: 10 000 is half a minute a move).
MAX_GRID = 10_000


def import_toppra() -> Any:
    """The ``toppra`` module, or :class:`OptionalDependencyError` with the install hint."""
    try:
        import toppra
        import toppra.algorithm
        import toppra.constraint
    except ImportError as exc:
        raise OptionalDependencyError(
            "toppra", "time-optimal timing", 'pip install "delta-pin[timing]"'
        ) from exc
    return toppra


class LinePath:
    """A straight move x(s) = start + s u, s in [0, length] [m] (u the unit direction), in
    joint space through the closed-form kinematics: q(s) [rad], q'(s) = J^-1 u [rad/m],
    q''(s) = -J^-1 J' q' [rad/m^2]. It has what toppra reads of a geometric path
    (``dof``, ``path_interval``, ``eval``, ``evald``, ``evaldd``, ``__call__``)."""

    dof = 3

    def __init__(self, line: Line, params: DeltaParameters) -> None:
        self.params = params
        self.start = np.array(line.start, dtype=float)
        self.length = line.length
        self.u = (np.array(line.end) - self.start) / self.length
        self.path_interval = np.array([0.0, self.length])

    def positions(self, s: Array) -> Array:
        """x(s) [m], (N, 3)."""
        x: Array = self.start + np.asarray(s, dtype=float).reshape(-1)[:, None] * self.u
        return x

    def __call__(self, s: Any, order: int = 0) -> Array:
        scalar = np.ndim(s) == 0
        x = self.positions(np.atleast_1d(s))
        q = kinematics.inverse_kinematics(x, self.params)
        if order == 0:
            out = q
        else:
            dq = kinematics.joint_velocity(q, np.broadcast_to(self.u, x.shape), self.params)
            out = (
                dq
                if order == 1
                else kinematics.joint_acceleration(q, dq, np.zeros_like(x), self.params)
            )
        result: Array = out[0] if scalar else out
        return result

    def eval(self, s: Any) -> Array:
        return self(s, 0)

    def evald(self, s: Any) -> Array:
        return self(s, 1)

    def evaldd(self, s: Any) -> Array:
        return self(s, 2)


@dataclass(frozen=True)
class LinePlan:
    """The planned timing of one straight move.

    Attributes:
        line: the move.
        s_m: the grid along it [m], (N + 1,), 0 to its length.
        sd_m_per_s: the path speed ds/dt at the grid points [m/s], (N + 1,), 0 at both ends.
        sdd_m_per_s2: the path acceleration on each interval [m/s^2], (N,) (constant there).
        t_s: the time at each grid point from the move's start [s], (N + 1,).
        sd_max_m_per_s: the largest speed the limits allow at each grid point on its own
            (toppra's feasible set: the maximum velocity curve) [m/s], (N + 1,).
        sd_stop_m_per_s: the largest speed at each grid point from which the move can
            still stop at its end within the limits (toppra's controllable set: the braking
            curve) [m/s], (N + 1,).
    """

    line: Line
    s_m: Array = field(repr=False)
    sd_m_per_s: Array = field(repr=False)
    sdd_m_per_s2: Array = field(repr=False)
    t_s: Array = field(repr=False)
    sd_max_m_per_s: Array = field(repr=False)
    sd_stop_m_per_s: Array = field(repr=False)

    @property
    def duration_s(self) -> float:
        """The move's time [s]."""
        return float(self.t_s[-1])

    def segment(self) -> Sampled:
        """The move as a sampled segment: its grid points with their positions [m] and
        velocities [m/s] (the motion is of constant acceleration between them, which the
        segment's cubic Hermite pieces reproduce)."""
        u = (np.array(self.line.end) - np.array(self.line.start)) / self.line.length
        x = np.array(self.line.start) + self.s_m[:, None] * u
        x[-1] = self.line.end  # the end exactly where the next segment starts
        v = self.sd_m_per_s[:, None] * u
        return Sampled(
            tuple(self.t_s.tolist()),
            tuple(map(tuple, x.tolist())),
            tuple(map(tuple, v.tolist())),
            self.line.payload,
            self.line.name,
        )


@dataclass(frozen=True)
class Timing:
    """A time-optimal timing of a path (:func:`plan_timing`).

    Attributes:
        cycle: the timed cycle: a sampled segment per move, the path's rests kept (write it
            with :func:`~delta_pin.trajectory.save_cycle`).
        path: the cycle of moves and rests it was planned along.
        plans: the timing of each straight move.
        model: the model it was planned on (a name of :data:`~.models.MODELS`).
        torque_limit_N_m: the motors' limits (3,) [N m].
        velocity_limit_rad_per_s: the motors' speed limits (3,) [rad/s] or ``None``.
        payload_kg: the mass carried on the payload's segments [kg].
        coulomb_N_m: the motors' Coulomb friction the limits kept room for [N m].
        grid: grid intervals per move.
        params, mass_model: the robot and the full model's rods.
    """

    cycle: CartesianTrajectory
    path: CartesianTrajectory
    plans: tuple[LinePlan, ...]
    model: str
    torque_limit_N_m: Array
    velocity_limit_rad_per_s: Array | None
    payload_kg: float
    coulomb_N_m: float
    grid: int
    params: DeltaParameters
    mass_model: str

    @property
    def duration_s(self) -> float:
        """The timed cycle's time [s], rests included."""
        return self.cycle.duration

    @property
    def motion_s(self) -> float:
        """The time of the moves alone [s]."""
        return sum(p.duration_s for p in self.plans)

    def summary(self) -> dict[str, Any]:
        """JSON-ready description (units in the keys)."""
        v = self.velocity_limit_rad_per_s
        return {
            "model": self.model,
            "mass_model": self.mass_model,
            "torque_limit_N_m": self.torque_limit_N_m.tolist(),
            "velocity_limit_rad_per_s": None if v is None else v.tolist(),
            "payload_kg": self.payload_kg,
            "coulomb_N_m": self.coulomb_N_m,
            "grid_intervals_per_move": self.grid,
            "cycle_time_s": self.duration_s,
            "motion_time_s": self.motion_s,
            "moves": [
                {
                    "segment": p.line.index,
                    "name": p.line.name,
                    "length_m": p.line.length,
                    "payload": p.line.payload,
                    "duration_s": p.duration_s,
                    "peak_speed_m_per_s": float(p.sd_m_per_s.max()),
                }
                for p in self.plans
            ],
        }


def plan_timing(
    path: str | Path | CartesianTrajectory = "default",
    *,
    model: str = "full",
    torque_limit_N_m: Any = None,
    velocity_limit_rad_per_s: Any = None,
    payload_kg: float = 1.0,
    coulomb_N_m: float = 0.0,
    grid: int = DEFAULT_GRID,
    params: DeltaParameters | None = None,
    mass_model: str = "distributed",
) -> Timing:
    """The time-optimal timing of ``path`` within the motors' limits.

    Each straight move of the path is timed from rest to rest by toppra's TOPP-RA with
    ``grid`` intervals uniform in its length, the torque constraint being ``model``'s
    inverse dynamics (the payload on the moves that carry it); rests and payload flags
    are kept as they are.

    Args:
        path: a name of :data:`~.path.PATHS`, a cycle file or a cycle of moves and rests.
        model: ``"full"`` or ``"paper"`` (:data:`~.models.MODELS`).
        torque_limit_N_m: per-motor limit [N m], one number or three (``None``: the URDF's
            effort, 50 N m).
        velocity_limit_rad_per_s: per-motor speed limit [rad/s] (``None``: none).
        payload_kg: the mass carried on the payload's moves [kg] (the full model carries
            scenario 2's cube with this mass).
        coulomb_N_m: the motors' Coulomb friction [N m], kept off the limits (toppra's
            friction term: sign(dq) times it).
        grid: grid intervals per move (2 to :data:`MAX_GRID`).
        params: the robot (``None``: the paper's). mass_model: the full model's rods.

    Raises:
        InfeasibleTimingError: the limits are too low for the path (naming the segment and
            the torque that holds the platform there).
        InvalidParameterError: a bad limit, payload, grid or name.
        OptionalDependencyError: toppra is not installed.
    """
    toppra = import_toppra()
    robot = as_params(params)
    choice("model", model, tuple(MODELS))
    choice("mass_model", mass_model, ("distributed", "lumped"))
    tau = motor_limits("torque_limit_N_m", torque_limit_N_m, urdf_effort(robot, mass_model), "N m")
    assert tau is not None
    vel = motor_limits("velocity_limit_rad_per_s", velocity_limit_rad_per_s, None, "rad/s")
    payload = non_negative("payload_kg", payload_kg, "kg")
    friction = non_negative("coulomb_N_m", coulomb_N_m, "N m")
    n = positive_int("grid", grid, minimum=2, maximum=MAX_GRID)
    cycle = geometric_path(path, robot)
    dynamics = {
        False: inverse_dynamics(model, robot, mass_model, 0.0),
        True: inverse_dynamics(model, robot, mass_model, payload),
    }
    plans = []
    for line in lines(cycle):
        plans.append(_plan_line(toppra, line, robot, dynamics[line.payload], tau, vel, friction, n))
    by_index = {p.line.index: p for p in plans}
    segments: list[Segment] = []
    for seg, timed in zip(cycle.segments, cycle.timeline, strict=True):
        if timed.index in by_index:
            segments.append(by_index[timed.index].segment())
        elif isinstance(seg, Move):  # a move of zero length: it holds, as a rest does
            segments.append(Rest(seg.duration, seg.payload, seg.name))
        else:
            assert isinstance(seg, Rest)
            segments.append(seg)
    label = cycle.name or "path"
    timed_cycle = CartesianTrajectory(
        cycle.start,
        segments,
        robot,
        name=f"{label}, time-optimal ({model} model)",
        description=(
            f"Time-optimal timing of {label!r} on the {model} model: torque limits "
            f"{_listed(tau)} N m, speed limits "
            f"{'none' if vel is None else _listed(vel) + ' rad/s'}, payload {payload:g} kg."
        ),
        check=False,
    )
    return Timing(
        timed_cycle, cycle, tuple(plans), model, tau, vel, payload, friction, n, robot, mass_model
    )


def _listed(values: Array) -> str:
    return "[" + ", ".join(f"{v:g}" for v in values) + "]"


def _plan_line(
    toppra: Any,
    line: Line,
    params: DeltaParameters,
    inv_dyn: InverseDynamics,
    tau: Array,
    vel: Array | None,
    friction: float,
    n: int,
) -> LinePlan:
    path = LinePath(line, params)
    grid = np.linspace(0.0, line.length, n + 1)
    scheme = toppra.constraint.DiscretizationType.Interpolation
    constraints = [
        toppra.constraint.JointTorqueConstraint(
            inv_dyn, np.column_stack([-tau, tau]), np.full(3, friction), scheme
        )
    ]
    if vel is not None:
        constraints.append(toppra.constraint.JointVelocityConstraint(np.column_stack([-vel, vel])))
    try:
        algo = toppra.algorithm.TOPPRA(constraints, path, gridpoints=grid, solver_wrapper="seidel")
        sdd, sd, _, stop = algo.compute_parameterization(0.0, 0.0, return_data=True)
        feasible = algo.compute_feasible_sets() if sd is not None else None
    except (ValueError, ArithmeticError, toppra.exceptions.ToppraError) as exc:
        raise _infeasible(line, path, inv_dyn, tau, f"the planner failed: {exc}") from exc
    if sd is None or feasible is None or not np.isfinite(sd).all():
        raise _infeasible(line, path, inv_dyn, tau, "no timing reaches its end from rest")
    sd = np.abs(np.asarray(sd, dtype=float))
    sd[0] = sd[-1] = 0.0  # from rest to rest, exactly
    ds = np.diff(grid)
    with np.errstate(divide="ignore", over="ignore"):  # checked below
        t = np.concatenate([[0.0], np.cumsum(2.0 * ds / (sd[:-1] + sd[1:]))])
    if not np.isfinite(t).all():  # a speed along the path rounded to zero (or its time to inf)
        if vel is not None:
            raise InvalidParameterError(
                "velocity_limit_rad_per_s",
                vel.tolist(),
                f"limits [rad/s] high enough for a finite timing: under these, segments"
                f"[{line.index}]'s speed along the path rounds to zero",
            )
        raise _infeasible(line, path, inv_dyn, tau, "its timing is not finite")
    sdd = (sd[1:] ** 2 - sd[:-1] ** 2) / (2.0 * ds)
    sd_max = np.sqrt(np.maximum(np.asarray(feasible, dtype=float)[:, 1], 0.0))
    sd_stop = np.sqrt(np.maximum(np.asarray(stop, dtype=float)[:, 1], 0.0))
    return LinePlan(line, grid, sd, sdd, t, sd_max, sd_stop)


def _infeasible(
    line: Line, path: LinePath, inv_dyn: InverseDynamics, tau: Array, reason: str
) -> InfeasibleTimingError:
    """The error of a move no timing follows: its holding torque [N m] along the grid."""
    s = np.linspace(0.0, line.length, 21)
    zero = np.zeros(3)
    hold = np.array([inv_dyn(q, zero, zero) for q in path(s)])
    need = float(np.abs(hold).max())
    name = f" ({line.name})" if line.name else ""
    if (np.abs(hold) > tau).any():
        why = f"{name} needs at least {need:.4g} N m to hold the platform"
    else:
        why = f"{name}: {reason}"
        need = math.nan
    return InfeasibleTimingError(tau.tolist(), line.index, need, why)
