"""Every table of the README and the documentation, written from the registries and the results.

    python scripts/tables.py            # rewrite every table in place
    python scripts/tables.py --check    # exit 1 when a written table differs (a test runs it)
    python scripts/tables.py --import-results DIR   # take reproduce's results.json (and
                                                    # study.json) from DIR into docs/results/

A table lives in a Markdown file between two markers::

    <!-- table: NAME -->
    | ... |
    <!-- end table -->

and NAME is a key of :data:`TABLES`. The sources: the registries (plants, controllers, knobs,
payload schedules, parameter bounds, the default cycle), ``docs/tools.toml`` (the tools the
Delta works with), ``docs/studies/*.json`` (the studies' reports, written by
``studies/report.py``), ``benchmarks/RESULTS_mujoco.txt`` (``bench_mujoco.py``'s output) and
``docs/results/*.json`` (what ``delta-pin reproduce --study --out
DIR`` wrote, taken in with ``--import-results DIR``).
"""

from __future__ import annotations

import argparse
import difflib
import inspect
import json
import re
import sys
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import Any

try:
    import tomllib
except ImportError:  # Python 3.10
    import tomli as tomllib

ROOT = Path(__file__).resolve().parent.parent
DOCS = ROOT / "docs"
RESULTS = DOCS / "results"
STUDIES = DOCS / "studies"
TOOLS = DOCS / "tools.toml"
MUJOCO_RESULTS = ROOT / "benchmarks" / "RESULTS_mujoco.txt"

MARKER = re.compile(
    r"(?P<open><!-- table: (?P<name>[\w-]+) -->\n)(?P<body>.*?)(?P<close><!-- end table -->)",
    re.DOTALL,
)
#: What ``--import-results`` keeps of reproduce's results.json (the rest is per-run detail).
REPRODUCE_KEYS = ("paper", "versions", "config", "paper_tables", "tables", "rest_errors")


def _table(header: Iterable[str], rows: Iterable[Iterable[Any]]) -> str:
    head = list(header)
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for row in rows:
        cells = [str(c).replace("|", "\\|") for c in row]
        assert len(cells) == len(head), (head, cells)
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def _json(path: Path) -> Any:
    return json.loads(path.read_text(encoding="utf-8"))


# --- the registries ---------------------------------------------------------------------


def plants() -> str:
    from delta_pin.dynamics.registry import PLANTS

    return _table(["plant", "what"], ([f"`{e.name}`", e.help] for e in PLANTS.values()))


def controllers_table() -> str:
    import controllers

    rows = []
    for name in controllers.CONTROLLER_NAMES:
        cls = controllers._CLASSES[name]
        doc = inspect.getdoc(cls) or ""
        first = " ".join(doc.split("\n\n", 1)[0].split())
        model = "yes" if name in controllers.MODEL_BASED else ""
        rows.append([f"`{name}`", f"`{cls.__name__}`", model, first])
    return _table(["name", "class", "needs a model", "what"], rows)


def _default(value: Any) -> str:
    return "none" if value is None else str(value)


def knobs() -> str:
    from delta_pin.sweep.knobs import KNOBS, MODEL_ERROR_FIELDS

    rows = [[f"`{k.name}`", _default(k.default), k.help] for k in KNOBS.values()]
    rows.append(
        [
            "`controller_options.<name>`",
            "",
            "a keyword of the controller's class (`kp`, `order`, `gamma`, ...)",
        ]
    )
    rows.append(
        [
            "`model_error.<field>`",
            "0",
            f"relative error r of a `DeltaParameters` field ({', '.join(MODEL_ERROR_FIELDS)}) "
            "in the model of the model-based controllers: field x (1 + r)",
        ]
    )
    return _table(["knob", "default", "meaning"], rows)


def _interval(a: float, b: float, end: float) -> str:
    return f"{a:g}-{'end' if b >= end else f'{b:g}'}"


def schedules() -> str:
    from delta_pin.sim.schedules import PAYLOAD_SCHEDULES, schedule_intervals
    from delta_pin.trajectory import default_cycle

    cycle = default_cycle()
    rows = []
    for s in PAYLOAD_SCHEDULES.values():
        if s.seeded:
            on = "drawn"
        else:
            iv = schedule_intervals(s.name, cycle)
            on = ", ".join(
                "0-end" if (a == 0 and b >= cycle.duration) else f"{a:g}-{b:g}" for a, b in iv
            )
        rows.append([f"`{s.name}`", s.description, on])
    return _table(["schedule", "load on", "default cycle [s]"], rows)


def _coordinate(v: float) -> str:
    return "0" if v == 0 else f"{v:.2f}"


def _small(v: float) -> str:
    """1.2e-3 rather than 1.2e-03."""
    mantissa, exponent = f"{v:.1e}".split("e")
    return f"{mantissa}e{int(exponent)}"


def default_cycle_table() -> str:
    from delta_pin.trajectory import default_cycle

    rows = []
    for seg in default_cycle().timeline:
        label = seg.name.replace("_", " ")
        if seg.kind == "rest":
            label = f"**{label}** (rest)"
        to = "" if seg.kind == "rest" else "(" + ", ".join(f"{v:g}" for v in seg.x_end) + ")"
        time = f"{round(seg.t_start, 6):g}-{round(seg.t_end, 6):g}"
        rows.append([seg.index, label, to, f"{seg.duration:g}", time, "yes" if seg.payload else ""])
    return _table(
        ["#", "segment", "to [m]", "duration [s]", "time [s]", "payload (scenario 2)"], rows
    )


def bounds() -> str:
    from delta_pin.robot.parameters import BOUNDS, bound_text

    # the joint conditions beyond a field's own range (DeltaParameters checks them)
    extra = {"L_c": ", and at most L", "I_arm": ", and at least m_a L_c^2"}
    groups: dict[str, list[str]] = {}
    for name in BOUNDS:
        groups.setdefault(bound_text(name) + extra.get(name, ""), []).append(name)
    rows = ([", ".join(f"`{n}`" for n in names), text] for text, names in groups.items())
    return _table(["fields", "bounds"], rows)


