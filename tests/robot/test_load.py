"""delta_pin.load(): the whole robot as a pinocchio.RobotWrapper, and the model files read
completely by Pinocchio's own readers (SRDF rotor parameters) and by MuJoCo (the URDF)."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from pages import snippet
from pinocchio.robot_wrapper import RobotWrapper

import delta_pin
from delta_pin import DeltaParameters, InvalidParameterError, ModelFileError
from delta_pin.robot.files import model_files
from delta_pin.robot.srdf import named_poses
from delta_pin.robot.write import write_description


@pytest.fixture(scope="module")
def robot() -> delta_pin.robot.DeltaRobot:
    return delta_pin.load()


def test_load_returns_a_robot_wrapper_with_everything(robot) -> None:
    p = DeltaParameters.paper()
    assert isinstance(robot, RobotWrapper)
    assert (robot.nq, robot.nv) == (21, 21)
    assert len(robot.constraint_models) == 6 == len(robot.constraint_datas)
    assert all(cm.type == pin.ContactType.CONTACT_3D for cm in robot.constraint_models)
    assert [robot.model.names[j] for j in robot.actuated_joint_ids] == [
        "motor_1",
        "motor_2",
        "motor_3",
    ]
    armature = np.zeros(21)
    armature[robot.actuated_v] = p.I_act
    np.testing.assert_array_equal(robot.model.armature, armature)
    assert robot.delta.check_closed(robot.q0, 1e-12) <= 1e-12
    np.testing.assert_array_equal(robot.q0[robot.actuated_q], 0.0)
    configs = robot.model.referenceConfigurations
    assert sorted(entry.key() for entry in configs) == ["home", "pick", "place"]
    for name, x in named_poses(p).items():
        assert robot.delta.check_closed(configs[name], 1e-12) <= 1e-12
        np.testing.assert_allclose(
            robot.delta.platform_pose(configs[name]).translation, x, atol=1e-12
        )
    assert robot.model.gravity.linear[2] == -p.g


def test_the_wrappers_objects_run_pinocchios_constrained_dynamics(robot) -> None:
    """The objects load() hands out are enough for pin.constraintDynamics, and agree with the
    full plant (motor accelerations under torques, at pick)."""
    pin.initConstraintDynamics(
        robot.model, robot.data, robot.constraint_models, robot.constraint_datas
    )
    q = robot.model.referenceConfigurations["pick"]
    tau = np.zeros(robot.nv)
    tau[robot.actuated_v] = [-1.0, -1.5, -1.5]
    a = pin.constraintDynamics(
        robot.model, robot.data, q, np.zeros(robot.nv), tau,
        robot.constraint_models, robot.constraint_datas, pin.ProximalSettings(1e-12, 1e-10, 20),
    )  # fmt: skip
    plant = delta_pin.FullPlant()
    expected = plant.forward_dynamics(q[robot.actuated_q], np.zeros(3), tau[robot.actuated_v])
    np.testing.assert_allclose(a[robot.actuated_v], expected, rtol=0, atol=1e-9)


def test_load_other_parameters_and_mass_models() -> None:
    lumped = delta_pin.load(mass_model="lumped")
    p = DeltaParameters.paper()
    assert lumped.model.inertias[lumped.delta.platform_joint].mass == pytest.approx(p.m_t)
    bigger = delta_pin.load(DeltaParameters(L=0.32, l=0.7))
    assert bigger.delta.params.L == 0.32
    assert bigger.delta.check_closed(bigger.model.referenceConfigurations["pick"], 1e-12) <= 1e-12
    with pytest.raises(InvalidParameterError, match="mass_model"):
        delta_pin.load(mass_model="lumpy")


def test_pinocchio_applies_the_srdf_rotor_parameters() -> None:
    """loadRotorParameters on the bare URDF tree: armature = I_act on the motors, 0 elsewhere;
    the same as the YAML's rotor_inertia."""
    files = model_files()
    model = pin.buildModelFromUrdf(str(files["urdf"]))
    assert pin.loadRotorParameters(model, str(files["srdf"]))
    dm = delta_pin.DeltaModel.load()
    np.testing.assert_array_equal(model.armature, dm.model.armature)
    np.testing.assert_array_equal(np.array(model.rotorGearRatio)[dm.motor_v], 1.0)


