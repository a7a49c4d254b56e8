"""Hostile inputs against every public function of delta_pin.robot: huge, tiny and mixed
magnitudes, NaN and inf, wrong shapes and types, numpy scalar types. Each call returns finite
values or raises a DeltaError subclass: never a raw numpy or Pinocchio exception, never a
warning, never a hang (an alarm stops a call after CALL_LIMIT seconds)."""

from __future__ import annotations

import contextlib
import math
import signal
import tempfile
import warnings
from collections.abc import Callable, Iterator
from fractions import Fraction
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin
import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import array_shapes, arrays

import delta_pin
from delta_pin import kinematics as kin
from delta_pin.errors import DeltaError
from delta_pin.robot import closed_loop as cl
from delta_pin.robot.files import model_files
from delta_pin.robot.loads import payload_inertia, platform_wrench
from delta_pin.robot.mjcf import load_pinocchio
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
DM = DeltaModel.load()
Q_HOME = DM.assemble(np.zeros(3))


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


def _finite(value: Any, where: str = "result") -> None:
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
            _finite(v, f"{where}[{k!r}]")
    elif isinstance(value, (tuple, list)):
        for k, v in enumerate(value):
            _finite(v, f"{where}[{k}]")
    elif isinstance(value, pin.SE3):
        _finite(value.homogeneous, f"{where}.homogeneous")
    elif isinstance(value, pin.Inertia):
        _finite(np.asarray(value.matrix()), f"{where}.matrix()")
    elif isinstance(value, pin.StdVec_Force):
        for k, f in enumerate(value):
            _finite(np.asarray(f.vector), f"{where}[{k}]")
    elif isinstance(value, (pin.Model, DeltaModel)):
        model = value if isinstance(value, pin.Model) else value.model
        _finite([np.asarray(i.matrix()) for i in model.inertias], f"{where} inertias")
        _finite([p.homogeneous for p in model.jointPlacements], f"{where} placements")
    elif isinstance(value, pin.StdVec_RigidConstraintModel):
        _finite([c.joint1_placement.homogeneous for c in value], f"{where} placements")
    elif isinstance(value, delta_pin.robot.DeltaRobot):
        _finite(value.q0, f"{where}.q0")
        _finite([np.asarray(i.matrix()) for i in value.model.inertias], f"{where} inertias")
    elif isinstance(value, DeltaParameters):
        _finite(value.to_dict(), where)
        _finite((value.m_t, value.m_ra, value.I_aa, value.home_height, value.size), where)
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
    _finite(out)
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


def _log_uniform(lo: float, hi: float) -> st.SearchStrategy[float]:
    return st.floats(math.log(lo), math.log(hi)).map(math.exp)


@st.composite
def robots(draw: st.DrawFn) -> dict[str, float]:
    """Parameters anywhere in their bounds (log-uniform), most of them valid robots."""
    kw = {k: draw(_log_uniform(1e-3, 100.0)) for k in ("L", "Rb", "Rp")}
    kw["rod_spacing"] = draw(_log_uniform(2.1e-3, 100.0))
    reach = abs(kw["Rb"] + kw["L"] - kw["Rp"])
    kw["l"] = min(100.0, max(1e-3, reach * draw(st.floats(1.0, 20.0))))
    kw["rod_radius"] = max(1e-3, kw["rod_spacing"] * draw(st.floats(0.0, 0.49)))
    kw |= {k: draw(_log_uniform(1e-6, 1e4)) for k in ("m_p", "m_a", "m_fa")}
    kw["L_c"] = kw["L"] * draw(st.floats(1e-3, 1.0))
    kw["I_arm"] = kw["m_a"] * kw["L_c"] ** 2 * draw(_log_uniform(1.0, 1e3))
    kw["I_act"] = draw(st.one_of(st.just(0.0), _log_uniform(1e-9, 1e2)))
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
    _finite(kin.jacobian(np.zeros(3), p))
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


# --------------------------------------------------------------------- DeltaModel

full_q = st.one_of(st.just(Q_HOME), near(Q_HOME))
full_v = st.one_of(st.just(np.zeros(21)), near(DM.assemble_velocity(Q_HOME, [1.0, -2.0, 0.5])))


@SETTINGS
@given(q=full_q)
def test_model_functions_of_a_configuration(q: Any) -> None:
    for fn in (
        DM.joint_values,
        DM.actuated,
        DM.platform_pose,
        DM.closure_residual,
        DM.closure_jacobian,
        DM.passive_velocity_map,
        DM.check_closed,
    ):
        call(fn, q)


@SETTINGS
@given(q=full_q, v=full_v, dq=vectors(3), tolerance=scalars())
def test_model_functions_of_a_state(q: Any, v: Any, dq: Any, tolerance: Any) -> None:
    call(DM.closure_drift, q, v)
    call(DM.actuated_velocity, v)
    call(DM.assemble_velocity, q, dq)
    call(DM.check_closed, Q_HOME, tolerance)


@SETTINGS
@given(q=joint_angles, x=positions, joint=st.one_of(scalars(), st.text(), st.lists(st.text())))
def test_assembly(q: Any, x: Any, joint: Any) -> None:
    call(DM.assemble, q)
    call(DM.assemble_from_position, x)
    call(DM.q_index, joint)