def parameters() -> str:
    """The paper's robot, ``DeltaParameters.paper()``: each field, its value, its unit, where
    it comes from (the docstring's "(Table I: ...)" marks) and what it is."""
    import dataclasses
    import math

    from delta_pin.robot.parameters import DeltaParameters, bound_text

    doc = inspect.getdoc(DeltaParameters) or ""
    described: dict[str, str] = {}
    for m in re.finditer(r"^    ([\w, ]+): (.*(?:\n        .*)*)", doc, re.MULTILINE):
        for name in m.group(1).split(", "):
            described[name] = " ".join(m.group(2).split())
    paper = DeltaParameters.paper()
    rows = []
    for field in dataclasses.fields(paper):
        value = getattr(paper, field.name)
        unit = re.split(r"[\])] ", bound_text(field.name), maxsplit=1)[-1]
        text = described[field.name]
        source = re.search(r"\((Table I{1,2}|paper): ", text)
        what = re.split(r" \[|\. (?=[A-Z])|: ", text, maxsplit=1)[0]
        shown = f"{value:g}"
        if unit == "rad":
            shown += f" ({math.degrees(value):g} deg)"
        rows.append(
            [
                f"`{field.name}`",
                shown,
                unit,
                {"paper": "the paper"}.get(source[1], source[1]) if source else "not in the paper",
                what,
            ]
        )
    return _table(["field", "value", "unit", "source", "what"], rows)


def _g(x: float, digits: int = 2) -> str:
    """x to ``digits`` significant digits, exponents without padding (1.5e-9, not 1.5e-09)."""
    return re.sub(r"e([+-])0*(\d)", lambda m: f"e{m[1].replace('+', '')}{m[2]}", f"{x:.{digits}g}")


def _relative(x: float) -> str:
    return f"{100 * x:.0f} %" if x >= 1e-3 else _g(x, 1)


def model_comparison() -> str:
    """``compare_models`` for both mass models of the full plant against the paper's model:
    the torque along the default cycle, M(q) and G(q) at 300 seeded workspace points."""
    from delta_pin import compare_models

    rows = []
    for mass_model in ("lumped", "distributed"):
        s = compare_models(mass_model=mass_model).summary
        tau, mass, grav = s["torque_along_path_N_m"], s["mass_matrix_kg_m2"], s["gravity_N_m"]
        rows.append(
            [
                f"`{mass_model}`",
                f"up to {_g(tau['max'])} N m ({_relative(tau['relative'])} of the peak)",
                f"up to {_relative(mass['relative_frobenius_max'])} "
                f"(mean {_relative(mass['relative_frobenius_mean'])})",
                f"up to {_g(grav['max'], 1)} N m",
            ]
        )
    header = ["full plant", "torque along the cycle", "M(q) (relative Frobenius)", "G(q)"]
    return _table(header, rows)


# --- the tools (docs/tools.toml) ---------------------------------------------------------


def _tools() -> list[dict[str, str]]:
    tools: list[dict[str, str]] = tomllib.loads(TOOLS.read_text(encoding="utf-8"))["tool"]
    return tools


def tools() -> str:
    rows = (
        [
            t["tool"],
            t["version"],
            t["works"],
            ", ".join(t.get("tested_by", [])),
            t.get("fails", ""),
            t.get("upstream", ""),
        ]
        for t in _tools()
    )
    header = ["tool", "version", "works (measured)", "tested by", "fails, and why", "upstream"]
    return _table(header, rows)


def tool_sections() -> str:
    """One section per tool: its version, what works, the tests, what fails, where more is."""
    out = []
    for t in _tools():
        lines = [f"### {t['tool']}", "", f"**Version:** {t['version']}.", ""]
        lines += [f"**Works:** {t['works']}.", ""]
        if t.get("tested_by"):
            tests = ", ".join(f"`{x}`" for x in t["tested_by"])
            lines += [f"**Tested by:** {tests}.", ""]
        if t.get("fails"):
            lines += [f"**Fails, and why:** {t['fails']}.", ""]
        if t.get("upstream"):
            lines += [f"**Upstream:** {t['upstream']}.", ""]
        if t.get("more"):
            lines += [f"More: {t['more']}.", ""]
        out.append("\n".join(lines))
    return "\n".join(out)


def tools_short() -> str:
    rows = ([t["tool"], t["version"], t["short"]] for t in _tools())
    return _table(["tool", "version", "works"], rows)


# --- the paper's tables beside ours (docs/results/reproduce.json) -----------------------


def _reproduce() -> Any:
    return _json(RESULTS / "reproduce.json")


def _beside(ours: float, theirs: float | None, percent: bool) -> str:
    """Our figure, and the paper's in parentheses when there is one."""
    form = "{:.1f} %" if percent else "{:.4f}"
    text = form.format(ours)
    return text if theirs is None else f"{text} ({form.format(theirs)})"


def paper_tables() -> str:
    """Tables IV and V: both plants, ours beside the paper's (on the paper's own plant)."""
    data = _reproduce()
    rows = []
    for plant, scenarios in data["tables"].items():
        for scenario, entries in scenarios.items():
            for e in entries:
                paper = data["paper_tables"][scenario][e["controller"]]
                if plant != "simplified":
                    paper = dict.fromkeys(paper)
                pd = e["controller"] == "pd"
                rows.append(
                    [
                        plant,
                        scenario,
                        "PD" if pd else "PD + BSNN",
                        _beside(e["rmse_c_cm"], paper["rmse_c_cm"], False),
                        ""
                        if pd
                        else _beside(
                            e["improvement_c_percent"], paper["improvement_c_percent"], True
                        ),
                        _beside(e["rmse_j_deg"], paper["rmse_j_deg"], False),
                        ""
                        if pd
                        else _beside(
                            e["improvement_j_percent"], paper["improvement_j_percent"], True
                        ),
                    ]
                )
    header = [
        "plant",
        "scenario",
        "controller",
        "RMSE_C [cm] (paper)",
        "improvement (paper)",
        "RMSE_J [deg] (paper)",
        "improvement (paper)",
    ]
    return _table(header, rows)


def rest_errors() -> str:
    data = _reproduce()
    rows, names = [], []
    for plant, scenarios in data["rest_errors"].items():
        for scenario, rests in scenarios.items():
            cells = []
            for r in rests:
                if len(names) < len(rests):
                    names.append(f"{r['rest']} ({r['duration_s']:g} s)")
                e = r["joint_error_deg"]
                loaded = " (loaded)" if r["payload"] else ""
                cells.append(f"{e['pd']:.3f}{loaded} -> {_small(e['pd-bsnn'])}")
            rows.append([plant, scenario, *cells])
    return _table(["plant", "scenario", *names], rows)


def study_baselines() -> str:
    """The full plant's rows of ``reproduce --study`` (docs/results/study.json)."""
    entries = [e for e in _json(RESULTS / "study.json")["entries"] if e["plant"] == "full"]
    cases = list(dict.fromkeys(e["case"] for e in entries))
    by = {(e["case"], e["scenario"]): e for e in entries}
    rows = []
    for case in cases:
        cells = []
        for scenario in (1, 2):
            e = by[(case, scenario)]
            if e["diverged"]:
                cells.append(f"diverged at {e['time_s']:.1f} s")
            elif case == "PD":
                cells.append(f"{e['rmse_j_deg']:.4f}")
            else:
                cells.append(f"{e['rmse_j_deg']:.4f} ({e['improvement_j_percent']:.1f} %)")
        e2 = by[(case, 2)]
        cells.append("" if e2["diverged"] else f"{e2['rest_errors_deg']['place']:.2g}")
        rows.append([case, *cells])
    header = ["controller", "scenario 1", "scenario 2", "end of the place rest, s2 [deg]"]
    return _table(header, rows)


