"""The Delta in Meshcat: live display, live streaming of a run, offline HTML playback.

Three ways to look at the robot:

- :class:`DeltaViewer` starts a Meshcat server (a child process listening on
  127.0.0.1 only, by default) and draws the model's visual geometry: base, arms,
  rods, platform and, while it is carried, the payload. :meth:`DeltaViewer.display`
  shows a full closed configuration; :meth:`DeltaViewer.stream` replays a recorded
  run at real time (or a chosen speed); :class:`LiveStreamer` plugs into a
  simulation loop. Desired and actual paths are drawn as lines.
- :func:`export_html` writes a self-contained HTML file (a Meshcat animation of
  the run with both paths) that plays in any browser, without Python. It needs no
  server: the scene is assembled in-process with Meshcat's own scene tree.
- :func:`play_file` / :func:`export_file` do the same from a saved run
  (:class:`RunRecord`, an ``.npz`` file with ``t``, ``q`` and optional ``x_desired``,
  ``x``, ``payload``).

Server hygiene: the server is killed by :meth:`DeltaViewer.close`, on leaving a
``with`` block, at interpreter exit, and on SIGINT / SIGTERM (handlers installed
when the first server starts, chained to the previous ones, removed when the last
one stops). The server also watches its parent and exits when the parent is gone,
so even a ``kill -9`` of Python leaves no orphan. A taken port is skipped (the next
free one is used; read :attr:`DeltaViewer.url`).

Meshcat 0.3.2 under numpy 2 refuses float32 and list inputs in
``meshcat.transformations`` and ``set_transform``: every array is converted to
float64 here, and transforms are lowered without ``meshcat.transformations``.
"""

from __future__ import annotations

import atexit
import math
import os
import selectors
import signal
import subprocess
import sys
import tempfile
import threading
import time
import warnings
import webbrowser
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from pathlib import Path
from types import FrameType, TracebackType
from typing import Any

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray

from ..errors import InvalidInputError, InvalidParameterError, RunFileError, ViewerError
from ..files import write_text_atomic
from ..robot.model import DeltaModel
from ..typing import Array

try:
    with warnings.catch_warnings():
        # meshcat 0.3.2 imports zmq.eventloop.ioloop, deprecated since pyzmq 17.
        warnings.filterwarnings("ignore", category=DeprecationWarning, message=".*ioloop")
        import meshcat
        import meshcat.geometry as mg
        import umsgpack
        import zmq
        from meshcat.animation import Animation, AnimationClip, AnimationTrack
        from meshcat.servers import zmqserver as _zmqserver
        from meshcat.visualizer import ViewerWindow
except ImportError as _exc:  # pragma: no cover - meshcat is a hard dependency
    from ..errors import OptionalDependencyError

    raise OptionalDependencyError("meshcat", "the viewer (delta_pin.viewer)") from _exc

__all__ = [
    "DEFAULT_HOST",
    "RunFileError",
    "RunRecord",
    "DeltaViewer",
    "LiveStreamer",
    "export_html",
    "export_file",
    "play_file",
    "scene_html",
    "running_servers",
]


#: Address the viewer's web server listens on unless told otherwise.
DEFAULT_HOST = "127.0.0.1"
#: First ports tried by a new server (the next free ones are taken if these are busy).
DEFAULT_WEB_PORT = 7000
DEFAULT_ZMQ_PORT = 6000
#: Meshcat path of everything delta-pin draws.
ROOT = "delta"
#: Colours of the drawn paths (0xRRGGBB).
DESIRED_COLOR = 0x2CA02C
ACTUAL_COLOR = 0xD62728
PAYLOAD_COLOR = 0x8C5A2B
#: Longest polyline sent to the browser (longer paths are decimated).
MAX_PATH_POINTS = 5000
#: Density used to size the payload box from its mass [kg/m^3].
PAYLOAD_DENSITY = 1000.0
#: Payload drawn when no mass is known [kg].
DEFAULT_PAYLOAD_MASS = 0.5

_SERVER_MARKER = "# delta-pin meshcat server"

# The server: Meshcat's own ZMQ/websocket bridge, with three changes. The web
# server listens on the given address only (meshcat's listens on every
# interface); ZMQ always binds to loopback; the process exits as soon as its
# parent is gone (stdin closed or parent pid changed), so it cannot outlive it.
# It also answers "clients" with the number of connected browsers.
_SERVER_SCRIPT = (
    _SERVER_MARKER
    + r"""
import functools
import os
import sys

import tornado.ioloop
import meshcat.servers.zmqserver as zs

web_host = sys.argv[1]
zs.DEFAULT_ZMQ_PORT = int(sys.argv[2])
zs.DEFAULT_FILESERVER_PORT = int(sys.argv[3])
parent = int(sys.argv[4])


class Bridge(zs.ZMQWebSocketBridge):
    def make_app(self):
        app = super().make_app()
        app.listen = functools.partial(app.listen, address=web_host)
        return app

    def handle_zmq(self, frames):
        if frames[0] == b"clients":
            self.zmq_socket.send(str(len(self.websocket_pool)).encode("ascii"))
        else:
            super().handle_zmq(frames)


def leave(*_):
    os._exit(0)


def check_parent():
    if os.getppid() != parent:
        leave()


def on_stdin(fd, events):
    try:
        data = os.read(fd, 4096)
    except OSError:
        data = b""
    if not data:
        leave()


check_parent()
bridge = Bridge(host="127.0.0.1")
url_host = "127.0.0.1" if web_host in ("", "0.0.0.0", "::") else web_host
if ":" in url_host:
    url_host = "[" + url_host + "]"
bridge.web_url = "http://%s:%d/static/" % (url_host, bridge.fileserver_port)
loop = bridge.ioloop
tornado.ioloop.PeriodicCallback(check_parent, 250).start()
loop.add_handler(sys.stdin.fileno(), on_stdin, tornado.ioloop.IOLoop.READ)
print("zmq_url=" + bridge.zmq_url)
print("web_url=" + bridge.web_url)
sys.stdout.flush()
sys.stdout = sys.stderr
bridge.run()
"""
)


# ---------------------------------------------------------------------------
# server lifecycle


class _ServerRegistry:
    """The servers this process started, and the signal handlers that stop them.

    The only module-level state of the viewer: it is what atexit and the signal
    handlers need to find the processes to kill.
    """

    SIGNALS: tuple[int, ...] = tuple(
        s for s in (getattr(signal, "SIGINT", None), getattr(signal, "SIGTERM", None)) if s
    )

    def __init__(self) -> None:
        self._lock = threading.RLock()
        self._procs: dict[int, subprocess.Popen[bytes]] = {}
        self._previous: dict[int, Any] = {}
        self._atexit = False

    def add(self, proc: subprocess.Popen[bytes], handle_signals: bool) -> None:
        with self._lock:
            self._procs[proc.pid] = proc
            if not self._atexit:
                atexit.register(self.stop_all)
                self._atexit = True
            if handle_signals:
                self._install()

    def remove(self, proc: subprocess.Popen[bytes]) -> None:
        with self._lock:
            self._procs.pop(proc.pid, None)
            if not self._procs:
                self._uninstall()

    def pids(self) -> list[int]:
        with self._lock:
            return list(self._procs)

    def stop_all(self) -> None:
        with self._lock:
            procs = list(self._procs.values())
            self._procs.clear()
        for proc in procs:
            _stop_process(proc)

    def _install(self) -> None:
        if threading.current_thread() is not threading.main_thread():
            return  # signal handlers can only be set from the main thread
        for signum in self.SIGNALS:
            if signum in self._previous:
                continue
            previous = signal.getsignal(signum)
            if previous is signal.SIG_IGN:
                continue  # the process ignores it: so do we (no cleanup needed)
            try:
                signal.signal(signum, self._on_signal)
            except (ValueError, OSError):  # pragma: no cover - exotic embedding
                continue
            self._previous[signum] = previous

    def _uninstall(self) -> None:
        if threading.current_thread() is not threading.main_thread():
            return
        for signum, previous in list(self._previous.items()):
            if signal.getsignal(signum) == self._on_signal:  # still ours: restore
                signal.signal(signum, previous if previous is not None else signal.SIG_DFL)
            del self._previous[signum]

    def _on_signal(self, signum: int, frame: FrameType | None) -> None:
        self.stop_all()
        previous = self._previous.get(signum, signal.SIG_DFL)
        self._uninstall()
        if callable(previous):
            previous(signum, frame)
        elif previous is not signal.SIG_IGN:
            signal.signal(signum, signal.SIG_DFL)
            os.kill(os.getpid(), signum)


