"""The commands about the robot itself: ``urdf``, ``kinematics``, ``compare-models``."""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path
from typing import cast

from ..robot.model import MASS_MODELS, MassModel
from ..validation import output_folder
from .options import (
    Parser,
    Runner,
    add_param_option,
    count,
    finite,
    natural,
    non_negative_number,
    parse_params,
    positive_number,
)
from .options import path as path_option

__all__ = ["add_urdf", "add_kinematics", "add_compare_models"]


def add_urdf(sub: argparse._SubParsersAction[Parser]) -> Runner:
    p = sub.add_parser(
        "urdf",
        help="write the robot description (URDF, closures YAML, SRDF, MJCF) for given parameters",
        description=(
            "Generate delta.urdf (the cut tree), delta.yaml (its loop closures, Extended-URDF "
            "convention), delta.srdf (named configurations), delta.xml (MJCF, with keyframes) and "
            "scene.xml (it on a floor, MuJoCo Menagerie's layout) from "
            "DeltaParameters. Without options: the paper's robot (Tables I-II)."
        ),
    )
    p.add_argument(
        "--out", type=path_option, default=Path("urdf"), help="output folder (default: urdf)"
    )
    add_param_option(p)
    p.add_argument("--no-mjcf", action="store_true", help="skip the MJCF files")
    return _run_urdf


def _run_urdf(args: argparse.Namespace) -> int:
    from ..robot.write import write_description

    params = parse_params(args.param)
    output_folder("--out", args.out)
    paths = write_description(args.out, params)
    if not args.no_mjcf:
        from ..robot.mjcf import write_mjcf
        from ..robot.mjcf_scene import SCENE_FILE, write_scene

        paths["delta.xml"] = write_mjcf(args.out / "delta.xml", params)
        paths[SCENE_FILE] = write_scene(args.out / SCENE_FILE, params)
    for path in paths.values():
        print(path)
    return 0


def add_kinematics(sub: argparse._SubParsersAction[Parser]) -> Runner:
    p = sub.add_parser(
        "kinematics",
        help="inverse/forward kinematics and Jacobian of one point or configuration",
        description=(
            "Print the actuated angles [rad] for a platform position --x X Y Z [m], or the "
            "platform position for --q Q1 Q2 Q3 [rad], with the Jacobian dX/dt = J dq/dt and "
            "the singularity measures, as JSON. The paper's robot unless --param is given."
        ),
    )
    g = p.add_mutually_exclusive_group(required=True)
    g.add_argument(
        "--x", type=finite, nargs=3, metavar=("X", "Y", "Z"), help="platform position [m]"
    )
    g.add_argument(
        "--q", type=finite, nargs=3, metavar=("Q1", "Q2", "Q3"), help="motor angles [rad]"
    )
    add_param_option(p)
    return _run_kinematics


def _run_kinematics(args: argparse.Namespace) -> int:
    from ..robot import kinematics as kin

    params = parse_params(args.param)
    if args.x is not None:
        x = args.x
        q = kin.inverse_kinematics(x, params)
    else:
        q = args.q
        x = kin.forward_kinematics(q, params)
    meas = kin.singularity_measures(q, params)
    out = {
        "x_m": [float(v) for v in x],
        "q_rad": [float(v) for v in q],
        "q_deg": [math.degrees(float(v)) for v in q],
        "jacobian_m_per_rad": kin.jacobian(q, params).tolist(),
        "singularity": {
            "serial": meas.serial.tolist(),
            "parallel": float(meas.parallel),
        },
    }
    print(json.dumps(out, indent=2, allow_nan=False))
    return 0


def add_compare_models(sub: argparse._SubParsersAction[Parser]) -> Runner:
    p = sub.add_parser(
        "compare-models",
        help="compare the paper's simplified dynamics with the full closed-loop plant",
        description=(
            "Along the default pick-and-place cycle (or --trajectory FILE), the motor torques "
            "each model needs (the full plant's from constrained inverse dynamics); over seeded "
            "random workspace points, the joint-space mass matrices M(q) and gravity torques "
            "G(q). Prints max / RMS / relative differences and writes "
            "compare_models_<mass model>.json and .png into --out."
        ),
    )
    p.add_argument("--out", type=path_option, default=Path("results"), help="output folder")
    p.add_argument(
        "--mass-model",
        choices=(*MASS_MODELS, "both"),
        default="both",
        help="full plant's mass model: rods with their inertia (distributed), the paper's "
        "assumptions (lumped), or both (default)",
    )
    p.add_argument("--points", type=count, default=300, help="workspace points (default 300)")
    p.add_argument("--dt", type=positive_number, default=0.01, help="path sampling step [s] (0.01)")
    p.add_argument(
        "--payload", type=non_negative_number, default=0.0, help="payload on the platform [kg]"
    )
    p.add_argument("--trajectory", type=path_option, default=None, help="cycle file (TOML or JSON)")
    p.add_argument(
        "--seed", type=natural, default=0, help="seed of the workspace points (an integer >= 0)"
    )
    return _run_compare_models


def _run_compare_models(args: argparse.Namespace) -> int:
    from ..dynamics.comparison import compare_models, write_comparison
    from ..trajectory import load_cycle

    output_folder("--out", args.out)
    traj = load_cycle(args.trajectory) if args.trajectory is not None else None
    both = args.mass_model == "both"
    kinds = cast("tuple[MassModel, ...]", MASS_MODELS if both else (args.mass_model,))
    print(f"{'full plant':12s} {'quantity':22s} {'max':>11s} {'rms':>11s} {'relative':>10s}")
    for kind in kinds:
        cmp = compare_models(
            mass_model=kind,
            trajectory=traj,
            dt=args.dt,
            n_points=args.points,
            seed=args.seed,
            payload=args.payload,
        )
        for name, st in cmp.summary.items():
            print(
                f"{kind:12s} {name:22s} {st['max']:11.3e} {st['rms']:11.3e} {st['relative']:10.2e}"
            )
        for path in write_comparison(cmp, args.out).values():
            print(f"  wrote {path}")
    return 0
