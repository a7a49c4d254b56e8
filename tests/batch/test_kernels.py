"""The batch engine's closed-form kernels (delta_pin.batch): the compiled kernels equal their
plain-Python twins bit for bit, and both equal Pinocchio's reduced dynamics of the full plant
(FullModel: M, C dq, G; FullPlant: forward dynamics) at random states, with and without
payloads, for both mass models, on the paper's robot and another one. The robot array is read
from the Pinocchio model (one truth)."""

from __future__ import annotations

import os
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from delta_pin import DeltaParameters, FullPlant, Payload
from delta_pin.batch import (
    NO_ASSEMBLY,
    OK,
    ROBOT_SIZE,
    SHAPE,
    batch_dynamics,
    batch_forward_dynamics,
    bodies,
    passive,
    robot_array,
    robot_array_of,
)
from delta_pin.batch import closed_form as cf
from delta_pin.batch import kernels as kn
from delta_pin.dynamics import FullModel
from delta_pin.errors import (
    AssemblyError,
    InvalidInputError,
    InvalidParameterError,
    ModelFileError,
)
from delta_pin.robot import DeltaModel
from delta_pin.robot.kinematics_one import SINGULAR_TOL, forward_kinematics_one
from delta_pin.robot.wrench import payload_inertia

ROOT = Path(__file__).resolve().parents[2]

#: Relative agreement with Pinocchio (max |difference| / max |Pinocchio's value|, per state).
TOL_PINOCCHIO = 1e-12
#: Forward dynamics against the full plant's constrained solver (proximal, mu = 1e-10).
TOL_PLANT = 1e-10
N_STATES = 1000

OTHER = DeltaParameters(
    L=0.25,
    l=0.55,
    Rb=0.15,
    Rp=0.04,
    rod_spacing=0.06,
    m_p=0.3,
    m_a=0.35,
    m_fa=0.2,
    I_arm=0.02,
    L_c=0.1,
    rod_radius=0.004,
    g=9.80665,
)
ROBOTS = {"paper": DeltaParameters.paper(), "other": OTHER}
CONFIGS = [(r, mm) for r in ROBOTS for mm in ("distributed", "lumped")]


def _payloads(seed: int) -> list[Any]:
    """No payload, a point mass, and two rigid loads with their centre of mass off the
    platform centre and a rotational inertia (masses 0 to 2 kg)."""
    rng = np.random.default_rng(seed)
    a = rng.normal(size=(3, 3))
    inertia = 1e-3 * (a @ a.T)
    rows = tuple(tuple(float(x) for x in r) for r in inertia)
    com = tuple(float(x) for x in rng.uniform(-0.05, 0.05, 3))
    box_com = tuple(float(x) for x in rng.uniform(-0.03, 0.03, 2)) + (-0.04,)
    return [
        None,
        float(rng.uniform(0.0, 2.0)),
        Payload(float(rng.uniform(0.0, 2.0)), com, rows),
        Payload.box(2.0, (0.08, 0.05, 0.06), box_com),
    ]


def _loaded(params: DeltaParameters, mass_model: str, payload: Any) -> FullModel:
    """FullModel on the model with ``payload`` fixed to the platform (pin.Inertia)."""
    delta = DeltaModel.load(params, mass_model)  # type: ignore[arg-type]
    if payload is not None:
        j = delta.platform_joint
        delta.model.inertias[j] = delta.model.inertias[j] + payload_inertia(payload)
    return FullModel(delta)


def _rel(got: np.ndarray, ref: np.ndarray) -> float:
    return float(np.abs(got - ref).max() / np.abs(ref).max())


@dataclass
class Case:
    name: str
    params: DeltaParameters
    mass_model: str
    robots: np.ndarray  # (N, ROBOT_SIZE): each state's robot (its payload)
    q: np.ndarray
    dq: np.ndarray
    tau: np.ndarray
    ref_m: np.ndarray
    ref_b: np.ndarray
    ref_g: np.ndarray
    ref_ddq: np.ndarray


