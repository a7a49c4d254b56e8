"""The README and the documentation pages: the front door's shape, the generated tables, and
every fenced code block (run, or covered by its snippet's test, or marked not runnable with a
reason; a TOML block parses, a shell block names commands, options and files that exist)."""

from __future__ import annotations

import importlib.util
import re
import shlex
import sys
from dataclasses import dataclass
from pathlib import Path

import pytest
import tables  # scripts/tables.py (conftest puts scripts/ on the path)
from pages import DOCS, ROOT, page, snippet

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

#: The Markdown files the checks cover (the build folder excluded).
FILES = tables.markdown_files()
FENCE = re.compile(r"^(```+|~~~+)\s*([^\s`]*).*$")
NOT_RUN = re.compile(r"^<!-- not run: (.+\S) -->$")
SNIPPET = re.compile(r"^<!-- snippet: ([\w-]+) -->$")


@dataclass(frozen=True)
class Block:
    file: Path
    line: int
    lang: str
    code: str
    marker: str  # the line before the fence when it is an HTML comment, else ""

    @property
    def id(self) -> str:
        return f"{self.file.relative_to(ROOT)}:{self.line}"


def blocks(path: Path) -> list[Block]:
    """The fenced blocks of a Markdown file (directives such as ```{toctree} excluded)."""
    found, lines = [], path.read_text(encoding="utf-8").splitlines()
    i = 0
    while i < len(lines):
        m = FENCE.match(lines[i])
        if not m:
            i += 1
            continue
        fence, lang = m.groups()
        j = i + 1
        while j < len(lines) and not lines[j].startswith(fence):
            j += 1
        before = next((lines[k] for k in range(i - 1, -1, -1) if lines[k].strip()), "")
        marker = before.strip() if before.strip().startswith("<!--") else ""
        if not lang.startswith("{"):
            found.append(Block(path, i + 1, lang, "\n".join(lines[i + 1 : j]) + "\n", marker))
        i = j + 1
    return found


ALL = [b for f in FILES for b in blocks(f)]
PYTHON = [b for b in ALL if b.lang == "python"]


# --- the front door ------------------------------------------------------------------


def test_the_readme_is_short_and_opens_with_the_two_commands() -> None:
    lines = page("README.md").splitlines()
    assert len(lines) <= 250, f"README.md has {len(lines)} lines (at most 250)"
    head = "\n".join(lines[:40])
    assert "pip install . && delta-pin reproduce --out results" in head
    assert 'pip install -e ".[test]" && python -m pytest' in head


def test_the_readme_and_the_docs_page_give_the_one_build_command() -> None:
    command = "python -m sphinx -W --keep-going -b html docs docs/_build/html"
    assert command in page("README.md") and command in page("building.md")
    assert "/docs/_build/" in (ROOT / ".gitignore").read_text().splitlines()


#: What the history looks like (it belongs in CHANGELOG.md): a round of work, an issue
#: number, a commit hash.
HISTORY = re.compile(
    r"this round|\bissues? \d+|\(issue|\b(?=[0-9a-f]*[a-f])(?=[0-9a-f]*\d)[0-9a-f]{7,40}\b"
)


@pytest.mark.parametrize("path", FILES, ids=lambda p: str(p.relative_to(ROOT)))
def test_no_history_outside_the_changelog(path: Path) -> None:
    text = path.read_text(encoding="utf-8")
    text = re.sub(r"https?://\S+", "", text)  # upstream issue links are not our history
    assert not HISTORY.findall(text), HISTORY.findall(text)


# --- the tables --------------------------------------------------------------------------


def test_every_table_is_what_the_script_writes() -> None:
    """``python scripts/tables.py --check`` on the checkout: no written table is stale."""
    assert tables.main(["--check"]) == 0


