"""The Meshcat server: a child process on loopback, the registry that stops it, orphan search.

Design notes (why the server is ours, how it is stopped): ``docs/viewer.md``.
"""

from __future__ import annotations

import atexit
import contextlib
import os
import selectors
import signal
import socket
import subprocess
import sys
import tempfile
import threading
import time
from dataclasses import dataclass
from pathlib import Path
from types import FrameType
from typing import IO, Any

from ..errors import ViewerError
from ._meshcat import meshcat

__all__ = [
    "DEFAULT_HOST",
    "DEFAULT_WEB_PORT",
    "DEFAULT_ZMQ_PORT",
    "RESOLVE_TIMEOUT",
    "check_host",
    "Server",
    "start_server",
    "stop_server",
    "log_tail",
    "running_servers",
]

#: Address the web server listens on unless told otherwise.
DEFAULT_HOST = "127.0.0.1"
#: First ports tried by a new server (the next free ones are taken if these are busy).
DEFAULT_WEB_PORT = 7000
DEFAULT_ZMQ_PORT = 6000
#: Longest wait for the web host's name to resolve [s].
RESOLVE_TIMEOUT = 5.0

_VALID_HOST = (
    "an IP address or host name of this machine, without a port (127.0.0.1, the default, "
    "serves this machine only; 0.0.0.0 every network interface)"
)

_SERVER_MARKER = "# delta-pin meshcat server"

# Meshcat's ZMQ/websocket bridge, changed so that: the web server listens on the given
# address only; ZMQ binds to loopback; the process exits when its parent is gone (stdin
# closed or parent pid changed); "clients" answers the number of connected browsers.
# argv: web host, ZMQ port, web port, parent pid (last: running_servers reads it).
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


class _Registry:
    """The servers this process started, and the SIGINT / SIGTERM handlers that stop them
    (installed with the first server, chained to the previous ones, removed with the last)."""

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


#: The viewer's only module-level state: what atexit and the signal handlers stop.
_REGISTRY = _Registry()


def _stop_process(proc: subprocess.Popen[bytes]) -> None:
    """Kill a server process and reap it (idempotent)."""
    if proc.poll() is None:
        with contextlib.suppress(OSError):  # already gone
            proc.kill()
    with contextlib.suppress(subprocess.TimeoutExpired):  # pragma: no cover - unkillable
        proc.wait(timeout=5.0)
    for stream in (proc.stdin, proc.stdout):
        if stream is not None:
            with contextlib.suppress(OSError):
                stream.close()


@dataclass
class Server:
    """A running server: its process, addresses, and the temporary file of its stderr."""

    proc: subprocess.Popen[bytes]
    zmq_url: str
    web_url: str
    log: IO[bytes]

    def dead(self) -> str | None:
        """Why the server is gone (exit code and the end of its log), or None if alive."""
        if self.proc.poll() is None:
            return None
        return f"the meshcat server has stopped (exit code {self.proc.returncode})" + log_tail(
            self.log, 500
        )


def check_host(host: str, timeout: float = RESOLVE_TIMEOUT) -> None:
    """:class:`~delta_pin.errors.ViewerError` at once unless the web server can listen on
    ``host``: the name resolves within ``timeout`` seconds to an address of this machine."""
    found: dict[str, Any] = {}
    name = repr(host if len(host) <= 80 else host[:77] + "...")

    def resolve() -> None:
        try:
            found["infos"] = socket.getaddrinfo(
                host, None, type=socket.SOCK_STREAM, flags=socket.AI_PASSIVE
            )
        except (OSError, UnicodeError, ValueError) as exc:
            found["error"] = exc

    # getaddrinfo cannot be interrupted: it waits in a thread left behind on a timeout.
    worker = threading.Thread(target=resolve, name="delta-pin resolve host", daemon=True)
    worker.start()
    worker.join(timeout)
    if worker.is_alive():
        raise ViewerError(f"host {name} did not resolve within {timeout:g} s: {_VALID_HOST}")
    if "error" in found:
        exc = found["error"]
        why = exc.strerror if isinstance(exc, OSError) and exc.strerror else exc
        raise ViewerError(f"host {name} does not resolve ({why}): {_VALID_HOST}") from exc
    infos = found["infos"]
    last: OSError | None = None
    for family, kind, proto, _, address in infos:
        try:
            with socket.socket(family, kind, proto) as probe:
                probe.bind(address)  # port 0: any free one, released at once
            return
        except OSError as exc:
            last = exc
    addresses = ", ".join(sorted({str(info[4][0]) for info in infos}))
    why = f" ({last.strerror})" if last is not None and last.strerror else ""
    raise ViewerError(
        f"host {name} ({addresses}) is not an address of this machine{why}: {_VALID_HOST}"
    )


def start_server(
    host: str, port: int, zmq_port: int, timeout: float, handle_signals: bool
) -> Server:
    """Start a server (web on ``host``, first ports ``port`` / ``zmq_port`` tried) and
    register it; :class:`~delta_pin.errors.ViewerError` if it fails or takes over
    ``timeout`` seconds."""
    env = dict(os.environ)
    meshcat_root = os.path.dirname(os.path.dirname(os.path.abspath(meshcat.__file__)))
    env["PYTHONPATH"] = os.pathsep.join(p for p in (meshcat_root, env.get("PYTHONPATH")) if p)
    log = tempfile.TemporaryFile()
    args = [sys.executable, "-u", "-c", _SERVER_SCRIPT, host, str(zmq_port), str(port)]
    args.append(str(os.getpid()))  # last: running_servers reads it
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
    _REGISTRY.add(proc, handle_signals)
    return Server(proc, zmq_url, web_url, log)


def stop_server(server: Server) -> None:
    """Stop and unregister a server started by :func:`start_server` (idempotent)."""
    _stop_process(server.proc)
    _REGISTRY.remove(server.proc)
    with contextlib.suppress(OSError):
        server.log.close()


def _read_urls(proc: subprocess.Popen[bytes], log: IO[bytes], timeout: float) -> tuple[str, str]:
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
                    f"the meshcat server did not start within {timeout:g} s{log_tail(log)}"
                )
            chunk = os.read(proc.stdout.fileno(), 4096)
            if not chunk:
                _stop_process(proc)
                raise ViewerError(
                    f"the meshcat server exited (code {proc.returncode}){log_tail(log)}"
                )
            buffer += chunk
            *done, buffer = buffer.split(b"\n")
            lines.extend(line.decode("utf-8", "replace").strip() for line in done)
    values = dict(line.split("=", 1) for line in lines if "=" in line)
    if "zmq_url" not in values or "web_url" not in values:
        raise ViewerError(f"unexpected output from the meshcat server: {lines}{log_tail(log)}")
    return values["zmq_url"], values["web_url"]


def log_tail(log: IO[bytes], limit: int = 2000) -> str:
    """``":\\n"`` and the last ``limit`` characters of a server's log ("" if empty)."""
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
            raw = (entry / "cmdline").read_bytes().split(b"\0")
            status = (entry / "stat").read_text()
        except OSError:
            continue
        if status.rsplit(")", 1)[-1].split()[0] == "Z":
            continue  # a zombie is dead, only not reaped yet
        argv = [a.decode("utf-8", "replace") for a in raw if a]
        if not any(a.startswith(_SERVER_MARKER) for a in argv):
            continue
        if parent is not None and argv[-1] != str(parent):
            continue
        found.append(int(entry.name))
    return sorted(found)