def _case(name: str, mass_model: str) -> Case:
    params = ROBOTS[name]
    seed = 100 * list(ROBOTS).index(name) + (mass_model == "lumped")
    rng = np.random.default_rng(seed)
    payloads = _payloads(seed)
    base = DeltaModel.load(params, mass_model)  # type: ignore[arg-type]
    arrays = [robot_array_of(base, p) for p in payloads]
    models = [_loaded(params, mass_model, p) for p in payloads]
    rows: dict[str, list[np.ndarray]] = {k: [] for k in "r q dq tau m b g ddq".split()}
    x = np.empty(3)
    while len(rows["q"]) < N_STATES:
        k = len(rows["q"]) % len(payloads)
        q = rng.uniform(params.q_min, params.q_max, 3)
        dq = rng.uniform(-4.0, 4.0, 3)
        tau = rng.uniform(-5.0, 5.0, 3)
        if cf.platform_position(arrays[k], q, x) != OK:
            continue
        fm = models[k]
        try:
            m = fm.mass_matrix(q)
        except AssemblyError:  # outside the arms' range or a singular passive Jacobian
            continue
        b = fm.coriolis_matrix(q, dq) @ dq
        g = fm.gravity(q)
        for key, val in zip(
            "r q dq tau m b g ddq".split(),
            (arrays[k], q, dq, tau, m, b, g, np.linalg.solve(m, tau - b - g)),
            strict=True,
        ):
            rows[key].append(val)
    s = {k: np.array(v) for k, v in rows.items()}
    return Case(
        name, params, mass_model, s["r"], s["q"], s["dq"], s["tau"], s["m"], s["b"], s["g"],
        s["ddq"],
    )  # fmt: skip


@pytest.fixture(scope="module", params=CONFIGS, ids=[f"{r}-{m}" for r, m in CONFIGS])
def case(request: pytest.FixtureRequest) -> Case:
    return _case(*request.param)


def _twin(case: Case) -> dict[str, np.ndarray]:
    """The plain-Python twins at every state of ``case``."""
    n = len(case.q)
    out = {
        "m": np.empty((n, 3, 3)),
        "b": np.empty((n, 3)),
        "g": np.empty((n, 3)),
        "x": np.empty((n, 3)),
        "ddq": np.empty((n, 3)),
        "xf": np.empty((n, 3)),
    }
    for i in range(n):
        r, q, dq = case.robots[i], case.q[i], case.dq[i]
        st = cf.dynamics(r, q, dq, out["m"][i], out["b"][i], out["g"][i], out["x"][i])
        assert st == OK
        assert cf.forward_dynamics(r, q, dq, case.tau[i], out["ddq"][i], out["xf"][i]) == OK
    return out


@pytest.fixture(scope="module")
def twin(case: Case) -> dict[str, np.ndarray]:
    return _twin(case)


# ------------------------------------------------------------------ against Pinocchio
def worst_against_pinocchio(case: Case, twin: dict[str, np.ndarray]) -> dict[str, dict[str, float]]:
    """{"none" | "payload": {"M" | "bias" | "G" | "ddq": max relative difference}} of the
    closed form against FullModel over ``case``'s states (every fourth state without payload,
    the others with one of three); scripts/agreements.py writes these to
    docs/results/agreements.json, which docs/batch.md's table is written from."""
    worst = {kind: {"M": 0.0, "bias": 0.0, "G": 0.0, "ddq": 0.0} for kind in ("none", "payload")}
    for i in range(len(case.q)):
        w = worst["none" if i % 4 == 0 else "payload"]
        w["M"] = max(w["M"], _rel(twin["m"][i], case.ref_m[i]))
        w["bias"] = max(w["bias"], _rel(twin["b"][i], case.ref_b[i]))
        w["G"] = max(w["G"], _rel(twin["g"][i], case.ref_g[i]))
        w["ddq"] = max(w["ddq"], _rel(twin["ddq"][i], case.ref_ddq[i]))
    return worst


def test_the_closed_form_equals_pinocchio(case: Case, twin: dict[str, np.ndarray]) -> None:
    """M, C dq, G and M^-1 (tau - C dq - G) against FullModel, state by state (every fourth
    state without payload, the others with one of three)."""
    worst = worst_against_pinocchio(case, twin)
    for kind, w in worst.items():
        text = ", ".join(f"{k} {v:.2g}" for k, v in w.items())
        print(f"\n{case.name}-{case.mass_model}, {kind}: max relative error vs Pinocchio {text}")
    assert max(max(w.values()) for w in worst.values()) <= TOL_PINOCCHIO, worst


