"""The B-spline network of the paper (Eqs. 13-16): basis, learning rule, controller."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from scipy.interpolate import BSpline

from controllers import (
    BSNN,
    GAMMA_PAPER,
    KNOTS_PAPER,
    PD,
    PDBSNN,
    bspline_basis,
    clamped_knot_vector,
)
from delta_pin.errors import ControllerConfigError, InvalidInputError

ORDERS = (1, 2, 3, 4)
LO, HI = float(KNOTS_PAPER[0]), float(KNOTS_PAPER[-1])

finite = st.floats(-1e3, 1e3, allow_nan=False, allow_infinity=False)
inside = st.floats(LO, HI, allow_nan=False)
anywhere = st.floats(-10.0, 10.0, allow_nan=False)


@st.composite
def knot_vectors(draw: st.DrawFn) -> np.ndarray:
    """Strictly increasing control points with spacings not too disparate."""
    n = draw(st.integers(2, 9))
    gaps = draw(arrays(np.float64, n - 1, elements=st.floats(0.05, 2.0)))
    start = draw(st.floats(-3.0, 3.0))
    return start + np.concatenate([[0.0], np.cumsum(gaps)])


# --------------------------------------------------------------------------------------
# Basis functions (Eq. 15)


def test_paper_knots() -> None:
    assert KNOTS_PAPER.shape == (11,)
    np.testing.assert_allclose(KNOTS_PAPER, np.arange(-1.5, 1.5 + 1e-9, 0.3), atol=1e-15)
    assert GAMMA_PAPER == 0.53


@pytest.mark.parametrize("order", ORDERS)
def test_clamped_knot_vector_repeats_the_ends(order: int) -> None:
    t = clamped_knot_vector(KNOTS_PAPER, order)
    assert t.size == KNOTS_PAPER.size + 2 * (order - 1)
    assert (t[:order] == LO).all() and (t[-order:] == HI).all()
    np.testing.assert_array_equal(t[order - 1 : t.size - order + 1], KNOTS_PAPER)


@pytest.mark.parametrize("order", ORDERS)
@settings(max_examples=60, deadline=None)
@given(x=arrays(np.float64, st.integers(1, 8), elements=inside))
def test_basis_is_a_partition_of_unity(order: int, x: np.ndarray) -> None:
    a = bspline_basis(x, KNOTS_PAPER, order)
    assert a.shape == (x.size, KNOTS_PAPER.size + order - 2)
    assert (a >= 0.0).all()
    np.testing.assert_allclose(a.sum(axis=1), 1.0, atol=1e-12)
    # exactly K (or fewer, at a knot) functions are non-zero
    assert ((a > 0.0).sum(axis=1) <= order).all()


@pytest.mark.parametrize("order", ORDERS)
def test_basis_at_every_knot_and_the_ends(order: int) -> None:
    x = np.concatenate([KNOTS_PAPER, [np.nextafter(HI, 0.0), np.nextafter(LO, 1.0)]])
    a = bspline_basis(x, KNOTS_PAPER, order)
    np.testing.assert_allclose(a.sum(axis=1), 1.0, atol=1e-12)
    assert (a >= 0.0).all()
    # clamped knot vector: the end functions interpolate the ends
    np.testing.assert_allclose(a[0], np.eye(a.shape[1])[0], atol=1e-15)
    np.testing.assert_allclose(a[KNOTS_PAPER.size - 1], np.eye(a.shape[1])[-1], atol=1e-15)


@pytest.mark.parametrize("order", ORDERS)
def test_order_1_is_the_box_and_order_2_the_hat(order: int) -> None:
    x = np.array([-1.35, 0.05, KNOTS_PAPER[6], 1.5])
    a = bspline_basis(x, KNOTS_PAPER, order)
    if order == 1:  # indicator of [lambda_j, lambda_{j+1}), last interval closed
        np.testing.assert_array_equal(np.argmax(a, axis=1), [0, 5, 6, 9])
        np.testing.assert_array_equal(a.max(axis=1), 1.0)
    if order == 2:  # hats centred on the control points
        np.testing.assert_allclose(a[0, :2], [0.5, 0.5], atol=1e-12)
        np.testing.assert_allclose(a[1, 5:7], [5 / 6, 1 / 6], atol=1e-12)
        np.testing.assert_allclose(a[2, 6], 1.0, atol=1e-12)


@pytest.mark.parametrize("order", ORDERS)
@settings(max_examples=40, deadline=None)
@given(x=arrays(np.float64, st.integers(1, 8), elements=inside))
def test_basis_matches_scipy(order: int, x: np.ndarray) -> None:
    t = clamped_knot_vector(KNOTS_PAPER, order)
    ref = BSpline.design_matrix(x, t, order - 1).toarray()
    np.testing.assert_allclose(bspline_basis(x, KNOTS_PAPER, order), ref, atol=1e-12)


@pytest.mark.parametrize("order", ORDERS)
@settings(max_examples=40, deadline=None)
@given(knots=knot_vectors(), u=st.lists(st.floats(0.0, 1.0), min_size=1, max_size=6))
def test_basis_matches_scipy_on_any_knots(order: int, knots: np.ndarray, u: list[float]) -> None:
    x = knots[0] + np.asarray(u) * (knots[-1] - knots[0])
    x = np.clip(x, knots[0], knots[-1])
    a = bspline_basis(x, knots, order)
    t = clamped_knot_vector(knots, order)
    ref = BSpline.design_matrix(x, t, order - 1).toarray()
    np.testing.assert_allclose(a, ref, atol=1e-11)
    np.testing.assert_allclose(a.sum(axis=1), 1.0, atol=1e-12)


@pytest.mark.parametrize("order", ORDERS)
def test_each_basis_function_is_scipys_basis_element(order: int) -> None:
    t = clamped_knot_vector(KNOTS_PAPER, order)
    # between the knots (at a knot, an element of order 1 is closed on both sides)
    x = LO + (np.arange(240) + 0.5) * (HI - LO) / 240
    a = bspline_basis(x, KNOTS_PAPER, order)
    for j in range(a.shape[1]):
        element = BSpline.basis_element(t[j : j + order + 1], extrapolate=False)
        ref = np.nan_to_num(element(x))
        np.testing.assert_allclose(a[:, j], ref, atol=1e-12, err_msg=f"function {j}")


@pytest.mark.parametrize("order", ORDERS)
@settings(max_examples=40, deadline=None)
@given(x=anywhere)
def test_inputs_outside_the_knots_are_clamped(order: int, x: float) -> None:
    a = bspline_basis(x, KNOTS_PAPER, order)
    clamped = bspline_basis(min(max(x, LO), HI), KNOTS_PAPER, order)
    np.testing.assert_array_equal(a, clamped)
    assert a.shape == (KNOTS_PAPER.size + order - 2,)


def test_basis_rejects_bad_input() -> None:
    with pytest.raises(InvalidInputError):
        bspline_basis(np.array([0.0, np.nan]), KNOTS_PAPER, 2)
    with pytest.raises(InvalidInputError):
        bspline_basis(np.zeros((2, 2)), KNOTS_PAPER, 2)


# --------------------------------------------------------------------------------------
# Network: output (Eq. 14) and learning rule (Eq. 16)


@pytest.mark.parametrize("order", ORDERS)
def test_network_output_is_a_dot_w(order: int) -> None:
    rng = np.random.default_rng(1)
    net = BSNN(order=order)
    assert net.n_basis == KNOTS_PAPER.size + order - 2
    np.testing.assert_array_equal(net.weights, 0.0)  # start at zero
    w = rng.normal(size=(3, net.n_basis))
    net.weights = w
    x = np.array([-0.7, 0.01, 1.9])
    a = bspline_basis(x, KNOTS_PAPER, order)
    np.testing.assert_allclose(net.output(x), (a * w).sum(axis=1), atol=1e-13)


@pytest.mark.parametrize("order", ORDERS)
@settings(max_examples=50, deadline=None)
@given(
    x=arrays(np.float64, 3, elements=anywhere),
    target=arrays(np.float64, 3, elements=finite),
    w=arrays(np.float64, (3, 14), elements=finite),
    gamma=st.floats(0.01, 1.99),
)
def test_one_update_shrinks_the_error_by_gamma(
    order: int, x: np.ndarray, target: np.ndarray, w: np.ndarray, gamma: float
) -> None:
    net = BSNN(order=order, gamma=gamma)
    net.weights = w[:, : net.n_basis]
    before = net.output(x)
    net.update(net.basis(x), target - before)
    after = net.output(x)
    # new - target = (1 - gamma) (old - target)
    np.testing.assert_allclose(after - target, (1.0 - gamma) * (before - target), atol=1e-12)


@pytest.mark.parametrize("order", ORDERS)
@settings(max_examples=50, deadline=None)
@given(
    x=arrays(np.float64, 3, elements=anywhere),
    sigma_tilde=arrays(np.float64, 3, elements=finite),
    w=arrays(np.float64, (3, 14), elements=finite),
)
def test_fast_path_equals_the_equations(
    order: int, x: np.ndarray, sigma_tilde: np.ndarray, w: np.ndarray
) -> None:
    """learn() = output (Eq. 14) then update (Eq. 16), with the dense Cox-de Boor basis."""
    fast, ref = BSNN(order=order), BSNN(order=order)
    fast.weights = ref.weights = w[:, : fast.n_basis]
    expected = ref.output(x)
    ref.update(ref.basis(x), sigma_tilde)
    got = fast.learn(x, sigma_tilde)
    np.testing.assert_allclose(got, expected, atol=1e-12)
    np.testing.assert_allclose(fast.weights, ref.weights, atol=1e-11)
    # and the a-priori error shrinks by gamma: the output moved by gamma sigma_tilde
    np.testing.assert_allclose(fast.output(x), got + fast.gamma * sigma_tilde, atol=1e-11)


@settings(max_examples=100, deadline=None)
@given(
    x=arrays(np.float64, 3, elements=anywhere),
    sigma_tilde=arrays(np.float64, 3, elements=finite),
    w=arrays(np.float64, (3, 12), elements=finite),
)
def test_unrolled_order_three_equals_the_loops_to_the_bit(
    x: np.ndarray, sigma_tilde: np.ndarray, w: np.ndarray
) -> None:
    """The unrolled path of order 3 (the default) does the loops' operations in their order."""
    fast, loops = BSNN(order=3), BSNN(order=3)
    fast.weights = loops.weights = w
    xs, ts = x.tolist(), sigma_tilde.tolist()
    bits = lambda v: np.array(v).tobytes()  # noqa: E731 - tells -0.0 from 0.0
    assert bits(fast._learn_quadratic(xs, ts)) == bits(loops._learn_any(xs, ts))
    assert bits(fast._w) == bits(loops._w)


