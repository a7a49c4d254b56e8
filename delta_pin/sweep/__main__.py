"""``python -m delta_pin.sweep SPEC.toml --out DIR ...``: the sweep command on its own, with
the command line's error policy (a DeltaError is one line on stderr and exit status 1)."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence

from ..errors import DeltaError
from .command import add_parser


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="delta-pin")
    runner = add_parser(parser.add_subparsers(dest="command"))
    args = parser.parse_args(["sweep", *(sys.argv[1:] if argv is None else argv)])
    try:
        return runner(args)
    except DeltaError as exc:
        print(f"delta-pin sweep: error: {exc}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print("delta-pin sweep: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
