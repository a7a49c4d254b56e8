"""Shared test setup: the headless-browser helpers live in scripts/ (they are not part of the
runtime package), so the tests that drive Chromium import them from there."""

from __future__ import annotations

import sys
from pathlib import Path

SCRIPTS = Path(__file__).resolve().parent.parent / "scripts"
if str(SCRIPTS) not in sys.path:
    sys.path.insert(0, str(SCRIPTS))
