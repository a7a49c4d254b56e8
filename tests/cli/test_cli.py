"""The command line: every command documents itself; simulate -> play --html round trip."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import pytest

from delta_pin.cli import build_parser, main


def test_every_command_has_help_for_every_option(capsys: pytest.CaptureFixture[str]) -> None:
    parser, runners = build_parser()
    assert {
        "urdf",
        "kinematics",
        "compare-models",
        "reproduce",
        "simulate",
        "play",
        "sweep",
    } <= set(runners)
    for name in runners:
        with pytest.raises(SystemExit) as info:
            main([name, "--help"])
        assert info.value.code == 0
        text = capsys.readouterr().out
        sub = parser._subparsers._group_actions[0].choices[name]  # type: ignore[union-attr]
        for action in sub._actions:
            if action.option_strings and action.dest != "help":
                assert action.help, f"{name} {action.option_strings} has no help"
                assert action.option_strings[-1] in text


def test_simulate_then_play_html(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    code = main(
        ["simulate", "--controller", "pd", "--plant", "full", "--duration", "0.5",
         "--out", str(tmp_path), "--no-progress"]
    )  # fmt: skip
    assert code == 0
    (npz,) = tmp_path.glob("*.npz")
    html = tmp_path / "run.html"
    assert main(["play", str(npz), "--html", str(html)]) == 0
    text = html.read_text()
    assert "<html" in text.lower() and 0 < html.stat().st_size < 5_000_000
    assert (html.stat().st_mode & 0o044) == 0o044  # readable by others, not a 0600 temp file


def test_simulate_in_motor_coordinates(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    argv = ["simulate", "--plant", "full", "--duration", "0.2", "--no-progress"]
    assert main([*argv, "--coordinates", "motors", "--out", str(tmp_path)]) == 0
    (run,) = tmp_path.glob("*.json")
    plant = json.loads(run.read_text())["config"]["plant"]
    assert plant["coordinates"] == "motors" and plant["baumgarte_kp_per_s2"] == 0.0
    capsys.readouterr()
    argv[2] = "simplified"  # the simplified plant has no coordinates to choose
    assert main([*argv, "--coordinates", "motors"]) == 1
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and "coordinates" in err


def test_errors_are_reported_not_raised(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["play", str(tmp_path / "missing.npz"), "--html", str(tmp_path / "x.html")]) == 1
    err = capsys.readouterr().err
    assert "missing.npz" in err and "error" in err
    assert main(["kinematics", "--x", "3", "0", "-0.5"]) == 1
    assert "out of reach" in capsys.readouterr().err
    assert main(["simulate", "--controller", "nope", "--duration", "0.1", "--no-progress"]) == 1
    assert "pd-bsnn" in capsys.readouterr().err


def test_choices_come_from_the_registries() -> None:
    """Each choice list is a registry's, and the option's help names every choice."""
    import controllers
    from delta_pin.dynamics.integrator import INTEGRATORS
    from delta_pin.dynamics.motor_coordinates import COORDINATES
    from delta_pin.dynamics.registry import PAPER_PLANTS, PLANT_NAMES
    from delta_pin.robot.model import MASS_MODELS
    from delta_pin.sim.scenarios import SCENARIOS

    parser, _ = build_parser()
    commands = parser._subparsers._group_actions[0].choices  # type: ignore[union-attr]

    def option(command: str, flag: str) -> argparse.Action:
        (action,) = [a for a in commands[command]._actions if flag in a.option_strings]
        return action

    expected = {
        ("simulate", "--plant"): PLANT_NAMES,
        ("simulate", "--integrator"): INTEGRATORS,
        ("simulate", "--coordinates"): tuple(COORDINATES),
        ("simulate", "--mass-model"): MASS_MODELS,
        ("simulate", "--training"): controllers.TRAINING_RULES,
        ("simulate", "--scenario"): tuple(SCENARIOS),
        ("reproduce", "--plants"): PAPER_PLANTS,
        ("reproduce", "--scenarios"): tuple(SCENARIOS),
        ("reproduce", "--mass-model"): MASS_MODELS,
        ("compare-models", "--mass-model"): (*MASS_MODELS, "both"),
    }
    for (command, flag), choices in expected.items():
        action = option(command, flag)
        assert tuple(action.choices) == tuple(choices), (command, flag)  # type: ignore[arg-type]
        if flag not in ("--training", "--mass-model"):
            for choice in choices:
                assert str(choice) in str(action.help), (command, flag, choice)
    for flag, command in (("--controller", "simulate"), ("--controllers", "reproduce")):
        for name in controllers.CONTROLLER_NAMES:  # no choices: make_controller's error
            assert name in str(option(command, flag).help), (command, name)
    assert option("simulate", "--plant").default == "simplified"
    assert option("reproduce", "--plants").default == list(PAPER_PLANTS)
    assert option("simulate", "--integrator").default == "rk4"
