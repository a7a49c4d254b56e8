"""What the batch engine prepares for each case before its chunk runs: the cycle, the
reference, the controller's arrays and model, the robot arrays (:func:`_prepare`, then
:func:`_load` while the chunk runs), and the stores that keep what many cases and calls
share (:class:`_Cache`). :mod:`.engine` runs them."""

from __future__ import annotations

from collections.abc import Hashable, Mapping
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from ..robot.parameters import DeltaParameters
from ..sim.config import RunConfig, plant_step
from ..sim.plan import check_control_dt, plant_substeps, run_periods
from ..trajectory.cycle import CartesianTrajectory, SampledReference
from ..typing import Array
from .control import controller_arrays
from .store import Bounded


@dataclass
class _Prepared:
    """One batchable case, ready for the loop."""

    index: int
    config: RunConfig
    name: str
    trajectory: CartesianTrajectory
    scenario: Any
    ref: SampledReference
    on: Any  # idem
    dt: float
    substeps: int
    controller: Any
    arrays: Any
    robots: Any  # Array while its chunk runs (:func:`_load`), else None
    plants: Array
    noise: tuple[Array, Array] | None  # idem
    resolution: float
    params: DeltaParameters


#: Kept between calls in this process (immutable once built): the models and robot arrays by
#: robot and mass model, the default cycle by robot, the sampled references and the controllers.
_MODELS: Bounded[Any] = Bounded(32)
_ROBOTS: Bounded[Array] = Bounded(32)
_CYCLES: Bounded[CartesianTrajectory] = Bounded(8)
_REFS: Bounded[SampledReference] = Bounded(16)
_CONTROLLERS: Bounded[tuple[Any, Any]] = Bounded(256)


