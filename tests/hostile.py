"""What the hostile-input tests of delta_pin.robot share: ``call`` (finite values or a
DeltaError: never a raw numpy or Pinocchio exception, never a warning, never a hang: an alarm
stops a call after CALL_LIMIT seconds) and the strategies of hostile inputs (huge, tiny and
mixed magnitudes, NaN and inf, wrong shapes and types, numpy scalar types)."""

from __future__ import annotations

import contextlib
import math
import signal
import warnings
from collections.abc import Callable, Iterator
from fractions import Fraction
from typing import Any

import numpy as np
import pinocchio as pin
from hypothesis import HealthCheck, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import array_shapes, arrays

import delta_pin
from delta_pin import kinematics as kin
from delta_pin.errors import DeltaError
from delta_pin.robot.model import DeltaModel
from delta_pin.robot.parameters import DeltaParameters

#: Seconds a single call may take before the test fails as a hang.
CALL_LIMIT = 30.0
SETTINGS = settings(
    max_examples=150,
    deadline=None,  # the alarm below bounds each call; hypothesis' clock is noisy here
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture],
)

P = DeltaParameters.paper()


# ----------------------------------------------------------------------- the checks


@contextlib.contextmanager
def _alarm(seconds: float) -> Iterator[None]:
    def hang(*_: object) -> None:
        raise TimeoutError(f"the call took more than {seconds} s")

    old = signal.signal(signal.SIGALRM, hang)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0.0)
        signal.signal(signal.SIGALRM, old)


def assert_finite(value: Any, where: str = "result") -> None:
    """Every number in ``value`` (arrays, tuples, dicts, Pinocchio objects) is finite."""
    if value is None or isinstance(value, (bool, np.bool_, str)):
        return
    if isinstance(value, (int, float, np.number)):
        assert math.isfinite(float(value)), f"{where} = {value!r}"
    elif isinstance(value, np.ndarray):
        if value.dtype.kind in "biuf":
            assert np.isfinite(value).all(), f"{where} has non-finite entries: {value}"
    elif isinstance(value, dict):
        for k, v in value.items():
            assert_finite(v, f"{where}[{k!r}]")
    elif isinstance(value, (tuple, list)):
        for k, v in enumerate(value):
            assert_finite(v, f"{where}[{k}]")
    elif isinstance(value, pin.SE3):
        assert_finite(value.homogeneous, f"{where}.homogeneous")
    elif isinstance(value, pin.Inertia):
        assert_finite(np.asarray(value.matrix()), f"{where}.matrix()")
    elif isinstance(value, pin.StdVec_Force):
        for k, f in enumerate(value):
            assert_finite(np.asarray(f.vector), f"{where}[{k}]")
    elif isinstance(value, (pin.Model, DeltaModel)):
        model = value if isinstance(value, pin.Model) else value.model
        assert_finite([np.asarray(i.matrix()) for i in model.inertias], f"{where} inertias")
        assert_finite([p.homogeneous for p in model.jointPlacements], f"{where} placements")
    elif isinstance(value, pin.StdVec_RigidConstraintModel):
        assert_finite([c.joint1_placement.homogeneous for c in value], f"{where} placements")
    elif isinstance(value, delta_pin.robot.DeltaRobot):
        assert_finite(value.q0, f"{where}.q0")
        assert_finite([np.asarray(i.matrix()) for i in value.model.inertias], f"{where} inertias")
    elif isinstance(value, DeltaParameters):
        assert_finite(value.to_dict(), where)
        assert_finite((value.m_t, value.m_ra, value.I_aa, value.home_height, value.size), where)
    else:  # pragma: no cover - a new kind of result: say so
        raise AssertionError(f"{where}: cannot check a {type(value).__name__}")