# --- the studies' summaries (docs/studies/*.json) -------------------------------------


def study_speed() -> str:
    data = _json(STUDIES / "speed.json")
    controllers = ["PD", "PD + BSNN", "PID", "CT-paper", "CT-full"]
    rows = []
    scales = sorted({int(k.split("/")[1]) for k in data["model_gap"] if k.startswith("s1/")})
    for s in scales:
        gap = data["model_gap"][f"s1/{s}"]
        rmse = [f"{data['tracking'][f's1/{s}/{c}']['rmse']:.4g}" for c in controllers]
        rows.append(
            [
                s,
                f"{gap['peak_acceleration_m_s2']:.1f}",
                f"{gap['gap_N_m']:.3f} ({gap['gap_relative_percent']:.1f} %)",
                *rmse,
            ]
        )
    header = ["s", "peak acc. [m/s^2]", "model gap [N m] (of peak)", *controllers]
    return _table(header, rows)


def study_robustness() -> str:
    data = _json(STUDIES / "robustness.json")
    rows = []
    for name, d in data.items():
        r, w = d["rmse_joint_deg"], d["worst_rest_error_deg"]
        rows.append(
            [
                name,
                d["cases"],
                d["diverged"] + d["errors"],
                f"{r['median']:.3g} ({r['p5']:.3g}-{r['p95']:.3g})",
                f"{w['median']:.3g} / {w['max']:.3g}",
            ]
        )
    header = [
        "controller",
        "cases",
        "diverged",
        "RMSE_J median (5-95 %) [deg]",
        "worst end-of-rest error median / max [deg]",
    ]
    return _table(header, rows)


def study_scenario2() -> str:
    from delta_pin.paper.data import PAPER_TABLES

    data = _json(STUDIES / "scenario2.json")
    keys = [k.split("/", 1)[1] for k in data if k.startswith("full/")]
    order = ["scenario 1", "cycle", "always", "moves", "transfer", "mid-move", "intervals"]
    rows = []
    for name in order + [k for k in keys if k.startswith("random")]:
        d = data[f"full/{name}"]
        label = name if name == "scenario 1" else f"`{name}`"
        rows.append(
            [
                label,
                f"{100 * d['load_fraction']:.0f} %",
                f"{d['pd_rmse_joint_deg']:.4f}",
                f"{d['pd_ratio_to_scenario1']:.3f}",
                f"{d['improvement_joint_percent']:.1f} %",
                f"{d['improvement_cartesian_percent']:.1f} %",
            ]
        )
    p1, p2 = PAPER_TABLES[1], PAPER_TABLES[2]
    rows.append(
        [
            "**paper** (Tables IV, V)",
            "?",
            f"{p2['pd'].rmse_j_deg:.4f}",
            f"{p2['pd'].rmse_j_deg / p1['pd'].rmse_j_deg:.3f}",
            f"{p2['pd-bsnn'].improvement_j:.1f} %",
            f"{p2['pd-bsnn'].improvement_c:.1f} %",
        ]
    )
    header = [
        "full plant",
        "load on",
        "PD RMSE_J [deg]",
        "PD / scenario 1",
        "improvement RMSE_J",
        "improvement RMSE_C",
    ]
    return _table(header, rows)


def _span(values: Iterable[float], fmt: str, unit: str = "") -> str:
    """ "a to b" (with the unit after b), or one value when they agree at that format."""
    v = sorted(values)
    a, b = format(v[0], fmt), format(v[-1], fmt)
    return f"{a}{unit}" if a == b else f"{a} to {b}{unit}"


def study_timing() -> str:
    """Study 5's headline findings, from docs/studies/timing.json
    (``python -m delta_pin.timing.study --out docs/studies``)."""
    data = _json(STUDIES / "timing.json")
    spec, head, dp = data["spec"], data["headline"], data["default_path"]
    cases = [c for c in data["cases"] if "infeasible" not in c]
    infeasible = [c for c in data["cases"] if "infeasible" in c]
    lo, hi = head["cycle_time_range_full_s"]
    ratio = [c["full_over_uniform"] for c in cases if c["full_over_uniform"] is not None]
    by_payload = {}
    for c in cases:
        by_payload.setdefault(c["payload_kg"], []).append(c["time_gained_percent"])
    gained = "; ".join(
        f"{_span(v, '.1f', ' %')} at {m:g} kg" for m, v in sorted(by_payload.items())
    )
    lines = [
        f"- **Time-optimal against uniform scaling.** Over the {len(cases)} feasible cases "
        f"(limits {_span(spec['torque_limits_N_m'], 'g')} N m, payloads "
        f"{_span(spec['payloads_kg'], 'g')} kg, {spec['grid']} grid intervals a move) the full "
        f"model's plans run the test path in {lo:.3f} s to {hi:.3f} s, "
        f"{_span([100 * (1 - r) for r in ratio], '.0f', ' %')} shorter than the best uniform "
        "time scaling of its quintic moves within the same limits.",
        "- **The price of the simplified model.** The full model's plans are "
        + _span(
            [head["smallest_time_gained_percent"], head["largest_time_gained_percent"]],
            ".1f",
            " %",
        )
        + f" shorter than the paper model's plans of the same path and limits ({gained}).",
        "- **Safe but slow.** Replayed through the full model on the ten-times-finer grid, the "
        "paper model's plans have a peak |tau| / limit - 1 of "
        f"{head['paper_plan_least_peak_over_limit_percent']:+.2f} % to "
        f"{head['paper_plan_peak_over_limit_percent']:+.3f} % (the paper's model "
        "overestimates the torques along this path); the full model's own plans pass the "
        f"limits by at most {head['full_plan_peak_over_limit_percent']:.4f} % between the "
        "planner's grid points.",
    ]
    if infeasible:
        names = ", ".join(f"{c['torque_limit_N_m']:g}" for c in infeasible) + " N m"
        masses = sorted({c["payload_kg"] for c in infeasible})
        lines.append(
            f"- **Infeasible:** {names} with {', '.join(f'{m:g}' for m in masses)} kg (the "
            "motors cannot hold the platform somewhere on the path)."
        )
    quick = [r for r in dp["rows"] if r["motion_time_full_s"] < dp["default_motion_time_s"]]
    if quick:
        r = min(quick, key=lambda r: r["torque_limit_N_m"])
        lines.append(
            f"- **The default cycle's moves** ({dp['payload_kg']:g} kg from pick to place, rests "
            f"kept) take {dp['default_motion_time_s']:.1f} s with their quintic timing and need "
            f"{dp['default_timing_peak_torque_N_m']:.2f} N m on the full model; within "
            f"{r['torque_limit_N_m']:g} N m the time-optimal timing runs them in "
            f"{r['motion_time_full_s']:.3f} s "
            f"({dp['default_motion_time_s'] / r['motion_time_full_s']:.1f} times as fast)."
        )
    over: dict[tuple[str, str], list[float]] = {}
    for c in cases:
        for plan, runs in c["closed_loop"].items():
            for run in runs:
                if not run["saturated"]:
                    key = (run["controller"], plan)
                    over.setdefault(key, []).append(100 * run["over_fraction"])
    controllers = sorted({k[0] for k in over})
    if controllers:
        shares = "; ".join(
            f"`{name}` {_span(over[(name, 'full')], '.0f', ' %')} on the full model's plans, "
            f"{_span(over[(name, 'paper')], '.0f', ' %')} on the paper model's"
            for name in controllers
        )
        lines.append(
            "- **No margin left for feedback.** On the full plant (its torque saturation off), "
            f"the share of control periods whose commanded torque passes a limit: {shares}."
        )
    lines.append(
        f"\nWritten from `docs/studies/timing.json` "
        f"(`python -m delta_pin.timing.study --out docs/studies`, {data['wall_time_s']:.0f} s of "
        f"wall time; toppra {data['versions'].get('toppra', '?')}).\n"
    )
    return "\n".join(lines) + "\n"