_REGISTRY = _ServerRegistry()


def _stop_process(proc: subprocess.Popen[bytes]) -> None:
    """Kill a server process and reap it (idempotent)."""
    if proc.poll() is None:
        try:
            proc.kill()
        except OSError:  # pragma: no cover - already gone
            pass
    try:
        proc.wait(timeout=5.0)
    except subprocess.TimeoutExpired:  # pragma: no cover - unkillable process
        pass
    for stream in (proc.stdin, proc.stdout):
        if stream is not None:
            try:
                stream.close()
            except OSError:  # pragma: no cover
                pass


@dataclass
class _Server:
    proc: subprocess.Popen[bytes]
    zmq_url: str
    web_url: str
    log: Any  # the temporary file holding the server's stderr


def _start_server(host: str, port: int, zmq_port: int, timeout: float) -> _Server:
    """Start the loopback Meshcat server as a child process and read its URLs."""
    env = dict(os.environ)
    meshcat_root = os.path.dirname(os.path.dirname(os.path.abspath(meshcat.__file__)))
    env["PYTHONPATH"] = os.pathsep.join(p for p in (meshcat_root, env.get("PYTHONPATH")) if p)
    log = tempfile.TemporaryFile()
    args = [
        sys.executable,
        "-u",
        "-c",
        _SERVER_SCRIPT,
        host,
        str(zmq_port),
        str(port),
        str(os.getpid()),
    ]
    try:
        proc = subprocess.Popen(
            args,
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            stderr=log,
            env=env,
            start_new_session=True,
        )
    except OSError as exc:
        log.close()
        raise ViewerError(f"cannot start the meshcat server: {exc}") from exc
    try:
        zmq_url, web_url = _read_urls(proc, log, timeout)
    except BaseException:
        _stop_process(proc)
        log.close()
        raise
    return _Server(proc, zmq_url, web_url, log)


def _read_urls(proc: subprocess.Popen[bytes], log: Any, timeout: float) -> tuple[str, str]:
    """The two lines a starting server prints (ViewerError if it fails or is slow)."""
    assert proc.stdout is not None
    lines: list[str] = []
    buffer = b""
    deadline = time.monotonic() + timeout
    with selectors.DefaultSelector() as sel:
        sel.register(proc.stdout, selectors.EVENT_READ)
        while len(lines) < 2:
            remaining = deadline - time.monotonic()
            if remaining <= 0 or not sel.select(remaining):
                _stop_process(proc)
                raise ViewerError(
                    f"the meshcat server did not start within {timeout:g} s{_log_tail(log)}"
                )
            chunk = os.read(proc.stdout.fileno(), 4096)
            if not chunk:
                _stop_process(proc)
                raise ViewerError(
                    f"the meshcat server exited (code {proc.returncode}){_log_tail(log)}"
                )
            buffer += chunk
            *done, buffer = buffer.split(b"\n")
            lines.extend(line.decode("utf-8", "replace").strip() for line in done)
    values = dict(line.split("=", 1) for line in lines if "=" in line)
    if "zmq_url" not in values or "web_url" not in values:
        raise ViewerError(f"unexpected output from the meshcat server: {lines}{_log_tail(log)}")
    return values["zmq_url"], values["web_url"]


def _log_tail(log: Any, limit: int = 2000) -> str:
    try:
        log.seek(0)
        text = log.read().decode("utf-8", "replace").strip()
    except (OSError, ValueError):
        return ""
    return f":\n{text[-limit:]}" if text else ""


def running_servers(parent: int | None = None) -> list[int]:
    """Pids of delta-pin Meshcat servers alive on this machine (Linux: reads /proc).

    ``parent``: only those started by that process id (default: any). A server's
    parent id is on its command line, so orphans are found too.
    """
    found: list[int] = []
    proc_dir = Path("/proc")
    if not proc_dir.is_dir():  # pragma: no cover - not Linux
        return found
    for entry in proc_dir.iterdir():
        if not entry.name.isdigit():
            continue
        try:
            argv = (entry / "cmdline").read_bytes().split(b"\0")
            status = (entry / "stat").read_text()
        except OSError:
            continue
        if status.rsplit(")", 1)[-1].split()[0] == "Z":
            continue  # a zombie is dead, only not reaped yet
        argv = [a.decode("utf-8", "replace") for a in argv if a]
        script = next((a for a in argv if a.startswith(_SERVER_MARKER)), None)
        if script is None:
            continue
        if parent is not None and (not argv or argv[-1] != str(parent)):
            continue
        found.append(int(entry.name))
    return sorted(found)


# ---------------------------------------------------------------------------
# windows: how a meshcat.Visualizer talks to a server (or to no server at all)


class _ZmqWindow(ViewerWindow):
    """Meshcat's ViewerWindow with timeouts: a dead server raises ViewerError, never hangs."""

    def __init__(
        self,
        zmq_url: str,
        web_url: str | None,
        timeout: float,
        alive: Callable[[], str | None] = lambda: None,
    ) -> None:
        self.server_proc = None
        self.zmq_url = zmq_url
        self.zmq_socket: Any = None
        self._timeout_ms = max(1, int(timeout * 1000))
        self._alive = alive
        self.connect_zmq()
        if web_url is None:
            try:
                self.web_url = self.request_web_url()
            except BaseException:
                self.close()
                raise
            # As meshcat does: asking for the URL first confuses the server's
            # receiver until we reconnect.
            self.connect_zmq()
        else:
            self.web_url = web_url

    def connect_zmq(self) -> None:
        if self.zmq_socket is not None:
            self.zmq_socket.close(linger=0)
        sock = self.context.socket(zmq.REQ)
        sock.setsockopt(zmq.LINGER, 0)
        sock.setsockopt(zmq.RCVTIMEO, self._timeout_ms)
        sock.setsockopt(zmq.SNDTIMEO, self._timeout_ms)
        sock.connect(self.zmq_url)
        self.zmq_socket = sock

    def request(self, frames: list[bytes], timeout_ms: int | None = None) -> bytes:
        """Send one request and return the reply (ViewerError on failure or timeout)."""
        if self.zmq_socket is None:
            raise ViewerError("the viewer is closed")
        why = self._alive()
        if why is not None:
            raise ViewerError(why)
        try:
            self.zmq_socket.send_multipart(frames)
            if timeout_ms is not None and not self.zmq_socket.poll(timeout_ms):
                raise zmq.Again()
            return bytes(self.zmq_socket.recv())
        except zmq.ZMQError as exc:
            self.connect_zmq()  # a REQ socket is stuck after a failed exchange
            why = self._alive() or f"no answer from the meshcat server at {self.zmq_url}"
            raise ViewerError(f"{why} ({type(exc).__name__}: {exc})") from exc

    def send(self, command: Any) -> None:
        data = command.lower()
        try:
            packed = umsgpack.packb(data)
        except (TypeError, ValueError, umsgpack.PackException) as exc:
            raise ViewerError(f"cannot encode the meshcat command {data.get('type')}") from exc
        reply = self.request([data["type"].encode("utf-8"), data["path"].encode("utf-8"), packed])
        if reply != b"ok":
            raise ViewerError(f"the meshcat server refused {data['type']}: {reply!r}")

    def request_web_url(self) -> str:
        return self.request([b"url"]).decode("utf-8")

    def get_scene(self) -> str:
        return self.request([b"get_scene"]).decode("utf-8")

    def clients(self) -> int | None:
        """Number of connected browsers (None if the server cannot tell)."""
        reply = self.request([b"clients"])
        return int(reply) if reply.isdigit() else None

    def wait(self) -> str:  # meshcat's blocking wait, kept interruptible
        return self.request([b"wait"], timeout_ms=2**31 - 1).decode("utf-8")

    def close(self) -> None:
        if self.zmq_socket is not None:
            self.zmq_socket.close(linger=0)
            self.zmq_socket = None


