"""``python -m delta_pin.sweep SPEC.toml --out DIR ...``: ``delta-pin sweep`` through the
command line's one entry point (:func:`delta_pin.cli.main.run`): its exit statuses, one-line
errors, ``--traceback``, SIGTERM cleaned up as Ctrl-C, closed streams."""

from __future__ import annotations

import sys
from collections.abc import Sequence

from ..cli.main import main as cli_main
from ..cli.main import run

__all__ = ["main"]


def main(argv: Sequence[str] | None = None) -> int:
    """``delta-pin sweep`` with ``argv`` (default: this process's arguments)."""
    return cli_main(["sweep", *(sys.argv[1:] if argv is None else argv)])


if __name__ == "__main__":
    run(["sweep", *sys.argv[1:]])
