"""The batch engine against the single-case path, case by case: the same angles (to 1e-9 rad
on the full plant, whose single-case path integrates the 21-coordinate tree with its
constraint solver), the same recorded torques and terms, the same metrics, the same
divergences at the same instant, and the cases it cannot batch run on the single path."""

from __future__ import annotations

from dataclasses import replace
from typing import Any

import numpy as np
import pytest

from delta_pin.batch.engine import BATCH, SINGLE, run_batch, unbatchable
from delta_pin.errors import InvalidParameterError, JointLimitError, SimulationDivergedError
from delta_pin.sim.building import build_run
from delta_pin.sim.config import RunConfig
from delta_pin.sim.runner import run_closed_loop

pytest.importorskip("numba")

#: The full plant's angles at the default speed: the batch integrates the exact closed
#: loop's three motor angles, the single path the 21 coordinates of the tree with Baumgarte
#: drift correction (the difference shrinks with the plant step, not with the solver's
#: accuracy: measured in docs/batch.md), so they agree to this [rad]; a cycle sped up s
#: times has s^2 the accelerations, and the bound is scaled by s^2.
ANGLE_TOL = 1e-9
#: The full plant in motor coordinates (``plant_options={"coordinates": "motors"}``):
#: Pinocchio's constrained dynamics on the batch's scheme, so the two differ only by the
#: rounding of the dynamics (the closed form against Pinocchio, about 1e-15 a call): the
#: angles to this [rad] (measured 0 to 1.1e-16 over 0.6 s), the metrics to
#: MOTORS_METRICS relative (measured 0 to 2.3e-13).
MOTORS_ANGLE_TOL, MOTORS_METRICS = 1e-12, 1e-9


def motors(config: RunConfig) -> RunConfig:
    """``config`` with the full plant in motor coordinates."""
    return replace(config, plant_options={"coordinates": "motors"})


def single(config: RunConfig) -> tuple[Any, BaseException | None]:
    parts = build_run(config)
    try:
        res = run_closed_loop(
            parts.plant, parts.controller, parts.trajectory, parts.scenario, parts.control_dt,
            duration=parts.duration, max_error=parts.max_error,
        )  # fmt: skip
    except SimulationDivergedError as exc:
        return exc.partial, exc
    return res, None


def compare(config: RunConfig, got: Any, ref: Any) -> None:
    tol = ANGLE_TOL * config.speed_scale**2
    assert len(got) == len(ref), config
    assert np.abs(got.q_true - ref.q_true).max() < tol, config
    assert np.abs(got.q - ref.q).max() < tol + 2 * (config.encoder_resolution_rad or 0)
    assert np.abs(got.tau - ref.tau).max() < 1e4 * tol, config  # Kp = 1045 N m/rad
    assert np.abs(got.x - ref.x).max() < tol, config
    for name, arr in ref.terms.items():
        assert np.abs(got.terms[name] - arr).max() < 1e4 * tol, (config, name)
    assert (got.payload == ref.payload).all()
    m, r = got.metrics, ref.metrics
    assert m.rmse_joint_deg == pytest.approx(r.rmse_joint_deg, rel=1e-6, abs=1e-12)
    assert m.rmse_cartesian_cm == pytest.approx(r.rmse_cartesian_cm, rel=1e-6, abs=1e-12)


def metric_values(m: Any) -> np.ndarray:
    values = [m.rmse_cartesian_cm, m.rmse_joint_deg, m.max_cartesian_error_cm,
              *m.max_joint_error_deg, *m.torque_rms, *m.torque_max]  # fmt: skip
    for r in m.steady_state:
        values += [r.joint_error_deg, r.cartesian_error_cm]
    return np.array(values)


def same_metrics(got: Any, ref: Any, rel: float, floor: float = 1e-12) -> None:
    """Each metric to ``rel`` relative or ``floor`` absolute [deg, cm, N m] (a rest a
    stopped run does not reach is NaN in both)."""
    a, b = metric_values(got.metrics), metric_values(ref.metrics)
    assert (np.isnan(a) == np.isnan(b)).all()
    a, b = a[~np.isnan(b)], b[~np.isnan(b)]
    assert (np.abs(a - b) <= rel * np.abs(b) + floor).all(), np.abs(a - b) / np.abs(b)


