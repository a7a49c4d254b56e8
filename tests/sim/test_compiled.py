"""The runner's compiled control instant (delta_pin.sim.compiled, .fast_loop) gives the runs
of its own loop to the last bit: PD, PID and PD + BSNN (both training rules, two orders) on
both plants, with an encoder, sparse recording, payload changes and every stop (tracking
error, torque overflow); the controller object ends as its own steps leave it; the kernel's
plain-Python twin equals its build."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

import controllers as ctl
from delta_pin.batch.control import controller_arrays
from delta_pin.dynamics import Encoder
from delta_pin.dynamics.registry import make_plant
from delta_pin.errors import SimulationDivergedError
from delta_pin.sim import compiled
from delta_pin.sim.runner import run_closed_loop
from delta_pin.trajectory.cycle import default_cycle

pytest.importorskip("numba")

TRAJ = default_cycle()
FIELDS = ("t", "q", "q_true", "dq", "x", "tau", "payload", "t_config", "q_config")


class Delegate:
    """The same controller object behind another type: the runner's own (Python) loop."""

    def __init__(self, inner: Any) -> None:
        self.inner, self.name = inner, inner.name

    def reset(self) -> None:
        self.inner.reset()

    def step(self, *args: Any) -> Any:
        return self.inner.step(*args)

    @property
    def terms(self) -> Any:
        return self.inner.terms


def _state(c: Any) -> list[np.ndarray]:
    out = [np.asarray(v) for v in c.terms.values()] + [np.array(list(c.terms))]
    if isinstance(c, ctl.PID):
        out.append(c.integral)
    if isinstance(c, ctl.PDBSNN):
        out.append(c.weights)
    return out


def _run(plant_kind: str, name: str, opts: dict[str, Any], wrap: bool, **kw: Any) -> Any:
    plant = make_plant(plant_kind, dt=1e-3, **kw.pop("plant", {}))
    c = ctl.make_controller(name, dt=1e-3, **opts)
    assert (compiled.compiled_controller(c) is None) is False
    args = (plant, Delegate(c) if wrap else c, TRAJ, kw.pop("scenario", 2), 1e-3)
    try:
        res = run_closed_loop(*args, duration=kw.pop("duration", 0.4), **kw)
    except SimulationDivergedError as exc:
        res = exc.partial
        res.stop = exc.reason
    return res, c, plant


def _same(a: Any, b: Any) -> None:
    ra, ca, pa = a
    rb, cb, pb = b
    for f in FIELDS:
        x, y = getattr(ra, f), getattr(rb, f)
        assert (x is None and y is None) or np.array_equal(x, y, equal_nan=True), f
    assert list(ra.terms) == list(rb.terms)
    for key in ra.terms:
        assert np.array_equal(ra.terms[key], rb.terms[key]), key
    assert ra.complete == rb.complete and ra.failure == rb.failure
    assert getattr(ra, "stop", None) == getattr(rb, "stop", None)
    for x, y in zip(_state(ca), _state(cb), strict=True):
        assert np.array_equal(x, y)
    assert np.array_equal(pa.q if hasattr(pa, "q") else pa.measure()[0],
                          pb.q if hasattr(pb, "q") else pb.measure()[0])  # fmt: skip
    assert pa.time == pb.time


CASES = [
    ("full", "pd-bsnn", {}),
    ("full", "pd", {}),
    ("full", "pid", {"integral_limit": 0.5}),
    ("simplified", "pd-bsnn", {"training": "feedback", "order": 2}),
    ("simplified", "pd-bsnn", {"order": 4, "input_scale": [50.0, 100.0, 200.0]}),
    ("simplified", "pid", {}),
]


@pytest.mark.parametrize(("plant", "name", "opts"), CASES)
def test_the_compiled_instant_gives_the_runners_own_run(
    plant: str, name: str, opts: dict[str, Any]
) -> None:
    _same(_run(plant, name, opts, False), _run(plant, name, opts, True))


