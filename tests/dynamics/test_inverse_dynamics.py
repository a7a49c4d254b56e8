"""Closed-loop inverse dynamics (DeltaModel.inverse_dynamics, robot.closed_loop) against
the forward constrained dynamics of FullPlant, the paper's model and static balance."""

from __future__ import annotations

from typing import Any

import numpy as np
import pinocchio as pin
import pytest

from delta_pin import (
    DeltaModel,
    FullPlant,
    InvalidInputError,
    InvalidParameterError,
    PaperModel,
    Payload,
    kinematics,
)
from delta_pin.robot import closed_loop as cl

RNG_SEED = 11


@pytest.fixture(scope="module")
def dm() -> DeltaModel:
    return DeltaModel.load()


def workspace_states(n: int = 12) -> list[tuple[np.ndarray, np.ndarray, np.ndarray]]:
    """``n`` seeded workspace states (q, dq, ddq), the checks' (and scripts/agreements.py's)."""
    rng = np.random.default_rng(RNG_SEED)
    points = kinematics.sample_workspace(n, seed=RNG_SEED)
    return [
        (kinematics.inverse_kinematics(x), rng.uniform(-2, 2, 3), rng.uniform(-20, 20, 3))
        for x in points
    ]


@pytest.fixture(scope="module")
def states() -> list[tuple[np.ndarray, np.ndarray, np.ndarray]]:
    return workspace_states()


def _world_forces(dm: DeltaModel, q: np.ndarray, lam: np.ndarray) -> np.ndarray:
    """Pinocchio's lambda_c (on the rod, rod-tip frame) as the force on the platform, base axes."""
    data = dm.model.createData()
    pin.framesForwardKinematics(dm.model, data, q)
    frames = [dm.model.getFrameId(a) for a, _ in dm.closure_pairs]
    return np.array([-data.oMf[f].rotation @ lam[k] for k, f in enumerate(frames)])


BOX = Payload.box(1.0, (0.06, 0.06, 0.06), (0, 0, -0.035))


def _worst(errors: dict[str, float], key: str, value: Any) -> None:
    errors[key] = max(errors.get(key, 0.0), float(np.abs(value).max()))


def following_errors(dm: DeltaModel, states: Any, payload: Payload | None) -> dict[str, float]:
    """The torques fed to FullPlant's constrained forward dynamics: the largest |ddq error|
    [rad/s^2], |closure force - the plant's own (rotated)| [N], and the closure residuals of
    the velocity and acceleration the inverse dynamics solved for."""
    plant = FullPlant(model=dm)
    plant.set_payload(payload)
    errors: dict[str, float] = {}
    for q, dq, ddq in states:
        res = dm.inverse_dynamics(q, dq, ddq, payload=payload)
        assert res.tau.shape == (3,) and res.closure_forces.shape == (6, 3)
        _worst(errors, "ddq_rad_s2", plant.forward_dynamics(q, dq, res.tau) - ddq)
        forces = _world_forces(dm, res.q, plant.constraint_forces())
        _worst(errors, "closure_forces_N", forces - res.closure_forces)
        dm.check_closed(res.q, 1e-12)
        _worst(errors, "closure_velocity_m_s", dm.closure_jacobian(res.q) @ res.v)
        jac, drift = dm.closure_jacobian(res.q), dm.closure_drift(res.q, res.v)
        _worst(errors, "closure_acceleration_m_s2", jac @ res.a + drift)
    return errors


@pytest.mark.parametrize("payload", [None, BOX])
def test_torques_make_the_full_plant_follow_the_motion(dm, states, payload) -> None:
    """Fed to FullPlant's constrained forward dynamics, the torques give back ddq (1e-9), and the
    plant's own closure forces are ours."""
    errors = following_errors(dm, states, payload)
    assert errors["ddq_rad_s2"] <= 1e-9 and errors["closure_forces_N"] <= 1e-9, errors
    assert errors["closure_velocity_m_s"] < 1e-12 and errors["closure_acceleration_m_s2"] < 1e-10


def lumped_error(states: Any, payload: float = 0.7) -> float:
    """Largest |torque| difference [N m], lumped DeltaModel against PaperModel."""
    lumped, paper = DeltaModel.load(mass_model="lumped"), PaperModel()
    return max(
        float(
            np.abs(
                lumped.inverse_dynamics(q, dq, ddq, payload=payload).tau
                - paper.inverse_dynamics(q, dq, ddq, payload=payload)
            ).max()
        )
        for q, dq, ddq in states
    )