class _CaptureSocket:
    """Stands for the server's ZMQ socket: keeps the last reply."""

    def __init__(self) -> None:
        self.reply = b""

    def send(self, data: bytes) -> None:
        self.reply = bytes(data)


class _OfflineWindow(ViewerWindow):
    """A ViewerWindow without a server: Meshcat's own bridge logic, run in-process.

    Commands go through ``ZMQWebSocketBridge.handle_zmq`` into a scene tree, and
    ``get_scene`` returns the same self-contained HTML a server would.
    """

    def __init__(self) -> None:
        self.server_proc = None
        self.zmq_url = ""
        self.web_url = ""
        bridge = _zmqserver.ZMQWebSocketBridge.__new__(_zmqserver.ZMQWebSocketBridge)
        bridge.tree = _zmqserver.SceneTree()
        bridge.websocket_pool = set()
        bridge.zmq_socket = _CaptureSocket()
        self._bridge = bridge

    def _handle(self, frames: list[bytes]) -> bytes:
        try:
            self._bridge.handle_zmq(frames)
        except (AttributeError, TypeError, OSError) as exc:  # pragma: no cover - meshcat change
            raise ViewerError(f"meshcat's scene tree failed offline: {exc}") from exc
        return self._bridge.zmq_socket.reply

    def send(self, command: Any) -> None:
        data = command.lower()
        try:
            packed = umsgpack.packb(data)
        except (TypeError, ValueError, umsgpack.PackException) as exc:
            raise ViewerError(f"cannot encode the meshcat command {data.get('type')}") from exc
        reply = self._handle([data["type"].encode("utf-8"), data["path"].encode("utf-8"), packed])
        if reply != b"ok":  # pragma: no cover - meshcat change
            raise ViewerError(f"meshcat refused {data['type']}: {reply!r}")

    def get_scene(self) -> str:
        return self._handle([b"get_scene"]).decode("utf-8")

    def close(self) -> None:
        pass


# ---------------------------------------------------------------------------
# input checks


def _config(model: DeltaModel, q: ArrayLike, name: str = "q") -> Array:
    nq = model.model.nq
    try:
        arr = np.asarray(q, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise InvalidInputError(name, q, f"expected {nq} numbers") from exc
    if arr.shape != (nq,):
        raise InvalidInputError(name, q, f"expected a full configuration of shape ({nq},)")
    if not np.isfinite(arr).all():
        raise InvalidInputError(name, q, "must be finite")
    return arr


def _points(value: ArrayLike, name: str) -> Array:
    try:
        arr = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise InvalidInputError(name, value, "expected points of shape (N, 3)") from exc
    if arr.ndim != 2 or arr.shape[1] != 3 or arr.shape[0] < 1:
        raise InvalidInputError(name, value, f"expected points of shape (N, 3), got {arr.shape}")
    if not np.isfinite(arr).all():
        raise InvalidInputError(name, value, "must be finite")
    return arr


def _times(value: ArrayLike, name: str = "times") -> Array:
    try:
        arr = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise InvalidInputError(name, value, "expected a 1-D array of times [s]") from exc
    if arr.ndim != 1 or arr.size < 1:
        raise InvalidInputError(name, value, f"expected a non-empty 1-D array, got {arr.shape}")
    if not np.isfinite(arr).all():
        raise InvalidInputError(name, value, "must be finite")
    if arr.size > 1 and np.any(np.diff(arr) < 0):
        raise InvalidInputError(name, value, "must be non-decreasing")
    return arr


def _configs(model: DeltaModel, value: ArrayLike, n: int, name: str = "qs") -> Array:
    nq = model.model.nq
    try:
        arr = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise InvalidInputError(name, value, f"expected an array of shape (N, {nq})") from exc
    if arr.shape != (n, nq):
        raise InvalidInputError(name, value, f"expected shape ({n}, {nq}), got {arr.shape}")
    if not np.isfinite(arr).all():
        raise InvalidInputError(name, value, "must be finite")
    return arr


def _flags(value: ArrayLike | None, n: int, name: str = "payload_active") -> NDArray[np.bool_]:
    if value is None:
        return np.zeros(n, dtype=bool)
    arr = np.asarray(value)
    if arr.shape != (n,):
        raise InvalidInputError(name, value, f"expected shape ({n},), got {arr.shape}")
    if arr.dtype != bool:
        try:
            arr = arr.astype(np.float64)
        except (TypeError, ValueError) as exc:
            raise InvalidInputError(name, value, "expected booleans") from exc
        if not np.isfinite(arr).all():
            raise InvalidInputError(name, value, "must be finite")
        arr = arr != 0.0
    return arr


def _positive(name: str, value: float) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError) as exc:
        raise InvalidParameterError(name, value, "a positive number") from exc
    if not (math.isfinite(v) and v > 0.0):
        raise InvalidParameterError(name, value, "a positive finite number")
    return v


def _check_port(port: int | None) -> int | None:
    if port is None:
        return None
    if (
        isinstance(port, bool)
        or not isinstance(port, (int, np.integer))
        or not (1 <= int(port) <= 65535)
    ):
        raise InvalidParameterError("port", port, "an integer in 1..65535 (or None)")
    return int(port)


# ---------------------------------------------------------------------------
# saved runs


