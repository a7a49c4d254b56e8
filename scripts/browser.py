"""Headless Chromium for pictures of the viewer's pages (tests, the documentation's screenshot).

Drives Debian's ``chromium`` (``apt-get install chromium``; never a downloaded
browser) through Playwright, with the flags that make it render WebGL in
software (SwiftShader through ANGLE), a throwaway profile, and HOME / XDG_*
pointing into a temporary folder. Everything runs under a deadline: a watchdog
kills the browser (the processes started with this session's profile, by pid)
if the session overruns.

- :class:`HeadlessChromium`: a browser session (context manager).
- :class:`MeshcatPage`: a loaded Meshcat page (exported HTML or a live viewer):
  wait for the scene, seek the animation, project a node to pixels, screenshot.
- :func:`screenshot`: one call, one picture.
- :func:`distinct_colours`, :func:`changed_region`: pixel statistics.
"""

from __future__ import annotations

import os
import shutil
import signal
import tempfile
import threading
import time
from collections.abc import Sequence
from dataclasses import dataclass
from io import BytesIO
from pathlib import Path
from types import TracebackType
from typing import Any

import numpy as np
from numpy.typing import NDArray

from delta_pin.errors import OptionalDependencyError, ViewerError

__all__ = [
    "CHROMIUM_FLAGS",
    "find_chromium",
    "missing_browser_reason",
    "HeadlessChromium",
    "MeshcatPage",
    "screenshot",
    "distinct_colours",
    "changed_region",
    "Region",
]

Image = NDArray[np.uint8]

#: Flags that make Debian's chromium render Meshcat headless (see REFERENCE.md).
#: ``--use-gl=swiftshader`` instead of ANGLE gives a blank page.
CHROMIUM_FLAGS: tuple[str, ...] = (
    "--headless",
    "--no-sandbox",
    "--use-angle=swiftshader",
    "--enable-unsafe-swiftshader",
    "--disable-gpu",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--no-first-run",
    "--disable-dev-shm-usage",
)

_CANDIDATES = ("chromium", "chromium-browser")
_DEFAULT_PATHS = ("/usr/bin/chromium", "/usr/bin/chromium-browser")
#: Node path of the robot in delta-pin's Meshcat scene.
ROBOT_PATH: tuple[str, ...] = ("meshcat", "delta", "robot")


def find_chromium() -> str | None:
    """Path of a system Chromium: $DELTA_PIN_CHROMIUM, then ``chromium`` on PATH, then
    /usr/bin/chromium. None when there is none."""
    env = os.environ.get("DELTA_PIN_CHROMIUM")
    if env:
        return env if os.access(env, os.X_OK) else None
    for name in _CANDIDATES:
        found = shutil.which(name)
        if found:
            return found
    for path in _DEFAULT_PATHS:
        if os.access(path, os.X_OK):
            return path
    return None


def _have_playwright() -> bool:
    try:
        import playwright.sync_api  # noqa: F401
    except ImportError:
        return False
    return True


def missing_browser_reason() -> str | None:
    """Why screenshots cannot be taken here (None when they can)."""
    if find_chromium() is None:
        return "chromium not found: apt-get install chromium"
    if not _have_playwright():
        return "playwright not installed: pip install playwright (no 'playwright install')"
    return None


def _profile_pids(marker: str) -> list[int]:
    """Pids of live processes whose command line contains ``marker`` (our profile dir)."""
    pids: list[int] = []
    me = os.getpid()
    for entry in Path("/proc").iterdir() if Path("/proc").is_dir() else ():
        if not entry.name.isdigit() or int(entry.name) == me:
            continue
        try:
            cmdline = (entry / "cmdline").read_bytes()
        except OSError:
            continue
        if marker.encode() in cmdline:
            pids.append(int(entry.name))
    return pids


def _kill_pids(pids: Sequence[int]) -> None:
    for pid in pids:
        try:
            os.kill(pid, signal.SIGKILL)
        except OSError:
            pass


