"""The full plant's compiled step (delta_pin.dynamics.stages, built by numba) equals the
numpy schemes to the last bit, for each scheme, on states along a run and on random ones; its
status names a non-finite state and a motor angle out of range; the plain-Python twins equal
their builds."""

from __future__ import annotations

import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from delta_pin.dynamics import FullPlant, stages
from delta_pin.dynamics.schemes import INTEGRATORS
from delta_pin.errors import JointLimitError, SimulationDivergedError
from delta_pin.jit import compile_module

pytest.importorskip("numba")

ROOT = Path(__file__).resolve().parents[2]


def _states(plant: FullPlant, n: int, seed: int) -> list[tuple[np.ndarray, np.ndarray]]:
    """Closed states near the workspace's centre with random motor velocities."""
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(n):
        q = plant.delta.assemble(rng.uniform(-0.2, 0.6, 3))
        out.append((q, plant.delta.assemble_velocity(q, rng.normal(0.0, 2.0, 3))))
    return out


@pytest.mark.parametrize("name", INTEGRATORS)
def test_the_compiled_step_is_the_numpy_scheme_to_the_last_bit(name: str) -> None:
    plant = FullPlant(dt=1e-3, integrator=name)
    integ, iq = plant.integ, plant.delta.motor_q.astype(np.int64)
    assert integ.euclidean
    rng = np.random.default_rng(3)
    for q, v in _states(plant, 20, 1):
        tau = np.zeros(plant.model.nv)
        tau[plant.delta.motor_v] = rng.normal(0.0, 20.0, 3)
        q_ref, v_ref = integ.step(q, v, tau)
        q_new, v_new, status = integ.step_held(q, v, tau, iq, -math.inf, math.inf)
        assert status == stages.FINITE_OK
        assert np.array_equal(q_new, q_ref) and np.array_equal(v_new, v_ref)
        assert q_new is not q and v_new is not v


def test_a_run_of_the_plant_is_the_one_of_the_numpy_schemes() -> None:
    """FullPlant.step (compiled) against the same steps through integ.step (numpy)."""
    plant = FullPlant(dt=1e-3, integrator="rk4")
    plant.reset([0.1, 0.2, 0.3])
    q, v = plant.q.copy(), plant.v.copy()
    tau_full = np.zeros(plant.model.nv)
    for k in range(200):
        tau = np.array([5.0 * math.sin(0.05 * k), -3.0, 2.0])
        plant.step(tau)
        tau_full[plant.delta.motor_v] = tau
        q, v = plant.integ.step(q, v, tau_full)
        assert np.array_equal(plant.q, q) and np.array_equal(plant.v, v)
    assert plant.steps == 200 and plant.time == sum([1e-3] * 200)


def test_the_twins_equal_their_builds_and_the_status_says_why() -> None:
    built = compile_module(stages, stages.KERNELS)
    rng = np.random.default_rng(7)
    q, v, w, a = (rng.normal(0.0, 1.0, 21) for _ in range(4))
    iq = np.array([0, 5, 9], dtype=np.int64)
    outs = [np.empty(21) for _ in range(4)]
    stages.stage(q, v, w, a, 0.5e-3, outs[0], outs[1])
    built.stage(q, v, w, a, 0.5e-3, outs[2], outs[3])
    assert np.array_equal(outs[0], outs[2]) and np.array_equal(outs[1], outs[3])
    args = (q, v, w, a, rng.normal(0.0, 1.0, 21), rng.normal(0.0, 1.0, 21), 1e-3)
    assert stages.end_rk4(*args, outs[0], outs[1], iq, -10.0, 10.0) == stages.FINITE_OK
    assert built.end_rk4(*args, outs[2], outs[3], iq, -10.0, 10.0) == stages.FINITE_OK
    assert np.array_equal(outs[0], outs[2]) and np.array_equal(outs[1], outs[3])
    for f in (stages.state_status, built.state_status):
        assert f(q, v, iq, -10.0, 10.0) == stages.FINITE_OK
        assert f(q, v, iq, -10.0, q[5] - 1e-9) == stages.OUT_OF_RANGE
        bad = v.copy()
        bad[20] = np.nan
        assert f(q, bad, iq, -10.0, q[5] - 1e-9) == stages.NOT_FINITE  # before the range


def test_the_compiled_step_raises_the_plants_errors() -> None:
    plant = FullPlant(dt=1e-3, integrator="midpoint")
    plant.reset([0.0, 0.0, 0.0])
    with pytest.raises(JointLimitError):
        for _ in range(2000):
            plant.step([2000.0, 0.0, 0.0])  # drives motor 0 out of its range
    with pytest.raises(JointLimitError):
        plant.measure()  # the broken state is kept
    plant.reset([0.0, 0.0, 0.0])
    plant.v = plant.v * np.nan
    with pytest.raises(SimulationDivergedError, match="not finite"):
        plant.step([0.0, 0.0, 0.0])


@pytest.mark.parametrize("name", INTEGRATORS)
def test_the_simplified_plants_compiled_step_is_its_python_scheme(name: str) -> None:
    """SimplifiedPlant.step with the batch engine's compiled plant_step against its own
    scheme on Python floats, with a payload change, a torque limit and friction."""
    from delta_pin.dynamics import Friction, Payload, SimplifiedPlant
    from delta_pin.dynamics.schemes import FLOATS3, SCHEMES
    from delta_pin.sim.compiled import compile_simplified

    for kw in ({}, {"torque_limit": 4.0, "friction": Friction(viscous=0.2, coulomb=0.1)}):
        plant = SimplifiedPlant(dt=1e-3, integrator=name, joint_range="free", **kw)  # type: ignore[arg-type]
        compile_simplified(plant)
        plant.reset([0.1, 0.2, 0.3])
        q, dq = plant.q.tolist(), plant.dq.tolist()
        for k in range(300):
            if k == 100:
                plant.set_payload(Payload(mass=1.0))
            tau = 200.0 * (np.array([0.1, 0.2, 0.3]) - plant.q) - 5.0 * plant.dq + math.sin(k)
            plant.step(tau)
            held = np.clip(tau, -4.0, 4.0) if "torque_limit" in kw else tau
            q, dq = SCHEMES[name](q, dq, 1e-3, plant._acceleration(held), FLOATS3)
            assert plant.q.tolist() == q and plant.dq.tolist() == dq
            assert np.array_equal(plant.last_tau, held)


@pytest.mark.slow
def test_the_first_compile_is_announced_once_and_a_cached_run_is_silent(tmp_path: Path) -> None:
    from delta_pin.jit import COMPILE_MESSAGE

    code = (
        "import numpy as np\n"
        "from delta_pin.dynamics import FullPlant\n"
        "p = FullPlant(dt=1e-3, integrator='midpoint'); p.reset([0.1, 0.2, 0.3])\n"
        "p.step([1.0, 2.0, 3.0])\n"
        "print(p.q.tolist())\n"
    )
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path), "PYTHONPATH": str(ROOT)}

    def run() -> subprocess.CompletedProcess[str]:
        return subprocess.run(
            [sys.executable, "-c", code], capture_output=True, text=True, env=env, cwd=ROOT,
            check=True,
        )  # fmt: skip

    first, second = run(), run()
    assert first.stderr.count(COMPILE_MESSAGE) == 1, first.stderr
    assert COMPILE_MESSAGE not in second.stderr, second.stderr
    assert first.stdout == second.stdout
