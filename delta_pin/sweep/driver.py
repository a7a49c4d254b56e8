"""The driver of a sweep: plan the cases, skip those already in the folder, hand the others to
an engine, write each row as it finishes, then the table and the manifest.

:func:`run_cases` takes any planned cases (``reproduce`` or a study can hand it theirs);
:func:`run_sweep` is the whole job for a spec; :func:`estimate` is ``--dry-run``.
"""

from __future__ import annotations

import itertools
import os
import socket
import time
from collections.abc import Callable, Iterable, Iterator, Mapping
from dataclasses import dataclass, field
from datetime import datetime, timezone
from pathlib import Path
from typing import Any

from .._version import __version__
from ..batch.lockstep import LANE_MIN
from ..errors import InvalidParameterError, SweepEngineError, SweepWriteError
from ..progress import ProgressBar
from ..provenance import provenance
from ..schema import METRIC_COLUMNS as SCHEMA_METRICS
from ..schema import knob_columns
from ..validation import file_path
from .engines import Engine, check_engine, default_workers, make_engine
from .planning import Case, Plan, canonical_json, plan_cases
from .spec import SweepSpec, load_spec, parse_spec
from .store import FORMAT, TABLE, SweepStore, check_folder, has_parquet
from .worker import METRIC_COLUMNS, UNWRITTEN, Chunk, run_case, run_chunk

__all__ = [
    "SweepReport",
    "run_sweep",
    "run_cases",
    "chunk_size",
    "as_spec",
    "max_workers",
    "check_workers",
    "WORKERS_PER_CPU",
    "ENGINE_LOST",
]

#: The manifest's ``status`` once the engine is lost mid-run (e.g. the Dask scheduler): its
#: ``counts`` are those of the rows written; running the sweep again resumes it. The others:
#: ``"running"`` (a driver is writing, or was killed), ``"interrupted"`` (stopped: Ctrl-C,
#: SIGTERM, an error), ``"complete"`` (every case has its row).
ENGINE_LOST = "engine-lost"

#: ``workers`` may be at most this many times the CPUs this process may run on: a case is
#: CPU-bound, so more processes only share the cores (and each one imports Pinocchio).
WORKERS_PER_CPU = 4


def max_workers() -> int:
    """The most workers a sweep starts: :data:`WORKERS_PER_CPU` times the CPUs."""
    return WORKERS_PER_CPU * default_workers()


def check_workers(workers: Any, cases: int | None = None, name: str = "workers") -> int:
    """The number of workers to start for ``workers`` (``None``: the CPUs), never more than
    ``cases`` (the cases to run; at least 1).

    Raises:
        InvalidParameterError: ``workers`` is not an integer from 1 to :func:`max_workers`
            (named ``name``: ``--workers`` on the command line).
    """
    top = max_workers()
    if workers is not None and (
        isinstance(workers, bool) or not isinstance(workers, int) or not 1 <= workers <= top
    ):
        raise InvalidParameterError(
            name,
            workers,
            f"an integer from 1 to {top} ({WORKERS_PER_CPU} x the {default_workers()} CPUs "
            "this process may run on)",
        )
    n = default_workers() if workers is None else workers
    return n if cases is None else max(1, min(n, cases))


@dataclass
class SweepReport:
    """What a session did: the counts of the whole folder and of this session, the files."""

    out: Path
    counts: dict[str, int]
    ran: int
    skipped: int
    wall_s: float
    engine: dict[str, Any]
    files: dict[str, Path] = field(default_factory=dict)

    def summary(self) -> str:
        c = self.counts
        return (
            f"{c['cases']} cases: {c['ok']} ok, {c['diverged']} diverged, {c['error']} error, "
            f"{c['remaining']} not run; this session ran {self.ran} in {self.wall_s:.1f} s "
            f"({self.skipped} already done) on {self.engine.get('workers')} "
            f"{self.engine.get('engine')} workers"
        )


def as_spec(spec: SweepSpec | Mapping[str, Any] | str | Path) -> SweepSpec:
    """A :class:`SweepSpec` from itself, a mapping (parsed TOML) or a spec file."""
    if isinstance(spec, SweepSpec):
        return spec
    if isinstance(spec, Mapping):
        return parse_spec(spec)
    return load_spec(spec)


def _now() -> str:
    return datetime.now(timezone.utc).isoformat(timespec="seconds")


#: How to install the batch engine's compiler (numba: a runtime dependency, docs/install.md).
BATCH_HINT = "pip install numba"


