"""The entry point: the parser of every command, and what the command line does at its
edges (errors, interrupts, a closed stdout)."""

from __future__ import annotations

import argparse
import contextlib
import os
import signal
import sys
import traceback
from collections.abc import Callable, Iterator, Sequence
from typing import NoReturn

from ..errors import DeltaError
from ..files import Terminated, sigterm_as_interrupt
from ..progress import say
from .model import add_compare_models, add_kinematics, add_urdf
from .optimize import add_optimize
from .options import Parser, Runner, add_traceback
from .play import add_play
from .reproduce import add_reproduce
from .simulate import add_simulate

__all__ = [
    "main",
    "build_parser",
    "TRACEBACK_VARIABLE",
    "EXIT_ERROR",
    "EXIT_USAGE",
    "EXIT_CHECK_FAILED",
    "EXIT_BROKEN_PIPE",
    "EXIT_INTERRUPTED",
    "EXIT_TERMINATED",
]

#: The environment variable that, set to 1, prints the full trace of an error.
TRACEBACK_VARIABLE = "DELTA_PIN_TRACEBACK"

#: Exit status of a refused input, a failed run, a file that cannot be read or written.
EXIT_ERROR = 1
#: Exit status of a malformed command line (argparse's).
EXIT_USAGE = 2
#: Exit status of ``reproduce --check`` when an acceptance check fails.
EXIT_CHECK_FAILED = 3
#: Exit status when stdout was closed early (``delta-pin ... | head -1``): 128 + SIGPIPE,
#: what a shell reports for a program the signal stopped.
EXIT_BROKEN_PIPE = 141
#: Exit status after Ctrl-C (SIGINT): 128 + 2.
EXIT_INTERRUPTED = 130
#: Exit status after SIGTERM: 128 + 15 (cleaned up as after Ctrl-C).
EXIT_TERMINATED = 143

_EPILOG = (
    "Exit status: 0 done; 1 an error (one line on stderr naming the input and what is valid); "
    "2 a malformed command line; 3 reproduce --check failed; 130 interrupted (Ctrl-C); "
    "143 terminated (SIGTERM); 141 stdout closed early (a pipe whose reader left, e.g. "
    "| head: what was printed after is lost, the files written are complete; a sweep's "
    "summary is printed after its results and manifest). No stdout or stderr at all (>&-, "
    "2>&-) is not an error: what would go there is dropped; a broken stderr turns the "
    "progress bar off. Files are written whole or not at all. --traceback (or "
    "DELTA_PIN_TRACEBACK=1) prints the full trace of an error, for a bug report."
)


def add_sweep(sub: argparse._SubParsersAction[Parser]) -> Runner:
    """``sweep``: many closed-loop cases on a process pool or Dask (:mod:`delta_pin.sweep`)."""
    from ..sweep.command import add_parser

    return add_parser(sub)


_COMMANDS: tuple[Callable[[argparse._SubParsersAction[Parser]], Runner], ...] = (
    add_urdf,
    add_kinematics,
    add_compare_models,
    add_reproduce,
    add_simulate,
    add_play,
    add_sweep,
    add_optimize,
)


def build_parser() -> tuple[argparse.ArgumentParser, dict[str, Runner]]:
    """The argument parser and the runner of each sub-command."""
    parser = Parser(
        prog="delta-pin",
        description=(
            "A Delta parallel robot in Pinocchio: the paper's simplified model beside the full "
            "closed-loop plant, PD + BSNN control (Escorcia-Hernandez et al., CoDIT 2019), "
            "Meshcat playback."
        ),
        epilog=_EPILOG,
    )
    from .._version import __version__

    parser.add_argument("--version", action="version", version=f"delta-pin {__version__}")
    add_traceback(parser, top=True)
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    runners: dict[str, Runner] = {}
    for add in _COMMANDS:
        before = set(sub.choices)
        runner = add(sub)
        (name,) = set(sub.choices) - before
        add_traceback(sub.choices[name])
        runners[name] = runner
    return parser, runners


def _say(prog: str, text: str) -> None:
    """One line on stderr (whatever the message holds); dropped when stderr is gone."""
    say(f"{prog}: {text}")


def _trace() -> None:
    """The trace of the error being handled, on stderr; dropped when stderr is gone."""
    try:
        sys.stderr.write(traceback.format_exc())
        sys.stderr.flush()
    except (OSError, ValueError, AttributeError):  # closed, broken, or None
        pass


