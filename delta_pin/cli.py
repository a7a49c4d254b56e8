"""The ``delta-pin`` command line.

Each sub-command is a pair ``_add_<name>(subparsers)`` / ``_run_<name>(args)``; the
choices of the options come from the registries (plants, controllers, integrators,
mass models, training rules, scenarios). Heavy modules are imported inside the
``_run`` functions, so that an optional dependency is only needed by the command that
uses it.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import cast

from .dynamics.integrator import INTEGRATORS
from .dynamics.registry import PAPER_PLANTS, PLANTS
from .errors import DeltaError
from .robot.model import MASS_MODELS, MassModel
from .sim.scenarios import SCENARIOS

__all__ = ["main", "build_parser"]

Runner = Callable[[argparse.Namespace], int]


def _listed(names: Sequence[object], default: object = None, last: str = "or") -> str:
    """``a, b (default), c or d``: the names, the default marked."""
    words = [f"{n} (default)" if n == default else str(n) for n in names]
    return words[0] if len(words) == 1 else f"{', '.join(words[:-1])} {last} {words[-1]}"


def _scenarios_help(default: str) -> str:
    return "; ".join(f"{n}: {sc.name}" for n, sc in SCENARIOS.items()) + f" (default: {default})"


def _add_param_option(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--param",
        action="append",
        default=[],
        metavar="NAME=VALUE",
        help="override one DeltaParameters field [SI units], e.g. --param L=0.35 (repeatable)",
    )


def _add_control_rate(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--control-rate",
        type=float,
        default=1000.0,
        metavar="HZ",
        help="controller rate [Hz], zero-order hold on the plant (default 1000, the paper's "
        "1 ms period)",
    )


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
    _add_param_option(p)
    p.add_argument("--no-mjcf", action="store_true", help="skip the MJCF file")
    return _run_urdf


def _parse_params(pairs: Sequence[str]):
    from dataclasses import fields

    from .errors import InvalidParameterError
    from .robot.parameters import DeltaParameters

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
    from .robot.write import write_description

    params = _parse_params(args.param)
    paths = write_description(args.out, params)
    if not args.no_mjcf:
        from .robot.mjcf import write_mjcf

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
    _add_param_option(p)
    return _run_kinematics


def _run_kinematics(args: argparse.Namespace) -> int:
    from .robot import kinematics as kin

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
        choices=(*MASS_MODELS, "both"),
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
    from .dynamics.comparison import compare_models, write_comparison
    from .trajectory import load_cycle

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


def _add_reproduce(sub: argparse._SubParsersAction) -> Runner:
    p = sub.add_parser(
        "reproduce",
        help="the paper's Tables IV-V and Figs. 4-9: PD vs PD + BSNN, scenarios 1-2, both plants",
        description=(
            "Run scenarios 1 (no payload) and 2 (1 kg from pick to place) with PD and PD + BSNN "
            "on the simplified plant (the paper's model, as the paper did) and on the full "
            "closed-loop plant, along the default pick-and-place cycle at 1 kHz. Prints Tables "
            "IV and V beside the paper's numbers (one pair per plant), the steady-state error "
            "at the end of every rest and the acceptance checks; writes results.json, "
            "tables.md, runs/<name>.json|csv|npz and the figures fig4-fig9 (PNG) into --out. "
            "A progress bar goes to stderr. About 20-30 s on two cores."
        ),
    )
    p.add_argument(
        "--out", type=Path, default=Path("results"), help="output folder (default: results)"
    )
    import controllers

    p.add_argument(
        "--plants",
        nargs="+",
        choices=PAPER_PLANTS,
        default=list(PAPER_PLANTS),
        help="plants to run: "
        + "; ".join(f"{name}: {PLANTS[name].description}" for name in PAPER_PLANTS)
        + " (default: all)",
    )
    p.add_argument(
        "--scenarios",
        nargs="+",
        type=int,
        choices=tuple(SCENARIOS),
        default=list(SCENARIOS),
        help=_scenarios_help("all"),
    )
    p.add_argument(
        "--controllers",
        nargs="+",
        default=["pd", "pd-bsnn"],
        metavar="NAME",
        help=f"controllers ({', '.join(controllers.CONTROLLER_NAMES)}); improvements are "
        "over pd (default: pd pd-bsnn)",
    )
    p.add_argument(
        "--quick",
        action="store_true",
        help="the simplified plant only and no figures (a check in a few seconds)",
    )
    p.add_argument(
        "--trajectory",
        type=Path,
        default=None,
        metavar="FILE",
        help="another cycle (TOML or JSON, see delta_pin.trajectory) instead of the default",
    )
    p.add_argument("--no-figures", action="store_true", help="skip the PNG figures")
    p.add_argument(
        "--no-html",
        action="store_true",
        help="skip runs/<name>.html, the self-contained Meshcat animation of each run",
    )
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    _add_control_rate(p)
    p.add_argument(
        "--mass-model",
        choices=MASS_MODELS,
        default="distributed",
        help="the full plant's rods: with their own inertia (distributed, default) or the "
        "paper's lumped masses",
    )
    p.add_argument(
        "--check",
        action="store_true",
        help="exit with status 3 when an acceptance check on the simplified plant fails",
    )
    p.add_argument(
        "--study",
        action="store_true",
        help="also run the study (BSNN orders 1-4, both training signals, PID, PD + gravity, "
        "computed torque; both plants and scenarios; several minutes) and write study.md",
    )
    return _run_reproduce


def _rate_to_dt(rate: float) -> float:
    import math

    from .errors import InvalidParameterError

    if not (math.isfinite(rate) and rate > 0.0):
        raise InvalidParameterError("--control-rate", rate, "a finite rate > 0 [Hz]")
    return 1.0 / rate


def _run_reproduce(args: argparse.Namespace) -> int:
    from .paper import reproduce, study
    from .trajectory import load_cycle

    plants = ["simplified"] if args.quick else args.plants
    traj = load_cycle(args.trajectory) if args.trajectory is not None else None
    rep = reproduce(
        args.out,
        plants=plants,
        scenarios=args.scenarios,
        controllers=args.controllers,
        progress=not args.no_progress,
        figures=not (args.no_figures or args.quick),
        html=not (args.no_html or args.quick),
        control_dt=_rate_to_dt(args.control_rate),
        mass_model=args.mass_model,
        trajectory=traj,
    )
    if args.study:
        study(
            args.out,
            plants=plants,
            scenarios=args.scenarios,
            progress=not args.no_progress,
            control_dt=_rate_to_dt(args.control_rate),
            mass_model=args.mass_model,
            trajectory=traj,
        )
    if args.check and not rep.passed:
        return 3
    return 0


def _add_simulate(sub: argparse._SubParsersAction) -> Runner:
    p = sub.add_parser(
        "simulate",
        help="run one closed-loop case (any controller, plant, scenario or trajectory)",
        description=(
            "Simulate one controller on one plant along the default pick-and-place cycle (or "
            "--trajectory FILE) in scenario 1 or 2, and print its metrics: RMSE_C [cm] "
            "(Eq. 19), RMSE_J [deg] (Eq. 20), maximum errors, torque RMS, the steady-state "
            "error at the end of each rest and the settling time after each move. With --out, "
            "also write <name>.json (metrics, configuration), <name>.csv (time series) and "
            "<name>.npz (for the Meshcat playback)."
        ),
    )
    import controllers

    p.add_argument(
        "--controller",
        default="pd-bsnn",
        metavar="NAME",
        help=_listed(controllers.CONTROLLER_NAMES, "pd-bsnn")
        + f" (the model-based ones, {_listed(controllers.MODEL_BASED, last='and')}, use the "
        "paper's simplified model, Eq. 12, without the payload)",
    )
    p.add_argument(
        "--plant",
        choices=tuple(PLANTS),
        default="simplified",
        help="; ".join(
            f"{e.name}: {e.help}" + (" (default)" if e.name == "simplified" else "")
            for e in PLANTS.values()
        ),
    )
    p.add_argument(
        "--scenario",
        type=int,
        choices=tuple(SCENARIOS),
        default=1,
        help=_scenarios_help("1") + "; see --payload-mass",
    )
    p.add_argument(
        "--trajectory", type=Path, default=None, metavar="FILE", help="cycle file (TOML or JSON)"
    )
    p.add_argument(
        "--duration",
        type=float,
        default=None,
        metavar="S",
        help="simulated time [s] (default: the cycle's; after it the end point is held)",
    )
    _add_control_rate(p)
    p.add_argument(
        "--plant-dt",
        type=float,
        default=None,
        metavar="S",
        help="plant integration step [s]; must divide the control period (default: the "
        "largest step <= 1 ms that does)",
    )
    p.add_argument(
        "--integrator",
        choices=INTEGRATORS,
        default="rk4",
        help=f"plant integrator: {_listed(INTEGRATORS, 'rk4')} (dynamics calls a step: "
        "semi-implicit Euler 1, midpoint 2, rk4 4; MuJoCo has its own, rk4 among them)",
    )
    p.add_argument(
        "--mass-model",
        choices=MASS_MODELS,
        default="distributed",
        help="full plant only: rods with their inertia (default) or the paper's lumped masses",
    )
    p.add_argument(
        "--payload-mass",
        type=float,
        default=None,
        metavar="KG",
        help="scenario 2's payload mass [kg] (default 1, a 6 cm cube under the platform)",
    )
    g = p.add_argument_group("controller options (an option the controller lacks is an error)")
    g.add_argument("--kp", type=float, default=None, help="proportional gain [N m/rad]")
    g.add_argument("--kd", type=float, default=None, help="derivative gain [N m s/rad]")
    g.add_argument(
        "--order", type=int, default=None, metavar="K", help="pd-bsnn: B-spline order 1-4"
    )
    g.add_argument(
        "--training",
        choices=controllers.TRAINING_RULES,
        default=None,
        help="pd-bsnn: the training signal of Eq. 16: the tracking error (scaled by Kp) or "
        "the PD torque (feedback-error learning)",
    )
    g.add_argument("--gamma", type=float, default=None, help="pd-bsnn: learning rate, 0-2")
    g.add_argument(
        "--input-scale",
        type=float,
        default=None,
        metavar="X",
        help="pd-bsnn: network input = X * e, e in [rad] [1/rad]",
    )
    g.add_argument(
        "--option",
        action="append",
        default=[],
        metavar="NAME=VALUE",
        help="any other keyword of the controller's class (VALUE read as JSON, else as text); "
        "repeatable",
    )
    p.add_argument("--out", type=Path, default=None, metavar="DIR", help="write the run files here")
    p.add_argument("--json", action="store_true", help="print the metrics as JSON")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    return _run_simulate


def _controller_options(args: argparse.Namespace) -> dict[str, object]:
    from .errors import InvalidParameterError

    opts: dict[str, object] = {}
    for name in ("kp", "kd", "order", "training", "gamma", "input_scale"):
        value = getattr(args, name)
        if value is not None:
            opts[name] = value
    for item in args.option:
        key, sep, raw = item.partition("=")
        if not sep or not key.strip():
            raise InvalidParameterError("--option", item, "NAME=VALUE")
        try:
            opts[key.strip()] = json.loads(raw)
        except json.JSONDecodeError:
            opts[key.strip()] = raw
    return opts


def _run_simulate(args: argparse.Namespace) -> int:
    from .dynamics.plant import Payload
    from .errors import InvalidParameterError
    from .sim.runner import simulate
    from .sim.scenarios import SCENARIO_2_PAYLOAD, get_scenario

    scenario = get_scenario(args.scenario)
    if args.payload_mass is not None:
        if args.scenario != 2:
            raise InvalidParameterError("--payload-mass", args.payload_mass, "needs --scenario 2")
        # The same 6 cm cube hanging under the platform, with another mass.
        com = SCENARIO_2_PAYLOAD.com
        payload = Payload.box(args.payload_mass, (0.06, 0.06, 0.06), com)
        scenario = scenario.with_payload(payload)
    bars: list = []  # the progress bar, made at the first report (after the set-up)

    def progress(done: int, total: int) -> None:
        if not bars:
            from tqdm import tqdm

            bars.append(
                tqdm(total=total, unit="step", unit_scale=True, file=sys.stderr, dynamic_ncols=True)
            )
            bars.append(0)
        bars[0].update(done - bars[1])
        bars[1] = done

    try:
        res = simulate(
            args.controller,
            args.plant,
            scenario,
            args.trajectory,
            control_dt=_rate_to_dt(args.control_rate),
            plant_dt=args.plant_dt,
            integrator=args.integrator,
            mass_model=args.mass_model,
            duration=args.duration,
            controller_options=_controller_options(args),
            progress=None if args.no_progress else progress,
        )
    finally:
        if bars:
            bars[0].close()
    if args.json:
        print(res.to_json())
    else:
        print(res.summary())
    if args.out is not None:
        for path in res.save(args.out).values():
            print(f"wrote {path}", file=sys.stderr if args.json else sys.stdout)
    return 0


def _add_play(sub: argparse._SubParsersAction) -> Runner:
    p = sub.add_parser(
        "play",
        help="replay a saved run (.npz from reproduce or simulate --out) live in Meshcat",
        description=(
            "Start a Meshcat server on loopback, print its address, wait for a browser to "
            "connect, then replay the run's motion (robot, payload, desired and actual paths) "
            "at --speed times real time. Ctrl-C stops it; the server never outlives the command."
        ),
    )
    p.add_argument(
        "result", type=Path, help="a run's .npz file (e.g. results/runs/full-s2-pd-bsnn.npz)"
    )
    p.add_argument("--speed", type=float, default=1.0, help="playback speed (1: real time)")
    p.add_argument("--host", default="127.0.0.1", help="address the page is served on (loopback)")
    p.add_argument("--port", type=int, default=None, help="web port (default: the first free)")
    p.add_argument("--open", action="store_true", help="open the page in the default browser")
    p.add_argument("--no-wait", action="store_true", help="play without waiting for a browser")
    p.add_argument("--repeat", type=int, default=1, help="play it this many times")
    p.add_argument(
        "--html", type=Path, default=None, metavar="FILE",
        help="instead of playing, write the run as a self-contained HTML animation",
    )  # fmt: skip
    return _run_play


def _run_play(args: argparse.Namespace) -> int:
    from .view import export_file, play_file

    if args.html is not None:
        print(export_file(args.result, args.html))
        return 0
    play_file(
        args.result,
        speed=args.speed,
        host=args.host,
        port=args.port,
        open=args.open,
        wait_for_browser=0.0 if args.no_wait else None,
        repeat=args.repeat,
        on_ready=lambda url: print(
            f"Meshcat: {url} "
            + (
                "(playing; Ctrl-C to stop)"
                if args.no_wait
                else "(waiting for a browser; Ctrl-C to stop)"
            ),
            flush=True,
        ),
    )
    return 0


def _add_sweep(sub: argparse._SubParsersAction) -> Runner:
    from .sweep.command import add_parser

    return add_parser(sub)


_COMMANDS: tuple[Callable[[argparse._SubParsersAction], Runner], ...] = (
    _add_urdf,
    _add_kinematics,
    _add_compare_models,
    _add_reproduce,
    _add_simulate,
    _add_play,
    _add_sweep,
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
    from ._version import __version__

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
