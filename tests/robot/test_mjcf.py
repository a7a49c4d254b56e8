"""The MJCF export (delta_pin.robot.mjcf) and the MuJoCo plant (delta_pin.dynamics.mujoco_plant).

Three opinions on one robot: Pinocchio on the URDF + YAML (the reference,
``DeltaModel.load()``), Pinocchio on the MJCF, and MuJoCo on the MJCF. The tests
check that the file is what the generator writes, that MuJoCo and Pinocchio read it
as the URDF's mechanism (masses, mass matrices, bias forces, constrained dynamics,
to round-off), and that MuJoCo's soft-constrained simulation follows Pinocchio's
rigid one along a PD-held pick-and-place.
"""

from __future__ import annotations

import os
import sys
import time
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from delta_pin import kinematics as kin
from delta_pin.errors import (
    InvalidInputError,
    InvalidParameterError,
    ModelFileError,
    OptionalDependencyError,
    SimulationDivergedError,
)
from delta_pin.robot.files import model_files
from delta_pin.robot.mjcf import (
    DEFAULT_SOLIMP,
    DEFAULT_SOLREF,
    DEFAULT_TIMESTEP,
    load_pinocchio,
    mjcf_string,
    pinocchio_coordinate_names,
    write_mjcf,
)
from delta_pin.robot.model import DeltaModel
from delta_pin.robot.naming import CHAINS, NAMES, PLATFORM_JOINTS, SIDES
from delta_pin.robot.parameters import DeltaParameters

if os.environ.get("CI", "").strip().lower() not in ("", "0", "false", "no"):
    import mujoco  # in CI the cross-check must run, never skip
else:
    mujoco = pytest.importorskip("mujoco", reason="pip install mujoco (the test extra has it)")

from delta_pin.dynamics.mujoco_plant import MujocoPlant, full_mass_matrix  # noqa: E402 - after the importorskip

P = DeltaParameters.paper()
#: Another robot, to check that the writer follows the parameters (not just the paper's).
OTHER = P.replace(L=0.33, l=0.7, Rb=0.11, Rp=0.055, m_p=0.4, L_c=0.12, I_act=2e-5, g=9.5)
#: Joint names of the URDF, in its (depth-first) tree order.
URDF_JOINTS = [
    name
    for i in CHAINS
    for name in [NAMES.motor(i)] + [NAMES.elbow(i, s, k) for s in SIDES for k in (1, 2)]
] + list(PLATFORM_JOINTS)
#: Dynamics agreement asked of two readings of the same robot [SI units].
DYNAMICS_TOL = 1e-9

KP, KD = 1045.0, 63.0  # [N m/rad], [N m s/rad] (paper Table III)
CYCLE_DT = 1e-4  # [s]
CYCLE_T = 2.0  # [s]: a 1.5 s quintic move, then 0.5 s holding
PICK, PLACE = np.array([-0.15, 0.0, -0.70]), np.array([0.15, 0.0, -0.70])
#: MuJoCo's closure settings for the cross-check (those the file has; set explicitly so that
#: the test does not follow a change of the file's defaults): time constant 2 steps,
#: critical damping, the largest impedance MuJoCo accepts.
CYCLE_SOLREF = (2e-4, 1.0)
CYCLE_SOLIMP = (0.9999, 0.9999, 0.001, 0.5, 2.0)
#: Joint agreement asked of MuJoCo and Pinocchio over the cycle [rad]; see the test.
CROSS_TOL = 1e-7


# ------------------------------------------------------------------ helpers


def _mj_joint_names(m) -> list[str]:
    return [mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_JOINT, j) for j in range(m.njnt)]


def _set_mj_state(m, d, dm: DeltaModel, q: np.ndarray, v: np.ndarray) -> None:
    """Joint by joint, by name: MuJoCo's qpos/qvel from a DeltaModel configuration."""
    for j, name in enumerate(_mj_joint_names(m)):
        d.qpos[m.jnt_qposadr[j]] = q[dm.q_index(name)]
        d.qvel[m.jnt_dofadr[j]] = v[dm.q_index(name)]


