"""The engine's process-wide stores: bounded, least recently used first out, keyed so that
equal options share an entry and different ones never do."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from delta_pin.batch.store import Bounded


@given(st.lists(st.integers(0, 9), max_size=60), st.integers(1, 5))
def test_a_bounded_store_is_an_lru_map(keys: list[int], size: int) -> None:
    """Against a plain list model of least-recently-used: the same values, the same
    survivors, never more than ``size``, and a value built only when missing."""
    store: Bounded[int] = Bounded(size)
    model: list[int] = []
    builds = 0
    for k in keys:

        def build(k: int = k) -> int:
            nonlocal builds
            builds += 1
            return 10 * k

        expect_build = k not in model
        before = builds
        assert store.get(k, build) == 10 * k
        assert (builds - before == 1) == expect_build
        if k in model:
            model.remove(k)
        model.append(k)
        del model[:-size]
        assert len(store) == len(model) <= size


def test_controller_keys_tell_arrays_apart_that_print_alike() -> None:
    """Two knot arrays of 2000 values that differ in one middle element print the same
    (numpy elides) but are two controllers."""
    from delta_pin.batch.engine import _value_key

    a = np.linspace(-1.5, 1.5, 2000)
    b = a.copy()
    b[1000] += 1e-9
    assert repr(a) == repr(b)
    assert _value_key({"knots": a}) != _value_key({"knots": b})
    assert _value_key({"knots": a, "order": 3}) == _value_key({"order": 3, "knots": a.copy()})
    assert _value_key([1, 2]) != _value_key((1, 2)) and _value_key(1) != _value_key(1.0)


def test_a_second_batch_call_reuses_the_robot_and_gives_the_same_bits() -> None:
    """The robot arrays, the default cycle and the reference are built once a process;
    a second call gives the same recorded signals to the bit."""
    from delta_pin.batch import engine
    from delta_pin.sim.config import RunConfig

    cfg = [RunConfig(plant="full", controller="pd", scenario=2, duration_s=0.2)]
    first = engine.run_batch(cfg)[0].result
    sizes = (len(engine._ROBOTS), len(engine._CYCLES), len(engine._REFS))
    second = engine.run_batch(cfg)[0].result
    assert (len(engine._ROBOTS), len(engine._CYCLES), len(engine._REFS)) == sizes
    assert first is not None and second is not None
    assert first.q.tobytes() == second.q.tobytes() and first.tau.tobytes() == second.tau.tobytes()


def test_every_kernel_s_cache_name_carries_the_sources_digest(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """numba keys a cached function on its own file: the compiled copies' names carry a
    digest of every source module, so an edit of control.py misses run_loop's cache too."""
    from delta_pin.batch import control, kernels

    assert kernels.run_loop.py_func.__qualname__ == f"run_loop_{kernels._DIGEST}"
    assert kernels._sources_digest() == kernels._DIGEST
    edited = tmp_path / "control.py"
    edited.write_bytes(Path(control.__file__).read_bytes() + b"\n# edited\n")
    monkeypatch.setattr(control, "__file__", str(edited))
    assert kernels._sources_digest() != kernels._DIGEST


@given(
    st.sampled_from([0.0, 1e-6, 3e-4, 0.9]),
    st.sampled_from([0.0, 2e-5, 1.3]),
    st.integers(0, 2**31),
    st.integers(1, 300),
)
def test_the_batch_draws_the_encoder_s_own_noise(sq: float, sv: float, seed: int, n: int) -> None:
    """The noise the batch draws at once is the noise :class:`Encoder` adds reading by
    reading (angles, then velocities), to the bit: an Encoder with no quantisation reading a
    zero state returns its noise."""
    from delta_pin.batch.engine import _noise
    from delta_pin.dynamics import Encoder
    from delta_pin.sim.config import RunConfig

    config = RunConfig(encoder_noise_rad=sq, encoder_velocity_noise_rad_s=sv, encoder_seed=seed)
    got = _noise(config, n)
    if sq == 0.0 and sv == 0.0:
        assert got is None
        return
    assert got is not None
    enc = Encoder(None, sq, sv, seed=config.encoder_seed_used)
    zero = np.zeros(3)
    for k in range(n):
        qm, dqm = enc(zero, zero)
        assert qm.tobytes() == got[0][k].tobytes() and dqm.tobytes() == got[1][k].tobytes()


def test_one_geometry_many_payload_flags_share_a_reference_with_their_own_flags() -> None:
    """Random payload schedules give each seed its own payload flags on the same path: the
    batch samples the path once, and each case's reference is what precompute gives for its
    own cycle, to the bit."""
    from delta_pin.batch.engine import _Cache
    from delta_pin.robot import DeltaParameters
    from delta_pin.sim.config import RunConfig

    cache, params = _Cache(), DeltaParameters.paper()
    refs = []
    for seed in range(6):
        config = RunConfig(scenario=2, payload_schedule="random", payload_seed=seed)
        traj, _ = cache.cycle(config, cache.default_cycle(params), params)
        ref = cache.reference(traj, 1e-3, None)
        fresh = traj.precompute(1e-3, None)
        for name in ("t", "x", "dx", "ddx", "q", "dq", "ddq", "payload"):
            assert getattr(ref, name).tobytes() == getattr(fresh, name).tobytes(), name
        refs.append(ref)
    assert len({r.payload.tobytes() for r in refs}) > 1  # the seeds differ
    assert all(r.q is refs[0].q for r in refs)  # one sampled path
