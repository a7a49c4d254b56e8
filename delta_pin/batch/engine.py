"""Run many closed-loop cases at once: :func:`run_batch`.

A batch is a list of :class:`~delta_pin.sim.config.RunConfig`. The cases the compiled loop
covers (:func:`unbatchable` says why another is not) run in one call of
:func:`~delta_pin.batch.kernels.run_loop` per chunk (:mod:`~delta_pin.batch.lockstep`: by
blocks of 8 to 16 robots on the lanes, or one robot per thread); the others run on
the single-case path (:func:`~delta_pin.sim.runner.run_closed_loop`), and each outcome says
which engine ran it. A case's result is a :class:`~delta_pin.sim.results.RunResult` built
from the recorded signals as the single-case runner builds it, so its metrics are computed
by the same code. docs/batch.md says why the engine is built this way.
"""

from __future__ import annotations

import math
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace
from typing import Any, Protocol

import numpy as np

from ..dynamics.motor_coordinates import MOTORS
from ..errors import InvalidParameterError, JointLimitError, SimulationDivergedError
from ..robot.parameters import DeltaParameters
from ..sim.config import RunConfig
from ..sim.results import RunResult
from ..trajectory.cycle import CartesianTrajectory, SampledReference
from ..typing import Array
from ..validation import file_stem, positive_int
from . import loop, summary
from .control import KINDS
from .model_based import MODEL_SIZE
from .prepare import (  # noqa: F401  (the stores and builders, re-exported for the tests)
    _CONTROLLERS,
    _CYCLES,
    _MODELS,
    _REFS,
    _ROBOTS,
    _Cache,
    _load,
    _noise,
    _prepare,
    _Prepared,
    _unload,
    _value_key,
)

__all__ = [
    "BATCH",
    "SINGLE",
    "Outcome",
    "unbatchable",
    "run_batch",
    "run_with",
    "BatchController",
    "DEFAULT_CHUNK",
]

#: The engines an outcome names.
BATCH, SINGLE = "batch", "single"
#: Cases run in one call of the compiled loop (the recorded signals of a chunk are held
#: at once: about 1.9 MB per case and 10 s of robot time at 1 kHz).
DEFAULT_CHUNK = 64


@dataclass(slots=True)
class Outcome:
    """What one case gave: its result (complete, or up to where it stopped; a
    :class:`~.summary.RunSummary` for a batched case run without recording), the error
    that stopped it (``None``: complete; a :class:`SimulationDivergedError` with the
    partial result; or another DeltaError raised for the case) and the engine that ran it
    (:data:`BATCH` or :data:`SINGLE`)."""

    result: RunResult | summary.RunSummary | None
    error: BaseException | None
    engine: str


def unbatchable(config: RunConfig) -> str | None:
    """Why the compiled loop cannot run ``config`` (``None``: it can). It runs the full
    plant with RK4 and the simplified plant with every scheme, every built-in controller
    (PD, PID, PD + BSNN, and PD + gravity and computed torque on the paper's or the full
    model, with its model errors and assumed payload), payloads and their schedules, the
    torque limit, the motors' and the passive joints' friction and the encoder. Its full
    plant integrates the motor angles: the default case, and the full plant's
    ``plant_options={"coordinates": "motors"}``; an explicit ``"tree"`` asks for the tree's
    scheme, which runs on the single-case path (docs/batch.md)."""
    if config.plant not in ("full", "simplified"):
        return f"the {config.plant} plant runs on the single-case path"
    if config.controller not in KINDS:
        return f"the controller {config.controller!r} runs on the single-case path"
    if config.plant == "full" and config.integrator != "rk4":
        return f"the {config.integrator} integrator runs on the single-case path"
    options = dict(config.plant_options)
    coordinates = options.get("coordinates")
    if config.plant == "full" and isinstance(coordinates, str) and coordinates == MOTORS:
        del options["coordinates"]  # the loop's own scheme
    if options:
        return f"the plant options {sorted(options)} run on the single-case path"
    return None