def test_compiled_kernels_equal_their_twins_bit_for_bit(
    case: Case, twin: dict[str, np.ndarray]
) -> None:
    m, b, g, x, ddq = np.empty((3, 3)), np.empty(3), np.empty(3), np.empty(3), np.empty(3)
    for i in range(len(case.q)):
        r, q, dq = case.robots[i], case.q[i], case.dq[i]
        assert kn.dynamics(r, q, dq, m, b, g, x) == OK
        assert np.array_equal(m, twin["m"][i])
        assert np.array_equal(b, twin["b"][i])
        assert np.array_equal(g, twin["g"][i])
        assert np.array_equal(x, twin["x"][i])
        assert kn.forward_dynamics(r, q, dq, case.tau[i], ddq, x) == OK
        assert np.array_equal(ddq, twin["ddq"][i])
        assert kn.mass_matrix(r, q, m) == OK and np.array_equal(m, _twin_m(r, q))
        assert kn.gravity(r, q, g) == OK and np.array_equal(g, twin["g"][i])
        assert kn.bias(r, q, dq, b) == OK and np.array_equal(b, twin["b"][i])
        assert kn.platform_position(r, q, x) == OK and np.array_equal(x, twin["x"][i])


def _twin_m(r: np.ndarray, q: np.ndarray) -> np.ndarray:
    m = np.empty((3, 3))
    assert cf.mass_matrix(r, q, m) == OK
    return m


def test_the_mass_matrix_and_gravity_do_not_depend_on_dq(
    case: Case, twin: dict[str, np.ndarray]
) -> None:
    m, g = np.empty((3, 3)), np.empty(3)
    for i in range(0, len(case.q), 50):
        assert kn.mass_matrix(case.robots[i], case.q[i], m) == OK
        assert np.array_equal(m, twin["m"][i])  # dynamics at dq: the same M to the bit
        assert kn.gravity(case.robots[i], case.q[i], g) == OK
        assert np.array_equal(g, twin["g"][i])


def test_the_batch_loops_equal_the_single_kernels(case: Case, twin: dict[str, np.ndarray]) -> None:
    n = len(case.q)
    m, b, g, x = np.empty((n, 3, 3)), np.empty((n, 3)), np.empty((n, 3)), np.empty((n, 3))
    status = np.full(n, -1, dtype=np.int64)
    kn.dynamics_batch(case.robots, case.q, case.dq, m, b, g, x, status)
    assert (status == OK).all()
    for got, key in ((m, "m"), (b, "b"), (g, "g"), (x, "x")):
        assert np.array_equal(got, twin[key])
    ddq = np.empty((n, 3))
    kn.forward_dynamics_batch(case.robots, case.q, case.dq, case.tau, ddq, x, status)
    assert (status == OK).all() and np.array_equal(ddq, twin["ddq"])
    # one robot shared by every state: the first state's robot
    same = case.robots[:1]
    mask = (case.robots == same).all(axis=1)
    kn.forward_dynamics_batch(same, case.q, case.dq, case.tau, ddq, x, status)
    assert np.array_equal(ddq[mask], twin["ddq"][mask])
    cf.forward_dynamics_batch(same, case.q[:5], case.dq[:5], case.tau[:5], ddq[:5], x[:5], status)
    assert np.array_equal(ddq[:5][mask[:5]], twin["ddq"][:5][mask[:5]])


def worst_against_the_full_plant(name: str, mass_model: str) -> tuple[float, int]:
    """The largest relative difference of the kernel's ddq to FullPlant.forward_dynamics
    (pin.constraintDynamics on the cut tree) over 50 random states for each of four payloads,
    and the number of states."""
    params = ROBOTS[name]
    rng = np.random.default_rng(7 + len(name) + (mass_model == "lumped"))
    plant = FullPlant(params=params, mass_model=mass_model)  # type: ignore[arg-type]
    base = DeltaModel.load(params, mass_model)  # type: ignore[arg-type]
    worst, done, ddq, x = 0.0, 0, np.empty(3), np.empty(3)
    for payload in _payloads(11):
        robot = robot_array_of(base, payload)
        plant.set_payload(Payload(payload) if isinstance(payload, float) else payload)
        count = 0
        while count < 50:
            q, dq, tau = rng.uniform(params.q_min, params.q_max, 3), rng.uniform(-4, 4, 3), (
                rng.uniform(-5.0, 5.0, 3)
            )  # fmt: skip
            if kn.forward_dynamics(robot, q, dq, tau, ddq, x) != OK:
                continue
            try:
                ref = plant.forward_dynamics(q, dq, tau)
            except Exception:  # noqa: BLE001 - the inward elbow branch: the plant refuses it
                continue
            worst = max(worst, _rel(ddq, ref))
            count += 1
        done += count
    return worst, done


