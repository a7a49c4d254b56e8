"""What a sweep trusts (issue 19, items 5 and 8): its folder's files and its inputs.

* a folder holding rows and no manifest, another spec's folder or the user's own files is
  refused and left as it was (before: the rows were counted as the new spec's, ``finished: 84,
  remaining: -42``); the same spec's folder resumes, a torn last row stays recoverable;
* a complete row that is not a row (a JSON array, no ``case_id``, invalid UTF-8, ...) and a
  manifest that is not a sweep's (``[]``, ...) are a ``SweepFolderError`` naming the file and
  line (before: TypeError, KeyError, UnicodeDecodeError, AttributeError);
* ``load_results`` and ``replay_case`` of a missing or non-sweep folder raise (before: an
  empty table);
* a spec is read from a regular file of at most 1 MiB (before: ``/dev/zero`` read until
  memory ran out) and nests at most ``MAX_DEPTH`` deep (before: RecursionError);
* ``--workers`` is at most 4 x the CPUs (before: 1000 started a process per case, 10**20 was
  an OverflowError) and never more than the cases.
"""

from __future__ import annotations

import json
import os
import shutil
import tempfile
import threading
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import pytest
from hypothesis import HealthCheck, assume, example, given, settings
from hypothesis import strategies as st

from delta_pin.bounded import MAX_DEPTH
from delta_pin.cli import main as cli_main
from delta_pin.errors import InvalidParameterError, SweepFolderError, SweepSpecError
from delta_pin.sweep import driver as driver_module
from delta_pin.sweep import (
    estimate,
    load_results,
    load_spec,
    parse_spec,
    plan_cases,
    replay_case,
    run_cases,
    run_sweep,
)
from delta_pin.sweep.driver import check_workers, max_workers
from delta_pin.sweep.spec import MAX_SPEC_BYTES
from delta_pin.sweep.store import FORMAT, STATUSES, SweepStore, read_rows

BASE = """
[base]
plant = "simplified"
scenario = 2
speed_scale = 4.0
duration_s = 0.05
"""
#: Two short cases, and another spec of one case.
SPEC_A = BASE + "[grid]\ntorque_limit_Nm = [100.0, 50.0]\n"
SPEC_B = BASE + "[grid]\ntorque_limit_Nm = [90.0]\n"


class Serial:
    """An engine that runs the cases in this process, one after the other (no pool to start:
    the folder's logic is what these tests check)."""

    name = "serial"
    workers = 1

    def describe(self) -> dict[str, Any]:
        return {"engine": self.name, "workers": 1}

    def map_unordered(
        self, fn: Callable[..., Any], items: Any, args: tuple[Any, ...], lost: Any
    ) -> Iterator[Any]:
        for item in items:
            yield fn(item, *args)

    def close(self) -> None:
        pass


def spec_file(folder: Path, name: str, text: str) -> Path:
    path = folder / name
    path.write_text(text)
    return path