def test_unrolled_order_three_keeps_the_loops_signed_zeros() -> None:
    fast, loops = BSNN(order=3), BSNN(order=3)
    fast.weights = loops.weights = np.full((3, 12), -0.0)
    x, t = [0.1, -0.2, 0.3], [0.0, -0.0, 0.0]
    assert (
        np.array(fast._learn_quadratic(x, t)).tobytes()
        == np.array(loops._learn_any(x, t)).tobytes()
    )


@settings(max_examples=100, deadline=None)
@given(
    state=arrays(np.float64, (4, 3), elements=st.floats(-0.1, 0.1)),
    training=st.sampled_from(("error", "feedback")),
    steps=st.integers(1, 4),
)
def test_the_controller_step_is_eq_13_in_numpy_to_the_bit(
    state: np.ndarray, training: str, steps: int
) -> None:
    """PDBSNN.step on Python floats = the array expressions of Eqs. 13 and 16, bit for bit,
    over a few steps (the weights carry over), and a wrong shape is a typed error."""
    kw = {"kp": [900.0, 1045.0, 1100.0], "kd": [50.0, 63.0, 70.0], "training": training}
    if training == "error":
        kw["error_gain"] = [2.0, 3.0, 4.0]
    ctrl, twin = PDBSNN(**kw), PDBSNN(**kw)
    q, dq, q_d, dq_d = state
    for k in range(steps):
        qk = q + 0.01 * k
        e = q_d - qk
        fb = twin.kp * e + twin.kd * (dq_d - dq)
        target = twin.error_gain * e if training == "error" else fb
        sigma = twin.network.learn(twin.input_scale * e, target)
        tau = ctrl.step(0.0, qk, dq, q_d, dq_d, np.zeros(3))
        assert tau.tobytes() == (fb + sigma).tobytes()
        assert ctrl.terms["feedback"].tobytes() == fb.tobytes()
        assert ctrl.terms["compensation"].tobytes() == sigma.tobytes()
    with pytest.raises(InvalidInputError, match="shape"):
        ctrl.step(0.0, np.zeros(2), dq, q_d, dq_d, np.zeros(3))
    with pytest.raises(InvalidInputError):
        ctrl.step(0.0, np.zeros((3, 1)), dq, q_d, dq_d, np.zeros(3))


