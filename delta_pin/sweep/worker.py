"""Running one case inside a worker: build the plant, the controller, the scenario and the
(scaled) cycle from a :class:`~delta_pin.sweep.planning.Case`'s plain data, run the closed loop,
and return one row of plain values (never objects: plants do not pickle).

A case that diverges is a row with ``status = "diverged"``, the time and the reason, and the
metrics of the run up to there; a case that raises is a row with ``status = "error"`` and the
error's type and message. Only the worker's own death loses a case (the engine deals with it),
and a run file that cannot be written (a full disk) is no row at all: the row carries
:data:`UNWRITTEN`, the driver stops the sweep and a resume runs the case again.
"""

from __future__ import annotations

import contextlib
import os
import socket
import time
import traceback
from collections.abc import Iterator
from dataclasses import dataclass
from datetime import datetime, timezone
from pathlib import Path
from typing import TYPE_CHECKING, Any

from .._version import __version__
from ..schema import METRIC_COLUMNS as SCHEMA_METRICS
from ..schema import knob_columns, metric_columns
from .planning import Case, canonical_json, robot_time

if TYPE_CHECKING:
    from ..sim.config import RunConfig

__all__ = [
    "run_case",
    "run_chunk",
    "Chunk",
    "case_row",
    "build_case",
    "case_config",
    "METRIC_COLUMNS",
    "UNWRITTEN",
    "unwritten",
]

#: The columns every row has, in the table's order (:mod:`delta_pin.schema`: units in the
#: names, no dots); the knobs follow, each as :func:`~delta_pin.schema.column_name` of its key.
METRIC_COLUMNS: tuple[str, ...] = (
    "case_index",
    "case_id",
    "status",
    "error_type",
    "error",
    "diverged",
    "diverged_at_s",
    *SCHEMA_METRICS,
    "robot_time_s",
    "simulated_s",
    "n_samples",
    "closure_residual_m",
    "engine",
    "wall_time_s",
    "loop_wall_time_s",
    "run_file",
    "config_json",
    "delta_pin_version",
    "host",
    "pid",
    "finished_utc",
)
#: Columns that differ between two runs of the same case (machine, time); the rest must not.
VOLATILE_COLUMNS: tuple[str, ...] = (
    "wall_time_s",
    "loop_wall_time_s",
    "host",
    "pid",
    "finished_utc",
)


#: The key of a row whose run file could not be written (a full disk, ...): not a column.
#: Its value (:func:`unwritten`) says which file and why; the driver records no such row
#: and stops the sweep (:class:`~delta_pin.errors.SweepWriteError`), leaving the case to a
#: resume. A write that fails is the folder's failure, never the case's result.
UNWRITTEN = "_unwritten_run_file"


def unwritten(path: Path, exc: OSError) -> dict[str, Any]:
    """What :data:`UNWRITTEN` holds (plain values: it crosses a process): the file, the
    error number and the operating system's words of the first OSError in ``exc``'s causes
    that has them (the atomic writer wraps the one it got)."""
    found, cause = exc, exc.__cause__ or exc.__context__
    for _ in range(8):  # a chain is short (and could loop)
        if found.errno is not None or cause is None:
            break
        if isinstance(cause, OSError):
            found = cause
        cause = cause.__cause__ or cause.__context__
    return {
        "path": str(path),
        "errno": found.errno,
        "reason": found.strerror or str(found) or type(found).__name__,
    }


def case_config(case: Case) -> RunConfig:
    """The :class:`~delta_pin.sim.config.RunConfig` of a case (its knobs, checked again)."""
    from ..sim.config import RunConfig

    return RunConfig.from_dict({k: v for k, v in case.config.items() if k != "cycle_sha256"})


def build_case(case: Case) -> dict[str, Any]:
    """The objects of a case: ``plant``, ``controller``, ``trajectory``, ``scenario``,
    ``control_dt`` [s], ``duration`` [s] (or None), ``max_error`` [rad]
    (:func:`~delta_pin.sim.building.build_run` on the case's cycle)."""
    from ..sim.building import build_run

    return vars(build_run(case_config(case), dict(case.cycle)))


def run_case(case: Case, runs_dir: str | None = None) -> dict[str, Any]:
    """Run ``case`` on the single-case path and return its row (plain values; see
    :data:`METRIC_COLUMNS` plus one column per knob). ``runs_dir``: also write
    ``<runs_dir>/<case_id>.npz`` (the run's replay arrays,
    :meth:`~delta_pin.sim.RunResult.write_npz`). Never raises for the case's own failures:
    they are rows; a run file that cannot be written marks the row :data:`UNWRITTEN`."""
    from ..errors import SimulationDivergedError
    from ..sim import run_closed_loop

    t0 = time.perf_counter()
    result: Any = None
    error: BaseException | None = None
    try:
        parts = build_case(case)
        try:
            result = run_closed_loop(
                parts["plant"],
                parts["controller"],
                parts["trajectory"],
                parts["scenario"],
                parts["control_dt"],
                duration=parts["duration"],
                name=case.case_id,
                max_error=parts["max_error"],
            )
        except SimulationDivergedError as exc:
            result, error = exc.partial, exc
    except Exception as exc:  # a case that raises is a row, never the end of the sweep
        error = exc
    return case_row(case, result, error, "single", time.perf_counter() - t0, runs_dir)


