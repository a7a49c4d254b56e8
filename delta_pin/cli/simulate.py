"""``simulate``: one closed-loop case (:func:`delta_pin.sim.runner.simulate`)."""

from __future__ import annotations

import argparse
import json

from ..dynamics.integrator import INTEGRATORS
from ..dynamics.motor_coordinates import COORDINATES
from ..dynamics.registry import CONTROLLER_MODELS, PLANTS
from ..errors import InvalidParameterError
from ..progress import say
from ..robot.model import MASS_MODELS
from ..sim.scenarios import SCENARIOS
from ..validation import output_folder
from .checks import check_run, cycle
from .options import (
    Parser,
    Runner,
    add_control_rate,
    count,
    finite,
    listed,
    non_negative_number,
    positive_number,
    scenarios_help,
)
from .options import path as path_option

__all__ = ["add_simulate"]


def add_simulate(sub: argparse._SubParsersAction[Parser]) -> Runner:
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
        help=listed(controllers.CONTROLLER_NAMES, "pd-bsnn")
        + f" (the model-based ones, {listed(controllers.MODEL_BASED, last='and')}, use the "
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
        help=scenarios_help("1") + "; see --payload-mass",
    )
    p.add_argument(
        "--trajectory",
        type=path_option,
        default=None,
        metavar="FILE",
        help="cycle file (TOML or JSON)",
    )
    p.add_argument(
        "--duration",
        type=non_negative_number,
        default=None,
        metavar="S",
        help="simulated time [s] (default: the cycle's; after it the end point is held)",
    )
    add_control_rate(p)
    p.add_argument(
        "--plant-dt",
        type=positive_number,
        default=None,
        metavar="S",
        help="plant integration step [s]; must divide the control period (default: the "
        "largest step <= 1 ms that does)",
    )
    p.add_argument(
        "--integrator",
        choices=INTEGRATORS,
        default="rk4",
        help=f"plant integrator: {listed(INTEGRATORS, 'rk4')} (dynamics calls a step: "
        "semi-implicit Euler 1, midpoint 2, rk4 4; MuJoCo has its own, rk4 among them)",
    )
    p.add_argument(
        "--coordinates",
        choices=tuple(COORDINATES),
        default=None,
        help=f"what the full plant integrates: {listed(tuple(COORDINATES), 'tree')}; tree: the cut "
        "tree's 21 coordinates, motors: the three motor angles, the tree closed at every "
        "stage (docs/dynamics.md)",
    )
    p.add_argument(
        "--mass-model",
        choices=MASS_MODELS,
        default="distributed",
        help="the full plant's rods, and those of --controller-model full: with their inertia "
        "(default) or the paper's lumped masses",
    )
    p.add_argument(
        "--controller-model",
        choices=tuple(CONTROLLER_MODELS),
        default="paper",
        help="the model-based controllers' model: "
        + "; ".join(f"{k}: {v}" for k, v in CONTROLLER_MODELS.items())
        + " (default paper)",
    )
    p.add_argument(
        "--payload-mass",
        type=positive_number,
        default=None,
        metavar="KG",
        help="scenario 2's payload mass [kg] (default 1, a 6 cm cube under the platform)",
    )
    g = p.add_argument_group("controller options (an option the controller lacks is an error)")
    g.add_argument("--kp", type=finite, default=None, help="proportional gain [N m/rad]")
    g.add_argument("--kd", type=finite, default=None, help="derivative gain [N m s/rad]")
    g.add_argument(
        "--order", type=count, default=None, metavar="K", help="pd-bsnn: B-spline order 1-4"
    )
    g.add_argument(
        "--training",
        choices=controllers.TRAINING_RULES,
        default=None,
        help="pd-bsnn: the training signal of Eq. 16: the tracking error (scaled by Kp) or "
        "the PD torque (feedback-error learning)",
    )
    g.add_argument("--gamma", type=finite, default=None, help="pd-bsnn: learning rate, 0-2")
    g.add_argument(
        "--input-scale",
        type=finite,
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
    p.add_argument(
        "--out", type=path_option, default=None, metavar="DIR", help="write the run files here"
    )
    p.add_argument("--json", action="store_true", help="print the metrics as JSON")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    return _run_simulate


def _controller_options(args: argparse.Namespace) -> dict[str, object]:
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
        except (ValueError, RecursionError):  # not JSON (or too deep, or too many digits)
            opts[key.strip()] = raw
    return opts


def _run_simulate(args: argparse.Namespace) -> int:
    from ..progress import ProgressBar
    from ..sim.runner import simulate

    options = _controller_options(args)
    if args.out is not None:
        output_folder("--out", args.out)
    traj = cycle(args.trajectory)
    dt = check_run(traj, args.control_rate, args.duration, args.trajectory)
    progress = ProgressBar("step", unit_scale=True)
    try:
        res = simulate(
            args.controller,
            args.plant,
            args.scenario,
            traj,
            control_dt=dt,
            plant_dt=args.plant_dt,
            integrator=args.integrator,
            mass_model=args.mass_model,
            controller_model=args.controller_model,
            payload_mass_kg=args.payload_mass,
            duration=args.duration,
            controller_options=options,
            plant_options=None if args.coordinates is None else {"coordinates": args.coordinates},
            progress=None if args.no_progress else progress,
        )
    finally:
        progress.close()
    if not res.complete:  # a diverged run raises; a partial result is never a success
        say(f"delta-pin simulate: error: the run is incomplete: {res.failure}")
        return 1
    if args.json:
        print(res.to_json())
    else:
        print(res.summary())
    if args.out is not None:
        for path in res.save(args.out).values():
            if args.json:
                say(f"wrote {path}")  # stdout holds the JSON
            else:
                print(f"wrote {path}")
    return 0