def test_the_check_fails_on_a_stale_table(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    two = {"plants": tables.plants, "knobs": tables.knobs}  # the mechanism, on cheap tables
    monkeypatch.setattr(tables, "TABLES", two)
    every = "".join(f"<!-- table: {name} -->\n<!-- end table -->\n\n" for name in two)
    md = tmp_path / "page.md"
    md.write_text(every)
    monkeypatch.setattr(tables, "markdown_files", lambda: [md])
    monkeypatch.setattr(tables, "ROOT", tmp_path)
    assert tables.main(["--check"]) == 1  # empty tables differ from the sources
    assert tables.main([]) == 0 and tables.main(["--check"]) == 0  # written, then current
    md.write_text(md.read_text().replace("| `simplified` |", "| `simple` |", 1))
    capsys.readouterr()
    assert tables.main(["--check"]) == 1
    assert "`simple`" in capsys.readouterr().out  # the diff shows the stale row
    md.write_text(every.replace("table: knobs", "table: nobs"))
    with pytest.raises(SystemExit, match="unknown table 'nobs'"):
        tables.main(["--check"])


#: The results files the benchmarks and scripts/agreements.py write (``--json PATH``), each
#: with the table functions that read it.
RESULTS_FILES = {
    "bench_kinematics": ["kinematics_cost"],
    "bench_plant": ["plant_cost"],
    "bench_sweep": ["sweep_throughput"],
    "bench_timing": ["timing_cost", "timing_schemes"],
    "bench_batch": ["batch_throughput"],
    "bench_studies": ["study_batch_speed"],
    "bench_batch_kernels": ["kernel_cost"],
    "agreements": [
        "inverse_dynamics_checks",
        "mjcf_cross_checks",
        "kernel_agreement",
        "closure_drift",
        "cycle_scaling",
    ],
}
#: A figure's path names its unit, or says it is a count, a ratio or a relative difference.
UNIT = re.compile(
    r"_(us|s|m|N|N_m|rad|rad_s|rad_s2|m_s|m_s2|kg|kg_m2|deg|min|SI)(_|$)|_per_|_over_|_vs_|"
    r"relative|^(cases|points|states|scale|seconds|cpu_count|cores_used|identical_rows)$|calls"
    r"|^(n_cases|threads|workers|sample_cases|sample_seed|chunk_cases|exact_encoder)$"
    r"|rows_by_status|states_per_case"
)


def _numbers(data: object, path: tuple[str, ...] = ()) -> list[tuple[str, ...]]:
    if isinstance(data, dict):
        return [p for k, v in data.items() for p in _numbers(v, (*path, str(k)))]
    if isinstance(data, list):
        return [p for v in data for p in _numbers(v, path)]
    return [path] if isinstance(data, (int, float)) else []


@pytest.mark.parametrize("name", sorted(RESULTS_FILES))
def test_a_results_file_says_what_made_it_and_names_its_units(name: str) -> None:
    """docs/results/NAME.json: the command that wrote it (a script that exists, with --json),
    the machine and the versions, and every figure's path names its unit; the tables
    written from it render (their markers stand in a page)."""
    import json

    from results_file import MADE_BY_KEYS

    data = json.loads((tables.RESULTS / f"{name}.json").read_text(encoding="utf-8"))
    made_by = data.pop("made_by")
    assert set(MADE_BY_KEYS) <= set(made_by), made_by
    words = shlex.split(made_by["command"])
    assert words[0] == "python" and (ROOT / words[1]).is_file() and "--json" in words, words
    assert made_by["cpu_count"] >= 1 and len(made_by["load_average_1_5_15_min"]) == 3
    assert {"delta-pin", "python", "numpy", "pin"} <= set(made_by["versions"])
    unnamed = [p for p in _numbers(data) if not any(UNIT.search(k) for k in p)]
    assert not unnamed, f"figures without a unit in their keys: {unnamed}"
    pages = "".join(f.read_text(encoding="utf-8") for f in FILES)
    for function in RESULTS_FILES[name]:
        table = next(k for k, v in tables.TABLES.items() if v.__name__ == function)
        assert f"<!-- table: {table} -->" in pages
        assert f"docs/results/{name}.json" in tables.TABLES[table]()


# --- the code blocks ---------------------------------------------------------------------


def test_the_blocks_are_found() -> None:
    """The parser sees the README's snippets (a parser that finds nothing checks nothing)."""
    names = {SNIPPET.match(b.marker)[1] for b in PYTHON if SNIPPET.match(b.marker)}
    assert {"load", "api", "sweep", "load-pinocchio", "inverse-dynamics"} <= names
    assert {b.lang for b in ALL} <= {"python", "bash", "toml"}, {b.lang for b in ALL}


def _tested_snippets() -> set[str]:
    names: set[str] = set()
    for test in (ROOT / "tests").rglob("*.py"):
        names |= set(re.findall(r"snippet\(\s*\"([\w-]+)\"", test.read_text(encoding="utf-8")))
    return names


@pytest.mark.parametrize("block", PYTHON, ids=lambda b: b.id)
def test_every_python_block_runs_or_says_why_not(
    block: Block, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """A block after ``<!-- snippet: NAME -->`` is run by the test that names it (which also
    checks what it says); one after ``<!-- not run: REASON -->`` is not run; any other is run
    here, in an empty folder."""
    if m := SNIPPET.match(block.marker):
        assert m[1] in _tested_snippets(), f"{block.id}: no test runs snippet {m[1]!r}"
        return
    if NOT_RUN.match(block.marker):
        return
    monkeypatch.chdir(tmp_path)
    exec(compile(block.code, block.id, "exec"), {"__name__": "__docs__"})  # noqa: S102


@pytest.mark.parametrize("block", [b for b in ALL if b.lang == "toml"], ids=lambda b: b.id)
def test_every_toml_block_parses_and_a_spec_is_valid(block: Block) -> None:
    from delta_pin.sweep.spec import parse_spec

    data = tomllib.loads(block.code)
    if {"grid", "base", "random"} & set(data):
        parse_spec(data)


def _parser_options() -> dict[str, set[str]]:
    from delta_pin.cli.main import build_parser

    parser, _ = build_parser()
    top = {s for a in parser._actions for s in a.option_strings}
    sub = next(a for a in parser._actions if a.choices and isinstance(a.choices, dict))
    return {"": top} | {
        name: top | {s for a in p._actions for s in a.option_strings}
        for name, p in sub.choices.items()
    }


def _extras() -> set[str]:
    meta = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))
    return set(meta["project"]["optional-dependencies"])


