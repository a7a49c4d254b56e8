"""The MuJoCo model folder the Menagerie way (urdf/scene.xml including urdf/delta.xml, its
keyframes and motor limits, delta_pin.mujoco_model): the scene loads, steps without
warnings, holds its keyframes under their gravity-compensation torques, and follows
FullPlant under an open-loop torque signal."""

from __future__ import annotations

import os
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest

import delta_pin
from delta_pin.dynamics import FullPlant
from delta_pin.errors import ModelFileError, OptionalDependencyError
from delta_pin.robot.files import model_files
from delta_pin.robot.loader import FLOOR_CLEARANCE
from delta_pin.robot.mjcf_scene import SCENE_FILE, scene_string
from delta_pin.robot.model import DeltaModel
from delta_pin.robot.naming import NAMES
from delta_pin.robot.parameters import DeltaParameters
from delta_pin.robot.srdf import named_poses

if os.environ.get("CI", "").strip().lower() not in ("", "0", "false", "no"):
    import mujoco
else:
    mujoco = pytest.importorskip("mujoco", reason="pip install mujoco (the test extra has it)")

from delta_pin.dynamics.mujoco_plant import MujocoPlant  # noqa: E402 - after the importorskip

P = DeltaParameters.paper()
OTHER = P.replace(L=0.33, l=0.7, Rb=0.11, Rp=0.055, m_p=0.4, I_act=2e-5)
KEYS = ("home", "pick", "place")
STEPS = 10_000  # 1 s at the file's 0.1 ms
#: The open-loop signal: the home holding torques plus these sines [N m], [Hz].
AMPLITUDE, FREQUENCY = np.array([0.4, -0.3, 0.2]), np.array([1.0, 1.5, 2.0])


@pytest.fixture(autouse=True)
def _mujoco_log_out_of_the_tree(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(tmp_path)


@pytest.fixture(scope="module")
def scene():
    return delta_pin.mujoco_model()


def _motor_qpos(m) -> list[int]:
    return [int(m.joint(name).qposadr[0]) for name in NAMES.motors]


def _signal(hold: np.ndarray, k: int, dt: float) -> np.ndarray:
    return hold + AMPLITUDE * np.sin(2.0 * np.pi * FREQUENCY * k * dt)


def _open_loop(m, steps: int = STEPS) -> tuple[np.ndarray, np.ndarray, list[int]]:
    """Motor angles (steps, 3) [rad] from home under the signal through the actuators."""
    d = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d, m.key("home").id)
    hold = d.ctrl.copy()
    motors = _motor_qpos(m)
    out = np.empty((steps, 3))
    for k in range(steps):
        d.ctrl[:] = _signal(hold, k, m.opt.timestep)
        mujoco.mj_step(m, d)
        out[k] = d.qpos[motors]
    return out, hold, [int(w.number) for w in d.warning]


def test_checked_in_scene_is_what_the_generator_writes() -> None:
    shipped = model_files()["mjcf"].parent / SCENE_FILE
    assert shipped.read_text(encoding="utf-8") == scene_string(), (
        "urdf/scene.xml is stale: regenerate it with `delta-pin urdf`"
    )


def test_the_scene_has_the_robot_a_floor_and_a_light(scene) -> None:
    assert scene.njnt == 21 and scene.neq == 6 and scene.nu == 3 and scene.nlight >= 1
    floor = scene.geom("floor")
    assert int(floor.type[0]) == int(mujoco.mjtGeom.mjGEOM_PLANE)
    assert floor.pos[2] == pytest.approx(-(P.L + P.l + FLOOR_CLEARANCE), abs=1e-12)
    assert floor.pos[2] == pytest.approx(-delta_pin.load().mount.translation[2], abs=1e-12)
    assert [scene.key(k).name for k in range(scene.nkey)] == list(KEYS)


def test_motor_limits_are_the_urdf_effort_limit(scene) -> None:
    urdf = ET.parse(model_files()["urdf"]).getroot()
    for name in NAMES.motors:
        joint = urdf.find(f"joint[@name='{name}']")
        assert joint is not None
        limit = joint.find("limit")
        assert limit is not None
        effort = float(limit.get("effort", "nan"))
        a = scene.actuator(name)
        assert bool(a.ctrllimited[0]) and bool(a.forcelimited[0])
        np.testing.assert_array_equal(a.ctrlrange, [-effort, effort])
        np.testing.assert_array_equal(a.forcerange, [-effort, effort])


def test_keyframes_are_closed_and_their_ctrl_is_the_statics(scene) -> None:
    delta = DeltaModel.load()
    d = mujoco.MjData(scene)
    for name, x in named_poses().items():
        mujoco.mj_resetDataKeyframe(scene, d, scene.key(name).id)
        mujoco.mj_forward(scene, d)
        assert np.abs(d.efc_pos[: 3 * scene.neq]).max() < 1e-12
        np.testing.assert_allclose(d.xpos[scene.body("platform").id], x, rtol=0, atol=1e-12)
        q_act = d.qpos[_motor_qpos(scene)]
        np.testing.assert_allclose(d.ctrl, delta.statics(q_act).tau, rtol=0, atol=1e-12)


