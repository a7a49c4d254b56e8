"""One schema for every table (delta_pin.schema): the same unit spellings in a sweep's
rows and reproduce's metrics, no dots, typed columns, so that two sweep folders read as one
pyarrow.dataset and a sweep table concatenates with reproduce's metrics."""

from __future__ import annotations

import io
import json
import re
from pathlib import Path

import pytest

import delta_pin
from delta_pin.errors import InvalidParameterError, SweepFolderError
from delta_pin.schema import METRIC_COLUMNS, arrow_table, column_name, column_type, knob_columns
from delta_pin.sweep import load_results, run_sweep
from delta_pin.sweep.store import FORMAT

pa = pytest.importorskip("pyarrow")
ds = pytest.importorskip("pyarrow.dataset")
pq = pytest.importorskip("pyarrow.parquet")
pc = pytest.importorskip("pyarrow.compute")

BASE = """
[sweep]
name = "{name}"
[base]
plant = "simplified"
controller = "pd"
scenario = 1
speed_scale = 4.0
duration_s = 0.3
"""
#: 0.5 N m cannot hold the arms against gravity: that case diverges.
WITH_DIVERGED = BASE.format(name="a") + "[grid]\ntorque_limit_Nm = [100.0, 0.5]\n"
#: No failure, no torque limit (an all-null column), an encoder the other folder lacks.
ALL_OK = BASE.format(name="b") + "[grid]\nencoder.bits = [16, 18]\n"
#: A column name: lower-case words, digits and unit capitals (N, Hz) joined by "_".
NAME = re.compile(r"[a-z0-9]+(_[A-Za-z0-9]+)*")


def test_column_names() -> None:
    assert column_name("encoder.bits") == "encoder_bits"
    assert column_name("torque_limit_Nm") == "torque_limit_N_m"
    assert column_name("encoder.velocity_noise_rad_s") == "encoder_velocity_noise_rad_per_s"
    assert column_name("friction.viscous_Nms_rad") == "friction_viscous_N_m_s_per_rad"
    assert column_name("control_rate_hz") == "control_rate_Hz"
    assert column_name("controller_options.order") == "controller_options_order"
    assert column_name("torque_rms_1_N_m") == "torque_rms_1_N_m"  # already a column
    assert column_type("encoder_bits") == "int64" and column_type("error") == "string"
    assert column_type("torque_limit_N_m") == "float64" and column_type("diverged") == "bool"
    assert column_type("controller_options_order") is None  # its values decide
    with pytest.raises(InvalidParameterError, match="a_b"):
        knob_columns({"a.b": 1, "a_b": 2})


@pytest.fixture(scope="module")
def folders(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path]:
    tmp = tmp_path_factory.mktemp("schema")
    out = []
    for name, text in (("a", WITH_DIVERGED), ("b", ALL_OK)):
        spec = tmp / f"{name}.toml"
        spec.write_text(text)
        run_sweep(spec, tmp / name, workers=1, progress=False, batch=False)
        out.append(tmp / name)
    return out[0], out[1]


def test_a_sweep_table_has_one_spelling_and_typed_empty_columns(folders) -> None:
    _, b = folders
    table = pq.read_table(b / "results.parquet")
    assert table.schema.metadata[b"delta_pin.schema"] == b"2"
    for name in table.column_names:
        assert NAME.fullmatch(name), name
    assert {"torque_rms_1_N_m", "encoder_bits", "torque_limit_N_m"} <= set(table.column_names)
    assert not any(
        n.startswith("tau_") or n.endswith(("_Nm", "_rad_s")) for n in table.column_names
    )
    types = dict(zip(table.column_names, table.schema.types, strict=True))
    # all empty in this folder (no failure, no limit), typed all the same
    assert table.column("error").null_count == table.num_rows and types["error"] == pa.string()
    assert table.column("diverged_at_s").null_count == table.num_rows
    assert types["diverged_at_s"] == pa.float64() and types["torque_limit_N_m"] == pa.float64()
    assert types["encoder_bits"] == pa.int64()


def test_two_sweep_folders_are_one_dataset(folders) -> None:
    a, b = folders
    files = [str(a / "results.parquet"), str(b / "results.parquet")]
    first = ds.dataset(files).to_table()  # the first file's schema, as pyarrow reads by default
    assert first.num_rows == 4
    schema = pa.unify_schemas([pq.read_schema(f) for f in files])
    table = ds.dataset(files, schema=schema).to_table()
    rows = table.to_pylist()
    assert sorted(r["status"] for r in rows) == ["diverged", "ok", "ok", "ok"]
    diverged = next(r for r in rows if r["status"] == "diverged")
    assert diverged["torque_limit_N_m"] == 0.5 and "max_error" in diverged["error"]
    assert diverged["encoder_bits"] is None  # a column of the other folder only
    assert sorted(r["encoder_bits"] for r in rows if r["encoder_bits"] is not None) == [16, 18]


def test_a_sweep_table_concatenates_with_reproduce_metrics(folders, tmp_path: Path) -> None:
    a, _ = folders
    rep = delta_pin.reproduce(
        tmp_path / "rep",
        plants=("simplified",),
        scenarios=(1,),
        controllers=("pd",),
        progress=False,
        figures=False,
        html=False,
        stream=io.StringIO(),
        workers=1,
    )
    (row,) = rep.rows()
    assert set(METRIC_COLUMNS) <= set(row)
    metrics = rep.results[("simplified", 1, "pd")].metrics
    assert row["torque_rms_2_N_m"] == metrics.torque_rms[1]  # as results.json's torque_rms_N_m
    sweep = load_results(a)
    both = pa.concat_tables([sweep, arrow_table(rep.rows())], promote_options="default")
    assert both.num_rows == 3
    mine = both.filter(pc.is_null(both.column("case_id")))
    assert mine.column("rmse_joint_deg").to_pylist() == [metrics.rmse_joint_deg]
    assert mine.column("plant").to_pylist() == ["simplified"]


def test_an_old_folder_is_refused_with_what_to_do(tmp_path: Path) -> None:
    old = tmp_path / "old"
    old.mkdir()
    manifest = {"format": "delta-pin sweep 1", "cases_sha256": "x", "sessions": []}
    (old / "manifest.json").write_text(json.dumps(manifest))
    (old / "rows.jsonl").write_text(
        json.dumps({"case_id": "c", "case_index": 0, "status": "ok", "tau_rms_1_Nm": 1.0}) + "\n"
    )
    spec = tmp_path / "a.toml"
    spec.write_text(WITH_DIVERGED)
    for call in (
        lambda: run_sweep(spec, old, workers=1, progress=False),
        lambda: load_results(old),
    ):
        with pytest.raises(SweepFolderError, match="new folder") as info:
            call()
        assert info.value.folder == old and "tau_rms_1_Nm" in info.value.reason
    assert FORMAT != manifest["format"]
    assert (old / "rows.jsonl").read_text().count("\n") == 1  # left as it was
