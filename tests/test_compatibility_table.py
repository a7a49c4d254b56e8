"""The compatibility table (docs/tools.toml, which scripts/tables.py writes into
docs/other-tools.md and the README): every row that says something works names a test, and
every test it names exists (a file, and the function when one is named), so that the table
cannot claim what no test checks."""

from __future__ import annotations

import re
import sys
from pathlib import Path

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

ROOT = Path(__file__).resolve().parent.parent
TOOLS = ROOT / "docs" / "tools.toml"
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
    rows = []
    for tool in tomllib.loads(TOOLS.read_text(encoding="utf-8"))["tool"]:
        assert set(tool) <= {"tool", "version", "short", "works", "tested_by", "fails",
                             "upstream", "more"}, tool  # fmt: skip
        tested_by = ", ".join(tool.get("tested_by", []))
        rows.append(
            [
                tool["tool"],
                tool["version"],
                tool["works"],
                tested_by,
                tool.get("fails", ""),
                tool.get("upstream", ""),
            ]
        )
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