class HeadlessChromium:
    """A headless Chromium session driven by Playwright.

    Args:
        executable: the browser (default :func:`find_chromium`).
        width, height: viewport size [CSS px] (= screenshot size).
        timeout: deadline of the whole session [s]; past it the browser is killed.
        step_timeout: Playwright's timeout for each navigation or wait [s].

    Raises :class:`~delta_pin.errors.OptionalDependencyError` when Chromium or
    Playwright is missing, :class:`~delta_pin.errors.ViewerError` when the browser
    fails or overruns.
    """

    def __init__(
        self,
        executable: str | None = None,
        width: int = 960,
        height: int = 720,
        timeout: float = 120.0,
        step_timeout: float = 30.0,
    ) -> None:
        exe = executable or find_chromium()
        if exe is None:
            raise OptionalDependencyError(
                "chromium", "headless screenshots", "apt-get install chromium"
            )
        if not _have_playwright():
            raise OptionalDependencyError(
                "playwright", "headless screenshots", "pip install playwright"
            )
        self.executable = exe
        self.width, self.height = int(width), int(height)
        self.timeout = float(timeout)
        self.step_timeout = float(step_timeout)
        self._tmp: tempfile.TemporaryDirectory[str] | None = None
        self._pw: Any = None
        self._context: Any = None
        self._watchdog: threading.Timer | None = None
        self._expired = threading.Event()

    # ------------------------------------------------------------------ life

    def __enter__(self) -> HeadlessChromium:
        self.start()
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.close()

    @property
    def profile(self) -> str:
        if self._tmp is None:
            raise ViewerError("the browser is not started")
        return os.path.join(self._tmp.name, "profile")

    def start(self) -> None:
        """Launch the browser (done by ``with``)."""
        from playwright.sync_api import Error as PlaywrightError
        from playwright.sync_api import sync_playwright

        self._tmp = tempfile.TemporaryDirectory(prefix="delta-pin-chromium-")
        root = self._tmp.name
        env = dict(os.environ)
        for var, sub in (
            ("HOME", "home"),
            ("XDG_CONFIG_HOME", "config"),
            ("XDG_CACHE_HOME", "cache"),
            ("XDG_DATA_HOME", "data"),
            ("XDG_RUNTIME_DIR", "runtime"),
        ):
            path = os.path.join(root, sub)
            os.makedirs(path, mode=0o700, exist_ok=True)
            env[var] = path
        self._watchdog = threading.Timer(self.timeout, self._expire)
        self._watchdog.daemon = True
        self._watchdog.start()
        try:
            self._pw = sync_playwright().start()
            self._context = self._pw.chromium.launch_persistent_context(
                self.profile,
                executable_path=self.executable,
                headless=True,
                args=list(CHROMIUM_FLAGS),
                env=env,
                viewport={"width": self.width, "height": self.height},
                device_scale_factor=1,
                timeout=self.step_timeout * 1000,
            )
            self._context.set_default_timeout(self.step_timeout * 1000)
        except PlaywrightError as exc:
            self.close()
            raise self._error("cannot launch chromium", exc) from exc

    def _expire(self) -> None:
        self._expired.set()
        if self._tmp is not None:
            _kill_pids(_profile_pids(self.profile))

    def _error(self, what: str, exc: BaseException) -> ViewerError:
        if self._expired.is_set():
            return ViewerError(f"headless chromium overran its {self.timeout:g} s deadline")
        return ViewerError(f"{what}: {exc}")

    def close(self) -> None:
        """Close the browser, kill any leftover process of this session, remove the profile."""
        if self._watchdog is not None:
            self._watchdog.cancel()
            self._watchdog = None
        for closer in (
            self._context.close if self._context is not None else None,
            self._pw.stop if self._pw is not None else None,
        ):
            if closer is None:
                continue
            try:
                closer()
            except Exception:  # best effort: the processes are killed below
                pass
        self._context = self._pw = None
        if self._tmp is not None:
            marker = self.profile
            deadline = time.monotonic() + 5.0
            while (left := _profile_pids(marker)) and time.monotonic() < deadline:
                _kill_pids(left)
                time.sleep(0.05)
            self._tmp.cleanup()
            self._tmp = None

    # ------------------------------------------------------------------ pages

    def new_page(self) -> Any:
        """A blank page of this session (Playwright's ``Page``), for pages that are not
        Meshcat's (the documentation's front page)."""
        if self._context is None:
            raise ViewerError("the browser is not started")
        return self._context.new_page()

    def open(
        self,
        url: str | os.PathLike[str],
        *,
        offline: bool = False,
        wait_paths: Sequence[Sequence[str]] = (ROBOT_PATH,),
        animation: bool = False,
    ) -> MeshcatPage:
        """Load a Meshcat page and wait until its scene is drawn.

        ``url``: http(s)/file URL, or a path to an HTML file. ``offline``: refuse
        every request that is not a file or data URL (they are listed in
        :attr:`MeshcatPage.blocked`). ``wait_paths``: scene nodes that must exist.
        ``animation``: also wait for an animation to be loaded.
        """
        from playwright.sync_api import Error as PlaywrightError

        if self._context is None:
            raise ViewerError("the browser is not started")
        target = str(url)
        if "://" not in target:
            target = Path(target).resolve().as_uri()
        try:
            page = self._context.new_page()
            mp = MeshcatPage(page, self)
            if offline:
                page.route("**/*", mp._route_offline)
            page.goto(target, wait_until="load")
            mp.wait_ready(wait_paths, animation=animation)
        except PlaywrightError as exc:
            raise self._error(f"cannot show {target}", exc) from exc
        return mp


