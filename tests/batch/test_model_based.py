"""The model-based controllers in the batch engine (PD + gravity and computed torque, on the
paper's model and on the full closed loop's) against the objects of :mod:`controllers` and
the single-case path: the paper model's terms equal PaperModel's to the last bit; the
controllers' torques equal their ``step`` to the bit or to the rounding the text names; the
closed loop equals the single path's (the simplified plant to 1e-12 rad, the full one to
1e-9 rad, the metrics to 1e-9 relative), a model that loses its kinematics stops the run
where the single path does, and every such case says it ran on the batch engine."""

from __future__ import annotations

import math
from dataclasses import replace
from typing import Any

import numpy as np
import pytest
from test_engine import compare, compare_motors, motors, same_metrics, single

import controllers
from delta_pin.batch import lockstep, loop, model_based
from delta_pin.batch import simplified as sp
from delta_pin.batch.control import controller_arrays
from delta_pin.batch.engine import (
    BATCH,
    _Cache,
    _load,
    _prepare,
    _run_chunk,
    run_batch,
    unbatchable,
)
from delta_pin.dynamics import FullModel, PaperModel
from delta_pin.errors import (
    AssemblyError,
    InvalidParameterError,
    SimulationDivergedError,
    SingularityError,
)
from delta_pin.robot.parameters import DeltaParameters
from delta_pin.sim.config import RunConfig

pytest.importorskip("numba")

JITS = pytest.mark.parametrize("jit", [False, True], ids=["python", "numba"])
ROBOTS = [
    DeltaParameters.paper(),
    DeltaParameters.paper().replace(L=0.25, l=0.55, m_p=0.6, m_fa=0.08, g=9.7),
]
#: Computed torque on the full model: the closed form against Pinocchio's recursive
#: Newton-Euler pass, relative to the largest torque (measured 3.8e-15; docs/batch.md).
FULL_TOL = 1e-13
#: Computed torque on the paper's model: numpy's M @ v against the kernel's rounded
#: products summed left to right (measured 3.6e-16 relative; a few ulp of the torque).
PRODUCT_TOL = 4e-15
#: The full plant's metrics, each relative: the single path's tree with its drift
#: correction moves the angles by 4e-11 to 2.8e-10 rad, which a tracking error of a few
#: mrad turns into up to 6e-8 (PD, batched before these, in the same cases: 1.9e-8);
#: and absolute [deg, cm]: computed torque holds the rests to 1e-13 deg, where only the
#: angles' own tolerance (1e-9 rad = 5.7e-8 deg) bounds the difference.
FULL_METRICS, FULL_FLOOR = 1e-6, 1e-7


def kernel(name: str, jit: bool) -> Any:
    if not jit:
        return getattr(model_based, name) if hasattr(model_based, name) else getattr(sp, name)
    from delta_pin.batch import kernels

    return getattr(kernels, {"model_terms": "paper_model_terms",
                             "model_gravity": "paper_model_gravity"}.get(name, name))  # fmt: skip


State = tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]


def states(seed: int, n: int = 150, spread: float = 1.0) -> list[State]:
    """(q, dq, q_d, dq_d, ddq_d): angles over the arms' working range (``spread`` widens
    it past the workspace), velocities to 3 rad/s, errors to 0.05 rad."""
    rng = np.random.default_rng(seed)
    out: list[State] = []
    for _ in range(n):
        q = rng.uniform(0.35 - 0.6 * spread, 0.35 + 0.6 * spread, 3)
        dq = rng.normal(0.0, 1.0, 3)
        out.append((q, dq, q + rng.normal(0.0, 0.05, 3), dq + rng.normal(0.0, 0.5, 3),
                    rng.normal(0.0, 20.0, 3)))  # fmt: skip
    return out


def step_or_none(ctrl: Any, s: State) -> np.ndarray | None:
    """The object's torque and terms (9,), ``None`` where its model refuses the state."""
    try:
        tau = ctrl.step(0.0, *s)
    except (AssemblyError, SingularityError):
        return None
    return np.concatenate([tau, ctrl.terms["feedback"], ctrl.terms["model"]])


