"""Runs outside Python: a self-contained HTML page (no server), and a saved run
(:class:`~delta_pin.sim.runfile.RunRecord`) exported or replayed live."""

from __future__ import annotations

import html as html_lib
import os
from collections.abc import Callable, Iterable
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike

from ..errors import InvalidParameterError, ModelFileError
from ..files import atomic_write
from ..robot.model import DeltaModel
from ..sim.runfile import MAX_BYTES, RunRecord, warn_open_loops
from ..validation import array, file_path, non_negative, positive, positive_int, vector
from ._meshcat import meshcat
from .animation import MAX_FRAMES, Run, frame_count, load_run, robot_model, whole_fps
from .live import DeltaViewer
from .scene import Scene
from .server import DEFAULT_HOST
from .window import OfflineWindow

__all__ = ["scene_html", "export_html", "export_file", "play_file", "hold"]


def _offline_scene(model: DeltaModel) -> Scene:
    scene = Scene(meshcat.Visualizer(window=OfflineWindow()), model)
    scene.build()
    return scene


def _page(scene: Scene, title: str) -> str:
    """The scene as one HTML page (Meshcat's JavaScript inline) titled ``title``."""
    page = str(scene.vis.static_html())
    return page.replace("<title>MeshCat</title>", f"<title>{html_lib.escape(title)}</title>", 1)


def scene_html(
    model: DeltaModel | None = None,
    q: ArrayLike | None = None,
    *,
    payload: bool = False,
    paths: Iterable[tuple[str, ArrayLike, int]] = (),
) -> str:
    """A self-contained HTML page of one full configuration q (nq,) (default: home).

    ``paths``: (name, points (N, 3) [m], colour 0xRRGGBB) polylines to draw. No server.
    """
    dm = robot_model(model)
    home = vector("q", dm.assemble(np.zeros(3)) if q is None else q, dm.model.nq, "rad")
    if not isinstance(payload, (bool, np.bool_)):
        raise InvalidParameterError("payload", payload, "True or False")
    drawn = []
    for entry in paths:
        if not (isinstance(entry, tuple) and len(entry) == 3):
            raise InvalidParameterError("paths", entry, "(name, points (N, 3) [m], 0xRRGGBB)")
        name, points, color = entry
        if not isinstance(name, str) or not name or "/" in name:
            raise InvalidParameterError("name", name, "a non-empty name without '/'")
        rgb = positive_int("color", color, 0, 0xFFFFFF)
        drawn.append((name, array(name, points, (None, 3), "m"), rgb))
    scene = _offline_scene(dm)
    scene.display(home)
    scene.set_payload(bool(payload))
    for name, points, rgb in drawn:
        scene.draw_path(name, points, rgb)
    return _page(scene, "delta-pin")


def _output(name: str, path: object) -> Path:
    return file_path(name, path)


def _same_file(a: Path, b: Path) -> bool:
    try:
        return a.resolve() == b.resolve()
    except (OSError, ValueError, RuntimeError):  # unresolvable: the writer will say why
        return False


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
    max_frames: int = MAX_FRAMES,
) -> Path:
    """Write a self-contained HTML animation of a run; plays in any browser, offline.

    Args:
        path: the ``.html`` file to write (atomically; its folder is created).
        times: (N,) [s], non-decreasing; qs: (N, nq) full configurations [rad].
        desired_path, actual_path: (M, 3) platform positions [m]; ``actual_path``
            defaults to the platform's positions in ``qs``.
        payload_active: (N,) booleans: the payload is drawn while True.
        fps: frames per second of the animation (a whole number); the run is
            resampled (linear interpolation) at that rate.
        model: the robot (default ``DeltaModel.load()``).
        payload_mass: sets the drawn payload's size [kg].
        play: start playing when the page opens.
        title: the page title (default: ``delta-pin: <file stem>``).
        max_frames: most frames accepted (default :data:`~delta_pin.view.animation.MAX_FRAMES`).

    The inputs and then the output location are checked before the page is built
    (:class:`~delta_pin.errors.ModelFileError` for a location that cannot be written).
    No Meshcat server is started (file sizes: docs/meshcat.md).
    """
    out = _output("path", path)
    if title is not None and not isinstance(title, str):
        raise InvalidParameterError("title", title, "a string, or None for the file's stem")
    dm = robot_model(model)
    rate = whole_fps(fps)
    run = Run.check(dm, times, qs, desired_path, actual_path, payload_active, payload_mass)
    frames = frame_count(run.times, rate, max_frames)
    warn_open_loops(dm, run.times, run.qs, f"export_html {out.name}")
    with atomic_write(out) as fh:  # fails here, before the work, if out cannot be written
        scene = _offline_scene(dm)
        load_run(scene, run, rate, bool(play), frames)
        page = _page(scene, title or f"delta-pin: {out.stem}")
        try:
            fh.write(page)
        except OSError as exc:  # e.g. the disk is full
            raise ModelFileError(out, f"cannot write: {exc.strerror or exc}") from exc
    return out


