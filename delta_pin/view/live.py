"""The live viewer: :class:`DeltaViewer`, a Meshcat page served from this machine, and
:class:`LiveStreamer`, which feeds it a running simulation."""

from __future__ import annotations

import math
import subprocess
import time
import webbrowser
from types import TracebackType

import numpy as np
from numpy.typing import ArrayLike

from ..errors import InvalidParameterError, ViewerError
from ..robot.model import DeltaModel
from ..typing import Array
from ..validation import (
    array,
    non_negative,
    positive,
    positive_int,
    positive_or_none,
    real,
    vector,
)
from ._meshcat import meshcat
from .animation import (
    MAX_FRAMES,
    Run,
    draw_paths,
    frame_count,
    load_run,
    replay,
    robot_model,
    whole_fps,
)
from .scene import ACTUAL_COLOR, Scene
from .server import (
    DEFAULT_HOST,
    DEFAULT_WEB_PORT,
    DEFAULT_ZMQ_PORT,
    RESOLVE_TIMEOUT,
    Server,
    check_host,
    start_server,
    stop_server,
)
from .window import ZmqWindow

__all__ = ["DeltaViewer", "LiveStreamer", "MAX_TIMEOUT"]

#: Longest ``timeout`` a viewer accepts [s] (ZMQ counts milliseconds in 32 bits).
MAX_TIMEOUT = 86_400.0


