"""The recipes under examples/ (docs/other-tools.md): each is run and its
figures checked against delta_pin's own model."""

from __future__ import annotations

import runpy
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import delta_pin
from delta_pin import FullPlant, kinematics
from delta_pin.robot.loader import FLOOR_CLEARANCE
from delta_pin.robot.srdf import named_poses

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"


def test_the_examples_find_the_model_files_through_the_package() -> None:
    """No recipe reaches for the checkout's urdf/ folder: each takes delta_pin.model_files(),
    so it runs wherever the package is installed (docs/model.md)."""
    for path in sorted(EXAMPLES.glob("*.py")):
        text = path.read_text(encoding="utf-8")
        assert "__file__" not in text and '/ "urdf"' not in text, path.name
        if any(n in text for n in ("delta.urdf", "delta.xml", "delta.srdf", "delta.yaml")):
            assert "model_files()" in text, path.name


def _run(name: str, **kwargs: Any) -> dict[str, Any]:
    return runpy.run_path(str(EXAMPLES / f"{name}.py"))["main"](**kwargs)


def test_plain_pinocchio_from_urdf_yaml_and_srdf() -> None:
    out = _run("pinocchio_urdf")
    assert out["nq"] == 21 and out["constraints"] == 6
    np.testing.assert_array_equal(out["armature"], delta_pin.DeltaParameters().I_act)
    assert out["closure_residual_at_pick"] < 1e-12
    pick = kinematics.inverse_kinematics(named_poses()["pick"])
    expected = FullPlant().forward_dynamics(pick, np.zeros(3), [-1.0, -1.5, -1.5])
    np.testing.assert_allclose(out["motor_accelerations"], expected, rtol=0, atol=1e-9)


def test_plain_pinocchio_from_mjcf() -> None:
    out = _run("pinocchio_mjcf")
    assert out["nq"] == 21 and out["constraints"] == 6
    assert out["joints"][:2] == ["motor_1", "Composite_elbow_1a_1"]
    expected = FullPlant().forward_dynamics(np.zeros(3), np.zeros(3), [-1.0, -1.5, -1.5])
    np.testing.assert_allclose(out["motor_accelerations"], expected, rtol=0, atol=1e-9)


@pytest.mark.filterwarnings("ignore:zmq.eventloop.ioloop is deprecated:DeprecationWarning")
def test_meshcat_visualizer_shows_the_robot_above_the_grid() -> None:
    """Offline: the root transform Meshcat receives is robot.mount, and with it the lowest
    drawn point over home, pick and the lowest reach is above the grid (z = 0); without it the
    robot would hang below."""
    module = runpy.run_path(str(EXAMPLES / "meshcat_viewer.py"))
    out = module["show"](offline=True)
    robot = delta_pin.load()
    np.testing.assert_array_equal(out["root_sent"], robot.mount.homogeneous)
    assert 0.0 < out["lowest_point_above_grid"] < FLOOR_CLEARANCE
    assert module["lowest_point"](robot, np.eye(4), robot.q0) < -0.5


@pytest.mark.filterwarnings("ignore:zmq.eventloop.ioloop is deprecated:DeprecationWarning")
def test_meshcat_example_serves_this_machine_only() -> None:
    """Online, the example's page listens on 127.0.0.1 (Meshcat's own server would take
    every interface) and Pinocchio's visualizer drew into it."""
    from delta_pin.view.server import Server, stop_server

    module = runpy.run_path(str(EXAMPLES / "meshcat_viewer.py"))
    out = module["show"](offline=False)
    server = out["server"]
    assert isinstance(server, Server)
    try:
        assert str(out["url"]).startswith("http://127.0.0.1:"), out["url"]
        assert server.web_url == out["url"] and server.dead() is None
    finally:
        stop_server(server)


def test_pink_closed_loop_inverse_kinematics() -> None:
    pytest.importorskip("pink")
    pytest.importorskip("daqp")
    out = _run("pink_ik")  # closures as solve_ik(constraints=); more solvers: test_pink.py
    np.testing.assert_allclose(out["motors"], out["closed_form_motors"], rtol=0, atol=1e-12)
    np.testing.assert_allclose(out["platform"], [0.08, -0.05, -0.72], rtol=0, atol=1e-12)
    assert out["closure_residual"] < 1e-12


def test_mujoco_holds_the_robot_with_our_statics_torques() -> None:
    pytest.importorskip("mujoco")
    out = _run("mujoco_mjcf", duration=0.2)
    assert out["joints"] == 21 and out["connects"] == 6
    assert out["motor_drift"] < 1e-8
    assert out["closure_violation"] < 1e-8


def test_mujoco_reads_the_urdf_tree() -> None:
    """MuJoCo's URDF compiler takes delta.urdf (its <mujoco> extension bounds the massless
    links at 1e-12 kg): no loops, and the same tree dynamics as Pinocchio's to 1e-9."""
    pytest.importorskip("mujoco")
    out = _run("mujoco_urdf")
    assert out["joints"] == 21 and out["equality_constraints"] == 0
    assert out["lightest_body_mass"] == pytest.approx(1e-12)
    assert out["mass_matrix_difference"] < 1e-9
    assert out["bias_force_difference"] < 1e-9


def test_yourdfpy_reads_the_urdf_and_the_srdf_configuration() -> None:
    pytest.importorskip("yourdfpy")
    out = _run("yourdfpy_fk")
    assert out["actuated_joints"] == 21
    np.testing.assert_allclose(out["platform_at_pick"], named_poses()["pick"], atol=1e-12)
    assert out["closure_residual"] < 1e-12