def _site_residual(m, d) -> float:
    """Largest distance [m] between the rod tips and their platform balls (site poses)."""
    worst = 0.0
    for rod_tip, ball in NAMES.closures:
        a = d.site_xpos[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, rod_tip)]
        b = d.site_xpos[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, ball)]
        worst = max(worst, float(np.linalg.norm(a - b)))
    return worst


def _connect_residual(m, d) -> float:
    """Largest distance [m] between the two anchors of each <connect>, from the body poses."""
    worst = 0.0
    for k in range(m.neq):
        b1, b2 = m.eq_obj1id[k], m.eq_obj2id[k]
        p1 = d.xpos[b1] + d.xmat[b1].reshape(3, 3) @ m.eq_data[k, 0:3]
        p2 = d.xpos[b2] + d.xmat[b2].reshape(3, 3) @ m.eq_data[k, 3:6]
        worst = max(worst, float(np.linalg.norm(p1 - p2)))
    return worst


def _symmetric(mass: np.ndarray) -> np.ndarray:
    return np.triu(mass) + np.triu(mass, 1).T


def _random_states(dm: DeltaModel, n: int, seed: int) -> list[tuple[np.ndarray, np.ndarray]]:
    """Closed states: actuated angles from the IK of random workspace points, assembled,
    with random motor velocities carried to the passive joints by the closures."""
    rng = np.random.default_rng(seed)
    points = kin.sample_workspace(n, seed=seed, params=dm.params)
    out = []
    for x in points:
        q_act = kin.inverse_kinematics(x, dm.params)
        q = dm.assemble(q_act)
        v = dm.assemble_velocity(q, rng.normal(0.0, 1.5, 3))
        out.append((q, v))
    return out


@pytest.fixture(scope="module")
def delta() -> DeltaModel:
    return DeltaModel.load()


@pytest.fixture(scope="module")
def mj_model():
    return mujoco.MjModel.from_xml_path(str(model_files()["mjcf"]))


# ------------------------------------------------------------------ the file


@pytest.fixture(autouse=True)
def _mujoco_log_out_of_the_tree(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """MuJoCo appends warnings to MUJOCO_LOG.TXT in the working directory: keep it in tmp."""
    monkeypatch.chdir(tmp_path)


def test_checked_in_mjcf_is_what_the_generator_writes() -> None:
    shipped = model_files()["mjcf"].read_text(encoding="utf-8")
    assert shipped == mjcf_string(), (
        "urdf/delta.xml is stale: regenerate it with `delta-pin urdf` (or write_mjcf)"
    )


def test_write_mjcf_is_atomic_and_reports_errors(tmp_path: Path) -> None:
    out = write_mjcf(tmp_path / "sub" / "delta.xml", OTHER)
    assert out == tmp_path / "sub" / "delta.xml"
    assert out.read_text(encoding="utf-8") == mjcf_string(OTHER)
    assert [p.name for p in out.parent.iterdir()] == ["delta.xml"]  # no temporary left
    blocker = tmp_path / "file"
    blocker.write_text("x")
    with pytest.raises(ModelFileError):
        write_mjcf(blocker / "delta.xml")


def test_one_root_body_and_no_massless_moving_body(mj_model) -> None:
    root = ET.fromstring(mjcf_string())
    world = root.find("worldbody")
    assert world is not None
    assert [b.get("name") for b in world.findall("body")] == [NAMES.base]
    m = mj_model
    for b in range(1, m.nbody):
        if m.body_dofnum[b] > 0:
            assert m.body_mass[b] > 0.0, mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_BODY, b)
            assert (m.body_inertia[b] > 0.0).all()
    # Geometry is drawing only: no contacts, no mass from geoms.
    assert (m.geom_contype == 0).all() and (m.geom_conaffinity == 0).all()
    assert m.opt.disableflags & int(mujoco.mjtDisableBit.mjDSBL_CONTACT)
    assert set(m.geom_type) <= {
        int(mujoco.mjtGeom.mjGEOM_BOX),
        int(mujoco.mjtGeom.mjGEOM_CYLINDER),
        int(mujoco.mjtGeom.mjGEOM_SPHERE),
    }


