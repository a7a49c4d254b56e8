"""Tests of the reproduce job (delta_pin.paper): the acceptance criteria of the
paper's reproduction on the simplified plant, the files it writes, the command line.

The acceptance thresholds (issue 4) are not to be weakened: PD's RMSE_J within a
factor 3 of the paper's (0.0614 and 0.0674 deg); PD + BSNN improving RMSE_J and
RMSE_C by >= 60 % (scenario 1) and >= 30 % (scenario 2); at the end of every rest
of at least 3 s, PD + BSNN's steady-state error at most half of PD's.
"""

from __future__ import annotations

import io
import json
from pathlib import Path

import pytest

from delta_pin.cli import main
from delta_pin.errors import InvalidParameterError
from delta_pin.files import read_manifest
from delta_pin.paper.data import PAPER_TABLES
from delta_pin.paper.reproduce import Reproduction, reproduce
from delta_pin.paper.study import STUDY_CASES, StudyCase, study

PNG = b"\x89PNG\r\n\x1a\n"


@pytest.fixture(scope="module")
def rep(tmp_path_factory: pytest.TempPathFactory) -> Reproduction:
    out = tmp_path_factory.mktemp("reproduce")
    return reproduce(out, plants=("simplified",), progress=False, stream=io.StringIO())


# --------------------------------------------------------------------------------------
# Acceptance (simplified plant, default cycle)


@pytest.mark.slow
@pytest.mark.parametrize("scenario", [1, 2])
def test_pd_joint_rmse_within_a_factor_3_of_the_paper(rep: Reproduction, scenario: int) -> None:
    ours = rep.results[("simplified", scenario, "pd")].metrics.rmse_joint_deg
    paper = PAPER_TABLES[scenario]["pd"].rmse_j_deg
    assert paper / 3.0 <= ours <= 3.0 * paper, (ours, paper)


@pytest.mark.slow
@pytest.mark.parametrize(("scenario", "need"), [(1, 60.0), (2, 30.0)])
def test_bsnn_improves_both_rmses(rep: Reproduction, scenario: int, need: float) -> None:
    pd = rep.results[("simplified", scenario, "pd")].metrics
    bs = rep.results[("simplified", scenario, "pd-bsnn")].metrics
    imp = bs.improvement_over(pd)
    assert imp["joint"] >= need, imp
    assert imp["cartesian"] >= need, imp


@pytest.mark.slow
@pytest.mark.parametrize("scenario", [1, 2])
def test_bsnn_halves_the_steady_state_error_of_every_long_rest(
    rep: Reproduction, scenario: int
) -> None:
    pd = rep.results[("simplified", scenario, "pd")].metrics.steady_state
    bs = rep.results[("simplified", scenario, "pd-bsnn")].metrics.steady_state
    long_rests = [(a, b) for a, b in zip(pd, bs, strict=True) if a.duration >= 3.0 - 1e-9]
    assert len(long_rests) == 2  # pick and place of the default cycle
    for a, b in long_rests:
        assert a.n_samples > 0 and b.n_samples > 0
        assert a.joint_error_deg > 0.05  # PD's gravity sag is there ...
        assert b.joint_error_deg <= 0.5 * a.joint_error_deg, (a.name, a, b)  # ... and halved
        assert b.cartesian_error_cm <= 0.5 * a.cartesian_error_cm, (a.name, a, b)


@pytest.mark.slow
def test_the_checks_agree_and_pass(rep: Reproduction) -> None:
    checks = rep.checks["simplified"]
    assert len(checks) == 10 and all(c.passed for c in checks), [c.line() for c in checks]
    assert rep.passed


# --------------------------------------------------------------------------------------
# Report and files


@pytest.mark.slow
def test_report_prints_tables_beside_the_paper(rep: Reproduction) -> None:
    text = rep.text
    assert "Table IV" in text and "Table V" in text
    for number in ("0.0239", "0.0614", "71.81", "77.61", "0.0343", "0.0674", "37.67", "33.16"):
        assert number in text, number
    assert "end of each rest" in text and "pick" in text and "place" in text
    assert "Total wall time" in text
    assert "| Controller |" in rep.markdown
    assert rep.markdown == (rep.out_dir / "tables.md").read_text()
    # every Markdown table row has as many cells as its header ("|" in a cell is escaped)
    for block in rep.markdown.split("\n\n"):
        rows = [line for line in block.splitlines() if line.startswith("|")]
        if rows:
            counts = {line.replace("\\|", "").count("|") for line in rows}
            assert len(counts) == 1, block