class DeltaViewer:
    """A Meshcat viewer of the Delta, with its own server on loopback.

    Args:
        model: the robot (default: ``DeltaModel.load()``).
        host: address the web server listens on (default 127.0.0.1: this machine
            only; ``"0.0.0.0"`` exposes it on the network). The ZMQ command port
            always listens on loopback. A name that does not resolve (within
            :data:`~delta_pin.view.server.RESOLVE_TIMEOUT`) to an address of this
            machine is a :class:`~delta_pin.errors.ViewerError` at once.
        port: first web port tried (default 7000); a taken port is skipped. Read
            :attr:`url` / :attr:`port`.
        open: open the page in the system's browser.
        zmq_url: attach to a running Meshcat server instead of starting one (left
            running on close).
        timeout: seconds to wait for the server to start and for each answer
            (at most :data:`MAX_TIMEOUT`).
        handle_signals: stop the server on SIGINT / SIGTERM (chained to the previous
            handlers). Pass False in notebooks that interrupt cells.

    A context manager; or call :meth:`close` (also run at exit and on the signals).
    Errors from meshcat and ZMQ come out as :class:`~delta_pin.errors.ViewerError`.
    Extra objects drawn under ``viewer.visualizer["delta"]`` are in the robot's base
    frame. An animation loaded by :meth:`set_animation` moves the robot in the page
    while it plays; :meth:`display` takes over once it has finished.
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
        self._server: Server | None = None
        self._window: ZmqWindow | None = None
        self._closed = True  # until the options are checked: close() has nothing to do
        if not isinstance(host, str):
            raise InvalidParameterError("host", host, "an IP address or host name")
        first_port = None if port is None else positive_int("port", port, 1, 65535)
        timeout = positive("timeout", timeout, "s")
        if timeout > MAX_TIMEOUT:
            raise InvalidParameterError(
                "timeout", timeout, f"a number of seconds <= {MAX_TIMEOUT:g}"
            )
        if zmq_url is not None and not isinstance(zmq_url, str):
            raise InvalidParameterError(
                "zmq_url", zmq_url, "a ZMQ address like tcp://127.0.0.1:6000"
            )
        if zmq_url is None:
            check_host(host, min(timeout, RESOLVE_TIMEOUT))
        self.model = robot_model(model)
        self._closed = False
        try:
            if zmq_url is None:
                self._server = start_server(
                    host, first_port or DEFAULT_WEB_PORT, DEFAULT_ZMQ_PORT, timeout, handle_signals
                )
                server = self._server
                self._window = ZmqWindow(server.zmq_url, server.web_url, timeout, server.dead)
            else:
                self._window = ZmqWindow(zmq_url, None, timeout)
            self._vis = meshcat.Visualizer(window=self._window)
            self._scene = Scene(self._vis, self.model)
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
        return str(self._open_window().web_url)

    @property
    def port(self) -> int:
        """The web server's port."""
        return int(self.url.rsplit(":", 1)[1].split("/", 1)[0])

    @property
    def zmq_url(self) -> str:
        """The server's ZMQ command address (to attach another viewer)."""
        return str(self._open_window().zmq_url)

    @property
    def server_process(self) -> subprocess.Popen[bytes] | None:
        """The server's process (None when attached to a server we did not start)."""
        return self._server.proc if self._server is not None else None

    @property
    def visualizer(self) -> meshcat.Visualizer:
        """The underlying ``meshcat.Visualizer`` (for drawing extra objects)."""
        self._open_window()
        return self._vis

    @property
    def closed(self) -> bool:
        """True once :meth:`close` has run."""
        return self._closed

    def _open_window(self) -> ZmqWindow:
        if self._closed or self._window is None:
            raise ViewerError("the viewer is closed")
        return self._window

    def _drawing(self) -> Scene:
        """The scene (ViewerError once closed); also used by :class:`LiveStreamer`."""
        self._open_window()
        return self._scene

    # ------------------------------------------------------------ drawing

    def display(self, q: ArrayLike) -> None:
        """Show a full configuration q, shape (nq,) = (21,) [rad]; any float dtype or a list."""
        self._drawing().display(vector("q", q, self.model.model.nq, "rad"))

    def display_actuated(self, q_act: ArrayLike) -> Array:
        """Show the closed configuration of the actuated angles q_act (3,) [rad]; returns it."""
        q = self.model.assemble(vector("q_act", q_act, 3, "rad"))
        self.display(q)
        return q

    def set_payload(self, visible: bool, mass: float | None = None) -> None:
        """Show (or hide) the payload under the platform; ``mass`` [kg] sets its size."""
        if not isinstance(visible, (bool, np.bool_)):
            raise InvalidParameterError("visible", visible, "True or False (the size is mass=)")
        self._drawing().set_payload(bool(visible), positive_or_none("mass", mass, "kg"))

    def draw_path(
        self, name: str, points: ArrayLike, color: int = ACTUAL_COLOR, linewidth: float = 2.0
    ) -> None:
        """Draw (or replace) a polyline of platform positions, shape (N, 3) [m].

        ``color`` is 0xRRGGBB. WebGL draws lines one pixel wide whatever ``linewidth``.
        """
        if not isinstance(name, str) or not name or "/" in name:
            raise InvalidParameterError("name", name, "a non-empty name without '/'")
        path = array("points", points, (None, 3), "m")
        rgb = positive_int("color", color, 0, 0xFFFFFF)
        self._drawing().draw_path(name, path, rgb, positive("linewidth", linewidth, "px"))

    def delete_path(self, name: str) -> None:
        """Remove a path drawn by :meth:`draw_path`."""
        self._drawing().delete_path(name)

    def platform_position(self, q: ArrayLike) -> Array:
        """The platform centre [m] in configuration q (as drawn)."""
        return self._drawing().platform_position(vector("q", q, self.model.model.nq, "rad"))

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
        """Replay a recorded run live, paced by the wall clock; returns the frames shown.

        ``times`` (N,) [s], ``qs`` (N, nq). ``speed`` 1.0 is real time, 2.0 twice as
        fast. Frames are interpolated at up to ``fps``; a slow link drops frames,
        never time. The paths are drawn first (``actual_path`` defaults to the
        platform's recorded positions when ``draw_actual``).
        """
        scene = self._drawing()
        run = Run.check(
            self.model, times, qs, desired_path, actual_path, payload, payload_mass, "payload"
        )
        speed = positive("speed", speed)
        period = 1.0 / positive("fps", fps, "1/s")
        draw_paths(scene, run, draw_actual)
        return replay(scene, run, speed, period)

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
        max_frames: int = MAX_FRAMES,
    ) -> int:
        """Load a run as a Meshcat animation in the page (play, pause and scrub in the
        browser's "Animations" menu); arguments as for :func:`export_html`. Returns
        the number of frames."""
        rate = whole_fps(fps)
        run = Run.check(
            self.model, times, qs, desired_path, actual_path, payload_active, payload_mass
        )
        frames = frame_count(run.times, rate, max_frames)
        return load_run(self._drawing(), run, rate, bool(play), frames)

    def static_html(self) -> str:
        """The current scene (and animation) as one self-contained HTML page."""
        self._open_window()
        return str(self._vis.static_html())

    def clients(self) -> int | None:
        """Number of browsers showing the page (None for a server we did not start)."""
        return self._open_window().clients()

    def wait_for_browser(self, timeout: float | None = None, poll: float = 0.1) -> bool:
        """Block until a browser shows the page; False after ``timeout`` seconds.

        ``poll`` [s]: interval between checks (a foreign server: its own wait, no timeout).
        """
        timeout = None if timeout is None else non_negative("timeout", timeout, "s")
        poll = positive("poll", poll, "s")
        deadline = None if timeout is None else time.monotonic() + timeout
        while True:
            n = self.clients()
            if n is None:
                self._open_window().wait()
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
            stop_server(self._server)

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
        return "<DeltaViewer (closed)>" if self._closed else f"<DeltaViewer {self.url}>"