def test_lumped_model_equals_the_papers_inverse_dynamics(states) -> None:
    assert lumped_error(states) <= 1e-6


def _arms(dm: DeltaModel, q: np.ndarray) -> np.ndarray:
    """The ball joints' positions from the platform centre (base axes)."""
    centre = dm.platform_pose(q).translation
    pin.framesForwardKinematics(dm.model, dm.data, q)
    return np.array(
        [dm.data.oMf[dm.model.getFrameId(b)].translation - centre for _, b in dm.closure_pairs]
    )


def rest_errors(dm: DeltaModel, states: Any, mass: float) -> dict[str, float]:
    """Statics with a payload of ``mass`` [kg]: the largest |sum of the six forces - weight|
    [N], |their moment about the platform centre| [N m], and |ddq| [rad/s^2] of the plant
    held by the torques."""
    p = dm.params
    plant = FullPlant(model=dm)
    plant.set_payload(Payload(mass) if mass else None)
    errors: dict[str, float] = {}
    for q, _, _ in states:
        res = dm.statics(q, payload=mass)
        weight = np.array([0.0, 0.0, (p.m_p + mass) * p.g])
        _worst(errors, "force_balance_N", res.closure_forces.sum(axis=0) - weight)
        moment = np.cross(_arms(dm, res.q), res.closure_forces).sum(axis=0)
        _worst(errors, "moment_N_m", moment)
        _worst(errors, "held_ddq_rad_s2", plant.forward_dynamics(q, np.zeros(3), res.tau))
    return errors


@pytest.mark.parametrize("mass", [0.0, 1.0])
def test_at_rest_the_closures_carry_the_platform_and_payload(dm, states, mass) -> None:
    """Statics: the six forces on the platform balance its weight and the payload's (1e-9 N),
    their moments about the platform centre vanish, and the torques hold the robot still."""
    errors = rest_errors(dm, states, mass)
    assert max(errors.values()) <= 1e-9, errors


FORCE, MOMENT = np.array([3.0, -2.0, 5.0]), np.array([0.2, -0.1, 0.3])


def wrench_errors(dm: DeltaModel, states: Any) -> dict[str, float]:
    """A force F and a moment M at the platform centre: the largest |sum of forces - (weight -
    F)| [N], |sum of moments + M| [N m] and |extra torque + J^T F| [N m]."""
    p = dm.params
    errors: dict[str, float] = {}
    for q, _, _ in states:
        res = dm.statics(q, force=np.concatenate([FORCE, MOMENT]))
        weight = np.array([0.0, 0.0, p.m_p * p.g])
        _worst(errors, "force_N", res.closure_forces.sum(axis=0) - (weight - FORCE))
        moment = np.cross(_arms(dm, res.q), res.closure_forces).sum(axis=0)
        _worst(errors, "moment_N_m", moment + MOMENT)
        extra = res.tau - dm.statics(q).tau
        _worst(errors, "torque_N_m", extra + kinematics.jacobian(q).T @ FORCE)
    return errors


def test_an_external_force_on_the_platform(dm, states) -> None:
    """A force F and a moment M at the platform centre: forces sum to weight - F, moments to -M;
    the extra torque is the Jacobian transpose of F (virtual work)."""
    errors = wrench_errors(dm, states)
    assert max(errors.values()) <= 1e-9, errors


def test_generic_forces_are_pinocchios_lambda(dm, states) -> None:
    """constrained_inverse_dynamics inverts pin.constraintDynamics: same torques, same lambda_c."""
    m, d = dm.model, dm.model.createData()
    cms, cds = dm.constraint_models, dm.create_constraint_datas()
    pin.initConstraintDynamics(m, d, cms, cds)
    settings = pin.ProximalSettings(1e-14, 1e-10, 50)
    q, dq, _ = states[0]
    qf = dm.assemble(q)
    v = cl.closed_loop_velocity(m, d, cms, cds, qf, dq, dm.motor_v)
    tau = np.zeros(m.nv)
    tau[dm.motor_v] = [1.0, -2.0, 0.5]
    a = pin.constraintDynamics(m, d, qf, v, tau, cms, cds, settings).copy()
    lam = d.lambda_c.copy()
    res = cl.constrained_inverse_dynamics(m, m.createData(), cms, cds, qf, v, a, dm.motor_v)
    np.testing.assert_allclose(res.tau, tau[dm.motor_v], atol=1e-10)
    np.testing.assert_allclose(res.forces, lam, atol=1e-10)


