"""Where the cases run: a local process pool (the default) or a Dask cluster.

Both engines take picklable items and a top-level function, keep a bounded number of items in
flight (so that a killed driver loses only those), and yield each result as it finishes, in
any order. A worker process that dies (SIGKILL, segfault) costs only its cases in flight: the
pool is rebuilt and those cases are run again; a case in flight during ``max_attempts``
deaths is given up as a row built by ``lost(item, reason)``. Dask reschedules the tasks of a
lost worker itself and gives up a task after its ``allowed-failures`` (KilledWorker).

A scheduler's address is checked (:func:`check_address`: ``tcp://`` or ``tls://``, a host, a
port from 1 to 65535) before anything connects, and the first contact is bounded, Dask's
handshake included: a peer that is not a Dask scheduler (an HTTP server, garbage bytes, a
worker) is refused as such within ``connect_timeout``. While a :class:`DaskEngine` is open,
Dask's loggers write to a summary (:meth:`DaskEngine.describe`'s ``dask_log``) instead of
stderr; :meth:`DaskEngine.close` puts them back.
"""

from __future__ import annotations

import asyncio
import contextlib
import ipaddress
import logging
import multiprocessing
import re
import threading
import urllib.parse
from collections import deque
from collections.abc import Callable, Iterable, Iterator
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from typing import Any, Protocol

from ..errors import InvalidParameterError, OptionalDependencyError, SweepEngineError
from ..pool import default_workers, start_pool, stop_pool

__all__ = [
    "ENGINES",
    "ADDRESS_SCHEMES",
    "Engine",
    "LocalEngine",
    "DaskEngine",
    "make_engine",
    "check_engine",
    "check_address",
    "default_workers",
]

#: The engine names of :func:`make_engine` (``--engine``).
ENGINES: tuple[str, ...] = ("local", "dask")

#: The schemes of a scheduler's address: Dask's TCP comm, and TLS over it (certificates from
#: Dask's configuration, ``distributed.comm.tls.*``). Not ``inproc://`` (a scheduler inside
#: this process: use the local cluster, no address), ``ucx://`` or ``ws(s)://`` (comms with
#: their own optional dependencies and set-up).
ADDRESS_SCHEMES: tuple[str, ...] = ("tcp", "tls")

_ADDRESS_VALID = (
    "a Dask scheduler's address, tcp://HOST:PORT or tls://HOST:PORT (HOST a name or an IP "
    "address, IPv6 in [brackets]; PORT from 1 to 65535)"
)
_LABEL = re.compile(r"(?!-)[A-Za-z0-9-]{1,63}(?<!-)")


def check_address(address: Any, name: str = "address") -> str:
    """The scheduler address ``address`` (its scheme in lower case), checked with the standard
    library before anything connects: a scheme of :data:`ADDRESS_SCHEMES`, a host (an IPv4 or
    bracketed IPv6 address, or a DNS name) and a port from 1 to 65535, nothing else.

    Raises:
        InvalidParameterError: anything else (named ``name``: ``--address`` on the command
            line), saying what is wrong and what is valid.
    """

    def bad(reason: str) -> InvalidParameterError:
        return InvalidParameterError(name, address, f"{reason}; valid: {_ADDRESS_VALID}")

    if not isinstance(address, str):
        raise bad("not a string")
    if not address:
        raise bad("empty")
    if any(c.isspace() or not c.isprintable() for c in address):
        raise bad("it holds a space or a control character")
    scheme, sep, _ = address.partition("://")
    if not sep:
        raise bad("no scheme (tcp://)")
    if scheme.lower() not in ADDRESS_SCHEMES:
        raise bad(f"the scheme {scheme!r} is not one of {list(ADDRESS_SCHEMES)}")
    try:
        parts = urllib.parse.urlsplit(address)
        port = parts.port
    except ValueError as exc:  # a port that is no number or out of range, unbalanced [ ]
        raise bad(f"not a HOST:PORT ({exc})") from None
    if parts.path or parts.query or parts.fragment or "?" in address or "#" in address:
        raise bad("it has more than HOST:PORT after the scheme")
    if parts.username is not None or parts.password is not None:
        raise bad("it has a user name or password")
    host = parts.hostname or ""
    if not host:
        raise bad("no host")
    if port is None:
        raise bad("no port")
    if port == 0:
        raise bad("port 0 (a listener's choice, not a scheduler's port)")
    try:
        ip = ipaddress.ip_address(host)
    except ValueError:
        ip = None
        names = host.rstrip(".").split(".")
        numeric = all(n.isdigit() for n in names)  # a malformed IPv4 address, not a name
        if (
            len(host) > 253
            or "[" in parts.netloc
            or numeric
            or not all(map(_LABEL.fullmatch, names))
        ):
            raise bad(f"the host {host!r} is neither an IP address nor a DNS name") from None
    if ip is not None and ip.version == 6 and "[" not in parts.netloc:
        raise bad("an IPv6 host must be in [brackets]")
    return f"{scheme.lower()}://{parts.netloc}"


