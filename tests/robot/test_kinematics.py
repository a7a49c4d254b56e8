"""Closed-form kinematics: round trips, Jacobians against finite differences, errors."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from delta_pin import kinematics as kin
from delta_pin.errors import (
    AssemblyError,
    InvalidInputError,
    InvalidParameterError,
    SingularityError,
    UnreachablePoseError,
)
from delta_pin.robot.parameters import DeltaParameters

P = DeltaParameters.paper()


@pytest.fixture(scope="module")
def points() -> np.ndarray:
    return kin.sample_workspace(1000, seed=20261214)


def test_home_pose_is_q_zero() -> None:
    q = kin.inverse_kinematics([0.0, 0.0, P.home_height])
    assert np.abs(q).max() < 1e-12
    np.testing.assert_allclose(
        kin.forward_kinematics(np.zeros(3)), [0, 0, P.home_height], atol=1e-14
    )


def test_closure_equations_hold(points: np.ndarray) -> None:
    q = kin.inverse_kinematics(points)
    dist = np.linalg.norm(kin.elbow_positions(q) - kin.ball_positions(points), axis=2)
    assert np.abs(dist - P.l).max() < 1e-12


def test_fk_ik_round_trip(points: np.ndarray) -> None:
    q = kin.inverse_kinematics(points)
    assert np.abs(kin.forward_kinematics(q) - points).max() <= 1e-10
    # and the other way round
    assert np.abs(kin.inverse_kinematics(kin.forward_kinematics(q)) - q).max() <= 1e-10


def test_scalar_and_batch_agree(points: np.ndarray) -> None:
    q = kin.inverse_kinematics(points[:20])
    for k in range(20):
        np.testing.assert_allclose(kin.inverse_kinematics(points[k]), q[k], rtol=0, atol=1e-14)


def test_jacobian_matches_central_differences(points: np.ndarray) -> None:
    q = kin.inverse_kinematics(points)
    jac = kin.jacobian(q)
    h = 1e-6
    fd = np.stack(
        [
            (kin.forward_kinematics(q + h * e) - kin.forward_kinematics(q - h * e)) / (2 * h)
            for e in np.eye(3)
        ],
        axis=-1,
    )
    rel = np.abs(jac - fd).max(axis=(1, 2)) / np.abs(jac).max(axis=(1, 2))
    assert rel.max() <= 1e-6
    # inverse Jacobian is the inverse
    inv = kin.inverse_jacobian(q)
    assert np.abs(inv @ jac - np.eye(3)).max() < 1e-9


def test_jacobian_derivative_matches_differences(points: np.ndarray) -> None:
    rng = np.random.default_rng(3)
    q = kin.inverse_kinematics(points[:300])
    dq = rng.normal(size=q.shape)
    h = 1e-6
    fd = (kin.jacobian(q + h * dq) - kin.jacobian(q - h * dq)) / (2 * h)
    djac = kin.jacobian_derivative(q, dq)
    rel = np.abs(djac - fd).max(axis=(1, 2)) / np.abs(djac).max(axis=(1, 2))
    assert rel.max() <= 1e-6


def test_lean_single_state_terms_equal_the_batch_functions(points: np.ndarray) -> None:
    rng = np.random.default_rng(5)
    for x in points[:100]:
        q = kin.inverse_kinematics(x)
        dq = rng.normal(size=3)
        jac, djdq, xx = kin.terms_one(q, dq, P)
        np.testing.assert_allclose(xx, x, atol=1e-12)
        np.testing.assert_allclose(jac, kin.jacobian(q), atol=1e-12)
        np.testing.assert_allclose(djdq, kin.jacobian_derivative(q, dq) @ dq, atol=1e-10)


def test_joint_acceleration_inverts_eq_11(points: np.ndarray) -> None:
    rng = np.random.default_rng(9)
    q = kin.inverse_kinematics(points[:50])
    dq, ddq = rng.normal(size=q.shape), rng.normal(size=q.shape)
    xdd = np.einsum("nij,nj->ni", kin.jacobian(q), ddq) + np.einsum(
        "nij,nj->ni", kin.jacobian_derivative(q, dq), dq
    )
    np.testing.assert_allclose(kin.joint_acceleration(q, dq, xdd), ddq, atol=1e-9)


def test_joint_rates_are_velocity_then_acceleration_to_the_bit(points: np.ndarray) -> None:
    """joint_rates computes FK, geometry and checks once; the numbers are the two calls'."""
    rng = np.random.default_rng(11)
    q = kin.inverse_kinematics(points[:200])
    xd, xdd = rng.normal(size=q.shape), rng.normal(size=q.shape)
    dq = kin.joint_velocity(q, xd)
    ddq = kin.joint_acceleration(q, dq, xdd)
    got = kin.joint_rates(q, xd, xdd)
    assert np.array_equal(got[0], dq) and np.array_equal(got[1], ddq)
    # one state, and one rate broadcast over every state
    one = kin.joint_rates(q[0], xd[0], xdd[0])
    assert np.array_equal(one[0], dq[0]) and np.array_equal(one[1], ddq[0])
    many = kin.joint_rates(q, xd[0], xdd[0])
    assert np.array_equal(many[0], kin.joint_velocity(q, xd[0]))