# --- benchmark results files --------------------------------------------------------


def _made_by(name: str) -> str:
    """The line under a table written from ``docs/results/NAME.json``: the file, the command
    that wrote it and the machine it ran on (scripts/results_file.py records them)."""
    m = _json(RESULTS / f"{name}.json")["made_by"]
    load = m["load_average_1_5_15_min"][0]
    return (
        f"\nWritten from `docs/results/{name}.json` (`{m['command']}`; {m['cpu_count']} CPUs, "
        f"load average {load:g}; Python {m['versions']['python']}, pin "
        f"{m['versions'].get('pin', '?')}).\n"
    )


def kinematics_cost() -> str:
    """``bench_kinematics.py --json``: microseconds per point, one point and vectorised."""
    data = _json(RESULTS / "bench_kinematics.json")
    names = {
        "inverse_kinematics": "inverse kinematics",
        "forward_kinematics": "forward kinematics",
        "jacobian": "Jacobian",
    }
    ops = data["operations"]
    rows = [
        [label, f"{ops[k]['one_point_us']:.3g}", f"{ops[k]['vectorised_us_per_point']:.2g}"]
        for k, label in names.items()
    ]
    lean = ops["forward_kinematics"]["one_point_lean_float_path_us"]
    rows.append(["forward kinematics, `forward_kinematics_one` (floats)", f"{lean:.2g}", ""])
    ref = ops["joint_reference"]
    table = _table(
        ["operation", "one point [us]", f"vectorised over {data['points']:g} points [us]"], rows
    )
    samples = ref["points"]
    table += "\n" + _table(
        ["a reference's joints: q, dq/dt, d2q/dt2", f"over {samples:g} samples [us a sample]"],
        [
            ["`joint_reference` (chain by chain)", f"{ref['us_per_sample']:.2g}"],
            ["`inverse_kinematics` then `joint_rates`",
             f"{ref['ik_then_joint_rates_us_per_sample']:.2g}"],
        ],
    )  # fmt: skip
    return table + _made_by("bench_kinematics")


def plant_cost() -> str:
    """``bench_plant.py --json``: each plant's step against its bare dynamics calls."""
    data = _json(RESULTS / "bench_plant.json")
    full, simple = data["full_plant"], data["simplified_plant"]
    semi = full["semi-implicit"]
    wall = data["run_10_s_1_kHz_rk4_pd_held_wall_s"]
    rows = [
        [
            "FullPlant step / one bare `pin.constraintDynamics` call, semi-implicit "
            "(1 call a step; target 1.3)",
            f"**{semi['step_over_bare_call']:.2f}** ({semi['step_us']:.1f} us against "
            f"{semi['bare_call_us']:.1f} us)",
        ],
        [
            "FullPlant step / its bare calls, midpoint (2 calls) and RK4 (4 calls)",
            f"{full['midpoint']['step_over_its_bare_calls']:.2f} and "
            f"{full['rk4']['step_over_its_bare_calls']:.2f} per call",
        ],
        [
            "SimplifiedPlant step / its bare `PaperModel.forward_floats` calls, semi-implicit, "
            "midpoint and RK4",
            ", ".join(f"{simple[i]['step_over_its_bare_calls']:.2f}" for i in simple),
        ],
        [
            "`PaperModel.forward_dynamics`",
            f"{data['paper_model_forward_dynamics_us']:.0f} us a call",
        ],
        [
            "10 s at 1 kHz, PD-held, RK4: simplified plant / full plant",
            f"{wall['simplified']:.2f} s / {wall['full']:.2f} s wall",
        ],
    ]
    return _table(["quantity", "one run"], rows) + _made_by("bench_plant")


def batch_throughput() -> str:
    """``bench_batch.py --json``: robot-seconds per wall second of N cases at once, against
    the single-case loop and MuJoCo's rollout in the same run; memory and first compile."""
    data = _json(RESULTS / "bench_batch.json")
    single, mj = data["single_case_loop_robot_s_per_s"], data["mujoco_rollout_robot_s_per_s"]
    rows = data["batch"]

    def cells(key: str, scale: float | None = None) -> list[str]:
        """Each N's figure (a ratio to ``scale`` when given); empty where not measured."""
        values = [r[key] for r in rows]
        if scale is None:
            return ["" if v is None else f"{v:.0f}" for v in values]
        return ["" if v is None else f"{v / scale:.1f}" for v in values]

    header = ["N cases at once", *(f"{r['n_cases']:g}" for r in rows)]
    table = [
        ["robot-s per wall-s, every signal recorded", *cells("recorded_robot_s_per_s")],
        [f"times the single-case loop ({single:.3g})", *cells("recorded_robot_s_per_s", single)],
        ["robot-s per wall-s, metrics only (as sweeps run)", *cells("not_recorded_robot_s_per_s")],
        ["times the single-case loop, metrics only", *cells("not_recorded_robot_s_per_s", single)],
    ]
    if mj:
        table.append([f"times MuJoCo's rollout of our MJCF ({mj:.3g}, N = 100), metrics only",
                      *cells("not_recorded_robot_s_per_s", mj)])  # fmt: skip
    text = _table(header, table)
    again = data["n1_second_case_robot_s_per_s"]
    memory = data["memory_not_recorded"]
    lines = [
        f"- {data['threads']} threads, {data['case_duration_s']:g} s of robot time a case; the "
        f"bare `pin.constraintDynamics` floor of the single-case loop: "
        f"{data['constraint_dynamics_floor_robot_s_per_s']:.3g} robot-s per wall-s.",
    ]
    if again is not None:
        lines.append(
            f"- N = 1 is the first case of its cycle (its reference sampled); a second case of "
            f"the same cycle (the reference from the store): {again:.0f} robot-s per wall-s, "
            f"{again / single:.1f} times the single-case loop."
        )
    held = "; ".join(f"{m['kB_per_case']:.3g} kB a case at N = {m['n_cases']:g}" for m in memory)
    lines.append(f"- Memory without recording: {held}.")
    if data["first_use_compile_s"] is not None:
        lines.append(
            f"- First use in a fresh process with an empty cache (compile): "
            f"{data['first_use_compile_s']:.0f} s."
        )
    lines.append("- Against the engine's targets: " + "; ".join(_batch_targets(data)) + ".")
    return text + "\n" + "\n".join(lines) + "\n" + _made_by("bench_batch")


