"""The compiled loop's threads in a sweep's workers: the local pool shares the CPUs out over
its workers (numba's default, every CPU in every worker, oversubscribes them), a chunk runs
with that count and leaves numba's setting as it found it, and the rows do not depend on it."""

from __future__ import annotations

from typing import Any

import pytest

from delta_pin.pool import default_workers
from delta_pin.sweep import VOLATILE_COLUMNS, parse_spec, plan_cases
from delta_pin.sweep.driver import threads_per_worker
from delta_pin.sweep.engines import LocalEngine
from delta_pin.sweep.worker import Chunk, run_chunk

numba = pytest.importorskip("numba")


def test_the_pool_shares_the_cpus_out_over_its_workers() -> None:
    cpus = default_workers()
    assert threads_per_worker(LocalEngine(1)) == cpus
    assert threads_per_worker(LocalEngine(cpus)) == 1
    assert threads_per_worker(LocalEngine(4 * cpus)) == 1  # never none


def test_a_chunk_runs_with_its_threads_and_restores_numbas(monkeypatch: pytest.MonkeyPatch) -> None:
    import delta_pin.batch.engine as engine

    spec = parse_spec(
        {
            "base": {"scenario": 2, "duration_s": 0.2, "encoder.noise_rad": 1e-5},
            "grid": {"plant": ["simplified", "full"], "controller": ["pd", "pd-bsnn"]},
        }
    )
    chunk = Chunk(tuple(plan_cases(spec).cases()))
    seen: list[int] = []
    real = engine.run_batch

    def watched(*args: Any, **kwargs: Any) -> Any:
        seen.append(numba.get_num_threads())
        return real(*args, **kwargs)

    monkeypatch.setattr(engine, "run_batch", watched)
    before = numba.get_num_threads()
    one = run_chunk(chunk, None, 1)
    assert numba.get_num_threads() == before
    default = run_chunk(chunk, None, None)
    assert seen == [1, before]

    def stable(rows: list[dict[str, Any]]) -> list[dict[str, Any]]:
        return [{k: v for k, v in r.items() if k not in VOLATILE_COLUMNS} for r in rows]

    assert stable(one) == stable(default)
    assert {r["engine"] for r in one} == {"batch"} and {r["status"] for r in one} == {"ok"}