def run_batch(
    configs: Sequence[RunConfig],
    cycle: Any = None,
    params: DeltaParameters | None = None,
    *,
    names: Sequence[str] | None = None,
    chunk: int = DEFAULT_CHUNK,
    record: bool = True,
) -> list[Outcome]:
    """Run every case of ``configs``; one :class:`Outcome` per case, in order.

    Args:
        configs: the cases.
        cycle: the cycle of every case (a :class:`CartesianTrajectory` or its mapping;
            ``None``: each case's own ``cycle``), or a sequence of one per case.
        params: the robot (default the paper's).
        names: the results' names (default ``case<i>``).
        chunk: cases per call of the compiled loop (their signals are held at once).
        record: record every signal (each batched case's result a
            :class:`~delta_pin.sim.results.RunResult`); ``False``: the loop accumulates the
            metrics only and each batched case's result is a :class:`~.summary.RunSummary`
            (a few hundred bytes; the cases on the single-case path keep their RunResult).

    A case that fails to build (an invalid option) is an outcome with its error, as is a
    diverging one (with its partial result); the others go on.

    Raises:
        InvalidParameterError: ``configs`` is not a sequence of :class:`RunConfig`, or
            ``cycle``, ``params``, ``names``, ``chunk`` or ``record`` is not of the kind above
            (before
            anything runs).
    """
    from ..sim.building import build_run
    from ..sim.runner import run_closed_loop

    if isinstance(configs, (str, bytes, Mapping)) or not isinstance(configs, Sequence):
        raise InvalidParameterError("configs", configs, "a sequence of RunConfig")
    for i, config in enumerate(configs):
        if not isinstance(config, RunConfig):
            raise InvalidParameterError(f"configs[{i}]", config, "a RunConfig")
    if params is not None and not isinstance(params, DeltaParameters):
        raise InvalidParameterError("params", params, "a DeltaParameters or None")
    size = positive_int("chunk", chunk)
    if not isinstance(record, bool):
        raise InvalidParameterError("record", record, "True or False")
    if names is not None:
        if isinstance(names, (str, bytes)) or len(names) != len(configs):
            raise InvalidParameterError("names", names, f"{len(configs)} file-name stems")
        for n in names:
            file_stem("names", n)
    if isinstance(cycle, (list, tuple)):
        if len(cycle) != len(configs):
            raise InvalidParameterError("cycle", cycle, f"one cycle, or {len(configs)} of them")
        cycles = list(cycle)
    else:
        cycles = [cycle] * len(configs)
    for c in cycles:
        if c is not None and not isinstance(c, (CartesianTrajectory, Mapping)):
            raise InvalidParameterError(
                "cycle", c, "a CartesianTrajectory, its file-format mapping or None"
            )
    robot = DeltaParameters.paper() if params is None else params
    out: list[Outcome | None] = [None] * len(configs)
    cache = _Cache()
    ready: list[_Prepared] = []
    for i, config in enumerate(configs):
        name = names[i] if names is not None else f"case{i}"
        if unbatchable(config) is not None:
            try:
                parts = build_run(config, cycles[i], params)
                res = run_closed_loop(
                    parts.plant, parts.controller, parts.trajectory, parts.scenario,
                    parts.control_dt, duration=parts.duration, name=name,
                    max_error=parts.max_error,
                )  # fmt: skip
                out[i] = Outcome(res, None, SINGLE)
            except SimulationDivergedError as exc:
                out[i] = Outcome(exc.partial, exc, SINGLE)
            except Exception as exc:  # a case that raises is its outcome, as on the single path
                out[i] = Outcome(None, exc, SINGLE)
            continue
        try:
            prepared = _prepare(i, config, cycles[i], robot, cache)
        except Exception as exc:  # a case that raises is its outcome, as on the single path
            out[i] = Outcome(None, exc, BATCH)
            continue
        prepared.name = name
        ready.append(prepared)
    groups: dict[tuple[Any, ...], list[_Prepared]] = {}
    for p in ready:  # one plant and one BSNN structure a call
        a = p.arrays
        key = (p.config.plant, a.knots.tobytes(), a.coef.shape, a.state.shape)
        groups.setdefault(key, []).append(p)
    for members in groups.values():
        for s in range(0, len(members), size):
            part = members[s : s + size]
            for p in part:
                _load(p, cache)
            for p, outcome in zip(part, _run_chunk(part, record), strict=True):
                out[p.index] = outcome
                _unload(p)
    return [o for o in out if o is not None]