def test_update_only_touches_the_active_weights() -> None:
    net = BSNN(order=3)
    x = np.array([0.05, -1.5, 1.5])
    a = net.basis(x)
    net.update(a, np.array([1.0, 2.0, 3.0]))
    np.testing.assert_array_equal(net.weights != 0.0, a != 0.0)


def test_zero_basis_vector_is_guarded() -> None:
    net = BSNN(order=2)
    a = net.basis(np.array([0.0, 0.3, 0.6]))
    a[1] = 0.0
    net.update(a, np.array([1.0, 1.0, 1.0]))
    w = net.weights
    assert np.isfinite(w).all()
    np.testing.assert_array_equal(w[1], 0.0)
    assert w[0].any() and w[2].any()


def test_update_rejects_bad_shapes() -> None:
    net = BSNN()
    with pytest.raises(InvalidInputError):
        net.update(np.zeros((3, 3)), np.zeros(3))
    with pytest.raises(InvalidInputError):
        net.update(net.basis(np.zeros(3)), np.array([np.nan, 0.0, 0.0]))
    with pytest.raises(InvalidInputError):
        net.weights = np.zeros((2, net.n_basis))


def test_network_reset_restores_zero_weights() -> None:
    net = BSNN()
    net.learn(np.array([0.1, 0.2, 0.3]), np.ones(3))
    assert net.weights.any()
    net.reset()
    np.testing.assert_array_equal(net.weights, 0.0)