@dataclass
class RunRecord:
    """A recorded run: what :func:`play_file` and :func:`export_file` read.

    Attributes:
        t: times [s], shape (N,), non-decreasing.
        q: full configurations, shape (N, nq).
        x_desired: desired platform positions [m], (M, 3), or None.
        x: actual platform positions [m], (K, 3), or None (computed from q when drawn).
        payload: (N,) booleans, True while the payload is carried, or None.
        payload_mass: the payload's mass [kg] (sets the drawn box size), or None.
    """

    t: Array
    q: Array
    x_desired: Array | None = None
    x: Array | None = None
    payload: NDArray[np.bool_] | None = None
    payload_mass: float | None = None

    REQUIRED = ("t", "q")
    OPTIONAL = ("x_desired", "x", "payload", "payload_mass")

    @classmethod
    def load(cls, path: str | os.PathLike[str], nq: int | None = None) -> RunRecord:
        """Read and validate an ``.npz`` run file (:class:`RunFileError` naming the key)."""
        path = Path(path)
        if not path.is_file():
            raise RunFileError(path, None, "no such file")
        try:
            with np.load(path, allow_pickle=False) as npz:
                arrays = {k: np.asarray(npz[k]) for k in npz.files}
        except (OSError, ValueError, EOFError) as exc:
            raise RunFileError(path, None, f"not a readable .npz file: {exc}") from exc
        for key in cls.REQUIRED:
            if key not in arrays:
                raise RunFileError(
                    path, key, f"missing (the file has {sorted(arrays) or 'no arrays'})"
                )
        return cls.from_arrays(arrays, nq=nq, source=path)

    @classmethod
    def from_arrays(
        cls,
        arrays: dict[str, Any],
        nq: int | None = None,
        source: str | os.PathLike[str] = "<arrays>",
    ) -> RunRecord:
        """Validate arrays (keys as in the file) into a RunRecord."""

        def numeric(key: str, ndim: int) -> Array:
            try:
                arr = np.asarray(arrays[key], dtype=np.float64)
            except (TypeError, ValueError) as exc:
                raise RunFileError(source, key, "not numeric") from exc
            if arr.ndim != ndim or arr.shape[0] < 1:
                raise RunFileError(source, key, f"expected {ndim}-D, got shape {arr.shape}")
            if not np.isfinite(arr).all():
                raise RunFileError(source, key, "holds NaN or inf")
            return arr

        for key in cls.REQUIRED:
            if key not in arrays:
                raise RunFileError(source, key, "missing")
        t = numeric("t", 1)
        if t.size > 1 and np.any(np.diff(t) < 0):
            raise RunFileError(source, "t", "times must be non-decreasing")
        q = numeric("q", 2)
        if q.shape[0] != t.size or (nq is not None and q.shape[1] != nq):
            want = f"({t.size}, {nq if nq is not None else 'nq'})"
            raise RunFileError(source, "q", f"expected shape {want}, got {q.shape}")
        out = cls(t=t, q=q)
        for key in ("x_desired", "x"):
            if key in arrays:
                arr = numeric(key, 2)
                if arr.shape[1] != 3:
                    raise RunFileError(source, key, f"expected shape (N, 3), got {arr.shape}")
                setattr(out, key, arr)
        if "payload" in arrays:
            try:
                out.payload = _flags(arrays["payload"], t.size, "payload")
            except InvalidInputError as exc:
                raise RunFileError(source, "payload", exc.valid) from exc
        if "payload_mass" in arrays:
            try:
                out.payload_mass = _positive(
                    "payload_mass", float(np.asarray(arrays["payload_mass"]))
                )
            except (InvalidParameterError, TypeError, ValueError) as exc:
                raise RunFileError(source, "payload_mass", "a positive number") from exc
        return out

    def save(self, path: str | os.PathLike[str]) -> Path:
        """Write the run as ``.npz`` (the arrays that are set)."""
        arrays: dict[str, Any] = {"t": self.t, "q": self.q}
        for key in ("x_desired", "x", "payload"):
            value = getattr(self, key)
            if value is not None:
                arrays[key] = value
        if self.payload_mass is not None:
            arrays["payload_mass"] = np.float64(self.payload_mass)
        path = Path(path)
        with open(path, "wb") as fh:
            np.savez_compressed(fh, **arrays)
        return path


# ---------------------------------------------------------------------------
# the scene: what is drawn, on any meshcat.Visualizer (live or offline)


def _hex_color(rgba: ArrayLike) -> tuple[int, float]:
    c = np.clip(np.asarray(rgba, dtype=np.float64).ravel(), 0.0, 1.0)
    r, g, b = (int(round(255 * v)) for v in c[:3])
    alpha = float(c[3]) if c.size > 3 else 1.0
    return (r << 16) | (g << 8) | b, alpha


# meshcat's cylinder axis is y; URDF's (and coal's) is z.
_Y_TO_Z = pin.SE3(pin.utils.rotate("x", math.pi / 2), np.zeros(3))


def _matrix(m: pin.SE3) -> Array:
    return np.ascontiguousarray(m.homogeneous, dtype=np.float64)


def _translation(xyz: ArrayLike) -> Array:
    out = np.eye(4)
    out[:3, 3] = np.asarray(xyz, dtype=np.float64)
    return out


def _quaternion_xyzw(rot: Array) -> Array:
    return np.asarray(pin.Quaternion(np.asarray(rot, dtype=np.float64)).coeffs(), dtype=np.float64)


