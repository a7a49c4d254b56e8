"""One error policy for every entry point (issue 19, item 9).

``delta-pin``, ``python -m delta_pin`` and ``python -m delta_pin.sweep`` all run
:func:`delta_pin.cli.main.main`: one-line errors, ``--traceback``, SIGTERM cleaned up as
Ctrl-C (143), a closed stdout pipe 141. Before, ``python -m delta_pin.sweep`` printed
tracebacks and died on SIGTERM with its manifest saying ``running``.

A closed (``2>&-``) or broken (reader gone) stderr does not stop a sweep: the progress bar
turns itself off, error lines are dropped, the run ends with its normal status. Before, the
bar's first write killed the sweep (1, or 141 as if stdout had closed), the error line went
to stdout, and the workers' stderr was the folder's ``.lock`` (the closed descriptor 2 was
reused by the next file opened).

A closed stdout: the summary of a completed sweep (its results and manifest written before
it) is dropped; a pipe whose reader left gives 141, as for every sub-command, and no stdout
at all (``>&-``) 0. Before: 1 and a traceback, or 1 and ``internal error`` (``>&-``).

A full disk (ENOSPC) while a case writes its run file stops the sweep with a
:class:`~delta_pin.errors.SweepWriteError` naming the file and the disk, and leaves that case
unfinished, so a resume runs it again. Before, it became the case's final error row, which a
resume skipped.
"""

from __future__ import annotations

import errno
import importlib.util
import io
import json
import os
import signal
import subprocess
import sys
import time
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import pytest

import delta_pin.cli
from delta_pin import progress as progress_module
from delta_pin.cli.main import EXIT_BROKEN_PIPE, EXIT_ERROR, EXIT_TERMINATED, main
from delta_pin.errors import SweepEngineError, SweepWriteError
from delta_pin.progress import ProgressBar
from delta_pin.sim.results import RunResult
from delta_pin.sweep import __main__ as sweep_main_module
from delta_pin.sweep import load_spec, plan_cases, run_cases
from delta_pin.sweep.store import read_rows

ROOT = Path(__file__).resolve().parents[2]
SCRIPT = Path(sys.executable).parent / "delta-pin"

TINY = """
[base]
plant = "simplified"
scenario = 2
speed_scale = 4.0
duration_s = 0.2
[grid]
torque_limit_Nm = [100.0, 50.0]
"""
#: A short first case, then two that last long enough to be stopped.
LONG = """
[base]
plant = "simplified"
scenario = 2
speed_scale = 4.0
[grid]
duration_s = [0.1, 30.0, 31.0]
"""
#: The tiny spec, saving each case's run file.
SAVED = "[sweep]\nsave_runs = true\n" + TINY

#: The entry points and the words before the sweep's arguments.
ENTRIES = {
    "python -m delta_pin.sweep": [sys.executable, "-m", "delta_pin.sweep"],
    "python -m delta_pin": [sys.executable, "-m", "delta_pin", "sweep"],
    "delta-pin": [str(SCRIPT), "sweep"],
}
#: The one that had its own policy, then the others (slow: the same function runs).
ENTRY_PARAMS = [
    pytest.param("python -m delta_pin.sweep"),
    pytest.param("python -m delta_pin", marks=pytest.mark.slow),
    pytest.param("delta-pin", marks=pytest.mark.slow),
]
TIMEOUT = 120  # [s] detects a hang only


def env(**extra: str) -> dict[str, str]:
    out = {**os.environ, "PYTHONPATH": str(ROOT), **extra}
    out.pop("DELTA_PIN_TRACEBACK", None)
    return out


@pytest.fixture(scope="module", autouse=True)
def _compiled_kernels(tmp_path_factory: pytest.TempPathFactory) -> None:
    """The tests read the sweep's stderr to the byte: the kernels it runs are built (and on
    disk) first, so that no 'compiling ... (first use)' line comes with it."""
    folder = tmp_path_factory.mktemp("warm")
    for extra in ((), ("--no-batch",)):
        subprocess.run(
            [*ENTRIES["python -m delta_pin"], str(spec(folder)), "--out",
             str(folder / f"out{len(extra)}"), "--workers", "1", "--no-progress", *extra],
            env=env(), capture_output=True, check=True, timeout=600,
        )  # fmt: skip


