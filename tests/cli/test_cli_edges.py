"""The command line at its edges: one-line errors naming the option, outputs checked before
the work, the full trace on request, exponent-notation negatives, and (in subprocesses)
a closed stdout, SIGTERM and SIGINT."""

from __future__ import annotations

import os
import random
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from delta_pin.cli import main
from delta_pin.cli.main import EXIT_BROKEN_PIPE, EXIT_INTERRUPTED, EXIT_TERMINATED

ROOT = Path(__file__).resolve().parents[2]


def _one_line(err: str) -> str:
    lines = [line for line in err.splitlines() if line.strip()]
    assert len(lines) == 1, err
    assert "Traceback" not in err
    return lines[0]


def test_negative_numbers_in_exponent_notation_are_values(
    capsys: pytest.CaptureFixture[str],
) -> None:
    assert main(["kinematics", "--x", "0", "0", "-6e-1"]) == 0
    assert '"x_m": [\n    0.0,\n    0.0,\n    -0.6\n  ]' in capsys.readouterr().out
    assert main(["kinematics", "--q", "-1e-1", "-.1", "-0.1"]) == 0
    capsys.readouterr()
    assert main(["kinematics", "--x", "0", "0", "-inf"]) == 2  # a value, refused as one
    line = _one_line(capsys.readouterr().err)
    assert "argument --x: must be a finite number, got '-inf'" in line


@pytest.mark.parametrize(
    ("argv", "status", "words"),
    [
        (["simulate", "--control-rate", "0.001"], 1, ["--control-rate", ">= 25 Hz", "0.4 s"]),
        (["simulate", "--duration", "1e12"], 1, ["--duration", "of memory", "MAX_BYTES"]),
        (["simulate", "--duration", "0.0005"], 1, ["--duration", ">= 0.01 s"]),
        (["simulate", "--plant-dt", "nan"], 2, ["--plant-dt", "finite number > 0"]),
        (["simulate", "--kp", "inf"], 2, ["--kp", "finite"]),
        (["compare-models", "--seed", "-1"], 2, ["--seed", "integer >= 0"]),
        (["compare-models", "--points", "1e3"], 2, ["--points", "integer >= 1"]),
        (["play", "x.npz", "--port", "70000"], 2, ["--port", "1..65535"]),
        (["reproduce", "--controllers", "pd", "nope"], 1, ["--controllers", "'nope'", "pd-bsnn"]),
        (["simulate", "--option", "kp=" + "[" * 5000], 1, ["kp"]),
        (["urdf", "--param", "L=abc"], 1, ["--param L", "number"]),
        (["nope"], 2, ["invalid choice", "simulate"]),
    ],
)
def test_user_errors_are_one_line_naming_the_option(
    argv: list[str], status: int, words: list[str], capsys: pytest.CaptureFixture[str]
) -> None:
    assert main([*argv, "--no-progress"] if argv[0] == "simulate" else argv) == status
    line = _one_line(capsys.readouterr().err)
    assert line.startswith("delta-pin") and "error" in line
    for word in words:
        assert word in line, (word, line)