def run_kernel(ctrl: Any, s: State, jit: bool) -> tuple[int, np.ndarray]:
    arr = controller_arrays(ctrl)
    q, dq, qd, dqd, ddqd = s
    out, terms = np.full(3, 7.0), np.full((2, 3), 7.0)
    status = kernel("model_torque", jit)(
        ctrl.name == "computed-torque", arr.gains, arr.model, q, dq, qd - q, dqd - dq, ddqd,
        out, terms, np.full((7, 3), 7.0),
    )  # fmt: skip
    return status, np.concatenate([out, terms.ravel()])


@JITS
@pytest.mark.parametrize("robot", [0, 1], ids=["paper", "other"])
def test_the_paper_model_s_terms_are_paper_model_s_to_the_bit(robot: int, jit: bool) -> None:
    params = ROBOTS[robot]
    pa = sp.paper_array(params)
    terms, grav = kernel("model_terms", jit), kernel("model_gravity", jit)
    refused = 0
    for payload in (0.0, 1.3):
        model = PaperModel(params)
        m_t = params.m_t + payload
        for q, dq, *_ in states(robot, 300, spread=5.0):
            st, mm, load = terms(pa, m_t, tuple(q), tuple(dq))
            sg, g = grav(pa, m_t, tuple(q))
            try:
                ref_m = PaperModel(params).mass_matrix(q, payload)
                ref_load = model.inverse_dynamics(q, dq, np.zeros(3), payload)
                ref_g = PaperModel(params).gravity(q, payload)
            except (AssemblyError, SingularityError):
                assert st != sp.OK and sg != sp.OK
                assert all(math.isnan(v) for v in (*mm, *load, *g))
                refused += 1
                continue
            assert st == sg == sp.OK
            assert np.array(mm).tobytes() == ref_m.ravel().tobytes()
            assert np.array(load).tobytes() == ref_load.tobytes()
            assert np.array(g).tobytes() == ref_g.tobytes()
    assert 0 < refused < 600  # both kinds of state were met


def controller(name: str, kind: str, payload: float, robot: int = 0) -> Any:
    params = ROBOTS[robot]
    model = PaperModel(params) if kind == "paper" else FullModel(params=params)
    return controllers.make_controller(name, model, payload=payload)


@JITS
@pytest.mark.parametrize("payload", [0.0, 1.3])
@pytest.mark.parametrize("robot", [0, 1], ids=["paper", "other"])
def test_pd_gravity_on_the_paper_model_is_the_object_to_the_bit(
    robot: int, payload: float, jit: bool
) -> None:
    ctrl = controller("pd-gravity", "paper", payload, robot)
    seen = 0
    for s in states(10 + robot):
        ref = step_or_none(ctrl, s)
        status, got = run_kernel(ctrl, s, jit)
        if ref is None:
            assert status != 0 and (got == 7.0).all()  # nothing written
            continue
        seen += 1
        assert status == 0 and got.tobytes() == ref.tobytes()
    assert seen > 100


@JITS
@pytest.mark.parametrize("payload", [0.0, 1.3])
@pytest.mark.parametrize("robot", [0, 1], ids=["paper", "other"])
def test_computed_torque_on_the_paper_model_is_the_object_to_its_product_s_rounding(
    robot: int, payload: float, jit: bool
) -> None:
    """The model's term M ddq_d + C dq + G to the bit; the feedback is the object's own M
    times Kp e + Kd de, its products rounded and summed left to right (to the bit), which
    numpy's product may not be (its BLAS kernel may fuse them): the torque to a few ulp."""
    ctrl = controller("computed-torque", "paper", payload, robot)
    seen = 0
    for s in states(20 + robot):
        ref = step_or_none(ctrl, s)
        status, got = run_kernel(ctrl, s, jit)
        if ref is None:
            assert status != 0 and (got == 7.0).all()
            continue
        seen += 1
        q, dq, qd, dqd, _ = s
        m = ctrl.model.mass_matrix(q, payload)
        v = ctrl.kp * (qd - q) + ctrl.kd * (dqd - dq)
        plain = np.array([m[i, 0] * v[0] + m[i, 1] * v[1] + m[i, 2] * v[2] for i in range(3)])
        assert status == 0
        assert got[6:].tobytes() == ref[6:].tobytes()  # the model's term
        assert got[3:6].tobytes() == plain.tobytes()
        assert np.abs(got[:6] - ref[:6]).max() <= PRODUCT_TOL * np.abs(ref[:3]).max()
    assert seen > 100