class _Scene:
    """Draws a DeltaModel in a meshcat.Visualizer: one node per moving body.

    Each joint that carries geometry gets a group node (``delta/robot/<link>``)
    placed at the joint frame; its geometries are children with fixed placements.
    Moving a body is one ``set_transform``, and an animation has one clip per body
    (Meshcat animates path nodes, which ``set_object`` never replaces).
    """

    def __init__(self, vis: meshcat.Visualizer, model: DeltaModel) -> None:
        self.vis = vis
        self.model = model
        self.data = model.model.createData()
        self.bodies: dict[int, str] = {}
        self.payload_visible = False
        self.payload_mass = DEFAULT_PAYLOAD_MASS
        self._shown = False
        self._platform_joint = model.platform_joint
        self._platform_placement = model.model.frames[model.platform_frame].placement

    # ------------------------------------------------------------- building

    def build(self) -> None:
        m, vm = self.model.model, self.model.visual_model
        self.vis[ROOT].delete()
        for geom in vm.geometryObjects:
            joint = int(geom.parentJoint)
            if joint not in self.bodies:
                self.bodies[joint] = m.frames[int(geom.parentFrame)].name
            shape = self._shape(geom)
            if shape is None:
                continue
            geometry, local = shape
            color, alpha = _hex_color(geom.meshColor)
            material = mg.MeshPhongMaterial(
                color=color, opacity=alpha, transparent=alpha < 1.0, reflectivity=0.3
            )
            node = self.vis[ROOT]["robot"][self.bodies[joint]][geom.name]
            node.set_object(geometry, material)
            node.set_transform(local)
        if self._platform_joint not in self.bodies:
            self.bodies[self._platform_joint] = m.frames[self.model.platform_frame].name
        self._draw_payload_box()
        self.set_payload(False)
        self._set_view()

    def _shape(self, geom: pin.GeometryObject) -> tuple[Any, Array] | None:
        """The meshcat geometry of a GeometryObject and its 4x4 placement in the joint frame."""
        shape = geom.geometry
        kind = type(shape).__name__
        placement = geom.placement
        if kind == "Box":
            size = (2.0 * np.asarray(shape.halfSide, dtype=np.float64)).tolist()
            return mg.Box(size), _matrix(placement)
        if kind == "Sphere":
            return mg.Sphere(float(shape.radius)), _matrix(placement)
        if kind in ("Cylinder", "Capsule"):  # a capsule is drawn as its cylinder
            height, radius = 2.0 * float(shape.halfLength), float(shape.radius)
            return mg.Cylinder(height, radius), _matrix(placement * _Y_TO_Z)
        mesh = Path(str(geom.meshPath))
        loaders = {
            ".stl": mg.StlMeshGeometry,
            ".obj": mg.ObjMeshGeometry,
            ".dae": mg.DaeMeshGeometry,
        }
        loader = loaders.get(mesh.suffix.lower())
        if loader is not None and mesh.is_file():
            scale = np.asarray(geom.meshScale, dtype=np.float64)
            return loader.from_file(str(mesh)), _matrix(placement) @ np.diag(np.append(scale, 1.0))
        warnings.warn(
            f"delta_pin.viewer: geometry '{geom.name}' ({kind}) is not drawn", stacklevel=3
        )
        return None

    def _set_view(self) -> None:
        """Frame the workspace: a camera looking at it, a 2 m floor grid, no world axes.

        Meshcat's camera always looks at (and orbits) its world origin, so the robot's
        base frame (the ``delta`` node) is drawn :attr:`lift` above that origin: the
        middle of the workspace sits at the origin.
        """
        reach = self.model.params.L + self.model.params.l
        self.vis[ROOT].set_transform(_translation([0.0, 0.0, self.lift]))
        # Camera position in Meshcat's y-up "rotated" frame: (a, b, c) is world (a, -c, b).
        d = 1.2 * reach
        world = np.array([0.70 * d, 0.50 * d, 0.42 * d])
        self.vis["/Cameras/default/rotated/<object>"].set_property(
            "position", [float(world[0]), float(world[2]), float(-world[1])]
        )
        grid = np.diag([0.1, 0.1, 0.1, 1.0])  # meshcat's grid is 20 m, 0.5 m cells
        grid[2, 3] = self.lift - 1.05 * reach
        self.vis["/Grid"].set_transform(grid)
        self.vis["/Axes"].set_property("visible", False)

    @property
    def lift(self) -> float:
        """Height [m] of the robot's base frame above Meshcat's origin."""
        return 0.45 * (self.model.params.L + self.model.params.l)

    def _payload_size(self, mass: float) -> float:
        side = (mass / PAYLOAD_DENSITY) ** (1.0 / 3.0)
        return float(np.clip(side, 0.03, 2.4 * self.model.params.Rp))

    def _draw_payload_box(self) -> None:
        side = self._payload_size(self.payload_mass)
        node = self._payload_node()
        node.set_object(
            mg.Box([side, side, side]),
            mg.MeshPhongMaterial(color=PAYLOAD_COLOR, reflectivity=0.2),
        )
        below = self._platform_placement * pin.SE3(
            np.eye(3), np.array([0.0, 0.0, -0.006 - side / 2.0])
        )
        node.set_transform(_matrix(below))

    def _payload_node(self) -> meshcat.Visualizer:
        return self.vis[ROOT]["robot"][self.bodies[self._platform_joint]]["payload"]

    # ------------------------------------------------------------- updating

    def placements(self, q: Array) -> dict[int, pin.SE3]:
        pin.forwardKinematics(self.model.model, self.data, q)
        return {j: self.data.oMi[j] for j in self.bodies}

    def platform_position(self, q: Array | None = None) -> Array:
        if q is not None:
            pin.forwardKinematics(self.model.model, self.data, q)
        pose = self.data.oMi[self._platform_joint] * self._platform_placement
        return np.array(pose.translation, dtype=np.float64)

    def display(self, q: Array) -> None:
        robot = self.vis[ROOT]["robot"]
        first = not self._shown
        for joint, placement in self.placements(q).items():
            if joint != 0 or first:  # bodies on the universe (the base) never move
                robot[self.bodies[joint]].set_transform(_matrix(placement))
        self._shown = True

    def set_payload(self, visible: bool, mass: float | None = None) -> None:
        if mass is not None:
            mass = _positive("mass", mass)
            if mass != self.payload_mass:
                self.payload_mass = mass
                self._draw_payload_box()
        self.payload_visible = bool(visible)
        self._payload_node().set_property("visible", self.payload_visible)

    def draw_path(self, name: str, points: Array, color: int, linewidth: float) -> None:
        if len(points) < 2:
            points = np.vstack([points, points])
        points = _decimate(points, MAX_PATH_POINTS)
        line = mg.Line(
            mg.PointsGeometry(np.ascontiguousarray(points.T, dtype=np.float32)),
            mg.LineBasicMaterial(color=int(color), linewidth=float(linewidth)),
        )
        self.vis[ROOT]["paths"][name].set_object(line)

    def delete_path(self, name: str) -> None:
        self.vis[ROOT]["paths"][name].delete()

    # ------------------------------------------------------------- animation

    def animation(
        self,
        times: Array,
        qs: Array,
        payload: NDArray[np.bool_] | None,
        fps: float,
    ) -> tuple[Animation, int]:
        """A meshcat Animation of the run resampled at ``fps`` (and its frame count)."""
        frame_times = _frame_times(times, fps)
        n = frame_times.size
        frames = list(range(n))
        fps_int = int(round(fps))
        positions = {j: np.empty((n, 3)) for j in self.bodies}
        quats = {j: np.empty((n, 4)) for j in self.bodies}
        for k, q in enumerate(_resample(times, qs, frame_times)):
            for joint, placement in self.placements(q).items():
                positions[joint][k] = placement.translation
                quats[joint][k] = _quaternion_xyzw(placement.rotation)
        anim = Animation(default_framerate=fps_int)
        robot = self.vis[ROOT]["robot"]
        for joint, name in self.bodies.items():
            pos, quat = positions[joint], quats[joint]
            if np.ptp(pos, axis=0).max() < 1e-12 and np.ptp(quat, axis=0).max() < 1e-12:
                continue  # a body that does not move (the base) needs no track
            _continuous_quaternions(quat)
            clip = AnimationClip(fps=fps_int)
            for prop, jstype, values in (
                ("position", "vector3", np.round(pos, 6)),
                ("quaternion", "quaternion", np.round(quat, 7)),
            ):
                keep = _keyframes(values)
                clip.tracks[prop] = AnimationTrack(
                    prop, jstype, [frames[k] for k in keep], values[keep].tolist()
                )
            anim.clips[robot[name].path] = clip
        if payload is not None:
            carried = _sample_flags(times, payload, frame_times)
            # Only the changes (and both ends): a boolean track is a step function.
            keep = [0] + [k for k in range(1, n) if carried[k] != carried[k - 1]] + [n - 1]
            keep = sorted(set(keep))
            clip = AnimationClip(fps=fps_int)
            clip.tracks["visible"] = AnimationTrack(
                "visible", "boolean", keep, [bool(carried[k]) for k in keep]
            )
            anim.clips[self._payload_node().path] = clip
        return anim, n

    def load_run(
        self,
        times: Array,
        qs: Array,
        desired_path: Array | None,
        actual_path: Array | None,
        payload: NDArray[np.bool_] | None,
        payload_mass: float | None,
        fps: float,
        play: bool,
    ) -> int:
        if payload_mass is not None:
            self.set_payload(self.payload_visible, payload_mass)
        if desired_path is not None:
            self.draw_path("desired", desired_path, DESIRED_COLOR, 2.0)
        if actual_path is None:
            actual_path = np.array([self.platform_position(q) for q in qs])
        self.draw_path("actual", actual_path, ACTUAL_COLOR, 2.0)
        self.display(qs[0])
        self.set_payload(bool(payload[0]) if payload is not None else False)
        anim, n = self.animation(times, qs, payload, fps)
        self.vis.set_animation(anim, play=play, repetitions=1)
        return n


def _decimate(points: Array, limit: int) -> Array:
    """At most ``limit`` points of a polyline, evenly spaced in index, ends kept."""
    if len(points) <= limit:
        return points
    idx = np.unique(np.linspace(0, len(points) - 1, limit).round().astype(np.intp))
    return points[idx]


