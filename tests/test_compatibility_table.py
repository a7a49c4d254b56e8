"""The README's compatibility table ("The Delta in other tools"): every row that says
something works names a test, and every test it names exists (a file, and the function
when one is named), so that the table cannot claim what no test checks."""

from __future__ import annotations

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
README = (ROOT / "README.md").read_text(encoding="utf-8")
#: The tools the table must cover (issue 20), as their rows name them.
REQUIRED = (
    "Pinocchio 4.0",
    "Pinocchio, URDF",
    "pink",
    "placo",
    "crocoddyl",
    "MuJoCo, MJCF",
    "MeshcatVisualizer",
    "yourdfpy",
    "toolbox-parallel-robots",
    "example-robot-data",
)
#: How a "works" cell starts when the tool was not run here (no test to name).
NOT_RUN = ("not ", "nothing", "installs; nothing")


def _rows() -> list[list[str]]:
    section = README.split("## The Delta in other tools\n", 1)[1].split("\n### ", 1)[0]
    lines = [ln for ln in section.splitlines() if ln.startswith("| ")]
    header = [c.strip() for c in lines[0].strip("|").split("|")]
    assert header == ["tool", "version", "works (measured)", "tested by", "fails, and why",
                      "upstream"], header  # fmt: skip
    rows = []
    for line in lines[1:]:
        cells = [c.strip() for c in re.split(r"(?<!\\)\|", line.strip().strip("|"))]
        assert len(cells) == len(header), line
        rows.append(cells)
    return rows


def test_the_table_covers_the_tools() -> None:
    tools = " ".join(row[0] for row in _rows())
    for name in REQUIRED:
        assert name in tools, name


def test_every_working_row_names_tests_that_exist() -> None:
    for tool, _, works, tested_by, _, _ in _rows():
        if works.startswith(NOT_RUN):
            continue
        assert tested_by, f"{tool}: works but names no test"
        for ref in re.split(r",\s*", tested_by):
            path, _, function = ref.split(" ", 1)[0].partition("::")
            assert (ROOT / path).is_file(), f"{tool}: no {path}"
            if function:
                text = (ROOT / path).read_text(encoding="utf-8")
                assert re.search(rf"^def {function}\(", text, re.M), f"{tool}: no {ref}"


def test_upstream_links_are_links_or_say_none_was_found() -> None:
    for tool, *_, upstream in _rows():
        if upstream:
            assert "https://github.com/" in upstream or upstream == "no issue found", tool
