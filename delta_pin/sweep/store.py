"""A sweep's folder: the rows as they finish, the consolidated table, the manifest, the lock.

* ``rows.jsonl``: one JSON object per finished case, appended and fsync'ed as it arrives (the
  record that survives a SIGKILL: a torn last line is dropped when the folder is reopened);
* ``results.parquet``: every row once (the first of a case_id wins), sorted by
  ``case_index``, rewritten atomically at the end of each session (pyarrow);
* ``manifest.json``: versions, the spec, the counts and one entry per session;
* ``runs/<case_id>.npz``: the saved runs when the spec asks for them;
* ``.lock``: held (``flock``) while a driver writes, so two drivers never share a folder.
"""

from __future__ import annotations

import contextlib
import json
import math
import os
from collections.abc import Iterable, Iterator, Mapping
from pathlib import Path
from typing import IO, Any

from ..errors import InvalidParameterError, SweepEngineError, SweepSpecError
from ..files import atomic_write, write_text_atomic
from .case import METRIC_COLUMNS

__all__ = ["SweepStore", "read_rows", "rows_table", "load_results", "FORMAT"]

#: The manifest's format tag.
FORMAT = "delta-pin sweep 1"
ROWS = "rows.jsonl"
TABLE = "results.parquet"
MANIFEST = "manifest.json"
RUNS = "runs"


def read_rows(path: str | Path) -> list[dict[str, Any]]:
    """The complete rows of a ``rows.jsonl`` (a torn last line is skipped)."""
    p = Path(path)
    if not p.is_file():
        return []
    rows = []
    with open(p, encoding="utf-8") as fh:
        for line in fh:
            if not line.endswith("\n"):
                break  # torn by a kill in the middle of a write
            with contextlib.suppress(json.JSONDecodeError):
                rows.append(json.loads(line))
    return rows


def _unique(rows: Iterable[Mapping[str, Any]]) -> list[Mapping[str, Any]]:
    seen: set[str] = set()
    out = []
    for row in rows:
        if row["case_id"] not in seen:
            seen.add(row["case_id"])
            out.append(row)
    return sorted(out, key=lambda r: r["case_index"])


def rows_table(rows: Iterable[Mapping[str, Any]]) -> Any:
    """A ``pyarrow.Table`` of rows: the fixed columns first, then the others (rest errors,
    knobs) in order of first appearance; a missing value is null. A column whose values
    have no common Arrow type (a controller option that is a number here and a string
    there) is stored as JSON text."""
    import pyarrow as pa

    rows = _unique(rows)
    names = list(METRIC_COLUMNS)
    known = set(names)
    for row in rows:
        for key in row:
            if key not in known:
                known.add(key)
                names.append(key)
    columns = {}
    for name in names:
        values = [row.get(name) for row in rows]
        try:
            columns[name] = pa.array(values)
        except (pa.ArrowInvalid, pa.ArrowTypeError):
            columns[name] = pa.array([None if v is None else json.dumps(v) for v in values])
    return pa.table(columns)


def load_results(out: str | Path) -> Any:
    """The results of a sweep folder as a ``pyarrow.Table`` (``.to_pandas()`` for pandas),
    from its rows: complete even when the sweep was killed before consolidating."""
    return rows_table(read_rows(Path(out) / ROWS))


def _clean(value: Any) -> Any:
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


class SweepStore:
    """The folder of one sweep, locked for writing while open (a context manager).

    Raises:
        InvalidParameterError: ``out`` is a file.
        SweepEngineError: another driver holds the folder.
        SweepSpecError: the folder holds the results of another spec (another set of cases).
    """

    def __init__(self, out: str | Path, digest: str) -> None:
        self.out = Path(out)
        if self.out.exists() and not self.out.is_dir():
            raise InvalidParameterError("out", str(out), "a folder (this is a file)")
        self.out.mkdir(parents=True, exist_ok=True)
        self.digest = digest
        self._lock: IO[Any] | None = None
        self._rows: IO[str] | None = None
        self.done: dict[str, str] = {}  # case_id -> status

    def __enter__(self) -> SweepStore:
        self._lock = open(self.out / ".lock", "a+", encoding="utf-8")
        try:
            import fcntl

            fcntl.flock(self._lock.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
        except ImportError:  # pragma: no cover - not POSIX: no lock
            pass
        except OSError as exc:
            self._lock.close()
            raise SweepEngineError(f"another sweep is writing into {self.out}") from exc
        old = self.manifest()
        if old is not None and old.get("cases_sha256") != self.digest:
            self.close()
            n = old.get("counts", {}).get("cases")
            raise SweepSpecError(
                "out",
                f"{self.out} holds the results of another spec ({n} other cases); "
                "give a new folder",
            )
        self._repair()
        for row in read_rows(self.out / ROWS):
            self.done.setdefault(row["case_id"], row["status"])
        self._rows = open(self.out / ROWS, "a", encoding="utf-8")
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def close(self) -> None:
        if self._rows is not None:
            self._rows.close()
            self._rows = None
        if self._lock is not None:
            self._lock.close()  # releases the flock
            self._lock = None

    def _repair(self) -> None:
        """Cut a torn last line (a kill during a write) so the next row starts on its own."""
        path = self.out / ROWS
        if not path.is_file() or path.stat().st_size == 0:
            return
        with open(path, "rb+") as fh:
            data = fh.read()
            if data.endswith(b"\n"):
                return
            fh.truncate(data.rfind(b"\n") + 1)

    @property
    def runs_dir(self) -> Path:
        return self.out / RUNS

    def append(self, row: Mapping[str, Any]) -> None:
        """Write one finished row and make it durable (flush + fsync) before returning."""
        assert self._rows is not None, "the store is not open"
        line = json.dumps({k: _clean(v) for k, v in row.items()}, allow_nan=False)
        self._rows.write(line + "\n")
        self._rows.flush()
        os.fsync(self._rows.fileno())
        self.done.setdefault(row["case_id"], row["status"])

    def consolidate(self) -> Path:
        """Rewrite ``results.parquet`` from the rows, atomically; returns its path."""
        import pyarrow.parquet as pq

        table = rows_table(read_rows(self.out / ROWS))
        path = self.out / TABLE
        with atomic_write(path, "wb") as fh:
            pq.write_table(table, fh)
        return path

    def manifest(self) -> dict[str, Any] | None:
        path = self.out / MANIFEST
        if not path.is_file():
            return None
        try:
            data: dict[str, Any] = json.loads(path.read_text(encoding="utf-8"))
        except (OSError, json.JSONDecodeError) as exc:
            raise SweepSpecError("out", f"{path} is not a sweep manifest: {exc}") from exc
        return data

    def write_manifest(self, data: Mapping[str, Any]) -> Path:
        text = json.dumps(data, indent=2, allow_nan=False, default=str) + "\n"
        return write_text_atomic(self.out / MANIFEST, text)

    def counts(self, total: int) -> dict[str, int]:
        statuses = list(self.done.values())
        return {
            "cases": total,
            "finished": len(statuses),
            "ok": statuses.count("ok"),
            "diverged": statuses.count("diverged"),
            "error": statuses.count("error"),
            "remaining": total - len(statuses),
        }

    def iter_done(self) -> Iterator[str]:
        return iter(self.done)
