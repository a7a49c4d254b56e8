"""Closed-loop runs (the paper's Section IV): a controller on a plant along a trajectory,
in a payload scenario.

At each control instant t_k = k T the controller reads the plant's measured actuated
state and the reference (precomputed on the grid by
:meth:`~delta_pin.trajectory.CartesianTrajectory.precompute`) and returns three motor
torques [N m], held over [t_k, t_k + T) while the plant takes ``T / plant.dt`` steps.
The scenario's payload goes on and off at control instants. Controllers are any
:class:`ControllerLike` (every :mod:`controllers` one); model-based ones get the
paper's model through :func:`make_model`, so ``controllers`` never sees the plants.
"""

from __future__ import annotations

import math
import os
import time
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any, Protocol

import numpy as np

from ..defaults import CONTROL_DT_S, MAX_ERROR_RAD
from ..dynamics import FullPlant, Plant, SimplifiedPlant
from ..dynamics.full_model import FullModel
from ..dynamics.paper_model import PaperModel
from ..dynamics.registry import (
    make_controller_model,
    plant_config,
    plant_name,
)
from ..errors import (
    AssemblyError,
    InvalidInputError,
    InvalidParameterError,
    SimulationDivergedError,
    SingularityError,
)
from ..robot.parameters import DeltaParameters
from ..trajectory.cycle import CartesianTrajectory, SampledReference
from ..typing import Array
from ..validation import file_stem, positive, positive_int, positive_or_none
from .building import build_run
from .compiled import compile_simplified, compiled_controller
from .compiled import kernels as compiled_kernels
from .config import RunConfig
from .fast_loop import run_compiled
from .parts import check_parts
from .periods import PeriodEnd
from .plan import check_control_dt, plant_substeps, run_periods
from .recorder import Recorder
from .results import DEFAULT_CONFIG_EVERY, RunResult, run_name
from .scenarios import Scenario, get_scenario
from .stops import _state_diverged as _state_diverged  # batch.engine reads it here
from .stops import _torque_diverged

__all__ = [
    "ControllerLike",
    "DEFAULT_CONTROL_DT",
    "DEFAULT_MAX_ERROR",
    "make_model",
    "run_closed_loop",
    "simulate",
]

Progress = Callable[[int, int], None]

#: Default control period [s] (1 kHz, as in the paper).
DEFAULT_CONTROL_DT = CONTROL_DT_S
#: Default divergence threshold on the joint tracking error norm [rad].
DEFAULT_MAX_ERROR = MAX_ERROR_RAD


class ControllerLike(Protocol):
    """What :func:`run_closed_loop` needs from a controller (every :mod:`controllers` one)."""

    name: str

    def reset(self) -> None: ...

    def step(
        self, t: float, q: Array, dq: Array, q_d: Array, dq_d: Array, ddq_d: Array
    ) -> Array: ...

    @property
    def terms(self) -> Mapping[str, Array]: ...


def make_model(
    params: DeltaParameters | None = None, kind: str = "paper", mass_model: str = "distributed"
) -> PaperModel | FullModel:
    """The dynamics model handed to model-based controllers (a
    :class:`controllers.DynamicsModel`), whatever the plant: by default the paper's Eq. 12;
    ``kind="full"``: the closed-loop multibody model with ``mass_model``'s rods
    (:func:`~delta_pin.dynamics.registry.make_controller_model`)."""
    return make_controller_model(kind, params, mass_model)