def test_srdf_and_closures_file_must_agree_on_the_rotor_inertia(tmp_path: Path) -> None:
    paths = write_description(tmp_path)
    text = paths["delta.srdf"].read_text()
    paths["delta.srdf"].write_text(text.replace('mass="3.8e-06"', 'mass="4e-06"', 1))
    with pytest.raises(ModelFileError, match="armature"):
        delta_pin.DeltaModel.from_files(
            paths["delta.urdf"], paths["delta.yaml"], srdf=paths["delta.srdf"]
        )


def test_the_mujoco_extension_changes_nothing_for_pinocchio(tmp_path: Path) -> None:
    """The URDF without its <mujoco> element reads as the same tree: same inertias, same
    placements, same M(q) and RNEA, bit for bit."""
    text = model_files()["urdf"].read_text()
    bare = re.sub(r"\s*<mujoco>.*?</mujoco>", "", text, flags=re.S)
    assert "<mujoco>" in text and "<mujoco>" not in bare
    (tmp_path / "bare.urdf").write_text(bare)
    a = pin.buildModelFromUrdf(str(model_files()["urdf"]))
    b = pin.buildModelFromUrdf(str(tmp_path / "bare.urdf"))
    da, db = a.createData(), b.createData()
    rng = np.random.default_rng(5)
    for _ in range(10):
        q, v, acc = (rng.uniform(-1, 1, 21) for _ in range(3))
        np.testing.assert_array_equal(pin.crba(a, da, q), pin.crba(b, db, q))
        np.testing.assert_array_equal(pin.rnea(a, da, q, v, acc), pin.rnea(b, db, q, v, acc))


def test_mujoco_refuses_the_urdf_without_the_extension(tmp_path: Path) -> None:
    """The extension is what makes the difference (a test that can fail)."""
    mujoco = pytest.importorskip("mujoco")
    text = model_files()["urdf"].read_text()
    mujoco.MjModel.from_xml_string(text)
    bare = re.sub(r"\s*<mujoco>.*?</mujoco>", "", text, flags=re.S)
    with pytest.raises(ValueError, match="mjMINVAL"):
        mujoco.MjModel.from_xml_string(bare)


def test_readme_load_snippet_holds_what_it_says() -> None:
    namespace: dict[str, object] = {}
    exec(compile(snippet("load"), "README.md", "exec"), namespace)  # noqa: S102
    robot = namespace["robot"]
    assert isinstance(robot, RobotWrapper)
    assert len(namespace["constraints"]) == 6 == len(namespace["datas"])  # type: ignore[arg-type]
    assert robot.delta.check_closed(namespace["home"], 1e-12) <= 1e-12  # type: ignore[attr-defined]
    assert robot.delta.check_closed(namespace["pick"], 1e-12) <= 1e-12  # type: ignore[attr-defined]
    np.testing.assert_array_equal(namespace["rotor"], 3.8e-6)
    assert len(namespace["motors"]) == 3  # type: ignore[arg-type]


def test_readme_inverse_dynamics_snippet_carries_platform_and_payload() -> None:
    namespace: dict[str, object] = {}
    exec(compile(snippet("inverse-dynamics", "model.md"), "docs/model.md", "exec"), namespace)  # noqa: S102
    held, p = namespace["held"], DeltaParameters.paper()
    total = held.closure_forces.sum(axis=0)  # type: ignore[attr-defined]
    np.testing.assert_allclose(total, [0.0, 0.0, (p.m_p + 1.0) * p.g], atol=1e-9)
