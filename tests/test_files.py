"""Atomic files and staged result folders: an interrupt at any moment leaves no partial file."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest

from delta_pin.errors import ModelFileError
from delta_pin.files import (
    MANIFEST,
    atomic_write,
    read_manifest,
    staged_folder,
    write_text_atomic,
)


def _dead_pid() -> int:
    proc = subprocess.Popen([sys.executable, "-c", "pass"])
    proc.wait()
    return proc.pid


def test_atomic_write_keeps_the_old_file_when_the_block_fails(tmp_path: Path) -> None:
    target = tmp_path / "a.txt"
    write_text_atomic(target, "old")
    with pytest.raises(RuntimeError), atomic_write(target) as fh:
        fh.write("new, half")
        raise RuntimeError("boom")
    assert target.read_text() == "old"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.txt"]


def test_atomic_write_removes_temporaries_of_dead_processes(tmp_path: Path) -> None:
    stale = tmp_path / f".a.txt.{_dead_pid()}.tmp"
    stale.write_text("left by a SIGKILL")
    write_text_atomic(tmp_path / "a.txt", "x")
    assert not stale.exists()


def test_atomic_write_refuses_a_folder_in_place_of_the_file(tmp_path: Path) -> None:
    (tmp_path / "a.txt").mkdir()
    with pytest.raises(ModelFileError, match="folder stands"):
        write_text_atomic(tmp_path / "a.txt", "x")


def test_atomic_write_under_a_regular_file_is_a_typed_error(tmp_path: Path) -> None:
    (tmp_path / "f").write_text("")
    with pytest.raises(ModelFileError, match="a file stands where a folder is needed"):
        write_text_atomic(tmp_path / "f" / "deeper" / "a.txt", "x")


def test_staged_folder_swaps_in_whole_and_lists_its_files(tmp_path: Path) -> None:
    out = tmp_path / "results"
    with staged_folder(out, {"job": "reproduce"}) as stage:
        (stage / "runs").mkdir()
        write_text_atomic(stage / "runs" / "a.json", "{}")
        assert not out.exists()
    manifest = read_manifest(out)
    assert manifest["job"] == "reproduce" and set(manifest["files"]) == {"runs/a.json"}
    with pytest.raises(KeyboardInterrupt), staged_folder(out, {"job": "study"}) as stage:
        write_text_atomic(stage / "b.json", "{}")
        raise KeyboardInterrupt
    assert read_manifest(out)["job"] == "reproduce"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["results"]


def test_read_manifest_tells_an_incomplete_or_changed_folder(tmp_path: Path) -> None:
    (tmp_path / "partial").mkdir()
    with pytest.raises(ModelFileError, match="not a complete"):
        read_manifest(tmp_path / "partial")
    with staged_folder(tmp_path / "done", {"job": "reproduce"}) as stage:
        write_text_atomic(stage / "a.txt", "abc")
    (tmp_path / "done" / "a.txt").write_text("abd")
    with pytest.raises(ModelFileError, match="changed"):
        read_manifest(tmp_path / "done")
    manifest = json.loads((tmp_path / "done" / MANIFEST).read_text())
    assert manifest["files"]["a.txt"]["size_bytes"] == 3


_WRITER = textwrap.dedent(
    """
    import sys
    from pathlib import Path
    from delta_pin.files import atomic_write, sigterm_as_interrupt, staged_folder
    out = Path(sys.argv[1])
    with sigterm_as_interrupt():
        print("ready", flush=True)
        i = 0
        while True:
            with staged_folder(out / "folder", {"job": "reproduce", "i": i}) as stage:
                for k in range(20):
                    with atomic_write(stage / f"f{k}.bin", "wb") as fh:
                        fh.write(bytes(20000))
            with atomic_write(out / "single.bin", "wb") as fh:
                fh.write(bytes(200000))
            i += 1
    """
)


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT])
@pytest.mark.parametrize("delay", [0.05, 0.13, 0.31])
def test_an_interrupt_at_any_moment_leaves_only_complete_files(
    tmp_path: Path, sig: signal.Signals, delay: float
) -> None:
    proc = subprocess.Popen(
        [sys.executable, "-c", _WRITER, str(tmp_path)], stdout=subprocess.PIPE, text=True
    )
    try:
        assert proc.stdout is not None and proc.stdout.readline().strip() == "ready"
        time.sleep(delay)
        os.kill(proc.pid, sig)
        proc.wait(timeout=30)
    finally:  # a writer that outlived the signal must not run on after the test
        if proc.poll() is None:
            proc.kill()
            proc.wait()
        assert proc.stdout is not None
        proc.stdout.close()
    assert proc.returncode != 0
    leftovers = [p.name for p in tmp_path.rglob("*") if p.name.startswith(".")]
    assert leftovers == []
    if (tmp_path / "folder").exists():
        assert len(read_manifest(tmp_path / "folder")["files"]) == 20
    if (tmp_path / "single.bin").exists():
        assert (tmp_path / "single.bin").stat().st_size == 200000