# --------------------------------------------------------------------------------------
# Validation


@pytest.mark.parametrize("order", [0, 5, -1, 2.5, True, "3", None])
def test_bad_order(order: object) -> None:
    with pytest.raises(ControllerConfigError) as info:
        BSNN(order=order)  # type: ignore[arg-type]
    assert info.value.name == "order"
    with pytest.raises(ControllerConfigError):
        PDBSNN(order=order)  # type: ignore[arg-type]


@pytest.mark.parametrize("gamma", [0.0, 2.0, -0.1, 2.5, float("nan"), float("inf"), "x"])
def test_bad_gamma(gamma: object) -> None:
    with pytest.raises(ControllerConfigError) as info:
        PDBSNN(gamma=gamma)  # type: ignore[arg-type]
    assert info.value.name == "gamma"
    assert info.value.value is gamma  # the offending value is kept


@pytest.mark.parametrize(
    "knots",
    [
        [0.0],
        [],
        [0.0, 0.0, 1.0],
        [1.0, 0.5, 2.0],
        [0.0, np.nan, 1.0],
        [[0.0, 1.0], [2.0, 3.0]],
        "abc",
        [0.0, np.inf],
    ],
)
def test_bad_knots(knots: object) -> None:
    with pytest.raises(ControllerConfigError) as info:
        PDBSNN(knots=knots)  # type: ignore[arg-type]
    assert info.value.name == "knots"
    with pytest.raises(ControllerConfigError):
        bspline_basis(0.0, knots, 2)  # type: ignore[arg-type]