_JS_NODE = """
(path) => {
    let node = window.viewer && viewer.scene_tree;
    for (const name of path) {
        if (!node) return null;
        node = node.children[name];
    }
    return node || null;
}
"""

_JS_READY = (
    """
([paths, animation]) => {
    const find = """
    + _JS_NODE
    + """;
    if (!window.viewer || !viewer.animator) return false;
    for (const p of paths) {
        const node = find(p);
        if (!node || Object.keys(node.children).length === 0) return false;
    }
    if (animation && viewer.animator.actions.length === 0) return false;
    return true;
}
"""
)

_JS_PROJECT = (
    """
(path) => {
    const node = ("""
    + _JS_NODE
    + """)(path);
    if (!node) return null;
    const v = new node.object.position.constructor();
    viewer.camera.updateMatrixWorld();
    node.object.getWorldPosition(v);
    v.project(viewer.camera);
    const r = viewer.renderer.domElement.getBoundingClientRect();
    return [r.left + (v.x + 1) / 2 * r.width, r.top + (1 - v.y) / 2 * r.height];
}
"""
)

_JS_FRAMES = """
(n) => new Promise((resolve) => {
    let left = n;
    const step = () => { if (--left <= 0) resolve(true); else requestAnimationFrame(step); };
    requestAnimationFrame(step);
})
"""


class MeshcatPage:
    """A Meshcat page in :class:`HeadlessChromium` (from :meth:`HeadlessChromium.open`).

    Attributes:
        page: the Playwright page.
        errors: uncaught JavaScript errors seen so far.
        blocked: requests refused in offline mode.
    """

    def __init__(self, page: Any, browser: HeadlessChromium) -> None:
        self.page = page
        self.browser = browser
        self.errors: list[str] = []
        self.blocked: list[str] = []
        page.on("pageerror", lambda err: self.errors.append(str(err)))

    def _route_offline(self, route: Any) -> None:
        url = str(route.request.url)
        if url.startswith(("file:", "data:", "blob:")):
            route.continue_()
        else:
            self.blocked.append(url)
            route.abort()

    def _guard(self, what: str, fn: Any, *args: Any) -> Any:
        from playwright.sync_api import Error as PlaywrightError

        try:
            return fn(*args)
        except PlaywrightError as exc:
            raise self.browser._error(what, exc) from exc

    def wait_ready(
        self, paths: Sequence[Sequence[str]] = (ROBOT_PATH,), animation: bool = False
    ) -> None:
        """Wait until the scene nodes exist (and an animation is loaded), then a render."""
        self._guard(
            "the Meshcat scene did not appear",
            lambda: self.page.wait_for_function(
                _JS_READY, arg=[[list(p) for p in paths], bool(animation)]
            ),
        )
        self.frames(3)

    def frames(self, n: int = 2) -> None:
        """Let the page draw ``n`` animation frames."""
        self._guard("the page stopped drawing", self.page.evaluate, _JS_FRAMES, int(n))

    def evaluate(self, script: str, arg: Any = None) -> Any:
        """Run JavaScript in the page (``viewer`` is Meshcat's viewer)."""
        return self._guard("a script failed", self.page.evaluate, script, arg)

    def animation_duration(self) -> float:
        """Duration of the loaded animation [s] (0 when there is none)."""
        return float(self.evaluate("() => viewer.animator.duration"))

    def seek(self, t: float) -> None:
        """Pause the animation at time t [s] and draw it (also when it was loaded
        without playing: its actions are started, then paused)."""
        self.evaluate(
            "(t) => { const a = viewer.animator; a.play(); a.pause(); a.seek(t); }", float(t)
        )
        self.frames(3)

    def project(self, path: Sequence[str]) -> tuple[float, float]:
        """Pixel coordinates (x right, y down) of a scene node's origin."""
        xy = self.evaluate(_JS_PROJECT, list(path))
        if xy is None:
            raise ViewerError(f"no node {'/'.join(path)} in the page")
        return float(xy[0]), float(xy[1])

    def hide_controls(self) -> None:
        """Hide Meshcat's control panel (for clean pictures)."""
        self.evaluate("() => { viewer.gui.domElement.style.display = 'none'; }")
        self.frames(2)

    def screenshot(self, path: str | os.PathLike[str] | None = None) -> Image:
        """The page as an (H, W, 3) uint8 array; also written as PNG to ``path``."""
        png = self._guard("screenshot failed", lambda: self.page.screenshot(type="png"))
        if path is not None:
            Path(path).write_bytes(png)
        return decode_png(png)

    def close(self) -> None:
        try:
            self.page.close()
        except Exception:  # the browser may be gone already
            pass


