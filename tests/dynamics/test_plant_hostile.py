"""Hostile finite inputs to the plants and the paper model: finite out, or a typed error;
the arms' range; the one-state path of the paper model equal to its batch path."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from controllers import ComputedTorque, PDGravity
from delta_pin.dynamics import FullPlant, Payload, SimplifiedPlant
from delta_pin.dynamics.paper_model import PaperModel
from delta_pin.errors import (
    DeltaError,
    InvalidInputError,
    InvalidParameterError,
    JointLimitError,
    SimulationDivergedError,
)

FINITE = st.floats(allow_nan=False, allow_infinity=False)
TRIPLE = st.lists(FINITE, min_size=3, max_size=3)
ANGLES = st.lists(st.floats(-0.7, 1.5), min_size=3, max_size=3)
SETTINGS = settings(max_examples=60, deadline=None, suppress_health_check=list(HealthCheck))


def _accessors(plant: FullPlant | SimplifiedPlant) -> list[np.ndarray]:
    out = [plant.actuated_position(), plant.actuated_velocity(), *plant.measure()]
    out.append(plant.platform_position())
    if isinstance(plant, FullPlant):
        out.append(np.array([plant.closure_residual()]))
    return out


def _assert_diverged_everywhere(plant: FullPlant | SimplifiedPlant) -> None:
    """After a divergence every accessor raises it again, never hands out the state."""
    for get in (plant.actuated_position, plant.actuated_velocity, plant.measure):
        with pytest.raises(SimulationDivergedError):
            get()
    if isinstance(plant, FullPlant):
        for get in (plant.platform_position, plant.closure_residual, plant.energy):
            with pytest.raises(SimulationDivergedError):
                get()
        with pytest.raises(SimulationDivergedError):
            plant.step(np.zeros(3))


@pytest.mark.parametrize("coordinates", ["tree", "motors"])
@pytest.mark.parametrize("joint_range", ["error", "free"])
def test_full_plant_never_hands_out_a_broken_state(joint_range: str, coordinates: str) -> None:
    """The issue's example: 1e6 N m. Each step either leaves a finite state that every
    accessor returns, or raises; then everything raises until reset."""
    plant = FullPlant(joint_range=joint_range, coordinates=coordinates)  # type: ignore[arg-type]
    plant.reset(np.zeros(3))
    with pytest.raises(SimulationDivergedError) as info:
        for _ in range(400):
            plant.step([1e6, 0.0, 0.0])
            for value in _accessors(plant):
                assert np.isfinite(value).all()
    if joint_range == "error":
        assert isinstance(info.value, JointLimitError)
        assert info.value.joint == 0 and info.value.angle > plant.params.q_max
    _assert_diverged_everywhere(plant)
    plant.reset(np.zeros(3))
    assert plant.closure_residual() < 1e-9 and np.isfinite(plant.platform_position()).all()


def test_simplified_plant_keeps_its_last_finite_state() -> None:
    plant = SimplifiedPlant(joint_range="free")
    plant.reset(np.zeros(3))
    with pytest.raises(SimulationDivergedError):
        for _ in range(10_000):
            plant.step([1e300, -1e300, 1e300])
    for value in (plant.actuated_position(), plant.actuated_velocity(), *plant.measure()):
        assert np.isfinite(value).all()


@pytest.mark.parametrize("make", [FullPlant, SimplifiedPlant])
def test_a_free_fall_leaves_the_range_as_joint_limit_error(make: type) -> None:
    """From rest, no torque: the arms fall down past q_max; 'free' lets them through."""
    plant = make(joint_range="error")
    plant.reset([0.3, 0.0, -0.2])
    with pytest.raises(JointLimitError) as info:
        for _ in range(3000):
            plant.step(np.zeros(3))
    lo, hi = plant.params.q_min, plant.params.q_max
    assert info.value.bounds == (lo, hi) and not lo <= info.value.angle <= hi
    # the step before was in range: the error comes at the first step out
    assert info.value.angle - hi < 0.05
    free = make(joint_range="free")
    free.reset([0.3, 0.0, -0.2])
    for _ in range(round(info.value.time / free.dt) + 20):
        free.step(np.zeros(3))
    assert free.actuated_position().max() > hi


@pytest.mark.parametrize("make", [FullPlant, SimplifiedPlant])
def test_plants_refuse_bad_payloads_and_joint_ranges(make: type) -> None:
    plant = make()
    for bad in (1.0, "1 kg", {"mass": 1.0}):
        with pytest.raises(InvalidParameterError, match="Payload"):
            plant.set_payload(bad)
    plant.set_payload(Payload(1.0))
    plant.set_payload(None)
    with pytest.raises(InvalidParameterError, match="joint_range"):
        make(joint_range="clamp")


@SETTINGS
@given(tau=TRIPLE, steps=st.integers(1, 30))
def test_simplified_plant_under_hostile_torques(tau: list[float], steps: int) -> None:
    plant = SimplifiedPlant()
    plant.reset(np.zeros(3))
    try:
        for _ in range(steps):
            plant.step(tau)
    except DeltaError:
        pass
    for value in (plant.actuated_position(), plant.actuated_velocity(), *plant.measure()):
        assert np.isfinite(value).all()


@settings(max_examples=12, deadline=None, suppress_health_check=list(HealthCheck))
@given(tau=TRIPLE, steps=st.integers(1, 4), coordinates=st.sampled_from(["tree", "motors"]))
def test_full_plant_under_hostile_torques(tau: list[float], steps: int, coordinates: str) -> None:
    plant = FullPlant(integrator="semi-implicit", coordinates=coordinates)  # type: ignore[arg-type]
    plant.reset(np.zeros(3))
    try:
        for _ in range(steps):
            plant.step(tau)
    except DeltaError:
        _assert_diverged_everywhere(plant)
        return
    for value in _accessors(plant):
        assert np.isfinite(value).all()


def test_paper_model_refuses_what_overflows() -> None:
    pm = PaperModel()
    q = np.array([0.1, 0.2, 0.3])
    with pytest.raises(InvalidInputError, match="overflows"):
        pm.forward_dynamics(q, np.zeros(3), [1e308] * 3)
    with pytest.raises(InvalidInputError, match="overflows"):
        pm.forward_dynamics(np.stack([q, q]), np.zeros((2, 3)), np.full((2, 3), 1e308))
    with pytest.raises(InvalidInputError, match="overflows"):
        pm.inverse_dynamics(q, [1e200, -1e200, 1e200], np.zeros(3))
    with pytest.raises(InvalidParameterError, match="payload"):
        pm.gravity(q, float("nan"))


@SETTINGS
@given(q=ANGLES, dq=TRIPLE, x=TRIPLE, payload=st.floats(0.0, 1e308))
def test_paper_model_finite_in_finite_out(
    q: list[float], dq: list[float], x: list[float], payload: float
) -> None:
    pm = PaperModel()
    calls = [
        lambda: pm.mass_matrix(q, payload),
        lambda: pm.coriolis_matrix(q, dq, payload),
        lambda: pm.gravity(q, payload),
        lambda: pm.inverse_dynamics(q, dq, x, payload),
        lambda: pm.forward_dynamics(q, dq, x, payload),
        lambda: pm.forward_dynamics([q, q], [dq, dq], [x, x], payload),
    ]
    for call in calls:
        try:
            out = call()
        except DeltaError:
            continue
        assert np.isfinite(out).all()


@settings(max_examples=40, deadline=None)
@given(q=ANGLES, dq=st.lists(st.floats(-20, 20), min_size=3, max_size=3))
def test_one_state_path_equals_the_batch_path(q: list[float], dq: list[float]) -> None:
    pm = PaperModel()
    ddq = [1.0, -2.0, 3.0]
    try:
        batch = [
            pm.mass_matrix([q], 0.5)[0],
            pm.gravity([q], 0.5)[0],
            pm.inverse_dynamics([q], [dq], [ddq], 0.5)[0],
        ]
    except DeltaError:
        return
    one = [pm.mass_matrix(q, 0.5), pm.gravity(q, 0.5), pm.inverse_dynamics(q, dq, ddq, 0.5)]
    for a, b in zip(one, batch, strict=True):
        np.testing.assert_allclose(a, b, rtol=1e-12, atol=1e-12)


def test_controllers_on_the_one_state_path_equal_the_matrices() -> None:
    """Computed torque from the model's inverse_dynamics equals M (.) + C dq + G built
    from the batch matrices; PD-gravity's G equally."""
    pm = PaperModel()
    rng = np.random.default_rng(3)
    ct, pdg = ComputedTorque(pm, payload=0.4), PDGravity(pm, payload=0.4)
    for _ in range(20):
        q, q_d = rng.uniform(-0.3, 0.6, 3), rng.uniform(-0.3, 0.6, 3)
        dq, dq_d, ddq_d = rng.normal(size=3), rng.normal(size=3), rng.normal(size=3)
        mm = pm.mass_matrix([q], 0.4)[0]
        cc = pm.coriolis_matrix([q], [dq], 0.4)[0]
        gg = pm.gravity([q], 0.4)[0]
        want = mm @ (ddq_d + ct.kp * (q_d - q) + ct.kd * (dq_d - dq)) + cc @ dq + gg
        np.testing.assert_allclose(ct.step(0.0, q, dq, q_d, dq_d, ddq_d), want, rtol=1e-12)
        want = pdg.kp * (q_d - q) + pdg.kd * (dq_d - dq) + gg
        np.testing.assert_allclose(pdg.step(0.0, q, dq, q_d, dq_d, ddq_d), want, rtol=1e-12)