def _inertia(mass: float, com: list[float], diagonal: list[float]) -> pin.Inertia | None:
    """A pin.Inertia Pinocchio accepts to build (it refuses some non-positive ones itself)."""
    try:
        return pin.Inertia(mass, np.array(com), np.diag(diagonal))
    except RuntimeError:
        return None


payloads = st.one_of(
    st.none(),
    scalars(),
    st.floats(0.0, 1e4),
    st.builds(
        _inertia,
        finite_floats(),
        st.lists(finite_floats(), min_size=3, max_size=3),
        st.lists(finite_floats(), min_size=3, max_size=3),
    ),
    st.builds(delta_pin.Payload, st.floats(0.0, 1e308)),
)


@SETTINGS
@given(q=joint_angles, dq=vectors(3), ddq=vectors(3), payload=payloads, force=vectors(6))
def test_inverse_dynamics_and_statics(q: Any, dq: Any, ddq: Any, payload: Any, force: Any) -> None:
    call(DM.inverse_dynamics, q, dq, ddq)
    call(DM.inverse_dynamics, Q_WORK[1], [0.5, -1.0, 2.0], [1.0, 2.0, 3.0], payload)
    call(DM.statics, q, None, force)
    call(DM.statics, Q_WORK[2], payload, force)


@SETTINGS
@given(payload=payloads, force=vectors(6))
def test_payloads_and_wrenches(payload: Any, force: Any) -> None:
    call(payload_inertia, payload)
    call(platform_wrench, DM.model, DM.data, Q_HOME, DM.platform_joint, force)


# ------------------------------------------------------------ closed-loop functions

actuated = st.one_of(
    st.just(DM.motor_v),
    st.lists(st.integers(-30, 30), max_size=4),
    st.lists(scalars(), max_size=3),
    scalars(),
)


@SETTINGS
@given(q=full_q, v=full_v, a=near(np.zeros(21)), va=vectors(3), act=actuated, tol=scalars())
def test_closed_loop_functions(q: Any, v: Any, a: Any, va: Any, act: Any, tol: Any) -> None:
    m, d = DM.model, DM.data
    cms, cds = DM.constraint_models, DM.create_constraint_datas()
    call(cl.constraint_jacobian, m, d, cms, cds, q)
    call(cl.constraint_drift, m, d, cms, q, v)
    call(cl.closed_loop_velocity, m, d, cms, cds, q, va, act)
    call(cl.closed_loop_acceleration, m, d, cms, cds, q, v, va, act)
    call(cl.constrained_inverse_dynamics, m, d, cms, cds, q, v, a, act)
    call(cl.constrained_inverse_dynamics, m, d, cms, cds, Q_HOME, v, a, DM.motor_v, None, tol)


# ------------------------------------------------------------------ description files

FILES = model_files()
SHIPPED = {kind: FILES[kind].read_bytes() for kind in ("urdf", "yaml", "srdf", "mjcf")}
_SCRATCH = Path(tempfile.mkdtemp(prefix="delta-pin-hostile-"))

json_like = st.recursive(
    st.one_of(st.none(), st.booleans(), finite_floats(), st.text(max_size=8)),
    lambda inner: st.one_of(
        st.lists(inner, max_size=4), st.dictionaries(st.text(max_size=8), inner, max_size=4)
    ),
    max_leaves=20,
)


@st.composite
def mutated(draw: st.DrawFn, kind: str) -> bytes:
    """The shipped file cut, spliced, overwritten or replaced by noise (or, for the YAML,
    by another document with the expected keys)."""
    data = bytearray(SHIPPED[kind])
    n = len(data)
    op = draw(st.sampled_from(["cut", "splice", "overwrite", "noise", "document"]))
    if op == "cut":
        return bytes(data[: draw(st.integers(0, n))])
    if op == "splice":
        at = draw(st.integers(0, n))
        return bytes(data[:at] + draw(st.binary(max_size=64)) + data[at:])
    if op == "overwrite":
        for at, byte in draw(st.lists(st.tuples(st.integers(0, n - 1), st.integers(0, 255)))):
            data[at] = byte
        return bytes(data)
    if op == "noise" or kind != "yaml":
        return draw(st.binary(max_size=512))
    keys = st.sampled_from(["closed_loop", "type", "name_mot", "rotor_inertia", "other"])
    doc = draw(st.dictionaries(keys, json_like, max_size=5))
    return yaml.safe_dump(doc).encode()


@settings(SETTINGS, max_examples=40)
@given(kind=st.sampled_from(sorted(SHIPPED)), data=st.data())
def test_description_files(kind: str, data: st.DataObject) -> None:
    """Damaged description files are a ModelFileError (or another DeltaError), never a raw
    exception or a crash of Pinocchio's parsers; what loads has finite numbers."""
    path = _SCRATCH / f"delta.{'xml' if kind == 'mjcf' else kind}"
    path.write_bytes(data.draw(mutated(kind)))
    if kind == "mjcf":
        call(load_pinocchio, path)
    elif kind == "srdf":
        call(DeltaModel.from_files, FILES["urdf"], FILES["yaml"], None, "distributed", path)
    elif kind == "yaml":
        call(DeltaModel.from_files, FILES["urdf"], path)
    else:
        call(DeltaModel.from_files, path, FILES["yaml"])