@pytest.mark.parametrize("params", [P, OTHER], ids=["paper", "other"])
def test_mujoco_reads_the_urdf_robot(params: DeltaParameters, tmp_path: Path) -> None:
    m = mujoco.MjModel.from_xml_path(str(write_mjcf(tmp_path / "delta.xml", params)))
    assert _mj_joint_names(m) == URDF_JOINTS
    assert m.nq == m.nv == 21 and m.neq == 6 and m.nu == 3
    assert (m.eq_type == int(mujoco.mjtEq.mjEQ_CONNECT)).all()
    expected_mass = 3 * params.m_a + 3 * params.m_fa + params.m_p
    assert abs(m.body_mass.sum() - expected_mass) < 1e-12
    armature = np.zeros(m.nv)
    for motor in NAMES.motors:
        armature[m.jnt_dofadr[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, motor)]] = (
            params.I_act
        )
    np.testing.assert_allclose(m.dof_armature, armature, rtol=0, atol=1e-18)
    np.testing.assert_allclose(m.opt.gravity, [0.0, 0.0, -params.g], atol=1e-15)
    assert m.opt.timestep == DEFAULT_TIMESTEP
    assert m.opt.integrator == int(mujoco.mjtIntegrator.mjINT_RK4)
    np.testing.assert_allclose(m.eq_solref, np.tile(DEFAULT_SOLREF, (6, 1)))
    np.testing.assert_allclose(m.eq_solimp, np.tile(DEFAULT_SOLIMP, (6, 1)))
    # The zero configuration (the file's pose) is closed, and it is the URDF's.
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    assert _site_residual(m, d) < 1e-13 and _connect_residual(m, d) < 1e-13
    dm = DeltaModel.load(params)
    pin.framesForwardKinematics(dm.model, dm.data, np.zeros(dm.model.nq))
    for rod_tip, ball in NAMES.closures:
        for frame in (rod_tip, ball):
            site = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, frame)
            ref = dm.data.oMf[dm.model.getFrameId(frame)].translation
            assert np.abs(d.site_xpos[site] - ref).max() < 1e-13


def mujoco_against_the_urdf(dm: DeltaModel, m) -> dict[str, float]:
    """MuJoCo's M(q) (armature included) and bias c(q, v) + g(q) against Pinocchio's on the
    URDF at 8 closed states, joint by joint (by name): the largest |difference| [SI], and
    MuJoCo's closure residual [m] there."""
    d = mujoco.MjData(m)
    names = _mj_joint_names(m)
    idx = np.array([dm.q_index(n) for n in names])
    assert (m.jnt_dofadr == np.arange(m.nv)).all()
    data = dm.model.createData()
    worst = {"mass_matrix_kg_m2": 0.0, "bias_N_m": 0.0, "closure_residual_m": 0.0}
    for q, v in _random_states(dm, 8, seed=7):
        _set_mj_state(m, d, dm, q, v)
        mujoco.mj_forward(m, d)
        mass = full_mass_matrix(m, d)
        ref = _symmetric(pin.crba(dm.model, data, q))[np.ix_(idx, idx)]
        worst["mass_matrix_kg_m2"] = max(
            worst["mass_matrix_kg_m2"], float(np.abs(mass - ref).max())
        )
        bias = pin.rnea(dm.model, data, q, v, np.zeros(dm.model.nv))[idx]
        worst["bias_N_m"] = max(worst["bias_N_m"], float(np.abs(d.qfrc_bias - bias).max()))
        worst["closure_residual_m"] = max(worst["closure_residual_m"], _site_residual(m, d))
    return worst


def test_mujoco_mass_matrix_and_bias_match_the_urdf(delta: DeltaModel, mj_model) -> None:
    """MuJoCo's M(q) (armature included) and bias c(q, v) + g(q) against Pinocchio's on
    the URDF, at closed states, joint by joint (by name)."""
    worst = mujoco_against_the_urdf(delta, mj_model)
    assert worst["mass_matrix_kg_m2"] < DYNAMICS_TOL, worst
    assert worst["bias_N_m"] < DYNAMICS_TOL, worst
    assert worst["closure_residual_m"] < 1e-12  # assembled by the URDF model, closed in MuJoCo