def _batch_targets(data: dict[str, Any]) -> list[str]:
    """The throughput table's figures beside the targets set for the engine (issue 18):
    N = 1000 metrics only >= 150 times the single-case loop and >= 25 times MuJoCo's
    rollout, N = 1 >= 20 times, memory <= 2 kB a case, first compile <= 30 s."""
    single, mj = data["single_case_loop_robot_s_per_s"], data["mujoco_rollout_robot_s_per_s"]
    by_n = {r["n_cases"]: r for r in data["batch"]}

    def verdict(value: float, target: float, more: bool = True) -> str:
        return "met" if (value >= target if more else value <= target) else "missed"

    out = []
    if 1000 in by_n:
        k = by_n[1000]["not_recorded_robot_s_per_s"] / single
        out.append(f"N = 1000 {k:.0f} times the single-case loop (150: {verdict(k, 150)})")
        if mj:
            m = by_n[1000]["not_recorded_robot_s_per_s"] / mj
            out.append(f"{m:.0f} times MuJoCo's rollout (25: {verdict(m, 25)})")
    if 1 in by_n:
        first = by_n[1]["not_recorded_robot_s_per_s"] / single
        again = data["n1_second_case_robot_s_per_s"]
        if again is None:
            out.append(f"N = 1 {first:.1f} times (20: {verdict(first, 20)})")
        else:
            second = again / single
            out.append(f"N = 1 {first:.1f} times for the first case of a cycle, {second:.1f} for "
                       f"a second (20: {verdict(first, 20)}, {verdict(second, 20)})")  # fmt: skip
    big = max(data["memory_not_recorded"], key=lambda m: m["n_cases"])
    out.append(f"memory {big['kB_per_case']:.3g} kB a case at N = {big['n_cases']:g} "
               f"(2: {verdict(big['kB_per_case'], 2.0, more=False)})")  # fmt: skip
    if data["first_use_compile_s"] is not None:
        c = data["first_use_compile_s"]
        out.append(f"first compile {c:.0f} s (30: {verdict(c, 30.0, more=False)})")
    return out


def sweep_throughput() -> str:
    """``bench_sweep.py --json``: cases per minute on 1 and 2 workers, pool and Dask."""
    data = _json(RESULTS / "bench_sweep.json")
    rows = []
    for engine, e in data["engines"].items():
        one, two = e["1_workers"], e["2_workers"]
        ok = min(r["rows_by_status"].get("ok", 0) for r in (one, two))
        rows.append(
            [
                {"pool": "pool", "dask": "Dask"}[engine],
                f"{one['cases_per_min']:.0f} ({one['steady_cases_per_min']:.0f})",
                f"{two['cases_per_min']:.0f} ({two['steady_cases_per_min']:.0f})",
                f"**{e['2_vs_1_whole_session']:.2f}** ({e['2_vs_1_steady_state']:.2f})",
                f"{one['cores_used']:.2f} / {two['cores_used']:.2f}",
                f"{one['load_average_before_after'].split('/')[0]} to "
                f"{two['load_average_before_after'].split('-> ')[1].split('/')[0]}",
                f"{ok} of {data['cases']}",
            ]
        )
    header = [
        "engine",
        "1 worker [cases/min] (steady state)",
        "2 workers [cases/min] (steady state)",
        "2 vs 1, whole session (steady state)",
        "cores the workers got, 1 / 2",
        "load average (1 min)",
        "rows ok",
    ]
    same = "the same" if data["identical_rows"] else "NOT the same"
    return (
        _table(header, rows)
        + f"\n{data['cases']} cases of {data['robot_time_s']:g} s of robot time on the "
        f"{data['engine']} engine; the four runs gave {same} rows.\n" + _made_by("bench_sweep")
    )


def timing_cost() -> str:
    """``bench_timing.py --json``: a plan's wall time against the grid samples, both models,
    and the cost of one inverse dynamics call."""
    import math

    data = _json(RESULTS / "bench_timing.json")
    rows = []
    for model, plans in data["plans_best_wall"].items():
        prev = None
        for p in plans:
            n, t = p["samples_per_plan"], p["plan_s"]
            slope = "" if prev is None else f"{math.log(t / prev[1]) / math.log(n / prev[0]):.2f}"
            rows.append(
                [model, p["grid_intervals_per_move"], n, f"{t:.3f}", f"{1e3 * t / n:.3f}", slope]
            )
            prev = (n, t)
    header = ["model", "grid", "samples", "plan [s]", "ms / sample", "local exponent"]
    calls = data["inverse_dynamics"]
    per_point = "; ".join(
        f"{m}: {c['call_us']:.1f} us a call, {c['calls_per_grid_point'] * c['call_us'] / 1e3:.3f} "
        "ms a grid point"
        for m, c in calls.items()
    )
    fits = []
    for model, plans in data["plans_best_wall"].items():
        a, b = plans[0], plans[-1]
        k = math.log(b["plan_s"] / a["plan_s"]) / math.log(
            b["samples_per_plan"] / a["samples_per_plan"]
        )
        fits.append(
            f"{model}: {b['plan_s'] / a['plan_s']:.1f}x the time for "
            f"{b['samples_per_plan'] / a['samples_per_plan']:.1f}x the samples (exponent {k:.2f})"
        )
    return (
        _table(header, rows)
        + f"\nThe {data['path']} path at {data['plan_torque_limit_N_m']:g} N m and "
        f"{data['plan_payload_kg']:g} kg, best of {data['repeat_calls']}; from the first grid to "
        f"the last, {'; '.join(fits)}. Inverse dynamics ({data['inverse_dynamics_payload_kg']:g} "
        f"kg): {per_point}.\n" + _made_by("bench_timing")
    )