class _Cache:
    """What cases share: the models and robot arrays, the references (process-wide,
    :mod:`.store`), the scaled cycles (this call's)."""

    def __init__(self) -> None:
        self.paths: dict[tuple[Any, ...], tuple[CartesianTrajectory, Any]] = {}
        self.scenarios: dict[tuple[Any, ...], Any] = {}
        self.refs: dict[tuple[Any, ...], SampledReference] = {}
        self.refs_of_path: dict[tuple[Any, ...], SampledReference] = {}

    def cycle(
        self, config: RunConfig, cycle: Any, params: DeltaParameters
    ) -> tuple[CartesianTrajectory, Any]:
        """:func:`~delta_pin.sim.building.case_cycle` of the case, its scaled and scheduled
        path built once per cycle, speed scale and schedule (the ``cycle`` objects of one
        :func:`run_batch` call live through it, so their ids are keys)."""
        from ..sim.building import case_path, case_scenario
        from ..sim.schedules import PAYLOAD_SCHEDULES

        scenario = self.scenarios.get((config.scenario, config.payload_mass_kg))
        if scenario is None:
            scenario = case_scenario(config)
            self.scenarios[(config.scenario, config.payload_mass_kg)] = scenario
        schedule = PAYLOAD_SCHEDULES.get(config.payload_schedule)
        seed = config.payload_seed if schedule is None or schedule.seeded else None
        source = config.cycle if cycle is None else id(cycle)
        key = (source, params, config.speed_scale, config.payload_schedule, seed,
               scenario.carries)  # fmt: skip
        if key not in self.paths:
            self.paths[key] = case_path(config, cycle, params, scenario.carries)
        traj, on = self.paths[key]
        return traj, (scenario if on is None else scenario.with_intervals(on))

    def robot(self, params: DeltaParameters, mass_model: str, payload: Any) -> Array:
        """The robot array with the payload's mass on the platform's stages (the array
        without it, its three stage masses plus the mass: :func:`.robot.robot_array_of`'s
        sums, to the bit)."""
        from .closed_form import PLATFORM_AT
        from .robot import robot_array_of

        base = _ROBOTS.get(
            (params, mass_model), lambda: robot_array_of(self.delta(params, mass_model))
        )
        if payload is None:
            return base
        out: Array = base.copy()  # numpy's copy() is Any at py3.10
        out[PLATFORM_AT : PLATFORM_AT + 3] += float(payload.mass)
        return out

    def delta(self, params: DeltaParameters, mass_model: str) -> Any:
        """The :class:`~delta_pin.robot.DeltaModel` of a robot and mass model, loaded once
        without geometry (the robot arrays and the controllers' models read only its tree
        and closures)."""
        from ..robot.model import DeltaModel

        return _MODELS.get(
            (params, mass_model),
            lambda: DeltaModel.load(params, mass_model, geometry=False),  # type: ignore[arg-type]
        )

    def default_cycle(self, params: DeltaParameters) -> CartesianTrajectory:
        from ..trajectory.cycle import default_cycle

        return _CYCLES.get(params, lambda: default_cycle(params))

    def controller(self, config: RunConfig, dt: float, params: DeltaParameters) -> tuple[Any, Any]:
        """The controller object (its name and terms) and its arrays, built once per
        controller, options and period; a model-based one with the model the single path
        gives it (:func:`~delta_pin.sim.building.build_run`: ``controller_model`` of the
        robot with ``model_error`` applied, the full one with ``mass_model``'s rods)."""
        import controllers

        from ..dynamics.full_model import FullModel
        from ..dynamics.paper_model import PaperModel
        from ..sim.config import model_parameters

        key: tuple[Any, ...] = (config.controller, _value_key(dict(config.controller_options)), dt)
        robot = None
        if config.controller in controllers.MODEL_BASED:
            robot = model_parameters(config.model_error, params)
            key += (config.controller_model, robot)
            if config.controller_model == "full":
                key += (config.mass_model,)

        def build() -> tuple[Any, Any]:
            model: Any = None
            if robot is not None:
                model = (
                    FullModel(self.delta(robot, config.mass_model))
                    if config.controller_model == "full"
                    else PaperModel(robot)
                )
            ctrl = controllers.make_controller(
                config.controller, model, dt=dt, **dict(config.controller_options)
            )
            return ctrl, controller_arrays(ctrl)

        return _CONTROLLERS.get(key, build)

    def reference(
        self, traj: CartesianTrajectory, dt: float, duration: float | None
    ) -> SampledReference:
        """The reference of one of :meth:`cycle`'s paths sampled every dt [s] for
        ``duration`` [s] (None: the path's own), one per path, geometry and payload flags
        (the samples from the process-wide store, shared by paths of the same geometry)."""
        from ..sweep.planning import canonical_json

        # a path of :meth:`cycle` lives as long as this cache, so its id is a key: one JSON
        # text a path, not one a case (a tenth of a batch's preparation)
        fast = (id(traj), dt, duration)
        if fast in self.refs_of_path:
            return self.refs_of_path[fast]
        data = traj.to_dict()
        key = (canonical_json(data), traj.params, dt, duration)
        if key in self.refs:
            self.refs_of_path[fast] = self.refs[key]
            return self.refs[key]
        # the path's samples do not depend on the payload flags of its segments (a random
        # schedule gives each seed its own): one precompute per geometry, the flags per cycle
        shape = {**data, "segments": [{k: v for k, v in seg.items() if k != "payload"}
                                      for seg in data["segments"]]}  # fmt: skip
        geo = (canonical_json(shape), traj.params, dt, duration)
        ref = _REFS.get(geo, lambda: traj.precompute(dt, duration))
        flags = np.asarray(traj.payload_active(ref.t), dtype=bool)
        if not np.array_equal(flags, ref.payload):
            ref = replace(ref, payload=flags)
        self.refs[key] = self.refs_of_path[fast] = ref
        return ref