def run_closed_loop(
    plant: Plant,
    controller: ControllerLike,
    trajectory: CartesianTrajectory,
    scenario: int | Scenario = 1,
    control_dt: float = DEFAULT_CONTROL_DT,
    record_every: int = 1,
    progress: Progress | None = None,
    *,
    duration: float | None = None,
    name: str | None = None,
    max_error: float | None = DEFAULT_MAX_ERROR,
    config_every: int = DEFAULT_CONFIG_EVERY,
    reference: SampledReference | None = None,
    max_bytes: int | None = None,
) -> RunResult:
    """Run ``controller`` on ``plant`` along ``trajectory`` in ``scenario``.

    Args:
        plant: a :class:`~delta_pin.dynamics.base.Plant` (reset here to the
            trajectory's start at rest; its payload is set by the scenario).
        controller: reset here, then stepped once every ``control_dt``.
        trajectory: the cycle to track (its rests and moves also define the metrics).
        scenario: 1, 2 or a :class:`Scenario`.
        control_dt: control period T [s]; ``plant.dt`` must divide it.
        record_every: keep one sample every so many control periods (1: all; the
            metrics assume uniform samples).
        progress: called as ``progress(done, total)`` (control periods) about 200
            times during the run and once at its end.
        duration: simulated time [s] (default: the trajectory's; after its end the
            reference holds the final point).
        name: the result's file-name stem (default :func:`run_name`).
        max_error: divergence threshold on the norm ``|q_d - q|`` over the three joints
            [rad]; ``None``: none.
        config_every: for the full plant, keep its full configuration every so many
            control periods (for the Meshcat playback).
        reference: a precomputed ``trajectory.precompute(control_dt, duration)``
            (to share it between runs); computed here when ``None``.
        max_bytes: the memory limit [bytes] (default
            :func:`~delta_pin.validation.max_bytes`).

    Returns:
        A :class:`RunResult`.

    Raises:
        InvalidParameterError: a ``plant`` or ``controller`` that is not one (a name, a
            class, the two swapped: :func:`~delta_pin.sim.parts.check_parts`), a bad period,
            ``record_every``, ``config_every`` or
            ``max_error``, ``plant.dt`` not dividing ``control_dt``, or a control period
            that does not resolve the trajectory (:func:`~delta_pin.sim.plan.check_control_dt`:
            every segment, and the run, at least ten periods).
        SizeLimitError: a run beyond the memory limit (checked before it allocates).
        InvalidInputError: a reference sampled at another period, or a controller
            that does not return three torques.
        SimulationDivergedError: the run diverged (non-finite state or torque,
            tracking error above ``max_error``, or the plant's own check); its
            ``partial`` holds the :class:`RunResult` up to that time.
    """
    check_parts(plant, controller)
    sc = get_scenario(scenario)
    if not isinstance(trajectory, CartesianTrajectory):
        raise InvalidParameterError("trajectory", trajectory, "a CartesianTrajectory")
    if name is not None:
        file_stem("name", name)
    dt_c = check_control_dt(trajectory, control_dt, duration)
    run_periods(trajectory, dt_c, duration, max_bytes)
    substeps = plant_substeps(positive("plant.dt", plant.dt, "s"), dt_c)
    rec = positive_int("record_every", record_every)
    cfg_every = positive_int("config_every", config_every)
    err_max = positive_or_none("max_error", max_error, "rad")
    lim = math.inf if err_max is None else err_max
    if reference is None:
        ref = trajectory.precompute(dt_c, duration, max_bytes=max_bytes)
    else:
        ref = reference
        if abs(ref.dt - dt_c) > 1e-12 * dt_c:
            raise InvalidInputError("reference", ref.dt, f"a reference sampled at {dt_c} s")
    kind = plant_name(plant)
    ctrl_name = str(getattr(controller, "name", type(controller).__name__))
    label = run_name(kind, sc, ctrl_name) if name is None else name
    on = sc.schedule(ref.t, ref.payload, trajectory.payload_intervals)
    full = plant if isinstance(plant, FullPlant) else None
    rc = Recorder(len(ref), rec, cfg_every, full)
    rc.config = {
        "plant": plant_config(plant),
        "controller": {"name": ctrl_name, "repr": repr(controller)},
        "scenario": sc.to_dict(),
        "trajectory": {
            "name": trajectory.name,
            "duration_s": trajectory.duration,
            "cycle": trajectory.to_dict(units=True),
        },
        "control_dt_s": dt_c,
        "control_rate_Hz": 1.0 / dt_c,
        "plant_substeps": substeps,
        "simulated_duration_s": float(ref.t[-1]),
        "record_every": rec,
        "config_every": cfg_every if full is not None else None,
        "max_error_rad": max_error,
    }

    def finish(j: int, c: int, wall: float) -> RunResult:
        return rc.result(j, c, wall, label, kind, ctrl_name, sc, trajectory, ref, on, plant)

    if isinstance(plant, SimplifiedPlant) and plant.compiled is None:
        compile_simplified(plant)  # the same bits, compiled
    plant.reset(ref.q[0])
    controller.reset()
    payload_now = bool(on[0])
    plant.set_payload(sc.payload if payload_now else None)

    # the compiled instant for the built-in controllers on the package's own plants (their
    # measure() gives float64 arrays); any other pair runs the loop below
    own = isinstance(plant, (FullPlant, SimplifiedPlant))
    cc = compiled_controller(controller) if own else None
    counts = [0, 0]  # samples, configurations recorded by run_compiled
    if cc is not None:
        compiled_kernels()  # built (or loaded from the disk cache) before the clock starts
        t0 = time.perf_counter()
        try:
            args = (cc, plant, ref, rc, sc, on, substeps, cfg_every, lim, progress, ctrl_name)
            run_compiled(*args, counts)
        except SimulationDivergedError as exc:
            part = finish(counts[0], counts[1], time.perf_counter() - t0)
            part.complete = False
            part.failure = exc.reason
            exc.partial = part
            raise
        except (SingularityError, AssemblyError) as exc:
            part = finish(counts[0], counts[1], time.perf_counter() - t0)
            raise _left_model(exc, part, plant) from exc
        result = finish(counts[0], counts[1], time.perf_counter() - t0)
        return _finished(result, progress, len(ref), full)

    # Local names: the loop runs 10^4 times per run.
    n = len(ref)
    t_ref, q_ref, dq_ref, ddq_ref = ref.t, ref.q, ref.dq, ref.ddq
    rec_q, rec_qt, rec_dq, rec_x, rec_tau = rc.q, rc.q_true, rc.dq, rc.x, rc.tau
    measure, actual = plant.measure, plant.actuated_position
    # Without an encoder model the measured angles are the true ones: skip the copy.
    exact = getattr(plant, "encoder", False) is None
    platform = None if isinstance(plant, SimplifiedPlant) else plant.platform_position
    step_ctrl = controller.step
    t_list: list[float] = t_ref.tolist()
    on_list: list[bool] = on.tolist()
    lim2 = lim * lim
    term_keys: tuple[str, ...] = ()
    rec_terms: list[Array] = []
    j = 0  # samples recorded
    end = PeriodEnd(plant, sc, on_list, t_list, substeps, cfg_every, rc.cfg_q, rc.cfg_t, progress)
    t0 = time.perf_counter()
    try:
        for k in range(n):
            q, dq = measure()
            qt = q if exact else actual()
            qd = q_ref[k]
            e = qd - qt
            if not e @ e <= lim2:  # also catches NaN
                raise _state_diverged(t_list[k], qt, dq, e, lim)
            tau = step_ctrl(t_list[k], q, dq, qd, dq_ref[k], ddq_ref[k])
            if k == 0:
                tau = np.asarray(tau, dtype=float)
                if tau.shape != (3,):
                    raise InvalidInputError(
                        "tau", tau, f"controller {ctrl_name!r} must return three torques [N m]"
                    )
                term_keys = tuple(controller.terms)
                rc.add_terms(term_keys)
                rec_terms = [rc.terms[key] for key in term_keys]
            if not tau @ tau < math.inf:  # NaN, inf (or beyond 1e154 N m)
                raise _torque_diverged(t_list[k], qt, dq, tau, ctrl_name)
            if k % rec == 0:
                rec_q[j] = q
                rec_qt[j] = qt
                rec_dq[j] = dq
                rec_tau[j] = tau
                if term_keys:
                    terms = controller.terms
                    for key, arr in zip(term_keys, rec_terms, strict=True):
                        arr[j] = terms[key]
                if platform is not None:
                    rec_x[j] = platform()
                j += 1
            if not end(k, tau):
                break
    except SimulationDivergedError as exc:
        part = finish(j, end.c, time.perf_counter() - t0)
        part.complete = False
        part.failure = exc.reason
        exc.partial = part
        raise
    except (SingularityError, AssemblyError) as exc:
        raise _left_model(exc, finish(j, end.c, time.perf_counter() - t0), plant) from exc
    return _finished(finish(j, end.c, time.perf_counter() - t0), progress, n, full)