def _run_chunk(cases: list[_Prepared], record: bool = True) -> list[Outcome]:
    from . import kernels

    n_rob = len(cases)
    refs: dict[int, int] = {}
    ref_list: list[SampledReference] = []
    wins: list[Array] = []
    for p in cases:
        if id(p.ref) not in refs:
            refs[id(p.ref)] = len(ref_list)
            ref_list.append(p.ref)
            wins.append(np.zeros((0, 4)) if record else summary.windows(p.ref.t, p.trajectory))
    n_max = max(len(r) for r in ref_list)
    ref_q = np.zeros((len(ref_list), n_max, 3))
    ref_dq = np.zeros((len(ref_list), n_max, 3))
    w_max = max(1, max(len(w) for w in wins))
    win = np.zeros((len(ref_list), w_max, 4))
    n_win = np.array([len(w) for w in wins], dtype=np.int64)
    for j, w in enumerate(wins):
        win[j, : len(w)] = w
    ref_x = np.zeros((len(ref_list), n_max if not record else 1, 3))
    if not record:
        for j, r in enumerate(ref_list):
            ref_x[j, : len(r)] = r.x
    acc = np.zeros((n_rob, summary.accumulator_size(w_max)))
    if not record:
        for i, p in enumerate(cases):
            row = summary.empty_row(wins[refs[id(p.ref)]])
            acc[i, : len(row)] = row
    ref_ddq = np.zeros((len(ref_list), n_max, 3))
    for j, r in enumerate(ref_list):
        ref_q[j, : len(r)], ref_dq[j, : len(r)], ref_ddq[j, : len(r)] = r.q, r.dq, r.ddq
    noisy = any(p.noise is not None for p in cases)
    shape = (n_rob, n_max, 3) if noisy else (1, 1, 3)
    noise_q, noise_dq = np.zeros(shape), np.zeros(shape)
    on = np.zeros((n_rob, n_max), dtype=np.uint8)
    for i, p in enumerate(cases):
        on[i, : len(p.ref)] = p.on
        if p.noise is not None:
            noise_q[i, : len(p.ref)], noise_dq[i, : len(p.ref)] = p.noise
    first = cases[0].arrays
    kind = loop.FULL if cases[0].config.plant == "full" else loop.SIMPLIFIED
    c = {
        "plant_kind": kind,
        "robots": np.ascontiguousarray(np.stack([p.robots for p in cases])),
        "plants": np.ascontiguousarray(np.stack([p.plants for p in cases])),
        "q0": np.array([p.ref.q[0] for p in cases]),
        "ref_q": ref_q,
        "ref_dq": ref_dq,
        "ref_of": np.array([refs[id(p.ref)] for p in cases], dtype=np.int64),
        "n_periods": np.array([len(p.ref) for p in cases], dtype=np.int64),
        "on": on,
        "dt": np.array([p.dt for p in cases]),
        "substeps": np.array([p.substeps for p in cases], dtype=np.int64),
        "limit": np.array([_or_inf(p.config.torque_limit_Nm) for p in cases]),
        "fric": np.array([_friction(p.config) for p in cases]),
        "q_range": np.array([[p.params.q_min, p.params.q_max, 1.0] for p in cases]),
        "max_error": np.array([p.config.max_error_rad for p in cases]),
        "resolution": np.array([p.resolution for p in cases]),
        "noisy": noisy,
        "noise_q": noise_q,
        "noise_dq": noise_dq,
        "kind": np.array([p.arrays.kind for p in cases], dtype=np.int64),
        "gains": np.array([p.arrays.gains for p in cases]),
        "state": np.array([p.arrays.state for p in cases]),
        "knots": first.knots,
        "start": first.start,
        "inv_h": first.inv_h,
        "coef": first.coef,
        "active": first.active,
    }
    n_rec = n_max if record else 1  # the summary records nothing
    rec = {k: np.zeros((n_rob if record else 1, n_rec, 3)) for k in ("q", "qt", "dq", "tau", "x")}
    terms = np.zeros((n_rob if record else 1, n_rec, 2, 3))
    status = np.zeros(n_rob, dtype=np.int64)
    n_done = np.zeros(n_rob, dtype=np.int64)
    q_end, t_end = np.zeros((n_rob, 6)), np.zeros(n_rob)
    model = np.zeros((n_rob, MODEL_SIZE))
    for i, p in enumerate(cases):
        model[i, : p.arrays.model.shape[0]] = p.arrays.model
    t0 = time.perf_counter()
    kernels.run_loop(
        *c.values(), rec["q"], rec["qt"], rec["dq"], rec["tau"], rec["x"], terms, status,
        n_done, q_end, t_end, ref_ddq, model, not record, ref_x, win, n_win, acc,
    )  # fmt: skip
    wall = (time.perf_counter() - t0) / n_rob
    if not record:
        return [
            _summary_outcome(
                p,
                acc[i],
                wins[refs[id(p.ref)]],
                int(status[i]),
                int(n_done[i]),
                q_end[i],
                float(t_end[i]),
                wall,
            )  # fmt: skip
            for i, p in enumerate(cases)
        ]
    return [
        _outcome(
            p, i, rec, terms, int(status[i]), int(n_done[i]), q_end[i], float(t_end[i]), wall
        )  # fmt: skip
        for i, p in enumerate(cases)
    ]