def decode_png(data: bytes) -> Image:
    """PNG bytes to an (H, W, 3) uint8 array (Pillow)."""
    from PIL import Image as PILImage

    with PILImage.open(BytesIO(data)) as img:
        return np.asarray(img.convert("RGB"), dtype=np.uint8).copy()


def screenshot(
    url: str | os.PathLike[str],
    path: str | os.PathLike[str] | None = None,
    *,
    width: int = 960,
    height: int = 720,
    time_s: float | None = None,
    hide_controls: bool = True,
    timeout: float = 120.0,
    browser: HeadlessChromium | None = None,
) -> Image:
    """One picture of a Meshcat page (HTML file or live URL); ``time_s`` seeks its
    animation first. Returns the (H, W, 3) array, and writes a PNG to ``path``.

    Starts a browser of ``width`` x ``height`` unless ``browser`` (a started
    :class:`HeadlessChromium`, whose size then applies) is given. Playwright allows
    one browser session per thread.
    """
    if browser is None:
        with HeadlessChromium(width=width, height=height, timeout=timeout) as own:
            return screenshot(url, path, time_s=time_s, hide_controls=hide_controls, browser=own)
    page = browser.open(url, animation=time_s is not None)
    try:
        if hide_controls:
            page.hide_controls()
        if time_s is not None:
            page.seek(time_s)
        return page.screenshot(path)
    finally:
        page.close()


# ---------------------------------------------------------------------------
# pixel statistics


def distinct_colours(img: Image) -> int:
    """Number of distinct RGB colours: about a thousand for a rendered scene, 1 for a
    blank page."""
    arr = np.asarray(img, dtype=np.uint8).reshape(-1, img.shape[-1])[:, :3].astype(np.uint32)
    packed = (arr[:, 0] << 16) | (arr[:, 1] << 8) | arr[:, 2]
    return int(np.unique(packed).size)


@dataclass(frozen=True)
class Region:
    """Where two pictures differ.

    Attributes:
        mask: (H, W) booleans, True where a pixel changed by more than the threshold.
        count: number of changed pixels.
        bbox: (x0, y0, x1, y1) inclusive bounding box of the changes, or None.
    """

    mask: NDArray[np.bool_]
    count: int
    bbox: tuple[int, int, int, int] | None

    @property
    def fraction(self) -> float:
        """Changed pixels / all pixels."""
        return self.count / self.mask.size

    def contains(self, x: float, y: float, margin: float = 0.0) -> bool:
        """Whether (x, y) [px] is inside the bounding box grown by ``margin``."""
        if self.bbox is None:
            return False
        x0, y0, x1, y1 = self.bbox
        return x0 - margin <= x <= x1 + margin and y0 - margin <= y <= y1 + margin

    def changed_near(self, x: float, y: float, radius: float) -> int:
        """Changed pixels within ``radius`` [px] of (x, y)."""
        h, w = self.mask.shape
        x0, x1 = max(0, int(x - radius)), min(w, int(x + radius) + 1)
        y0, y1 = max(0, int(y - radius)), min(h, int(y + radius) + 1)
        return int(self.mask[y0:y1, x0:x1].sum())


def changed_region(a: Image, b: Image, threshold: int = 24) -> Region:
    """The pixels whose colour differs between two same-size pictures (max channel
    difference above ``threshold``, which ignores antialiasing noise)."""
    if a.shape != b.shape:
        raise ViewerError(f"pictures differ in size: {a.shape} vs {b.shape}")
    diff = np.abs(a.astype(np.int16) - b.astype(np.int16)).max(axis=-1)
    mask = diff > threshold
    count = int(mask.sum())
    if count == 0:
        return Region(mask, 0, None)
    ys, xs = np.nonzero(mask)
    return Region(mask, count, (int(xs.min()), int(ys.min()), int(xs.max()), int(ys.max())))
