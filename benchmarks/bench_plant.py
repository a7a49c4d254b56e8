"""Cost of the plants, as ratios measured in one run.

- FullPlant.step (dynamics + integration) over a bare ``pin.constraintDynamics`` call on
  the same model and state, for each integrator (midpoint makes two calls a step and
  RK4 four, so the ratio is also given per call);
- SimplifiedPlant.step over its bare ``PaperModel.forward_floats`` calls (its dynamics on
  Python floats), as many as the scheme makes;
- PaperModel.forward_dynamics per call;
- wall time of a 10 s run at 1 kHz (PD-held, RK4) on each plant.

Step and bare calls are timed in short chunks, interleaved, and the best chunk of each
counts: on a shared machine most long chunks are interrupted, short ones often are not.

Run: python benchmarks/bench_plant.py [--json PATH]

``--json PATH`` also writes the figures (docs/results/bench_plant.json is the file the
dynamics page's cost table is written from, by scripts/tables.py).
"""

from __future__ import annotations

import argparse
import sys
import time
import timeit
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pinocchio as pin

from delta_pin import kinematics as kin
from delta_pin.dynamics import FullPlant, SimplifiedPlant
from delta_pin.dynamics.paper_model import PaperModel

EVALUATIONS = {"semi-implicit": 1, "midpoint": 2, "rk4": 4}


def best(fn: Callable[[], object], number: int, repeat: int = 7) -> float:
    return min(timeit.repeat(fn, number=number, repeat=repeat)) / number


def paired(
    a: Callable[[], object], b: Callable[[], object], chunk: int, rounds: int = 300
) -> tuple[float, float]:
    """Best time per call [s] of a and of b, over ``rounds`` interleaved chunks of ``chunk``."""
    clock = time.perf_counter
    out = [float("inf"), float("inf")]
    for k in range(rounds):
        for i in (k % 2, 1 - k % 2):
            fn = (a, b)[i]
            t0 = clock()
            for _ in range(chunk):
                fn()
            out[i] = min(out[i], (clock() - t0) / chunk)
    return out[0], out[1]


def measure(integrator: str, q_act: np.ndarray, tau: np.ndarray) -> dict[str, float]:
    # the shipped defaults, divergence checks included
    plant = FullPlant(integrator=integrator)  # type: ignore[arg-type]
    plant.reset(q_act)
    m, d = plant.model, plant.data
    q, v = plant.q.copy(), plant.v.copy()
    tau_full = np.zeros(m.nv)
    tau_full[plant.delta.motor_v] = tau
    cms, cds, prox = plant.constraint_models, plant.constraint_datas, plant.proximal
    t_bare, t_step = paired(
        lambda: pin.constraintDynamics(m, d, q, v, tau_full, cms, cds, prox),
        lambda: plant.step(tau),
        5,
    )
    n = EVALUATIONS[integrator]
    print(
        f"  {integrator:14s} bare {t_bare * 1e6:6.1f} us  step {t_step * 1e6:6.1f} us  "
        f"ratio {t_step / t_bare:5.2f}  per dynamics call {t_step / (n * t_bare):5.2f}"
    )
    return {
        "dynamics_calls_a_step": n,
        "bare_call_us": round(t_bare * 1e6, 3),
        "step_us": round(t_step * 1e6, 3),
        "step_over_bare_call": round(t_step / t_bare, 4),
        "step_over_its_bare_calls": round(t_step / (n * t_bare), 4),
    }


def measure_simplified(integrator: str, q_act: np.ndarray, tau: np.ndarray) -> dict[str, float]:
    plant = SimplifiedPlant(integrator=integrator)  # type: ignore[arg-type]
    plant.reset(q_act)
    n = EVALUATIONS[integrator]
    forward, m_t = plant.paper_model.forward_floats, plant._m_t
    q, dq, t = plant.q.tolist(), plant.dq.tolist(), tau.tolist()

    def bare() -> None:
        for _ in range(n):
            forward(q, dq, t, m_t)

    t_bare, t_step = paired(bare, lambda: plant.step(tau), 10)
    print(
        f"  {integrator:14s} {n} bare calls {t_bare * 1e6:6.1f} us  step {t_step * 1e6:6.1f} us  "
        f"ratio {t_step / t_bare:5.3f}"
    )
    return {
        "dynamics_calls_a_step": n,
        "bare_calls_us": round(t_bare * 1e6, 3),
        "step_us": round(t_step * 1e6, 3),
        "step_over_its_bare_calls": round(t_step / t_bare, 4),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--json", type=Path, metavar="PATH", help="write the figures here too")
    args = parser.parse_args()
    q_act = kin.inverse_kinematics([0.05, 0.02, -0.65])
    tau = PaperModel().gravity(q_act)
    print("FullPlant step cost against a bare pin.constraintDynamics call (same model, state):")
    full = {integrator: measure(integrator, q_act, tau) for integrator in EVALUATIONS}
    print("SimplifiedPlant step cost against its bare PaperModel.forward_floats calls:")
    simplified = {i: measure_simplified(i, q_act, tau) for i in EVALUATIONS}
    pm = PaperModel()
    dq = np.array([0.3, -0.2, 0.1])
    t_fd = best(lambda: pm.forward_dynamics(q_act, dq, tau), 3000)
    print(f"PaperModel.forward_dynamics: {t_fd * 1e6:.1f} us/call")
    runs = {}
    for name, plant in (("simplified", SimplifiedPlant()), ("full", FullPlant())):
        plant.reset(q_act)
        start = time.perf_counter()
        for _ in range(10_000):
            qm, dqm = plant.measure()
            plant.step(1045.0 * (q_act - qm) - 63.0 * dqm + tau)
        runs[name] = round(time.perf_counter() - start, 3)
        print(f"10 s at 1 kHz, RK4, PD-held, {name}: {runs[name]:.2f} s wall")
    if args.json:
        sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "scripts"))
        from results_file import write_results

        figures = {
            "full_plant": full,
            "simplified_plant": simplified,
            "paper_model_forward_dynamics_us": round(t_fd * 1e6, 3),
            "run_10_s_1_kHz_rk4_pd_held_wall_s": runs,
        }
        write_results(args.json, figures)


if __name__ == "__main__":
    main()
