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
