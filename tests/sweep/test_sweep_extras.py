"""A sweep without its extras (docs/install.md): without pyarrow the rows and the manifest are
written and results.parquet is not (load_results says how to install it); without numba
every case runs on the single-case path."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import pytest

from delta_pin.errors import OptionalDependencyError
from delta_pin.sweep import driver, load_results, run_sweep, store
from delta_pin.sweep.store import read_rows

SPEC = {
    "sweep": {"name": "tiny"},
    "base": {"plant": "simplified", "scenario": 1, "speed_scale": 4.0, "duration_s": 0.2},
    "grid": {"controller": ["pd", "pid"]},
}


@pytest.mark.slow
def test_without_pyarrow_the_rows_are_complete_and_the_table_is_skipped(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr(store, "has_parquet", lambda: False)
    monkeypatch.setattr(driver, "has_parquet", lambda: False)
    out = tmp_path / "out"
    report = run_sweep(SPEC, out, workers=1, progress=False)
    assert report.counts["ok"] == 2 and "table" not in report.files
    assert not (out / "results.parquet").exists()
    manifest = json.loads((out / "manifest.json").read_text(encoding="utf-8"))
    assert manifest["status"] == "complete" and manifest["files"]["table"] is None
    assert {r["controller"] for r in read_rows(out / "rows.jsonl")} == {"pd", "pid"}
    monkeypatch.setitem(sys.modules, "pyarrow", None)  # import pyarrow fails
    with pytest.raises(OptionalDependencyError, match=r"delta-pin\[parquet\]") as info:
        load_results(out)
    assert info.value.package == "pyarrow"


@pytest.mark.slow
def test_without_numba_every_case_runs_on_the_single_case_path(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr(driver, "batch_available", lambda: False)
    out = tmp_path / "out"
    report = run_sweep(SPEC, out, workers=1, progress=False)
    assert report.counts["ok"] == 2
    assert {r["engine"] for r in read_rows(out / "rows.jsonl")} == {"single"}


def test_the_batch_kernels_without_numba_name_the_install(monkeypatch: pytest.MonkeyPatch) -> None:
    import importlib

    monkeypatch.delitem(sys.modules, "delta_pin.batch.kernels", raising=False)
    monkeypatch.setitem(sys.modules, "numba", None)  # import numba fails
    with pytest.raises(OptionalDependencyError, match=r"pip install numba") as info:
        importlib.import_module("delta_pin.batch.kernels")
    assert info.value.package == "numba"