@pytest.fixture(scope="module")
def specs(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    tmp = tmp_path_factory.mktemp("specs")
    return {"a": spec_file(tmp, "a.toml", SPEC_A), "b": spec_file(tmp, "b.toml", SPEC_B)}


@pytest.fixture(scope="module")
def folder_a(specs: dict[str, Path], tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The folder of a complete sweep of spec A (copied by each test that changes it)."""
    out = tmp_path_factory.mktemp("a") / "out"
    report = run_cases(plan_cases(load_spec(specs["a"])), out, Serial(), progress=False)
    assert report.counts["finished"] == 2 and report.counts["remaining"] == 0
    return out


def copy(folder: Path, tmp_path: Path) -> Path:
    out = tmp_path / "out"
    shutil.copytree(folder, out)
    return out


def snapshot(folder: Path) -> dict[str, bytes]:
    return {
        p.relative_to(folder).as_posix(): p.read_bytes() if p.is_file() else b"<dir>"
        for p in sorted(folder.rglob("*"))
    }


def one_line(err: str) -> str:
    lines = [line for line in err.splitlines() if line.strip()]
    assert len(lines) == 1 and "Traceback" not in err, err
    return lines[0]


# --------------------------------------------------------------------------------------
# The folder: whose it is


def test_rows_without_a_manifest_are_refused_not_counted_as_another_specs(
    specs: dict[str, Path], folder_a: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = copy(folder_a, tmp_path)
    (out / "manifest.json").unlink()
    before = snapshot(out)
    for spec in (specs["b"], specs["a"]):  # whose rows they are cannot be known: both refused
        with pytest.raises(SweepFolderError) as info:
            run_cases(plan_cases(load_spec(spec)), out, Serial(), progress=False)
        assert "rows.jsonl" in str(info.value) and "no manifest.json" in str(info.value)
        assert snapshot(out) == before  # nothing merged, rewritten or deleted; no lock added
    for argv in (["--no-progress"], ["--dry-run"]):
        assert cli_main(["sweep", str(specs["b"]), "--out", str(out), *argv]) == 1
        line = one_line(capsys.readouterr().err)
        assert str(out) in line and "no manifest.json" in line and "valid:" in line
    assert snapshot(out) == before


def test_no_engine_starts_for_a_refused_folder(
    specs: dict[str, Path], folder_a: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    def no_engine(*args: Any) -> None:
        raise AssertionError("an engine was started for a refused folder")

    monkeypatch.setattr(driver_module, "make_engine", no_engine)
    with pytest.raises(SweepFolderError, match="another spec"):
        run_sweep(specs["b"], folder_a, workers=1, progress=False)


def test_another_specs_folder_is_refused_and_left_as_it_was(
    specs: dict[str, Path], folder_a: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = copy(folder_a, tmp_path)
    before = snapshot(out)
    with pytest.raises(SweepFolderError) as info:
        run_cases(plan_cases(load_spec(specs["b"])), out, Serial(), progress=False)
    assert info.value.file == "manifest.json" and "another spec (2 cases" in info.value.reason
    assert snapshot(out) == before
    assert cli_main(["sweep", str(specs["b"]), "--out", str(out), "--no-progress"]) == 1
    line = one_line(capsys.readouterr().err)
    assert str(out) in line and "another spec" in line and "valid:" in line
    assert snapshot(out) == before


def test_the_users_own_folder_is_refused_untouched(specs: dict[str, Path], tmp_path: Path) -> None:
    out = tmp_path / "mine"
    out.mkdir()
    (out / "results.parquet").write_bytes(b"my own table")
    (out / "notes.txt").write_text("thesis")
    before = snapshot(out)
    with pytest.raises(SweepFolderError, match="notes.txt, results.parquet and no manifest"):
        run_cases(plan_cases(load_spec(specs["a"])), out, Serial(), progress=False)
    assert snapshot(out) == before  # not even a .lock


def test_a_folder_that_cannot_be_created_is_a_folder_error(
    specs: dict[str, Path], tmp_path: Path
) -> None:
    (tmp_path / "file").write_text("x")
    plan = plan_cases(load_spec(specs["a"]))
    for out in (tmp_path / "file", tmp_path / "file" / "out", str(tmp_path / "a\0b")):
        with pytest.raises(SweepFolderError, match="a file stands there|cannot create it"):
            run_cases(plan, out, Serial(), progress=False)
    assert (tmp_path / "file").read_text() == "x"


def test_the_same_spec_resumes_and_never_counts_past_its_cases(
    specs: dict[str, Path], folder_a: Path, tmp_path: Path
) -> None:
    out = copy(folder_a, tmp_path)
    plan = plan_cases(load_spec(specs["a"]))
    again = run_cases(plan, out, Serial(), progress=False)
    assert (again.ran, again.skipped) == (0, 2) and again.counts["remaining"] == 0
    lines = (out / "rows.jsonl").read_bytes().splitlines(keepends=True)
    assert len(lines) == 2
    (out / "rows.jsonl").write_bytes(lines[0] + lines[1][:25])  # a SIGKILL mid-write
    resumed = run_cases(plan, out, Serial(), progress=False)
    assert (resumed.ran, resumed.skipped) == (1, 1)
    rows = read_rows(out / "rows.jsonl")
    assert sorted(r["case_id"] for r in rows) == sorted(plan.ids)  # exactly once each
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["status"] == "complete" and manifest["counts"]["finished"] == 2


def test_a_row_of_another_spec_under_this_specs_manifest_is_refused(
    specs: dict[str, Path], folder_a: Path, tmp_path: Path
) -> None:
    out = copy(folder_a, tmp_path)
    other = tmp_path / "other"
    run_cases(plan_cases(load_spec(specs["b"])), other, Serial(), progress=False)
    with open(out / "rows.jsonl", "ab") as fh:  # the files of two sweeps mixed by hand
        fh.write((other / "rows.jsonl").read_bytes())
    before = snapshot(out)
    with pytest.raises(SweepFolderError) as info:
        run_cases(plan_cases(load_spec(specs["a"])), out, Serial(), progress=False)
    assert (info.value.file, info.value.line) == ("rows.jsonl", 3)
    assert "not a case of this spec" in info.value.reason
    assert snapshot(out) == before
    with pytest.raises(SweepFolderError, match="line 3"):
        estimate(specs["a"], out, workers=1)  # --dry-run checks the folder as the run does


def test_a_folder_killed_before_its_first_manifest_resumes(
    specs: dict[str, Path], tmp_path: Path
) -> None:
    out = tmp_path / "out"
    out.mkdir()
    (out / ".lock").touch()
    (out / ".manifest.json.4000000.tmp").write_text('{"format": "delta')  # a cut write
    report = run_cases(plan_cases(load_spec(specs["a"])), out, Serial(), progress=False)
    assert report.ran == 2 and report.counts["remaining"] == 0


# --------------------------------------------------------------------------------------
# The folder's files: rows and manifests that are not what the sweep wrote


JSON = st.recursive(
    st.none() | st.booleans() | st.integers() | st.floats(allow_nan=False) | st.text(max_size=8),
    lambda inner: st.lists(inner, max_size=3) | st.dictionaries(st.text(max_size=5), inner),
    max_leaves=8,
)


def is_row(line: bytes) -> bool:
    """Whether ``line`` is a row as the sweep writes one (the tests' own statement of it)."""
    try:
        row = json.loads(line.decode("utf-8"))
    except (UnicodeDecodeError, ValueError, RecursionError):
        return False
    return (
        isinstance(row, dict)
        and isinstance(row.get("case_id"), str)
        and bool(row["case_id"])
        and type(row.get("case_index")) is int
        and row["case_index"] >= 0
        and row.get("status") in STATUSES
    )


def valid_row(i: int) -> bytes:
    return json.dumps({"case_id": f"c{i}", "case_index": i, "status": "ok"}).encode() + b"\n"


BAD_LINES = st.one_of(
    JSON.filter(lambda v: not isinstance(v, dict)).map(lambda v: json.dumps(v).encode()),
    st.dictionaries(st.sampled_from(["case_id", "case_index", "status", "x"]), JSON).map(
        lambda d: json.dumps(d).encode()
    ),
    st.binary(max_size=40),
    st.text(max_size=40).map(str.encode),
    st.just(b"[" * 100_000),  # deeper than json's recursion
    st.just(b"\xff\xfe{}"),
    st.just(b"1" * 5000),  # an integer of more digits than Python converts
).map(lambda b: b.replace(b"\n", b" "))


def sweep_folder(root: Path, rows: bytes, digest: str = "d") -> Path:
    out = root / "out"
    out.mkdir()
    (out / "manifest.json").write_text(json.dumps({"format": FORMAT, "cases_sha256": digest}))
    (out / "rows.jsonl").write_bytes(rows)
    return out


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(line=BAD_LINES)
def test_a_complete_line_that_is_not_a_row_is_an_error_naming_it(line: bytes) -> None:
    assume(not is_row(line))
    with tempfile.TemporaryDirectory() as tmp:
        out = sweep_folder(Path(tmp), valid_row(0) + line + b"\n" + valid_row(1))
        before = snapshot(out)
        for read in (load_results, lambda o: SweepStore(o, "d").__enter__()):
            with pytest.raises(SweepFolderError) as info:
                read(out)
            assert (info.value.file, info.value.line) == ("rows.jsonl", 2), info.value
            assert "valid: one JSON object a line" in str(info.value)
            assert "\n" not in str(info.value)
        assert snapshot(out) == {**before, ".lock": b""}  # the store locked, changed nothing


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(torn=st.binary(min_size=1, max_size=60).map(lambda b: b.replace(b"\n", b"")))
def test_a_torn_last_line_is_dropped_and_the_folder_resumes(torn: bytes) -> None:
    assume(torn)
    with tempfile.TemporaryDirectory() as tmp:
        out = sweep_folder(Path(tmp), valid_row(0) + valid_row(1) + torn)
        assert load_results(out).column("case_id").to_pylist() == ["c0", "c1"]
        with SweepStore(out, "d") as store:
            assert list(store.done) == ["c0", "c1"]
            store.append({"case_id": "c2", "case_index": 2, "status": "error"})
        assert (out / "rows.jsonl").read_bytes() == b"".join(valid_row(i) for i in range(2)) + (
            b'{"case_id": "c2", "case_index": 2, "status": "error"}\n'
        )


NOT_A_MANIFEST = st.one_of(
    JSON.filter(lambda v: not isinstance(v, dict)).map(lambda v: json.dumps(v).encode()),
    st.dictionaries(st.sampled_from(["format", "cases_sha256", "sessions", "counts"]), JSON)
    .filter(lambda d: d.get("format") != FORMAT or not isinstance(d.get("cases_sha256"), str))
    .map(lambda d: json.dumps(d).encode()),
    st.sampled_from(
        [
            {"format": FORMAT, "cases_sha256": "d", "sessions": {}},
            {"format": FORMAT, "cases_sha256": "d", "sessions": [1]},
            {"format": FORMAT, "cases_sha256": "d", "counts": []},
            {"format": FORMAT, "cases_sha256": "d", "cycles": "x"},
        ]
    ).map(lambda d: json.dumps(d).encode()),
    st.binary(max_size=40),
    st.just(b"[]"),
    st.just(b"[" * 100_000),
)


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(data=NOT_A_MANIFEST)
def test_a_manifest_that_is_not_a_sweeps_is_an_error_naming_it(data: bytes) -> None:
    with tempfile.TemporaryDirectory() as tmp:
        out = sweep_folder(Path(tmp), valid_row(0))
        (out / "manifest.json").write_bytes(data)
        before = snapshot(out)
        for read in (load_results, lambda o: SweepStore(o, "d"), lambda o: replay_case(o, "c0")):
            with pytest.raises(SweepFolderError) as info:
                read(out)
            assert info.value.file == "manifest.json", info.value
            assert "valid: the manifest a sweep writes" in str(info.value)
        assert snapshot(out) == before


@pytest.mark.parametrize("name", ["manifest.json", "rows.jsonl"])
def test_a_folder_file_that_is_not_a_regular_file_is_refused_unread(
    name: str, tmp_path: Path
) -> None:
    out = sweep_folder(tmp_path, valid_row(0))
    (out / name).unlink()
    os.mkfifo(out / name)  # an open for reading would wait for a writer
    result: list[BaseException] = []
    reader = threading.Thread(target=lambda: result.append(_raised(load_results, out)))
    reader.start()
    reader.join(10)
    assert not reader.is_alive(), "load_results waited on a FIFO"
    assert isinstance(result[0], SweepFolderError) and "regular file" in str(result[0])
    (out / name).unlink()
    (out / name).symlink_to("/dev/zero")
    with pytest.raises(SweepFolderError, match="symbolic link"):
        load_results(out)


def _raised(fn: Callable[..., Any], *args: Any) -> BaseException | None:
    try:
        fn(*args)
    except BaseException as exc:
        return exc
    return None


def test_load_results_and_replay_of_what_is_not_a_sweep_folder(tmp_path: Path) -> None:
    (tmp_path / "file").write_text("x")
    (tmp_path / "empty").mkdir()
    (tmp_path / "rows-only").mkdir()
    (tmp_path / "rows-only" / "rows.jsonl").write_bytes(valid_row(0))
    for name, words in [
        ("missing", "no such folder"),
        ("file", "a file, not a folder"),
        ("empty", "no manifest.json"),
        ("rows-only", "no manifest.json"),
    ]:
        for read in (load_results, lambda o: replay_case(o, "c0")):
            with pytest.raises(SweepFolderError, match=words):
                read(tmp_path / name)
    (tmp_path / "started").mkdir()
    started = sweep_folder(tmp_path / "started", b"")  # killed before its first row
    (started / "rows.jsonl").unlink()
    assert load_results(started).num_rows == 0


def test_replay_of_a_row_whose_configuration_is_broken(folder_a: Path, tmp_path: Path) -> None:
    out = copy(folder_a, tmp_path)
    lines = (out / "rows.jsonl").read_bytes().splitlines(keepends=True)
    row = json.loads(lines[1])
    row["config_json"] = "{not json"
    (out / "rows.jsonl").write_bytes(lines[0] + json.dumps(row).encode() + b"\n")
    with pytest.raises(SweepFolderError) as info:
        replay_case(out, row["case_id"])
    assert (info.value.file, info.value.line) == ("rows.jsonl", 2)


# --------------------------------------------------------------------------------------
# The spec file: bounded reads


def test_a_spec_that_is_not_a_regular_file_is_refused_unread(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    os.mkfifo(tmp_path / "fifo.toml")
    for path in (Path("/dev/zero"), tmp_path / "fifo.toml", tmp_path):
        with pytest.raises(SweepSpecError, match="regular file|a folder"):
            load_spec(path)
    out = tmp_path / "out"
    assert cli_main(["sweep", "/dev/zero", "--out", str(out)]) == 1
    line = one_line(capsys.readouterr().err)
    assert "/dev/zero" in line and "regular file" in line and str(MAX_SPEC_BYTES) in line
    assert not out.exists()


def test_a_cycle_file_that_is_not_a_regular_file_is_refused_unread(tmp_path: Path) -> None:
    (tmp_path / "zero.toml").symlink_to("/dev/zero")
    os.mkfifo(tmp_path / "fifo.json")
    for name in ("zero.toml", "fifo.json"):
        path = spec_file(tmp_path, "cycle.toml", f'[base]\ncycle = "{name}"\n')
        with pytest.raises(SweepSpecError, match=f"cycle '{name}'.*not a regular file"):
            plan_cases(load_spec(path))


def test_a_spec_larger_than_the_limit_or_not_utf8_is_refused(tmp_path: Path) -> None:
    pad = "# " + "x" * 98 + "\n"
    body = SPEC_A.strip() + "\n"
    fits = body + pad * ((MAX_SPEC_BYTES - len(body)) // len(pad))
    assert load_spec(spec_file(tmp_path, "fits.toml", fits)).n_cases == 2
    big = spec_file(tmp_path, "big.toml", fits + pad)
    assert big.stat().st_size > MAX_SPEC_BYTES
    with pytest.raises(SweepSpecError, match=f"larger than the limit of {MAX_SPEC_BYTES}"):
        load_spec(big)
    latin = tmp_path / "latin.toml"
    latin.write_bytes(b'[sweep]\nname = "caf\xe9"\n')
    with pytest.raises(SweepSpecError, match="not UTF-8"):
        load_spec(latin)
    huge = spec_file(tmp_path, "int.toml", "[random]\nseed = " + "1" * 5000 + "\n")
    with pytest.raises(SweepSpecError, match="invalid TOML"):
        load_spec(huge)


def nested_toml(depth: int, kind: str) -> str:
    if kind == "array":
        return "[grid]\nspeed_scale = " + "[" * depth + "1.0" + "]" * depth + "\n"
    if kind == "inline":
        return "[base]\ncontroller_options = " + "{a = " * depth + "1" + "}" * depth + "\n"
    return "[base]\n" + ".".join(["controller_options"] + ["a"] * depth) + " = 1\n"


def nested_mapping(depth: int, kind: str) -> dict[str, Any]:
    value: Any = 1.0
    for _ in range(depth):
        value = [value] if kind == "array" else {"a": value}
    return {"grid": {"speed_scale": [value]}} if kind == "array" else {"base": {"x": value}}


@settings(max_examples=40, deadline=None)
@given(depth=st.integers(1, 3000), kind=st.sampled_from(["array", "inline", "dotted"]))
@example(depth=MAX_DEPTH - 3, kind="array")  # the limit's edges
@example(depth=MAX_DEPTH - 2, kind="array")
@example(depth=MAX_DEPTH - 1, kind="inline")
@example(depth=MAX_DEPTH - 2, kind="dotted")
@example(depth=MAX_DEPTH - 1, kind="dotted")
@example(depth=2000, kind="inline")
def test_a_spec_nested_at_any_depth_is_a_spec_error_never_a_recursion_error(
    depth: int, kind: str
) -> None:
    with tempfile.TemporaryDirectory() as tmp:
        path = spec_file(Path(tmp), "deep.toml", nested_toml(depth, kind))
        from_file = _raised(lambda: plan_cases(load_spec(path)))
    from_mapping = _raised(lambda: plan_cases(parse_spec(nested_mapping(depth, kind))))
    # the innermost table or array: [base] or [grid] is at depth 2 (the top table is 1)
    for err, innermost in (
        (from_file, 2 + depth),
        (from_mapping, (3 if kind == "array" else 2) + depth),
    ):
        if err is None:  # speed_scale = [1.0]: a valid spec
            assert innermost <= 3
            continue
        assert isinstance(err, SweepSpecError), repr(err)
        assert (f"nested more than {MAX_DEPTH} deep" in str(err)) == (innermost > MAX_DEPTH)


def test_the_command_on_a_spec_nested_2000_deep(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = spec_file(tmp_path, "deep.toml", nested_toml(2000, "array"))
    assert cli_main(["sweep", str(path), "--out", str(tmp_path / "out")]) == 1
    line = one_line(capsys.readouterr().err)
    assert str(path) in line and f"at most {MAX_DEPTH}" in line


# --------------------------------------------------------------------------------------
# --workers


@pytest.mark.parametrize("workers", [0, -1, "max+1", 1000, 10**20, True, 2.0])
def test_workers_out_of_range_are_refused_before_anything_runs(
    workers: Any, specs: dict[str, Path], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    top = max_workers()
    if workers == "max+1":
        workers = top + 1
    if workers == 1000 and top >= 1000:
        pytest.skip("a machine of 250 CPUs or more")
    out = tmp_path / "out"
    with pytest.raises(InvalidParameterError) as info:
        run_sweep(specs["a"], out, workers=workers, progress=False)
    assert info.value.name == "workers" and f"from 1 to {top}" in str(info.value)
    with pytest.raises(InvalidParameterError):
        estimate(specs["a"], workers=workers)
    if isinstance(workers, int) and not isinstance(workers, bool):
        argv = ["sweep", str(specs["a"]), "--out", str(out), "--workers", str(workers)]
        assert cli_main(argv) == 1
        line = one_line(capsys.readouterr().err)
        assert "--workers" in line and f"from 1 to {top}" in line
    assert not out.exists()


def test_no_more_workers_start_than_cases(
    specs: dict[str, Path], tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    asked: list[Any] = []

    def serial(engine: str, workers: int | None, address: str | None) -> Serial:
        asked.append(workers)
        return Serial()

    monkeypatch.setattr(driver_module, "make_engine", serial)
    run_sweep(specs["a"], tmp_path / "a", workers=max_workers(), progress=False)
    run_sweep(specs["b"], tmp_path / "b", workers=None, progress=False)
    assert asked == [min(2, max_workers()), 1]
    assert check_workers(3, 0) == 1 and check_workers(None) >= 1


@pytest.mark.parametrize("out", [None, 3, "", b"x"])
def test_the_folder_argument_of_every_sweep_function_is_checked(out: object) -> None:
    """``load_results``, ``estimate`` and ``run_cases`` refuse an out that is not a path
    with a typed error naming it (they raised os' TypeError); ``estimate`` takes None (no
    folder to count in)."""
    from delta_pin.errors import InvalidParameterError
    from delta_pin.sweep import parse_spec, plan_cases
    from delta_pin.sweep.driver import run_cases
    from delta_pin.sweep.dryrun import estimate
    from delta_pin.sweep.store import load_results

    plan = plan_cases(parse_spec({}))
    calls: list[Any] = [lambda: load_results(out)]
    if not isinstance(out, str):  # a str is the store's to judge (SweepFolderError)
        calls.append(lambda: run_cases(plan, out, None))
    if out is not None:
        calls.append(lambda: estimate({}, out))
    for call in calls:
        with pytest.raises(InvalidParameterError, match="out"):
            call()
