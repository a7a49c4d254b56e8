"""Cost of the plants, as ratios measured in one run.

- FullPlant.step (dynamics + integration) over a bare ``pin.constraintDynamics`` call on
  the same model and state, for each integrator (midpoint makes two calls a step and
  RK4 four, so the ratio is also given per call);
- SimplifiedPlant.step over bare ``PaperModel.forward_floats`` calls (its dynamics on Python
  floats), as many as the scheme makes, interleaved in the same way;
- PaperModel.forward_dynamics per call;
- wall time of a 10 s run at 1 kHz (PD-held, RK4) on each plant.

Run: python benchmarks/bench_plant.py
"""

from __future__ import annotations

import time
import timeit

import numpy as np
import pinocchio as pin

from delta_pin import kinematics as kin
from delta_pin.dynamics import FullPlant, SimplifiedPlant
from delta_pin.dynamics.paper_model import PaperModel


def best(fn, number: int, repeat: int = 7) -> float:
    return min(timeit.repeat(fn, number=number, repeat=repeat)) / number


def measure(integrator: str, q_act: np.ndarray, tau: np.ndarray) -> None:
    # the shipped defaults, divergence checks included
    plant = FullPlant(integrator=integrator)  # type: ignore[arg-type]
    plant.reset(q_act)
    m, d = plant.model, plant.data
    q, v = plant.q.copy(), plant.v.copy()
    tau_full = np.zeros(m.nv)
    tau_full[plant.delta.motor_v] = tau
    cms, cds, prox = plant.constraint_models, plant.constraint_datas, plant.proximal
    t_bare, t_step = float("inf"), float("inf")
    for _ in range(7):  # interleaved, so both see the same machine noise
        t_bare = min(
            t_bare,
            best(lambda: pin.constraintDynamics(m, d, q, v, tau_full, cms, cds, prox), 2000, 1),
        )  # noqa: B023, E501
        t_step = min(t_step, best(lambda: plant.step(tau), 2000, 1))  # noqa: B023
    n = plant.integ.evaluations_per_step
    print(
        f"  {integrator:14s} bare {t_bare * 1e6:6.1f} us  step {t_step * 1e6:6.1f} us  "
        f"ratio {t_step / t_bare:5.2f}  per dynamics call {t_step / (n * t_bare):5.2f}"
    )


def measure_simplified(integrator: str, q_act: np.ndarray, tau: np.ndarray) -> None:
    plant = SimplifiedPlant(integrator=integrator)  # type: ignore[arg-type]
    plant.reset(q_act)
    n = {"semi-implicit": 1, "midpoint": 2, "rk4": 4}[integrator]
    forward, m_t = plant.model.forward_floats, plant._m_t
    q, dq, t = plant.q.tolist(), plant.dq.tolist(), tau.tolist()

    def bare() -> None:
        for _ in range(n):
            forward(q, dq, t, m_t)

    t_bare, t_step = float("inf"), float("inf")
    for _ in range(30):  # interleaved, so both see the same machine noise
        t_bare = min(t_bare, best(bare, 200, 1))
        t_step = min(t_step, best(lambda: plant.step(tau), 200, 1))
    print(
        f"  {integrator:14s} {n} bare calls {t_bare * 1e6:6.1f} us  step {t_step * 1e6:6.1f} us  "
        f"ratio {t_step / t_bare:5.3f}"
    )


def main() -> None:
    q_act = kin.inverse_kinematics([0.05, 0.02, -0.65])
    tau = PaperModel().gravity(q_act)
    print("FullPlant step cost against a bare pin.constraintDynamics call (same model, state):")
    for integrator in ("semi-implicit", "midpoint", "rk4"):
        measure(integrator, q_act, tau)
    print("SimplifiedPlant step cost against its bare PaperModel.forward_floats calls:")
    for integrator in ("semi-implicit", "midpoint", "rk4"):
        measure_simplified(integrator, q_act, tau)
    pm = PaperModel()
    dq = np.array([0.3, -0.2, 0.1])
    t_fd = best(lambda: pm.forward_dynamics(q_act, dq, tau), 3000)
    print(f"PaperModel.forward_dynamics: {t_fd * 1e6:.1f} us/call")
    for name, plant in (("simplified", SimplifiedPlant()), ("full (distributed)", FullPlant())):
        plant.reset(q_act)
        start = time.perf_counter()
        for _ in range(10_000):
            qm, dqm = plant.measure()
            plant.step(1045.0 * (q_act - qm) - 63.0 * dqm + tau)
        print(f"10 s at 1 kHz, RK4, PD-held, {name}: {time.perf_counter() - start:.2f} s wall")


if __name__ == "__main__":
    main()