class LiveStreamer:
    """Feeds a running simulation to a viewer: call :meth:`update` at every step.

    Draws at most ``fps`` frames per second of wall time, so that a fast simulation
    is not slowed by the viewer. With ``speed`` (1.0 = real time) it also paces the
    simulation: :meth:`update` sleeps whenever simulated time runs ahead of ``speed``
    x wall time; ``speed=None`` runs as fast as it can. With ``trace`` the platform's
    path is drawn as it goes (as "actual"). As a context manager it :meth:`flush`-es
    on a normal exit.
    """

    TRACE_PERIOD = 0.25  #: [s] of wall time between redraws of the trace
    TRACE_POINTS = 4000  #: the trace keeps at most this many points (decimated)

    def __init__(
        self,
        viewer: DeltaViewer,
        fps: float = 30.0,
        speed: float | None = 1.0,
        trace: bool = True,
    ) -> None:
        if not isinstance(viewer, DeltaViewer):
            raise InvalidParameterError("viewer", viewer, "a DeltaViewer")
        self.viewer = viewer
        self.period = 1.0 / positive("fps", fps, "1/s")
        self.speed = positive_or_none("speed", speed)
        self.trace = bool(trace)
        #: frames drawn so far
        self.frames = 0
        self._t0: float | None = None
        self._wall0 = 0.0
        self._last_draw = -math.inf
        self._last_trace = -math.inf
        self._points: list[Array] = []
        self._pending: tuple[Array, bool | None] | None = None

    def update(self, t: float, q: ArrayLike, payload: bool | None = None) -> bool:
        """Offer the full configuration q (nq,) at simulated time t [s] (``payload``: shown
        or not; None leaves it). Returns True if it was drawn."""
        self.viewer._drawing()  # ViewerError once the viewer is closed
        qf = vector("q", q, self.viewer.model.model.nq, "rad")
        t = real("t", t, "s")
        now = time.perf_counter()
        if self._t0 is None:
            self._t0, self._wall0 = t, now
        if self.speed is not None:
            ahead = (t - self._t0) / self.speed - (now - self._wall0)
            if ahead > self.period:
                time.sleep(ahead)
                now = time.perf_counter()
        if now - self._last_draw < self.period:
            self._pending = (qf, payload)
            return False
        self._draw(qf, payload, now)
        return True

    def _draw(self, q: Array, payload: bool | None, now: float) -> None:
        scene = self.viewer._drawing()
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
            self.viewer._drawing().draw_path("actual", np.array(self._points), ACTUAL_COLOR)
        self._last_trace = now

    def flush(self) -> None:
        """Draw the last state offered (and the whole trace); nothing once the viewer is closed."""
        if self.viewer.closed:
            return
        if self._pending is not None:
            self._draw(*self._pending, time.perf_counter())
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
