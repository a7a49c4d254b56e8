"""Hostile inputs against the kinematics and the parameters of delta_pin.robot (helpers and
strategies in tests/hostile.py): each call returns finite values or raises a DeltaError."""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np
import pytest
from hostile import (
    Q_WORK,
    SETTINGS,
    P,
    assert_finite,
    call,
    finite_floats,
    joint_angles,
    log_uniform,
    positions,
    scalars,
    vectors,
)
from hypothesis import given, settings
from hypothesis import strategies as st

import delta_pin
from delta_pin import kinematics as kin
from delta_pin.errors import DeltaError
from delta_pin.robot.parameters import DeltaParameters

# ---------------------------------------------------------------------- kinematics

POINT_FUNCTIONS = [
    kin.inverse_kinematics,
    kin.reachability,
    kin.is_reachable,
    kin.ball_positions,
]
ANGLE_FUNCTIONS = [
    kin.forward_kinematics,
    kin.forward_kinematics_one,
    kin.elbow_positions,
    kin.jacobian,
    kin.inverse_jacobian,
    kin.singularity_measures,
]


@pytest.mark.parametrize("fn", POINT_FUNCTIONS, ids=lambda f: f.__name__)
@SETTINGS
@given(x=positions)
def test_position_functions(fn: Callable[..., Any], x: Any) -> None:
    call(fn, x)
    call(fn, x, P)


@pytest.mark.parametrize("fn", ANGLE_FUNCTIONS, ids=lambda f: f.__name__)
@SETTINGS
@given(q=joint_angles)
def test_angle_functions(fn: Callable[..., Any], q: Any) -> None:
    call(fn, q)


@SETTINGS
@given(q=joint_angles, x=positions)
def test_functions_given_the_position(q: Any, x: Any) -> None:
    for fn in (kin.jacobian, kin.inverse_jacobian, kin.singularity_measures):
        call(fn, q, P, x)
    call(kin.jacobian_derivative, q, Q_WORK[0], P, x)


@SETTINGS
@given(q=joint_angles, rate=vectors(3), other=vectors(3))
def test_velocity_functions(q: Any, rate: Any, other: Any) -> None:
    call(kin.jacobian_derivative, q, rate)
    call(kin.joint_velocity, q, rate)
    call(kin.joint_acceleration, q, rate, other)
    call(kin.joint_acceleration, q, np.zeros(3), rate)
    call(kin.terms_one, q, rate, P)
    call(kin.terms_one, q, rate, None, False)


@SETTINGS
@given(x=positions, rate=vectors(3), other=vectors(3))
def test_the_joint_reference(x: Any, rate: Any, other: Any) -> None:
    call(kin.joint_reference, x, rate, other)
    call(kin.joint_reference, x, np.zeros(3), rate, P)


@SETTINGS
@given(x=positions, margin=scalars(), joint_margin=scalars())
def test_reachability_options(x: Any, margin: Any, joint_margin: Any) -> None:
    call(kin.is_reachable, x, P, margin, 0.0)
    call(kin.is_reachable, x, P, 0.05, joint_margin)


@settings(SETTINGS, max_examples=25)
@given(
    n=st.one_of(st.integers(-3, 12), scalars()),
    margin=st.one_of(st.floats(0.0, 0.9999), scalars()),
    min_measure=st.one_of(st.floats(0.0, 0.9999), scalars()),
    seed=st.one_of(st.integers(-3, 2**70), scalars()),
)
def test_sample_workspace(n: Any, margin: Any, min_measure: Any, seed: Any) -> None:
    out = call(kin.sample_workspace, n, None, seed, margin, min_measure)
    if out is not None:
        assert out.shape == (int(n), 3)
        assert np.asarray(kin.is_reachable(out, margin=float(margin))).all()


@pytest.mark.parametrize("fn", [kin.inverse_kinematics, kin.jacobian, kin.sample_workspace])
def test_params_of_another_type_are_refused(fn: Callable[..., Any]) -> None:
    with pytest.raises(DeltaError, match="params"):
        fn(np.array([0.0, 0.0, -0.6]) if fn is not kin.sample_workspace else 3, {"L": 0.3})


# ---------------------------------------------------------------------- parameters

FIELDS = list(P.to_dict())


@SETTINGS
@given(field=st.sampled_from(FIELDS), value=st.one_of(scalars(), finite_floats()))
def test_each_parameter_is_checked(field: str, value: Any) -> None:
    p = call(DeltaParameters, **{field: value})
    if p is not None:
        call(kin.jacobian, np.zeros(3), p)
        call(kin.forward_kinematics, np.zeros(3), p)


@st.composite
def robots(draw: st.DrawFn) -> dict[str, float]:
    """Parameters anywhere in their bounds (log-uniform), most of them valid robots."""
    kw = {k: draw(log_uniform(1e-3, 100.0)) for k in ("L", "Rb", "Rp")}
    kw["rod_spacing"] = draw(log_uniform(2.1e-3, 100.0))
    reach = abs(kw["Rb"] + kw["L"] - kw["Rp"])
    kw["l"] = min(100.0, max(1e-3, reach * draw(st.floats(1.0, 20.0))))
    kw["rod_radius"] = max(1e-3, kw["rod_spacing"] * draw(st.floats(0.0, 0.49)))
    kw |= {k: draw(log_uniform(1e-6, 1e4)) for k in ("m_p", "m_a", "m_fa")}
    kw["L_c"] = kw["L"] * draw(st.floats(1e-3, 1.0))
    kw["I_arm"] = kw["m_a"] * kw["L_c"] ** 2 * draw(log_uniform(1.0, 1e3))
    kw["I_act"] = draw(st.one_of(st.just(0.0), log_uniform(1e-9, 1e2)))
    kw["q_min"] = -draw(st.floats(1e-3, math.pi))
    kw["q_max"] = draw(st.floats(1e-3, math.pi))
    kw["g"] = draw(st.floats(0.0, 1e3))
    return kw


@settings(SETTINGS, max_examples=60)
@given(kw=robots())
def test_every_valid_robot_works(kw: dict[str, float]) -> None:
    """A robot DeltaParameters accepts assembles at home (q = 0, the IK gives it back), has a
    finite Jacobian there, and its SRDF poses are reachable."""
    p = call(DeltaParameters, **kw)
    if p is None:
        return
    x0 = kin.forward_kinematics(np.zeros(3), p)
    np.testing.assert_allclose(x0, [0.0, 0.0, p.home_height], atol=1e-9 * p.size)
    np.testing.assert_allclose(kin.inverse_kinematics(x0, p), 0.0, atol=1e-7)
    assert_finite(kin.jacobian(np.zeros(3), p))
    poses = delta_pin.robot.named_poses(p)
    assert np.asarray(kin.is_reachable(np.stack(list(poses.values())), p)).all()


@settings(SETTINGS, max_examples=8)
@given(kw=robots())
def test_every_valid_robot_loads(kw: dict[str, float]) -> None:
    """... and load() builds it: home closed, statics finite."""
    p = call(DeltaParameters, **kw)
    if p is None:
        return
    robot = call(delta_pin.load, p)
    assert robot is not None, "load() refused a valid robot"
    assert robot.delta.check_closed(robot.q0, 1e-9 * p.size) <= 1e-9 * p.size
    call(robot.delta.statics, np.zeros(3), 1.0)


@SETTINGS
@given(params=st.one_of(scalars(), st.just("paper")), mass_model=st.one_of(scalars(), st.text()))
def test_load_refuses_what_is_not_a_robot(params: Any, mass_model: Any) -> None:
    assert call(delta_pin.load, params, mass_model) is None