def compare_motors(config: RunConfig, got: Any, ref: Any) -> None:
    """The batch against the single path in motor coordinates: the same run to rounding."""
    tol = MOTORS_ANGLE_TOL * config.speed_scale**2
    assert len(got) == len(ref), config
    assert np.abs(got.q_true - ref.q_true).max() < tol, config
    assert np.abs(got.q - ref.q).max() < tol, config
    assert np.abs(got.tau - ref.tau).max() < 1e4 * tol, config
    assert np.abs(got.x - ref.x).max() < tol, config
    for name, arr in ref.terms.items():
        assert np.abs(got.terms[name] - arr).max() < 1e4 * tol, (config, name)
    same_metrics(got, ref, MOTORS_METRICS)


FAST = [
    RunConfig(plant="full", controller="pd", duration_s=0.6),
    RunConfig(plant="full", controller="pid", scenario=2, payload_schedule="always",
              duration_s=0.6),
    RunConfig(plant="full", controller="pd-bsnn", scenario=2, payload_mass_kg=1.7,
              payload_schedule="random", payload_seed=3, speed_scale=4.0),
    RunConfig(plant="full", controller="pd-bsnn", controller_options={"order": 1,
              "training": "feedback"}, torque_limit_Nm=2.5, duration_s=0.6),
    RunConfig(plant="full", controller="pd-bsnn", controller_options={"order": 4,
              "input_scale": 30.0}, mass_model="lumped", friction_viscous_Nms_rad=0.02,
              friction_coulomb_Nm=0.1, duration_s=0.6),
    RunConfig(plant="full", controller="pd", encoder_bits=14, encoder_noise_rad=1e-5,
              encoder_velocity_noise_rad_s=1e-3, seed=7, control_rate_hz=2000.0,
              duration_s=0.6),
    RunConfig(plant="full", controller="pd-gravity", friction_passive_viscous_Nms_rad=0.05,
              duration_s=0.6),
    RunConfig(plant="full", controller="pd-bsnn", scenario=2, mass_model="lumped",
              friction_passive_viscous_Nms_rad=0.02, friction_viscous_Nms_rad=0.01,
              duration_s=0.6),
]  # fmt: skip


def test_the_batch_runs_each_case_as_the_single_path_does() -> None:
    outcomes = run_batch(FAST)
    for config, outcome in zip(FAST, outcomes, strict=True):
        assert outcome.engine == BATCH and outcome.error is None, (config, outcome.error)
        ref, err = single(config)
        assert err is None
        compare(config, outcome.result, ref)


def test_the_batch_is_the_full_plant_in_motor_coordinates_to_rounding() -> None:
    configs = [motors(c) for c in FAST]
    for config, outcome in zip(configs, run_batch(configs), strict=True):
        assert unbatchable(config) is None
        assert outcome.engine == BATCH and outcome.error is None, (config, outcome.error)
        ref, err = single(config)
        assert err is None
        compare_motors(config, outcome.result, ref)


@pytest.mark.slow
@pytest.mark.parametrize("scenario", [1, 2])
def test_every_batched_controller_over_the_whole_default_cycle(scenario: int) -> None:
    configs = [
        RunConfig(plant="full", controller=c, scenario=scenario, controller_options=o)
        for c, o in [
            ("pd", {}),
            ("pid", {}),
            # order 1 trained on the feedback chatters: the single path's tree drifts off
            # its closures (8.7e-4 m at 1 s) and stops there; in motor coordinates below
            *[("pd-bsnn", {"order": k, "training": t}) for k in (1, 2, 3, 4)
              for t in ("error", "feedback") if (k, t) != (1, "feedback")],
        ]
    ]  # fmt: skip
    for config, outcome in zip(configs, run_batch(configs), strict=True):
        ref, err = single(config)
        assert err is None and outcome.error is None
        compare(config, outcome.result, ref)
        ref, err = single(motors(config))  # the same scheme: the metrics to 1e-9
        assert err is None
        compare_motors(config, outcome.result, ref)
    # the chattering case loses its track at 1.077 s, in both, with the same message
    bsnn1 = {"order": 1, "training": "feedback"}
    chatter = motors(RunConfig(plant="full", controller="pd-bsnn", scenario=scenario,
                               controller_options=bsnn1))  # fmt: skip
    outcome = run_batch([chatter])[0]
    ref, err = single(chatter)
    assert err is not None and str(outcome.error) == str(err) and 1.0 < err.time < 1.2
    compare_motors(chatter, outcome.result, ref)