def _serial_boundary() -> np.ndarray:
    """The workspace's boundary along a ray (bisection): a serial singularity."""
    d = np.array([1.0, 0.0, -0.8]) / np.linalg.norm([1.0, 0.0, -0.8])
    lo, hi = 0.3, 2.0
    for _ in range(80):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if (kin.reachability(mid * d) <= 0).all() else (lo, mid)
    return np.asarray(lo * d)


def test_joint_rates_refuse_what_the_two_calls_refuse() -> None:
    edge = _serial_boundary()
    q = np.stack([kin.inverse_kinematics([0.05, 0.0, -0.6]), kin.inverse_kinematics(edge)])
    with pytest.raises(SingularityError) as info:
        kin.joint_rates(q, np.zeros((2, 3)), np.zeros((2, 3)))
    assert info.value.kind == "serial"
    q = q[:1]
    with pytest.raises(InvalidInputError) as info:
        kin.joint_rates(q, [[1e308, 1e308, 1e308]], np.zeros((1, 3)))
    assert info.value.name == "xdot"
    with pytest.raises(InvalidInputError) as info:
        kin.joint_rates(q, np.zeros((1, 3)), [[1e308, -1e308, 1e308]])
    assert info.value.name == "xddot"


def test_the_determinants_of_the_singularity_checks_are_numpy_s() -> None:
    from delta_pin.robot.jacobians import _det3

    a = np.random.default_rng(3).normal(size=(500, 3, 3))
    a[0] = [[1.0, 2.0, 3.0], [4.0, 5.0, 6.0], [7.0, 8.0, 10.0]]  # det -3
    a[1, 2] = a[1, 0] + a[1, 1]  # singular
    got, ref = _det3(a), np.linalg.det(a)
    assert np.abs(got - ref).max() <= 1e-14 * np.abs(a).max() ** 3
    assert got[0] == -3.0 and abs(got[1]) < 1e-15


def test_the_joint_reference_is_ik_then_the_joint_rates(points: np.ndarray) -> None:
    """joint_reference (chain by chain, at the given X) against inverse_kinematics and
    joint_rates (J^-1, dJ/dt through 3 x 3 inverses) on well-conditioned points of the
    paper's robot and another, for a batch, one point and rates broadcast; and against
    central differences."""
    rng = np.random.default_rng(5)
    other = DeltaParameters(Rb=0.2, Rp=0.05, L=0.3, l=0.75)
    for p, x in ((P, points), (other, kin.sample_workspace(300, params=other, seed=2))):
        xd, xdd = rng.normal(0, 1.5, x.shape), rng.normal(0, 40.0, x.shape)
        q, dq, ddq = kin.joint_reference(x, xd, xdd, p)
        q_ik = kin.inverse_kinematics(x, p)
        dq_j, ddq_j = kin.joint_rates(q_ik, xd, xdd, p)
        assert np.array_equal(q, q_ik)
        assert np.abs(dq - dq_j).max() <= 1e-13 * np.abs(dq_j).max()
        assert np.abs(ddq - ddq_j).max() <= 1e-13 * np.abs(ddq_j).max()
        one = kin.joint_reference(x[3], xd[3], xdd[3], p)
        assert all(a.shape == (3,) for a in one)
        assert np.abs(one[2] - ddq[3]).max() <= 1e-13 * np.abs(ddq[3]).max()
        shared = kin.joint_reference(x, xd[0], xdd[0], p)
        alone = kin.joint_reference(x[5], xd[0], xdd[0], p)
        assert all(np.array_equal(a[5], b) for a, b in zip(shared, alone, strict=True))
    # along X(t) = X0 + V t + A t^2 / 2: dq/dt the central difference of IK(X(t)), d2q/dt2
    # that of dq/dt (independent of joint_rates)
    x0, v, a = points[:50], rng.normal(0, 1.0, (50, 3)), rng.normal(0, 20.0, (50, 3))
    h = 1e-5
    q_lo, dq_lo, _ = kin.joint_reference(x0 - v * h + a * h * h / 2, v - a * h, a)
    q_hi, dq_hi, _ = kin.joint_reference(x0 + v * h + a * h * h / 2, v + a * h, a)
    _, dq, ddq = kin.joint_reference(x0, v, a)
    assert np.abs((q_hi - q_lo) / (2 * h) - dq).max() <= 1e-6 * np.abs(dq).max()
    assert np.abs((dq_hi - dq_lo) / (2 * h) - ddq).max() <= 1e-6 * np.abs(ddq).max()


