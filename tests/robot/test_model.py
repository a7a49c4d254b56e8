"""The robot description as a tested asset: generated = checked in, every reader agrees,
assembled configurations are closed, and the model files ship with the package."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from pages import snippet

from delta_pin import kinematics as kin
from delta_pin.errors import (
    ClosureViolationError,
    InvalidInputError,
    InvalidParameterError,
    ModelFileError,
)
from delta_pin.robot.closures import closures_yaml
from delta_pin.robot.files import model_dir, model_files
from delta_pin.robot.model import DeltaModel, named_poses
from delta_pin.robot.naming import NAMES
from delta_pin.robot.parameters import DeltaParameters
from delta_pin.robot.srdf import srdf_string
from delta_pin.robot.urdf import urdf_string
from delta_pin.robot.write import write_description

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def dm() -> DeltaModel:
    return DeltaModel.load()


@pytest.fixture(scope="module")
def points() -> np.ndarray:
    return kin.sample_workspace(1000, seed=42)


def test_checked_in_files_equal_the_generator(tmp_path: Path) -> None:
    """A change of the generator (or a hand edit) must be followed by `delta-pin urdf`."""
    write_description(tmp_path)
    for name in ("delta.urdf", "delta.yaml", "delta.srdf"):
        fresh = (tmp_path / name).read_text()
        shipped = (ROOT / "urdf" / name).read_text()
        assert fresh == shipped, f"urdf/{name} is stale: run `delta-pin urdf --out urdf`"


def test_model_dir_resolves_the_source_tree() -> None:
    assert (model_dir() / "delta.urdf").is_file()
    assert set(model_files()) >= {"urdf", "yaml", "srdf"}


def test_pinocchio_loads_the_urdf_and_the_tree_has_the_expected_shape(dm: DeltaModel) -> None:
    model = pin.buildModelFromUrdf(str(model_files()["urdf"]))
    assert model.nq == model.nv == 21  # 3 motors + 6 rods x 2 + platform 6
    assert [model.names[j] for j in range(1, model.njoints) if "motor" in model.names[j]] == [
        "motor_1",
        "motor_2",
        "motor_3",
    ]
    for a, b in NAMES.closures:
        assert model.existFrame(a) and model.existFrame(b)
    assert len(dm.constraint_models) == 6
    # the closures are independent: 18 constraints of rank 18, mobility 3
    q = dm.assemble_from_position([0.05, -0.03, -0.66])
    sv = np.linalg.svd(dm.closure_jacobian(q), compute_uv=False)
    assert sv.min() > 1e-3 * sv.max()


def test_inertias_match_table_ii(dm: DeltaModel) -> None:
    p = dm.params
    m = dm.model
    assert pin.computeTotalMass(m) == pytest.approx(p.m_p + 3 * p.m_a + 3 * p.m_fa, rel=1e-12)
    for i in (1, 2, 3):
        jid = m.getJointId(f"motor_{i}")
        ine = m.inertias[jid]
        about_axis = ine.inertia[1, 1] + ine.mass * (ine.lever[0] ** 2 + ine.lever[2] ** 2)
        assert about_axis == pytest.approx(p.I_arm, rel=1e-12)
        assert ine.lever[0] == pytest.approx(p.lc)
        assert m.armature[m.joints[jid].idx_v] == pytest.approx(p.I_act)
    lumped = DeltaModel.load(mass_model="lumped").model
    assert pin.computeTotalMass(lumped) == pytest.approx(pin.computeTotalMass(m), rel=1e-8)


def test_model_page_snippet_closes_the_loops_verbatim(monkeypatch: pytest.MonkeyPatch) -> None:
    """docs/model.md's plain-Pinocchio snippet, run as written from the repository root."""
    code = snippet("load-pinocchio", "model.md")
    monkeypatch.chdir(ROOT)
    namespace: dict[str, object] = {}
    exec(compile(code, "docs/model.md", "exec"), namespace)  # noqa: S102
    model, data = namespace["model"], namespace["data"]
    constraints, q = namespace["constraints"], namespace["q"]
    a = np.asarray(namespace["a"])
    assert len(constraints) == 6  # type: ignore[arg-type]
    assert np.isfinite(a).all()
    # the snippet's configuration is closed and its acceleration keeps it closed
    pin.framesForwardKinematics(model, data, q)
    for cm in constraints:  # type: ignore[attr-defined]
        p1 = data.oMi[cm.joint1_id] * cm.joint1_placement
        p2 = data.oMi[cm.joint2_id] * cm.joint2_placement
        assert np.linalg.norm(p1.translation - p2.translation) < 1e-12


