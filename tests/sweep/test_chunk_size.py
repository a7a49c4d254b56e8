"""How many cases a sweep's batch chunk holds (:func:`delta_pin.sweep.driver.chunk_size`):
never more than asked, every worker a chunk, no bigger than four a worker need, and
chunks big enough for the lanes whenever the workers can all have one that big."""

from __future__ import annotations

from hypothesis import given
from hypothesis import strategies as st

from delta_pin.batch.lockstep import LANE_MIN
from delta_pin.sweep.driver import DEFAULT_CHUNK, chunk_size


@given(st.integers(1, 100_000), st.integers(1, 64), st.integers(1, 256))
def test_a_chunk_size_keeps_every_worker_busy(left: int, workers: int, chunk: int) -> None:
    size = chunk_size(left, workers, chunk)
    assert 1 <= size <= chunk
    n_chunks = -(-left // size)
    assert n_chunks >= min(workers, left)  # no worker left without a chunk
    # no bigger than four chunks a worker need, but for the lanes' floor
    assert size <= max(-(-left // (4 * workers)), LANE_MIN)
    if left // workers >= LANE_MIN and chunk >= LANE_MIN:  # the lanes when all get one
        assert size >= LANE_MIN


def test_the_example_sweep_runs_on_the_lanes() -> None:
    # 16 cases on 2 workers (--example small): two chunks of 8, not eight of 2
    assert chunk_size(16, 2) == LANE_MIN == 8
    assert chunk_size(1000, 2) == DEFAULT_CHUNK
    assert chunk_size(5, 4) == 1
