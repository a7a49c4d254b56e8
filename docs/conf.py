"""Sphinx configuration of delta-pin's documentation (docs/building.md says why Sphinx).

Build: ``python -m sphinx -W --keep-going -b html docs docs/_build/html``.
"""

from __future__ import annotations

import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))  # _cli.py: the command line's parser for sphinx-argparse

from delta_pin import __version__  # noqa: E402

project = "delta-pin"
author = "delta-pin developers"
copyright = "delta-pin developers"  # noqa: A001
release = version = __version__

extensions = [
    "myst_parser",
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "sphinx.ext.napoleon",
    "sphinxarg.ext",
]
source_suffix = {".md": "markdown"}
root_doc = "index"
# _build: the output; README.md-like files that are not pages are not here
exclude_patterns = ["_build", "Thumbs.db", ".DS_Store"]

# MyST: GitHub-style anchors for headings down to ### (links such as model.md#bounds),
# and `[text](page.md#anchor)` links checked at build time (a missing one is a warning).
myst_heading_anchors = 3
myst_enable_extensions: list[str] = []

# autodoc: the docstrings as written (reST roles), signatures with their annotations
autodoc_default_options = {"members": True, "show-inheritance": True}
autodoc_member_order = "bysource"
autodoc_typehints = "signature"
autosummary_generate = False

html_theme = "furo"
html_title = f"delta-pin {release}"
html_static_path: list[str] = []
# no external resources: the page must render offline (the browser test has no network)
html_theme_options = {"navigation_with_keys": True}

# napoleon: Google-style sections, and the sections of our own the docstrings use
napoleon_google_docstring = True
napoleon_numpy_docstring = False
napoleon_use_rtype = False
napoleon_custom_sections = [
    ("Geometry", "params_style"),
    ("Inertia", "params_style"),
    ("Joint range and environment", "params_style"),
    ("Time series", "params_style"),
    ("Other attributes", "notes_style"),
    ("Full configurations", "notes_style"),
]


# One home per class. A class is exported by its subpackage and often by delta_pin too, and
# autodoc registers each class under its defining module's name (":canonical:"), so a class
# documented on two pages is a duplicate. It is documented on api/delta_pin when
# delta_pin.__all__ has it, else on the page of the subpackage that defines it; the other
# pages list it in their module's summary and link there.
def _home(obj: object) -> str | None:
    import delta_pin

    if any(getattr(delta_pin, name) is obj for name in delta_pin.__all__):
        return "api/delta_pin"
    parts = getattr(obj, "__module__", "").split(".")
    if parts[0] == "controllers":
        return "api/controllers"
    if parts[0] == "delta_pin" and len(parts) > 1:
        return f"api/{parts[1]}"
    return None


def _skip_elsewhere(app, what, name, obj, skip, options):  # type: ignore[no-untyped-def]
    if skip or what != "module" or not isinstance(obj, type):
        return None
    home = _home(obj)
    return True if home is not None and home != app.env.docname else None


def setup(app):  # type: ignore[no-untyped-def]
    app.connect("autodoc-skip-member", _skip_elsewhere)