def check_engine(engine: Any, address: Any = None, name: str = "address") -> str | None:
    """``address`` checked for ``engine`` (:func:`check_address`; ``None``: no address).

    Raises:
        InvalidParameterError: an unknown engine, an address without the dask engine, or a
            malformed address.
    """
    if engine not in ENGINES:
        raise InvalidParameterError("engine", engine, f"one of {list(ENGINES)}")
    if address is None:
        return None
    if engine != "dask":
        raise InvalidParameterError(name, address, "only with the dask engine")
    return check_address(address, name)


Lost = Callable[[Any, str], Any]
_END = object()


class Engine(Protocol):
    """What the driver needs from an engine."""

    name: str

    @property
    def workers(self) -> int: ...

    def describe(self) -> dict[str, Any]: ...

    def map_unordered(
        self, fn: Callable[..., Any], items: Iterable[Any], args: tuple[Any, ...], lost: Lost
    ) -> Iterator[Any]: ...

    def close(self) -> None: ...


class LocalEngine:
    """The package's process pool (:mod:`delta_pin.pool`) of ``workers`` processes (default:
    the CPUs), started with ``context`` ("spawn" by default: no state inherited from the
    driver, safe with threads and the same on every OS). Its workers end with a killed
    driver; an interrupt or a consumer that stops ends them without waiting."""

    name = "local"

    def __init__(
        self, workers: int | None = None, *, context: str = "spawn", max_attempts: int = 3
    ) -> None:
        n = default_workers() if workers is None else workers
        if isinstance(n, bool) or not isinstance(n, int) or n < 1:
            raise InvalidParameterError("workers", workers, "an integer >= 1")
        self._workers = n
        self.context = multiprocessing.get_context(context)
        self.max_attempts = max_attempts
        self.restarts = 0

    @property
    def workers(self) -> int:
        return self._workers

    def describe(self) -> dict[str, Any]:
        return {
            "engine": self.name,
            "workers": self._workers,
            "start_method": self.context.get_start_method(),
            "restarts": self.restarts,
        }

    def _pool(self) -> ProcessPoolExecutor:
        return start_pool(self._workers, self.context.get_start_method())

    def map_unordered(
        self, fn: Callable[..., Any], items: Iterable[Any], args: tuple[Any, ...], lost: Lost
    ) -> Iterator[Any]:
        source = iter(items)
        again: deque[Any] = deque()  # the cases of a dead worker, run first
        attempts: dict[int, int] = {}
        window = 2 * self._workers
        pool = self._pool()
        pending: dict[Future[Any], Any] = {}
        clean = False
        try:
            while True:
                while len(pending) < window:
                    item = again.popleft() if again else next(source, _END)
                    if item is _END:
                        break
                    pending[pool.submit(fn, item, *args)] = item
                if not pending:
                    break
                done, _ = wait(pending, return_when=FIRST_COMPLETED)
                broken = False
                for fut in done:
                    item = pending.pop(fut)
                    try:
                        result = fut.result()
                    except BrokenProcessPool:
                        broken = True
                        pending[fut] = item  # handled with the others below
                        continue
                    except Exception as exc:  # fn failed outside the case (e.g. pickling)
                        result = lost(item, f"{type(exc).__name__}: {exc}")
                    yield result
                if broken:
                    suspects = []
                    for fut, item in pending.items():
                        if fut.done() and not fut.cancelled() and fut.exception() is None:
                            yield fut.result()  # finished before the pool broke
                        else:
                            suspects.append(item)
                    pending.clear()
                    stop_pool(pool)
                    self.restarts += 1
                    for item in suspects:
                        key = getattr(item, "index", id(item))
                        attempts[key] = attempts.get(key, 0) + 1
                        if attempts[key] >= self.max_attempts:
                            yield lost(
                                item,
                                f"a worker process died while running it ({attempts[key]} times)",
                            )
                        else:
                            again.append(item)
                    pool = self._pool()
            clean = True
        finally:
            if clean:
                try:
                    pool.shutdown(wait=True)
                except BaseException:  # interrupted while the workers end
                    stop_pool(pool)
                    raise
            else:  # interrupted, or the consumer stopped: do not wait for the cases in flight
                stop_pool(pool)

    def close(self) -> None:
        pass


