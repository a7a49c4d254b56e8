"""Where the reproduce job's runs and figures run: in this process (``workers=1``) or on a
spawn-started process pool.

A job is a top-level function and picklable arguments; workers build plants from the
parameters (plants do not pickle), write their files into the staging folder and send back
what they made (a :class:`RunResult` pickles). ``concurrent.futures`` is used directly (not
the sweep engine's ``map_unordered``): the figures of a plant and scenario are submitted as
soon as that group's runs are back, which a single item stream cannot express.
"""

from __future__ import annotations

import contextlib
import multiprocessing
from collections.abc import Callable, Iterator
from concurrent.futures import Executor, Future, ProcessPoolExecutor
from typing import Any

import numpy as np

from ..errors import SimulationDivergedError
from ..validation import positive_int

__all__ = ["resolve_workers", "job_pool", "Diverged", "raise_if_diverged"]


def resolve_workers(workers: int | None) -> int:
    """``workers`` validated (an integer >= 1), or the CPUs this process may run on."""
    if workers is not None:
        return positive_int("workers", workers)
    from ..sweep.engines import default_workers  # the sweep package is not needed otherwise

    return default_workers()


class _InProcess(Executor):
    """Runs each job when it is submitted, in this process (``workers=1``)."""

    def submit(self, fn: Callable[..., Any], /, *args: Any, **kwargs: Any) -> Future[Any]:
        fut: Future[Any] = Future()
        fut.set_result(fn(*args, **kwargs))  # exceptions propagate at once, as in a loop
        return fut


def _stop(pool: ProcessPoolExecutor) -> None:
    """End a pool without waiting for its jobs: cancel the queue, terminate and join the
    processes (so none is still writing into a staging folder that is being removed)."""
    procs = list((getattr(pool, "_processes", None) or {}).values())
    pool.shutdown(wait=False, cancel_futures=True)
    for p in procs:
        with contextlib.suppress(Exception):
            p.terminate()
    for p in procs:
        with contextlib.suppress(Exception):
            p.join(10)


@contextlib.contextmanager
def job_pool(workers: int) -> Iterator[Executor]:
    """An executor of ``workers`` spawn-started processes (in-process for 1). On an
    exception or interrupt in the block, the processes are ended before it propagates."""
    if workers == 1:
        yield _InProcess()
        return
    pool = ProcessPoolExecutor(workers, mp_context=multiprocessing.get_context("spawn"))
    try:
        yield pool
    except BaseException:
        _stop(pool)
        raise
    pool.shutdown(wait=True)


class Diverged:
    """A :class:`SimulationDivergedError` as a worker sends it back (the exception itself
    does not pickle: its constructor takes more than the message)."""

    def __init__(self, exc: SimulationDivergedError) -> None:
        self.time = exc.time
        self.q = np.asarray(exc.q)
        self.v = np.asarray(exc.v)
        self.reason = exc.reason
        self.partial = exc.partial

    def error(self) -> SimulationDivergedError:
        return SimulationDivergedError(self.time, self.q, self.v, self.reason, self.partial)


def raise_if_diverged(value: Any) -> Any:
    """``value``, or the divergence it stands for raised."""
    if isinstance(value, Diverged):
        raise value.error()
    return value
