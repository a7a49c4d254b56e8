"""The full plant in motor coordinates (``coordinates="motors"``): the scheme on the three
motor angles, Pinocchio's constrained dynamics at the closed state of every stage. It stays
closed to rounding, agrees with the tree's 21 coordinates, and refuses what has no meaning
there (its convergence orders and energy: tests/dynamics/test_dynamics.py, both)."""

from __future__ import annotations

import numpy as np
import pytest

from delta_pin import kinematics as kin
from delta_pin.dynamics import Friction, FullPlant, Payload
from delta_pin.dynamics.motor_coordinates import COORDINATES
from delta_pin.dynamics.registry import make_plant, plant_config, plant_entry
from delta_pin.errors import InvalidInputError, InvalidParameterError, SimulationDivergedError
from delta_pin.robot.naming import NAMES
from delta_pin.sim.building import build_run
from delta_pin.sim.config import RunConfig

X0 = np.array([0.0, 0.0, -0.65])


def lissajous(plant: FullPlant, seconds: float) -> tuple[np.ndarray, float, float]:
    """``plant`` PD-held along a Lissajous motion about X0 for ``seconds``, a 1 kg box put on
    half-way: (motor angles (steps, 3) [rad], largest closure residual [m], largest
    closure velocity residual [m/s])."""
    dt = plant.dt
    t = np.arange(round(seconds / dt)) * dt
    wave = np.stack(
        [0.15 * np.sin(np.pi * t), 0.1 * np.sin(0.6 * np.pi * t), 0.05 * np.sin(1.4 * np.pi * t)], 1
    )
    q_d = kin.inverse_kinematics(X0 + wave)
    plant.reset(q_d[0])
    out, residual, rate = [], 0.0, 0.0
    for k in range(len(t)):
        if k == len(t) // 2:
            plant.set_payload(Payload.box(1.0, (0.06, 0.06, 0.06), (0.0, 0.0, -0.035)))
        plant.step(1045.0 * (q_d[k] - plant.actuated_position()) - 63.0 * plant.actuated_velocity())
        out.append(plant.actuated_position())
        if k % 50 == 0:
            residual = max(residual, plant.closure_residual())
            jv = plant.delta.closure_jacobian(plant.q) @ plant.v
            rate = max(rate, float(np.abs(jv).max()))
    return np.array(out), residual, rate


@pytest.mark.parametrize(
    "friction", [None, Friction(viscous=0.05, coulomb=0.02, passive_viscous=0.03)]
)
def test_it_stays_closed_and_agrees_with_the_tree(friction: Friction | None) -> None:
    """Over 1 s with a payload change (and friction on every joint): closed to 1e-15 m and
    1e-14 m/s where the tree, held by Baumgarte, drifts to 1e-11 m; the angles of the two
    agree to 1e-9 rad (measured 1.1e-10 over 2 s)."""
    tree, tree_res, _ = lissajous(FullPlant(friction=friction), 1.0)
    motors, res, rate = lissajous(FullPlant(coordinates="motors", friction=friction), 1.0)
    assert res < 1e-15 and rate < 1e-14
    assert tree_res > 100 * res  # the positive control: the tree's drift is visible
    assert np.abs(tree - motors).max() < 1e-9