def _simplified_x(qt: Array, params: DeltaParameters) -> Array:
    """The platform centre [m] of the angles qt (j, 3), as the single-case Recorder makes it."""
    from ..robot import kinematics as kin
    from ..sim.recorder import _fk_or_nan

    try:
        return np.asarray(kin.forward_kinematics(qt, params), dtype=float).reshape(len(qt), 3)
    except (ArithmeticError, ValueError):  # a diverged run may end off the workspace
        return np.array([_fk_or_nan(row, params) for row in qt]).reshape(len(qt), 3)


def _or_inf(value: float | None) -> float:
    return math.inf if value is None else float(value)


def _friction(config: RunConfig) -> list[float]:
    cv, cc = config.friction_viscous_Nms_rad, config.friction_coulomb_Nm
    return [cv, cv, cv, cc, cc, cc, config.friction_smoothing_rad_s,
            config.friction_passive_viscous_Nms_rad]  # fmt: skip


def _outcome(
    p: _Prepared,
    i: int,
    rec: Mapping[str, Array],
    terms: Array,
    status: int,
    j: int,
    q_end: Array,
    t_end: float,
    wall: float,
) -> Outcome:
    ref = p.ref
    names = p.controller.term_names
    x = rec["x"][i, :j].copy()
    if p.config.plant == "simplified" and j:  # as the single path's Recorder: FK of the angles
        x = _simplified_x(rec["qt"][i, :j], p.params)
    result = RunResult(
        name=p.name,
        plant=p.config.plant,
        controller=p.controller.name,
        scenario=p.scenario,
        trajectory=p.trajectory,
        control_dt=ref.dt,
        t=ref.t[:j].copy(),
        q=rec["q"][i, :j].copy(),
        q_true=rec["qt"][i, :j].copy(),
        dq=rec["dq"][i, :j].copy(),
        q_desired=ref.q[:j].copy(),
        dq_desired=ref.dq[:j].copy(),
        x=x,
        x_desired=ref.x[:j].copy(),
        tau=rec["tau"][i, :j].copy(),
        terms={name: terms[i, :j, n].copy() for n, name in enumerate(names)},
        payload=np.asarray(p.on[:j]).copy(),
        t_config=None,
        q_config=None,
        wall_time=wall,
        config={
            "engine": BATCH,
            "case": p.config.to_dict(),
            "plant_options": dict(p.config.plant_options),
        },
        params=p.params,
    )
    return _ended(p, result, status, j, q_end, t_end)


def _summary_outcome(
    p: _Prepared, acc: Array, win: Array, status: int, j: int, q_end: Array, t_end: float,
    wall: float,
) -> Outcome:  # fmt: skip
    """A case run with ``record=False``: its :class:`~.summary.RunSummary`."""
    result = summary.RunSummary(
        name=p.name, plant=p.config.plant, controller=p.controller.name, scenario=p.scenario,
        trajectory=p.trajectory, control_dt=p.ref.dt, n_samples=j, t=p.ref.t, window=win,
        accumulators=acc.copy(), wall_time=wall, params=p.params,
    )  # fmt: skip
    return _ended(p, result, status, j, q_end, t_end)


