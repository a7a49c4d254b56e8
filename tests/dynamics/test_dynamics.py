"""Two dynamics, one truth: PaperModel against the full constrained plant."""

from __future__ import annotations

import numpy as np
import pytest

from delta_pin import kinematics as kin
from delta_pin.dynamics import Encoder, Friction, FullPlant, Payload, SimplifiedPlant
from delta_pin.dynamics.paper_model import PaperModel
from delta_pin.errors import (
    ClosureViolationError,
    InvalidInputError,
    InvalidParameterError,
    SimulationDivergedError,
)
from delta_pin.trajectory.cycle import default_cycle

PM = PaperModel()


@pytest.fixture(scope="module")
def lumped() -> FullPlant:
    return FullPlant(mass_model="lumped")


@pytest.fixture(scope="module")
def distributed() -> FullPlant:
    return FullPlant()


@pytest.fixture(scope="module")
def states() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    rng = np.random.default_rng(1214)
    q = kin.inverse_kinematics(kin.sample_workspace(1000, seed=1214))
    return q, rng.normal(0.0, 1.5, q.shape), rng.normal(0.0, 10.0, q.shape)


def _rel(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.abs(a - b).max() / np.abs(b).max())


def test_lumped_plant_inverse_dynamics_equals_the_paper_model(
    lumped: FullPlant, states: tuple[np.ndarray, np.ndarray, np.ndarray]
) -> None:
    q, dq, ddq = states
    tau_paper = PM.inverse_dynamics(q, dq, ddq)
    worst = max(
        _rel(lumped.inverse_dynamics(q[k], dq[k], ddq[k])[0], tau_paper[k]) for k in range(len(q))
    )
    assert worst <= 1e-6


def test_lumped_plant_forward_dynamics_equals_the_paper_model(
    lumped: FullPlant, states: tuple[np.ndarray, np.ndarray, np.ndarray]
) -> None:
    q, dq, ddq = states
    tau = PM.inverse_dynamics(q, dq, ddq)
    worst = max(_rel(lumped.forward_dynamics(q[k], dq[k], tau[k]), ddq[k]) for k in range(len(q)))
    assert worst <= 1e-6
    # and the paper model's own forward dynamics inverts its inverse dynamics
    assert _rel(PM.forward_dynamics(q, dq, tau), ddq) <= 1e-9


def test_lumped_plant_along_the_pick_and_place_path(lumped: FullPlant) -> None:
    ref = default_cycle().precompute(0.02)
    worst = 0.0
    for q, dq, ddq in zip(ref.q, ref.dq, ref.ddq, strict=True):
        tau = lumped.inverse_dynamics(q, dq, ddq)[0]
        worst = max(worst, _rel(tau, PM.inverse_dynamics(q, dq, ddq)))
        # accelerations vanish during rests: relative to the path's largest acceleration
        error = np.abs(lumped.forward_dynamics(q, dq, tau) - ddq).max() / np.abs(ref.ddq).max()
        worst = max(worst, float(error))
    assert worst <= 1e-6


def test_statics_lumped_holding_torque_is_the_paper_gravity(
    lumped: FullPlant, states: tuple[np.ndarray, np.ndarray, np.ndarray]
) -> None:
    q = states[0][:200]
    worst = max(_rel(lumped.reduced_gravity(qq), PM.gravity(qq)) for qq in q)
    assert worst <= 1e-9


def test_distributed_plant_differs_from_the_paper_in_inertia_only(
    distributed: FullPlant, states: tuple[np.ndarray, np.ndarray, np.ndarray]
) -> None:
    """The rods' centres of mass are midway between elbow and ball, so their weight splits
    half-half exactly as the paper assumes: gravity agrees; their rotational inertia and the
    velocity-squared terms do not."""
    q, dq, ddq = states
    g_diff = max(_rel(distributed.reduced_gravity(qq), PM.gravity(qq)) for qq in q[:100])
    assert g_diff <= 1e-9
    m_diff = max(_rel(distributed.reduced_mass_matrix(qq), PM.mass_matrix(qq)) for qq in q[:100])
    assert 0.10 < m_diff < 0.25  # docs/dynamics.md's 13 to 21 %
    tau_diff = max(
        _rel(
            distributed.inverse_dynamics(q[k], dq[k], ddq[k])[0],
            PM.inverse_dynamics(q[k], dq[k], ddq[k]),
        )
        for k in range(100)
    )
    assert tau_diff > 1e-3