@pytest.mark.slow
def test_files_are_written(rep: Reproduction) -> None:
    out = rep.out_dir
    data = json.loads((out / "results.json").read_text())
    assert set(data["runs"]) == {
        "simplified-s1-pd",
        "simplified-s1-pd-bsnn",
        "simplified-s2-pd",
        "simplified-s2-pd-bsnn",
    }
    assert {"versions", "config", "tables", "rest_errors", "acceptance", "wall_time_s"} <= set(data)
    assert data["versions"]["pin"] and data["versions"]["delta-pin"] and "commit" in data
    assert data["wall_time_s"]["total"] > 0
    rows = data["tables"]["simplified"]["1"]
    assert [r["controller"] for r in rows] == ["pd", "pd-bsnn"]
    assert rows[1]["paper"]["improvement_j_percent"] == 77.61
    for name in data["runs"]:
        for ext in ("json", "csv", "npz"):
            assert (out / "runs" / f"{name}.{ext}").is_file()
    for fig in (
        "fig4_trajectory.png",
        "fig5_3d.png",
        "fig6_errors_scenario1_simplified.png",
        "fig7_torques_scenario1_simplified.png",
        "fig8_errors_scenario2_simplified.png",
        "fig9_torques_scenario2_simplified.png",
    ):
        path = out / fig
        assert path.read_bytes()[:8] == PNG and path.stat().st_size > 10_000, fig
    leftovers = [p for p in out.rglob(".*") if p.is_file()]
    assert leftovers == []
    listed = set(read_manifest(out)["files"])  # complete: every file listed, hashes hold
    assert listed == {str(p.relative_to(out)) for p in out.rglob("*") if p.is_file()} - {
        "manifest.json"
    }


def test_bad_choices_raise_before_running(tmp_path: Path) -> None:
    for kwargs in (
        {"plants": ("rigid",)},
        {"plants": ()},
        {"scenarios": (3,)},
        {"scenarios": ()},
        {"controllers": ("lqr",)},
    ):
        with pytest.raises(InvalidParameterError):
            reproduce(tmp_path, progress=False, stream=io.StringIO(), **kwargs)  # type: ignore[arg-type]
    assert not (tmp_path / "results.json").exists()


@pytest.mark.slow
def test_cli_reproduce_quick(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    rc = main(
        [
            "reproduce",
            "--quick",
            "--scenarios",
            "1",
            "--no-progress",
            "--check",
            "--out",
            str(tmp_path),
        ]
    )
    assert rc == 0
    out = capsys.readouterr().out
    assert "Table IV" in out and "Table V" not in out and "[PASS]" in out
    assert (tmp_path / "results.json").is_file() and (tmp_path / "tables.md").is_file()
    assert not list(tmp_path.glob("*.png"))  # --quick: no figures


def test_cli_reproduce_help_explains_every_option(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit):
        main(["reproduce", "--help"])
    text = capsys.readouterr().out
    for option in ("--out", "--plants", "--scenarios", "--quick", "--study", "--control-rate"):
        assert option in text


@pytest.mark.slow
def test_study_writes_its_tables(tmp_path: Path) -> None:
    cases = (
        STUDY_CASES[0],
        StudyCase(
            "PD BSNN, K = 3, training: feedback",
            "pd-bsnn",
            (("order", 3), ("training", "feedback")),
        ),
    )
    data = study(
        tmp_path,
        plants=("simplified",),
        scenarios=(1,),
        cases=cases,
        progress=False,
        stream=io.StringIO(),
    )
    text = (tmp_path / "study.md").read_text()
    assert "PD BSNN, K = 3, training: feedback" in text and "Scenario 1" in text
    assert len(data["entries"]) == 2 and json.loads((tmp_path / "study.json").read_text())
    assert (tmp_path / "study" / "simplified-s1-pd-bsnn-order3-trainingfeedback.json").is_file()
    assert len(STUDY_CASES) == 12


@pytest.mark.slow
def test_the_committed_results_are_what_reproduce_computes(rep: Reproduction) -> None:
    """docs/results/reproduce.json, from which scripts/tables.py writes Tables IV and V beside
    the paper's, holds this run's simplified-plant figures at the precision the table prints
    (a change of defaults that moves them must rerun reproduce and import its results)."""
    import json

    path = Path(__file__).resolve().parents[2] / "docs" / "results" / "reproduce.json"
    tables = json.loads(path.read_text())["tables"]["simplified"]
    checked = 0
    for scenario, rows in tables.items():
        for row in rows:
            m = rep.results[("simplified", int(scenario), row["controller"])].metrics
            assert f"{m.rmse_cartesian_cm:.4f}" == f"{row['rmse_c_cm']:.4f}", row
            assert f"{m.rmse_joint_deg:.4f}" == f"{row['rmse_j_deg']:.4f}", row
            checked += 1
    assert checked == 4
