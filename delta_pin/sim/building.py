"""The one build of a case: :func:`build_run` turns a checked
:class:`~delta_pin.sim.config.RunConfig` into a plant, a controller, the (scaled, scheduled)
cycle and the scenario."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from ..dynamics.encoder import Encoder
from ..dynamics.friction import Friction
from ..dynamics.payload import Payload
from ..dynamics.registry import make_controller_model, make_plant
from ..errors import InvalidParameterError
from ..trajectory.cycle import CartesianTrajectory, cycle_from_dict, default_cycle
from ..trajectory.io import load_cycle
from .config import RunConfig, RunParts, model_parameters, plant_step, scaled_cycle
from .plan import check_control_dt, run_periods
from .scenarios import Scenario, get_scenario
from .schedules import Intervals, covers, schedule_intervals

__all__ = ["build_run", "case_cycle", "case_path", "case_scenario", "plant_of"]


def case_cycle(config: RunConfig, cycle: Any, params: Any) -> tuple[CartesianTrajectory, Scenario]:
    """The cycle the case tracks (``cycle`` scaled by ``speed_scale``) and its scenario on
    the case's payload schedule: ``cycle`` keeps the cycle's payload segments, the others put
    their on-intervals on the scenario and flag the segments they cover whole (the metrics'
    ``payload`` of a rest)."""
    scenario = case_scenario(config)
    traj, on = case_path(config, cycle, params, scenario.carries)
    return traj, (scenario if on is None else scenario.with_intervals(on))


def case_path(
    config: RunConfig, cycle: Any, params: Any, carries: bool
) -> tuple[CartesianTrajectory, Intervals | None]:
    """:func:`case_cycle`'s cycle and the payload's on-intervals [s] of the case's schedule
    (``None``: the scenario's own, for ``payload_schedule = "cycle"`` or a scenario that
    ``carries`` nothing). It reads ``cycle``, ``params`` and the config's ``cycle``,
    ``speed_scale``, ``payload_schedule`` and ``payload_seed`` only (what a cache of it is
    keyed on)."""
    if cycle is None:
        cycle = (
            default_cycle(params) if config.cycle == "default" else load_cycle(config.cycle, params)
        )
    if isinstance(cycle, CartesianTrajectory):
        if config.speed_scale == 1.0 and (config.payload_schedule == "cycle" or not carries):
            return cycle, None
        cycle = cycle.to_dict()
    if not isinstance(cycle, Mapping):
        raise InvalidParameterError("cycle", cycle, "a CartesianTrajectory or its mapping")
    data = scaled_cycle(cycle, config.speed_scale, False)
    if config.payload_schedule == "cycle" or not carries:
        return cycle_from_dict(data, params, check=False), None  # s does not move the path
    traj = cycle_from_dict(data, params, check=False)
    on = schedule_intervals(config.payload_schedule, traj, config.payload_seed)
    return traj.with_payload([covers(on, t.t_start, t.t_end) for t in traj.timeline]), on


def case_scenario(config: RunConfig) -> Scenario:
    """The case's scenario with its payload mass (the same body, its inertia scaled)."""
    scenario = get_scenario(config.scenario)
    if scenario.payload is not None and config.payload_mass_kg is not None:
        p, m = scenario.payload, float(config.payload_mass_kg)
        k = m / p.mass
        inertia = tuple((r[0] * k, r[1] * k, r[2] * k) for r in p.inertia)
        scenario = scenario.with_payload(Payload(m, p.com, inertia))
    return scenario


def plant_of(config: RunConfig, params: Any, dt: float) -> Any:
    """The plant of ``config`` (its kind, step dt [s], integrator, mass model, encoder,
    friction, torque limit and other options) on the robot ``params``."""
    options = dict(config.plant_options)
    if config.plant != "mujoco":
        resolution = config.encoder_step_rad
        noise, vnoise = config.encoder_noise_rad, config.encoder_velocity_noise_rad_s
        if resolution is not None or noise > 0.0 or vnoise > 0.0:
            options["encoder"] = Encoder(resolution, noise, vnoise, seed=config.encoder_seed_used)
        friction = Friction(
            viscous=config.friction_viscous_Nms_rad,
            coulomb=config.friction_coulomb_Nm,
            smoothing=config.friction_smoothing_rad_s,
            passive_viscous=config.friction_passive_viscous_Nms_rad,
        )
        if friction.active:
            options["friction"] = friction
        if config.torque_limit_Nm is not None:
            options["torque_limit"] = config.torque_limit_Nm
    return make_plant(
        config.plant,
        dt=dt,
        integrator=config.integrator,
        mass_model=config.mass_model,
        params=params,
        **options,
    )


def build_run(
    config: RunConfig,
    cycle: Any = None,
    params: Any = None,
    *,
    control_dt: float | None = None,
    max_bytes: int | None = None,
) -> RunParts:
    """The objects of the case ``config`` (:class:`~delta_pin.sim.config.RunParts`); the
    control period and the run's size are checked against the cycle before the plant is
    built.

    Args:
        config: the case.
        cycle: the cycle, unscaled: a :class:`~delta_pin.trajectory.CartesianTrajectory`,
            its file-format mapping, or ``None`` (``config.cycle``: the default cycle of
            ``params``, or that file).
        params: the robot (:class:`~delta_pin.robot.DeltaParameters`; ``None``: the
            paper's). The controllers' model is this robot with ``model_error`` applied.
        control_dt: the control period [s] exactly (default 1 / ``control_rate_hz``).
        max_bytes: the memory limit [bytes] the run is checked against.

    Raises:
        InvalidParameterError: a control period that does not resolve the cycle, or an
            option the plant or the controller refuses.
        SizeLimitError: a run beyond the memory limit.
    """
    import controllers

    dt_c = config.control_dt_s if control_dt is None else control_dt
    traj, scenario = case_cycle(config, cycle, params)
    dt_c = check_control_dt(traj, dt_c, config.duration_s)
    run_periods(traj, dt_c, config.duration_s, max_bytes)
    plant = plant_of(config, params, plant_step(config.plant, config.plant_dt_s, dt_c))
    model = None
    if config.controller in controllers.MODEL_BASED:  # only they get (and cost) a model
        robot = model_parameters(config.model_error, params)
        model = make_controller_model(config.controller_model, robot, config.mass_model)
    controller = controllers.make_controller(
        config.controller, model, dt=dt_c, **dict(config.controller_options)
    )
    return RunParts(
        plant, controller, traj, scenario, dt_c, config.duration_s, config.max_error_rad
    )