def test_the_joint_reference_refuses_what_joint_rates_refuses() -> None:
    x = np.stack([[0.05, 0.0, -0.6], _serial_boundary()])
    with pytest.raises(SingularityError) as info:
        kin.joint_reference(x, np.zeros((2, 3)), np.zeros((2, 3)))
    assert info.value.kind == "serial" and info.value.index == 1
    with pytest.raises(UnreachablePoseError):
        kin.joint_reference([0.0, 0.0, 0.1], np.zeros(3), np.zeros(3))
    with pytest.raises(InvalidInputError) as info:
        kin.joint_reference(x[:1], [[1e308, 1e308, 1e308]], np.zeros((1, 3)))
    assert info.value.name == "xdot"
    with pytest.raises(InvalidInputError) as info:
        kin.joint_reference(x[:1], np.zeros((1, 3)), [[1e308, -1e308, 1e308]])
    assert info.value.name == "xddot"
    with pytest.raises(InvalidInputError) as info:  # dq/dt finite, its square not
        kin.joint_reference(x[:1], [[1e160, 1e160, 1e160]], np.zeros((1, 3)))
    assert info.value.name == "xdot"
    with pytest.raises(InvalidInputError) as info:
        kin.joint_reference(x, np.zeros((3, 3)), np.zeros((2, 3)))
    assert info.value.name == "xdot"


@settings(max_examples=300, deadline=None)
@given(
    r=st.floats(0.0, 0.35),
    phi=st.floats(-np.pi, np.pi),
    z=st.floats(-0.85, -0.35),
)
def test_round_trip_property(r: float, phi: float, z: float) -> None:
    """Inside the workspace FK(IK(x)) = x; outside, IK raises instead of returning garbage."""
    x = np.array([r * np.cos(phi), r * np.sin(phi), z])
    if (kin.reachability(x) > 1e-9).any():
        with pytest.raises(UnreachablePoseError):
            kin.inverse_kinematics(x)
        return
    assume(kin.is_reachable(x, margin=1e-3))
    q = kin.inverse_kinematics(x)
    assert np.abs(kin.forward_kinematics(q) - x).max() <= 1e-10


def test_unreachable_point_names_point_and_chain() -> None:
    with pytest.raises(UnreachablePoseError) as info:
        kin.inverse_kinematics([2.0, 0.0, -0.5])
    err = info.value
    assert err.chain in (1, 2, 3)
    np.testing.assert_array_equal(err.point, [2.0, 0.0, -0.5])
    assert "2" in str(err) and "chain" in str(err)
    with pytest.raises(UnreachablePoseError) as info:
        kin.inverse_kinematics([[0, 0, -0.6], [0, 0, 0.2]])
    assert info.value.index == 1


@pytest.mark.parametrize(
    "bad", [[np.nan, 0, -0.6], [0, np.inf, -0.6], [0.0, -0.6], [[0.0, 0.0]], "abc"]
)
def test_bad_points_raise_typed_errors(bad: object) -> None:
    with pytest.raises(InvalidInputError) as info:
        kin.inverse_kinematics(bad)  # type: ignore[arg-type]
    assert "x" in str(info.value)


def test_forward_kinematics_of_impossible_angles() -> None:
    with pytest.raises(AssemblyError):
        kin.forward_kinematics([0.0, 0.0, 3.14159], DeltaParameters(l=0.39))