def export_file(
    run: str | os.PathLike[str],
    html: str | os.PathLike[str] | None = None,
    fps: float = 30.0,
    *,
    model: DeltaModel | None = None,
    max_bytes: int = MAX_BYTES,
    max_frames: int = MAX_FRAMES,
) -> Path:
    """Export a saved run (``.npz``, read by :meth:`RunRecord.load` with ``max_bytes``) as an
    HTML animation (:func:`export_html`).

    ``html`` defaults to the run's path with the suffix ``.html``; it may not be the run file.
    """
    source = _output("run", run)
    chosen = None if html is None else _output("html", html)
    dm = robot_model(model)
    rec = RunRecord.load(source, nq=dm.model.nq, max_bytes=max_bytes)
    out = source.with_suffix(".html") if chosen is None else chosen
    if _same_file(out, source):
        raise InvalidParameterError("html", str(out), "a file other than the run file it exports")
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
        max_frames=max_frames,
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
    max_bytes: int = MAX_BYTES,
    on_done: Callable[[DeltaViewer], None] | None = None,
) -> int:
    """Replay a saved run (``.npz``, read by :meth:`RunRecord.load` with ``max_bytes``) live
    in Meshcat (:meth:`DeltaViewer.stream`).

    Uses ``viewer`` if given (left open), else starts one (closed on return, also
    on Ctrl-C). ``on_ready(url)`` is called once the page can be opened.
    ``wait_for_browser``: seconds to wait for a browser before playing (None:
    forever; 0: do not wait). ``repeat``: times to play it. ``on_done(viewer)`` is called
    after the playback, the page still served (e.g. :func:`hold`, to keep it until Ctrl-C).
    Returns the frames shown. The file and the options are checked before a server is
    started.
    """
    repeat = positive_int("repeat", repeat)
    speed = positive("speed", speed)
    wait = (
        None
        if wait_for_browser is None
        else non_negative("wait_for_browser", wait_for_browser, "s")
    )
    if on_ready is not None and not callable(on_ready):
        raise InvalidParameterError("on_ready", on_ready, "a function of the page's URL, or None")
    if on_done is not None and not callable(on_done):
        raise InvalidParameterError("on_done", on_done, "a function of the viewer, or None")
    if viewer is not None and not isinstance(viewer, DeltaViewer):
        raise InvalidParameterError("viewer", viewer, "a DeltaViewer, or None to start one")
    own = viewer is None
    dm = viewer.model if viewer is not None else robot_model(model)
    rec = RunRecord.load(path, nq=dm.model.nq, max_bytes=max_bytes)
    v = viewer if viewer is not None else DeltaViewer(dm, host=host, port=port, open=open)
    try:
        if on_ready is not None:
            on_ready(v.url)
        if wait is None or wait > 0:
            v.wait_for_browser(wait)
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
        if on_done is not None:
            on_done(v)
        return shown
    finally:
        if own:
            v.close()


def hold(viewer: DeltaViewer, poll: float = 0.2) -> None:
    """Keep ``viewer``'s page served until Ctrl-C (returns normally then) or until its server
    stops (:class:`~delta_pin.errors.ViewerError`); SIGTERM (:class:`~delta_pin.files.Terminated`)
    propagates. ``poll`` [s]: interval between checks of the server."""
    import time

    from ..errors import ViewerError
    from ..files import Terminated

    poll = positive("poll", poll, "s")
    proc = viewer.server_process
    try:
        while proc is None or proc.poll() is None:
            time.sleep(poll)
    except Terminated:
        raise
    except KeyboardInterrupt:
        return
    raise ViewerError(f"the meshcat server stopped (exit code {proc.returncode})")
