"""The paper's reproduction: its numbers (data), the tables, the acceptance checks, the
reproduce job, the study and the figures, a module each."""

from __future__ import annotations

from .reproduce import reproduce
from .study import study

__all__ = [
    "reproduce",
    "study",
]