def batch_available() -> bool:
    """Whether the compiled batch engine can run here (numba is installed)."""
    import importlib.util

    return importlib.util.find_spec("numba") is not None


#: Cases a worker's task holds on the batch engine (a chunk's signals are held at once).
DEFAULT_CHUNK = 16


def _chunks(cases: Iterable[Case], size: int) -> Iterator[tuple[Case, ...]]:
    """``cases`` in tuples of ``size`` (the last one shorter)."""
    it = iter(cases)
    while block := tuple(itertools.islice(it, size)):
        yield block


#: The metric columns a batch check compares (every float the rows carry about the run).
_CHECKED = SCHEMA_METRICS


def _batch_check(plan: Plan, rows: list[dict[str, Any]], k: int) -> dict[str, Any]:
    """Run ``k`` of the batch-engine ``rows`` (seeded by the plan) again on the single-case
    path; the largest relative difference of their metrics, the column and the case (a
    status that differs, or a value finite on one path only, is an infinite difference)."""
    import math

    import numpy as np

    rng = np.random.default_rng(int(plan.digest[:12], 16))
    pick = sorted(rng.choice(len(rows), size=min(k, len(rows)), replace=False).tolist())
    wanted = {rows[i]["case_id"] for i in pick}
    by_id = {case.case_id: case for case in plan.cases() if case.case_id in wanted}
    worst: dict[str, Any] = {"largest_relative_difference": 0.0, "column": None, "case_id": None}
    for i in pick:
        row = rows[i]
        again = run_case(by_id[row["case_id"]])
        diffs = [("status", 0.0 if again["status"] == row["status"] else math.inf)]
        for col in _CHECKED:
            a, b = row.get(col), again.get(col)
            if a is None and b is None:
                continue
            if a is None or b is None or not (math.isfinite(a) and math.isfinite(b)):
                diffs.append((col, 0.0 if a == b else math.inf))
            else:
                diffs.append((col, abs(a - b) / max(abs(b), 1e-300)))
        for col, rel in diffs:
            if rel > worst["largest_relative_difference"]:
                worst = {"largest_relative_difference": rel, "column": col,
                         "case_id": row["case_id"]}  # fmt: skip
    return {"cases": [rows[i]["case_id"] for i in pick], **worst}