def test_a_stage_without_a_closed_state_is_a_divergence_and_the_state_is_kept() -> None:
    """5 N m on motor 1 with no joint range: the arm swings up until the forearms cannot
    meet; the step that finds it raises at its start, every accessor raises after it, and
    a reset brings the plant back."""
    plant = FullPlant(coordinates="motors", joint_range="free")
    plant.reset(np.zeros(3))
    last = plant.actuated_position()
    with pytest.raises(SimulationDivergedError) as info:
        for _ in range(1000):
            plant.step([5.0, 0.0, 0.0])
            last = plant.actuated_position()
            assert plant.closure_residual() < 1e-14
    assert "no closed state" in info.value.reason and "cannot meet" in info.value.reason
    assert last[0] > plant.params.q_max  # it really swung out of the arms' range first
    assert info.value.time == pytest.approx(plant.time)  # the step's start: no step taken
    assert np.array_equal(info.value.q[plant.delta.motor_q], last)  # the step's start
    for get in (plant.actuated_position, plant.closure_residual, plant.energy):
        with pytest.raises(SimulationDivergedError):
            get()
    plant.reset(np.zeros(3))
    assert plant.closure_residual() < 1e-15


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"coordinates": "joints"}, "coordinates"),
        ({"coordinates": "motors", "baumgarte": (100.0, 20.0)}, "baumgarte"),
        ({"coordinates": "motors", "baumgarte": 5}, "baumgarte"),
        ({"coordinates": "motors", "projection_every": 10}, "projection_every"),
    ],
)
def test_what_has_no_meaning_there_is_refused_by_name(kwargs: dict, name: str) -> None:
    with pytest.raises(InvalidParameterError) as info:
        FullPlant(**kwargs)
    assert info.value.name == name
    assert str(kwargs[name]) in str(info.value)


def test_a_state_is_the_closed_state_of_its_motors_or_refused() -> None:
    """set_state takes a closed state only if it is the motor angles' own assembly: the same
    angles with an elbow turned by 2 pi are closed too, but the motor coordinates would
    integrate another state; a valid one is taken as their closed state."""
    plant = FullPlant(coordinates="motors")
    tree = FullPlant()
    qa, dqa = np.array([0.3, 0.4, 0.5]), np.array([0.2, -0.1, 0.3])
    tree.reset(qa, dqa)
    q, v = tree.q.copy(), tree.v.copy()
    plant.set_state(q, v)
    assert np.abs(plant.q - q).max() < 1e-15 and np.abs(plant.v - v).max() < 1e-14
    plant.step(np.zeros(3))
    turned = q.copy()
    turned[plant.delta.q_index(NAMES.elbow(1, "a", 1))] += 2 * np.pi
    tree.set_state(turned, v)  # the tree takes it: closed
    with pytest.raises(InvalidInputError) as info:
        plant.set_state(turned, v)
    assert info.value.name == "q" and "closed state of its motor angles" in str(info.value)
    assert plant.steps == 1  # the refused state left the plant as it was


def test_torque_limit_and_encoder_apply_as_in_the_tree() -> None:
    """The same PD on both, a torque limit that saturates and a noisy quantised encoder
    (same seed): the angles agree to 1e-9 rad over 0.5 s."""
    from delta_pin.dynamics import Encoder

    runs = []
    for coordinates in ("tree", "motors"):
        plant = FullPlant(coordinates=coordinates, torque_limit=2.0,  # type: ignore[arg-type]
                          encoder=Encoder(2 * np.pi / 2**14, noise=1e-5, seed=3))  # fmt: skip
        q0 = kin.inverse_kinematics(X0)
        plant.reset(q0 + 0.05)
        out = []
        for _ in range(500):
            q, dq = plant.measure()
            plant.step(1045.0 * (q0 - q) - 63.0 * dq)
            out.append(plant.actuated_position())
            assert np.abs(plant.last_tau).max() <= 2.0
        runs.append(np.array(out))
    assert np.abs(runs[0] - runs[1]).max() < 1e-9


def test_the_registry_and_the_run_file_know_it() -> None:
    assert "coordinates" in plant_entry("full").options
    assert set(COORDINATES) == {"tree", "motors"}
    plant = make_plant("full", coordinates="motors")
    assert isinstance(plant, FullPlant) and plant.coordinates == "motors"
    assert plant.baumgarte == (0.0, 0.0)
    assert plant_config(plant)["coordinates"] == "motors"
    assert plant_config(make_plant("full"))["coordinates"] == "tree"
    FullPlant(coordinates="motors", baumgarte=(0.0, 0.0))  # the one value that means nothing
    config = RunConfig(plant="full", plant_options={"coordinates": "motors"}, duration_s=0.1)
    built = build_run(config).plant
    assert isinstance(built, FullPlant) and built.coordinates == "motors"