def test_serial_singularity_measure_vanishes_on_the_boundary() -> None:
    # along a ray from the centre, the measure of some chain goes to zero at the boundary
    d = np.array([1.0, 0.0, -0.8]) / np.linalg.norm([1.0, 0.0, -0.8])
    lo, hi = 0.3, 2.0
    for _ in range(80):
        mid = 0.5 * (lo + hi)
        if (kin.reachability(mid * d) <= 0).all():
            lo = mid
        else:
            hi = mid
    q = kin.inverse_kinematics(lo * d)
    assert kin.singularity_measures(q).serial.min() < 1e-5
    with pytest.raises(SingularityError) as info:
        kin.jacobian(q)
    assert info.value.kind == "serial"


@pytest.mark.parametrize(
    ("field", "value"),
    [
        ("L", -0.3),
        ("l", 0.0),
        ("Rb", float("nan")),
        ("m_a", -1.0),
        ("l", 0.3),
        ("L_c", 0.5),
        ("I_arm", 1e-4),
        ("rod_radius", 0.03),
    ],
)
def test_invalid_parameters_name_the_field(field: str, value: float) -> None:
    with pytest.raises(InvalidParameterError) as info:
        DeltaParameters(**{field: value})
    assert info.value.name == field
    assert field in str(info.value)


def test_workspace_sampler_respects_reachability() -> None:
    x = kin.sample_workspace(200, seed=1, margin=0.05)
    assert x.shape == (200, 3)
    assert (kin.reachability(x) <= -0.05).all()
    assert kin.is_reachable(x).all()
    assert (x[:, 2] < 0).all()


# ------------------------------------------------------- hostile inputs, by class


def test_sample_workspace_gives_up_naming_the_condition() -> None:
    """Bounded draws, then the condition that fails and the best value seen (issue 10.6)."""
    with pytest.raises(InvalidParameterError) as info:
        kin.sample_workspace(10, margin=0.999)
    assert info.value.name == "margin"
    assert "262144 candidates" in str(info.value)
    assert "was 0.984" in str(info.value)  # docs/kinematics.md's figure: the deepest point
    with pytest.raises(InvalidParameterError) as info:
        kin.sample_workspace(10, margin=0.0, min_measure=0.99)
    assert info.value.name == "min_measure" and "0.756" in str(info.value)
    with pytest.raises(InvalidParameterError) as info:
        kin.sample_workspace(3, DeltaParameters(q_min=-1e-9, q_max=1e-9))
    assert info.value.name == "params" and "range" in str(info.value)
    # a thin but feasible region is still sampled (acceptance about 1.6e-4)
    x = kin.sample_workspace(3, margin=0.95)
    assert (kin.reachability(x) <= -0.95).all()


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"n": -1}, "n"),
        ({"n": 2.5}, "n"),
        ({"n": True}, "n"),
        ({"n": 10**7}, "n"),
        ({"n": 3, "margin": 1.0}, "margin"),
        ({"n": 3, "margin": -0.1}, "margin"),
        ({"n": 3, "margin": float("nan")}, "margin"),
        ({"n": 3, "min_measure": 1.0}, "min_measure"),
        ({"n": 3, "seed": -1}, "seed"),
        ({"n": 3, "seed": "x"}, "seed"),
        ({"n": 3, "seed": 1.5}, "seed"),
    ],
)
def test_sample_workspace_refuses_bad_arguments(kwargs: dict, name: str) -> None:
    with pytest.raises(InvalidParameterError) as info:
        kin.sample_workspace(**kwargs)
    assert info.value.name == name


def test_far_points_are_out_of_reach_not_nan() -> None:
    """Issue 10.7: IK of [1e308, 0, -1e308] was NaN."""
    far = [1e308, 0.0, -1e308]
    with pytest.raises(UnreachablePoseError) as info:
        kin.inverse_kinematics(far)
    assert info.value.chain == 1 and "farther than" in str(info.value)
    with pytest.raises(UnreachablePoseError) as info:
        kin.inverse_kinematics([[0.0, 0.0, -0.6], far])
    assert info.value.index == 1
    assert kin.is_reachable(far) is False
    np.testing.assert_array_equal(kin.is_reachable([[0.0, 0.0, -0.6], far]), [True, False])
    with pytest.raises(InvalidInputError) as info:
        kin.reachability(far)
    assert info.value.name == "x" and "1100.4" in str(info.value)
    # inside the box the margin is a number, however far out: |x| / (2 L) to first order
    edge = 0.999 * kin.far_limit()
    m = kin.reachability([edge, 0.0, -edge])
    assert np.isfinite(m).all() and m.min() > 1e3