def test_redundant_closures_get_the_least_norm_forces(dm, states) -> None:
    """Each closure given twice: rank-deficient constraints. The torques do not change and each
    copy carries half the force (the least-norm split)."""
    m = dm.model
    twice = pin.StdVec_RigidConstraintModel()
    for cm in list(dm.constraint_models) * 2:
        twice.append(cm)
    datas = pin.StdVec_RigidConstraintData()
    for cm in twice:
        datas.append(cm.createData())
    q, dq, ddq = states[1]
    ref = dm.inverse_dynamics(q, dq, ddq)
    d = m.createData()
    v = cl.closed_loop_velocity(m, d, twice, datas, ref.q, dq, dm.motor_v)
    a = cl.closed_loop_acceleration(m, d, twice, datas, ref.q, v, ddq, dm.motor_v)
    np.testing.assert_allclose(v, ref.v, atol=1e-12)
    np.testing.assert_allclose(a, ref.a, atol=1e-9)
    res = cl.constrained_inverse_dynamics(m, d, twice, datas, ref.q, v, a, dm.motor_v)
    np.testing.assert_allclose(res.tau, ref.tau, atol=1e-9)
    half = _world_forces(dm, ref.q, res.forces[:18].reshape(6, 3))
    np.testing.assert_allclose(half, 0.5 * ref.closure_forces, atol=1e-9)
    np.testing.assert_allclose(res.forces[:18], res.forces[18:], atol=1e-9)


def test_bad_inputs_raise_typed_errors(dm) -> None:
    with pytest.raises(InvalidParameterError, match="payload"):
        dm.statics(np.zeros(3), payload="heavy")
    with pytest.raises(InvalidParameterError, match="payload"):
        dm.statics(np.zeros(3), payload=-1.0)
    with pytest.raises(InvalidInputError, match="force"):
        dm.statics(np.zeros(3), force=[1.0, 2.0])
    with pytest.raises(InvalidInputError, match="ddq"):
        dm.inverse_dynamics(np.zeros(3), np.zeros(3), [0.0, np.nan, 0.0])
    with pytest.raises(InvalidInputError, match="q_act"):
        dm.statics([2.0, 0.0, 0.0])  # beyond the arms' range
    with pytest.raises(InvalidParameterError, match="actuated"):
        m = dm.model
        cl.closed_loop_velocity(
            m, m.createData(), dm.constraint_models, dm.create_constraint_datas(),
            dm.assemble(np.zeros(3)), np.zeros(3), [0, 0, 1],
        )  # fmt: skip


@pytest.mark.parametrize("actuated", [[1.5, 2.0, 3.0], ["a", "b", "c"], [[0, 1, 2]], [], 7])
def test_actuated_indices_are_integers(dm, actuated) -> None:
    m = dm.model
    with pytest.raises(InvalidParameterError, match="actuated"):
        cl.closed_loop_velocity(
            m, m.createData(), dm.constraint_models, dm.create_constraint_datas(),
            dm.assemble(np.zeros(3)), np.zeros(3), actuated,
        )  # fmt: skip


def test_the_closed_loop_functions_name_what_overflows(dm) -> None:
    m, d = dm.model, dm.model.createData()
    cms, cds = dm.constraint_models, dm.create_constraint_datas()
    q = dm.assemble(np.zeros(3))
    v = dm.assemble_velocity(q, [1e200, 0.0, 0.0])
    with pytest.raises(InvalidInputError) as info:
        cl.constraint_drift(m, d, cms, q, v)
    assert info.value.name == "v"
    with pytest.raises(InvalidInputError) as info:
        cl.closed_loop_acceleration(m, d, cms, cds, q, v, np.zeros(3), dm.motor_v)
    assert info.value.name == "v"
    with pytest.raises(InvalidInputError) as info:
        cl.constrained_inverse_dynamics(m, d, cms, cds, q, v, np.zeros(21), dm.motor_v)
    assert info.value.name == "v"
    for tolerance in (-1.0, 0.0, "x", float("nan")):
        with pytest.raises(InvalidParameterError, match="tolerance"):
            cl.constrained_inverse_dynamics(
                m, d, cms, cds, q, np.zeros(21), np.zeros(21), dm.motor_v, None, tolerance
            )