@pytest.mark.parametrize("name", list(ROBOTS))
@pytest.mark.parametrize("mass_model", ["distributed", "lumped"])
def test_forward_dynamics_equals_the_full_plant(name: str, mass_model: str) -> None:
    """ddq against FullPlant.forward_dynamics (pin.constraintDynamics on the cut tree)."""
    worst, done = worst_against_the_full_plant(name, mass_model)
    print(f"\n{name}-{mass_model}: ddq vs FullPlant, {done} states, max relative {worst:.3g}")
    assert worst <= TOL_PLANT


def test_the_tolerance_sees_the_rods_spin_and_transverse_inertia() -> None:
    """Without the rods' spin about their axis (their axial inertia) or their radius in the
    transverse inertia (slender rods), the mass matrix is off far beyond 1e-12."""
    robot = robot_array()
    fm = FullModel()
    spinless, slender = np.array(robot), np.array(robot)
    for k in range(3):
        at = cf.CHAINS_AT + k * cf.CHAIN_SIZE + cf.ROD_AT
        spinless[at + 4 + 8] = 0.0  # I_zz of the rod pair, about its axis
        p = DeltaParameters.paper()
        slender[at + 4] = slender[at + 8] = p.m_fa * p.l**2 / 12.0
    rng = np.random.default_rng(2)
    m, worst = np.empty((3, 3)), {"spin": 0.0, "slender": 0.0, "full": 0.0}
    for _ in range(20):
        q = rng.uniform(0.0, 0.8, 3)
        ref = fm.mass_matrix(q)
        for key, r in (("spin", spinless), ("slender", slender), ("full", robot)):
            assert kn.mass_matrix(r, q, m) == OK
            worst[key] = max(worst[key], _rel(m, ref))
    print(f"\nmass matrix vs Pinocchio: {worst}")
    assert worst["full"] <= TOL_PINOCCHIO
    assert worst["spin"] > 1e3 * TOL_PINOCCHIO and worst["slender"] > 1e3 * TOL_PINOCCHIO, worst


def _random_inertia(rng: np.random.Generator, scale: float) -> Any:
    import pinocchio as pin

    a = rng.normal(size=(3, 3))
    rot = scale * (a @ a.T + 0.1 * np.eye(3))
    return pin.Inertia(float(rng.uniform(0.05, 0.5)), rng.uniform(-0.05, 0.05, 3), rot)


def worst_with_random_inertias(seed: int) -> dict[str, float]:
    """Random inertias (mass, centre of mass off every axis, full rotational inertia) on every
    body the closed form reads (arms, cross links, rods, the platform's slides and hinges):
    the largest relative difference of the kernel, fed by the edited model, to Pinocchio on
    that model, at 60 states (seed 2: the other robot)."""
    rng = np.random.default_rng(seed)
    delta = DeltaModel.load(OTHER if seed == 2 else None)
    m = delta.model
    names = [f"motor_{i}" for i in (1, 2, 3)] + [
        f"elbow_{i}{s}_{k}" for i in (1, 2, 3) for s in "ab" for k in (1, 2)
    ]
    for name in names + ["platform_x", "platform_y", "platform_z", "platform_rx", "platform_rz"]:
        m.inertias[m.getJointId(name)] = _random_inertia(rng, 1e-3)
    fm = FullModel(delta)
    robot = robot_array_of(delta)
    mm, b, g, x = np.empty((3, 3)), np.empty(3), np.empty(3), np.empty(3)
    worst, done = {"M": 0.0, "bias": 0.0, "G": 0.0}, 0
    while done < 60:
        q, dq = rng.uniform(-0.5, 1.2, 3), rng.uniform(-4.0, 4.0, 3)
        if kn.dynamics(robot, q, dq, mm, b, g, x) != OK:
            continue
        try:
            ref_m = fm.mass_matrix(q)
        except AssemblyError:
            continue
        worst["M"] = max(worst["M"], _rel(mm, ref_m))
        worst["bias"] = max(worst["bias"], _rel(b, fm.coriolis_matrix(q, dq) @ dq))
        worst["G"] = max(worst["G"], _rel(g, fm.gravity(q)))
        done += 1
    return worst