def test_forward_kinematics_one_checks_its_input() -> None:
    for bad in ([np.nan, 0.0, 0.0], [0.0, 0.0], "abc", [[0.0, 0.0, 0.0]], [0.0, np.inf, 0]):
        with pytest.raises(InvalidInputError) as info:
            kin.forward_kinematics_one(bad)  # type: ignore[arg-type]
        assert info.value.name == "q"
    q = [0.1, 0.2, 0.3]
    np.testing.assert_array_equal(kin.forward_kinematics_one(q), kin.forward_kinematics(q))
    np.testing.assert_array_equal(
        kin.forward_kinematics_one([0, 0, 0]), kin.forward_kinematics_one(np.zeros(3))
    )
    with pytest.raises(InvalidInputError) as info:
        kin.terms_one([0.1, 0.2, 0.3], [1e200, 0.0, 0.0], P)
    assert info.value.name == "dq"


def test_coincident_sphere_centres_do_not_assemble() -> None:
    """Chains 1 and 2 with Rb - Rp + L cos q = 0 and the same q: their sphere centres meet on
    the axis and the platform position is not determined."""
    qc = float(np.arccos(-(P.Rb - P.Rp) / P.L))
    for q in ([qc, qc, 0.3], [[0.0, 0.0, 0.0], [qc, qc, 0.3]]):
        with pytest.raises(AssemblyError, match="coincide"):
            kin.forward_kinematics(q)


def test_a_given_position_must_be_that_of_q() -> None:
    q = kin.inverse_kinematics([0.05, 0.0, -0.6])
    for fn in (kin.jacobian, kin.inverse_jacobian, kin.singularity_measures):
        with pytest.raises(InvalidInputError) as info:
            fn(q, None, [0.05, 0.0, -0.5])
        assert info.value.name == "x" and "forearms" in str(info.value)
        with pytest.raises(InvalidInputError):
            fn(q, None, [1e308, 0.0, 0.0])
    np.testing.assert_allclose(
        kin.jacobian(q, None, [0.05, 0.0, -0.6]), kin.jacobian(q), rtol=0, atol=1e-12
    )


def test_rates_that_overflow_are_refused_naming_them() -> None:
    q = kin.inverse_kinematics([0.05, 0.0, -0.6])
    # dJ/dt is linear in dq: finite up to the largest floats for this robot
    assert np.isfinite(kin.jacobian_derivative(q, [1.7e308, -1.7e308, 1.7e308])).all()
    with pytest.raises(InvalidInputError) as info:
        kin.joint_velocity(q, [1e308, 1e308, 1e308])
    assert info.value.name == "xdot"
    with pytest.raises(InvalidInputError) as info:
        kin.joint_acceleration(q, [1e200, 0.0, 0.0], np.zeros(3))
    assert info.value.name == "dq"
    with pytest.raises(InvalidInputError) as info:
        kin.joint_acceleration(q, np.zeros(3), [1e308, -1e308, 1e308])
    assert info.value.name == "xddot"
    qs = kin.inverse_kinematics(kin.sample_workspace(4, seed=2))
    with pytest.raises(InvalidInputError) as info:
        kin.joint_velocity(qs, np.zeros((2, 3)))
    assert info.value.name == "xdot"
    # one rate for every state is broadcast
    np.testing.assert_allclose(
        kin.joint_velocity(qs, [0.1, 0.0, 0.0]),
        kin.joint_velocity(qs, np.tile([0.1, 0, 0], (4, 1))),
    )


def test_reachability_options_are_checked() -> None:
    for kwargs in ({"margin": -0.1}, {"margin": 1.0}, {"joint_margin": -0.1}, {"margin": "x"}):
        with pytest.raises(InvalidParameterError):
            kin.is_reachable([0.0, 0.0, -0.6], **kwargs)  # type: ignore[arg-type]


def test_the_batched_3x3_inverse_is_numpy_s() -> None:
    """jacobians._inverse3 (the adjugate over the determinant, dJ/dt's two solves) equals
    numpy's inverse on well-conditioned matrices, the Jacobians' own among them."""
    from delta_pin.robot import jacobians

    rng = np.random.default_rng(11)
    a = rng.normal(size=(500, 3, 3)) + 3.0 * np.eye(3)
    q = rng.uniform(0.1, 0.7, (200, 3))
    n_i, _, _ = jacobians._geometry(q, kin.forward_kinematics(q), DeltaParameters.paper())
    for m in (a, n_i):
        got, want = jacobians._inverse3(m), np.linalg.inv(m)
        assert np.allclose(got, want, rtol=1e-12, atol=1e-12 * np.abs(want).max())