@pytest.mark.parametrize("name", ["pd-gravity", "computed-torque"])
@pytest.mark.parametrize(("robot", "payload"), [(0, 0.0), (0, 0.8), (1, 1.3)])
def test_on_the_full_model_the_torque_is_the_object_s_to_the_closed_form_s_rounding(
    name: str, robot: int, payload: float
) -> None:
    ctrl = controller(name, "full", payload, robot)
    seen = 0
    for s in states(30 + robot, 80):
        ref = step_or_none(ctrl, s)
        status, twin = run_kernel(ctrl, s, False)
        status_c, got = run_kernel(ctrl, s, True)
        assert status == status_c and got.tobytes() == twin.tobytes()  # compiled = twin
        if ref is None or status != 0:  # near the edge the two kinematics' checks differ
            continue
        seen += 1
        assert np.abs(got - ref).max() <= FULL_TOL * np.abs(ref[:3]).max(), s
    assert seen > 40


def test_only_the_package_s_models_are_batched() -> None:
    class Mine(PaperModel):
        pass

    with pytest.raises(InvalidParameterError, match="PaperModel or a FullModel"):
        controller_arrays(controllers.make_controller("computed-torque", Mine()))


CASES = [
    dict(controller="computed-torque"),
    dict(controller="computed-torque", scenario=2, controller_options={"payload": 0.4},
         model_error={"m_p": 0.3, "L": -0.02}),
    dict(controller="pd-gravity", scenario=2, payload_schedule="random", payload_seed=2),
    dict(controller="pd-gravity", controller_model="full", mass_model="lumped",
         controller_options={"payload": 0.5, "kp": 800.0}),
    dict(controller="computed-torque", controller_model="full", scenario=2,
         model_error={"m_fa": 0.2}, torque_limit_Nm=8.0),
]  # fmt: skip


def test_the_simplified_plant_under_them_is_the_single_path_s() -> None:
    """To 1e-12 rad; the paper model's PD + gravity to the bit. At three times the speed the
    last case's torque limit loses the track: both stop at the same instant, same message."""
    configs = [RunConfig(plant="simplified", speed_scale=3.0, **c) for c in CASES]  # type: ignore[arg-type]
    for config, outcome in zip(configs, run_batch(configs), strict=True):
        assert unbatchable(config) is None
        assert outcome.engine == BATCH, config
        ref, err = single(config)
        got = outcome.result
        assert got is not None
        assert (err is None) == (outcome.error is None) == (config.torque_limit_Nm is None)
        if err is not None:
            assert type(err) is type(outcome.error) and str(err) == str(outcome.error)
        assert len(got) == len(ref)
        assert np.abs(got.q_true - ref.q_true).max() < 1e-12, config
        assert np.abs(got.tau - ref.tau).max() < 1e-9, config
        if config.controller == "pd-gravity" and config.controller_model == "paper":
            assert got.q_true.tobytes() == ref.q_true.tobytes()
            assert got.tau.tobytes() == ref.tau.tobytes()
        for key, arr in ref.terms.items():
            assert np.abs(got.terms[key] - arr).max() < 1e-9, (config, key)
        same_metrics(got, ref, 1e-9)


def test_the_full_plant_under_them_is_the_single_path_s() -> None:
    configs = [RunConfig(plant="full", duration_s=0.6, **c) for c in CASES]  # type: ignore[arg-type]
    for config, outcome in zip(configs, run_batch(configs), strict=True):
        assert outcome.engine == BATCH and outcome.error is None, (config, outcome.error)
        ref, err = single(config)
        assert err is None
        compare(config, outcome.result, ref)
        same_metrics(outcome.result, ref, FULL_METRICS, FULL_FLOOR)
        ref, err = single(motors(config))
        assert err is None
        compare_motors(config, outcome.result, ref)