def _left_model(exc: Exception, part: RunResult, plant: Plant) -> SimulationDivergedError:
    """The divergence of a run whose state left the region where the kinematics (of the
    plant or of a controller's model) exist; ``part`` (the run so far) is kept."""
    part.complete = False
    part.failure = str(exc)
    state = plant.actuated_position(), plant.actuated_velocity()
    return SimulationDivergedError(plant.time, state[0], state[1], str(exc), part)


def _finished(
    result: RunResult, progress: Progress | None, n: int, full: FullPlant | None
) -> RunResult:
    """A complete run's result: the last progress report, the plant's closure residual."""
    if progress is not None:
        progress(n, n)
    if full is not None:
        result.closure_residual = float(full.closure_residual())
    return result


def simulate(
    controller: str = RunConfig.controller,
    plant: str = RunConfig.plant,
    scenario: int | Scenario = RunConfig.scenario,
    trajectory: CartesianTrajectory | str | Path | None = None,
    *,
    control_dt: float = DEFAULT_CONTROL_DT,
    plant_dt: float | None = RunConfig.plant_dt_s,
    integrator: str = RunConfig.integrator,
    mass_model: str = RunConfig.mass_model,
    controller_model: str = RunConfig.controller_model,
    payload_mass_kg: float | None = RunConfig.payload_mass_kg,
    duration: float | None = RunConfig.duration_s,
    params: DeltaParameters | None = None,
    controller_options: Mapping[str, Any] | None = None,
    plant_options: Mapping[str, Any] | None = None,
    record_every: int = 1,
    progress: Progress | None = None,
    name: str | None = None,
    max_error: float | None = DEFAULT_MAX_ERROR,
    max_bytes: int | None = None,
) -> RunResult:
    """Build a plant, a controller and a trajectory by name and run them: the case is a
    :class:`~delta_pin.sim.config.RunConfig` (checked and built there, as a sweep's case).

    Args:
        controller: a name of ``controllers.CONTROLLER_NAMES``; model-based ones get
            :func:`make_model`.
        plant: a name of :data:`~delta_pin.dynamics.registry.PLANT_NAMES`.
        scenario: 1, 2 or a :class:`Scenario`.
        trajectory: a cycle, a cycle file (.toml / .json, see
            :func:`~delta_pin.trajectory.load_cycle`) or ``None`` (the default cycle).
        control_dt: control period [s]. plant_dt: the plant's step [s] (default
            :attr:`~delta_pin.sim.config.RunConfig.plant_step_s`).
        integrator, mass_model: see :func:`~delta_pin.dynamics.registry.make_plant`.
        controller_model: the model-based controllers' model, "paper" (Eq. 12) or "full"
            (the closed loop with ``mass_model``'s rods): :func:`make_model`.
        payload_mass_kg: scenario 2's payload mass [kg] (``None``: the scenario's own).
        duration: simulated time [s] (default: the trajectory's).
        params: the robot (``None``: the paper's).
        controller_options: keyword arguments of the controller (gains, order, ...).
        plant_options: other keyword arguments of the plant.
        record_every, progress, name, max_error, max_bytes: see :func:`run_closed_loop`
            (the control period and the size are checked before the plant is built).
    """
    sc = get_scenario(scenario)
    if not (trajectory is None or isinstance(trajectory, (CartesianTrajectory, str, os.PathLike))):
        raise InvalidParameterError(
            "trajectory", trajectory, "a CartesianTrajectory, a cycle file (.toml/.json) or None"
        )
    if name is not None:
        file_stem("name", name)
    if isinstance(scenario, Scenario) and payload_mass_kg is not None:
        raise InvalidParameterError(
            "payload_mass_kg", payload_mass_kg, "none with a Scenario object (it has its load)"
        )
    config = RunConfig(
        controller=controller,
        plant=plant,
        scenario=2 if sc.carries else 1,  # a custom Scenario runs as given (below)
        cycle=os.fspath(trajectory) if isinstance(trajectory, (str, os.PathLike)) else "default",
        control_rate_hz=1.0 / positive("control_dt", control_dt, "s"),
        plant_dt_s=plant_dt,
        integrator=integrator,
        mass_model=mass_model,
        controller_model=controller_model,
        payload_mass_kg=payload_mass_kg,
        duration_s=duration,
        max_error_rad=DEFAULT_MAX_ERROR if max_error is None else max_error,
        controller_options=dict(controller_options or {}),
        plant_options=dict(plant_options or {}),
    )
    cycle = trajectory if isinstance(trajectory, CartesianTrajectory) else None
    parts = build_run(config, cycle, params, control_dt=control_dt, max_bytes=max_bytes)
    return run_closed_loop(
        parts.plant,
        parts.controller,
        parts.trajectory,
        sc if isinstance(scenario, Scenario) else parts.scenario,
        control_dt,
        record_every,
        progress,
        duration=duration,
        name=name,
        max_error=max_error,
        max_bytes=max_bytes,
    )