@pytest.mark.parametrize("seed", [1, 2])
def test_any_inertia_on_any_body_is_read_and_matches_pinocchio(seed: int) -> None:
    """Random inertias on every body the closed form reads: the kernel, fed by the edited
    model, still equals Pinocchio on that model."""
    worst = worst_with_random_inertias(seed)
    print(f"\nrandom inertias (seed {seed}): max relative error vs Pinocchio {worst}")
    assert max(worst.values()) <= TOL_PINOCCHIO, worst


# ------------------------------------------------------------------ the robot array
def test_the_robot_array_is_read_from_the_pinocchio_model() -> None:
    delta = DeltaModel.load()
    ref = robot_array_of(delta)
    assert ref.shape == (ROBOT_SIZE,) and ref.dtype == np.float64 and not ref.flags.writeable
    assert np.array_equal(robot_array(), ref)
    # another rod inertia in the model: another array, the rods' block only
    rod = delta.model.getJointId("elbow_2a_2")
    ine = delta.model.inertias[rod]
    delta.model.inertias[rod] = type(ine)(ine.mass, ine.lever, 2.0 * ine.inertia)
    changed = robot_array_of(delta)
    at = cf.CHAINS_AT + cf.CHAIN_SIZE + cf.ROD_AT
    diff = np.flatnonzero(changed != ref)
    assert diff.size and (diff >= at + 4).all() and (diff < at + cf.BODY_SIZE).all()
    assert ref[cf.ARMATURE_AT : cf.ARMATURE_AT + 3].tolist() == [3.8e-6] * 3
    assert np.array_equal(ref[cf.GRAVITY_AT : cf.GRAVITY_AT + 3], [0.0, 0.0, -9.81])
    p = DeltaParameters.paper()
    assert np.allclose(ref[cf.PLATFORM_AT : cf.PLATFORM_AT + 3], p.m_p, rtol=0, atol=1e-15)


def test_a_payload_enters_by_its_mass_only() -> None:
    ref = robot_array()
    point = robot_array(payload=1.25)
    rigid = robot_array(
        payload=Payload(1.25, (0.03, -0.02, -0.05), ((0.01, 0, 0), (0, 0.02, 0), (0, 0, 0.03)))
    )
    box = robot_array(payload=Payload.box(1.25, (0.1, 0.1, 0.1), (0.0, 0.04, 0.0)))
    assert np.array_equal(point, rigid) and np.array_equal(point, box)
    diff = np.flatnonzero(point != ref)
    assert diff.tolist() == [cf.PLATFORM_AT, cf.PLATFORM_AT + 1, cf.PLATFORM_AT + 2]
    with pytest.raises(InvalidParameterError):
        robot_array(payload=-1.0)


def test_the_lumped_model_puts_the_forearm_mass_at_the_elbow_and_on_the_platform() -> None:
    p = DeltaParameters.paper()
    r = robot_array(mass_model="lumped")
    assert np.isclose(r[cf.PLATFORM_AT + 2], p.m_t, rtol=1e-14)
    arm = cf.CHAINS_AT + cf.ARM_AT
    assert np.isclose(r[arm], p.m_a + 0.5 * p.m_fa, rtol=1e-14)
    assert np.isclose(r[cf.CHAINS_AT + cf.ROD_AT], 1e-9 * p.m_fa, rtol=1e-12)  # not zero


def test_models_outside_the_closed_form_are_refused() -> None:
    delta = DeltaModel.load()
    delta.model.armature[delta.model.joints[delta.model.getJointId("elbow_1a_1")].idx_v] = 1e-4
    with pytest.raises(ModelFileError, match="passive"):
        robot_array_of(delta)
    other = DeltaModel.load()
    other.params = OTHER  # the parameters are not those of the files
    with pytest.raises(ModelFileError):
        robot_array_of(other)
    with pytest.raises(InvalidParameterError):
        robot_array_of("delta")  # type: ignore[arg-type]


