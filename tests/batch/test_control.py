"""The batch engine's controllers equal the objects of :mod:`controllers` to the last bit,
as plain Python and compiled by numba: PD, PID (with and without its clamp) and PD + BSNN
of every order with both training rules and its input scale, over random error sequences
that reach past the control points."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

import controllers
from delta_pin.batch import control
from delta_pin.dynamics import PaperModel
from delta_pin.errors import InvalidParameterError

numba = pytest.importorskip("numba")

_COMPILED: dict[str, Any] = {}


def compiled(name: str) -> Any:
    """The numba build of ``control.<name>`` (helpers compiled first, as the batch does)."""
    if not _COMPILED:
        import types

        space: dict[str, Any] = dict(vars(control))
        for helper in control.HELPERS:
            f = getattr(control, helper)
            g = types.FunctionType(f.__code__, space, f.__name__)
            space[helper] = _COMPILED[helper] = numba.njit(g)
    return _COMPILED[name]


def sequence(seed: int, n: int = 400, big: float = 0.05) -> list[tuple[np.ndarray, ...]]:
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(n):
        q, dq = rng.normal(0.3, 0.2, 3), rng.normal(0.0, 1.0, 3)
        e, de = rng.normal(0.0, big, 3), rng.normal(0.0, 0.5, 3)
        out.append((q, dq, q + e, dq + de, rng.normal(0.0, 1.0, 3)))
    return out


def run_kernel(ctrl: Any, seq: list[tuple[np.ndarray, ...]], jit: bool) -> np.ndarray:
    arr = control.controller_arrays(ctrl)
    state = arr.state.copy()
    fn = {control.PD: "pd_torque", control.PID: "pid_torque", control.PD_BSNN: "pdbsnn_torque"}
    f = compiled(fn[arr.kind]) if jit else getattr(control, fn[arr.kind])
    out, terms, taus = np.empty(3), np.zeros((2, 3)), []
    for q, dq, qd, dqd, _ in seq:
        e, de = qd - q, dqd - dq
        if arr.kind == control.PD:
            f(e, de, arr.gains, out, terms)
        elif arr.kind == control.PID:
            assert f(e, de, arr.gains, state, out, terms)
        else:
            assert f(e, de, arr.gains, state, arr.knots, arr.start, arr.inv_h, arr.coef,
                     arr.active, out, terms)  # fmt: skip
        taus.append(np.concatenate([out, terms.ravel()]))
    return np.array(taus)


def run_reference_terms(ctrl: Any, seq: list[tuple[np.ndarray, ...]]) -> np.ndarray:
    ctrl.reset()
    rows = []
    for k, s in enumerate(seq):
        tau = ctrl.step(k * 1e-3, *s)
        names = ctrl.term_names
        second = ctrl.terms[names[1]] if len(names) > 1 else np.zeros(3)
        rows.append(np.concatenate([tau, ctrl.terms[names[0]], second]))
    return np.array(rows)


CASES = [
    ("pd", {}),
    ("pd", {"kp": [900.0, 1045.0, 1200.0], "kd": 40.0}),
    ("pid", {}),
    ("pid", {"integral_limit": None, "ki": [1.0e4, 2.0e3, 5.0e2]}),
    ("pid", {"integral_limit": 0.01}),
    *[
        ("pd-bsnn", {"order": k, "training": t})
        for k in (1, 2, 3, 4)
        for t in ("error", "feedback")
    ],
    ("pd-bsnn", {"input_scale": [10.0, 300.0, 1000.0], "gamma": 1.7, "error_gain": 50.0}),
    ("pd-bsnn", {"knots": [-2.0, -0.5, 0.0, 0.1, 3.0], "order": 3}),
]


@pytest.mark.parametrize("jit", [False, True], ids=["python", "numba"])
@pytest.mark.parametrize(("name", "options"), CASES, ids=[f"{n}-{o}" for n, o in CASES])
def test_the_kernel_equals_the_controller_to_the_bit(
    name: str, options: dict[str, Any], jit: bool
) -> None:
    ctrl = controllers.make_controller(name, **options)
    for seed, big in ((0, 0.002), (1, 0.05), (2, 0.5)):  # inside, across and past the knots
        seq = sequence(seed, big=big)
        ref = run_reference_terms(ctrl, seq)
        got = run_kernel(ctrl, seq, jit)
        if name == "pd":
            got[:, 6:] = 0.0  # PD has one term
        assert ref.tobytes() == got.tobytes(), (name, options, seed)


def test_a_non_finite_feedback_leaves_the_weights_untouched() -> None:
    ctrl = controllers.make_controller("pd-bsnn")
    arr = control.controller_arrays(ctrl)
    w = arr.state.copy()
    out, sigma = np.empty(3), np.zeros((2, 3))
    e = np.array([np.nan, 0.0, 0.0])
    for f in (control.pdbsnn_torque, compiled("pdbsnn_torque")):
        ok = f(e, np.zeros(3), arr.gains, w, arr.knots, arr.start, arr.inv_h, arr.coef,
               arr.active, out, sigma)  # fmt: skip
        assert not ok and (w == 0.0).all()


def test_other_controllers_are_refused_by_name() -> None:
    class Model(PaperModel):
        pass

    with pytest.raises(InvalidParameterError, match="PaperModel or a FullModel"):
        control.controller_arrays(controllers.make_controller("pd-gravity", Model()))

    class Mine:
        name = "pd"

    with pytest.raises(InvalidParameterError):
        control.controller_arrays(Mine())


def test_the_network_tables_are_writable_copies_of_the_shared_pieces() -> None:
    """controllers.bspline.pieces shares read-only tables between networks; the batch gets
    writable copies (numba types a read-only array apart: every PD + BSNN case would compile
    its own run_loop), equal to them."""
    from controllers.bspline import pieces

    ctrl = controllers.make_controller("pd-bsnn")
    arr = control.controller_arrays(ctrl)
    st, ih, _, act = pieces(ctrl.network.knots, ctrl.network.order)
    for got, shared in ((arr.start, st), (arr.inv_h, ih), (arr.active, act)):
        assert got.flags.writeable and got.flags.c_contiguous and got is not shared
        assert np.array_equal(got, shared)
    assert arr.coef.flags.writeable and arr.knots.flags.writeable


@given(
    st.lists(st.floats(-1e3, 1e3, allow_nan=False), max_size=12),
    st.one_of(st.floats(allow_nan=True), st.sampled_from([0.0, -0.0, 1.0, -1.0])),
)
def test_the_knot_search_is_numpy_s_searchsorted_right(knots: list[float], x: float) -> None:
    """The BSNN's piece index: the entries <= x of the ascending knots (repeated ones, an
    empty table, an x on a knot, +-inf and NaN included), plain and compiled, equal to
    ``np.searchsorted(knots, x, side="right")``."""
    a = np.sort(np.array(knots, dtype=np.float64))
    for probe in [x, *a[:3]]:
        want = int(np.searchsorted(a, probe, side="right"))
        assert control._bisect_right(a, probe) == want
        assert compiled("_bisect_right")(a, probe) == want