#: The loggers that Dask's processes and their event loop write to (and their children).
_DASK_LOGGERS = ("distributed", "dask", "tornado", "bokeh", "asyncio")


class _DaskLog(logging.Handler):
    """While it is installed, the records of Dask's loggers are counted and the first few
    kept (one line each) instead of going to stderr; :meth:`restore` puts back the loggers'
    own handlers and settings."""

    KEEP = 5

    def __init__(self) -> None:
        super().__init__(logging.WARNING)
        self.counts: dict[str, int] = {}
        self.first: list[str] = []
        self._saved: dict[str, tuple[list[logging.Handler], bool]] = {}
        manager = logging.Logger.manager
        names = set(_DASK_LOGGERS) | {
            n for n in manager.loggerDict if n.split(".")[0] in _DASK_LOGGERS
        }
        for n in sorted(names):
            log = logging.getLogger(n)
            if n in _DASK_LOGGERS or log.handlers:
                self._saved[n] = (list(log.handlers), log.propagate)
                log.handlers = [self]
                log.propagate = False

    def emit(self, record: logging.LogRecord) -> None:
        self.counts[record.levelname] = self.counts.get(record.levelname, 0) + 1
        if len(self.first) < self.KEEP:
            with contextlib.suppress(Exception):
                text = " ".join(record.getMessage().split())[:300]
                self.first.append(f"{record.levelname} {record.name}: {text}")

    def summary(self) -> dict[str, Any]:
        return {"records": dict(self.counts), "first": list(self.first)}

    def restore(self) -> None:
        for n, (handlers, propagate) in self._saved.items():
            log = logging.getLogger(n)
            log.handlers = handlers
            log.propagate = propagate
        self._saved.clear()