def spec(tmp_path: Path, text: str = TINY, name: str = "tiny.toml") -> Path:
    path = tmp_path / name
    path.write_text(text)
    return path


def command(entry: str, *argv: str | Path) -> list[str]:
    if entry == "delta-pin" and not SCRIPT.is_file():
        pytest.skip("no delta-pin script next to this interpreter")
    return [*ENTRIES[entry], *map(str, argv)]


def shell(cmd: list[str], redirect: str, **kwargs: Any) -> subprocess.CompletedProcess[bytes]:
    """``cmd`` through bash with ``redirect`` (e.g. ``2>&-``: a closed descriptor, which
    ``subprocess.DEVNULL`` is not)."""
    line = " ".join(f"'{part}'" for part in cmd) + " " + redirect
    return subprocess.run(
        ["bash", "-c", f"exec {line}"], env=env(), timeout=TIMEOUT, capture_output=True, **kwargs
    )


def manifest(out: Path) -> dict[str, Any]:
    data: dict[str, Any] = json.loads((out / "manifest.json").read_text())
    return data


def assert_complete(out: Path, n: int = 2) -> None:
    data = manifest(out)
    assert data["status"] == "complete" and data["counts"]["ok"] == n, data["counts"]
    assert data["sessions"][-1]["status"] == "complete"
    assert (out / "results.parquet").is_file()
    assert len(read_rows(out / "rows.jsonl")) == n


def temporaries(folder: Path) -> list[Path]:
    return [p for p in folder.rglob("*") if p.name.endswith(".tmp")]


# --------------------------------------------------------------------------------------
# One entry function


def test_every_entry_point_is_the_command_lines_main() -> None:
    package_main = importlib.util.find_spec("delta_pin.__main__")
    assert package_main is not None and package_main.origin is not None
    assert "from .cli import run" in Path(package_main.origin).read_text()
    assert 'delta-pin = "delta_pin.cli:run"' in (ROOT / "pyproject.toml").read_text()
    assert sweep_main_module.cli_main is main and delta_pin.cli.main is main
    assert sweep_main_module.run is delta_pin.cli.run


def test_a_signal_after_the_work_is_done_changes_no_status(monkeypatch: pytest.MonkeyPatch) -> None:
    """run() exits with main()'s status and, from then on, ignores SIGINT and SIGTERM (a
    signal during the interpreter's shutdown had killed reproduce with -2 and no message)."""
    cli = sys.modules["delta_pin.cli.main"]  # the module (delta_pin.cli.main is the function)

    before = {s: signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM)}
    monkeypatch.setattr(cli, "main", lambda argv=None: 0)
    try:
        with pytest.raises(SystemExit) as stop:
            cli.run(["reproduce"])
        assert stop.value.code == 0
        assert signal.getsignal(signal.SIGINT) == signal.getsignal(signal.SIGTERM) == signal.SIG_IGN
    finally:
        for s, handler in before.items():
            signal.signal(s, handler)


