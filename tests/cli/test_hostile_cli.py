"""Random command lines drawn from the real options with hostile values (hypothesis), run
in-process: every one ends with a status in {0, 1, 2, 3}; a failure is one line on stderr
that is neither a traceback nor an internal error; only complete files are left.

The memory limit is lowered (DELTA_PIN_MAX_BYTES) so that a valid run stays short: the
default cycle is then refused by the size check, the tiny cycle of the sample files runs.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import json
import os
import shutil
import tempfile
from collections.abc import Iterator
from pathlib import Path
from unittest import mock

import numpy as np
import pytest
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

from delta_pin.cli import build_parser, main
from delta_pin.sim.runfile import RunRecord

#: Values no option accepts, or only some do: non-finite, negative, tiny, huge, not numbers.
HOSTILE = (
    "nan", "inf", "-inf", "-1", "0", "-0", "1e308", "-6e-1", "1e-320", "", " ", "abc",
    "1e12", "9" * 5000, "0x10", "1_0", "\n", "-", "1e-9", "1e9", "é", "[1, 2]",
)  # fmt: skip
#: Hostile values of one option beyond those (a period typed as a rate, ...).
HOSTILE_FOR = {
    "--control-rate": ("0.001", "3"),
    "--plant-dt": ("0.0003", "0.002"),
    "--param": ("L=nan", "nope=1", "L", "m_p=1e308", "L=-0.3"),
    "--option": ("nope=2", "kp=[1, 2]", "kp=" + "[" * 3000, "error_gain=1e400", "=", "x"),
    "--order": ("7",),
    "--gamma": ("3",),
    "--kp": ("-5",),
    "--port": ("70000",),
    "--controllers": ("nope",),
    "--x": ("3",),
    "--torque-limit": ("0.5", "1e-3"),
    "--grid": ("0",),
}
#: Never drawn as hostile for the option: "-6e-1" reads as another option there.
NOT_HOSTILE = {"--plant-dt": ("-6e-1",)}
#: Hostile values whose fix is in another part of the package (issue 10), left out here
#: until it is merged: kinematics overflows at 1e308 (item 7, robot/), a truncated run
#: file is a BadZipFile (item 5, sim/runfile.py). Empty this once they are in.
AWAITING_OTHER_FIXES: dict[str, tuple[str, ...]] = {}
#: Values that let a command go on (cheap ones: the tiny cycle, few points).
VALID = {
    "--duration": ("0.05", "0.1"),
    "--control-rate": ("1000", "500"),
    "--plant-dt": ("0.001", "0.0005"),
    "--points": ("3",),
    "--dt": ("0.05",),
    "--payload": ("0.5", "0"),
    "--seed": ("0", "3"),
    "--kp": ("100",),
    "--kd": ("5",),
    "--order": ("1", "3"),
    "--gamma": ("0.5",),
    "--input-scale": ("100",),
    "--payload-mass": ("0.5",),
    "--param": ("L=0.35", "m_p=0.8"),
    "--option": ("error_gain=1",),
    "--speed": ("1", "2"),
    "--port": ("8000",),
    "--repeat": ("1",),
    "--x": ("0", "0.05", "-0.6"),
    "--q": ("0.3", "0.5"),
    "--controllers": ("pd", "pd-bsnn"),
    "--controller": ("pd", "pd-bsnn", "pid", "pd-gravity", "computed-torque"),
    "--scenario": ("2",),
    "--trajectory": ("tiny.toml",),
    "--out": ("out",),
    "--html": ("out.html",),
    "result": ("run.npz",),
    "--torque-limit": ("10", "20"),
    "--velocity-limit": ("5", "20"),
    "--grid": ("3",),
    "--coulomb": ("0", "0.1"),
    "--cycle": ("tiny.toml",),
}
#: The options that take a path, and the sample files they are drawn from.
PATH_OPTIONS = ("--out", "--trajectory", "--html", "result", "--cycle")
SAMPLES = (
    "tiny.toml", "deep.json", "ragged.json", "rest.toml", "nan.json", "garbage.toml",
    "cycle.csv", "missing.toml", "adir", "afile", "afile/under", "/sys/delta-pin", "run.npz",
    "trunc.npz", "bytes.npz", "table.csv", "out", "out.html", "adir/",
)  # fmt: skip
#: Never drawn: they open a browser, take minutes, or are handled by argparse itself.
SKIP = {"--help", "--traceback", "--open", "--study", "--version"}
#: Added to every command line (no progress bar; reproduce quick; play exports HTML).
FORCED = {
    "simulate": ["--no-progress"],
    "reproduce": ["--quick", "--no-progress"],
    "play": [],
    "compare-models": [],
    "urdf": [],
    "kinematics": [],
    "optimize": ["--no-check"],
}
EXAMPLES = {
    "kinematics": 60,
    "simulate": 40,
    "reproduce": 20,
    "play": 20,
    "urdf": 8,
    "compare-models": 8,
    "optimize": 15,
}
TINY = """start = [0.0, 0.0, -0.62]
[[segments]]
type = "move"
to = [0.02, 0.0, -0.63]
duration = 0.05
[[segments]]
type = "rest"
duration = 0.05
payload = true
"""


def _subcommands() -> dict[str, argparse.ArgumentParser]:
    parser, _ = build_parser()
    return parser._subparsers._group_actions[0].choices  # type: ignore[union-attr]


COMMANDS = _subcommands()


@pytest.fixture(scope="module")
def samples(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The files the path options are drawn from: valid, malformed, missing, misplaced."""
    root = tmp_path_factory.mktemp("samples")
    (root / "tiny.toml").write_text(TINY)
    (root / "deep.json").write_text("[" * 100_000 + "]" * 100_000)
    (root / "ragged.json").write_text(
        '{"start": [[0, 0], 0, -0.62], "segments": [{"type": "move", "to": [[1], [2, 3]], '
        '"duration": 1}]}'
    )
    (root / "rest.toml").write_text(TINY + '[[segments]]\ntype = "rest"\nduration = 1e9\n')
    (root / "nan.json").write_text(
        '{"start": [0, 0, NaN], "segments": [{"type": "rest", "duration": 1}]}'
    )
    (root / "garbage.toml").write_bytes(bytes(range(256)) * 3)
    (root / "cycle.csv").write_text("t,x\n0,1\n")
    (root / "adir").mkdir()
    (root / "afile").write_text("a regular file\n")
    with contextlib.redirect_stdout(io.StringIO()):
        assert main(["simulate", "--trajectory", str(root / "tiny.toml"), "--out",
                     str(root / "run"), "--no-progress", "--controller", "pd"]) == 0  # fmt: skip
    shutil.copy(next((root / "run").glob("*.npz")), root / "run.npz")
    shutil.rmtree(root / "run")
    data = (root / "run.npz").read_bytes()
    (root / "trunc.npz").write_bytes(data[: len(data) // 2])
    (root / "bytes.npz").write_bytes(os.urandom(2000))
    (root / "table.csv").write_text("t_s,q1_rad\n0,0\n")
    return root


def _valid(option: str, action: argparse.Action) -> list[str]:
    pool = list(VALID.get(option, ()))
    if action.choices is not None:
        pool += [str(c) for c in action.choices if str(c) != "mujoco"]  # mujoco: slow to load
    return pool or ["1"]


def _hostile(option: str) -> list[str]:
    pool = list(SAMPLES) if option in PATH_OPTIONS else list(HOSTILE)
    pool += HOSTILE_FOR.get(option, ())
    left_out = NOT_HOSTILE.get(option, ()) + AWAITING_OTHER_FIXES.get(option, ())
    return [v for v in pool if v not in left_out + VALID.get(option, ())]


@st.composite
def command_lines(draw: st.DrawFn, command: str) -> list[str]:
    """The command, some of its options with valid values, and zero to two of them (or a
    stray word) hostile: a wrong value, a wrong number of values."""
    sub = COMMANDS[command]
    actions = [
        a
        for a in sub._actions
        if not (set(a.option_strings) & SKIP) and (not a.option_strings or draw(st.booleans()))
    ]
    for group in sub._mutually_exclusive_groups:  # one of each group, most of the time
        members = [a for a in group._group_actions if a in actions]
        if len(members) > 1 and draw(st.integers(0, 4)):
            actions = [a for a in actions if a not in members[1:]]
        if not members and group.required and draw(st.integers(0, 4)):
            actions.append(draw(st.sampled_from(group._group_actions)))
    names = [a.option_strings[-1] if a.option_strings else a.dest for a in actions]
    bad = set(draw(st.lists(st.sampled_from(names), max_size=2))) if names else set()
    args: list[str] = [command]
    for action, option in zip(actions, names, strict=True):
        if action.nargs == 0:  # a flag
            args.append(option)
            continue
        spans = {None: (1, 1), "?": (0, 1), "+": (1, 2), "*": (0, 2)}
        lo, hi = (action.nargs,) * 2 if isinstance(action.nargs, int) else spans[action.nargs]
        n = draw(st.integers(lo, hi))
        if option in bad and draw(st.integers(0, 4)) == 0:
            n = max(0, n + draw(st.sampled_from((-1, 1))))  # a wrong number of values
        values = [draw(st.sampled_from(_valid(option, action))) for _ in range(n)]
        if option in bad and values:
            values[draw(st.integers(0, n - 1))] = draw(st.sampled_from(_hostile(option)))
        args += ([option] if action.option_strings else []) + values
    if draw(st.integers(0, 9)) == 0:
        args.insert(draw(st.integers(1, len(args))), draw(st.sampled_from(HOSTILE)))
    if command == "play" and "--html" not in args:
        args += ["--html", "out.html"]
    if command == "compare-models" and "--points" not in args:
        args += ["--points", "3", "--dt", "0.05"]
    return args + FORCED[command]


@contextlib.contextmanager
def _chdir(path: Path) -> Iterator[None]:
    old = Path.cwd()
    os.chdir(path)
    try:
        yield
    finally:
        os.chdir(old)


@contextlib.contextmanager
def _sandbox(samples: Path) -> Iterator[Path]:
    """A fresh copy of the samples as the working folder, the memory limit lowered."""
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp) / "work"
        shutil.copytree(samples, work)
        with _chdir(work), mock.patch.dict(os.environ, {"DELTA_PIN_MAX_BYTES": "4e6"}):
            yield work


def _files(root: Path) -> dict[Path, float]:
    return {p: p.stat().st_mtime for p in root.rglob("*") if p.is_file()}


def _complete(path: Path) -> None:
    """A file the command wrote is whole: an HTML page ends, JSON parses, a run file loads."""
    head = path.read_bytes()[:200].lstrip().lower()
    if head.startswith((b"<!doctype html", b"<html")):  # whatever its name (--html deep.json)
        assert path.read_text().rstrip().lower().endswith("</html>"), path
    elif path.suffix == ".json":
        json.loads(path.read_text())
    elif path.suffix == ".npz":
        RunRecord.load(path)


def check_edges(argv: list[str], samples: Path) -> None:
    with _sandbox(samples) as work:
        before = _files(work)
        out, err = io.StringIO(), io.StringIO()
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            code = main(argv)
        text = err.getvalue()
        event(f"exit status {code}")
        assert code in (0, 1, 2, 3), (argv, code, text)
        assert "Traceback" not in text and "internal error" not in text, (argv, text)
        if code != 0:
            lines = [line for line in text.splitlines() if line.strip()]
            assert len(lines) == 1 and "error" in lines[0], (argv, text)
        for path, mtime in _files(work).items():
            assert not path.name.endswith((".tmp", ".staging", ".old")), (argv, path)
            if before.get(path) != mtime:  # written by the command: whole
                _complete(path)
        assert not [p for p in work.rglob(".*") if p.is_dir()], argv  # no staging folder


@pytest.mark.parametrize("command", list(EXAMPLES))
def test_random_command_lines_fail_in_one_line(command: str, samples: Path) -> None:
    @settings(
        max_examples=EXAMPLES[command],
        deadline=None,
        suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
    )
    @given(command_lines(command))
    def run(argv: list[str]) -> None:
        check_edges(argv, samples)

    run()


@settings(max_examples=40, deadline=None)
@given(st.lists(st.sampled_from([*COMMANDS, "nope", "--bogus", "-6e-1", *HOSTILE]), max_size=4))
def test_random_words_are_usage_errors_in_one_line(words: list[str]) -> None:
    if words[:1] and words[0] in COMMANDS:
        words = [*words, "--bogus"]  # so that nothing runs: every line here is malformed
    err = io.StringIO()
    with tempfile.TemporaryDirectory() as tmp, _chdir(Path(tmp)):
        with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(err):
            code = main(words)
    if not words:
        assert code == 2  # the help, and the usage status
        return
    lines = [line for line in err.getvalue().splitlines() if line.strip()]
    assert code == 2 and len(lines) == 1 and "error" in lines[0], (words, err.getvalue())


def test_sample_files_exercise_what_they_should(samples: Path) -> None:
    """The fuzz's sample files fail for the reason they were made for (else it tests less)."""
    cases = {
        "deep.json": "nested too deeply",
        "ragged.json": "coordinate 0",
        "rest.toml": "memory",
        "nan.json": "finite",
        "garbage.toml": "garbage.toml",
        "cycle.csv": ".toml or .json",
    }
    for name, reason in cases.items():
        err = io.StringIO()
        with _sandbox(samples), contextlib.redirect_stderr(err):
            assert main(["simulate", "--trajectory", name, "--no-progress"]) == 1, name
        assert reason in err.getvalue(), (name, err.getvalue())
    record = RunRecord.load(samples / "run.npz")
    assert np.isfinite(record.t).all() and len(record.t) > 1