# -------------------------------------------------------- Pinocchio on the MJCF


def test_coordinate_names_expand_pinocchio_composites() -> None:
    model, constraints, names = load_pinocchio()
    assert sorted(names) == sorted(URDF_JOINTS)
    composites = [model.names[j] for j in range(1, model.njoints) if model.joints[j].nq > 1]
    assert "Composite_platform_x" in composites and len(composites) == 7
    assert len(constraints) == 6
    # Names recovered from the file text match the ones from the path.
    assert pinocchio_coordinate_names(model, mjcf_string()) == names


def test_load_pinocchio_errors(tmp_path: Path) -> None:
    with pytest.raises(ModelFileError):
        load_pinocchio(tmp_path / "missing.xml")
    bad = tmp_path / "bad.xml"
    bad.write_text("<mujoco><worldbody><body name='b'>")  # truncated
    with pytest.raises(ModelFileError, match="not a readable MJCF"):
        load_pinocchio(bad)
    bad.write_text("<mujoco>" + "<a>" * 5000 + "</a>" * 5000 + "</mujoco>")
    with pytest.raises(ModelFileError, match="nested deeper"):  # Pinocchio's parser crashes
        load_pinocchio(bad)


@pytest.mark.parametrize(
    ("params", "legacy"),
    [(P, True), (P, False), (OTHER, True)],
    ids=["paper-legacy", "paper-point-anchor", "other-legacy"],
)
def pinocchio_mjcf_against_the_urdf(params: DeltaParameters, legacy: bool) -> dict[str, float]:
    """Pinocchio's MJCF model against the URDF + YAML model at 6 closed states: the largest
    |difference| [SI] of the total mass, M(q), c(q, v) + g(q), g(q), the motors'
    constrained accelerations and every joint's."""
    dm = DeltaModel.load(params)
    model, constraints, names = load_pinocchio(params=params, legacy=legacy)
    assert sorted(names) == sorted(URDF_JOINTS)
    idx = np.array([dm.q_index(n) for n in names])  # MJCF coordinate k is URDF's idx[k]
    np.testing.assert_allclose(model.armature, dm.model.armature[idx], rtol=0, atol=1e-18)
    # The armature is in the MJCF reading's mass matrix (and matters at this tolerance).
    assert (model.armature[[names.index(j) for j in dm.motor_joints]] == params.I_act).all()
    worst = {"total_mass_kg": abs(pin.computeTotalMass(model) - pin.computeTotalMass(dm.model))}
    data_u, data_m = dm.model.createData(), model.createData()
    cons_u = dm.constraint_models
    datas_u = dm.create_constraint_datas()
    datas_m = pin.StdVec_RigidConstraintData()
    for cm in constraints:
        datas_m.append(cm.createData())
    pin.initConstraintDynamics(dm.model, data_u, cons_u, datas_u)
    pin.initConstraintDynamics(model, data_m, constraints, datas_m)
    rng = np.random.default_rng(11)
    zero = np.zeros(model.nv)
    motors = [names.index(j) for j in dm.motor_joints]

    def keep(key: str, value: np.ndarray) -> None:
        worst[key] = max(worst.get(key, 0.0), float(np.abs(value).max()))

    for q, v in _random_states(dm, 6, seed=3):
        qm, vm = q[idx], v[idx]
        m_u = _symmetric(pin.crba(dm.model, data_u, q))[np.ix_(idx, idx)]
        keep("mass_matrix_kg_m2", _symmetric(pin.crba(model, data_m, qm)) - m_u)
        nle_u = pin.rnea(dm.model, data_u, q, v, zero)[idx]
        keep("bias_N_m", pin.rnea(model, data_m, qm, vm, zero) - nle_u)
        g_u = pin.computeGeneralizedGravity(dm.model, data_u, q)[idx]
        keep("gravity_N_m", pin.computeGeneralizedGravity(model, data_m, qm) - g_u)
        tau = np.zeros(model.nv)
        tau[dm.motor_v] = rng.normal(0.0, 3.0, 3)
        settings = pin.ProximalSettings(1e-12, 1e-10, 100)
        a_u = pin.constraintDynamics(dm.model, data_u, q, v, tau, cons_u, datas_u, settings).copy()
        a_m = pin.constraintDynamics(
            model, data_m, qm, vm, tau[idx], constraints, datas_m, settings
        ).copy()
        keep("motor_accelerations_rad_s2", a_m[motors] - a_u[dm.motor_v])
        keep("joint_accelerations_rad_s2_m_s2", a_m - a_u[idx])
    return worst