def call(fn: Callable[..., Any], *args: Any, **kwargs: Any) -> Any:
    """``fn(*args, **kwargs)``: finite values, or None when it raised a DeltaError. Any other
    exception, any warning, or a call longer than CALL_LIMIT fails the test."""
    with _alarm(CALL_LIMIT), warnings.catch_warnings():
        warnings.simplefilter("error")
        try:
            out = fn(*args, **kwargs)
        except DeltaError as exc:
            assert str(exc), "an error without a message"
            return None
    assert_finite(out)
    return out


# ------------------------------------------------------------------------ strategies

EXTREMES = [
    1e308,
    -1e308,
    1.7976931348623157e308,
    5e-324,
    -5e-324,
    1e-300,
    1e154,
    -1e154,
    1e20,
    -0.0,
    math.nan,
    math.inf,
    -math.inf,
]


def scalars() -> st.SearchStrategy[Any]:
    """Anything a user might pass as one number, and some things they should not."""
    return st.one_of(
        st.floats(),
        st.sampled_from(EXTREMES),
        st.floats(-2.0, 2.0),
        st.integers(-(10**400), 10**400),
        st.floats(width=32).map(np.float32),
        st.floats(width=16).map(np.float16),
        st.integers(-(2**63), 2**63 - 1).map(np.int64),
        st.integers(0, 255).map(np.uint8),
        st.fractions(),
        st.just(Fraction(10**400, 3)),
        st.booleans(),
        st.complex_numbers(),
        st.text(max_size=3),
        st.none(),
    )


def log_uniform(lo: float, hi: float) -> st.SearchStrategy[float]:
    """Floats spread evenly in log between lo and hi, clipped to [lo, hi] (exp(log(100)) is
    100.00000000000004, which a bound of 100 rightly refuses)."""
    return st.floats(math.log(lo), math.log(hi)).map(lambda v: min(hi, max(lo, math.exp(v))))


def finite_floats() -> st.SearchStrategy[float]:
    """Finite floats of every magnitude, with a bias to the robot's own scale."""
    return st.one_of(
        st.floats(allow_nan=False, allow_infinity=False),
        st.floats(-2.0, 2.0),
        st.sampled_from([v for v in EXTREMES if math.isfinite(v)]),
    )


def vectors(size: int = 3) -> st.SearchStrategy[Any]:
    """One or a batch of vectors of ``size``: finite (any magnitude, mixed), hostile entries,
    wrong shapes, ragged lists, numpy arrays of every dtype, scalars."""
    dtypes = st.sampled_from([np.float64, np.float32, np.int64, np.uint8, np.bool_, np.complex128])
    return st.one_of(
        st.lists(finite_floats(), min_size=size, max_size=size),
        st.lists(finite_floats(), min_size=size, max_size=size).map(np.array),
        st.lists(scalars(), min_size=size, max_size=size),
        arrays(np.float64, st.tuples(st.integers(1, 4), st.just(size)), elements=finite_floats()),
        arrays(dtypes, array_shapes(min_dims=0, max_dims=3, max_side=size + 1)),
        st.lists(st.lists(finite_floats(), max_size=size + 1), max_size=3),
        st.lists(scalars(), max_size=size + 2),
        scalars(),
    )


def near(base: np.ndarray) -> st.SearchStrategy[Any]:
    """``base`` with some entries replaced by hostile finite numbers, or hostile vectors."""
    n = base.size

    def perturb(changes: list[tuple[int, float]]) -> np.ndarray:
        out = base.copy()
        for k, v in changes:
            out[k % n] = v
        return out

    return st.one_of(
        st.lists(st.tuples(st.integers(0, n - 1), finite_floats()), max_size=4).map(perturb),
        vectors(n),
    )


Q_WORK = kin.inverse_kinematics(kin.sample_workspace(8, seed=3))
joint_angles = st.one_of(st.sampled_from(list(Q_WORK)), near(Q_WORK[0]))
positions = st.one_of(st.sampled_from(list(kin.sample_workspace(8, seed=4))), vectors(3))
