"""The ``play`` command: replay a saved run in Meshcat, or export it as HTML."""

from __future__ import annotations

import argparse
from typing import TYPE_CHECKING

from ..progress import say
from ..validation import output_file
from .options import Parser, Runner, count, port, positive_number
from .options import path as path_option

if TYPE_CHECKING:
    from ..view import DeltaViewer

__all__ = ["add_play"]


def add_play(sub: argparse._SubParsersAction[Parser]) -> Runner:
    p = sub.add_parser(
        "play",
        help="replay a saved run (.npz from reproduce or simulate --out) live in Meshcat",
        description=(
            "Start a Meshcat server on loopback, print its address on stderr, wait for a "
            "browser to connect, then replay the run's motion (robot, payload, desired and "
            "actual paths) at --speed times real time. After the playback the page stays "
            "served (a tab opened late still shows the last pose) until Ctrl-C, which ends the "
            "command normally (exit 0); --exit ends it when the playback does. The server "
            "never outlives the command."
        ),
    )
    p.add_argument(
        "result", type=path_option, help="a run's .npz file (e.g. results/runs/full-s2-pd-bsnn.npz)"
    )
    p.add_argument(
        "--speed", type=positive_number, default=1.0, help="playback speed (1: real time)"
    )
    p.add_argument("--host", default="127.0.0.1", help="address the page is served on (loopback)")
    p.add_argument("--port", type=port, default=None, help="web port (default: the first free)")
    p.add_argument("--open", action="store_true", help="open the page in the default browser")
    p.add_argument("--no-wait", action="store_true", help="play without waiting for a browser")
    p.add_argument("--repeat", type=count, default=1, help="play it this many times")
    p.add_argument(
        "--exit",
        action="store_true",
        help="exit when the playback ends (default: keep the page served until Ctrl-C)",
    )
    p.add_argument(
        "--html", type=path_option, default=None, metavar="FILE",
        help="instead of playing, write the run as a self-contained HTML animation",
    )  # fmt: skip
    return _run_play


def _say_url(url: str, state: str) -> None:
    say(f"Meshcat: {url} ({state}; Ctrl-C to stop)")


def _keep(viewer: DeltaViewer) -> None:
    """After the playback: say so on stderr, then serve the page until Ctrl-C."""
    from ..view.export import hold

    say(f"playback done; {viewer.url} stays served until Ctrl-C (--exit: stop after playing)")
    hold(viewer)


def _run_play(args: argparse.Namespace) -> int:
    from ..view import export_file, play_file

    if args.html is not None:
        output_file("--html", args.html)
        print(export_file(args.result, args.html))
        return 0
    state = "playing" if args.no_wait else "waiting for a browser"
    play_file(
        args.result,
        speed=args.speed,
        host=args.host,
        port=args.port,
        open=args.open,
        wait_for_browser=0.0 if args.no_wait else None,
        repeat=args.repeat,
        on_ready=lambda url: _say_url(url, state),
        on_done=None if args.exit else _keep,
    )
    return 0