@pytest.mark.parametrize(
    ("params", "legacy"),
    [(P, True), (P, False), (OTHER, True)],
    ids=["paper-legacy", "paper-point-anchor", "other-legacy"],
)
def test_pinocchio_mjcf_has_the_urdf_dynamics(params: DeltaParameters, legacy: bool) -> None:
    """Total mass, M(q), c(q, v) + g(q), g(q) and the constrained forward dynamics of
    Pinocchio's MJCF model against the URDF + YAML model, to 1e-9 (measured ~1e-12)."""
    worst = pinocchio_mjcf_against_the_urdf(params, legacy)
    assert worst.pop("total_mass_kg") < 1e-12
    assert worst.pop("joint_accelerations_rad_s2_m_s2") < 1e-8  # every joint, platform included
    assert max(worst.values()) < DYNAMICS_TOL, worst


# ------------------------------------------------------------ MuJoCo simulates it


def test_mujoco_falls_freely_without_warnings() -> None:
    """Zero torque for 1 s (RK4, dt = 1e-4 s, stiff connects, set explicitly): the robot
    falls onto its arm stops (q_max), MuJoCo reports nothing, and the closures hold to
    1e-7 m (measured 8e-9 m; the arms reach 10 rad/s before they hit their stops)."""
    m = mujoco.MjModel.from_xml_path(str(model_files()["mjcf"]))
    m.opt.timestep = 1e-4
    m.opt.integrator = int(mujoco.mjtIntegrator.mjINT_RK4)
    m.eq_solref[:] = CYCLE_SOLREF
    m.eq_solimp[:] = CYCLE_SOLIMP
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    z_start = float(d.xpos[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "platform")][2])
    steps = round(1.0 / m.opt.timestep)
    worst = 0.0
    for k in range(steps):
        mujoco.mj_step(m, d)
        if k % 10 == 0:
            worst = max(worst, _connect_residual(m, d), _site_residual(m, d))
    assert abs(d.time - 1.0) < 1e-9
    assert all(w.number == 0 for w in d.warning), [w.number for w in d.warning]
    assert np.isfinite(d.qpos).all() and np.isfinite(d.qvel).all()
    assert worst < 1e-7, worst
    z_end = float(d.xpos[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "platform")][2])
    assert z_end < z_start - 0.3  # it did fall
    motors = [
        m.jnt_qposadr[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, j)] for j in NAMES.motors
    ]
    assert np.abs(d.qpos[motors] - P.q_max).max() < 0.05  # resting on the stops


# ------------------------------------------------------ cross-check with Pinocchio


def _reference_angles() -> np.ndarray:
    """q_d at every step: the IK of a quintic (rest-to-rest) Cartesian move, then holding."""
    t = np.arange(round(CYCLE_T / CYCLE_DT)) * CYCLE_DT
    s = np.clip(t / 1.5, 0.0, 1.0)
    s = s**3 * (10.0 - 15.0 * s + 6.0 * s * s)
    return kin.inverse_kinematics(PICK + s[:, None] * (PLACE - PICK))


def _run_pd(plant, q_d: np.ndarray) -> np.ndarray:
    """Motor angles (steps + 1, 3) [rad] under tau = Kp (q_d - q) - Kd dq, held each step."""
    plant.reset(q_d[0])
    out = np.empty((len(q_d) + 1, 3))
    out[0] = plant.actuated_position()
    for k, qd in enumerate(q_d):
        plant.step(KP * (qd - plant.actuated_position()) - KD * plant.actuated_velocity())
        out[k + 1] = plant.actuated_position()
    return out


