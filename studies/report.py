"""Figures (PNG) and a summary table (Markdown) of a study from its sweep results.

    python studies/report.py NAME --results DIR [--results DIR ...] --out docs/studies

NAME is one of the studies (speed, robustness, scenario2, border), each the spec
``delta_pin/specs/NAME.toml`` shipped with the package, run by ``delta-pin sweep --example
NAME --out DIR``; several
``--results`` folders are merged (one row per case id). Writes ``OUT/NAME.md``,
``OUT/NAME_*.png`` and ``OUT/NAME.json`` (the numbers the study pages quote).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from reports import REPORTS  # noqa: E402
from reports.common import load_rows, provenance, write_text  # noqa: E402


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("name", choices=sorted(REPORTS), help="the study")
    parser.add_argument(
        "--results",
        type=Path,
        action="append",
        required=True,
        metavar="DIR",
        help="a sweep folder of the study (repeat to merge several)",
    )
    parser.add_argument("--out", type=Path, default=Path("docs/studies"), metavar="DIR")
    args = parser.parse_args(argv)
    rows = load_rows(args.results)
    summary = REPORTS[args.name](rows, args.out)
    md = args.out / f"{args.name}.md"
    text = md.read_text(encoding="utf-8") + "\n" + provenance(rows, args.results)
    write_text(md, text)
    write_text(args.out / f"{args.name}.json", json.dumps(summary, indent=1, default=str) + "\n")
    for path in sorted(args.out.glob(f"{args.name}*")):
        print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