def _frame_times(times: Array, fps: float) -> Array:
    duration = float(times[-1] - times[0])
    n = int(math.floor(duration * fps + 1e-9)) + 1
    return times[0] + np.arange(n) / fps


def _resample(times: Array, qs: Array, at: Array) -> Array:
    """Linear interpolation of configurations (every Delta joint is one-dof)."""
    if times.size == 1:
        return np.repeat(qs[:1], at.size, axis=0)
    return np.column_stack([np.interp(at, times, qs[:, j]) for j in range(qs.shape[1])])


def _sample_flags(times: Array, flags: NDArray[np.bool_], at: Array) -> NDArray[np.bool_]:
    """Zero-order hold: the last recorded value at or before each time."""
    idx = np.clip(np.searchsorted(times, at, side="right") - 1, 0, times.size - 1)
    return flags[idx]


def _keyframes(values: Array, tol: float = 1e-9) -> NDArray[np.intp]:
    """Indices of the keys to keep: inside a run of equal values (a dwell, or a
    coordinate that never moves) only the run's ends matter for linear interpolation."""
    n = len(values)
    if n <= 2:
        return np.arange(n)
    same = np.abs(np.diff(values, axis=0)).max(axis=1) <= tol  # same[k]: k+1 equals k
    interior = same[:-1] & same[1:]  # key k+1 equals both neighbours
    keep = np.ones(n, dtype=bool)
    keep[1:-1] = ~interior
    return np.nonzero(keep)[0]


def _continuous_quaternions(quats: Array) -> None:
    """Flip signs in place so that consecutive quaternions are on the same hemisphere."""
    for k in range(1, len(quats)):
        if float(quats[k] @ quats[k - 1]) < 0.0:
            quats[k] *= -1.0


# ---------------------------------------------------------------------------
# the live viewer


class DeltaViewer:
    """A Meshcat viewer of the Delta, with its own server on loopback.

    Args:
        model: the robot (default: ``DeltaModel.load()``).
        host: address the web server listens on (default 127.0.0.1: this machine
            only; pass ``"0.0.0.0"`` to expose it on the network). The ZMQ command
            port always listens on loopback.
        port: first web port tried (default 7000); a taken port is skipped and the
            next free one used. Read :attr:`url` / :attr:`port`.
        open: open the page in the system's browser.
        zmq_url: attach to a running Meshcat server instead of starting one (it is
            then left running on close).
        timeout: seconds to wait for the server to start and for each answer.
        handle_signals: stop the server on SIGINT / SIGTERM (handlers chained to the
            previous ones). Pass False in notebooks that interrupt cells.

    Use it as a context manager, or call :meth:`close`. Errors from meshcat and
    ZMQ come out as :class:`~delta_pin.errors.ViewerError`.

    Coordinates: Meshcat's camera orbits its world origin, so the robot's base frame
    (the node ``/meshcat/delta``) is drawn 0.45 (L + l) above it, which puts the
    workspace in the middle of the view. Draw extra objects under
    ``viewer.visualizer["delta"]`` to place them in the robot's frame.

    While an animation loaded by :meth:`set_animation` plays in the page, it moves
    the robot there; :meth:`display` takes over once it has finished.
    """

    def __init__(
        self,
        model: DeltaModel | None = None,
        host: str = DEFAULT_HOST,
        port: int | None = None,
        open: bool = False,
        *,
        zmq_url: str | None = None,
        timeout: float = 20.0,
        handle_signals: bool = True,
    ) -> None:
        if not isinstance(host, str):
            raise InvalidParameterError("host", host, "an IP address or host name")
        first_port = _check_port(port)
        self.timeout = _positive("timeout", timeout)
        self.model = model if model is not None else DeltaModel.load()
        self.host = host
        self._server: _Server | None = None
        self._window: _ZmqWindow | None = None
        self._closed = False
        try:
            if zmq_url is None:
                self._server = _start_server(
                    host, first_port or DEFAULT_WEB_PORT, DEFAULT_ZMQ_PORT, self.timeout
                )
                _REGISTRY.add(self._server.proc, handle_signals)
                self._window = _ZmqWindow(
                    self._server.zmq_url, self._server.web_url, self.timeout, self._why_dead
                )
            else:
                self._window = _ZmqWindow(zmq_url, None, self.timeout)
            self._vis = meshcat.Visualizer(window=self._window)
            self._scene = _Scene(self._vis, self.model)
            self._scene.build()
            self.display(self.model.assemble(np.zeros(3)))
        except BaseException:
            self.close()
            raise
        if open:
            webbrowser.open(self.url, new=2)

    # ------------------------------------------------------------ properties

    @property
    def url(self) -> str:
        """The page to open in a browser (``http://127.0.0.1:<port>/static/``)."""
        self._check_open()
        assert self._window is not None
        return str(self._window.web_url)

    @property
    def port(self) -> int:
        """The web server's port."""
        return int(self.url.rsplit(":", 1)[1].split("/", 1)[0])

    @property
    def zmq_url(self) -> str:
        """The server's ZMQ command address (to attach another viewer)."""
        self._check_open()
        assert self._window is not None
        return str(self._window.zmq_url)

    @property
    def server_process(self) -> subprocess.Popen[bytes] | None:
        """The server's process (None when attached to a server we did not start)."""
        return self._server.proc if self._server is not None else None

    @property
    def visualizer(self) -> meshcat.Visualizer:
        """The underlying ``meshcat.Visualizer`` (for drawing extra objects)."""
        self._check_open()
        return self._vis

    @property
    def closed(self) -> bool:
        return self._closed

    def _why_dead(self) -> str | None:
        if self._server is not None and self._server.proc.poll() is not None:
            return (
                f"the meshcat server has stopped (exit code {self._server.proc.returncode})"
                + _log_tail(self._server.log, 500)
            )
        return None

    def _check_open(self) -> None:
        if self._closed:
            raise ViewerError("the viewer is closed")

    # ------------------------------------------------------------ drawing

    def display(self, q: ArrayLike) -> None:
        """Show a full configuration q (shape (nq,) = (21,)); any float dtype or list."""
        self._check_open()
        self._scene.display(_config(self.model, q))

    def display_actuated(self, q_act: ArrayLike) -> Array:
        """Show the closed configuration of the actuated angles q_act [rad]; returns it."""
        q = self.model.assemble(np.asarray(q_act, dtype=np.float64))
        self.display(q)
        return q

    def set_payload(self, visible: bool, mass: float | None = None) -> None:
        """Show (or hide) the payload under the platform; ``mass`` [kg] sets its size."""
        self._check_open()
        self._scene.set_payload(visible, mass)

    def draw_path(
        self,
        name: str,
        points: ArrayLike,
        color: int = ACTUAL_COLOR,
        linewidth: float = 2.0,
    ) -> None:
        """Draw (or replace) a polyline of platform positions, shape (N, 3) [m].

        ``color`` is 0xRRGGBB. WebGL draws lines one pixel wide whatever ``linewidth``.
        """
        self._check_open()
        if not isinstance(name, str) or not name or "/" in name:
            raise InvalidParameterError("name", name, "a non-empty name without '/'")
        self._scene.draw_path(name, _points(points, "points"), int(color), float(linewidth))

    def delete_path(self, name: str) -> None:
        """Remove a path drawn by :meth:`draw_path`."""
        self._check_open()
        self._scene.delete_path(name)

    def platform_position(self, q: ArrayLike) -> Array:
        """The platform centre [m] in configuration q (as drawn)."""
        return self._scene.platform_position(_config(self.model, q))

    # ------------------------------------------------------------ runs

    def stream(
        self,
        times: ArrayLike,
        qs: ArrayLike,
        speed: float = 1.0,
        *,
        desired_path: ArrayLike | None = None,
        actual_path: ArrayLike | None = None,
        payload: ArrayLike | None = None,
        payload_mass: float | None = None,
        fps: float = 60.0,
        draw_actual: bool = True,
    ) -> int:
        """Replay a recorded run live, paced by the wall clock.

        ``speed`` 1.0 is real time, 0.5 half speed, 2.0 twice as fast. Frames are
        interpolated at up to ``fps``; a slow link drops frames, never time. The
        paths are drawn first (``actual_path`` defaults to the platform's recorded
        positions when ``draw_actual``). Returns the number of frames shown.
        """
        self._check_open()
        t = _times(times)
        q = _configs(self.model, qs, t.size)
        speed = _positive("speed", speed)
        period = 1.0 / _positive("fps", fps)
        carried = _flags(payload, t.size, "payload") if payload is not None else None
        if payload_mass is not None:
            self._scene.set_payload(self._scene.payload_visible, payload_mass)
        if desired_path is not None:
            self._scene.draw_path(
                "desired", _points(desired_path, "desired_path"), DESIRED_COLOR, 2
            )
        if actual_path is not None:
            self._scene.draw_path("actual", _points(actual_path, "actual_path"), ACTUAL_COLOR, 2)
        elif draw_actual:
            xs = np.array([self._scene.platform_position(qk) for qk in q])
            self._scene.draw_path("actual", xs, ACTUAL_COLOR, 2)
        shown = 0
        start = time.perf_counter()
        duration = float(t[-1] - t[0])
        while True:
            elapsed = (time.perf_counter() - start) * speed
            sim_t = t[0] + min(elapsed, duration)
            self._scene.display(_resample(t, q, np.array([sim_t]))[0])
            if carried is not None:
                now = bool(_sample_flags(t, carried, np.array([sim_t]))[0])
                if now != self._scene.payload_visible:
                    self._scene.set_payload(now)
            shown += 1
            if elapsed >= duration:
                return shown
            next_wall = start + (elapsed + period * speed) / speed
            time.sleep(max(0.0, min(next_wall, start + duration / speed) - time.perf_counter()))

    def streamer(
        self, fps: float = 30.0, speed: float | None = 1.0, trace: bool = True
    ) -> LiveStreamer:
        """A :class:`LiveStreamer` on this viewer (for a simulation loop)."""
        return LiveStreamer(self, fps=fps, speed=speed, trace=trace)

    def set_animation(
        self,
        times: ArrayLike,
        qs: ArrayLike,
        desired_path: ArrayLike | None = None,
        actual_path: ArrayLike | None = None,
        payload_active: ArrayLike | None = None,
        fps: float = 30.0,
        *,
        payload_mass: float | None = None,
        play: bool = True,
    ) -> int:
        """Load the run as a Meshcat animation in the page (play/pause/scrub in the
        browser's "Animations" menu). Returns the number of frames."""
        self._check_open()
        run = _RunArgs.check(self.model, times, qs, desired_path, actual_path, payload_active, fps)
        return self._scene.load_run(*run.scene_args(payload_mass), play=play)

    def static_html(self) -> str:
        """The current scene (and animation) as one self-contained HTML page."""
        self._check_open()
        return str(self._vis.static_html())

    def export_html(
        self,
        path: str | os.PathLike[str],
        times: ArrayLike,
        qs: ArrayLike,
        desired_path: ArrayLike | None = None,
        actual_path: ArrayLike | None = None,
        payload_active: ArrayLike | None = None,
        fps: float = 30.0,
        *,
        payload_mass: float | None = None,
    ) -> Path:
        """:func:`export_html` with this viewer's model (the live scene is untouched)."""
        return export_html(
            path,
            times,
            qs,
            desired_path,
            actual_path,
            payload_active,
            fps,
            model=self.model,
            payload_mass=payload_mass,
        )

    def clients(self) -> int | None:
        """Number of browsers connected to the page (None for a foreign server)."""
        self._check_open()
        assert self._window is not None
        return self._window.clients()

    def wait_for_browser(self, timeout: float | None = None, poll: float = 0.1) -> bool:
        """Block until a browser shows the page; False after ``timeout`` seconds."""
        deadline = None if timeout is None else time.monotonic() + timeout
        while True:
            n = self.clients()
            if n is None:  # a stock meshcat server: its own (unbounded) wait
                assert self._window is not None
                self._window.wait()
                return True
            if n > 0:
                return True
            if deadline is not None and time.monotonic() >= deadline:
                return False
            time.sleep(poll)

    # ------------------------------------------------------------ lifecycle

    def close(self) -> None:
        """Stop the server (if this viewer started it). Idempotent."""
        if self._closed:
            return
        self._closed = True
        if self._window is not None:
            self._window.close()
        if self._server is not None:
            _stop_process(self._server.proc)
            _REGISTRY.remove(self._server.proc)
            try:
                self._server.log.close()
            except OSError:  # pragma: no cover
                pass

    def __enter__(self) -> DeltaViewer:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.close()

    def __del__(self) -> None:
        try:
            self.close()
        except Exception:  # pragma: no cover - interpreter shutdown
            pass

    def __repr__(self) -> str:
        if self._closed:
            return "<DeltaViewer (closed)>"
        return f"<DeltaViewer {self.url}>"