@pytest.mark.parametrize(
    ("field", "value"),
    [
        ("kp", -1.0),
        ("kd", [1.0, -2.0, 3.0]),
        ("kp", [1.0, 2.0]),
        ("kd", float("nan")),
        ("input_scale", 0.0),
        ("input_scale", -100.0),
        ("error_gain", -1.0),
        ("training", "supervised"),
        ("training", None),
    ],
)
def test_bad_controller_parameters(field: str, value: object) -> None:
    with pytest.raises(ControllerConfigError) as info:
        PDBSNN(**{field: value})
    assert info.value.name == field
    assert repr(value) in str(info.value)


def test_error_gain_is_refused_with_feedback_training() -> None:
    with pytest.raises(ControllerConfigError) as info:
        PDBSNN(training="feedback", error_gain=10.0)
    assert info.value.name == "error_gain"


def test_n_networks_is_validated() -> None:
    for bad in (0, -1, 1.5, True):
        with pytest.raises(ControllerConfigError) as info:
            BSNN(n_networks=bad)  # type: ignore[arg-type]
        assert info.value.name == "n_networks"
    assert BSNN(n_networks=1).weights.shape == (1, KNOTS_PAPER.size + 1)


def test_two_knots_give_bernstein_polynomials() -> None:
    """The smallest knot vector: one interval, on which order K gives degree K-1 Bernstein."""
    x = np.linspace(0.0, 1.0, 11)
    a = bspline_basis(x, [0.0, 1.0], 4)
    bern = np.stack([(1 - x) ** 3, 3 * x * (1 - x) ** 2, 3 * x**2 * (1 - x), x**3], axis=1)
    np.testing.assert_allclose(a, bern, atol=1e-14)


# --------------------------------------------------------------------------------------
# The controller (Eq. 13)


def _states(rng: np.random.Generator, n: int) -> list[tuple[np.ndarray, ...]]:
    out = []
    for _ in range(n):
        q = rng.normal(0.0, 0.3, 3)
        q_d = q + rng.normal(0.0, 4e-3, 3)  # errors of a few mrad, some saturate x
        dq = rng.normal(0.0, 1.0, 3)
        dq_d = dq + rng.normal(0.0, 0.05, 3)
        out.append((q, dq, q_d, dq_d, rng.normal(0.0, 10.0, 3)))
    return out


@pytest.mark.parametrize("training", ["error", "feedback"])
@pytest.mark.parametrize("order", ORDERS)
def test_step_is_eq13_with_one_eq16_update(training: str, order: int) -> None:
    """Re-implement Eqs. 13-16 densely and compare, step by step."""
    kp, kd, scale = np.array([1045.0, 900.0, 1200.0]), 63.0, np.array([100.0, 50.0, 300.0])
    ctrl = PDBSNN(kp=kp, kd=kd, order=order, training=training, input_scale=scale)
    w = np.zeros((3, KNOTS_PAPER.size + order - 2))
    for k, (q, dq, q_d, dq_d, ddq_d) in enumerate(_states(np.random.default_rng(7), 60)):
        e, de = q_d - q, dq_d - dq
        x = np.clip(scale * e, LO, HI)
        a = bspline_basis(x, KNOTS_PAPER, order)
        sigma_hat = (a * w).sum(axis=1)  # Eq. 14, previous weights
        fb = kp * e + kd * de
        tau = ctrl.step(k * 1e-3, q, dq, q_d, dq_d, ddq_d)
        np.testing.assert_allclose(tau, fb + sigma_hat, rtol=1e-12, atol=1e-9)  # Eq. 13
        np.testing.assert_allclose(ctrl.terms["compensation"], sigma_hat, atol=1e-9)
        np.testing.assert_allclose(ctrl.terms["feedback"], fb, rtol=1e-14)
        sigma_tilde = 3.0 * e if training == "error" else fb  # default error_gain 3 N m/rad
        w = w + 0.53 * sigma_tilde[:, None] * a / (a * a).sum(axis=1)[:, None]  # Eq. 16
        np.testing.assert_allclose(ctrl.weights, w, rtol=1e-10, atol=1e-9)
    np.testing.assert_allclose(ctrl.network_input(np.array([1.0, -1.0, 1e-3])), [1.5, -1.5, 0.3])