def test_payload_adds_to_the_platform_mass(lumped: FullPlant) -> None:
    plant = FullPlant(mass_model="lumped")
    plant.set_payload(Payload(1.0))
    for q in kin.inverse_kinematics(kin.sample_workspace(20, seed=5)):
        assert _rel(plant.reduced_gravity(q), PM.gravity(q, payload=1.0)) <= 1e-9
    plant.set_payload(None)
    q = kin.inverse_kinematics([0.0, 0.0, -0.6])
    assert _rel(plant.reduced_gravity(q), PM.gravity(q)) <= 1e-9


@pytest.mark.parametrize(("coordinates", "tolerance"), [("tree", 1e-6), ("motors", 1e-7)])
def test_energy_is_conserved_under_a_spring(coordinates: str, tolerance: float) -> None:
    """tau = -K (q - q0): kinetic + gravity + spring energy is constant (RK4, dt = 1 ms,
    the spring evaluated at every stage), in either coordinates, to ``tolerance`` of the
    largest kinetic energy (each the bound its own test had; both reach about 5e-10)."""
    plant = FullPlant(dt=1e-3, coordinates=coordinates)  # type: ignore[arg-type]
    q0 = kin.inverse_kinematics([0.0, 0.0, -0.65])
    plant.reset(q0 + np.array([0.15, -0.1, 0.05]))
    stiffness = 20.0

    def energy() -> tuple[float, float]:
        kinetic, gravity = plant.energy()
        spring = 0.5 * stiffness * float(np.sum((plant.actuated_position() - q0) ** 2))
        return kinetic + gravity + spring, kinetic

    e0, _ = energy()
    deviation, kinetic_max = 0.0, 0.0
    for k in range(2000):
        plant.step_feedback(lambda q, dq: -stiffness * (q - q0))
        if k % 10 == 0:
            e, kinetic = energy()
            deviation, kinetic_max = max(deviation, abs(e - e0)), max(kinetic_max, kinetic)
    assert kinetic_max > 0.1  # it really oscillates
    assert deviation / kinetic_max <= tolerance


def test_friction_dissipates(distributed: FullPlant) -> None:
    plant = FullPlant(friction=Friction(viscous=0.05, coulomb=0.02))
    q0 = kin.inverse_kinematics([0.0, 0.0, -0.65])
    plant.reset(q0 + 0.1)
    stiffness = 20.0

    def energy() -> float:
        kinetic, gravity = plant.energy()
        return (
            kinetic
            + gravity
            + 0.5 * stiffness * float(np.sum((plant.actuated_position() - q0) ** 2))
        )

    values = []
    for _ in range(10):
        for _ in range(50):
            plant.step_feedback(lambda q, dq: -stiffness * (q - q0))
        values.append(energy())
    assert all(b < a for a, b in zip(values, values[1:], strict=False))


