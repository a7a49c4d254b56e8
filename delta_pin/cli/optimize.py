"""``optimize``: the time-optimal timing of a path under the motors' torque limits
(:mod:`delta_pin.timing`), checked, written as a cycle file."""

from __future__ import annotations

import argparse
import json

from ..files import check_results_folder
from ..robot.model import MASS_MODELS
from .options import Parser, Runner, count, listed, non_negative_number, positive_number
from .options import path as path_option

__all__ = ["add_optimize"]


def add_optimize(sub: argparse._SubParsersAction[Parser]) -> Runner:
    from ..timing.models import MODELS
    from ..timing.path import PATHS
    from ..timing.planner import DEFAULT_GRID

    p = sub.add_parser(
        "optimize",
        help="time-optimal timing of a path under the motors' torque limits (needs toppra)",
        description=(
            "Plan the time-optimal timing of a path (its straight moves from rest to rest; "
            "rests and payload flags kept) under per-motor torque limits [N m] and optional "
            "speed limits [rad/s], on the full closed-loop model or the paper's, with toppra "
            '(pip install "delta-pin[timing]"). Prints the cycle time, the check of its '
            "torques by the full model on a grid ten times finer, and the best uniform time "
            "scaling of the same path; with --out, writes cycle.toml (for simulate "
            "--trajectory, a sweep's cycle knob) and timing.json."
        ),
    )
    src = p.add_mutually_exclusive_group()
    src.add_argument(
        "--path",
        choices=tuple(PATHS),
        default="default",
        help="; ".join(f"{k}: {v.help}" for k, v in PATHS.items()) + " (default: default)",
    )
    src.add_argument(
        "--cycle",
        type=path_option,
        default=None,
        metavar="FILE",
        help="a cycle file (TOML or JSON) of moves and rests whose path is timed",
    )
    p.add_argument(
        "--model",
        choices=tuple(MODELS),
        default="full",
        help="; ".join(f"{k}: {v.help}" for k, v in MODELS.items()) + " (default: full)",
    )
    p.add_argument(
        "--torque-limit",
        type=positive_number,
        nargs="+",
        default=None,
        metavar="NM",
        help="motor torque limit [N m]: one for all motors or three (default: the URDF's "
        "effort, 50 N m)",
    )
    p.add_argument(
        "--velocity-limit",
        type=positive_number,
        nargs="+",
        default=None,
        metavar="RAD_S",
        help="motor speed limit [rad/s]: one or three (default: none)",
    )
    p.add_argument(
        "--payload-mass",
        type=non_negative_number,
        default=1.0,
        metavar="KG",
        help="mass carried on the payload's moves [kg] (default 1: scenario 2's cube)",
    )
    p.add_argument(
        "--coulomb",
        type=non_negative_number,
        default=0.0,
        metavar="NM",
        help="the motors' Coulomb friction [N m] the limits keep room for (default 0)",
    )
    p.add_argument(
        "--grid",
        type=count,
        default=DEFAULT_GRID,
        metavar="N",
        help=f"grid intervals per move (default {DEFAULT_GRID})",
    )
    p.add_argument(
        "--mass-model",
        choices=MASS_MODELS,
        default="distributed",
        help=f"the full model's rods: {listed(MASS_MODELS, 'distributed')}",
    )
    p.add_argument(
        "--no-check",
        action="store_true",
        help="skip the check on the finer grid and the uniform-scaling baseline",
    )
    p.add_argument(
        "--closed-loop",
        action="store_true",
        help="also run the timed cycle on the full plant (computed torque on the full model, "
        "PD + BSNN; the plant's torque saturation off and on): tracking error, and how often "
        "and how far the commanded torque passes the limits",
    )
    p.add_argument(
        "--out",
        type=path_option,
        default=None,
        metavar="DIR",
        help="write cycle.toml and timing.json here (a new folder, or one delta-pin's "
        "reproduce, study or optimize wrote and nothing else)",
    )
    p.add_argument("--json", action="store_true", help="print timing.json's content")
    return _run_optimize


def _limits(values: list[float] | None) -> float | list[float] | None:
    return values if values is None or len(values) != 1 else values[0]


def _run_optimize(args: argparse.Namespace) -> int:
    from ..timing.check import uniform_scaling, verify
    from ..timing.planner import import_toppra, plan_timing
    from ..timing.results import TOLERANCE, report, write_results

    import_toppra()  # a missing extra is one line before any work
    if args.out is not None:
        check_results_folder(args.out, "optimize")
    timing = plan_timing(
        args.cycle if args.cycle is not None else args.path,
        model=args.model,
        torque_limit_N_m=_limits(args.torque_limit),
        velocity_limit_rad_per_s=_limits(args.velocity_limit),
        payload_kg=args.payload_mass,
        coulomb_N_m=args.coulomb,
        grid=args.grid,
        mass_model=args.mass_model,
    )
    check = None if args.no_check else verify(timing)
    uniform = None if args.no_check else uniform_scaling(timing)
    summary = report(timing, check, uniform)
    if args.closed_loop:
        from ..timing.closed_loop import CONTROLLERS, run_timing

        summary["closed_loop"] = [
            run_timing(timing, name, saturate=sat).summary()
            for name in CONTROLLERS
            for sat in (False, True)
        ]
    if args.json:
        print(json.dumps(summary, indent=2))
    else:
        plan = summary["plan"]
        print(
            f"{timing.cycle.name}: cycle {plan['cycle_time_s']:.4f} s, moves "
            f"{plan['motion_time_s']:.4f} s (limits {plan['torque_limit_N_m']} N m)"
        )
        if check is not None and uniform is not None:
            c = summary["check"]
            print(
                f"check (full model, {c['samples']} samples): peak |tau| / limit "
                f"{c['peak_torque_ratio']:.4f} (tolerance {1 + TOLERANCE:g}), a limit active "
                f"on {100 * c['limit_active_fraction']:.1f} % of the samples"
            )
            u = summary["uniform_scaling"]
            print(
                f"best uniform time scaling: moves {u['motion_time_s']:.4f} s; optimal / "
                f"uniform = {u['motion_time_ratio']:.3f}"
            )
        for run in summary.get("closed_loop", []):
            state = "on" if run["saturated"] else "off"
            print(
                f"full plant, {run['controller']}, saturation {state}: RMSE_C "
                f"{run['rmse_cartesian_cm']:.4f} cm, max {run['max_cartesian_error_cm']:.4f} cm; "
                f"commanded torque past a limit in {100 * run['over_fraction']:.1f} % of the "
                f"periods, at most {run['peak_over_percent']:+.1f} %"
            )
    if args.out is not None:
        for path in write_results(args.out, timing, summary):
            print(f"wrote {path}")
    return 0