@pytest.mark.parametrize("training", ["error", "feedback"])
def test_learning_at_a_fixed_input_is_a_discrete_integrator(training: str) -> None:
    """At a constant state, sigma_hat grows by gamma * sigma_tilde per step (docstring (b))."""
    ctrl = PDBSNN(training=training, error_gain=None)
    q, q_d = np.zeros(3), np.array([1e-3, -2e-3, 4e-3])
    dq, dq_d = np.zeros(3), np.array([0.01, 0.0, -0.02])
    sigma_tilde = 3.0 * q_d if training == "error" else 1045.0 * q_d + 63.0 * dq_d
    comp = []
    for k in range(6):
        ctrl.step(k * 1e-3, q, dq, q_d, dq_d, np.zeros(3))
        comp.append(ctrl.terms["compensation"])
    np.testing.assert_allclose(
        np.diff(comp, axis=0), 0.53 * np.tile(sigma_tilde, (5, 1)), rtol=1e-12
    )
    np.testing.assert_array_equal(comp[0], 0.0)  # the a-priori output of zero weights


def test_default_error_gain_is_a_well_damped_choice() -> None:
    """k_e = 3 N m/rad: with the default controller's own gains and period, the integral
    loop M s^3 + Kd s^2 + Kp s + gamma k_e / dt has no poorly damped pole (zeta > 0.85, or
    all poles real) for every joint inertia of the Delta (the diagonal of the paper's M(q)
    over the workspace, payload 0 to 1 kg), where k_e = Kp rings (zeta < 0.1) or is
    unstable."""
    from delta_pin.dynamics import PaperModel
    from delta_pin.robot.positions import inverse_kinematics
    from delta_pin.robot.sampling import sample_workspace
    from delta_pin.sim.runner import DEFAULT_CONTROL_DT as dt

    ctrl = PDBSNN()
    assert ctrl.error_gain.tolist() == [3.0, 3.0, 3.0]
    model = PaperModel()
    qs = [inverse_kinematics(x) for x in sample_workspace(50, seed=0)]
    masses = [model.mass_matrix(q, load)[i, i] for q in qs for load in (0.0, 1.0) for i in range(3)]
    for i in range(3):
        kp, kd = float(ctrl.kp[i]), float(ctrl.kd[i])
        for mass in (min(masses), float(np.median(masses)), max(masses)):
            for k_e, ok in ((float(ctrl.error_gain[i]), True), (kp, False)):
                roots = np.roots([mass, kd, kp, ctrl.gamma * k_e / dt])
                pair = roots[np.abs(roots.imag) > 1e-9]
                zeta = float((-pair.real / np.abs(pair)).min()) if pair.size else 1.0
                stable = bool((roots.real < 0).all())
                assert (stable and zeta > 0.85) is ok, (i, mass, k_e, zeta)
    assert ctrl.order == 3 and ctrl.gamma == 0.53 and ctrl.training == "error"
    assert ctrl.name == "pd-bsnn"
    assert "order=3" in repr(ctrl)


def test_runs_are_deterministic_and_reset_restores_the_start() -> None:
    states = _states(np.random.default_rng(3), 200)

    def run(ctrl: PDBSNN) -> np.ndarray:
        return np.array([ctrl.step(k * 1e-3, *s) for k, s in enumerate(states)])

    a, b = PDBSNN(), PDBSNN()
    first = run(a)
    np.testing.assert_array_equal(first, run(b))
    assert a.weights.any()
    a.reset()
    np.testing.assert_array_equal(a.weights, 0.0)
    np.testing.assert_array_equal(a.terms["compensation"], 0.0)
    np.testing.assert_array_equal(run(a), first)


