#!/usr/bin/env python3
"""Write docs/robot.png: the Delta in Meshcat, as a browser shows it.

The picture is taken with delta-pin's own machinery: the default pick-and-place
cycle is exported as a self-contained HTML animation (:func:`delta_pin.view.export_html`),
which headless Chromium opens and seeks to mid-transfer, payload on board
(:func:`browser.screenshot`, scripts/browser.py). Needs Debian's ``chromium`` and
``playwright`` (pip; never ``playwright install``).

Usage: python scripts/screenshot.py [--out docs/robot.png] [--time 4.5]
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
if str(REPO) not in sys.path:  # run from a checkout without installing
    sys.path.insert(0, str(REPO))

import browser  # noqa: E402  (scripts/browser.py, beside this file)
import numpy as np  # noqa: E402
from PIL import Image  # noqa: E402

from delta_pin.robot.model import DeltaModel  # noqa: E402
from delta_pin.trajectory.cycle import default_cycle  # noqa: E402
from delta_pin.view import export_html  # noqa: E402

#: The README's picture must stay small.
MAX_BYTES = 300_000


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--out", type=Path, default=REPO / "docs" / "robot.png")
    parser.add_argument("--time", type=float, default=4.5, help="time in the cycle [s]")
    parser.add_argument("--width", type=int, default=800)
    parser.add_argument("--height", type=int, default=600)
    parser.add_argument("--colours", type=int, default=256, help="PNG palette size")
    args = parser.parse_args(argv)

    reason = browser.missing_browser_reason()
    if reason is not None:
        print(f"cannot take the screenshot: {reason}", file=sys.stderr)
        return 2

    dm = DeltaModel.load()
    cycle = default_cycle(dm.params)
    ref = cycle.precompute(dt=1.0 / 60.0)
    qs = np.array([dm.assemble_from_position(x) for x in ref.x])
    with tempfile.TemporaryDirectory(prefix="delta-pin-shot-") as tmp:
        html = export_html(
            Path(tmp) / "cycle.html",
            ref.t,
            qs,
            desired_path=ref.x,
            payload_active=ref.payload,
            model=dm,
            payload_mass=1.0,
            play=False,
        )
        img = browser.screenshot(html, width=args.width, height=args.height, time_s=args.time)
    if browser.distinct_colours(img) < 100:
        print("the page looks blank: not writing it", file=sys.stderr)
        return 1
    args.out.parent.mkdir(parents=True, exist_ok=True)
    # A palette keeps the PNG small; the scene has few distinct hues.
    Image.fromarray(img).quantize(colors=args.colours, dither=Image.Dither.NONE).save(
        args.out, optimize=True
    )
    size = args.out.stat().st_size
    print(f"wrote {args.out} ({img.shape[1]}x{img.shape[0]}, {size / 1000:.0f} kB)")
    if size > MAX_BYTES:
        print(f"{args.out} is over {MAX_BYTES // 1000} kB", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