def cross_check(q_d: np.ndarray, matched_gains: bool = True) -> dict[str, object]:
    """MuJoCo (soft connects at the cross-check's settings) and FullPlant (Baumgarte gains
    MuJoCo's, or the plant's defaults), RK4 at 0.1 ms both, PD-held along ``q_d``: the motor
    angles of both, the wall times, MuJoCo's warnings and closure residual."""
    from delta_pin.dynamics import FullPlant

    mjp = MujocoPlant(dt=CYCLE_DT, integrator="RK4", solref=CYCLE_SOLREF, solimp=CYCLE_SOLIMP)
    t0 = time.perf_counter()
    q_mj = _run_pd(mjp, q_d)
    t_mj = time.perf_counter() - t0
    gains = {"baumgarte": mjp.closure_baumgarte()} if matched_gains else {}
    full = FullPlant(dt=CYCLE_DT, integrator="rk4", **gains)
    t0 = time.perf_counter()
    q_pin = _run_pd(full, q_d)
    t_pin = time.perf_counter() - t0
    return {
        "q_d": q_d,
        "mujoco": q_mj,
        "pinocchio": q_pin,
        "plant": mjp,
        "times": (t_mj, t_pin),
        "warnings": mjp.warnings(),
        "residual": float(np.abs(mjp.closure_residual()).max()),
        "error_rad": float(np.abs(q_mj - q_pin).max()),
    }


@pytest.fixture(scope="module")
def cycle_runs() -> dict[str, object]:
    return cross_check(_reference_angles())


def test_mujoco_follows_pinocchio_on_a_pd_pick_and_place(cycle_runs) -> None:
    """MuJoCo (soft connects, RK4, dt = 1e-4 s) against Pinocchio's FullPlant (rigid
    closures, RK4, same dt, Baumgarte gains equal to MuJoCo's reference dynamics) under
    the same PD torques, computed from each simulator's own state.

    Tolerance 1e-7 rad (the brief asked for 1e-5). What remains between the two is
    numerical, not physical: both integrate the same ODE with the same step and the same
    held torques; MuJoCo's impedance d = 0.9999 lets the closures yield by a fraction
    1 - d of the constraint acceleration, which its reference dynamics
    (tc = 2e-4 s) turn into a closure error of ~1e-10 m, i.e. ~1e-10 rad at the joints;
    Pinocchio's proximal mu = 1e-10 adds a relative 1e-10. Measured: 2e-10 rad with
    matched Baumgarte gains, 3e-9 rad with the plant's default ones. The PD is stiff
    (Kp = 1045 N m/rad), so a modelling slip shows at the joints only as
    (torque error) / Kp: a 1 % heavier platform moves them by 4e-6 rad, under 1e-5 rad;
    1e-7 rad keeps that visible (see the next test) with a margin of 600 over what is
    measured. With MuJoCo's default softness (solref 0.02 1, solimp 0.9 0.95) the gap
    is 1e-4 rad.
    """
    err = np.abs(cycle_runs["mujoco"] - cycle_runs["pinocchio"]).max()
    assert err < CROSS_TOL, err
    assert cycle_runs["warnings"] == {}
    assert cycle_runs["residual"] < 1e-9
    # The motion happened, and the PD tracked it (gravity sag ~1e-3 rad).
    q = cycle_runs["pinocchio"]
    assert np.abs(q[-1] - q[0]).max() > 0.1
    assert np.abs(q[1:] - cycle_runs["q_d"]).max() < 0.05
    t_mj, t_pin = cycle_runs["times"]
    print(
        f"cycle: max |q_mj - q_pin| = {err:.2e} rad; MuJoCo {t_mj:.2f} s, Pinocchio {t_pin:.2f} s"
    )


