"""``delta-pin sweep SPEC.toml --out DIR`` (or ``--example NAME``, a shipped spec): the
command line of a sweep.

:func:`add_parser` declares the sub-command on the ``delta-pin`` parser's sub-parsers and
returns :func:`run`, which raises :class:`~delta_pin.errors.DeltaError` for bad input (the
command line prints it on one line and exits with 1). Heavy modules are imported in
:func:`run` only, so ``--help`` stays fast.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable
from typing import Any

from ..cli.options import natural
from ..cli.options import path as path_option
from ..progress import say
from .examples import example_names, example_spec, examples_dir

__all__ = ["add_parser", "run"]


def add_parser(subparsers: argparse._SubParsersAction[Any]) -> Callable[[argparse.Namespace], int]:
    """Declare ``sweep`` on ``subparsers``; returns its runner (:func:`run`)."""
    p = subparsers.add_parser(
        "sweep",
        help="run many closed-loop cases from a TOML spec on a process pool or a Dask cluster",
        description=(
            "Run every case of a sweep spec (a grid and/or seeded random samples over the "
            "controller and its options, the plant, the scenario and payload, model errors, "
            "encoders, friction, the cycle's speed, the control rate and seeds) and write one "
            "row per case as it finishes to "
            "DIR/rows.jsonl, then DIR/results.parquet (with pyarrow: pip install "
            "'delta-pin[parquet]') and DIR/manifest.json. Running it again "
            "into the same DIR skips the finished cases; DIR must be new, empty, or the folder "
            "of an earlier run of the same spec (anything else is refused, untouched). A file "
            "that cannot be written there (a full disk) stops the sweep with exit status 1 and "
            "leaves the case it was writing to the next run; Ctrl-C (130) and SIGTERM (143) "
            "stop it as 'interrupted'. The summary on stdout comes last, after the results and "
            "the manifest: a stdout closed early (| head) gives 141 with the results complete."
        ),
    )
    names = example_names()
    which = p.add_mutually_exclusive_group(required=True)
    which.add_argument(
        "spec", nargs="?", type=path_option, metavar="SPEC.toml", help="the sweep spec (TOML)"
    )
    which.add_argument(
        "--example",
        choices=names,
        metavar="NAME",
        help=f"a spec shipped with delta-pin instead of SPEC.toml: {', '.join(names)} ('small': "
        "16 short cases, e.g. delta-pin sweep --example small --out results/sweep-small; the "
        "others are the documentation's studies, each with a -small sibling). Their folder: "
        f"{examples_dir()} (copy one to start your own)",
    )
    p.add_argument(
        "--out", type=path_option, required=True, metavar="DIR", help="the results folder"
    )
    p.add_argument(
        "--workers",
        type=int,
        default=None,
        metavar="N",
        help="worker processes, at most 4 x the CPUs and no more than the cases (default: the "
        "CPUs; with --engine dask and no --address, the size of a local Dask cluster)",
    )
    p.add_argument(
        "--engine",
        choices=("local", "dask"),
        default="local",
        help="local: a process pool (default); dask: a Dask cluster (pip install "
        "'delta-pin[dask]')",
    )
    p.add_argument(
        "--address",
        default=None,
        metavar="tcp://HOST:PORT",
        help="the Dask scheduler to use, tcp://HOST:PORT or tls://HOST:PORT (TLS set up in "
        "Dask's configuration); start workers with --nthreads 1. A peer that does not answer "
        "Dask's handshake within 10 s is refused",
    )
    p.add_argument(
        "--dry-run",
        action="store_true",
        help="check the spec, print the case count and a wall-time estimate, run nothing",
    )
    p.add_argument(
        "--samples",
        default=None,
        metavar="N[,N...]",
        help="run only the first N random samples of every grid point, one N per [[grid]] "
        "table (the last repeated): the full spec's first draws, e.g. a pilot or a smaller "
        "share for costly controllers",
    )
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument(
        "--no-batch",
        action="store_true",
        help="run every case on the single-case path (default: the compiled batch engine "
        "runs the cases it covers, in chunks; each row's engine column says which ran it)",
    )
    p.add_argument(
        "--check-sample",
        type=natural,
        default=0,
        metavar="K",
        help="after the run, run K of the batch engine's cases again on the single-case path "
        "and write the largest relative difference of their metrics into the manifest",
    )
    return run


def run(args: argparse.Namespace) -> int:
    """Run (or with ``--dry-run`` estimate) the sweep that ``args`` describe."""
    from ..errors import InvalidParameterError
    from .driver import BATCH_HINT, batch_available, check_workers, run_sweep
    from .dryrun import estimate
    from .engines import check_engine
    from .spec import limit_samples, load_spec
    from .store import PARQUET_HINT, has_parquet

    check_workers(args.workers, name="--workers")
    if args.address is not None and args.engine != "dask":
        raise InvalidParameterError("--address", args.address, "needs --engine dask")
    address = check_engine(args.engine, args.address, "--address")
    spec = load_spec(args.spec if args.example is None else example_spec(args.example))
    if args.samples is not None:
        spec = limit_samples(spec, _counts(args.samples))
    if args.dry_run:
        print(estimate(spec, args.out, args.workers, batch=not args.no_batch).summary())
        return 0
    if not args.no_batch and not batch_available():
        say(
            f"no numba: every case runs on the single-case path ({BATCH_HINT} for the batch engine)"
        )
    report = run_sweep(
        spec,
        args.out,
        args.workers,
        args.engine,
        address,
        progress=not args.no_progress,
        batch=not args.no_batch,
        check_sample=args.check_sample,
    )
    print(report.summary())
    for path in report.files.values():
        print(f"wrote {path}", file=sys.stdout)
    if "table" not in report.files and not has_parquet():
        say(f"results.parquet not written (no pyarrow: {PARQUET_HINT}); rows.jsonl holds the rows")
    return 0


def _counts(text: str) -> list[int]:
    from ..errors import InvalidParameterError

    try:
        return [int(n) for n in text.split(",")]
    except ValueError:
        raise InvalidParameterError("--samples", text, "integers N[,N...]") from None