@pytest.mark.slow
@pytest.mark.parametrize("scenario", [1, 2])
def test_over_the_whole_default_cycle_on_both_plants(scenario: int) -> None:
    """Both controllers on both models, 9.8 s: the full plant's angles to 1e-9 rad (measured
    8e-11 to 2.8e-10), the simplified plant's to 1e-12 (measured 0 to 2.2e-16)."""
    configs = [
        RunConfig(plant=p, controller=c, controller_model=m, scenario=scenario)
        for p in ("full", "simplified")
        for c in ("pd-gravity", "computed-torque")
        for m in ("paper", "full")
    ]
    for config, outcome in zip(configs, run_batch(configs), strict=True):
        assert outcome.engine == BATCH and outcome.error is None, (config, outcome.error)
        assert outcome.result is not None
        ref, err = single(config)
        assert err is None
        tol = 1e-9 if config.plant == "full" else 1e-12
        assert np.abs(outcome.result.q_true - ref.q_true).max() < tol, config
        if config.plant == "full":
            compare(config, outcome.result, ref)
            same_metrics(outcome.result, ref, FULL_METRICS, FULL_FLOOR)
            ref, err = single(motors(config))
            assert err is None
            compare_motors(config, outcome.result, ref)
        else:
            same_metrics(outcome.result, ref, 1e-9)


@pytest.mark.parametrize("kind", ["paper", "full"])
def test_a_model_that_loses_its_kinematics_stops_the_run_there(kind: str) -> None:
    """A model whose rods cannot reach (l = 5 cm) refuses the first state: the run stops at
    t = 0 as a divergence, with nothing recorded, as the single path stops when the
    controller's model raises AssemblyError."""
    from delta_pin.batch import closed_form as cf

    config = RunConfig(plant="simplified", controller="computed-torque", controller_model=kind,
                       duration_s=0.2)  # fmt: skip
    cache = _Cache()
    p = _prepare(0, config, None, DeltaParameters.paper(), cache)
    _load(p, cache)
    broken = p.arrays.model.copy()
    broken[sp.LL_AT if kind == "paper" else cf.LL_AT] = 0.05
    p = replace(p, arrays=replace(p.arrays, model=broken))
    (outcome,) = _run_chunk([p])
    assert isinstance(outcome.error, SimulationDivergedError)
    assert outcome.error.time == 0.0 and outcome.error.reason == loop.REASONS[loop.KINEMATICS]
    assert outcome.result is not None and len(outcome.result) == 0


def test_the_compiled_loop_is_its_plain_python_twin(monkeypatch: pytest.MonkeyPatch) -> None:
    """The whole loop with the model-based controllers, numba against CPython running
    lockstep.run_loop as written: the same bits on both plants and both models."""
    from delta_pin.batch import kernels

    configs = [
        RunConfig(plant="full", controller="computed-torque", scenario=2, duration_s=0.04),
        RunConfig(plant="full", controller="pd-gravity", controller_model="full",
                  controller_options={"payload": 0.3}, duration_s=0.04),
        RunConfig(plant="simplified", controller="computed-torque", controller_model="full",
                  model_error={"m_fa": -0.1}, duration_s=0.04),
        RunConfig(plant="simplified", controller="pd-gravity", scenario=2, duration_s=0.04),
    ]  # fmt: skip
    cache = _Cache()
    cases = [_prepare(i, c, None, DeltaParameters.paper(), cache) for i, c in enumerate(configs)]
    for p in cases:
        _load(p, cache)
    for p in cases:
        (compiled,) = _run_chunk([p])
        with monkeypatch.context() as m:
            m.setattr(kernels, "run_loop", lockstep.run_loop)
            (twin,) = _run_chunk([p])
        a, b = compiled.result, twin.result
        assert a is not None and b is not None and len(a) == len(b) == 41
        for name in ("q_true", "dq", "tau", "x"):
            assert getattr(a, name).tobytes() == getattr(b, name).tobytes(), (p.config, name)
        assert all(a.terms[k].tobytes() == v.tobytes() for k, v in b.terms.items())