def _ended(
    p: _Prepared,
    result: RunResult | summary.RunSummary,
    status: int,
    j: int,
    q_end: Array,
    t_end: float,
) -> Outcome:
    """The outcome of a case whose loop ended with ``status`` after j samples: complete, or
    partial with the error that stopped it (the error holds the partial result)."""
    if status == loop.DONE:
        return Outcome(result, None, BATCH)
    err = _stop_error(p, status, j, q_end, t_end)
    result.complete = False
    result.failure = err.reason
    err.partial = result
    return Outcome(result, err, BATCH)


def _stop_error(
    p: _Prepared, status: int, j: int, q_end: Array, t_end: float
) -> SimulationDivergedError:
    """The error of a run that stopped with ``status`` after j samples, as the single path
    raises it."""
    ref = p.ref
    k = min(j, len(ref) - 1)
    q, dq = q_end[:3].copy(), q_end[3:].copy()
    if status == loop.TRACKING:  # the single path's own message
        from ..sim.runner import _state_diverged

        e = ref.q[k] - q
        err: SimulationDivergedError = _state_diverged(
            float(ref.t[k]), q, dq, e, p.config.max_error_rad
        )
    elif status == loop.JOINT_RANGE:
        lo, hi = p.params.q_min, p.params.q_max
        m = next(m for m in range(3) if not lo <= q[m] <= hi)
        err = JointLimitError(t_end, q, dq, m, float(q[m]), (lo, hi))
    else:
        # a stop at the control instant (the controller's) is at t_k, as on the single path
        at = float(ref.t[k]) if status in (loop.TORQUE, loop.CONTROLLER) else t_end
        err = SimulationDivergedError(at, q, dq, loop.REASONS[status])
    return err


class BatchController(Protocol):
    """A controller of N robots at once, written in numpy: what :func:`run_with` calls.

    ``reset(n)`` before the run; ``step(t, q, dq, q_d, dq_d, ddq_d)`` once a control period
    with arrays of shape (N, 3) (the measured angles [rad] and velocities [rad/s], the
    reference's angles, velocities [rad/s] and accelerations [rad/s^2]; t [s]) returns the
    torques (N, 3) [N m]. A row whose robot has stopped is passed too; its torque is unused.
    """

    name: str

    def reset(self, n: int) -> None: ...

    def step(self, t: float, q: Array, dq: Array, q_d: Array, dq_d: Array, ddq_d: Array) -> Any: ...


@dataclass(frozen=True)
class _Named:
    """The name and terms of a controller a batch records (a protocol one has none)."""

    name: str
    term_names: tuple[str, ...] = ()