def closure_drift(plant: FullPlant, seconds: float = 60.0, moving: bool = True) -> float:
    """The largest closure residual [m] (every 100 steps) of ``plant`` PD-held along a
    Lissajous motion about (0, 0, -0.65) (or holding still there, ``moving=False``) for
    ``seconds``, a 1 kg box put on and taken off every 2.5 s; scripts/agreements.py writes
    these to docs/results/agreements.json, which docs/dynamics.md's table is written from."""
    x0 = np.array([0.0, 0.0, -0.65])
    t = np.arange(round(seconds / plant.dt)) * plant.dt
    wave = np.stack(
        [0.15 * np.sin(np.pi * t), 0.1 * np.sin(0.6 * np.pi * t), 0.05 * np.sin(1.4 * np.pi * t)], 1
    )
    q_d = kin.inverse_kinematics(x0 + (wave if moving else 0.0 * wave))
    plant.reset(q_d[0])
    box = Payload.box(1.0, (0.06, 0.06, 0.06), (0.0, 0.0, -0.035))
    every = round(2.5 / plant.dt)
    drift = 0.0
    for k in range(len(t)):
        if k % every == 0:
            plant.set_payload(box if (k // every) % 2 else None)
        plant.step(
            1045.0 * (q_d[k] - plant.q[plant.delta.motor_q]) - 63.0 * plant.v[plant.delta.motor_v]
        )
        if k % 100 == 0:
            drift = max(drift, plant.closure_residual())
    return drift


@pytest.mark.slow
def test_closure_drift_over_60_s_with_payload_changes() -> None:
    plant = FullPlant(dt=1e-3)
    assert closure_drift(plant) <= 1e-9
    # the tree still agrees with the closed-form kinematics at the end
    np.testing.assert_allclose(
        plant.platform_position(), kin.forward_kinematics(plant.actuated_position()), atol=1e-9
    )


@pytest.mark.parametrize("coordinates", ["tree", "motors"])
def test_convergence_order_of_the_full_plant(coordinates: str) -> None:
    q0 = kin.inverse_kinematics([0.05, 0.0, -0.65])

    def run(dt: float, integrator: str) -> np.ndarray:
        plant = FullPlant(dt=dt, integrator=integrator, coordinates=coordinates)  # type: ignore[arg-type]
        plant.reset(q0)
        for _ in range(round(0.2 / dt)):
            plant.step_feedback(lambda q, dq: -30.0 * (q - q0 - 0.1) - 0.5 * dq)
        return plant.actuated_position()

    reference = run(1.25e-4, "rk4")
    for integrator, expected in (("rk4", 4.0), ("midpoint", 2.0), ("semi-implicit", 1.0)):
        errors = [np.abs(run(dt, integrator) - reference).max() for dt in (4e-3, 2e-3, 1e-3)]
        orders = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
        assert orders.min() > expected - 0.5, (integrator, errors, orders)


def test_convergence_order_of_the_simplified_plant() -> None:
    """The simplified plant steps Python floats through the same schemes as the full plant."""
    q0 = kin.inverse_kinematics([0.05, 0.0, -0.65])
    tau = PM.gravity(q0) + np.array([0.5, -0.3, 0.2])

    def run(dt: float, integrator: str) -> np.ndarray:
        plant = SimplifiedPlant(dt=dt, integrator=integrator)  # type: ignore[arg-type]
        plant.reset(q0, [0.3, -0.2, 0.1])
        for _ in range(round(0.2 / dt)):
            plant.step(tau)
        return plant.actuated_position()

    reference = run(1.25e-4, "rk4")
    for integrator, expected in (("rk4", 4.0), ("midpoint", 2.0), ("semi-implicit", 1.0)):
        errors = [np.abs(run(dt, integrator) - reference).max() for dt in (4e-3, 2e-3, 1e-3)]
        orders = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
        assert orders.min() > expected - 0.3, (integrator, errors, orders)


def test_simplified_plant_rk4_is_the_textbook_scheme() -> None:
    """Against RK4 written here on numpy arrays and the model's public forward dynamics."""
    q, dq = kin.inverse_kinematics([0.02, -0.03, -0.66]), np.array([0.4, -0.1, 0.2])
    tau, dt = PM.gravity(q) + np.array([1.0, -0.5, 0.3]), 1e-3
    plant = SimplifiedPlant(dt=dt)
    plant.reset(q, dq)

    def f(qq: np.ndarray, vv: np.ndarray) -> np.ndarray:
        return PM.forward_dynamics(qq, vv, tau)

    for _ in range(100):
        plant.step(tau)
        k1q, k1v = dq, f(q, dq)
        k2q, k2v = dq + dt / 2 * k1v, f(q + dt / 2 * k1q, dq + dt / 2 * k1v)
        k3q, k3v = dq + dt / 2 * k2v, f(q + dt / 2 * k2q, dq + dt / 2 * k2v)
        k4q, k4v = dq + dt * k3v, f(q + dt * k3q, dq + dt * k3v)
        q = q + dt / 6 * (k1q + 2 * k2q + 2 * k3q + k4q)
        dq = dq + dt / 6 * (k1v + 2 * k2v + 2 * k3v + k4v)
    np.testing.assert_allclose(plant.actuated_position(), q, rtol=0, atol=1e-14)
    np.testing.assert_allclose(plant.actuated_velocity(), dq, rtol=0, atol=1e-12)


def test_friction_torque_is_its_law() -> None:
    fr = Friction(viscous=(0.1, 0.2, 0.3), coulomb=(0.05, 0.0, 0.02), smoothing=0.05)
    rng = np.random.default_rng(7)
    for dq in rng.normal(0.0, 1.0, (50, 3)):
        expected = -np.array([0.1, 0.2, 0.3]) * dq - np.array([0.05, 0.0, 0.02]) * np.tanh(
            dq / 0.05
        )
        np.testing.assert_allclose(fr.torque(dq.tolist()), expected, rtol=1e-15, atol=1e-17)
        assert float(np.dot(fr.torque(dq.tolist()), dq)) <= 0.0  # it only dissipates
    assert Friction(viscous=0.1).torque([1.0, 1.0, 1.0]) == [-0.1, -0.1, -0.1]  # one for three
    assert not Friction().active and Friction(passive_viscous=0.1).active


def test_both_plants_apply_the_friction_law() -> None:
    """With friction, each plant accelerates as without it under tau + Friction.torque(dq)."""
    fr = Friction(viscous=(0.1, 0.2, 0.3), coulomb=0.05, smoothing=0.05)
    q, dq = kin.inverse_kinematics([0.02, -0.03, -0.66]), np.array([0.4, -0.1, 0.2])
    tau = PM.gravity(q)
    effective = tau + np.array(fr.torque(dq.tolist()))
    rough, smooth = FullPlant(friction=fr), FullPlant()
    np.testing.assert_allclose(
        rough.forward_dynamics(q, dq, tau), smooth.forward_dynamics(q, dq, effective), atol=1e-12
    )
    # semi-implicit Euler evaluates the acceleration once, at (q, dq): the same step
    a, b = (SimplifiedPlant(friction=f, integrator="semi-implicit") for f in (fr, None))
    a.reset(q, dq)
    b.reset(q, dq)
    a.step(tau)
    b.step(effective)
    np.testing.assert_allclose(a.actuated_velocity(), b.actuated_velocity(), rtol=0, atol=1e-15)


def test_simplified_plant_integrates_the_paper_model() -> None:
    plant = SimplifiedPlant(dt=1e-3)
    q0 = kin.inverse_kinematics([0.0, 0.0, -0.65])
    plant.reset(q0)
    hold = PM.gravity(q0)
    for _ in range(200):
        plant.step(hold)
    assert np.abs(plant.actuated_position() - q0).max() < 1e-12
    plant.set_payload(Payload(1.0))
    for _ in range(50):
        plant.step(hold)
    assert plant.actuated_position()[0] > q0[0]  # the payload pulls the arms down


def test_bad_input_raises_typed_errors(distributed: FullPlant) -> None:
    plant = FullPlant()
    plant.reset(kin.inverse_kinematics([0.0, 0.0, -0.6]))
    for bad in ([np.nan, 0.0, 0.0], [np.inf, 0.0, 0.0], [0.0, 0.0]):
        with pytest.raises(InvalidInputError) as info:
            plant.step(bad)
        assert "tau" in str(info.value)
    for dt in (0.0, -1e-3, float("nan")):
        with pytest.raises(InvalidParameterError) as pinfo:
            FullPlant(dt=dt)
        assert pinfo.value.name == "dt"
        with pytest.raises(InvalidParameterError):
            SimplifiedPlant(dt=dt)
    with pytest.raises(InvalidParameterError) as pinfo:
        Payload(-1.0)
    assert "payload.mass" in str(pinfo.value)
    for bad_payload in (
        lambda: Payload(2e4),  # above MAX_PAYLOAD_MASS
        lambda: Payload(1.0, com=(0.0, 0.0, 150.0)),  # beyond MAX_PAYLOAD_LEVER
        lambda: Payload(1.0, com=(80.0, 80.0, 0.0)),  # each coordinate inside, the lever not
        lambda: Payload(1.0, inertia=((1e9, 0, 0), (0, 1e9, 0), (0, 0, 1e9))),
    ):
        with pytest.raises(InvalidParameterError, match="payload"):
            bad_payload()
    assert Payload(1e4, com=(0.0, 0.0, 99.0)).mass == 1e4  # the bounds themselves are valid
    with pytest.raises(InvalidParameterError):
        PM.gravity(np.zeros(3), payload=-0.5)
    q = plant.q.copy()
    q[plant.delta.q_index("platform_z")] += 1e-3
    with pytest.raises(ClosureViolationError):
        plant.set_state(q, np.zeros(21))
    v = plant.delta.assemble_velocity(plant.q, [0.1, 0.0, 0.0])
    v[plant.delta.q_index("platform_x")] += 0.1
    with pytest.raises(ClosureViolationError):
        plant.set_state(plant.q, v)
    with pytest.raises(InvalidParameterError):
        FullPlant(integrator="euler")  # type: ignore[arg-type]


def test_a_diverging_run_reports_time_and_state() -> None:
    plant = FullPlant(check_every=1)
    plant.reset(kin.inverse_kinematics([0.0, 0.0, -0.6]))
    with pytest.raises(SimulationDivergedError) as info:
        for _ in range(2000):
            plant.step([1e7, -1e7, 1e7])
    err = info.value
    assert err.time > 0.0
    assert err.q.shape == (21,) and err.v.shape == (21,)
    assert "t=" in str(err)


def test_torque_limit_and_encoder() -> None:
    plant = FullPlant(torque_limit=2.0, encoder=Encoder(resolution=1e-3, noise=1e-4, seed=3))
    plant.reset(kin.inverse_kinematics([0.0, 0.0, -0.6]))
    plant.step([10.0, -10.0, 1.0])
    np.testing.assert_array_equal(plant.last_tau, [2.0, -2.0, 1.0])
    qm, _ = plant.measure()
    assert np.allclose(np.round(qm / 1e-3) * 1e-3, qm, atol=1e-15)
    plant.reset(kin.inverse_kinematics([0.0, 0.0, -0.6]))
    first = plant.measure()[0]
    plant.reset(kin.inverse_kinematics([0.0, 0.0, -0.6]))
    np.testing.assert_array_equal(plant.measure()[0], first)  # seeded: repeatable


@pytest.mark.parametrize("integrator", ["rk4", "midpoint", "semi-implicit"])
def test_held_torque_equals_a_constant_torque_law(integrator: str) -> None:
    """The plant's hot path (a held torque, direct dynamics calls) and a torque law
    evaluated at every stage are the same mathematics for a constant torque."""
    q0 = kin.inverse_kinematics([0.05, -0.02, -0.66])
    tau = PM.gravity(q0) + np.array([0.3, -0.2, 0.1])
    lean = FullPlant(integrator=integrator)  # type: ignore[arg-type]
    generic = FullPlant(integrator=integrator)  # type: ignore[arg-type]
    lean.reset(q0, [0.2, 0.1, -0.3])
    generic.reset(q0, [0.2, 0.1, -0.3])
    for _ in range(50):
        lean.step(tau)
        generic.step_feedback(lambda q, dq: tau)
    np.testing.assert_allclose(lean.q, generic.q, rtol=0, atol=1e-13)
    np.testing.assert_allclose(lean.v, generic.v, rtol=0, atol=1e-11)


_BAD_CONSTRUCTIONS = {
    "friction.viscous": lambda: Friction(viscous="a"),
    "friction.passive_viscous": lambda: Friction(passive_viscous="x"),
    "friction.coulomb": lambda: Friction(coulomb=(0.1, -0.1, 0.0)),
    "friction.smoothing": lambda: Friction(smoothing=0.0),
    "payload.com": lambda: Payload(1.0, com=(0.0, 0.0)),  # type: ignore[arg-type]
    "payload.inertia": lambda: Payload(1.0, inertia=((1, 0, 0), (0, -1, 0), (0, 0, 1))),
    "integrator": lambda: SimplifiedPlant(integrator="euler"),  # type: ignore[arg-type]
    "projection_every": lambda: FullPlant(projection_every=-1),
    "encoder.noise": lambda: Encoder(noise="x"),
    "torque_limit": lambda: FullPlant(torque_limit="x"),
    "proximal": lambda: FullPlant(proximal=(1, 2)),
    "baumgarte": lambda: FullPlant(baumgarte=(1,)),
    "divergence_residual": lambda: FullPlant(divergence_residual="x"),
    "payload": lambda: PM.gravity(np.zeros(3), payload="x"),
}


@pytest.mark.parametrize("name", sorted(_BAD_CONSTRUCTIONS))
def test_bad_settings_raise_typed_errors_naming_them(name: str) -> None:
    with pytest.raises(InvalidParameterError) as info:
        _BAD_CONSTRUCTIONS[name]()
    assert info.value.name == name


@pytest.mark.parametrize(
    ("call", "name"),
    [
        (lambda: SimplifiedPlant().reset([0.3] * 3, [1.0, 2.0]), "dq_act"),
        (lambda: SimplifiedPlant().reset([0.3] * 3, [np.nan, 0.0, 0.0]), "dq_act"),
        (lambda: FullPlant().inverse_dynamics([0.3] * 3, [0.0] * 3, [np.nan, 0.0, 0.0]), "ddq_act"),
        (lambda: FullPlant().inverse_dynamics([0.3] * 3, [0.0] * 3, [0.0, 0.0]), "ddq_act"),
        (lambda: FullPlant().reset([3.0, 3.0, 3.0]), "q_act"),  # beyond the arms' range
        (lambda: FullPlant().reset([-1.2] * 3), "q_act"),
        (lambda: SimplifiedPlant().reset([3.0, 3.0, 3.0]), "q_act"),
    ],
)
def test_bad_states_raise_typed_errors_naming_them(call, name: str) -> None:  # type: ignore[no-untyped-def]
    with pytest.raises(InvalidInputError) as info:
        call()
    assert info.value.name == name