def _extra_modules(code: str) -> set[str]:
    """The modules the extras a block installs (``pip install ... .[docs]``) bring, as the
    names their requirements import by (``myst-parser`` -> ``myst_parser``)."""
    meta = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))
    table = meta["project"]["optional-dependencies"]
    named = {
        e for m in re.findall(r"pip install[^;&|\n]*\[([\w,-]+)\]", code) for e in m.split(",")
    }
    out = set()
    for extra in named & set(table):
        for req in table[extra]:
            out.add(re.split(r"[\s<>=!~;\[]", req, maxsplit=1)[0].lower().replace("-", "_"))
    return out


def check_shell(code: str) -> list[str]:
    """What a shell block names that does not exist: ``delta-pin`` commands and options,
    ``python -m`` modules (or modules the extras it installs bring, where those are not
    installed here), ``python FILE`` scripts, ``pip install`` extras."""
    problems, options, extras = [], _parser_options(), _extras()
    brought = _extra_modules(code)
    for line in code.replace("\\\n", " ").splitlines():
        words = shlex.split(line, comments=True)
        for command in " ".join(words).replace("&&", ";").replace("|", ";").split(";"):
            w = command.split()
            if not w:
                continue
            if w[0] == "delta-pin":
                sub = next((x for x in w[1:] if not x.startswith("-")), "")
                if sub not in options:
                    problems.append(f"no command delta-pin {sub}")
                    continue
                for opt in (x.split("=")[0] for x in w[1:] if x.startswith("--")):
                    if opt not in options[sub]:
                        problems.append(f"delta-pin {sub} has no {opt}")
            elif w[0] in ("python", "python3"):
                if w[1] == "-m":
                    if importlib.util.find_spec(w[2]) is None and w[2] not in brought:
                        problems.append(f"no module {w[2]}")
                elif not (ROOT / w[1]).is_file():
                    problems.append(f"no file {w[1]}")
            elif w[0] == "pip":
                for extra in re.findall(r"\[([\w,-]+)\]", command):
                    problems += [f"no extra {e}" for e in extra.split(",") if e not in extras]
            else:
                problems.append(f"{w[0]}: not a command this check knows (mark the block)")
    return problems


def test_the_shell_check_can_fail() -> None:
    assert check_shell("delta-pin sweep --example small --out x\npip install '.[test]'") == []
    assert check_shell("delta-pin swep --out x") == ["no command delta-pin swep"]
    assert check_shell("delta-pin sweep --sample 3") == ["delta-pin sweep has no --sample"]
    assert check_shell("python scripts/nope.py && pip install '.[tset]'") == [
        "no file scripts/nope.py",
        "no extra tset",
    ]
    # a module is found, or brought by an extra the same block installs
    assert check_shell("python -m sphinx_nope") == ["no module sphinx_nope"]
    assert check_shell("pip install '.[docs]' && python -m myst_parser") == []
    brought = check_shell("pip install '.[test]' && python -m sphinx_nope")
    assert brought == ["no module sphinx_nope"]


@pytest.mark.parametrize("block", [b for b in ALL if b.lang == "bash"], ids=lambda b: b.id)
def test_every_shell_block_names_what_exists(block: Block) -> None:
    if NOT_RUN.match(block.marker):
        return
    assert check_shell(block.code) == [], block.id


@pytest.mark.slow
def test_readme_sweep_snippet_runs_the_small_spec(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    pytest.importorskip("pyarrow")
    monkeypatch.chdir(tmp_path)
    namespace: dict[str, object] = {}
    exec(compile(snippet("sweep"), "README.md", "exec"), namespace)  # noqa: S102
    table = namespace["table"]
    assert table.num_rows == 16  # type: ignore[attr-defined]
    assert set(table.column("status").to_pylist()) == {"ok"}  # type: ignore[attr-defined]
    assert (tmp_path / "results" / "sweep-small" / "manifest.json").is_file()


def test_the_docs_folder_is_the_pages() -> None:
    """Every Markdown file under docs/ is a page the checks above read."""
    assert (DOCS / "index.md") in FILES and (DOCS / "studies" / "index.md") in FILES


def test_the_benchmarks_page_names_every_benchmark() -> None:
    text = page("benchmarks.md")
    for script in sorted((ROOT / "benchmarks").glob("bench_*.py")):
        assert f"python benchmarks/{script.name}" in text, script.name
