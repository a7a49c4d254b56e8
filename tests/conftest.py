"""Shared test setup: the headless-browser helpers live in scripts/ (they are not part of the
runtime package), so the tests that drive Chromium import them from there."""

from __future__ import annotations

import signal
import sys
from pathlib import Path

SCRIPTS = Path(__file__).resolve().parent.parent / "scripts"
if str(SCRIPTS) not in sys.path:
    sys.path.insert(0, str(SCRIPTS))

# A shell's background job (``cmd &`` without job control, as nohup'd CI runs are) starts
# with SIGINT ignored, and an ignored signal stays ignored across exec: every subprocess a
# test interrupts with SIGINT would then never see it (the test waits, fails, and leaves the
# child running). The tests send SIGINT on purpose, so they run with Python's own handler.
if signal.getsignal(signal.SIGINT) is signal.SIG_IGN:
    signal.signal(signal.SIGINT, signal.default_int_handler)