@pytest.mark.parametrize("key,seconds", [("home", 1.0), ("pick", 0.2), ("place", 0.2)])
def test_each_keyframe_holds_under_gravity_compensation(scene, key: str, seconds: float) -> None:
    """From the keyframe with its ctrl held, MuJoCo steps without a warning and the motors
    stay put (measured: below 1e-9 rad)."""
    d = mujoco.MjData(scene)
    mujoco.mj_resetDataKeyframe(scene, d, scene.key(key).id)
    start = d.qpos[_motor_qpos(scene)].copy()
    for _ in range(round(seconds / scene.opt.timestep)):
        mujoco.mj_step(scene, d)
    assert d.time == pytest.approx(seconds, abs=1e-9)
    assert all(w.number == 0 for w in d.warning), [w.number for w in d.warning]
    assert np.abs(d.qpos[_motor_qpos(scene)] - start).max() < 1e-8


def test_open_loop_torques_follow_fullplant(scene) -> None:
    """1 s of sines on the holding torques through the actuators (inside their 50 N m range,
    so nothing clips), RK4 at 0.1 ms both; FullPlant's Baumgarte gains are the reference
    dynamics of the connects. Measured 5.9e-10 rad over a motion of 0.6 rad. With MuJoCo's
    default soft settings on the connects (solref 0.02 1, solimp 0.9 0.95) the gap is
    5.0e-3 rad: why the file's are stiff (urdf/README.md)."""
    q_mj, hold, warnings = _open_loop(scene)
    assert not any(warnings), warnings
    full = FullPlant(
        dt=scene.opt.timestep, integrator="rk4", baumgarte=MujocoPlant().closure_baumgarte()
    )
    full.reset(np.zeros(3))
    q_full = np.empty_like(q_mj)
    for k in range(STEPS):
        full.step(_signal(hold, k, scene.opt.timestep))
        q_full[k] = full.actuated_position()
    assert np.abs(q_full).max() > 0.3  # it moved
    assert np.abs(q_mj - q_full).max() < 1e-9
    soft = delta_pin.mujoco_model()
    soft.eq_solref[:] = (0.02, 1.0)
    soft.eq_solimp[:] = (0.9, 0.95, 0.001, 0.5, 2.0)
    q_soft, _, _ = _open_loop(soft)
    assert np.abs(q_soft - q_full).max() > 1e-3


def test_the_plant_is_not_clipped_by_the_motor_limits() -> None:
    """MujocoPlant applies its torques as generalised forces, past the actuators: 60 N m
    for 5 ms moves it as FullPlant at 60 N m (to 1e-7 rad: the connects' softness under a
    step of 60 N m), more than 1e-3 rad away from where 50 N m would take it."""
    mjp = MujocoPlant()
    gains = mjp.closure_baumgarte()
    full = FullPlant(dt=mjp.dt, integrator="rk4", baumgarte=gains)
    clipped = FullPlant(dt=mjp.dt, integrator="rk4", baumgarte=gains)
    tau = np.array([60.0, -60.0, 0.0])
    for plant, torque in ((mjp, tau), (full, tau), (clipped, np.clip(tau, -50.0, 50.0))):
        plant.reset(np.zeros(3))
        for _ in range(50):
            plant.step(torque)
    at = mjp.actuated_position()
    np.testing.assert_allclose(at, full.actuated_position(), rtol=0, atol=1e-7)
    assert np.abs(at - clipped.actuated_position()).max() > 1e-3


def test_other_parameters_and_the_robot_alone() -> None:
    m = delta_pin.mujoco_model(params=OTHER)
    assert m.geom("floor").pos[2] == pytest.approx(-(OTHER.L + OTHER.l + FLOOR_CLEARANCE))
    alone = delta_pin.mujoco_model(scene=False)
    assert alone.nkey == 3 and alone.njnt == 21
    with pytest.raises(KeyError):
        alone.geom("floor")


def test_loader_errors(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    import delta_pin.robot.mujoco_model as scene_module

    broken = tmp_path / "urdf"
    broken.mkdir()
    (broken / "delta.xml").write_text("<mujoco><worldbody><body/></mujoco>")
    (broken / SCENE_FILE).write_text(scene_string())
    monkeypatch.setattr(scene_module, "model_files", lambda: {"mjcf": broken / "delta.xml"})
    with pytest.raises(ModelFileError, match="MuJoCo cannot load it"):
        delta_pin.mujoco_model()
    monkeypatch.setitem(sys.modules, "mujoco", None)
    with pytest.raises(OptionalDependencyError, match="delta-pin\\[mujoco\\]"):
        delta_pin.mujoco_model()
