"""Sweeps and Monte Carlo studies: many closed-loop cases from one TOML spec, on a local
process pool or a Dask cluster, one row per case written as it finishes, resumable.

* :func:`load_spec` / :func:`parse_spec`: a spec (grid and/or seeded random samples over the
  knobs of :data:`KNOBS`), refused before anything runs when it is wrong;
* :func:`plan_cases`: its cases (:class:`Case`: plain picklable data with a ``case_id``);
* :func:`run_sweep`: the whole job into a folder; :func:`run_cases` for planned cases;
  :func:`estimate`: the case count and wall-time estimate of ``--dry-run``;
* :func:`run_case`: one case in a worker (a row of plain values);
* :func:`load_results`: a folder's rows as a ``pyarrow.Table``; :func:`replay_case` runs
  one case again and returns its :class:`~delta_pin.sim.RunResult`.

pyarrow, tqdm and Dask are imported only when used.
"""

from __future__ import annotations

from ..sim.config import scaled_cycle
from .driver import SweepReport, run_cases, run_sweep
from .dryrun import Estimate, estimate
from .engines import ENGINES, DaskEngine, LocalEngine, make_engine
from .examples import example_names, example_spec
from .knobs import KNOBS, Knob
from .planning import Case, Plan, case_id, plan_cases
from .replay import replay_case
from .spec import Distribution, SweepSpec, limit_samples, load_spec, parse_spec
from .store import load_results
from .worker import METRIC_COLUMNS, VOLATILE_COLUMNS, build_case, run_case

__all__ = [
    "KNOBS",
    "Knob",
    "SweepSpec",
    "Distribution",
    "load_spec",
    "parse_spec",
    "limit_samples",
    "Case",
    "Plan",
    "plan_cases",
    "case_id",
    "run_case",
    "build_case",
    "scaled_cycle",
    "METRIC_COLUMNS",
    "VOLATILE_COLUMNS",
    "ENGINES",
    "LocalEngine",
    "DaskEngine",
    "make_engine",
    "run_sweep",
    "run_cases",
    "estimate",
    "Estimate",
    "SweepReport",
    "load_results",
    "example_names",
    "example_spec",
    "replay_case",
]