class LiveStreamer:
    """Feeds a running simulation to a viewer: call :meth:`update` at every step.

    Draws at most ``fps`` frames per second of wall time, so that a fast
    simulation is not slowed by the viewer. With ``speed`` (1.0 = real time) it
    also paces the simulation: :meth:`update` sleeps whenever simulated time runs
    ahead of ``speed`` x wall time. ``speed=None`` runs as fast as it can. With
    ``trace`` the platform's path is drawn as it goes (as "actual").
    """

    TRACE_PERIOD = 0.25  # [s] of wall time between redraws of the trace
    TRACE_POINTS = 4000  # the trace keeps at most this many points (decimated)

    def __init__(
        self,
        viewer: DeltaViewer,
        fps: float = 30.0,
        speed: float | None = 1.0,
        trace: bool = True,
    ) -> None:
        self.viewer = viewer
        self.period = 1.0 / _positive("fps", fps)
        self.speed = None if speed is None else _positive("speed", speed)
        self.trace = bool(trace)
        self.frames = 0
        self._t0: float | None = None
        self._wall0 = 0.0
        self._last_draw = -math.inf
        self._last_trace = -math.inf
        self._points: list[Array] = []
        self._pending: tuple[float, Array, bool | None] | None = None

    def update(self, t: float, q: ArrayLike, payload: bool | None = None) -> bool:
        """Offer the state at simulated time t [s]; returns True if it was drawn."""
        viewer = self.viewer
        viewer._check_open()
        qf = _config(viewer.model, q)
        t = float(t)
        now = time.perf_counter()
        if self._t0 is None:
            self._t0, self._wall0 = t, now
        if self.speed is not None:
            ahead = (t - self._t0) / self.speed - (now - self._wall0)
            if ahead > self.period:
                time.sleep(ahead)
                now = time.perf_counter()
        if now - self._last_draw < self.period:
            self._pending = (t, qf, payload)
            return False
        self._draw(qf, payload, now)
        return True

    def _draw(self, q: Array, payload: bool | None, now: float) -> None:
        scene = self.viewer._scene
        scene.display(q)
        if payload is not None and bool(payload) != scene.payload_visible:
            scene.set_payload(bool(payload))
        self._last_draw = now
        self._pending = None
        self.frames += 1
        if self.trace:
            self._points.append(scene.platform_position())
            if len(self._points) > self.TRACE_POINTS:
                self._points = self._points[::2]
            if now - self._last_trace >= self.TRACE_PERIOD:
                self._draw_trace(now)

    def _draw_trace(self, now: float) -> None:
        if self._points:
            self.viewer._scene.draw_path("actual", np.array(self._points), ACTUAL_COLOR, 2)
        self._last_trace = now

    def flush(self) -> None:
        """Draw the last state offered (and the whole trace)."""
        if self.viewer.closed:
            return
        if self._pending is not None:
            _, q, payload = self._pending
            self._draw(q, payload, time.perf_counter())
        if self.trace:
            self._draw_trace(time.perf_counter())

    def __enter__(self) -> LiveStreamer:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        if exc_type is None:
            self.flush()