def timing_schemes() -> str:
    """``bench_timing.py --json``: toppra's two discretisations of the torque constraint."""
    data = _json(RESULTS / "bench_timing.json")
    rows = [
        [
            r["scheme"],
            r["grid_intervals_per_move"],
            f"{r['cycle_s']:.5f}",
            f"{r['peak_over_limit_percent']:.4f}",
            f"{100 * r['samples_over_limit_fraction']:.2f}",
        ]
        for r in data["schemes"]
    ]
    header = ["scheme", "grid", "cycle [s]", "peak over the limit [%]", "samples over [%]"]
    return (
        _table(header, rows) + f"\nThe test path at {data['schemes_torque_limit_N_m']:g} N m and "
        f"{data['schemes_payload_kg']:g} kg; the torques recomputed by the full model on the "
        "ten-times-finer grid.\n" + _made_by("bench_timing")
    )


def _mujoco_part(title: str) -> str:
    text = MUJOCO_RESULTS.read_text(encoding="utf-8")
    return text.split(title, 1)[1].split("\n\n", 1)[0]


EXTRAPOLATED = r"dt = ([\d.e-]+) s; order ([\d.]+) extrapolates to dt ~ ([\d.e-]+) s, ~([\d.]+)"


def mujoco_matched_accuracy() -> str:
    """Section (a) of benchmarks/RESULTS_mujoco.txt: each scheme at the largest step with
    error <= the tolerance (or where order 1 extrapolates it), and the ratios ours / MuJoCo."""
    part = _mujoco_part("(a) Cost per simulated second")
    calls = {"midpoint": "2 calls a step", "rk4": "4 calls; the default"}
    rows, costs = [], {}
    for line in part.splitlines():
        words = line.split()
        if len(words) < 3 or words[0] not in ("ours", "MuJoCo"):
            continue
        sim, integ = words[0], words[1]
        label = f"{sim}, {'RK4' if integ == 'rk4' else integ}"
        if integ in calls and sim == "ours":
            label += f" ({calls[integ]})"
        if words[2] == "not":
            m = re.search(EXTRAPOLATED, line)
            assert m, line
            low, dt = 1e3 * float(m[1]), 1e6 * float(m[3])
            step = f"not reached down to {low:g} ms; ~{dt:g} us by order {m[2]}"
            rows.append([label, step, "> 1e-6", f"~{m[4]} (extrapolated)"])
        else:
            cost = float(words[4])
            costs[(sim, integ)] = cost
            mark = "**" if "selected" in line else ""
            step, err = f"{1e3 * float(words[2]):g} ms", _small(float(words[3]))
            rows.append([label, step, err, f"{mark}{cost:.3f}{mark}"])
    ratio = re.search(r"ratio ours / MuJoCo = .* = ([\d.]+) \(target (.*?)\)", part)
    pair = re.search(r"paired \((.*?)\): median ([\d.]+), range ([\d.]+) - ([\d.]+)", part)
    assert ratio and pair, part
    rows.append(
        [
            "**ours (selected) / MuJoCo (selected)**",
            "",
            "",
            f"**{ratio[1]}** (target {ratio[2]}; {pair[1]}: median {pair[2]}, "
            f"range {pair[3]} to {pair[4]})",
        ]
    )
    rk4 = costs[("ours", "rk4")] / costs[("MuJoCo", "RK4")]
    rows.append(["ours with the default RK4 / MuJoCo RK4", "", "", f"{rk4:.2f}"])
    header = [
        "at the largest step with error <= 1e-6 rad",
        "step",
        "error [rad]",
        "cost [s per simulated s]",
    ]
    return _table(header, rows)


def mujoco_work_precision() -> str:
    """Section (b) of benchmarks/RESULTS_mujoco.txt (``python benchmarks/bench_mujoco.py``'s
    output): error / cost per step, for the schemes the page compares."""
    part = _mujoco_part("(b) Work-precision")
    cells: dict[tuple[str, float], str] = {}
    for line in part.splitlines()[2:]:
        words = line.split()
        if len(words) >= 5 and words[0] in ("ours", "MuJoCo") and "(the" not in line:
            err, cost = float(words[3]), float(words[4])
            cells[(f"{words[0]} {words[1]}", float(words[2]))] = f"{_small(err)} / {cost:.3f}"
    columns = ["ours midpoint", "ours rk4", "ours semi-implicit", "MuJoCo RK4", "MuJoCo Euler"]
    steps = sorted({s for c, s in cells if c == "ours midpoint"}, reverse=True)
    rows = [[f"{1e3 * s:g} ms", *(cells[(c, s)] for c in columns)] for s in steps]
    header = [
        "step",
        "ours midpoint",
        "ours RK4",
        "ours semi-implicit",
        "MuJoCo RK4",
        "MuJoCo Euler",
    ]
    return _table(header, rows)


# --- the agreements (docs/results/agreements.json, scripts/agreements.py) ---------------


def _agreements(section: str) -> Any:
    return _json(RESULTS / "agreements.json")[section]


def inverse_dynamics_checks() -> str:
    """tests/dynamics/test_inverse_dynamics.py's checks, by their own functions."""
    d = _agreements("inverse_dynamics")
    w = d["external_wrench"]
    rows = [
        [
            "the torques, fed to `FullPlant`'s constrained forward dynamics, give back ddq "
            "(no payload, and a 1 kg box)",
            f"{_g(d['forward_dynamics_ddq_rad_s2'])} rad/s^2",
        ],
        [
            "closure forces against `FullPlant`'s `lambda_c` (rotated)",
            f"{_g(d['closure_forces_N'])} N",
        ],
        [
            "`lumped` model against `PaperModel.inverse_dynamics`, 0.7 kg payload (asserted 1e-6)",
            f"{_g(d['lumped_vs_paper_model_0_7_kg_N_m'])} N m",
        ],
        [
            "at rest (0 and 1 kg), the six forces against (m_p + payload) g; their moment about "
            "the centre; the plant held by the torques",
            f"{_g(d['rest_force_balance_N'])} N; {_g(d['rest_moment_N_m'])} N m; "
            f"ddq {_g(d['rest_held_ddq_rad_s2'])} rad/s^2",
        ],
        [
            "an external wrench: forces balance weight - F, moments -M; extra torque -J^T F",
            f"{_g(w['force_N'])} N; {_g(w['moment_N_m'])} N m; {_g(w['torque_N_m'])} N m",
        ],
        [
            "MuJoCo (`delta.xml`) held at pick by the `statics` torques (examples/mujoco_mjcf.py; "
            "tests/test_examples.py runs 0.2 s, asserted 1e-8)",
            f"motors move {_g(d['mujoco_held_at_pick_0_5_s_motor_drift_rad'])} rad in 0.5 s",
        ],
    ]
    return _table(["check", "agreement"], rows) + _made_by("agreements")