def run_with(
    controller: BatchController,
    configs: Sequence[RunConfig],
    cycle: Any = None,
    params: DeltaParameters | None = None,
) -> list[Outcome]:
    """Run ``configs`` (their plant, payload, friction, torque limit, max error; their
    ``controller`` is not used) under ``controller``, called once a control period for all
    the cases (:class:`BatchController`), with the compiled plants in between
    (:func:`~delta_pin.batch.lockstep.advance`). The cases share one control grid (the same
    cycle, speed, rate and duration) and read their angles exactly (no encoder).

    Raises:
        InvalidParameterError: a case the batch does not cover (:func:`unbatchable`), an
            encoder, cases on different grids or plants, a controller without ``step`` and
            ``reset``, or torques of another shape than (N, 3).
    """
    from . import kernels

    if not callable(getattr(controller, "step", None)) or not callable(
        getattr(controller, "reset", None)
    ):
        raise InvalidParameterError("controller", controller, "an object with reset(n), step(...)")
    if isinstance(configs, (str, bytes, Mapping)) or not isinstance(configs, Sequence):
        raise InvalidParameterError("configs", configs, "a sequence of RunConfig")
    if not configs:
        return []
    cache = _Cache()
    robot = DeltaParameters.paper() if params is None else params
    cases: list[_Prepared] = []
    for i, config in enumerate(configs):
        if not isinstance(config, RunConfig):
            raise InvalidParameterError(f"configs[{i}]", config, "a RunConfig")
        why = unbatchable(config)
        if why is not None:
            raise InvalidParameterError(f"configs[{i}]", config.plant, f"a batched case: {why}")
        p = _prepare(i, config, cycle, robot, cache)
        _load(p, cache)
        if p.noise is not None or p.resolution:
            raise InvalidParameterError(f"configs[{i}]", "encoder", "exact angles (no encoder)")
        cases.append(p)
    first = cases[0]
    for i, p in enumerate(cases):  # one reference (the cache gives one object per grid)
        if p.ref is not first.ref or p.config.plant != first.config.plant:
            raise InvalidParameterError(
                f"configs[{i}]", p.config.plant,
                "the first case's plant and reference (cycle, speed, control grid)",
            )  # fmt: skip
    n_rob, n = len(cases), len(first.ref)
    ref = first.ref
    kind = loop.FULL if first.config.plant == "full" else loop.SIMPLIFIED
    robots = np.ascontiguousarray(np.stack([p.robots for p in cases]))
    plants = np.ascontiguousarray(np.stack([p.plants for p in cases]))
    on = np.array([p.on for p in cases], dtype=np.uint8)
    q = np.array([p.ref.q[0] for p in cases])
    dq = np.zeros((n_rob, 3))
    alive = np.ones(n_rob, dtype=np.bool_)
    loaded = on[:, 0].copy()
    args = (
        np.array([p.substeps for p in cases], dtype=np.int64),
        np.array([p.dt for p in cases]),
        np.array([_or_inf(p.config.torque_limit_Nm) for p in cases]),
        np.array([_friction(p.config) for p in cases]),
        np.array([[p.params.q_min, p.params.q_max, 1.0] for p in cases]),
        np.empty((n_rob, 23, 3)),
    )
    status = np.zeros(n_rob, dtype=np.int64)
    t_plant, t_end = np.zeros(n_rob), np.zeros(n_rob)
    lim2 = np.array([p.config.max_error_rad**2 for p in cases])
    rec = {k: np.zeros((n_rob, n, 3)) for k in ("q", "qt", "dq", "tau", "x")}
    n_done = np.full(n_rob, n, dtype=np.int64)
    x = np.empty((n_rob, 3))
    controller.reset(n_rob)
    t0 = time.perf_counter()
    for k in range(n):
        e = ref.q[k] - q
        bad = alive & ~((e * e).sum(axis=1) <= lim2)
        for r in np.flatnonzero(bad):
            alive[r], n_done[r], t_end[r] = False, k, ref.t[k]
            status[r] = loop.STATE if not np.isfinite(q[r]).all() else loop.TRACKING
        if not alive.any():
            break
        tau = np.asarray(
            controller.step(float(ref.t[k]), q.copy(), dq.copy(), np.tile(ref.q[k], (n_rob, 1)),
                            np.tile(ref.dq[k], (n_rob, 1)), np.tile(ref.ddq[k], (n_rob, 1))),
            dtype=float,
        )  # fmt: skip
        if tau.shape != (n_rob, 3):
            raise InvalidParameterError("tau", tau.shape, f"torques of shape ({n_rob}, 3)")
        for r in np.flatnonzero(alive & ~np.isfinite((tau * tau).sum(axis=1))):
            alive[r], n_done[r], status[r], t_end[r] = False, k, loop.TORQUE, ref.t[k]
        if kind == loop.FULL:
            kernels.positions(robots, loaded, q, alive, x)
            rec["x"][alive, k] = x[alive]
        rec["q"][alive, k] = rec["qt"][alive, k] = q[alive]
        rec["dq"][alive, k], rec["tau"][alive, k] = dq[alive], tau[alive]
        if k == n - 1:
            break
        was = alive.copy()
        kernels.advance(kind, robots, plants, q, dq, np.ascontiguousarray(tau), alive, loaded,
                        k, on, *args, status, t_plant, t_end)  # fmt: skip
        n_done[was & ~alive] = k + 1
    wall = (time.perf_counter() - t0) / n_rob
    status[alive] = loop.DONE
    q_end = np.concatenate([q, dq], axis=1)
    ended = t_end
    named = _Named(str(getattr(controller, "name", type(controller).__name__)))
    return [
        _outcome(
            replace(p, controller=named),
            i,
            rec,
            np.zeros((n_rob, n, 2, 3)),
            int(status[i]),
            int(n_done[i]),
            q_end[i],
            float(ended[i]),
            wall,
        )  # fmt: skip
        for i, p in enumerate(cases)
    ]
