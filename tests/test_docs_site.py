"""The documentation site: it builds with warnings as errors (broken links, pages no table of
contents lists and docstrings that do not parse included), and its front page, opened in
headless Chromium, shows the title and the figure with no error in the browser's console.

The build takes about a minute; CI builds the site once (``.ci/run``) and points
``DELTA_PIN_DOCS_SITE`` at it. Without the ``docs`` extra these tests skip with the reason,
except under CI, where they fail.
"""

from __future__ import annotations

import importlib.util
import os
import subprocess
import sys
from pathlib import Path

import browser as br
import pytest
from pages import ROOT

pytestmark = pytest.mark.slow

TOOLS = ("sphinx", "myst_parser", "furo", "sphinxarg")


def _in_ci() -> bool:
    return os.environ.get("CI", "").strip().lower() not in ("", "0", "false", "no")


def _require(reason: str | None) -> None:
    if reason is None:
        return
    if _in_ci():
        pytest.fail(f"the documentation tests must run in CI: {reason}")
    pytest.skip(reason)


@pytest.fixture(scope="module")
def site(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The built HTML: CI's (``DELTA_PIN_DOCS_SITE``), else a fresh build of the checkout."""
    given = os.environ.get("DELTA_PIN_DOCS_SITE")
    if given:
        return Path(given)
    missing = [t for t in TOOLS if importlib.util.find_spec(t) is None]
    _require(
        f"the docs extra is not installed: pip install -e '.[docs]' ({missing})"
        if missing
        else None
    )
    out = tmp_path_factory.mktemp("site")
    command = [sys.executable, "-m", "sphinx", "-W", "--keep-going", "-q", "-b", "html"]
    command += ["-d", str(out / "doctrees"), str(ROOT / "docs"), str(out / "html")]
    proc = subprocess.run(command, cwd=ROOT, capture_output=True, text=True, timeout=900)
    assert proc.returncode == 0, proc.stderr[-4000:]
    return out / "html"


def test_the_site_has_every_page_and_the_generated_ones(site: Path) -> None:
    for name in ("index", "getting-started", "model", "reproducing", "sweeps", "cli", "changelog"):
        assert (site / f"{name}.html").is_file(), name
    cli = (site / "cli.html").read_text(encoding="utf-8")
    for text in ("reproduce", "sweep", "--dry-run", "--check-sample"):  # from the parser
        assert text in cli, text
    api = (site / "api" / "delta_pin.html").read_text(encoding="utf-8")
    for name in ("run_closed_loop", "FullPlant", "DeltaParameters", "SweepSpecError"):
        assert f'id="delta_pin.{name}"' in api, name
    assert 'id="controllers.PDBSNN"' in (site / "api" / "controllers.html").read_text()
    # a class exported twice is documented once, where delta_pin exports it
    assert 'id="delta_pin.dynamics.FullPlant"' not in (site / "api" / "dynamics.html").read_text()


@pytest.mark.browser
def test_the_front_page_renders_in_chromium(site: Path) -> None:
    _require(br.missing_browser_reason())
    problems: list[str] = []
    with br.HeadlessChromium(width=1200, height=900) as chromium:
        page = chromium.new_page()
        page.on("console", lambda m: problems.append(m.text) if m.type == "error" else None)
        page.on("pageerror", lambda e: problems.append(str(e)))
        page.on("requestfailed", lambda r: problems.append(f"request failed: {r.url}"))
        page.goto((site / "index.html").as_uri(), wait_until="load")
        assert page.title().startswith("delta-pin")
        heading = page.locator("article h1").first
        assert heading.is_visible() and heading.inner_text().strip().startswith("delta-pin")
        figure = page.locator("article img").first
        figure.scroll_into_view_if_needed()
        assert figure.is_visible()
        width = figure.evaluate("img => img.complete ? img.naturalWidth : 0")
        assert width > 100, "the figure did not load"
        box = figure.bounding_box()
        assert box is not None and box["width"] > 200 and box["height"] > 100, box
    assert problems == [], problems
