"""The paper's reproduction: its tables, the acceptance checks, the reproduce job, the study
and the figures."""

from __future__ import annotations

from .reproduce import reproduce, study

__all__ = [
    "reproduce",
    "study",
]