def mjcf_cross_checks() -> str:
    """tests/robot/test_mjcf.py's cross-checks, by their own functions."""
    d = _agreements("mjcf")
    readings = d["pinocchio_mjcf_vs_urdf"].values()
    mass = max(r["total_mass_kg"] for r in readings)
    dyn = max(max(r["mass_matrix_kg_m2"], r["bias_N_m"], r["gravity_N_m"]) for r in readings)
    motors = max(r["motor_accelerations_rad_s2"] for r in readings)
    mj, pp = d["mujoco_vs_urdf"], d["pick_and_place_2_s_rad"]
    rows = [
        [
            "Pinocchio from our MJCF vs our URDF + YAML (both anchorings, two robots): mass; "
            "M(q), bias, gravity",
            f"{_g(mass, 1)} kg; {_g(dyn, 1)} (SI)",
        ],
        ["same, constrained forward dynamics (motor accelerations)", f"{_g(motors)} rad/s^2"],
        [
            "MuJoCo vs our model: M(q) with armature; bias forces",
            f"{_g(mj['mass_matrix_kg_m2'], 1)} kg m^2; {_g(mj['bias_N_m'], 1)} N m",
        ],
        [
            "MuJoCo vs `FullPlant`, PD-held pick-and-place over 2 s, RK4 at 0.1 ms both",
            f"{_g(pp['matched_baumgarte'])} rad ({_g(pp['default_baumgarte'])} with our default "
            "Baumgarte gains)",
        ],
        [
            "same over the whole 9.8 s default cycle (slow test)",
            f"{_g(d['default_cycle_9_8_s_rad'])} rad",
        ],
    ]
    return _table(["what", "agreement"], rows) + _made_by("agreements")


def kernel_agreement() -> str:
    """tests/batch/test_kernels.py's closed form against FullModel, per robot and mass model."""
    d = _agreements("kernels")
    rows = []
    for key, w in d["max_relative_difference"].items():
        robot, mass_model = key.split("/")
        cells = [f"{_g(w['none'][q])} / {_g(w['payload'][q])}" for q in ("M", "bias", "G", "ddq")]
        rows.append([f"{robot}, {mass_model}", "none / with", *cells])
    header = ["robot, mass model", "payload", "M", "C dq", "G", "ddq"]
    spread = d["random_inertias_max_relative_difference"].values()
    inertias = ", ".join(
        f"{_g(max(w[q] for w in spread))} ({label})"
        for q, label in (("M", "M"), ("bias", "C dq"), ("G", "G"))
    )
    plant = d["forward_dynamics_vs_full_plant_max_relative_difference"].values()
    states = set(d["forward_dynamics_vs_full_plant_states"].values())
    return (
        _table(header, rows) + "\nWith random inertias on every body (two robots, 60 states each): "
        f"{inertias}. ddq against `FullPlant.forward_dynamics`: {_g(min(plant), 1)} to "
        f"{_g(max(plant), 1)} ({'/'.join(str(n) for n in sorted(states))} states per case).\n"
        + _made_by("agreements")
    )


def closure_drift() -> str:
    """tests/dynamics/test_dynamics.py's drift run for each integrator at 1 ms."""
    d = _agreements("closure_drift")
    label = {
        "rk4": ("RK4 + Baumgarte (default)", "4 dynamics calls"),
        "rk4-motors": (
            "RK4 in motor coordinates, the tree closed at every stage",
            "4 calls + 4 closed-form assemblies",
        ),
        "semi-implicit": ("semi-implicit Euler + Baumgarte", "1 call"),
        "semi-implicit+projection": (
            "semi-implicit Euler + exact projection every step",
            "1 call + the projection",
        ),
    }
    rows = [
        [
            name,
            f"{_g(d[key]['moving_60_s_m'])} m",
            f"{_g(d[key]['holding_still_10_s_m'])} m",
            f"{calls}: {d[key]['pd_held_step_us']:.0f} us",
        ]
        for key, (name, calls) in label.items()
    ]
    header = [
        "integrator at 1 ms",
        "closure drift, moving 60 s with payload changes",
        "holding still 10 s",
        "cost of a PD-held step",
    ]
    return _table(header, rows) + _made_by("agreements")


def cycle_scaling() -> str:
    """The scaled default cycle per robot size (tests/trajectory/test_default_cycle_scaling.py)."""
    rows = []
    for name, f in _agreements("cycle_scaling").items():
        x, _, z = f["pick_m"]
        lo, hi = f["joints_min_max_deg"]
        rows.append(
            [
                name,
                ", ".join(f"{v:g}" for v in f["lengths_L_l_Rb_Rp_m"]),
                f"{f['scale']:.4f}".rstrip("0").rstrip("."),
                f"({x:.4f}, 0, {z:.4f})",
                f"{f['peak_speed_m_s']:.2f}",
                f"{f['peak_joint_rate_rad_s']:.2f}",
                f"{lo:.0f} to {hi:.0f}",
            ]
        )
    header = [
        "robot",
        "L, l, Rb, Rp [m]",
        "s",
        "pick [m]",
        "peak speed [m/s]",
        "peak joint rate [rad/s]",
        "joints [deg]",
    ]
    return _table(header, rows) + _made_by("agreements")


def study_batch_speed() -> str:
    """``bench_studies.py --full --json``: a study's whole spec on the batch engine against a
    sample of its cases on the per-case path, in one run."""
    data = _json(RESULTS / "bench_studies.json")
    n, k = data["cases"], data["sample_cases"]
    per_case = data["sample_per_case_wall_s"] / k
    rows = [
        [
            f"the whole spec on the batch engine ({data['workers']} workers, chunks of "
            f"{data['chunk_cases']})",
            f"{data['whole_spec_batch_wall_s']:.1f} s",
            f"{data['whole_spec_batch_wall_s'] / n:.4f} s",
        ],
        [
            f"{k} of its cases on the per-case path, extrapolated to {n}",
            f"{data['per_case_extrapolated_wall_s'] / 60:.1f} min",
            f"{per_case:.3f} s",
        ],
        [
            "per-case path over the batch engine",
            f"**{data['per_case_extrapolated_over_whole_spec_batch']:.1f}**",
            "",
        ],
    ]
    counts = data["whole_spec_rows_by_status"]
    status = ", ".join(f"{counts.get(k, 0)} {k}" for k in ("ok", "diverged", "error"))
    return (
        _table(["", "wall time", "a case"], rows)
        + f"\n{n} cases, {data['whole_spec_robot_time_s']:g} s of robot time ({status}); on "
        "the sample, the two paths' metrics differ by at most "
        f"{data['largest_relative_metric_difference']:.1e} relative.\n" + _made_by("bench_studies")
    )


