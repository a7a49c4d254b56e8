"""The viewer at its edges: hosts it cannot serve on, output locations it cannot write, and
option values of every numeric type, each accepted or refused for the right reason."""

from __future__ import annotations

import os
import re
import shutil
import socket
import subprocess
import sys
import textwrap
import threading
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from pages import flat, page

import delta_pin
from delta_pin.errors import InvalidParameterError, ModelFileError, ViewerError
from delta_pin.robot.model import DeltaModel
from delta_pin.view import (
    DeltaViewer,
    LiveStreamer,
    RunRecord,
    export_file,
    export_html,
    play_file,
    running_servers,
    scene_html,
)
from delta_pin.view import export as export_module
from delta_pin.view.animation import MAX_FRAMES, frame_count
from delta_pin.view.server import RESOLVE_TIMEOUT

REPO = Path(delta_pin.__file__).resolve().parent.parent


@pytest.fixture(scope="module")
def dm() -> DeltaModel:
    return DeltaModel.load()


@pytest.fixture(scope="module", autouse=True)
def no_server_left_behind() -> Iterator[None]:
    before = set(running_servers(os.getpid()))
    yield
    deadline = time.monotonic() + 3.0
    while (left := set(running_servers(os.getpid())) - before) and time.monotonic() < deadline:
        time.sleep(0.05)
    assert not left, f"meshcat servers left running: {sorted(left)}"


@pytest.fixture(scope="module")
def viewer(dm: DeltaModel) -> Iterator[DeltaViewer]:
    with DeltaViewer(dm) as v:
        yield v


@pytest.fixture(scope="module")
def run(dm: DeltaModel, tmp_path_factory: pytest.TempPathFactory) -> dict[str, Any]:
    t = np.linspace(0.0, 0.3, 7)
    x = np.column_stack([0.1 * t, 0 * t, -0.65 + 0 * t])
    q = np.array([dm.assemble_from_position(p) for p in x])
    path = RunRecord(t, q, x).save(tmp_path_factory.mktemp("run") / "run.npz")
    return {"t": t, "q": q, "x": x, "path": path}


# --------------------------------------------------------------------------- hosts


@pytest.mark.parametrize("host", ["no-such-host.invalid", "127.0.0.1:7000", "", "a" * 300])
def test_a_host_that_does_not_resolve_fails_at_once_naming_it(dm: DeltaModel, host: str) -> None:
    before = running_servers(os.getpid())
    start = time.monotonic()
    with pytest.raises(ViewerError) as err:
        DeltaViewer(dm, host=host)
    assert time.monotonic() - start < RESOLVE_TIMEOUT + 1.0  # was 20 s, the server's timeout
    text = str(err.value)
    assert repr(host[:77]).rstrip("'") in text and "does not resolve" in text, text
    assert "127.0.0.1" in text and "0.0.0.0" in text  # what is valid
    assert running_servers(os.getpid()) == before  # nothing was started


def test_an_address_of_another_machine_fails_at_once(dm: DeltaModel) -> None:
    start = time.monotonic()
    with pytest.raises(ViewerError, match=r"'192\.0\.2\.1'.*not an address of this machine"):
        DeltaViewer(dm, host="192.0.2.1")  # TEST-NET-1: never this machine's
    assert time.monotonic() - start < 1.0


def test_a_resolver_that_hangs_is_given_a_bounded_wait(
    dm: DeltaModel, monkeypatch: pytest.MonkeyPatch
) -> None:
    release = threading.Event()
    real = socket.getaddrinfo

    def hanging(host: Any, *args: Any, **kw: Any) -> Any:
        if host == "slow.example":
            release.wait(30.0)
        return real(host, *args, **kw)

    monkeypatch.setattr(socket, "getaddrinfo", hanging)
    try:
        start = time.monotonic()
        with pytest.raises(ViewerError, match=r"'slow\.example' did not resolve within 0\.5 s"):
            DeltaViewer(dm, host="slow.example", timeout=0.5)
        assert time.monotonic() - start < 1.5
    finally:
        release.set()