@dataclass(frozen=True)
class Chunk:
    """Cases a worker runs together (on the batch engine where it can): ``index`` and
    ``case_id`` name the chunk (its first case's, and the count) for the engines."""

    cases: tuple[Case, ...]

    @property
    def index(self) -> int:
        return self.cases[0].index

    @property
    def case_id(self) -> str:
        return f"{self.cases[0].case_id}+{len(self.cases)}"


def run_chunk(
    chunk: Chunk, runs_dir: str | None = None, threads: int | None = None
) -> list[dict[str, Any]]:
    """The rows of a chunk's cases: one call of the batch engine
    (:func:`~delta_pin.batch.engine.run_batch`) for the cases it covers, the single-case
    path for the others; each row's ``engine`` says which ran it. Never raises for the
    cases' own failures. ``threads``: the compiled loop's threads during the call (numba's
    setting is the calling thread's, restored after; ``None``: numba's own, one per CPU),
    so that worker processes side by side do not share the cores out twice."""
    from ..batch.engine import run_batch

    t0 = time.perf_counter()
    rows: dict[int, dict[str, Any]] = {}
    configs, cases = [], []
    for case in chunk.cases:
        try:
            configs.append(case_config(case))
            cases.append(case)
        except Exception as exc:
            rows[case.index] = case_row(case, None, exc, "single", 0.0, runs_dir)
    with _numba_threads(threads):  # the rows need the metrics only, unless runs are saved
        outcomes = run_batch(
            configs, [dict(c.cycle) for c in cases], names=[c.case_id for c in cases],
            record=runs_dir is not None,
        )  # fmt: skip
    wall = (time.perf_counter() - t0) / max(1, len(cases))
    for case, out in zip(cases, outcomes, strict=True):
        rows[case.index] = case_row(case, out.result, out.error, out.engine, wall, runs_dir)
    return [rows[c.index] for c in chunk.cases]


@contextlib.contextmanager
def _numba_threads(threads: int | None) -> Iterator[None]:
    """numba's thread count set to ``threads`` (at most its own maximum) inside the block."""
    if threads is None:
        yield
        return
    import numba

    before = numba.get_num_threads()
    most = int(getattr(numba.config, "NUMBA_NUM_THREADS", before))  # the threads it started
    numba.set_num_threads(max(1, min(int(threads), most)))
    try:
        yield
    finally:
        numba.set_num_threads(before)


def case_row(
    case: Case,
    result: Any,
    error: BaseException | None,
    engine: str,
    wall: float,
    runs_dir: str | None = None,
) -> dict[str, Any]:
    """The row of a case from its (possibly partial) result and the error that stopped it
    (a :class:`~delta_pin.errors.SimulationDivergedError`: ``diverged``; another: ``error``),
    the engine that ran it and its wall time [s]. An OSError writing the run file into
    ``runs_dir`` is the folder's, not the case's: the row gets :data:`UNWRITTEN`
    (:func:`unwritten`) and no ``run_file``, its status unchanged."""
    from ..errors import SimulationDivergedError

    row: dict[str, Any] = dict.fromkeys(METRIC_COLUMNS)
    row.update(case_index=case.index, case_id=case.case_id, status="ok", diverged=False)
    cycle_duration = sum(float(s["duration"]) for s in case.cycle["segments"])
    row["robot_time_s"] = robot_time(case.config, cycle_duration)
    row["engine"] = engine
    if isinstance(error, SimulationDivergedError):
        row.update(status="diverged", diverged=True, diverged_at_s=error.time, error=error.reason)
        row["error_type"] = type(error).__name__
    elif error is not None:
        row.update(status="error", error_type=type(error).__name__, error=_message(error))
    try:
        if result is not None:
            _metrics(row, result)
            if runs_dir is not None and len(result) > 0:
                path = Path(runs_dir) / f"{case.case_id}.npz"
                try:
                    result.write_npz(path)
                except OSError as exc:  # a full disk: the folder's failure, not the case's
                    row[UNWRITTEN] = unwritten(path, exc)
                else:
                    row["run_file"] = f"{Path(runs_dir).name}/{path.name}"
    except Exception as exc:  # e.g. replay arrays that cannot be built: an error row
        row.update(status="error", error_type=type(exc).__name__, error=_message(exc))
    row["wall_time_s"] = wall
    row.update(knob_columns(case.config))
    row.update(
        config_json=canonical_json(dict(case.config)),
        delta_pin_version=__version__,
        host=socket.gethostname(),
        pid=os.getpid(),
        finished_utc=datetime.now(timezone.utc).isoformat(timespec="milliseconds"),
    )
    return row


def _message(exc: BaseException) -> str:
    text = str(exc) or repr(exc)
    if not isinstance(exc, Exception) or type(exc).__module__.startswith("delta_pin"):
        return text
    tb = traceback.extract_tb(exc.__traceback__)
    where = f" (at {tb[-1].filename}:{tb[-1].lineno})" if tb else ""
    return text + where


def _metrics(row: dict[str, Any], result: Any) -> None:
    """The run's metrics into ``row``; a partial run whose metrics cannot be computed keeps
    them empty."""
    row["n_samples"] = len(result)
    row["simulated_s"] = result.t_last
    row["loop_wall_time_s"] = float(result.wall_time)
    row["closure_residual_m"] = result.closure_residual
    if len(result) < 1:
        return
    try:
        m = result.metrics
    except Exception as exc:  # e.g. a partial run ending on non-finite samples
        if row["error"] is None:
            row["error"] = f"metrics: {exc}"
        return
    row.update(metric_columns(m))