def threads_per_worker(engine: Engine) -> int:
    """The compiled loop's threads in each worker: the local pool's CPUs shared out over its
    workers (at least one each), one on Dask (its workers are started one per core, with
    ``--nthreads 1``). numba's default, every CPU in every worker, oversubscribes the cores:
    study 2 took 142 s with it and 67 s with one thread a worker, on 2 workers and 2 CPUs."""
    if engine.name != "local":
        return 1
    return max(1, default_workers() // engine.workers)


def _lost_rows(chunk: Chunk, reason: str) -> list[dict[str, Any]]:
    return [_lost_row(case, reason) for case in chunk.cases]


def _lost_row(case: Case, reason: str) -> dict[str, Any]:
    row: dict[str, Any] = dict.fromkeys(METRIC_COLUMNS)
    row.update(
        case_index=case.index,
        case_id=case.case_id,
        status="error",
        error_type="WorkerLost",
        error=reason,
        diverged=False,
        config_json=canonical_json(dict(case.config)),
        delta_pin_version=__version__,
        finished_utc=datetime.now(timezone.utc).isoformat(timespec="milliseconds"),
    )
    row.update(knob_columns(case.config))
    return row


def chunk_size(left: int, workers: int, chunk: int = DEFAULT_CHUNK) -> int:
    """Cases a batch chunk of a sweep holds when ``left`` cases are to run on ``workers``:
    up to ``chunk``, fewer when the cases left would not give every worker four chunks, but
    not fewer than the lanes' :data:`~delta_pin.batch.lockstep.LANE_MIN` as long as every
    worker still gets one (a chunk of fewer runs robot by robot, several times slower a
    robot: docs/batch.md)."""
    spread = -(-left // (4 * workers))
    return max(1, min(chunk, max(spread, min(LANE_MIN, left // workers))))


def run_cases(
    plan: Plan,
    out: str | Path,
    engine: Engine,
    *,
    progress: bool = True,
    save_runs: bool | None = None,
    batch: bool = True,
    chunk: int = DEFAULT_CHUNK,
    check_sample: int = 0,
) -> SweepReport:
    """Run the cases of ``plan`` not yet in ``out`` on ``engine``; see :func:`run_sweep`.
    With ``batch``, each task is a chunk of up to ``chunk`` cases on the batch engine
    (:func:`~delta_pin.sweep.worker.run_chunk`; :func:`chunk_size` says how many); without,
    one case on the single-case path.
    ``check_sample``: after the run, that many of its batch-engine cases (a seeded sample)
    run again on the single-case path here; the largest relative difference of their
    metrics goes into the session's ``batch_check`` in the manifest.

    A file that cannot be written (a case's run file or its row, e.g. on a full disk) stops
    the sweep with a :class:`~delta_pin.errors.SweepWriteError`: the rows recorded before
    are kept, that case and the ones in flight are left unfinished (run again by a resume),
    and the manifest says ``stopped``, with the error in the session."""
    if not isinstance(out, (str, os.PathLike)):  # the folder's own errors come from the store
        raise InvalidParameterError("out", out, "a folder path (str or os.PathLike)")
    spec = plan.spec
    t0 = time.perf_counter()
    with SweepStore(out, plan.digest, plan.ids) as store:
        skipped = len(store.done)
        old = store.manifest() or {}
        save = spec.save_runs if save_runs is None else save_runs
        runs_dir = str(store.runs_dir.resolve()) if save else None
        session = {
            "started_utc": _now(),
            "host": socket.gethostname(),
            "pid": os.getpid(),
            **engine.describe(),
            "skipped": skipped,
        }
        sessions = list(old.get("sessions", [])) + [session]

        table_name = TABLE if has_parquet() else None  # pyarrow is an extra

        def manifest(status: str) -> None:
            store.write_manifest(
                {
                    "format": FORMAT,
                    "status": status,
                    "spec": spec.to_dict(),
                    "spec_file": None if spec.source is None else str(spec.source),
                    "cases_sha256": plan.digest,
                    "counts": store.counts(plan.n_cases),
                    "robot_time_s": plan.robot_time_s,
                    "cycles": plan.cycles,
                    **provenance(("dask", "distributed") if session["engine"] == "dask" else ()),
                    "files": {"rows": "rows.jsonl", "table": table_name, "runs": "runs/"},
                    "sessions": sessions,
                }
            )

        manifest("running")
        todo = (case for case in plan.cases() if case.case_id not in store.done)
        bar = ProgressBar("case", plan.n_cases, initial=skipped, enabled=progress)
        ran = 0
        status = "interrupted"
        batched: list[dict[str, Any]] = []
        engine_error: SweepEngineError | None = None
        stream: Iterator[Any] | None = None
        try:
            if batch:  # chunks small enough that every worker gets several
                size = chunk_size(plan.n_cases - skipped, engine.workers, chunk)
                tasks: Iterator[Any] = (Chunk(c) for c in _chunks(todo, size))
                args = (runs_dir, threads_per_worker(engine))
                stream = engine.map_unordered(run_chunk, tasks, args, _lost_rows)
                results = stream
            else:
                stream = engine.map_unordered(run_case, todo, (runs_dir,), _lost_row)
                results = ([row] for row in stream)
            try:
                for rows in results:
                    failed: SweepWriteError | None = None
                    for row in rows:
                        unwritten = row.pop(UNWRITTEN, None)
                        if unwritten is not None:  # not the case's result: left to a resume
                            failed = failed or SweepWriteError(
                                unwritten["path"],
                                unwritten["errno"],
                                unwritten["reason"],
                                row["case_id"],
                                out,
                            )
                            continue
                        if row.get("engine") == "batch" and row["status"] == "ok":
                            batched.append(row)
                        store.append(row)
                        ran += 1
                        counts = store.counts(plan.n_cases)
                        bar.advance(1, postfix={k: counts[k] for k in ("ok", "diverged", "error")})
                    if failed is not None:
                        raise failed
            except SweepWriteError:
                raise
            except SweepEngineError as exc:  # the engine cannot go on (a lost scheduler)
                status = ENGINE_LOST
                engine_error = exc
            else:
                if check_sample:
                    session["batch_check"] = _batch_check(plan, batched, check_sample)
                status = "complete"
        except Exception as exc:
            status = "stopped"
            session["error"] = str(exc) or type(exc).__name__
            raise
        finally:  # nothing here may fail before the manifest says what the folder holds
            close = getattr(stream, "close", None)
            try:
                if callable(close):  # the engine's cases in flight, when the loop stopped
                    close()
            except Exception:  # e.g. a lost scheduler: the manifest is written all the same
                pass
            finally:
                bar.close()
            try:
                about = engine.describe()
            except Exception as exc:  # an engine that cannot say: the manifest is written
                about = {"describe_error": f"{type(exc).__name__}: {exc}"}
            session.update(about, ended_utc=_now(), ran=ran)
            session["wall_s"] = time.perf_counter() - t0
            session["status"] = status

            def last(step: Callable[[], Any]) -> Any:
                """A closing write; when an error stops the sweep (a full disk may fail
                these writes too), that error is the one raised, not this one."""
                try:
                    return step()
                except Exception:
                    if status == "complete":
                        raise
                    return None

            table = None
            try:
                table = last(store.consolidate)
            finally:  # the manifest is written whatever the table did
                remaining = store.counts(plan.n_cases)["remaining"]
                final = (
                    "complete"
                    if not remaining
                    else (status if status != "complete" else "interrupted")
                )
                last(lambda: manifest(final))
        counts = store.counts(plan.n_cases)
        if engine_error is not None and counts["remaining"]:
            raise SweepEngineError(
                f"{engine_error}; {counts['finished']} of {counts['cases']} cases are in "
                f"{out} (manifest status {ENGINE_LOST!r}): run the same sweep again to resume"
            ) from engine_error
        counts = store.counts(plan.n_cases)
        files = {
            "table": table,  # None without pyarrow (an extra), or when its write failed
            "rows": store.out / "rows.jsonl",
            "manifest": store.out / "manifest.json",
        }
        files = {k: v for k, v in files.items() if v is not None}
    return SweepReport(
        Path(out), counts, ran, skipped, time.perf_counter() - t0, engine.describe(), files
    )


def run_sweep(
    spec: SweepSpec | Mapping[str, Any] | str | Path,
    out: str | Path,
    workers: int | None = None,
    engine: str = "local",
    address: str | None = None,
    *,
    progress: bool = True,
    batch: bool = True,
    check_sample: int = 0,
) -> SweepReport:
    """Run a sweep into the folder ``out``.

    Every case of the spec not already recorded in ``out`` runs on the engine (``"local"``: a
    process pool of ``workers`` processes, default the CPUs; ``"dask"``: the scheduler at
    ``address``, or a local Dask cluster of ``workers`` processes without one). Each row is
    written as its case finishes; a rerun into the same folder skips the finished cases.
    ``workers`` is at most :func:`max_workers`; no more workers start than the spec has
    cases. ``out`` is a new or empty folder, or the folder of an earlier run of the same
    spec (resumed); anything else is refused, and left as it was. With ``batch`` (the
    default) the workers run chunks of cases on the compiled batch engine where it covers
    them (:mod:`delta_pin.batch`; each row's ``engine`` says which ran it); without, or
    without numba (an extra: :func:`batch_available`), every case runs on the single-case
    path. ``check_sample`` = k re-runs k of the batch's cases on
    the single-case path and records the largest difference in the manifest.

    Raises:
        InvalidParameterError: ``workers`` out of range, an unknown ``engine``, a malformed
            ``address`` (:func:`~delta_pin.sweep.engines.check_address`) or one without the
            dask engine (before anything runs).
        SweepSpecError: the spec is refused (before anything runs).
        SweepFolderError: ``out`` is not a new folder nor this spec's (rows without a
            manifest, another spec's results, other files, a malformed row or manifest).
        SweepEngineError: the engine cannot run (no Dask scheduler answers at ``address``
            within the bound, or what answers is not one), another driver writes into
            ``out``, or the engine is lost mid-run (the Dask scheduler): the manifest then
            has the status :data:`ENGINE_LOST` and the counts of the rows written.
    """
    check_workers(workers)
    check_engine(engine, address)  # a malformed address is refused before anything runs
    if not isinstance(spec, (SweepSpec, Mapping, str, os.PathLike)):
        raise InvalidParameterError(
            "spec", spec, "a SweepSpec, a mapping (the parsed TOML) or a spec file path"
        )
    file_path("out", out)
    plan = plan_cases(as_spec(spec))
    check_folder(out, plan.digest)  # before the engine starts
    batch = batch and batch_available()
    eng = make_engine(engine, check_workers(workers, plan.n_cases), address)
    try:
        return run_cases(plan, out, eng, progress=progress, batch=batch, check_sample=check_sample)
    finally:
        eng.close()