def test_the_cross_check_sees_a_one_percent_mass_error(cycle_runs) -> None:
    """The same MuJoCo run with the platform 1 % heavier leaves the tolerance: the
    cross-check does detect modelling errors of that size."""
    from delta_pin.dynamics import Payload

    mjp = cycle_runs["plant"]
    mjp.set_payload(Payload(0.01 * P.m_p))
    try:
        q_mj = _run_pd(mjp, cycle_runs["q_d"][:8000])
    finally:
        mjp.set_payload(None)
    err = np.abs(q_mj - cycle_runs["pinocchio"][:8001]).max()
    assert err > 10 * CROSS_TOL, err


# ------------------------------------------------------------------ MujocoPlant


def test_plant_reset_sets_the_assembled_configuration_by_name(delta: DeltaModel) -> None:
    plant = MujocoPlant()
    q_act, dq_act = np.array([0.2, 0.45, -0.1]), np.array([0.5, -1.0, 0.3])
    plant.reset(q_act, dq_act, time=1.5)
    assert plant.time == 1.5
    np.testing.assert_allclose(plant.q, delta.assemble(q_act), rtol=0, atol=1e-15)
    np.testing.assert_allclose(
        plant.v, delta.assemble_velocity(delta.assemble(q_act), dq_act), rtol=0, atol=1e-12
    )
    np.testing.assert_allclose(plant.actuated_position(), q_act, atol=1e-15)
    np.testing.assert_allclose(plant.actuated_velocity(), dq_act, atol=1e-12)
    np.testing.assert_allclose(plant.platform_position(), kin.forward_kinematics(q_act), atol=1e-12)
    assert np.abs(plant.closure_residual()).max() < 1e-13
    qm, dqm = plant.measure()
    np.testing.assert_allclose(qm, q_act, atol=1e-15)
    plant.step(np.zeros(3))
    assert abs(plant.time - 1.5 - plant.dt) < 1e-12


def test_plant_settings_and_closure_gains() -> None:
    plant = MujocoPlant(dt=2e-4, integrator="euler", solref=(1e-3, 0.5), solimp=DEFAULT_SOLIMP)
    m = plant.mj_model
    assert m.opt.timestep == 2e-4 and m.opt.integrator == int(mujoco.mjtIntegrator.mjINT_EULER)
    np.testing.assert_allclose(m.eq_solref, np.tile((1e-3, 0.5), (6, 1)))
    kp, kd = plant.closure_baumgarte()
    assert kp == pytest.approx(1.0 / (1e-3 * 0.5) ** 2) and kd == pytest.approx(2.0 / 1e-3)
    # refsafe: a time constant under two steps is raised to two steps.
    kp, kd = MujocoPlant(dt=1e-3, solref=(1e-4, 1.0)).closure_baumgarte()
    assert kd == pytest.approx(2.0 / 2e-3)
    kp, kd = MujocoPlant(solref=(-4e6, -4e3)).closure_baumgarte()
    assert kp == pytest.approx(4e6) and kd == pytest.approx(4e3)


def test_plant_payload_changes_the_mass_matrix_like_fullplant() -> None:
    from delta_pin.dynamics import FullPlant, Payload

    payload = Payload.box(1.0, (0.1, 0.08, 0.05), (0.01, -0.02, -0.03))
    plant, full = MujocoPlant(), FullPlant()
    plant.set_payload(payload)
    full.set_payload(payload)
    q_act = np.array([0.3, 0.1, 0.5])
    plant.reset(q_act)
    q = full.delta.assemble(q_act)
    mass = full_mass_matrix(plant.mj_model, plant.mj_data)
    idx = [full.delta.q_index(n) for n in _mj_joint_names(plant.mj_model)]
    ref = _symmetric(pin.crba(full.model, full.data, q))[np.ix_(idx, idx)]
    assert np.abs(mass - ref).max() < DYNAMICS_TOL
    plant.set_payload(None)
    assert plant.mj_model.body_mass.sum() == pytest.approx(1.9, abs=1e-12)