def test_readme_api_snippet_runs(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(ROOT)
    namespace: dict[str, object] = {}
    exec(compile(snippet("api"), "README.md", "exec"), namespace)  # noqa: S102
    metrics = namespace["result"].metrics  # type: ignore[attr-defined]
    assert 0.0 < metrics.rmse_joint_deg < 0.1


def test_yourdfpy_agrees_with_pinocchio(dm: DeltaModel, points: np.ndarray) -> None:
    import yourdfpy

    robot = yourdfpy.URDF.load(str(model_files()["urdf"]), load_meshes=False)
    m, d = dm.model, dm.data
    names = robot.actuated_joint_names
    worst = 0.0
    for x in points[:25]:
        q = dm.assemble_from_position(x)
        robot.update_cfg({n: q[dm.q_index(n)] for n in names})
        pin.framesForwardKinematics(m, d, q)
        for link in robot.link_map:
            t = robot.get_transform(link)
            fid = m.getFrameId(link)
            worst = max(worst, float(np.abs(t[:3, 3] - d.oMf[fid].translation).max()))
            worst = max(worst, float(np.abs(t[:3, :3] - d.oMf[fid].rotation).max()))
    assert worst <= 1e-12


def test_assembled_configurations_are_closed_and_place_the_platform(
    dm: DeltaModel, points: np.ndarray
) -> None:
    worst_res = worst_pos = worst_rot = 0.0
    for x in points:
        q = dm.assemble_from_position(x)
        worst_res = max(worst_res, float(np.abs(dm.closure_residual(q)).max()))
        pose = dm.platform_pose(q)
        qa = dm.actuated(q)
        worst_pos = max(
            worst_pos, float(np.abs(pose.translation - kin.forward_kinematics(qa)).max())
        )
        worst_rot = max(worst_rot, float(np.linalg.norm(pin.log3(pose.rotation))))
        np.testing.assert_allclose(qa, kin.inverse_kinematics(x), atol=1e-14)
    assert worst_res <= 1e-12
    assert worst_pos <= 1e-10
    assert worst_rot <= 1e-10


def test_jacobian_equals_closed_loop_platform_velocity(dm: DeltaModel, points: np.ndarray) -> None:
    rng = np.random.default_rng(7)
    m, d = dm.model, dm.data
    worst = 0.0
    for x in points[:200]:
        q = dm.assemble_from_position(x)
        dq = rng.normal(size=3)
        v = dm.assemble_velocity(q, dq)
        assert np.abs(dm.closure_jacobian(q) @ v).max() < 1e-12  # in the null space
        pin.forwardKinematics(m, d, q, v)
        vel = pin.getFrameVelocity(m, d, dm.platform_frame, pin.LOCAL_WORLD_ALIGNED)
        expected = kin.jacobian(dm.actuated(q)) @ dq
        worst = max(worst, float(np.abs(vel.linear - expected).max() / np.abs(expected).max()))
        assert np.abs(vel.angular).max() < 1e-12  # the parallelograms keep it translating
    assert worst <= 1e-9


def test_srdf_named_configurations_are_closed(dm: DeltaModel) -> None:
    model = dm.model.copy()
    pin.loadReferenceConfigurations(model, str(model_files()["srdf"]), False)
    poses = named_poses()
    for name in ("home", "pick", "place"):
        q = model.referenceConfigurations[name]
        assert np.abs(dm.closure_residual(np.asarray(q))).max() < 1e-12
        np.testing.assert_allclose(
            dm.platform_pose(np.asarray(q)).translation, poses[name], atol=1e-12
        )
    np.testing.assert_allclose(model.referenceConfigurations["home"], np.zeros(21), atol=1e-14)


def test_another_size_of_delta_builds_and_closes() -> None:
    p = DeltaParameters(L=0.35, l=0.8, Rb=0.15, Rp=0.05)
    other = DeltaModel.load(p)
    x = kin.sample_workspace(20, p, seed=3)
    for xx in x:
        assert np.abs(other.closure_residual(other.assemble_from_position(xx))).max() < 1e-12
    assert "L=0.35" in urdf_string(p)
    assert "rod_3b_tip" in closures_yaml(p)


def test_cli_writes_the_description(tmp_path: Path) -> None:
    from delta_pin.cli import main

    assert main(["urdf", "--out", str(tmp_path), "--param", "L=0.32", "--no-mjcf"]) == 0
    text = (tmp_path / "delta.urdf").read_text()
    assert "L=0.32" in text
    assert main(["urdf", "--out", str(tmp_path), "--param", "L=-1"]) == 1
    assert main(["urdf", "--out", str(tmp_path), "--param", "nope=1"]) == 1


def test_bad_inputs_raise_typed_errors(dm: DeltaModel, tmp_path: Path) -> None:
    with pytest.raises(InvalidInputError):
        dm.assemble([0.0, np.nan, 0.0])
    with pytest.raises(InvalidInputError):
        dm.assemble([0.0, 0.0])
    with pytest.raises(InvalidInputError):
        dm.closure_residual(np.zeros(20))
    with pytest.raises(InvalidParameterError) as info:
        DeltaModel.load(mass_model="heavy")  # type: ignore[arg-type]
    assert "heavy" in str(info.value)
    q = dm.assemble_from_position([0.0, 0.0, -0.6])
    q[dm.q_index("elbow_1a_1")] += 1e-3
    with pytest.raises(ClosureViolationError) as cinfo:
        dm.check_closed(q)
    assert cinfo.value.residual > 1e-4
    with pytest.raises(ModelFileError):
        DeltaModel.from_files(tmp_path / "none.urdf", tmp_path / "none.yaml")
    bad = tmp_path / "bad.yaml"
    bad.write_text("closed_loop: [[rod_1a_tip, nowhere]]\ntype: [3d]\nname_mot: [motor_1]\n")
    with pytest.raises(ModelFileError) as minfo:
        DeltaModel.from_files(model_files()["urdf"], bad)
    assert "nowhere" in str(minfo.value)
    with pytest.raises(InvalidParameterError):
        dm.q_index("no_such_joint")


def test_srdf_writer_formats_round_off_stably() -> None:
    text = srdf_string({"x": {"motor_1": 1e-18, "motor_2": 0.1}})
    assert 'value="0"' in text and 'value="0.1"' in text


# ------------------------------------------------------- hostile inputs, by class


def test_a_urdf_of_another_robot_is_a_model_file_error(tmp_path: Path) -> None:
    urdf = tmp_path / "arm.urdf"
    urdf.write_text(
        '<robot name="arm"><link name="base_link"/><link name="arm_1"/>'
        '<joint name="motor_1" type="revolute"><parent link="base_link"/><child link="arm_1"/>'
        '<axis xyz="0 1 0"/><limit effort="1" velocity="1" lower="-1" upper="1"/></joint>'
        "</robot>"
    )
    yml = tmp_path / "arm.yaml"
    yml.write_text("closed_loop: []\ntype: []\nname_mot: [motor_1]\n")
    with pytest.raises(ModelFileError, match="total mass"):
        DeltaModel.from_files(urdf, yml)
    massive = tmp_path / "massive.urdf"
    links = "".join(
        f'<link name="l{k}"><inertial><mass value="{m}"/><inertia ixx="1" ixy="0" ixz="0" '
        'iyy="1" iyz="0" izz="1"/></inertial></link>'
        for k, m in enumerate([1.0, 0.19, 0.87, 0.84])  # base (dropped), m_p, 3 m_a, 3 m_fa
    )
    joints = "".join(
        f'<joint name="motor_{k}" type="revolute"><parent link="l{k - 1}"/><child link="l{k}"/>'
        '<axis xyz="0 1 0"/><limit effort="1" velocity="1" lower="-1" upper="1"/></joint>'
        for k in (1, 2, 3)
    )
    massive.write_text(f'<robot name="arm">{links}{joints}</robot>')
    with pytest.raises(ModelFileError, match="not the Delta"):
        DeltaModel.from_files(massive, yml)
    with pytest.raises(ModelFileError, match="rod_1a_tip"):  # the Delta's closures: no frames
        DeltaModel.from_files(massive, model_files()["yaml"])
    wrong = tmp_path / "wrong.urdf"
    wrong.write_text(
        model_files()["urdf"].read_text().replace('<mass value="0.14"', '<mass value="nan"', 1)
    )
    with pytest.raises(ModelFileError, match="total mass"):  # urdfdom reads nan as 0 kg
        DeltaModel.from_files(wrong, model_files()["yaml"])


def test_options_of_the_model_are_checked(dm: DeltaModel) -> None:
    q = dm.assemble(np.zeros(3))
    for tolerance in ("abc", -1.0, float("nan"), 0.0):
        with pytest.raises(InvalidParameterError):
            dm.check_closed(q, tolerance)  # type: ignore[arg-type]
    for joint in (["motor_1"], None, 3):
        with pytest.raises(InvalidParameterError):
            dm.q_index(joint)  # type: ignore[arg-type]
    for params in ("paper", {"L": 0.3}, 1.0):
        with pytest.raises(InvalidParameterError, match="params"):
            DeltaModel.load(params)  # type: ignore[arg-type]


def test_inverse_dynamics_names_the_input_that_overflows(dm: DeltaModel) -> None:
    q = kin.inverse_kinematics([0.05, -0.02, -0.65])
    for dq, ddq, force, name in (
        ([1e200, 0.0, 0.0], np.zeros(3), None, "dq"),
        (np.zeros(3), np.zeros(3), [1e308, 1e308, 1e308], "force"),
    ):
        with pytest.raises(InvalidInputError) as info:
            dm.inverse_dynamics(q, dq, ddq, force=force)
        assert info.value.name == name, (dq, ddq, force, str(info.value))
    # large but representable: finite torques, the closure forces balance the force
    for ddq, force in (([1e307, -1e307, 1e307], None), (np.zeros(3), [0, 0, 0, 0, 0, 4.7e306])):
        res = dm.inverse_dynamics(q, np.zeros(3), ddq, force=force)
        assert np.isfinite(res.tau).all() and np.isfinite(res.closure_forces).all()
    big = dm.statics(q, force=[0.0, 0.0, 1e290])
    np.testing.assert_allclose(big.closure_forces.sum(axis=0)[2], -1e290, rtol=1e-9)


def test_payloads_are_physical(dm: DeltaModel) -> None:
    from delta_pin import Payload

    q = kin.inverse_kinematics([0.0, 0.0, -0.65])
    for payload in (1e308, -1.0, pin.Inertia(1.0, np.array([1e3, 0, 0]), np.eye(3))):
        with pytest.raises(InvalidParameterError) as info:
            dm.statics(q, payload)
        assert info.value.name == "payload"
    with pytest.raises(InvalidParameterError) as info:
        Payload(1e308)  # refused where it is made, with the same bounds
    assert info.value.name == "payload"
    held = dm.statics(q, 1e4)
    np.testing.assert_allclose(held.closure_forces.sum(axis=0)[2], (1e4 + dm.params.m_p) * 9.81)


def test_every_valid_robot_has_its_named_poses() -> None:
    """The scaled pick and place of the paper's robot are out of reach of other shapes: they
    are moved toward home until they are reachable (the paper's stay where they were)."""
    paper = named_poses()
    np.testing.assert_array_equal(paper["pick"], [-0.15, 0.0, -0.70])
    np.testing.assert_array_equal(paper["place"], [0.15, 0.0, -0.70])
    p = DeltaParameters(q_max=0.3)  # pick and place need 0.5 and 1.0 rad
    s = (p.L + p.l) / (0.3 + 0.624)
    assert not kin.is_reachable([-0.15 * s, 0.0, -0.70 * s], p)
    poses = named_poses(p)
    assert np.asarray(kin.is_reachable(np.stack([poses["pick"], poses["place"]]), p)).all()
    pick, place = poses["pick"] - poses["home"], poses["place"] - poses["home"]
    np.testing.assert_allclose(pick, place * [-1.0, 1.0, 1.0])  # moved by the same factor
    other = DeltaModel.load(p)
    for x in poses.values():
        assert other.check_closed(other.assemble_from_position(x), 1e-12) <= 1e-12


def test_platform_position_is_the_trees_forward_kinematics_to_the_bit(dm: DeltaModel) -> None:
    """The slide read-out of DeltaModel.platform_position equals Pinocchio's frame placement
    bit for bit, on closed and on arbitrary (open) configurations; a model whose platform is
    not on the slide layout takes the forward kinematics instead, with the same result."""
    rng = np.random.default_rng(7)
    m, d = dm.model, dm.model.createData()
    qs = [dm.assemble(np.array([0.1, -0.2, 0.3]))] + [rng.uniform(-3, 3, m.nq) for _ in range(200)]
    for q in qs:
        pin.framesForwardKinematics(m, d, q)
        assert np.array_equal(dm.platform_position(q), d.oMf[dm.platform_frame].translation)
    assert dm._slides is not None  # the shipped tree takes the read-out
    moved = m.copy()
    j = moved.getJointId("platform_y")
    moved.jointPlacements[j] = pin.SE3(pin.rpy.rpyToMatrix(0.0, 0.0, 0.3), np.array([0.01, 0, 0]))
    other = dataclasses.replace(dm, model=moved)
    assert other._slides is None
    d2 = moved.createData()
    for q in qs[:20]:
        pin.framesForwardKinematics(moved, d2, q)
        np.testing.assert_array_equal(
            other.platform_position(q), d2.oMf[dm.platform_frame].translation
        )


def test_the_working_mode_flag_only_skips_the_check(dm: DeltaModel) -> None:
    """assemble(q, working_mode=False) is assemble(q) without its inverse-kinematics check:
    the same configuration to the bit over the arms' whole range, and the range still
    refused."""
    p = dm.params
    grid = np.linspace(p.q_min, p.q_max, 7)
    for q in np.stack(np.meshgrid(grid, grid, grid), axis=-1).reshape(-1, 3):
        assert np.array_equal(dm.assemble(q, working_mode=False), dm.assemble(q))
    with pytest.raises(InvalidInputError, match="range"):
        dm.assemble(np.array([p.q_max + 0.1, 0.0, 0.0]), working_mode=False)