def test_play_names_a_bad_host_and_a_good_name_still_serves(
    dm: DeltaModel, run: dict[str, Any]
) -> None:
    with pytest.raises(ViewerError, match="no-such-host.invalid"):
        play_file(run["path"], model=dm, host="no-such-host.invalid")
    with DeltaViewer(dm, host="localhost") as v:  # a name that resolves to loopback
        assert v.url.startswith("http://localhost:")
        with socket.create_connection(("127.0.0.1", v.port), timeout=2.0):
            pass


# --------------------------------------------------------------------------- outputs


def _no_temporaries(folder: Path) -> None:
    assert not [p for p in folder.rglob(".*") if p.name.endswith(".tmp")]


def test_output_locations_that_cannot_be_written_are_typed_errors(
    dm: DeltaModel, run: dict[str, Any], tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    built: list[int] = []
    real_scene = export_module._offline_scene
    monkeypatch.setattr(export_module, "_offline_scene", lambda m: built.append(1) or real_scene(m))
    (tmp_path / "file").write_text("a regular file")
    (tmp_path / "dir.html").mkdir()
    t, q = run["t"], run["q"]
    for out, where, why in (
        (tmp_path / "dir.html", tmp_path / "dir.html", "folder stands"),
        (tmp_path / "file" / "x.html", tmp_path / "file", "a file stands where a folder is needed"),
        (
            tmp_path / "file" / "a" / "x.html",
            tmp_path / "file",
            "a file stands where a folder is needed",
        ),
    ):
        for export in (
            lambda o: export_html(o, t, q, model=dm),
            lambda o: export_file(run["path"], o, model=dm),
        ):
            with pytest.raises(ModelFileError) as err:
                export(out)
            assert str(where) in str(err.value) and why in str(err.value), err.value
    assert built == []  # refused before the page was built
    with pytest.raises(ModelFileError, match="folder stands"):
        RunRecord(t, q).save(tmp_path / "dir.html")
    assert (tmp_path / "file").read_text() == "a regular file"
    _no_temporaries(tmp_path)
    # A folder that does not exist is created, as for every file the package writes.
    assert export_html(tmp_path / "new" / "sub" / "x.html", t, q, model=dm).is_file()


def test_an_export_never_overwrites_its_run_file_or_leaves_half_a_page(
    dm: DeltaModel, run: dict[str, Any], tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    path = Path(shutil.copy(run["path"], tmp_path / "run.npz"))
    before = path.read_bytes()
    for same in (path, tmp_path / "." / "run.npz"):
        with pytest.raises(InvalidParameterError, match="other than the run file"):
            export_file(path, same, model=dm)
    assert path.read_bytes() == before
    old = export_file(path, model=dm)  # run.html beside it
    page = old.read_bytes()

    def interrupted(*args: Any) -> int:
        raise KeyboardInterrupt

    monkeypatch.setattr(export_module, "load_run", interrupted)
    with pytest.raises(KeyboardInterrupt):
        export_file(path, model=dm)
    assert old.read_bytes() == page and path.read_bytes() == before
    _no_temporaries(tmp_path)


_READ_ONLY_CHILD = textwrap.dedent(
    """
    import sys
    import numpy as np
    from delta_pin.errors import ModelFileError
    from delta_pin.robot.model import DeltaModel
    from delta_pin.sim.runfile import RunRecord
    from delta_pin.view import export_file, export_html

    folder, run = sys.argv[1], sys.argv[2]
    dm = DeltaModel.load()
    q = np.array([dm.assemble(np.zeros(3))] * 2)
    calls = {
        "export_html": lambda: export_html(folder + "/a.html", [0.0, 0.1], q, model=dm),
        "export_file": lambda: export_file(run, folder + "/b.html", model=dm),
        "save": lambda: RunRecord(np.array([0.0, 0.1]), q).save(folder + "/c.npz"),
    }
    for name, call in calls.items():
        try:
            call()
            print(name, "wrote")
        except ModelFileError as exc:
            print(name, "ModelFileError", exc)
    """
)


def test_a_read_only_folder_is_a_typed_error_naming_the_file(
    run: dict[str, Any], tmp_path: Path
) -> None:
    folder = tmp_path / "ro"
    folder.mkdir()
    folder.chmod(0o555)
    command = [sys.executable, "-c", _READ_ONLY_CHILD, str(folder), str(run["path"])]
    if os.geteuid() == 0:  # root writes anywhere: drop the capability that lets it
        setpriv = shutil.which("setpriv")
        if setpriv is None:
            pytest.skip("running as root without setpriv: cannot make a folder read-only")
        command = [setpriv, "--bounding-set=-dac_override,-dac_read_search", *command]
    env = dict(
        os.environ, PYTHONPATH=os.pathsep.join([str(REPO), os.environ.get("PYTHONPATH", "")])
    )
    try:
        done = subprocess.run(command, capture_output=True, text=True, timeout=120, env=env)
    finally:
        folder.chmod(0o755)
    assert done.returncode == 0, done.stderr
    lines = dict(line.split(" ", 1) for line in done.stdout.splitlines())
    assert set(lines) == {"export_html", "export_file", "save"}, done.stdout
    for name, file in (("export_html", "a.html"), ("export_file", "b.html"), ("save", "c.npz")):
        assert lines[name].startswith("ModelFileError"), lines[name]
        assert str(folder / file) in lines[name] and "Permission denied" in lines[name]
    assert list(folder.iterdir()) == []


# --------------------------------------------------------------------------- numbers


def test_numpy_scalars_are_accepted_wherever_a_number_is(
    dm: DeltaModel, viewer: DeltaViewer, run: dict[str, Any], tmp_path: Path
) -> None:
    t, q = run["t"], run["q"]
    for fps in (np.float32(30), np.float64(30.0), np.int64(30), np.uint8(30), 30):
        out = export_html(
            tmp_path / "a.html", t, q, fps=fps, model=dm, payload_mass=np.float32(0.3)
        )
        assert out.is_file()
        assert viewer.set_animation(t, q, fps=fps, max_frames=np.int64(100)) == 10  # 0.3 s
    assert viewer.stream(t, q, speed=np.float32(4.0), fps=np.float32(60)) >= 1
    viewer.draw_path("p", run["x"], color=np.int64(0x00FF00), linewidth=np.float32(2.0))
    viewer.set_payload(np.bool_(True), mass=np.float64(0.2))
    viewer.set_payload(False)
    assert viewer.wait_for_browser(np.float32(0.0), poll=np.float32(0.01)) is False
    streamer = LiveStreamer(viewer, fps=np.float32(30), speed=np.float64(100.0))
    assert streamer.update(np.float32(0.0), q[0]) is True
    assert RunRecord.load(run["path"], nq=np.int64(dm.model.nq)).q.shape == q.shape
    shown = play_file(run["path"], speed=np.float32(8), viewer=viewer, repeat=np.int64(1))
    assert shown >= 1
    assert export_file(run["path"], tmp_path / "b.html", np.float32(30), model=dm).is_file()
    assert "<title>" in scene_html(
        dm, payload=np.bool_(True), paths=[("p", run["x"], np.uint32(9))]
    )


def test_numbers_of_the_wrong_kind_are_refused_for_the_right_reason(
    dm: DeltaModel, viewer: DeltaViewer, run: dict[str, Any], tmp_path: Path
) -> None:
    t, q = run["t"], run["q"]
    out = tmp_path / "x.html"
    refusals: list[tuple[str, str, Any]] = [
        ("fps", "whole number", lambda: export_html(out, t, q, fps=np.float32(29.97), model=dm)),
        ("fps", "> 0", lambda: export_html(out, t, q, fps=True, model=dm)),
        ("fps", "> 0", lambda: export_html(out, t, q, fps=np.complex128(30), model=dm)),
        ("fps", "> 0", lambda: export_html(out, t, q, fps="30", model=dm)),
        ("fps", "> 0", lambda: export_html(out, t, q, fps=np.nan, model=dm)),
        ("fps", "max_frames", lambda: export_html(out, t, q, fps=1e300, model=dm)),
        ("max_frames", "integer", lambda: export_html(out, t, q, model=dm, max_frames=1e5)),
        ("title", "string", lambda: export_html(out, t, q, model=dm, title=3)),
        ("payload_mass", "> 0", lambda: export_html(out, t, q, model=dm, payload_mass=-1)),
        ("port", "integer", lambda: DeltaViewer(dm, port=np.float64(7000.0))),
        ("timeout", "<= 86400", lambda: DeltaViewer(dm, timeout=1e12)),
        ("timeout", "> 0", lambda: DeltaViewer(dm, timeout=np.float32(-1))),
        ("host", "host name", lambda: DeltaViewer(dm, host=127001)),
        ("model", "DeltaModel", lambda: DeltaViewer("delta")),
        ("repeat", "integer", lambda: play_file(run["path"], viewer=viewer, repeat=1.0)),
        ("speed", "> 0", lambda: play_file(run["path"], viewer=viewer, speed=np.float32(0))),
        (
            "wait_for_browser",
            ">= 0",
            lambda: play_file(run["path"], viewer=viewer, wait_for_browser=np.nan),
        ),
        ("max_bytes", "integer", lambda: play_file(run["path"], viewer=viewer, max_bytes=1e9)),
        ("visible", "True or False", lambda: viewer.set_payload(1.0)),
        ("color", "0..16777215", lambda: viewer.draw_path("p", run["x"], color=0x1000000)),
        ("color", "0..16777215", lambda: viewer.draw_path("p", run["x"], color=1.5)),
        ("linewidth", "> 0", lambda: viewer.draw_path("p", run["x"], linewidth="2")),
        ("timeout", ">= 0", lambda: viewer.wait_for_browser(-1.0)),
        ("poll", "> 0", lambda: viewer.wait_for_browser(0.0, poll=0)),
        ("t", "finite real number", lambda: LiveStreamer(viewer).update("0.1", q[0])),
        ("t", "finite number", lambda: LiveStreamer(viewer).update(np.inf, q[0])),
        ("viewer", "DeltaViewer", lambda: LiveStreamer("viewer")),
        ("fps", "> 0", lambda: viewer.stream(t, q, fps=0)),
        ("color", "0..16777215", lambda: scene_html(dm, paths=[("p", run["x"], -1)])),
        ("name", "without '/'", lambda: scene_html(dm, paths=[("a/b", run["x"], 0)])),
        ("paths", "(name, points", lambda: scene_html(dm, paths=[("p", run["x"])])),
        ("payload", "True or False", lambda: scene_html(dm, payload=0.5)),
    ]
    for name, why, call in refusals:
        with pytest.raises(InvalidParameterError) as err:
            call()
        assert err.value.name == name and why in str(err.value), (name, str(err.value))
    assert not out.exists()


def test_the_pages_frame_limit_is_the_exports(dm: DeltaModel, tmp_path: Path) -> None:
    text = flat(page("meshcat.md"))
    m = re.search(r"at most (\d+) frames \(`max_frames=`: (\d+) min at (\d+) frames per", text)
    assert m, "docs/meshcat.md no longer states the export's frame limit"
    frames, minutes, fps = (int(g) for g in m.groups())
    assert MAX_FRAMES == frames
    q = np.array([dm.assemble(np.zeros(3))] * 2)
    # minutes at fps, both ends included, is one frame more than the limit; a frame less fits.
    with pytest.raises(InvalidParameterError, match=f"max_frames={frames}"):
        export_html(tmp_path / "a.html", [0.0, 60.0 * minutes], q, fps=fps, model=dm)
    assert frame_count(np.array([0.0, 60.0 * minutes - 1.0 / fps]), fps) == frames
