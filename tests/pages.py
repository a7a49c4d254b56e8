"""The README and the documentation pages as the tests read them: a page's text, one of its
``<!-- snippet: NAME -->`` code blocks, its text with the line breaks flattened."""

from __future__ import annotations

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
DOCS = ROOT / "docs"


def page(name: str) -> str:
    """``README.md`` or a page under docs/ (``"model.md"``, ``"studies/study4-border.md"``)."""
    path = ROOT / name if name == "README.md" else DOCS / name
    return path.read_text(encoding="utf-8")


def flat(text: str) -> str:
    """The text with every run of whitespace one space (a sentence across line breaks)."""
    return " ".join(text.split())


def snippet(name: str, where: str = "README.md") -> str:
    """The Python block after ``<!-- snippet: NAME -->`` in ``where``."""
    m = re.search(rf"<!-- snippet: {name} -->\s*```python\n(.*?)```", page(where), re.DOTALL)
    assert m, f"{where} lost its {name} snippet"
    return m.group(1)


def section(name: str, title: str) -> str:
    """The section of page ``name`` under the heading ``title`` (any level), to the next
    heading of any level."""
    text = page(name)
    m = re.search(rf"^#+ {re.escape(title)}\n", text, re.MULTILINE)
    assert m, f"{name} lost its section {title!r}"
    rest = text[m.end() :]
    n = re.search(r"^#+ ", rest, re.MULTILINE)
    return rest[: n.start()] if n else rest
