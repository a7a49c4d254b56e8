"""The ``delta-pin`` command line.

Each sub-command is a pair ``_add_<name>(subparsers)`` / ``_run_<name>(args)``;
heavy modules are imported inside the ``_run`` functions so that ``--help`` is
fast and an optional dependency is only needed by the command that uses it.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Callable, Sequence
from pathlib import Path

from .errors import DeltaError

__all__ = ["main", "build_parser"]

Runner = Callable[[argparse.Namespace], int]


def _add_urdf(sub: argparse._SubParsersAction) -> Runner:
    p = sub.add_parser(
        "urdf",
        help="write the robot description (URDF, closures YAML, SRDF, MJCF) for given parameters",
        description=(
            "Generate delta.urdf (the cut tree), delta.yaml (its loop closures, Extended-URDF "
            "convention), delta.srdf (named configurations) and delta.xml (MJCF) from "
            "DeltaParameters. Without options: the paper's robot (Tables I-II)."
        ),
    )
    p.add_argument("--out", type=Path, default=Path("urdf"), help="output folder (default: urdf)")
    p.add_argument(
        "--param",
        action="append",
        default=[],
        metavar="NAME=VALUE",
        help="override one DeltaParameters field [SI units], e.g. --param L=0.35 (repeatable)",
    )
    p.add_argument("--no-mjcf", action="store_true", help="skip the MJCF file")
    return _run_urdf


def _parse_params(pairs: Sequence[str]):
    from dataclasses import fields

    from .errors import InvalidParameterError
    from .parameters import DeltaParameters

    valid = [f.name for f in fields(DeltaParameters)]
    changes: dict[str, float] = {}
    for item in pairs:
        name, sep, value = item.partition("=")
        if not sep or name not in valid:
            raise InvalidParameterError("--param", item, f"NAME=VALUE with NAME one of {valid}")
        try:
            changes[name] = float(value)
        except ValueError as exc:
            raise InvalidParameterError(name, value, "must be a number") from exc
    return DeltaParameters(**changes)


def _run_urdf(args: argparse.Namespace) -> int:
    from .description import write_description

    params = _parse_params(args.param)
    paths = write_description(args.out, params)
    if not args.no_mjcf:
        try:
            from .mjcf import write_mjcf
        except ImportError:  # pragma: no cover - the MJCF writer ships with the package
            write_mjcf = None
        if write_mjcf is not None:
            paths["delta.xml"] = write_mjcf(args.out / "delta.xml", params)
    for path in paths.values():
        print(path)
    return 0


def _add_kinematics(sub: argparse._SubParsersAction) -> Runner:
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
        "--x", type=float, nargs=3, metavar=("X", "Y", "Z"), help="platform position [m]"
    )
    g.add_argument(
        "--q", type=float, nargs=3, metavar=("Q1", "Q2", "Q3"), help="motor angles [rad]"
    )
    p.add_argument("--param", action="append", default=[], metavar="NAME=VALUE")
    return _run_kinematics


def _run_kinematics(args: argparse.Namespace) -> int:
    from . import kinematics as kin

    params = _parse_params(args.param)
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
        "q_deg": [float(v) * 180.0 / 3.141592653589793 for v in q],
        "jacobian_m_per_rad": kin.jacobian(q, params).tolist(),
        "singularity": {
            "serial": meas.serial.tolist(),
            "parallel": float(meas.parallel),
        },
    }
    print(json.dumps(out, indent=2))
    return 0


def _add_compare_models(sub: argparse._SubParsersAction) -> Runner:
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
    p.add_argument("--out", type=Path, default=Path("results"), help="output folder")
    p.add_argument(
        "--mass-model",
        choices=("distributed", "lumped", "both"),
        default="both",
        help="full plant's mass model: rods with their inertia (distributed), the paper's "
        "assumptions (lumped), or both (default)",
    )
    p.add_argument("--points", type=int, default=300, help="workspace points (default 300)")
    p.add_argument("--dt", type=float, default=0.01, help="path sampling step [s] (0.01)")
    p.add_argument("--payload", type=float, default=0.0, help="payload on the platform [kg]")
    p.add_argument("--trajectory", type=Path, default=None, help="cycle file (TOML or JSON)")
    p.add_argument("--seed", type=int, default=0, help="seed of the workspace points")
    return _run_compare_models


def _run_compare_models(args: argparse.Namespace) -> int:
    from .comparison import compare_models, write_comparison
    from .trajectory import load_cycle

    traj = load_cycle(args.trajectory) if args.trajectory is not None else None
    kinds = ("distributed", "lumped") if args.mass_model == "both" else (args.mass_model,)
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


_COMMANDS: tuple[Callable[[argparse._SubParsersAction], Runner], ...] = (
    _add_urdf,
    _add_kinematics,
    _add_compare_models,
)


def build_parser() -> tuple[argparse.ArgumentParser, dict[str, Runner]]:
    """The argument parser and the runner of each sub-command."""
    parser = argparse.ArgumentParser(
        prog="delta-pin",
        description=(
            "A Delta parallel robot in Pinocchio: the paper's simplified model beside the full "
            "closed-loop plant, PD + BSNN control (Escorcia-Hernandez et al., CoDIT 2019), "
            "Meshcat playback."
        ),
    )
    from . import __version__

    parser.add_argument("--version", action="version", version=f"delta-pin {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    runners: dict[str, Runner] = {}
    for add in _COMMANDS:
        before = set(sub.choices)
        runner = add(sub)
        (name,) = set(sub.choices) - before
        runners[name] = runner
    return parser, runners


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``delta-pin`` console script."""
    parser, runners = build_parser()
    args = parser.parse_args(argv)
    if args.command is None:
        parser.print_help()
        return 2
    try:
        return runners[args.command](args)
    except DeltaError as exc:
        print(f"delta-pin {args.command}: error: {exc}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print(f"delta-pin {args.command}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
