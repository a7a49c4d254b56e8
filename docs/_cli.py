"""The command line's parser, for sphinx-argparse (docs/cli.md): the one the program runs."""

from __future__ import annotations

import argparse

from delta_pin.cli.main import build_parser


def parser() -> argparse.ArgumentParser:
    """``delta-pin``'s parser with every sub-command, as :func:`delta_pin.cli.main` builds it."""
    return build_parser()[0]