def test_nan_state_raises_and_leaves_the_weights() -> None:
    ctrl = PDBSNN()
    z = np.zeros(3)
    ctrl.step(0.0, z, z, np.full(3, 1e-3), z, z)
    w = ctrl.weights
    bad = np.array([0.0, np.nan, 0.0])
    with pytest.raises(InvalidInputError) as info:
        ctrl.step(1e-3, z, bad, np.full(3, 1e-3), z, z)
    assert info.value.name == "dq"
    np.testing.assert_array_equal(ctrl.weights, w)


def _hold(ctrl: PD, seconds: float = 4.0, dt: float = 1e-3) -> np.ndarray:
    """Three decoupled joints, inertia m and constant load g, hold q_d; return e(t)."""
    m = np.array([0.05, 0.08, 0.12])  # [kg m^2]
    load = np.array([1.4, -0.9, 2.0])  # [N m], e.g. gravity
    sub = 10
    h = dt / sub
    q, dq = np.zeros(3), np.zeros(3)
    q_d, zero = np.array([0.2, -0.1, 0.3]), np.zeros(3)
    errors = []
    for k in range(int(round(seconds / dt))):
        tau = ctrl.step(k * dt, q, dq, q_d, zero, zero)
        for _ in range(sub):  # semi-implicit Euler at 10 kHz, torque held
            dq = dq + h * (tau - load) / m
            q = q + h * dq
        errors.append(q_d - q)
    return np.array(errors)


@pytest.mark.parametrize("training", ["error", "feedback"])
def test_pd_bsnn_removes_the_static_error_of_the_pd(training: str) -> None:
    e_pd = _hold(PD())
    np.testing.assert_allclose(e_pd[-1], np.array([1.4, -0.9, 2.0]) / 1045.0, rtol=1e-3)
    # the default error rule integrates with a time constant of about 0.66 s (docstring (b))
    e_nn = _hold(PDBSNN(training=training), seconds=12.0)
    assert np.isfinite(e_nn).all()
    assert (np.abs(e_nn[-1]) < 0.5 * np.abs(e_pd[-1])).all()
    # in fact it goes to zero, and the network holds the load
    assert (np.abs(e_nn[-500:]) < 1e-3 * np.abs(e_pd[-1])).all()


def test_pd_bsnn_learns_the_load_as_its_compensation() -> None:
    ctrl = PDBSNN()
    _hold(ctrl, seconds=12.0)
    np.testing.assert_allclose(ctrl.terms["compensation"], [1.4, -0.9, 2.0], rtol=1e-4)


def test_slow_learning_with_error_gain_one() -> None:
    """error_gain = 1: integral time constant Kp dt / (gamma k_e) ~ 2 s, still converging."""
    e_pd = _hold(PD(), seconds=3.0)
    e_nn = _hold(PDBSNN(error_gain=1.0), seconds=3.0)
    ratio = np.abs(e_nn[-1] / e_pd[-1])
    assert (ratio < 0.5).all() and (ratio > 0.05).all()


def test_the_pieces_are_computed_once_per_knots_and_order_and_are_read_only() -> None:
    from controllers import bspline

    lam = np.linspace(-1.0, 1.0, 11)
    first = bspline.pieces(lam, 3)
    assert bspline.pieces(lam.copy(), 3) is first  # the same knots: the same tables
    assert bspline.pieces(lam, 2) is not first
    for got, fresh in zip(first, bspline._pieces(lam, 3), strict=True):
        assert np.array_equal(got, fresh) and not got.flags.writeable
    with pytest.raises(ValueError):
        first[2][0, 0, 0] = 1.0
    for i in range(bspline._PIECES_KEPT + 5):  # bounded: the oldest go first
        bspline.pieces(np.linspace(0.0, 1.0 + i, 5), 2)
    assert len(bspline._PIECES) <= bspline._PIECES_KEPT