@contextlib.contextmanager
def _standard_streams() -> Iterator[None]:
    """The standard streams a run may rely on, whatever the caller left open.

    A descriptor 0, 1 or 2 closed at start (``>&-``, ``2>&-``) is opened on /dev/null: else
    the next file opened takes its number, and what goes to that stream (a worker's
    stderr, a library's message) is written into that file (a sweep's lock or rows). A
    missing ``sys.stdout`` or ``sys.stderr`` (``None``, as Python leaves a closed one) is a
    /dev/null stream for the run, so what would be printed there is dropped, never sent to
    the other stream or an error."""
    for fd, flags in ((0, os.O_RDONLY), (1, os.O_WRONLY), (2, os.O_WRONLY)):
        try:
            os.fstat(fd)
        except OSError:
            with contextlib.suppress(OSError):
                new = os.open(os.devnull, flags)  # the lowest free number: fd itself
                if new != fd:
                    os.dup2(new, fd)
                    os.close(new)
    added = []
    for name in ("stdout", "stderr"):
        if getattr(sys, name) is None:
            setattr(sys, name, open(os.devnull, "w", encoding="utf-8"))  # noqa: SIM115
            added.append(name)
    try:
        yield
    finally:
        for name in added:
            stream = getattr(sys, name)
            setattr(sys, name, None)
            with contextlib.suppress(OSError, ValueError, AttributeError):
                stream.close()


def _quiet_stdout() -> None:
    """Point stdout at /dev/null, so the interpreter's last flush of a closed pipe is silent."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
    except (OSError, ValueError, AttributeError):  # no file descriptor (captured in-process)
        pass


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the command line: the exit status (see ``--help``). The ``delta-pin``
    script, ``python -m delta_pin``, ``python -m delta_pin.cli`` and
    ``python -m delta_pin.sweep`` all run it.

    Every failure is one line on stderr and a non-zero status (2 for a malformed command
    line, as argparse has it), never a traceback unless asked for; ``--help`` and
    ``--version`` exit through ``SystemExit(0)``, as argparse does.
    SIGTERM is handled as Ctrl-C (temporary files removed, then exit 143). A closed or
    broken stderr stops nothing (its lines are dropped); a closed stdout pipe is 141 once
    the command's work is done, no stdout at all is not an error."""
    with _standard_streams(), sigterm_as_interrupt():
        return _main(argv)


def run(argv: Sequence[str] | None = None) -> NoReturn:
    """The process's entry point (the ``delta-pin`` script and every ``python -m``): exit
    with :func:`main`'s status. Once the command's work is done and its status decided (its
    files written or removed), a SIGINT or SIGTERM changes nothing and is ignored while the
    interpreter shuts down: Python puts its own handlers back to the default late in its
    shutdown, and a signal there killed the process with no message and a status (-2) that
    said it was cut off mid-work (tests/test_pool.py). :func:`main` itself leaves the
    handlers as they were (it is also called in-process)."""
    code = main(argv)
    for sig in (signal.SIGINT, signal.SIGTERM):
        with contextlib.suppress(ValueError, OSError):  # not the main thread: leave them
            signal.signal(sig, signal.SIG_IGN)
    sys.exit(code)


def _main(argv: Sequence[str] | None) -> int:
    env = os.environ.get(TRACEBACK_VARIABLE, "").strip().lower()
    trace = env not in ("", "0", "false", "no")
    prog = "delta-pin"
    try:
        parser, runners = build_parser()
        try:
            args = parser.parse_args(argv)
        except SystemExit as stop:
            if stop.code in (0, None):  # --help, --version: argparse's own exit
                sys.stdout.flush()  # a closed stdout shows here (BrokenPipeError, below)
                raise
            return stop.code if isinstance(stop.code, int) else EXIT_USAGE
        trace = trace or bool(getattr(args, "traceback", False))
        if args.command is None:
            parser.print_help()
            return EXIT_USAGE
        prog = f"delta-pin {args.command}"
        code = runners[args.command](args)
        sys.stdout.flush()
        return code
    except BrokenPipeError:
        _quiet_stdout()
        return EXIT_BROKEN_PIPE
    except KeyboardInterrupt as exc:
        if trace:
            _trace()
        terminated = isinstance(exc, Terminated)
        _say(prog, "terminated (SIGTERM)" if terminated else "interrupted")
        return EXIT_TERMINATED if terminated else EXIT_INTERRUPTED
    except (DeltaError, OSError, MemoryError) as exc:
        if trace:
            _trace()
        what = "out of memory" if isinstance(exc, MemoryError) else str(exc) or type(exc).__name__
        _say(prog, f"error: {what}")
        return EXIT_ERROR
    except Exception as exc:  # a bug: say so, and how to get the trace for the report
        if trace:
            _trace()
        how = "above" if trace else f"of --traceback (or {TRACEBACK_VARIABLE}=1)"
        _say(
            prog,
            f"internal error (a bug: please report it with the trace {how}): "
            f"{type(exc).__name__}: {exc}",
        )
        return EXIT_ERROR
