"""Imported first by delta_pin: the environment's check (:mod:`delta_pin.environment`), so
that a pin too old is one line naming the versions and the fix, not a ``TypeError`` later."""

from __future__ import annotations

from .environment import check_at_import

check_at_import()