def test_the_kinematics_are_the_packages() -> None:
    assert cf.SINGULAR_TOL == SINGULAR_TOL
    rng = np.random.default_rng(5)
    for params in ROBOTS.values():
        r = robot_array(params)
        x = np.empty(3)
        for _ in range(50):
            q = rng.uniform(params.q_min, params.q_max, 3)
            if kn.platform_position(r, q, x) != OK:
                continue
            ref = forward_kinematics_one(q, params)  # x ** 2 there, x * x here: last bits
            assert np.abs(x - ref).max() <= 1e-15 * np.abs(ref).max()


def test_a_state_that_does_not_assemble_gives_its_status_and_nan() -> None:
    r = robot_array()
    q = np.array([3.0, 0.0, 0.0])  # arm 1 folded back over the base: the rods cannot meet
    m, b, g, x, ddq = np.empty((3, 3)), np.empty(3), np.empty(3), np.empty(3), np.empty(3)
    for f in (kn, cf):
        assert f.dynamics(r, q, np.ones(3), m, b, g, x) == NO_ASSEMBLY
        assert np.isnan(m).all() and np.isnan(b).all() and np.isnan(g).all()
        assert np.isnan(x).all()
        assert f.forward_dynamics(r, q, np.ones(3), np.ones(3), ddq, x) == NO_ASSEMBLY
        assert np.isnan(ddq).all()
        assert f.platform_position(r, q, x) == NO_ASSEMBLY and np.isnan(x).all()


def test_the_checked_entries_equal_the_kernels(case: Case, twin: dict[str, np.ndarray]) -> None:
    n = 40
    got = batch_dynamics(case.robots[:n], case.q[:n], case.dq[:n].tolist())
    assert (got.status == OK).all()
    assert np.array_equal(got.M, twin["m"][:n]) and np.array_equal(got.bias, twin["b"][:n])
    assert np.array_equal(got.G, twin["g"][:n]) and np.array_equal(got.X, twin["x"][:n])
    fwd = batch_forward_dynamics(case.robots[:n], case.q[:n], case.dq[:n], case.tau[:n])
    assert (fwd.status == OK).all() and np.array_equal(fwd.ddq, twin["ddq"][:n])
    one = batch_forward_dynamics(case.robots[0], case.q[:1], case.dq[:1], case.tau[:1])
    assert np.array_equal(one.ddq[0], twin["ddq"][0])


def test_wrong_shapes_are_typed_errors_or_the_shape_status() -> None:
    r = robot_array()
    q = np.zeros((4, 3))
    with pytest.raises(InvalidInputError, match="q"):
        batch_dynamics(r, np.zeros((4, 2)), q)
    with pytest.raises(InvalidInputError, match="dq"):
        batch_dynamics(r, q, np.zeros((3, 3)))
    with pytest.raises(InvalidInputError, match="tau"):
        batch_forward_dynamics(r, q, q, np.full((4, 3), np.nan))
    with pytest.raises(InvalidInputError, match="robots"):
        batch_dynamics(np.stack([r, r]), q, q)
    with pytest.raises(InvalidInputError, match="robots"):
        batch_dynamics(r[:-1], q, q)
    # the kernels themselves: SHAPE and nothing written (numba checks no bounds)
    m, b, g, x = np.zeros((3, 3)), np.zeros(3), np.zeros(3), np.zeros(3)
    for f in (kn, cf):
        assert f.dynamics(r[:-1], np.zeros(3), np.zeros(3), m, b, g, x) == SHAPE
        assert f.dynamics(r, np.zeros(2), np.zeros(3), m, b, g, x) == SHAPE
        assert f.forward_dynamics(r, np.zeros(3), np.zeros(3), np.zeros(2), b, x) == SHAPE
        assert f.platform_position(r, np.zeros(3), np.zeros(2)) == SHAPE
        status = np.full(4, -1, dtype=np.int64)
        out = np.zeros((4, 3))
        assert f.forward_dynamics_batch(r[None], q, q, q[:3], out, out, status) == SHAPE
        assert f.dynamics_batch(np.stack([r, r]), q, q, np.zeros((4, 3, 3)), out, out, out,
                                status) == SHAPE  # fmt: skip
        assert (status == -1).all() and not out.any()
    assert not (m.any() or b.any() or g.any() or x.any())