def test_with_an_encoder_and_sparse_recording() -> None:
    enc = {"encoder": Encoder(resolution=2e-5, noise=1e-5, velocity_noise=1e-3, seed=4)}
    for kind in ("simplified", "full"):
        kw = {"plant": enc, "record_every": 3, "config_every": 7}
        if kind == "simplified":
            del kw["config_every"]
        a = _run(kind, "pd-bsnn", {}, False, **dict(kw, plant=dict(enc)))
        enc["encoder"] = Encoder(resolution=2e-5, noise=1e-5, velocity_noise=1e-3, seed=4)
        b = _run(kind, "pd-bsnn", {}, True, **dict(kw, plant=dict(enc)))
        _same(a, b)


@pytest.mark.parametrize(
    ("name", "opts", "kw"),
    [
        ("pd-bsnn", {}, {"max_error": 2e-5}),  # the tracking check stops it
        ("pd", {"kp": 1e200, "kd": 1e200}, {}),  # the torque's square overflows
        ("pid", {}, {"max_error": 1e-30}),  # e = 0 at t = 0, then it stops
    ],
)
def test_every_stop_is_the_runners_own(name: str, opts: dict[str, Any], kw: dict[str, Any]) -> None:
    a = _run("simplified", name, opts, False, **dict(kw))
    with np.errstate(over="ignore"):  # the runner's own loop squares the torque in numpy
        b = _run("simplified", name, opts, True, **dict(kw))
    assert not a[0].complete
    _same(a, b)


def test_the_twin_equals_its_build_and_a_refused_input_touches_nothing() -> None:
    built = compiled.kernels()
    rng = np.random.default_rng(11)
    n = 300
    ref_q, ref_dq = rng.normal(0.3, 0.2, (n, 3)), rng.normal(0.0, 1.0, (n, 3))
    for name in ("pd", "pid", "pd-bsnn"):
        outs = []
        for f in (compiled.control_instant, built.control_instant):
            arr = controller_arrays(ctl.make_controller(name, dt=1e-3))
            state = arr.state.copy()
            rec, rec_terms = np.zeros((4, n, 3)), np.zeros((2, n, 3))
            terms = np.zeros((2, 3))
            for k in range(n):
                q = ref_q[k] + np.sin(k + np.arange(3)) * 0.02  # the same inputs for both
                dq = ref_dq[k] + np.cos(k + np.arange(3))
                tau = np.empty(3)
                st = f(arr.kind, k, k, q, dq, q, ref_q, ref_dq, 1.0, arr.gains, state,
                       arr.knots, arr.start, arr.inv_h, arr.coef, arr.active, tau, terms,
                       rec, rec_terms)  # fmt: skip
                assert st == compiled.OK
            before = state.copy()
            bad = np.array([0.0, np.nan, 0.0])
            st = f(arr.kind, 0, 0, ref_q[0], bad, ref_q[0], ref_q, ref_dq, 1.0, arr.gains,
                   state, arr.knots, arr.start, arr.inv_h, arr.coef, arr.active, np.empty(3),
                   terms, rec, rec_terms)  # fmt: skip
            # PD + BSNN refuses a non-finite PD torque; PD and PID (e = 0: I unchanged) give it
            refused = compiled.REFUSED if name == "pd-bsnn" else compiled.TORQUE_DIVERGED
            assert st == refused
            assert np.array_equal(state, before)
            outs.append((rec, rec_terms, state))
        for x, y in zip(*outs, strict=True):
            assert np.array_equal(x, y)


def test_a_stop_on_the_full_plant_is_the_runners_own() -> None:
    """The full plant's own instant (the motor state gathered, the platform recorded in the
    compiled call) stops where the runner's loop stops, with the same partial result."""
    a = _run("full", "pd-bsnn", {}, False, max_error=2e-3, record_every=2)
    b = _run("full", "pd-bsnn", {}, True, max_error=2e-3, record_every=2)
    assert not a[0].complete and len(a[0].t) > 10, len(a[0].t)
    _same(a, b)
