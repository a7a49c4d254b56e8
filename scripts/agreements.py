"""The agreements the documentation's tables show, computed by the tests' own functions and
written to one results file (scripts/tables.py writes the tables from it).

    python scripts/agreements.py --json docs/results/agreements.json
    python scripts/agreements.py --json docs/results/agreements.json --only kernels

Sections (each a function of a test module, which asserts its thresholds on the same
figures):

- ``inverse_dynamics`` (docs/model.md): tests/dynamics/test_inverse_dynamics.py;
- ``mjcf`` (docs/other-tools.md): tests/robot/test_mjcf.py and examples/mujoco_mjcf.py;
- ``kernels`` (docs/batch.md): tests/batch/test_kernels.py;
- ``closure_drift`` (docs/dynamics.md): tests/dynamics/test_dynamics.py;
- ``cycle_scaling`` (docs/trajectory.md): tests/trajectory/test_default_cycle_scaling.py.

``--only NAME`` recomputes one section and keeps the others of the file as they were.
"""

from __future__ import annotations

import argparse
import json
import runpy
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent
TESTS = ROOT / "tests"


def _test_module(folder: str, name: str) -> Any:
    """A test module, imported as pytest imports it (its folder first on the path)."""
    path = str(TESTS / folder)
    if path not in sys.path:
        sys.path.insert(0, path)
    return __import__(name)


def inverse_dynamics() -> dict[str, Any]:
    t = _test_module("dynamics", "test_inverse_dynamics")
    from delta_pin import DeltaModel

    dm, states = DeltaModel.load(), t.workspace_states()
    follow = [t.following_errors(dm, states, p) for p in (None, t.BOX)]
    rest = [t.rest_errors(dm, states, m) for m in (0.0, 1.0)]
    example = runpy.run_path(str(ROOT / "examples" / "mujoco_mjcf.py"))["main"](duration=0.5)
    return {
        "states": len(states),
        "forward_dynamics_ddq_rad_s2": max(f["ddq_rad_s2"] for f in follow),
        "closure_forces_N": max(f["closure_forces_N"] for f in follow),
        "lumped_vs_paper_model_0_7_kg_N_m": t.lumped_error(states),
        "rest_force_balance_N": max(r["force_balance_N"] for r in rest),
        "rest_moment_N_m": max(r["moment_N_m"] for r in rest),
        "rest_held_ddq_rad_s2": max(r["held_ddq_rad_s2"] for r in rest),
        "external_wrench": t.wrench_errors(dm, states),
        "mujoco_held_at_pick_0_5_s_motor_drift_rad": float(example["motor_drift"]),
    }


def mjcf() -> dict[str, Any]:
    t = _test_module("robot", "test_mjcf")
    import mujoco

    from delta_pin.robot.files import model_files
    from delta_pin.robot.model import DeltaModel
    from delta_pin.trajectory.cycle import default_cycle

    readings = {
        name: t.pinocchio_mjcf_against_the_urdf(params, legacy)
        for name, params, legacy in (
            ("paper_legacy", t.P, True),
            ("paper_point_anchor", t.P, False),
            ("other_legacy", t.OTHER, True),
        )
    }
    m = mujoco.MjModel.from_xml_path(str(model_files()["mjcf"]))
    matched, default = (t.cross_check(t._reference_angles(), g) for g in (True, False))
    cycle = t.cross_check(default_cycle().precompute(t.CYCLE_DT).q)
    return {
        "pinocchio_mjcf_vs_urdf": readings,
        "mujoco_vs_urdf": t.mujoco_against_the_urdf(DeltaModel.load(), m),
        "pick_and_place_2_s_rad": {
            "matched_baumgarte": matched["error_rad"],
            "default_baumgarte": default["error_rad"],
        },
        "default_cycle_9_8_s_rad": cycle["error_rad"],
    }


def kernels() -> dict[str, Any]:
    t = _test_module("batch", "test_kernels")
    worst = {}
    for name, mass_model in t.CONFIGS:
        case = t._case(name, mass_model)
        worst[f"{name}/{mass_model}"] = t.worst_against_pinocchio(case, t._twin(case))
    plant = {f"{n}/{m}": t.worst_against_the_full_plant(n, m) for n, m in t.CONFIGS}
    return {
        "states_per_case": t.N_STATES,
        "max_relative_difference": worst,
        "random_inertias_max_relative_difference": {
            f"seed {seed}": t.worst_with_random_inertias(seed) for seed in (1, 2)
        },
        "forward_dynamics_vs_full_plant_max_relative_difference": {
            k: w for k, (w, _) in plant.items()
        },
        "forward_dynamics_vs_full_plant_states": {k: n for k, (_, n) in plant.items()},
    }


def closure_drift() -> dict[str, Any]:
    t = _test_module("dynamics", "test_dynamics")
    from delta_pin.dynamics import FullPlant

    configs: dict[str, dict[str, Any]] = {
        "rk4": {"integrator": "rk4"},
        "rk4-motors": {"integrator": "rk4", "coordinates": "motors"},
        "semi-implicit": {"integrator": "semi-implicit"},
        "semi-implicit+projection": {"integrator": "semi-implicit", "projection_every": 1},
    }
    out: dict[str, Any] = {"seconds": 60.0, "dt_s": 1e-3}
    for name, options in configs.items():
        moving = t.closure_drift(FullPlant(dt=1e-3, **options))
        still = t.closure_drift(FullPlant(dt=1e-3, **options), seconds=10.0, moving=False)
        start = time.perf_counter()
        t.closure_drift(FullPlant(dt=1e-3, **options), seconds=2.0)
        out[name] = {
            "moving_60_s_m": moving,
            "holding_still_10_s_m": still,
            "pd_held_step_us": round((time.perf_counter() - start) / 2000 * 1e6, 2),
        }
    return out


def cycle_scaling() -> dict[str, Any]:
    t = _test_module("trajectory", "test_default_cycle_scaling")
    return {name: t.scaling_figures(p) for name, p in t.TABLE_ROBOTS.items()}


SECTIONS: dict[str, Callable[[], dict[str, Any]]] = {
    "inverse_dynamics": inverse_dynamics,
    "mjcf": mjcf,
    "kernels": kernels,
    "closure_drift": closure_drift,
    "cycle_scaling": cycle_scaling,
}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--json", type=Path, metavar="PATH", required=True)
    parser.add_argument("--only", choices=list(SECTIONS), action="append")
    args = parser.parse_args(argv)
    sys.path.insert(0, str(ROOT / "scripts"))
    from results_file import write_results

    old = json.loads(args.json.read_text()) if args.only and args.json.is_file() else {}
    figures = {k: v for k, v in old.items() if k in SECTIONS}
    for name in args.only or SECTIONS:
        start = time.perf_counter()
        figures[name] = SECTIONS[name]()
        print(f"{name}: {time.perf_counter() - start:.1f} s", flush=True)
    write_results(args.json, {k: figures[k] for k in SECTIONS if k in figures})
    return 0


if __name__ == "__main__":
    sys.path.insert(0, str(ROOT))
    raise SystemExit(main())
