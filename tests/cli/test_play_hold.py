"""``delta-pin play`` keeps the page served after the playback until Ctrl-C (exit 0), or
exits when it ends with ``--exit``; its address is on stderr (issue 20, item 7)."""

from __future__ import annotations

import os
import re
import signal
import subprocess
import sys
import time
import urllib.request
from pathlib import Path
from types import SimpleNamespace

import pytest

from delta_pin.cli import main
from delta_pin.errors import ViewerError
from delta_pin.view.export import hold

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def run_file(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("run")
    args = ["simulate", "--controller", "pd", "--plant", "simplified", "--duration", "0.3"]
    assert main([*args, "--out", str(out), "--no-progress"]) == 0
    (npz,) = out.glob("*.npz")
    return npz


def _play(run_file: Path, *extra: str) -> subprocess.Popen[str]:
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    return subprocess.Popen(
        [sys.executable, "-m", "delta_pin", "play", str(run_file), "--no-wait", "--speed", "4"]
        + list(extra),
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=env,
    )


def _line(stream: object, pattern: str, deadline: float) -> str:
    while time.monotonic() < deadline:
        line = stream.readline()  # type: ignore[attr-defined]
        if re.search(pattern, line):
            return str(line)
        if not line:
            break
    raise AssertionError(f"no line matching {pattern!r}")


@pytest.mark.slow
@pytest.mark.filterwarnings("ignore::ResourceWarning")
def test_the_page_stays_served_after_the_playback_until_ctrl_c(run_file: Path) -> None:
    proc = _play(run_file)
    try:
        deadline = time.monotonic() + 120
        first = _line(proc.stderr, r"^Meshcat: http://127\.0\.0\.1:\d+", deadline)
        url = first.split()[1]
        _line(proc.stderr, r"^playback done; .* stays served until Ctrl-C", deadline)
        time.sleep(1.0)  # well after the playback
        assert proc.poll() is None
        with urllib.request.urlopen(url, timeout=10) as page:
            assert page.status == 200 and b"<" in page.read(200)
        proc.send_signal(signal.SIGINT)
        out, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode == 0, err
    assert out == ""  # the address and the notes are on stderr


@pytest.mark.slow
def test_with_exit_it_ends_with_the_playback(run_file: Path) -> None:
    proc = _play(run_file, "--exit")
    out, err = proc.communicate(timeout=180)
    assert proc.returncode == 0, err
    assert out == "" and re.search(r"^Meshcat: http://127\.0\.0\.1:\d+", err, re.M)
    assert "playback done" not in err


def test_hold_stops_with_an_error_when_the_server_is_gone() -> None:
    gone = subprocess.Popen([sys.executable, "-c", "pass"])
    gone.wait()
    with pytest.raises(ViewerError, match="stopped"):
        hold(SimpleNamespace(server_process=gone), poll=0.01)  # type: ignore[arg-type]