def kernel_cost() -> str:
    """``bench_batch_kernels.py --json``: microseconds a state of the closed-form kernels
    against Pinocchio's reduced dynamics of the full plant for the same quantities."""
    data = _json(RESULTS / "bench_batch_kernels.json")
    ops = {o["name"]: o["per_state_us"] for o in data["operations"]}
    rows = [[name, f"{us:.3g}"] for name, us in ops.items()]
    kernel = ops["kernel: M, C dq, G, X (one call)"]
    forward = ops["kernel: forward dynamics"]
    worst = data["largest_relative_difference_to_full_model"]
    n = data["states"]
    per_state = ops[f"kernel: forward_dynamics_batch, N={n}, 1 thread"]
    lanes = ops[f"kernel: forward_dynamics_lanes, N={n}, 1 thread"]
    lines = [
        f"- On one thread the lane kernel's forward dynamics, 16 states a vector loop, costs "
        f"{per_state / lanes:.1f} times less than state by state, to the same bits: a call of "
        f"its 16 lanes on one thread costs as much as {16 * lanes / per_state * 2:.1f} states "
        "one by one on two threads (the closed loop's fewest robots on the lanes, "
        "`lockstep.LANE_MIN`, is set from this).",
        f"- FullModel's three terms cost {ops['FullModel: M_r, C_r dq, G_r'] / kernel:.0f} times "
        f"one Python call of the kernel, `FullPlant.forward_dynamics` "
        f"{ops['FullPlant.forward_dynamics'] / forward:.0f} times the kernel's forward dynamics "
        "(a Python call includes numba's dispatch of its arrays; in the batch loop there is "
        "none).",
        f"- Largest relative difference to FullModel on 200 of the states: M {worst['M']:.2g}, "
        f"C dq {worst['C_dq']:.2g}, G {worst['G']:.2g}.",
    ]
    if data["cold_compile_s"] is not None:
        lines.append(
            f"- A cold compile of every kernel (empty cache, import included): "
            f"{data['cold_compile_s']:.0f} s."
        )
    return (
        _table(["operation", "us a state"], rows)
        + "\n"
        + "\n".join(lines)
        + "\n"
        + _made_by("bench_batch_kernels")
    )


#: Every table, by the name its markers carry.
TABLES: dict[str, Callable[[], str]] = {
    "plants": plants,
    "controllers": controllers_table,
    "knobs": knobs,
    "schedules": schedules,
    "default-cycle": default_cycle_table,
    "bounds": bounds,
    "parameters": parameters,
    "model-comparison": model_comparison,
    "tools": tools,
    "tools-short": tools_short,
    "tool-sections": tool_sections,
    "mujoco-work-precision": mujoco_work_precision,
    "mujoco-matched-accuracy": mujoco_matched_accuracy,
    "kinematics-cost": kinematics_cost,
    "plant-cost": plant_cost,
    "sweep-throughput": sweep_throughput,
    "inverse-dynamics-checks": inverse_dynamics_checks,
    "mjcf-cross-checks": mjcf_cross_checks,
    "kernel-agreement": kernel_agreement,
    "closure-drift": closure_drift,
    "cycle-scaling": cycle_scaling,
    "paper-tables": paper_tables,
    "rest-errors": rest_errors,
    "study-baselines": study_baselines,
    "study-speed": study_speed,
    "study-robustness": study_robustness,
    "study-scenario2": study_scenario2,
    "study-timing": study_timing,
    "timing-cost": timing_cost,
    "timing-schemes": timing_schemes,
    "batch-throughput": batch_throughput,
    "study-batch-speed": study_batch_speed,
    "kernel-cost": kernel_cost,
}


def markdown_files() -> list[Path]:
    """README.md and every page under docs/ (the build folder excluded)."""
    pages = [p for p in sorted(DOCS.rglob("*.md")) if "_build" not in p.relative_to(DOCS).parts]
    return [ROOT / "README.md", *pages]


def render(text: str, cache: dict[str, str], where: str, seen: set[str]) -> str:
    """``text`` with every table between markers written anew."""

    def one(m: re.Match[str]) -> str:
        name = m["name"]
        if name not in TABLES:
            raise SystemExit(f"{where}: unknown table {name!r} (one of {', '.join(TABLES)})")
        seen.add(name)
        if name not in cache:
            cache[name] = TABLES[name]()
        return m["open"] + cache[name] + m["close"]

    return MARKER.sub(one, text)


def import_results(folder: Path) -> None:
    """Take what the tables need of ``reproduce``'s results (and ``--study``'s) from folder."""
    RESULTS.mkdir(exist_ok=True)
    data = _json(folder / "results.json")
    kept = {k: data[k] for k in REPRODUCE_KEYS}
    kept["made_by"] = (
        "delta-pin reproduce --study --out DIR; python scripts/tables.py --import-results DIR"
    )
    (RESULTS / "reproduce.json").write_text(json.dumps(kept, indent=1) + "\n", encoding="utf-8")
    study = folder / "study.json"
    if study.is_file():
        (RESULTS / "study.json").write_text(
            json.dumps(_study_summary(_json(study)), indent=1) + "\n", encoding="utf-8"
        )


def _study_summary(data: Any) -> Any:
    """study.json without its wall times and commit (what the table reads, and provenance)."""
    entries = [{k: v for k, v in e.items() if k != "wall_time_s"} for e in data["entries"]]
    return {"versions": data["versions"], "config": data["config"], "entries": entries}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--check", action="store_true", help="fail when a table differs")
    parser.add_argument("--import-results", type=Path, metavar="DIR", help=import_results.__doc__)
    args = parser.parse_args(argv)
    if args.import_results:
        import_results(args.import_results)
    cache: dict[str, str] = {}
    seen: set[str] = set()
    stale = []
    for path in markdown_files():
        text = path.read_text(encoding="utf-8")
        new = render(text, cache, str(path.relative_to(ROOT)), seen)
        if new == text:
            continue
        if args.check:
            stale.append(path)
            diff = difflib.unified_diff(
                text.splitlines(), new.splitlines(), str(path), "written", lineterm="", n=1
            )
            print("\n".join(diff))
        else:
            path.write_text(new, encoding="utf-8")
            print(f"wrote the tables of {path.relative_to(ROOT)}")
    missing = sorted(set(TABLES) - seen)
    if missing:
        print(f"tables written nowhere (no markers): {', '.join(missing)}", file=sys.stderr)
        return 1
    if stale:
        print(
            f"{len(stale)} file(s) hold tables that differ from the sources: run "
            "python scripts/tables.py",
            file=sys.stderr,
        )
        return 1
    return 0


if __name__ == "__main__":
    sys.path.insert(0, str(ROOT))
    raise SystemExit(main())