# ------------------------------------------------------------------ the compile message
@pytest.mark.slow
def test_the_first_compile_is_announced_once_and_a_cached_run_is_silent(tmp_path: Path) -> None:
    code = (
        "import numpy as np\n"
        "from delta_pin.batch import kernels as kn, robot_array\n"
        "r = robot_array(); x = np.empty(3); dd = np.empty(3)\n"
        "kn.platform_position(r, np.zeros(3), x)\n"
        "kn.forward_dynamics(r, np.zeros(3), np.ones(3), np.ones(3), dd, x)\n"
        "print(dd.tolist())\n"
    )
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path), "PYTHONPATH": str(ROOT)}

    def run() -> subprocess.CompletedProcess[str]:
        return subprocess.run(
            [sys.executable, "-c", code], capture_output=True, text=True, env=env, cwd=ROOT,
            check=True,
        )  # fmt: skip

    first, second = run(), run()
    assert first.stderr.count(kn.COMPILE_MESSAGE) == 1, first.stderr
    assert kn.COMPILE_MESSAGE not in second.stderr, second.stderr
    assert first.stdout == second.stdout


_COMPILES = """
import collections, json
import numpy as np
from numba.core import event, types
seen = collections.Counter()
strings = set()

class Count(event.Listener):
    def on_start(self, ev):
        f = ev.data["dispatcher"].py_func
        module = f.__module__ or ""
        args = [str(a) for a in ev.data["args"]]
        if any("unicode_type" in a or "Literal[str]" in a for a in args):
            strings.add(f"{module}.{f.__name__}{tuple(args)}")
        if module.startswith("delta_pin"):
            sig = tuple(str(types.unliteral(a)).replace("uint64", "int64")
                        for a in ev.data["args"])
            seen[module, f.__name__, sig] += 1

    def on_end(self, ev):
        pass

class NumpyPD:
    name = "numpy-pd"

    def reset(self, n):
        pass

    def step(self, t, q, dq, q_d, dq_d, ddq_d):
        return 1045.0 * (q_d - q) + 63.0 * (dq_d - dq)

event.register("numba:compile", Count())
from delta_pin.batch.engine import run_batch, run_with
from delta_pin.sim.config import RunConfig
cases = [RunConfig(plant="full", controller="pd-bsnn", duration_s=0.01),
         RunConfig(plant="simplified", controller="computed-torque", duration_s=0.01)]
run_batch(cases)
run_batch(cases, record=False)
run_with(NumpyPD(), [RunConfig(plant="full", controller="pd", duration_s=0.01)])
print(json.dumps({"twice": sorted({f"{m}.{n}" for (m, n, _), c in seen.items() if c > 1}),
                  "compiled": sorted({n for (_, n, _) in seen}), "strings": sorted(strings)}))
"""


@pytest.mark.slow
def test_a_first_use_compiles_each_kernel_once_per_signature(tmp_path: Path) -> None:
    """In a process with an empty cache (run_batch recorded and not, run_with), no kernel
    of ours is compiled twice for what is one signature once its literals are widened. A
    local first bound to a literal (``frictional = False``, ``k = 0``) had each callee it
    reaches compiled for the literal too, and the parallel loop's index, ``int64`` when
    numba types the loop and ``uint64`` in the body it outlines, had ``_run_one`` compiled
    twice. ``bodies._column`` is specialised on its literal column index on purpose. No
    function typed on strings is compiled (an array assignment's broadcast check and
    ``np.searchsorted``'s ``side`` had numba compile its own code on strings, much of the 56
    functions of numba's that a first use compiled). The compile message is written once."""
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path), "PYTHONPATH": str(ROOT)}
    out = subprocess.run([sys.executable, "-c", _COMPILES], capture_output=True, text=True,
                         env=env, cwd=ROOT, check=True, timeout=900)  # fmt: skip
    import json

    report = json.loads(out.stdout.strip().splitlines()[-1])
    # the listener saw the compiles (it would pass on nothing if its filter stopped matching)
    assert {"run_loop", "_run_one", "plant_period", "advance", "dynamics"} <= set(
        report["compiled"]
    ), report["compiled"]
    twice = set(report["twice"]) - {"delta_pin.batch.bodies._column"}
    assert not twice, twice
    assert not report["strings"], report["strings"]
    assert out.stderr.count(kn.COMPILE_MESSAGE) == 1, out.stderr