def _value_key(value: Any) -> Hashable:
    """A key equal for equal option values, of any nesting of mappings, sequences, numpy
    arrays and scalars (a numpy array by its type, shape and bytes: its repr elides)."""
    if isinstance(value, np.ndarray):
        return ("ndarray", value.dtype.str, value.shape, value.tobytes())
    if isinstance(value, Mapping):
        return ("map", tuple(sorted((repr(k), _value_key(v)) for k, v in value.items())))
    if isinstance(value, (list, tuple)):
        return (type(value).__name__, tuple(_value_key(v) for v in value))
    return (type(value).__name__, repr(value))


def _noise(config: RunConfig, n: int) -> tuple[Array, Array] | None:
    """The encoder's noise of n readings, drawn as :class:`~delta_pin.dynamics.Encoder`
    draws it (``normal(0, s, 3)`` for the angles, then for the velocities, each reading): the
    same standard normals in the same order, drawn at once and scaled as ``normal`` scales
    them (0 + s z; tests/batch/test_engine.py checks the bits)."""
    sq, sv = config.encoder_noise_rad, config.encoder_velocity_noise_rad_s
    if sq <= 0.0 and sv <= 0.0:
        return None
    rng = np.random.default_rng(config.encoder_seed_used)
    nq, nv = np.zeros((n, 3)), np.zeros((n, 3))
    if sq > 0.0 and sv > 0.0:
        z = rng.standard_normal((n, 6))
        nq[:], nv[:] = 0.0 + sq * z[:, :3], 0.0 + sv * z[:, 3:]
    elif sq > 0.0:
        nq[:] = 0.0 + sq * rng.standard_normal((n, 3))
    else:
        nv[:] = 0.0 + sv * rng.standard_normal((n, 3))
    return nq, nv


def _prepare(
    index: int, config: RunConfig, cycle: Any, params: DeltaParameters, cache: _Cache
) -> _Prepared:
    if cycle is None and config.cycle == "default":
        cycle = cache.default_cycle(params)
    traj, scenario = cache.cycle(config, cycle, params)
    dt_c = check_control_dt(traj, config.control_dt_s, config.duration_s)
    run_periods(traj, dt_c, config.duration_s)
    dt = plant_step(config.plant, config.plant_dt_s, dt_c)
    substeps = plant_substeps(dt, dt_c)
    ref = cache.reference(traj, dt_c, config.duration_s)
    ctrl, arrays = cache.controller(config, dt_c, params)
    if config.plant == "full":
        plants = np.zeros((2, 1))
    else:  # the simplified plant as the single path builds it, without and with the load
        from ..sim.building import plant_of
        from .simplified import plant_array

        plant = plant_of(config, params, dt)
        plant.set_payload(None)
        off = plant_array(plant)
        plant.set_payload(scenario.payload)
        plants = np.stack([off, plant_array(plant)])
    resolution = config.encoder_step_rad
    name = f"case{index}"
    return _Prepared(
        index, config, name, traj, scenario, ref, None, dt, substeps, ctrl,
        arrays, None, plants, None, resolution or 0.0, params,
    )  # fmt: skip


def _load(p: _Prepared, cache: _Cache) -> None:
    """What a case holds only while its chunk runs (its size grows with the run, or is the
    same for many cases): the payload flags a period, the robot arrays without and with the
    payload (the simplified plant: the lengths, for X of its angles), the encoder's noise."""
    p.on = p.scenario.schedule(p.ref.t, p.ref.payload, p.trajectory.payload_intervals)
    if p.config.plant == "full":
        mm = p.config.mass_model
        p.robots = np.stack(
            [cache.robot(p.params, mm, None), cache.robot(p.params, mm, p.scenario.payload)]
        )
    else:
        kin = cache.robot(p.params, "distributed", None)
        p.robots = np.stack([kin, kin])
    p.noise = _noise(p.config, len(p.ref))


def _unload(p: _Prepared) -> None:
    p.on = p.robots = p.noise = None