def test_a_diverging_case_stops_where_the_single_path_does_and_the_others_go_on() -> None:
    configs = [
        RunConfig(plant="full", controller="pd", max_error_rad=1e-4, duration_s=0.6),
        RunConfig(plant="full", controller="pd", controller_options={"kp": 5.0, "kd": 0.1},
                  duration_s=2.0),
        RunConfig(plant="full", controller="pid", duration_s=0.3),
    ]  # fmt: skip
    outcomes = run_batch(configs)
    for config, outcome in zip(configs[:2], outcomes, strict=False):
        ref, err = single(config)
        assert err is not None and outcome.error is not None, config
        assert type(outcome.error) is type(err)
        assert outcome.error.time == pytest.approx(err.time, abs=1e-12)
        assert outcome.result is not None and not outcome.result.complete
        assert len(outcome.result) == len(ref)
        if isinstance(err, JointLimitError):
            assert isinstance(outcome.error, JointLimitError)
            assert outcome.error.joint == err.joint
    assert outcomes[2].error is None and outcomes[2].result.complete


def test_the_coordinates_option_routes_each_case_as_it_asks() -> None:
    """Coordinates "motors" are the loop's own scheme; an explicit "tree" asks for the
    tree's, on the single path; a value that is not a coordinates' name, or the option on
    a plant that has none, is the case's error outcome, the other cases going on."""
    base = RunConfig(plant="full", controller="pd", duration_s=0.1)
    configs = [
        base.replace(plant_options={"coordinates": "tree"}),
        base.replace(plant_options={"coordinates": "joints"}),
        base.replace(plant_options={"coordinates": ["motors"]}),
        base.replace(plant="simplified", plant_options={"coordinates": "motors"}),
        motors(base),
    ]
    outcomes = run_batch(configs)
    assert [o.engine for o in outcomes] == [SINGLE, SINGLE, SINGLE, SINGLE, BATCH]
    tree, joints, listed, simplified, batched = outcomes
    assert tree.error is None and (tree.result.q == single(configs[0])[0].q).all()
    assert tree.result.config["plant"]["coordinates"] == "tree"
    for outcome in (joints, listed, simplified):
        assert isinstance(outcome.error, InvalidParameterError), outcome.error
        assert "coordinates" in str(outcome.error)
    assert batched.error is None
    assert batched.result.config["plant_options"] == {"coordinates": "motors"}


def test_what_cannot_be_batched_runs_on_the_single_path() -> None:
    configs = [
        RunConfig(plant="full", controller="pd", integrator="midpoint", duration_s=0.3),
        RunConfig(plant="full", controller="pd", integrator="semi-implicit", duration_s=0.3),
    ]  # fmt: skip
    for config in configs:
        assert unbatchable(config) is not None
    outcomes = run_batch(configs)
    for config, outcome in zip(configs, outcomes, strict=True):
        assert outcome.engine == SINGLE and outcome.error is None
        ref, _ = single(config)
        assert (outcome.result.q == ref.q).all()


