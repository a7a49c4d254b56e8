"""closed_state: the tree's closed (q, v) from the motors' (q, dq) in closed form, against
the closure Jacobian's null space (Pinocchio), central differences of the assembly, and
the closures themselves."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from delta_pin import kinematics as kin
from delta_pin.errors import AssemblyError, DeltaError, InvalidInputError
from delta_pin.robot.closed_state import closed_state
from delta_pin.robot.model import DeltaModel
from delta_pin.robot.parameters import DeltaParameters

OTHER = DeltaParameters.paper().replace(L=0.25, l=0.55, Rb=0.2, Rp=0.05)


@pytest.fixture(scope="module", params=["paper-distributed", "paper-lumped", "other"])
def model(request: pytest.FixtureRequest) -> DeltaModel:
    if request.param == "other":
        return DeltaModel.load(OTHER)
    return DeltaModel.load(mass_model=request.param.split("-")[1])


def states(model: DeltaModel, n: int, seed: int = 0) -> list[tuple[np.ndarray, np.ndarray]]:
    """n random motor states in the working mode (angles [rad], velocities [rad/s])."""
    rng = np.random.default_rng(seed)
    out = []
    while len(out) < n:
        qa, dqa = rng.uniform(-0.4, 1.3, 3), rng.normal(0.0, 3.0, 3)
        try:
            model.assemble(qa)
        except DeltaError:
            continue
        out.append((qa, dqa))
    return out


def test_it_is_the_assembly_and_the_closure_jacobian_s_null_space(model: DeltaModel) -> None:
    for qa, dqa in states(model, 200):
        q, v = closed_state(model, qa, dqa)
        q_ref = model.assemble(qa)
        v_ref = model.assemble_velocity(q_ref, dqa)
        assert np.abs(q - q_ref).max() <= 1e-15
        assert np.abs(v - v_ref).max() <= 1e-13 * np.abs(v_ref).max()
        assert np.abs(model.closure_jacobian(q) @ v).max() <= 1e-13 * np.abs(v).max()


def test_it_is_the_derivative_of_the_assembly(model: DeltaModel) -> None:
    """Central differences of q(q_a + s dq_a) at s = +-h: O(h^2), so 1e-7 relative at h = 1e-5."""
    h = 1e-5
    for qa, dqa in states(model, 40, seed=1):
        _, v = closed_state(model, qa, dqa)
        fd = (model.assemble(qa + h * dqa) - model.assemble(qa - h * dqa)) / (2 * h)
        assert np.abs(v - fd).max() <= 1e-7 * np.abs(v).max()


def test_the_motor_and_platform_velocities_are_where_they_belong() -> None:
    model = DeltaModel.load()
    qa, dqa = np.array([0.3, 0.4, 0.5]), np.array([0.2, -0.1, 0.3])
    q, v = closed_state(model, qa, dqa)
    assert np.array_equal(v[model.motor_v], dqa)
    xdot = kin.jacobian(qa) @ dqa
    assert np.allclose(model.platform_position(q), kin.forward_kinematics(qa), atol=1e-15)
    slides = [model.q_index(n) for n in ("platform_x", "platform_y", "platform_z")]
    assert np.abs(v[slides] - xdot).max() <= 1e-15


def test_it_refuses_what_has_no_closed_state() -> None:
    model = DeltaModel.load()
    with pytest.raises(AssemblyError):
        closed_state(model, [2.17, 1.13, 1.13], [0.0, 0.0, 0.0])  # the forearms cannot meet
    with pytest.raises(InvalidInputError) as info:
        closed_state(model, [np.nan, 0.0, 0.0], [0.0, 0.0, 0.0])
    assert info.value.name == "q"
    with pytest.raises(InvalidInputError) as info:
        closed_state(model, [0.3, 0.4, 0.5], [np.inf, 0.0, 0.0])
    assert info.value.name == "dq"


@settings(max_examples=60, deadline=None)
@given(
    qa=st.lists(st.floats(-3.0, 3.0), min_size=3, max_size=3),
    dqa=st.lists(st.floats(-1e3, 1e3), min_size=3, max_size=3),
)
def test_any_state_is_closed_or_a_typed_error(qa: list[float], dqa: list[float]) -> None:
    model = DeltaModel.load()
    try:
        q, v = closed_state(model, qa, dqa)
    except DeltaError:
        return
    assert np.isfinite(q).all() and np.isfinite(v).all()
    assert np.abs(model.closure_residual(q)).max() <= 1e-12
    assert np.abs(model.closure_jacobian(q) @ v).max() <= 1e-12 * max(1.0, np.abs(v).max())