# ---------------------------------------------------------------------------
# offline


@dataclass
class _RunArgs:
    times: Array
    qs: Array
    desired: Array | None
    actual: Array | None
    payload: NDArray[np.bool_] | None
    fps: float

    @classmethod
    def check(
        cls,
        model: DeltaModel,
        times: ArrayLike,
        qs: ArrayLike,
        desired_path: ArrayLike | None,
        actual_path: ArrayLike | None,
        payload_active: ArrayLike | None,
        fps: float,
    ) -> _RunArgs:
        t = _times(times)
        q = _configs(model, qs, t.size)
        fps = _positive("fps", fps)
        if abs(fps - round(fps)) > 1e-9:
            raise InvalidParameterError("fps", fps, "a whole number of frames per second")
        return cls(
            times=t,
            qs=q,
            desired=None if desired_path is None else _points(desired_path, "desired_path"),
            actual=None if actual_path is None else _points(actual_path, "actual_path"),
            payload=None if payload_active is None else _flags(payload_active, t.size),
            fps=fps,
        )

    def scene_args(self, payload_mass: float | None) -> tuple[Any, ...]:
        mass = None if payload_mass is None else _positive("payload_mass", payload_mass)
        return self.times, self.qs, self.desired, self.actual, self.payload, mass, self.fps


def scene_html(
    model: DeltaModel | None = None,
    q: ArrayLike | None = None,
    *,
    payload: bool = False,
    paths: Iterable[tuple[str, ArrayLike, int]] = (),
) -> str:
    """A self-contained HTML page of one configuration (default: home), no server."""
    dm = model if model is not None else DeltaModel.load()
    vis = meshcat.Visualizer(window=_OfflineWindow())
    scene = _Scene(vis, dm)
    scene.build()
    scene.display(_config(dm, dm.assemble(np.zeros(3)) if q is None else q))
    scene.set_payload(payload)
    for name, points, color in paths:
        scene.draw_path(name, _points(points, name), int(color), 2.0)
    return _titled(str(vis.static_html()), "delta-pin")


def export_html(
    path: str | os.PathLike[str],
    times: ArrayLike,
    qs: ArrayLike,
    desired_path: ArrayLike | None = None,
    actual_path: ArrayLike | None = None,
    payload_active: ArrayLike | None = None,
    fps: float = 30.0,
    *,
    model: DeltaModel | None = None,
    payload_mass: float | None = None,
    play: bool = True,
    title: str | None = None,
) -> Path:
    """Write a self-contained HTML animation of a run; plays in any browser, offline.

    Args:
        path: the ``.html`` file to write (atomically: a temporary file, then renamed).
        times: (N,) [s]; qs: (N, nq) full configurations.
        desired_path, actual_path: (M, 3) platform positions [m]; ``actual_path``
            defaults to the platform's positions in ``qs``.
        payload_active: (N,) booleans: the payload is drawn while True.
        fps: frames per second of the animation (a whole number); the run is
            resampled (linear interpolation) at that rate.
        model: the robot (default ``DeltaModel.load()``).
        payload_mass: sets the drawn payload's size [kg].
        play: start playing when the page opens.
        title: the page title (default: the file name).

    No Meshcat server is started. A 10 s run at 30 fps is about 1.4 MB.
    """
    dm = model if model is not None else DeltaModel.load()
    run = _RunArgs.check(dm, times, qs, desired_path, actual_path, payload_active, fps)
    vis = meshcat.Visualizer(window=_OfflineWindow())
    scene = _Scene(vis, dm)
    scene.build()
    scene.load_run(*run.scene_args(payload_mass), play=play)
    out = Path(path)
    html = _titled(str(vis.static_html()), title or f"delta-pin: {out.stem}")
    _write_atomic(out, html)
    return out


def _titled(html: str, title: str) -> str:
    import html as html_lib

    return html.replace("<title>MeshCat</title>", f"<title>{html_lib.escape(title)}</title>", 1)


def _write_atomic(path: Path, text: str) -> None:
    if not path.parent.is_dir():
        raise InvalidParameterError("path", str(path), "its folder must exist")
    write_text_atomic(path, text)


def export_file(
    run: str | os.PathLike[str],
    html: str | os.PathLike[str] | None = None,
    fps: float = 30.0,
    *,
    model: DeltaModel | None = None,
) -> Path:
    """Export a saved run (``.npz``, see :class:`RunRecord`) as an HTML animation.

    ``html`` defaults to the run's path with the suffix ``.html``.
    """
    dm = model if model is not None else DeltaModel.load()
    rec = RunRecord.load(run, nq=dm.model.nq)
    out = Path(run).with_suffix(".html") if html is None else Path(html)
    return export_html(
        out,
        rec.t,
        rec.q,
        rec.x_desired,
        rec.x,
        rec.payload,
        fps,
        model=dm,
        payload_mass=rec.payload_mass,
    )


def play_file(
    path: str | os.PathLike[str],
    speed: float = 1.0,
    *,
    viewer: DeltaViewer | None = None,
    model: DeltaModel | None = None,
    host: str = DEFAULT_HOST,
    port: int | None = None,
    open: bool = False,
    wait_for_browser: float | None = 0.0,
    repeat: int = 1,
    on_ready: Callable[[str], None] | None = None,
) -> int:
    """Replay a saved run (``.npz``, see :class:`RunRecord`) live in Meshcat.

    Uses ``viewer`` if given (left open), else starts one (closed on return, also
    on Ctrl-C). ``on_ready(url)`` is called once the page can be opened (print it).
    ``wait_for_browser``: seconds to wait for a browser to connect before playing
    (None: wait forever; 0: do not wait). ``repeat`` plays it that many times.
    Returns the number of frames shown.
    """
    if isinstance(repeat, bool) or not isinstance(repeat, int) or repeat < 1:
        raise InvalidParameterError("repeat", repeat, "a positive integer")
    speed = _positive("speed", speed)
    own = viewer is None
    dm = viewer.model if viewer is not None else (model if model is not None else DeltaModel.load())
    rec = RunRecord.load(path, nq=dm.model.nq)
    v = viewer if viewer is not None else DeltaViewer(dm, host=host, port=port, open=open)
    try:
        if on_ready is not None:
            on_ready(v.url)
        if wait_for_browser is None or wait_for_browser > 0:
            v.wait_for_browser(wait_for_browser)
        shown = 0
        for _ in range(repeat):
            shown += v.stream(
                rec.t,
                rec.q,
                speed,
                desired_path=rec.x_desired,
                actual_path=rec.x,
                payload=rec.payload,
                payload_mass=rec.payload_mass,
            )
        return shown
    finally:
        if own:
            v.close()
