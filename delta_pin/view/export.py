"""Runs outside Python: a self-contained HTML page (no server), and a saved run
(:class:`~delta_pin.sim.record.RunRecord`) exported or replayed live."""

from __future__ import annotations

import html as html_lib
import os
from collections.abc import Callable, Iterable
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike

from ..errors import InvalidParameterError
from ..files import write_text_atomic
from ..robot.model import DeltaModel
from ..sim.record import RunRecord
from ..validation import array, positive, positive_int, vector
from ._meshcat import meshcat
from .animation import Run, load_run, whole_fps
from .live import DeltaViewer
from .scene import Scene
from .server import DEFAULT_HOST
from .window import OfflineWindow

__all__ = ["scene_html", "export_html", "export_file", "play_file"]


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
    dm = model if model is not None else DeltaModel.load()
    scene = _offline_scene(dm)
    home = dm.assemble(np.zeros(3)) if q is None else q
    scene.display(vector("q", home, dm.model.nq, "rad"))
    scene.set_payload(payload)
    for name, points, color in paths:
        scene.draw_path(name, array(name, points, (None, 3), "m"), int(color))
    return _page(scene, "delta-pin")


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
        path: the ``.html`` file to write (atomically); its folder must exist.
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

    No Meshcat server is started (file sizes: README, "Watching and sharing the motion").
    """
    dm = model if model is not None else DeltaModel.load()
    rate = whole_fps(fps)
    run = Run.check(dm, times, qs, desired_path, actual_path, payload_active, payload_mass)
    out = Path(path)
    if not out.parent.is_dir():
        raise InvalidParameterError("path", str(out), "its folder must exist")
    scene = _offline_scene(dm)
    load_run(scene, run, rate, play)
    write_text_atomic(out, _page(scene, title or f"delta-pin: {out.stem}"))
    return out


def export_file(
    run: str | os.PathLike[str],
    html: str | os.PathLike[str] | None = None,
    fps: float = 30.0,
    *,
    model: DeltaModel | None = None,
) -> Path:
    """Export a saved run (``.npz``) as an HTML animation (:func:`export_html`).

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
    """Replay a saved run (``.npz``) live in Meshcat (:meth:`DeltaViewer.stream`).

    Uses ``viewer`` if given (left open), else starts one (closed on return, also
    on Ctrl-C). ``on_ready(url)`` is called once the page can be opened.
    ``wait_for_browser``: seconds to wait for a browser before playing (None:
    forever; 0: do not wait). ``repeat``: times to play it. Returns the frames shown.
    """
    repeat = positive_int("repeat", repeat)
    speed = positive("speed", speed)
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