def _identity(address: str, timeout: float) -> dict[str, Any]:
    """The ``identity`` of the Dask scheduler at ``address``, asked with Dask's own ``rpc``
    (its connect, handshake and messages) in an event loop of a fresh thread, the whole
    exchange bounded by ``timeout`` [s] (the connection's attempts by half of it).

    Raises:
        SweepEngineError: nothing accepts a connection at ``address``, or what answers is not
            a Dask scheduler (no handshake in time, a closed connection, bytes that are not
            Dask's messages, or another kind of Dask server).
    """
    from distributed.comm.core import CommClosedError, FatalCommClosedError
    from distributed.core import rpc

    async def ask() -> Any:
        async with rpc(address, timeout=timeout / 2) as remote:
            return await remote.identity()

    async def bounded() -> Any:
        return await asyncio.wait_for(ask(), timeout)

    outcome: list[Any] = []

    def run() -> None:
        try:
            outcome.append(asyncio.run(bounded()))
        except BaseException as exc:  # handed over to the caller's thread below
            outcome.append(exc)

    thread = threading.Thread(target=run, name="delta-pin-dask-probe", daemon=True)
    thread.start()
    thread.join(timeout + 5.0)  # asyncio.wait_for ends it first; this is a safety net
    if not outcome:  # the loop's shutdown waits on a thread (e.g. a slow name lookup)
        raise SweepEngineError(f"no Dask scheduler answered at {address} within {timeout:g} s")
    got = outcome[0]
    not_dask = f"{address} is not a Dask scheduler"
    if isinstance(got, FatalCommClosedError):  # e.g. a TLS handshake that fails
        raise SweepEngineError(f"cannot connect to the Dask scheduler {address}: {got}") from got
    if isinstance(got, CommClosedError):
        raise SweepEngineError(
            f"{not_dask}: it closed the connection during Dask's handshake"
        ) from got
    if isinstance(got, TimeoutError):
        raise SweepEngineError(
            f"{not_dask}: no answer to Dask's handshake within {timeout:g} s"
        ) from None
    if type(got) is OSError:  # Dask's attempts ran out: refused, unreachable, unknown host
        cause = got.__cause__ or got
        detail = re.sub(r"^in <[^>]*>: ", "", " ".join(str(cause).split()))[:200]
        raise SweepEngineError(
            f"no Dask scheduler answers at {address}: no connection within "
            f"{timeout / 2:g} s" + (f" ({detail})" if detail else "")
        ) from got
    if isinstance(got, (KeyboardInterrupt, SystemExit)):
        raise got
    if isinstance(got, BaseException):  # bytes read as Dask's frames: huge lengths, no msgpack
        raise SweepEngineError(
            f"{not_dask}: what it sent in reply to Dask's handshake is not a Dask message"
        ) from got
    if not isinstance(got, dict) or got.get("type") != "Scheduler":
        kind = got.get("type") if isinstance(got, dict) else type(got).__name__
        raise SweepEngineError(f"{not_dask}: it says it is a {kind!s:.40}")
    return got