SIMPLIFIED = [
    RunConfig(controller=c, scenario=s, integrator=i, controller_options=o,
              friction_coulomb_Nm=fc, torque_limit_Nm=tl, encoder_bits=b, encoder_noise_rad=nz,
              speed_scale=3.0)
    for c, o in (("pd", {}), ("pid", {}), ("pd-bsnn", {}), ("pd-bsnn", {"order": 2,
                 "training": "feedback"}))
    for s in (1, 2)
    for i in ("rk4", "midpoint", "semi-implicit")
    for fc, tl, b, nz in ((0.0, None, None, 0.0), (0.2, 2.0, 16, 1e-6))
]  # fmt: skip


def test_the_simplified_plant_in_a_batch_is_the_single_path_to_the_bit() -> None:
    """Every batched controller, scheme, scenario, friction, torque limit and encoder on the
    paper's model: the same bits, divergences included (same type, time and message)."""
    for config, outcome in zip(SIMPLIFIED, run_batch(SIMPLIFIED), strict=True):
        assert outcome.engine == BATCH
        ref, err = single(config)
        got = outcome.result
        for name in ("q", "q_true", "dq", "tau", "x", "payload"):
            assert (getattr(got, name) == getattr(ref, name)).all(), (config, name)
        assert all((got.terms[k] == v).all() for k, v in ref.terms.items())
        assert (err is None) == (outcome.error is None), config
        if err is not None:
            assert type(err) is type(outcome.error) and str(err) == str(outcome.error)


def test_a_case_that_cannot_be_built_is_an_outcome_with_its_error() -> None:
    configs = [
        RunConfig(plant="full", controller="pd", control_rate_hz=5.0),
        RunConfig(plant="full", controller="pd", duration_s=0.2),
    ]
    bad, good = run_batch(configs)
    assert isinstance(bad.error, InvalidParameterError) and bad.result is None
    assert good.error is None and good.result.complete


def test_the_payload_s_mass_on_the_stages_is_the_robot_array_s_own() -> None:
    """The engine adds a payload's mass to the three stage masses of the array without it;
    that is robot_array_of's own sum, to the bit."""
    from delta_pin.batch.closed_form import PLATFORM_AT
    from delta_pin.batch.engine import _Cache
    from delta_pin.batch.robot import robot_array_of
    from delta_pin.dynamics import Payload
    from delta_pin.robot import DeltaParameters
    from delta_pin.robot.model import DeltaModel

    cache = _Cache()
    params = DeltaParameters.paper()
    for mass_model in ("distributed", "lumped"):
        model = DeltaModel.load(params, mass_model)  # type: ignore[arg-type]
        for m in np.random.default_rng(0).uniform(0.0, 3.0, 50):
            got = cache.robot(params, mass_model, Payload.box(float(m), (0.06,) * 3, (0, 0, 0)))
            assert got.tobytes() == robot_array_of(model, float(m)).tobytes()
            assert got[PLATFORM_AT] > robot_array_of(model)[PLATFORM_AT]


def test_a_case_that_raises_anything_is_its_outcome_and_the_chunk_goes_on() -> None:
    """An option the single path takes but the batch's cache key could not hash as JSON
    (the knots as a numpy array: a TypeError lost the whole chunk), and a refused one."""
    configs = [
        RunConfig(plant="full", controller="pd-bsnn",
                  controller_options={"knots": np.linspace(-1.5, 1.5, 11)}, duration_s=0.1),
        RunConfig(plant="full", controller="pd-bsnn", controller_options={"knots": [0.0]},
                  duration_s=0.1),
        RunConfig(plant="full", controller="pd", duration_s=0.1),
    ]  # fmt: skip
    first, bad, last = run_batch(configs)
    assert first.error is None and first.result.complete
    assert bad.error is not None and bad.result is None
    assert last.error is None and last.result.complete


def test_the_cycle_of_another_robot_is_that_robot_s() -> None:
    from delta_pin.robot import DeltaParameters
    from delta_pin.sim.building import case_cycle

    other = DeltaParameters.paper().replace(L=0.33)
    for config in (RunConfig(speed_scale=1.5), RunConfig(scenario=2, payload_schedule="always")):
        traj, _ = case_cycle(config, None, other)
        assert traj.params == other