def test_outputs_are_checked_before_the_run(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    ran = []
    monkeypatch.setattr("delta_pin.sim.runner.run_closed_loop", lambda *a, **k: ran.append(1))
    (tmp_path / "afile").write_text("x")
    (tmp_path / "adir").mkdir()
    cases = [
        (["simulate", "--out", str(tmp_path / "afile")], "a file stands where a folder is"),
        (["simulate", "--out", str(tmp_path / "afile" / "sub")], "afile is a file"),
        (["reproduce", "--out", str(tmp_path / "afile" / "r")], "afile is a file"),
        (["urdf", "--out", str(tmp_path / "afile")], "a file stands where a folder is"),
        (["compare-models", "--out", str(tmp_path / "afile")], "a file stands where a folder"),
        (["play", "x.npz", "--html", str(tmp_path / "adir")], "a folder stands where a file"),
        (["play", "x.npz", "--html", str(tmp_path / "afile" / "x.html")], "afile is a file"),
    ]
    try:  # /sys: a place nobody may write files in (root may write almost anywhere else)
        Path("/sys/delta-pin-probe").touch()
        Path("/sys/delta-pin-probe").unlink()
    except OSError:
        cases.append((["simulate", "--out", "/sys/delta-pin"], "/sys"))
    for argv, reason in cases:
        extra = ["--no-progress"] if argv[0] in ("simulate", "reproduce") else []
        assert main([*argv, *extra]) == 1, argv
        captured = capsys.readouterr()
        line = _one_line(captured.err)
        option = "--html" if "--html" in argv else "--out"
        assert f"cannot write {option} here" in line and reason in line, line
        assert "RMSE" not in captured.out
    assert ran == []
    assert sorted(p.name for p in tmp_path.iterdir()) == ["adir", "afile"]


def test_the_full_trace_on_request(
    capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    argv = ["kinematics", "--x", "3", "0", "-0.5"]
    assert main(argv) == 1
    assert "Traceback" not in capsys.readouterr().err
    for args, env in (
        (["--traceback", *argv], None),
        ([*argv, "--traceback"], None),
        (argv, "1"),
    ):
        if env is not None:
            monkeypatch.setenv("DELTA_PIN_TRACEBACK", env)
        assert main(args) == 1
        err = capsys.readouterr().err
        assert "Traceback (most recent call last)" in err and "UnreachablePoseError" in err
        assert err.strip().splitlines()[-1].startswith("delta-pin kinematics: error:")


def test_a_bug_is_an_internal_error_with_the_way_to_report_it(
    capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    def broken(*args: object, **kwargs: object) -> None:
        raise TypeError("a bug")

    monkeypatch.setattr("delta_pin.robot.kinematics.inverse_kinematics", broken)
    assert main(["kinematics", "--x", "0", "0", "-0.6"]) == 1
    line = _one_line(capsys.readouterr().err)
    assert "internal error" in line and "TypeError: a bug" in line and "--traceback" in line


def test_help_says_the_exit_statuses(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit):
        main(["--help"])
    text = " ".join(capsys.readouterr().out.split())
    for words in ("2 a malformed command line", "130 interrupted", "143 terminated", "141"):
        assert words in text
    assert "DELTA_PIN_TRACEBACK=1" in text


# --------------------------------------------------------------------------------------
# In a subprocess: a closed stdout and signals


def _spawn(*argv: str, **kwargs: object) -> subprocess.Popen[bytes]:
    env = {**os.environ, "PYTHONPATH": str(ROOT), "MPLBACKEND": "Agg"}
    env.pop("DELTA_PIN_TRACEBACK", None)
    return subprocess.Popen(
        [sys.executable, "-m", "delta_pin.cli", *argv],
        env=env,
        **kwargs,  # type: ignore[arg-type]
    )


@pytest.mark.parametrize(
    ("argv", "status"),
    [
        (["kinematics", "--x", "0", "0", "-0.6"], EXIT_BROKEN_PIPE),
        (["--help"], 0),  # argparse drops a help it cannot print, and exits 0
    ],
)
def test_a_closed_stdout_ends_quietly(argv: list[str], status: int) -> None:
    """``delta-pin ... | head -1``: the reader is gone before the output is written."""
    proc = _spawn(*argv, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    assert proc.stdout is not None and proc.stderr is not None
    proc.stdout.close()
    err = proc.stderr.read().decode()
    assert proc.wait(timeout=60) == status
    assert err == ""


@pytest.mark.parametrize(
    ("sig", "status", "word"),
    [
        (signal.SIGTERM, EXIT_TERMINATED, "terminated"),
        (signal.SIGINT, EXIT_INTERRUPTED, "interrupted"),
    ],
)
def test_a_signal_during_a_run_cleans_up(
    tmp_path: Path, sig: signal.Signals, status: int, word: str
) -> None:
    out = tmp_path / "out"
    # the full plant: 60 s of it take several seconds (the simplified plant's, compiled, 0.3 s)
    proc = _spawn(
        "simulate", "--controller", "pd", "--plant", "full", "--duration", "60",
        "--out", str(out), stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
    )  # fmt: skip
    assert proc.stderr is not None
    first = proc.stderr.read(1)  # the progress bar: the run has started
    time.sleep(random.uniform(0.0, 1.0))
    proc.send_signal(sig)
    err = (first + proc.stderr.read()).decode()
    assert proc.wait(timeout=60) == status, err
    assert "Traceback" not in err
    last = err.replace("\r", "\n").strip().splitlines()[-1]
    assert last == f"delta-pin simulate: {word}" + (" (SIGTERM)" if word == "terminated" else "")
    assert not out.exists()  # the run files are written after the run: none, not a part
    assert list(tmp_path.iterdir()) == []