class DaskEngine:
    """Dask distributed: the scheduler at ``address`` (``tcp://HOST:PORT`` or
    ``tls://HOST:PORT``, :func:`check_address`; start workers with ``--nthreads 1``: a case is
    pure Python and holds the GIL), or without an address a ``LocalCluster`` of ``workers``
    single-threaded processes.

    The first contact with ``address`` (connection and Dask's handshake) is bounded by
    ``connect_timeout`` [s], as is the client's reconnection once the scheduler is lost;
    the scheduler must have a worker within ``timeout`` [s]. Until :meth:`close`, Dask's
    loggers write to the summary in :meth:`describe` (``dask_log``), not to stderr.

    Raises:
        InvalidParameterError: a malformed ``address`` (before anything connects).
        OptionalDependencyError: no ``distributed`` (``pip install 'delta-pin[dask]'``).
        SweepEngineError: no scheduler answers at ``address``, what answers is not a Dask
            scheduler, or it has no worker within ``timeout``.
    """

    name = "dask"

    def __init__(
        self,
        address: str | None = None,
        workers: int | None = None,
        *,
        timeout: float = 30.0,
        connect_timeout: float = 10.0,
    ) -> None:
        if address is not None:
            address = check_address(address)
        for key, value in (("timeout", timeout), ("connect_timeout", connect_timeout)):
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not value > 0:
                raise InvalidParameterError(key, value, "a number of seconds > 0")
        try:
            import distributed
        except ImportError as exc:
            raise OptionalDependencyError(
                "distributed", "the dask engine", "pip install 'delta-pin[dask]'"
            ) from exc
        self._distributed = distributed
        from distributed.comm.core import CommClosedError

        self._comm_closed: type[Exception] = CommClosedError
        self.cluster: Any = None
        self.client: Any = None
        self._workers = 0
        self.lost: str | None = None  # why the scheduler is gone, once it is
        self._log = _DaskLog()
        try:
            if address is None:
                n = default_workers() if workers is None else workers
                self.cluster = distributed.LocalCluster(
                    n_workers=n, threads_per_worker=1, processes=True, dashboard_address=None
                )
                self.client = distributed.Client(self.cluster)
            else:
                _identity(address, float(connect_timeout))
                self.client = distributed.Client(address, timeout=f"{connect_timeout}s")
            self.client.wait_for_workers(1, timeout=timeout)
            self._workers = int(sum(self.client.nthreads().values()))
        except (OSError, TimeoutError) as exc:
            self.close()
            where = address or "a local cluster"
            raise SweepEngineError(f"Dask scheduler {where}: {exc}") from exc
        except BaseException:
            self.close()
            raise
        self.address = self.client.scheduler.address

    def _running(self) -> bool:
        return self.lost is None and getattr(self.client, "status", None) == "running"

    @property
    def workers(self) -> int:
        """The worker threads of the cluster (the last count once the scheduler is lost)."""
        if self._running():
            with contextlib.suppress(Exception):
                self._workers = int(sum(self.client.nthreads(callback_timeout=5).values()))
        return self._workers

    def describe(self) -> dict[str, Any]:
        """The engine for the manifest; it never waits on a lost scheduler."""
        about = {
            "engine": self.name,
            "address": self.address,
            "workers": self.workers,
            "local_cluster": self.cluster is not None,
            "distributed": self._distributed.__version__,  # type: ignore[attr-defined]  # not in __all__
            "dask_log": self._log.summary(),
        }
        if self.lost is not None:
            about["lost"] = self.lost
        return about

    def _gone(self, why: str) -> SweepEngineError:
        """The scheduler is lost: remember it (for the manifest) and say so."""
        self.lost = why
        return SweepEngineError(f"lost the Dask scheduler {self.address}: {why}")

    def map_unordered(
        self, fn: Callable[..., Any], items: Iterable[Any], args: tuple[Any, ...], lost: Lost
    ) -> Iterator[Any]:
        """Raises :class:`SweepEngineError` once the scheduler is lost (the client could
        not reconnect within ``connect_timeout``): the results yielded so far stand."""
        source = iter(items)
        window = max(2, 2 * self.workers)
        queue = self._distributed.as_completed()
        pending: dict[Any, Any] = {}

        def fill() -> None:
            while len(pending) < window:
                item = next(source, _END)
                if item is _END:
                    return
                key = f"delta-pin-case-{getattr(item, 'case_id', id(item))}"
                try:
                    fut = self.client.submit(fn, item, *args, key=key, pure=False)
                except Exception as exc:
                    if self._running():
                        raise
                    raise self._gone(f"the client is {self.client.status}") from exc
                pending[fut] = item
                queue.add(fut)

        fill()
        try:
            for fut in queue:
                item = pending.pop(fut)
                if not self._running() and fut.status != "finished":
                    raise self._gone(
                        f"the connection to it closed (the client is {self.client.status})"
                    )
                if fut.status == "finished":
                    try:  # the result is fetched through the scheduler
                        result = fut.result()
                    except (OSError, self._comm_closed) as gone:
                        raise self._gone(
                            f"fetching a result failed: {type(gone).__name__}: {gone}"
                        ) from gone
                elif fut.status == "cancelled":
                    raise SweepEngineError(f"Dask cancelled the task of {item!r}")
                else:  # KilledWorker (it killed its workers) or a failure outside the case
                    exc = fut.exception()
                    result = lost(item, f"{type(exc).__name__}: {exc}")
                fut.release()
                yield result
                fill()
            if not self._running():
                raise self._gone(f"the client is {self.client.status}")
        finally:
            if self._running():
                for fut in pending:
                    with contextlib.suppress(Exception):
                        fut.cancel()

    def close(self) -> None:
        """Close the client (and the local cluster); give Dask's loggers back their own."""
        try:
            if self.client is not None:
                with contextlib.suppress(Exception):
                    self.client.close(timeout=5)
            if self.cluster is not None:
                with contextlib.suppress(Exception):
                    self.cluster.close(timeout=5)
        finally:
            self._log.restore()


def make_engine(
    engine: str = "local", workers: int | None = None, address: str | None = None
) -> Engine:
    """An engine by name (:data:`ENGINES`); ``address`` only with ``"dask"``
    (:func:`check_engine`)."""
    address = check_engine(engine, address)
    if workers is not None and (
        isinstance(workers, bool) or not isinstance(workers, int) or workers < 1
    ):
        raise InvalidParameterError("workers", workers, "an integer >= 1")
    if engine == "local":
        return LocalEngine(workers)
    return DaskEngine(address, workers)