def test_plant_rejects_bad_input_and_reports_divergence(tmp_path: Path) -> None:
    plant = MujocoPlant()
    with pytest.raises(InvalidInputError):
        plant.step([1.0, 2.0])
    with pytest.raises(InvalidInputError):
        plant.step([np.nan, 0.0, 0.0])
    with pytest.raises(InvalidParameterError):
        MujocoPlant(dt=0.0)
    with pytest.raises(InvalidParameterError):
        MujocoPlant(integrator="leapfrog")
    with pytest.raises(InvalidParameterError):
        MujocoPlant(solimp=(0.9, 1.2, 0.001, 0.5, 2))
    with pytest.raises(ModelFileError):
        MujocoPlant(tmp_path / "missing.xml")
    bad = tmp_path / "bad.xml"
    bad.write_text("<mujoco><worldbody><body><joint type='ball'/></body></worldbody></mujoco>")
    with pytest.raises(ModelFileError):
        MujocoPlant(bad)
    with pytest.raises(SimulationDivergedError):
        for _ in range(100):
            plant.step([1e30, -1e30, 1e30])


def test_plant_without_mujoco_names_the_install(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setitem(sys.modules, "mujoco", None)
    with pytest.raises(OptionalDependencyError, match="delta-pin\\[mujoco\\]"):
        MujocoPlant()


@pytest.mark.slow
def test_mujoco_follows_pinocchio_over_the_whole_default_cycle() -> None:
    """The same cross-check over the whole 9.8 s pick-and-place cycle of the paper's
    scenario 1 (all its moves and rests), PD-held, RK4 at 0.1 ms on both sides."""
    from delta_pin.trajectory.cycle import default_cycle

    q_d = default_cycle().precompute(CYCLE_DT).q
    runs = cross_check(q_d)
    q_pin = runs["pinocchio"]
    assert isinstance(q_pin, np.ndarray)
    assert runs["error_rad"] < CROSS_TOL  # type: ignore[operator]
    assert runs["warnings"] == {}
    # it followed the whole cycle: a lag during the moves (the PD has no velocity
    # feed-forward), the gravity sag of about 1.4e-3 rad at the end
    assert np.abs(q_pin[1:] - q_d).max() < 0.15
    assert np.abs(q_pin[-1] - q_d[-1]).max() < 3e-3


def test_a_swing_into_the_stop_fails_alike_in_mujoco_and_pinocchio() -> None:
    """The arms fall from rest past q_max: both plants raise JointLimitError at the same
    step on the same motor; with joint_range="free" (no limit anywhere) they agree beyond."""
    from delta_pin.dynamics import FullPlant
    from delta_pin.errors import JointLimitError

    q0 = [0.3, 0.0, -0.2]
    hits = []
    for joint_range in ("error", "free"):
        mjp = MujocoPlant(dt=1e-3, solref=(-4e6, -4e3), joint_range=joint_range)
        full = FullPlant(dt=1e-3, baumgarte=mjp.closure_baumgarte(), joint_range=joint_range)
        if joint_range == "error":
            for plant in (mjp, full):
                plant.reset(q0)
                with pytest.raises(JointLimitError) as info:
                    for _ in range(2000):
                        plant.step(np.zeros(3))
                hits.append(info.value)
                with pytest.raises(SimulationDivergedError):
                    plant.actuated_position()
            a, b = hits
            assert a.time == pytest.approx(b.time, abs=1e-9) and a.joint == b.joint
            assert a.angle == pytest.approx(b.angle, abs=1e-5)
        else:
            mjp.reset(q0)
            full.reset(q0)
            for _ in range(round(hits[0].time / 1e-3) + 100):  # 0.1 s past the stop
                mjp.step(np.zeros(3))
                full.step(np.zeros(3))
            assert mjp.actuated_position().max() > mjp.params.q_max + 0.1
            gap = np.abs(mjp.actuated_position() - full.actuated_position()).max()
            # soft closures at dt = 1 ms drift apart by ~2e-3 rad over this fall; with
            # MuJoCo's passive joints' limits left on the two were 0.5 rad apart here
            assert gap < 1e-2


def test_mujoco_plant_refuses_a_bare_number_as_payload() -> None:
    with pytest.raises(InvalidParameterError, match="Payload"):
        MujocoPlant().set_payload(1.0)  # type: ignore[arg-type]