@pytest.mark.parametrize("name", list(ROBOTS))
def test_the_passive_joints_damping_is_pinocchio_s_passive_velocity_map(name: str) -> None:
    """D(q) = G_p^T G_p of the passive joints (elbows and platform slides) against
    DeltaModel.passive_velocity_map's rows at random states, and the compiled kernel equal
    to its twin to the bit: the motors' torques of the passive joints' viscous friction."""
    params = ROBOTS[name]
    dm = DeltaModel.load(params)
    r = robot_array_of(dm)
    compiled = kn._namespace["passive_damping"]
    rng = np.random.default_rng(17)
    zero, x, d, dc = np.zeros(3), np.empty(3), np.empty((3, 3)), np.empty((3, 3))
    worst, n = 0.0, 0
    while n < 100:
        q = rng.uniform(params.q_min, params.q_max, 3)
        if cf.platform_position(r, q, x) != OK:
            continue
        try:
            g = dm.passive_velocity_map(dm.assemble(q))[dm.passive_v]
        except AssemblyError:
            continue
        assert passive.passive_damping(r, q, zero, d) == OK
        assert compiled(r, q, zero, dc) == OK and np.array_equal(d, dc)
        worst = max(worst, _rel(d, g.T @ g))
        n += 1
    assert worst < 1e-12, worst
    folded = np.array([3.0, 0.0, 0.0])  # arm 1 folded back over the base: no assembly
    for f in (passive.passive_damping, compiled):
        assert f(r, folded, zero, d) == NO_ASSEMBLY and np.isnan(d).all()


@pytest.mark.parametrize("mass_model", ["distributed", "lumped"])
def test_the_axial_rods_shortcut_equals_the_general_body(mass_model: str) -> None:
    """The URDF's rod pairs (centre of mass on their axis, inertia diag(I_t, I_t, I_a)) take
    the frame-free sum of _axial_body; an off-diagonal entry of the smallest subnormal sends
    the same rods through the general _body with their frame: the same dynamics to 1e-14."""
    robot = robot_array(mass_model=mass_model, payload=0.7)
    rods = [cf.CHAINS_AT + k * cf.CHAIN_SIZE + cf.ROD_AT for k in range(3)]
    general = robot.copy()
    for o in rods:
        general[o + 5] = general[o + 7] = 5e-324  # I_xy, I_yx: exact symmetry broken
    axial = [bodies._axial(robot, o) for o in rods]
    assert axial == [robot[rods[0]] != 0.0] * 3  # lumped: massless rods, neither path
    assert not any(bodies._axial(general, o) for o in rods)
    rng = np.random.default_rng(5)
    worst = 0.0
    for _ in range(200):
        q = rng.uniform(-0.3, 1.0, 3)
        dq = rng.uniform(-4.0, 4.0, 3)
        outs = []
        for r in (robot, general):
            m, b, g, x = np.empty((3, 3)), np.empty(3), np.empty(3), np.empty(3)
            if kn.dynamics(r, q, dq, m, b, g, x) != OK:
                break
            outs.append(np.concatenate([m.ravel(), b, g]))
        if len(outs) == 2:
            worst = max(worst, float(np.max(np.abs(outs[0] - outs[1])) / np.max(np.abs(outs[1]))))
    assert worst <= 1e-14, worst


def test_a_mass_matrix_that_is_not_positive_definite_gives_nan() -> None:
    """Two motors' armature made negative: M has two negative eigenvalues and a positive
    determinant; the forward dynamics return NaN (Sylvester's leading minors), not a finite
    acceleration."""
    robot = robot_array().copy()
    robot[cf.ARMATURE_AT] = robot[cf.ARMATURE_AT + 1] = -10.0
    q, dq, tau = np.array([0.3, 0.4, 0.5]), np.zeros(3), np.zeros(3)
    m, b, g, x = np.empty((3, 3)), np.empty(3), np.empty(3), np.empty(3)
    assert kn.dynamics(robot, q, dq, m, b, g, x) == OK
    assert np.linalg.det(m) > 0.0 and (np.linalg.eigvalsh(m) < 0.0).sum() == 2
    ddq = np.empty(3)
    for fd in (kn.forward_dynamics, cf.forward_dynamics):
        assert fd(robot, q, dq, tau, ddq, x) == OK
        assert np.isnan(ddq).all()