def test_the_sweep_modules_bug_is_one_line_and_its_trace_on_request(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    def broken(*args: object, **kwargs: object) -> None:
        raise TypeError("a bug")

    monkeypatch.setattr("delta_pin.sweep.driver.run_sweep", broken)
    argv = [str(spec(tmp_path)), "--out", str(tmp_path / "out"), "--no-progress"]
    assert sweep_main_module.main(argv) == EXIT_ERROR  # before: the TypeError escaped
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err
    assert err.startswith("delta-pin sweep: internal error") and "TypeError: a bug" in err
    assert sweep_main_module.main(["--traceback", *argv]) == EXIT_ERROR  # before: exit 2
    err = capsys.readouterr().err
    assert "Traceback (most recent call last)" in err and "TypeError: a bug" in err
    monkeypatch.setenv("DELTA_PIN_TRACEBACK", "1")
    assert sweep_main_module.main(argv) == EXIT_ERROR
    assert "Traceback (most recent call last)" in capsys.readouterr().err


def test_an_os_error_is_one_line(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    def refused(*args: object, **kwargs: object) -> None:
        raise PermissionError(errno.EACCES, "Permission denied", str(tmp_path / "out"))

    monkeypatch.setattr("delta_pin.sweep.driver.run_sweep", refused)
    argv = [str(spec(tmp_path)), "--out", str(tmp_path / "out"), "--no-progress"]
    assert sweep_main_module.main(argv) == EXIT_ERROR
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("delta-pin sweep: error: ")
    assert "Permission denied" in err


def pid_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    return Path(f"/proc/{pid}").is_dir() and "Z" not in stat_state(pid)


def stat_state(pid: int) -> str:
    try:
        return Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except (OSError, IndexError):
        return "Z"


def descendants(pid: int) -> list[int]:
    out = []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(fields[1]) == pid:
            child = int(stat.parent.name)
            out += [child, *descendants(child)]
    return out


def wait_for(check: Callable[[], bool], proc: subprocess.Popen[bytes], what: str) -> None:
    t0 = time.monotonic()
    while not check():
        if proc.poll() is not None:
            raise AssertionError(f"the sweep ended ({proc.returncode}) before {what}")
        if time.monotonic() - t0 > TIMEOUT:
            raise AssertionError(f"no {what} in {TIMEOUT} s")
        time.sleep(0.02)


@pytest.mark.parametrize("entry", ENTRY_PARAMS)
def test_sigterm_stops_a_sweep_as_ctrl_c_does(entry: str, tmp_path: Path) -> None:
    out = tmp_path / "out"
    cmd = command(entry, spec(tmp_path, LONG), "--out", out, "--workers", "1", "--no-batch",
                  "--no-progress")  # fmt: skip
    proc = subprocess.Popen(
        cmd, env=env(), stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, start_new_session=True
    )
    try:
        rows = out / "rows.jsonl"
        wait_for(lambda: rows.is_file() and rows.read_bytes().count(b"\n") >= 1, proc, "row")
        workers = descendants(proc.pid)
        assert workers, "no worker process"
        proc.send_signal(signal.SIGTERM)
        assert proc.stderr is not None
        err = proc.stderr.read().decode()
        assert proc.wait(TIMEOUT) == EXIT_TERMINATED, err  # before: -15, nothing cleaned
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait(TIMEOUT)
    assert err == "delta-pin sweep: terminated (SIGTERM)\n"
    data = manifest(out)
    assert data["status"] == "interrupted" and data["sessions"][-1]["status"] == "interrupted"
    assert data["counts"]["ok"] == 1 and data["counts"]["remaining"] == 2
    assert not temporaries(tmp_path)
    t0 = time.monotonic()
    while any(pid_alive(p) for p in workers) and time.monotonic() - t0 < 30:
        time.sleep(0.05)
    assert not any(pid_alive(p) for p in workers), "a worker outlived its terminated driver"


# --------------------------------------------------------------------------------------
# A closed or broken stderr


@pytest.mark.parametrize("entry", ENTRY_PARAMS)
def test_a_closed_stderr_does_not_stop_a_sweep(entry: str, tmp_path: Path) -> None:
    out = tmp_path / "out"
    done = shell(command(entry, spec(tmp_path), "--out", out, "--workers", "1"), "2>&-")
    assert done.returncode == 0, done.stdout  # before: 1 at the progress bar's first write
    assert done.stdout.decode().startswith("2 cases: 2 ok, 0 diverged, 0 error, 0 not run")
    assert_complete(out)
    # descriptor 2 was closed: the next file opened took it, and the workers wrote there
    assert (out / ".lock").read_bytes() == b""


def test_a_broken_stderr_does_not_stop_a_sweep(tmp_path: Path) -> None:
    """stderr a pipe whose reader is gone: a write fails (EPIPE)."""
    out = tmp_path / "out"
    proc = subprocess.Popen(
        command("python -m delta_pin.sweep", spec(tmp_path), "--out", out, "--workers", "1"),
        env=env(), stdout=subprocess.PIPE, stderr=subprocess.PIPE,
    )  # fmt: skip
    assert proc.stderr is not None
    proc.stderr.close()
    stdout, _ = proc.communicate(timeout=TIMEOUT)
    assert proc.returncode == 0, stdout  # before: 1 (141 from delta-pin)
    assert stdout.decode().startswith("2 cases: 2 ok")
    assert_complete(out)


@pytest.mark.parametrize("entry", list(ENTRIES))
@pytest.mark.parametrize("redirect", ["2>&-", "broken"])
def test_an_error_without_stderr_is_dropped(entry: str, redirect: str, tmp_path: Path) -> None:
    cmd = command(entry, tmp_path / "missing.toml", "--out", tmp_path / "out")
    if redirect == "broken":
        proc = subprocess.Popen(cmd, env=env(), stdout=subprocess.PIPE, stderr=subprocess.PIPE)
        assert proc.stderr is not None
        proc.stderr.close()
        stdout, _ = proc.communicate(timeout=TIMEOUT)
        code = proc.returncode
    else:
        done = shell(cmd, redirect)
        stdout, code = done.stdout, done.returncode
    assert code == EXIT_ERROR
    assert stdout == b""  # before: the error line went to stdout (print(file=None))


class Broken(io.StringIO):
    """A stream whose reader is gone."""

    def write(self, text: str) -> int:
        raise BrokenPipeError(errno.EPIPE, "Broken pipe")

    def flush(self) -> None:
        raise BrokenPipeError(errno.EPIPE, "Broken pipe")


@pytest.mark.parametrize("stream", [None, Broken()], ids=["closed", "broken"])
def test_the_progress_bar_turns_itself_off(
    stream: io.StringIO | None, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr(sys, "stderr", stream)
    bar = ProgressBar("case", 3)
    bar.advance(1, postfix={"ok": 1})
    callback = bar.part("reproduce")
    if callback is not None:
        callback(1, 2)
    bar.finish_part("reproduce", 2)
    bar.close()  # before: BrokenPipeError, or AttributeError on None
    assert bar.done == 3


def test_the_trace_on_a_broken_stderr_is_dropped(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    def broken(*args: object, **kwargs: object) -> None:
        raise TypeError("a bug")

    monkeypatch.setattr("delta_pin.sweep.driver.run_sweep", broken)
    monkeypatch.setattr(sys, "stderr", Broken())
    argv = ["--traceback", str(spec(tmp_path)), "--out", str(tmp_path / "out")]
    assert sweep_main_module.main(argv) == EXIT_ERROR  # before: BrokenPipeError escaped


def test_the_say_helper_writes_one_line_or_nothing(monkeypatch: pytest.MonkeyPatch) -> None:
    seen = io.StringIO()
    monkeypatch.setattr(sys, "stderr", seen)
    assert progress_module.say("delta-pin: a\nmessage") is True
    assert seen.getvalue() == "delta-pin: a message\n"
    for stream in (None, Broken()):
        monkeypatch.setattr(sys, "stderr", stream)
        assert progress_module.say("lost") is False


# --------------------------------------------------------------------------------------
# A closed stdout


@pytest.mark.parametrize("entry", ENTRY_PARAMS)
def test_a_closed_stdout_pipe_after_a_complete_sweep_is_141(entry: str, tmp_path: Path) -> None:
    """``delta-pin sweep ... | head -0``: only the summary is lost."""
    out = tmp_path / "out"
    proc = subprocess.Popen(
        command(entry, spec(tmp_path), "--out", out, "--workers", "1", "--no-progress"),
        env=env(), stdout=subprocess.PIPE, stderr=subprocess.PIPE,
    )  # fmt: skip
    assert proc.stdout is not None
    proc.stdout.close()
    _, err = proc.communicate(timeout=TIMEOUT)
    assert proc.returncode == EXIT_BROKEN_PIPE, err  # before: 1 and a traceback
    assert err == b""
    assert_complete(out)


@pytest.mark.parametrize("entry", ENTRY_PARAMS)
def test_no_stdout_drops_the_summary_of_a_complete_sweep(entry: str, tmp_path: Path) -> None:
    out = tmp_path / "out"
    cmd = command(entry, spec(tmp_path), "--out", out, "--workers", "1", "--no-progress")
    done = shell(cmd, ">&-")
    assert done.returncode == 0, done.stderr  # before (delta-pin): 1, "internal error"
    assert done.stderr == b""
    assert_complete(out)


@pytest.mark.parametrize("argv", [["--version"], ["--help"], ["kinematics", "--q", "0", "0", "0"]])
def test_no_stdout_for_other_commands(argv: list[str]) -> None:
    done = shell([sys.executable, "-m", "delta_pin", *argv], ">&-")
    assert (done.returncode, done.stderr) == (0, b"")  # before: 1, "internal error"


def test_the_help_says_what_closed_streams_and_a_full_disk_do(
    capsys: pytest.CaptureFixture[str],
) -> None:
    for argv in (["--help"], ["sweep", "--help"]):
        with pytest.raises(SystemExit):
            main(argv)
        text = " ".join(capsys.readouterr().out.split())
        assert "141" in text and "closed early" in text
        if argv == ["--help"]:
            assert "2>&-" in text and "is not an error" in text
        else:
            assert "full disk" in text and "after the results and the manifest" in text


# --------------------------------------------------------------------------------------
# A full disk while a case writes its run file


class Serial:
    """An engine that runs the cases in this process (so a patch reaches them)."""

    name = "serial"
    workers = 1

    def describe(self) -> dict[str, Any]:
        return {"engine": self.name, "workers": 1}

    def map_unordered(
        self, fn: Callable[..., Any], items: Any, args: tuple[Any, ...], lost: Any
    ) -> Iterator[Any]:
        for item in items:
            yield fn(item, *args)

    def close(self) -> None:
        pass


def full_disk_on(monkeypatch: pytest.MonkeyPatch, where: str, after: int) -> Callable[[], None]:
    """The ``after``-th write of a run file on (0-based) fails as on a full disk, through
    ``where``: "write_npz" (the result's method) or "savez" (numpy, in the atomic writer).
    Returns the function that frees the disk."""
    import numpy as np

    calls = {"n": 0}
    if where == "write_npz":
        original: Any = RunResult.write_npz

        def fake(self: RunResult, path: Any) -> Any:
            calls["n"] += 1
            if calls["n"] > after:
                raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC), str(path))
            return original(self, path)

        monkeypatch.setattr(RunResult, "write_npz", fake)
    else:
        original = np.savez_compressed

        def fake_savez(fh: Any, **arrays: Any) -> None:
            calls["n"] += 1
            if calls["n"] > after:
                fh.write(b"PK")  # a part, then the disk is full
                raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
            original(fh, **arrays)

        monkeypatch.setattr(np, "savez_compressed", fake_savez)
    return monkeypatch.undo


@pytest.mark.parametrize("batch", [False, True], ids=["single", "batch"])
@pytest.mark.parametrize("where", ["write_npz", "savez"])
def test_a_full_disk_leaves_the_case_unfinished_and_a_resume_reruns_it(
    where: str, batch: bool, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    plan = plan_cases(load_spec(spec(tmp_path, SAVED)))
    out = tmp_path / "out"
    free = full_disk_on(monkeypatch, where, after=1)
    with pytest.raises(SweepWriteError) as info:
        run_cases(plan, out, Serial(), progress=False, batch=batch)
    err = info.value
    second = list(plan.cases())[1].case_id
    assert isinstance(err, SweepEngineError) and err.errno == errno.ENOSPC
    assert err.path == out.resolve() / "runs" / f"{second}.npz" and err.case_id == second
    text = str(err)
    assert "No space left on device" in text and f"{second}.npz" in text
    assert "the disk holding" in text and "run the sweep again" in text
    rows = read_rows(out / "rows.jsonl")
    assert [r["case_id"] for r in rows] == [list(plan.cases())[0].case_id]  # not an error row
    assert rows[0]["status"] == "ok" and rows[0]["run_file"]
    data = manifest(out)
    assert data["status"] == "stopped" and data["counts"]["remaining"] == 1
    assert data["sessions"][-1]["status"] == "stopped" and "No space" in data["sessions"][-1][
        "error"]  # fmt: skip
    assert not temporaries(out)
    free()
    report = run_cases(plan, out, Serial(), progress=False, batch=batch)
    assert (report.skipped, report.ran) == (1, 1)  # before: 2 skipped, the error row final
    assert report.counts["ok"] == 2 and report.counts["remaining"] == 0
    rows = read_rows(out / "rows.jsonl")
    assert [r["status"] for r in rows] == ["ok", "ok"]
    assert (out / "runs" / f"{second}.npz").is_file()
    assert manifest(out)["status"] == "complete"


def test_a_full_disk_under_the_rows_stops_the_sweep_and_a_resume_reruns_the_case(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    plan = plan_cases(load_spec(spec(tmp_path)))
    out = tmp_path / "out"
    real_fsync, calls = os.fsync, {"rows": 0}

    def fsync(fd: int) -> None:
        if os.readlink(f"/proc/self/fd/{fd}").endswith("rows.jsonl"):
            calls["rows"] += 1
            if calls["rows"] > 1:
                raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        real_fsync(fd)

    monkeypatch.setattr(os, "fsync", fsync)
    with pytest.raises(SweepWriteError) as info:  # before: a bare OSError
        run_cases(plan, out, Serial(), progress=False, batch=False)
    second = list(plan.cases())[1].case_id
    assert info.value.path == out / "rows.jsonl" and info.value.case_id == second
    assert manifest(out)["status"] == "stopped"
    assert len(read_rows(out / "rows.jsonl")) == 1  # written, not durable: cut back
    monkeypatch.undo()
    report = run_cases(plan, out, Serial(), progress=False, batch=False)
    assert (report.skipped, report.ran) == (1, 1)
    assert report.counts["ok"] == 2 and report.counts["remaining"] == 0
    assert len(read_rows(out / "rows.jsonl")) == 2


def test_a_case_error_is_still_the_cases_row(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Only a write that fails is the folder's; a run file that cannot be built is the
    case's error, as before."""

    def unbuildable(self: RunResult, path: Any) -> Any:
        raise ValueError("no replay arrays")

    monkeypatch.setattr(RunResult, "write_npz", unbuildable)
    plan = plan_cases(load_spec(spec(tmp_path, SAVED)))
    report = run_cases(plan, tmp_path / "out", Serial(), progress=False, batch=False)
    assert report.counts["error"] == 2
    rows = read_rows(tmp_path / "out" / "rows.jsonl")
    assert {r["error_type"] for r in rows} == {"ValueError"}


SITE = """
import errno, os
if os.environ.get("FAKE_ENOSPC"):
    import numpy

    def savez_compressed(fh, **arrays):
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    numpy.savez_compressed = savez_compressed
"""


def test_the_command_stops_on_a_full_disk_and_resumes(tmp_path: Path) -> None:
    """Every process (the workers too) sees a full disk for run files; then space is freed."""
    site = tmp_path / "site"
    site.mkdir()
    (site / "sitecustomize.py").write_text(SITE)
    out = tmp_path / "out"
    cmd = command("python -m delta_pin.sweep", spec(tmp_path, SAVED), "--out", out,
                  "--workers", "1", "--no-progress")  # fmt: skip
    full = env(FAKE_ENOSPC="1", PYTHONPATH=f"{site}{os.pathsep}{ROOT}")
    done = subprocess.run(cmd, env=full, capture_output=True, timeout=TIMEOUT)
    err = done.stderr.decode()
    assert done.returncode == EXIT_ERROR and done.stdout == b"", err
    assert err.count("\n") == 1 and err.startswith("delta-pin sweep: error: ")
    assert "No space left on device" in err and str(out) in err
    assert not (out / "rows.jsonl").read_bytes()  # no case recorded: both to run
    done = subprocess.run(cmd, env=env(), capture_output=True, timeout=TIMEOUT)
    assert done.returncode == 0, done.stderr
    assert done.stdout.decode().startswith("2 cases: 2 ok")
    assert_complete(out)
    assert len(list((out / "runs").glob("*.npz"))) == 2
