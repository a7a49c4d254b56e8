"""A sweep's folder: the rows as they finish, the consolidated table, the manifest, the lock.

* ``rows.jsonl``: one JSON object per finished case, appended and fsync'ed as it arrives (the
  record that survives a SIGKILL: a torn last line is dropped when the folder is reopened);
* ``results.parquet``: every row once (the first of a case_id wins), sorted by
  ``case_index``, rewritten atomically at the end of each session when pyarrow is installed
  (``pip install 'delta-pin[parquet]'``; without it the sweep skips this copy, and
  ``rows.jsonl`` holds the same rows);
* ``manifest.json``: versions, the spec, the digest of its cases (``cases_sha256``), the
  counts and one entry per session; written before the first row;
* ``runs/<case_id>.npz``: the saved runs when the spec asks for them;
* ``.lock``: held (``flock``) while a driver writes, so two drivers never share a folder.

What a folder is trusted with (checked before anything runs, and again under the lock; a
refused folder is left exactly as it was, nothing in it deleted or merged):

* a sweep writes into a new or empty folder, or into the folder of an earlier run of the
  same plan (its manifest's ``cases_sha256``), which it resumes; a folder holding anything
  else (rows without a manifest, another plan's manifest, the user's own files) is a
  :class:`~delta_pin.errors.SweepFolderError`: give another folder;
* a complete line of ``rows.jsonl`` is a row (a JSON object with a string ``case_id``, an
  integer ``case_index`` and a ``status``) or a :class:`~delta_pin.errors.SweepFolderError`
  naming its line; only a last line without its newline (a write cut by a kill) is dropped,
  so a killed sweep resumes exactly once. A row of a case not in the plan is refused too, so
  the counts never exceed the plan;
* the files are read only if they are regular files (not links, devices or FIFOs), at most
  :data:`MAX_MANIFEST_BYTES` for the manifest and :data:`MAX_ROW_BYTES` a row.
"""

from __future__ import annotations

import contextlib
import json
import math
import os
import re
from collections.abc import Iterable, Iterator, Mapping
from pathlib import Path
from typing import IO, Any

from ..bounded import Unreadable, open_regular, read_bounded
from ..errors import (
    OptionalDependencyError,
    SweepEngineError,
    SweepFolderError,
    SweepWriteError,
    shown,
)
from ..files import atomic_write, write_text_atomic
from ..schema import arrow_table
from ..validation import file_path
from .worker import METRIC_COLUMNS

__all__ = [
    "SweepStore",
    "read_rows",
    "read_sweep_manifest",
    "check_folder",
    "done_rows",
    "results_manifest",
    "rows_table",
    "load_results",
    "has_parquet",
    "PARQUET_HINT",
    "FORMAT",
    "OLD_FORMATS",
    "MAX_MANIFEST_BYTES",
    "MAX_ROW_BYTES",
]

#: The manifest's format tag.
FORMAT = "delta-pin sweep 2"
#: The format of the folders written before the one schema (:mod:`delta_pin.schema`):
#: ``tau_rms_1_Nm``, dotted knob columns (``encoder.bits``); refused, never mixed.
OLD_FORMATS = ("delta-pin sweep 1",)
ROWS = "rows.jsonl"
TABLE = "results.parquet"
MANIFEST = "manifest.json"
RUNS = "runs"
LOCK = ".lock"
#: The largest manifest read [bytes] (the spec, its cycles and the sessions: a few kB each).
MAX_MANIFEST_BYTES = 64 << 20
#: The longest row read [bytes] (a row is a few kB; its spec is at most 1 MiB).
MAX_ROW_BYTES = 16 << 20
#: A row's ``status``.
STATUSES = ("ok", "diverged", "error")
# What a folder may hold before its first manifest: the lock, and the temporary of a
# manifest whose write a kill cut (files.atomic_write names it so).
_BEFORE_MANIFEST = re.compile(r"\.lock|\.manifest\.json\.\d+\.tmp")
_VALID_OUT = "a new or empty folder, or the folder of an earlier run of this same spec"
#: How to install the Parquet writer (pyarrow, an extra: docs/install.md).
PARQUET_HINT = "pip install 'delta-pin[parquet]'"


def has_parquet() -> bool:
    """Whether pyarrow is installed (``results.parquet`` is written, :func:`load_results`
    works)."""
    import importlib.util

    return importlib.util.find_spec("pyarrow") is not None


def _pyarrow(feature: str) -> Any:
    """The ``pyarrow`` module, or an :class:`OptionalDependencyError` naming ``feature``."""
    try:
        import pyarrow
    except ImportError as exc:
        raise OptionalDependencyError("pyarrow", feature, PARQUET_HINT) from exc
    return pyarrow


_VALID_ROW = (
    "one JSON object a line, with a string case_id, an integer case_index >= 0 and a status "
    f"in {list(STATUSES)}, as the sweep writes them (only a torn last line is dropped)"
)


def _row(line: bytes, folder: Path, name: str, n: int) -> dict[str, Any]:
    """The row on line ``n`` (with its newline) of ``folder/name``, checked."""

    def bad(reason: str) -> SweepFolderError:
        return SweepFolderError(folder, f"{reason}; valid: {_VALID_ROW}", name, n)

    try:
        text = line.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise bad(f"not UTF-8 text (byte {exc.start})") from None
    try:
        row = json.loads(text)
    except RecursionError:
        raise bad("JSON nested too deeply") from None
    except ValueError as exc:  # JSONDecodeError, or an integer of too many digits
        raise bad(f"not JSON ({exc})") from None
    if not isinstance(row, dict):
        raise bad(f"a JSON {type(row).__name__}, not an object")
    case, index, status = row.get("case_id"), row.get("case_index"), row.get("status")
    if not isinstance(case, str) or not case:
        raise bad(f"case_id={shown(case)}")
    if isinstance(index, bool) or not isinstance(index, int) or index < 0:
        raise bad(f"case_index={shown(index)}")
    if status not in STATUSES:
        raise bad(f"status={shown(status)}")
    return row


def read_rows(path: str | Path) -> list[dict[str, Any]]:
    """The complete rows of a ``rows.jsonl`` (none when it does not exist). A last line
    without its newline is a write cut by a kill: it is skipped (the store cuts it off).

    Raises:
        SweepFolderError: the file is not a regular file, or a complete line is not a row
            (invalid UTF-8 or JSON, not an object, no case_id, ...; naming the line), or is
            longer than :data:`MAX_ROW_BYTES`.
    """
    p = Path(path)
    if not p.exists() and not p.is_symlink():
        return []
    try:
        fh = open_regular(p, follow_links=False)
    except Unreadable as exc:
        raise SweepFolderError(p.parent, f"{exc}; valid: {_VALID_ROW}", p.name) from None
    rows = []
    with fh:
        for n, line in enumerate(iter(lambda: fh.readline(MAX_ROW_BYTES + 1), b""), 1):
            if len(line) > MAX_ROW_BYTES:
                raise SweepFolderError(
                    p.parent, f"longer than {MAX_ROW_BYTES} bytes: not a row", p.name, n
                )
            if not line.endswith(b"\n"):
                break  # torn by a kill in the middle of a write
            rows.append(_row(line, p.parent, p.name, n))
    return rows


def read_sweep_manifest(folder: str | Path) -> dict[str, Any] | None:
    """The manifest of the sweep folder ``folder`` (``None`` when it has none).

    Raises:
        SweepFolderError: ``manifest.json`` is not a regular file, larger than
            :data:`MAX_MANIFEST_BYTES`, not a JSON object, or not a sweep's manifest (its
            ``format``, a string ``cases_sha256``, a list of ``sessions``).
    """
    root = Path(folder)
    path = root / MANIFEST
    if not path.exists() and not path.is_symlink():
        return None

    def bad(reason: str) -> SweepFolderError:
        why = f"{reason}; valid: the manifest a sweep writes (format {FORMAT!r})"
        return SweepFolderError(root, why, MANIFEST)

    try:
        raw = read_bounded(path, MAX_MANIFEST_BYTES, follow_links=False)
    except Unreadable as exc:
        raise bad(str(exc)) from None
    try:
        data = json.loads(raw.decode("utf-8"))
    except UnicodeDecodeError as exc:
        raise bad(f"not UTF-8 text (byte {exc.start})") from None
    except RecursionError:
        raise bad("JSON nested too deeply") from None
    except ValueError as exc:
        raise bad(f"not JSON ({exc})") from None
    if not isinstance(data, dict):
        raise bad(f"a JSON {type(data).__name__}, not an object")
    if data.get("format") in OLD_FORMATS:
        raise SweepFolderError(
            root,
            f"written by an earlier delta-pin (format {data['format']!r}: columns such as "
            "tau_rms_1_Nm and encoder.bits, now torque_rms_1_N_m and encoder_bits); it is "
            "neither resumed nor read, so that one table never mixes two spellings; run the "
            "spec again into a new folder (--out NEW: the same cases, the same case ids)",
            MANIFEST,
        )
    if data.get("format") != FORMAT:
        raise bad(f"format={shown(data.get('format'))}")
    if not isinstance(data.get("cases_sha256"), str):
        raise bad(f"cases_sha256={shown(data.get('cases_sha256'))}")
    sessions = data.get("sessions", [])
    if not isinstance(sessions, list) or not all(isinstance(s, dict) for s in sessions):
        raise bad("its sessions are not a list of objects")
    for key in ("counts", "cycles"):
        if not isinstance(data.get(key, {}), dict):
            raise bad(f"its {key} are not an object")
    return data


def check_folder(out: str | Path, digest: str) -> dict[str, Any] | None:
    """Check that a sweep of the plan ``digest`` may write into ``out``, reading only: the
    folder's manifest when it is the folder of an earlier run of that plan (to resume),
    ``None`` when it is new or empty (a lock or the temporary of a cut manifest write
    aside).

    Raises:
        SweepFolderError: a file stands there; the folder holds files and no manifest (rows
            of an unknown plan, or the user's own files); its manifest is not a sweep's or
            is another plan's.
    """
    folder = Path(out)
    if not folder.exists():
        return None
    if not folder.is_dir():
        raise SweepFolderError(folder, f"a file stands there; valid: {_VALID_OUT}")
    manifest = read_sweep_manifest(folder)
    if manifest is None:
        try:
            names = sorted(os.listdir(folder))
        except OSError as exc:
            reason = f"cannot list it ({exc.strerror or exc})"
            raise SweepFolderError(folder, f"{reason}; valid: {_VALID_OUT}") from None
        foreign = [n for n in names if not _BEFORE_MANIFEST.fullmatch(n)]
        if foreign:
            held = ", ".join(foreign[:3]) + (f" and {len(foreign) - 3} more" if foreign[3:] else "")
            raise SweepFolderError(
                folder,
                f"it holds {held} and no {MANIFEST}: not a sweep folder delta-pin wrote, whose "
                f"rows could be counted as this spec's; valid: {_VALID_OUT}",
            )
        return None
    if manifest["cases_sha256"] != digest:
        n = manifest.get("counts", {}).get("cases")
        raise SweepFolderError(
            folder,
            f"it holds the results of another spec ({shown(n)} cases, cases_sha256 "
            f"{shown(manifest['cases_sha256'][:16])}, this spec's {digest[:16]}); valid: "
            f"{_VALID_OUT}",
            MANIFEST,
        )
    return manifest


def done_rows(out: str | Path, ids: Iterable[str] | None = None) -> dict[str, str]:
    """{case_id: status} of the rows of ``out`` (the first row of a case wins).

    Raises:
        SweepFolderError: see :func:`read_rows`; with ``ids`` (the plan's case ids, read
            once, never held as a set), a row of a case not among them: the rows of another
            plan, which the counts would take for this plan's.
    """
    path = Path(out) / ROWS
    done: dict[str, str] = {}
    first: dict[str, int] = {}  # case_id -> its first line
    for n, row in enumerate(read_rows(path), 1):
        done.setdefault(row["case_id"], row["status"])
        first.setdefault(row["case_id"], n)
    if ids is not None and done:
        for case in ids:
            first.pop(case, None)
        if first:
            case, n = min(first.items(), key=lambda item: item[1])
            raise SweepFolderError(
                path.parent,
                f"the row of case {shown(case)}, not a case of this spec; valid: the rows of "
                "this spec's cases only",
                ROWS,
                n,
            )
    return done


def _unique(rows: Iterable[Mapping[str, Any]]) -> list[Mapping[str, Any]]:
    seen: set[str] = set()
    out = []
    for row in rows:
        if row["case_id"] not in seen:
            seen.add(row["case_id"])
            out.append(row)
    return sorted(out, key=lambda r: r["case_index"])


def rows_table(rows: Iterable[Mapping[str, Any]]) -> Any:
    """A ``pyarrow.Table`` of rows (the first of each case id, by case index): the fixed
    columns first, then the others (rest errors, knobs) in order of first appearance, each
    of its type in :mod:`delta_pin.schema` (:func:`~delta_pin.schema.arrow_table`: a
    missing value is null, a column of mixed values JSON text).

    Raises:
        OptionalDependencyError: pyarrow is not installed (:data:`PARQUET_HINT`).
    """
    _pyarrow("a sweep's table (rows_table, load_results)")
    return arrow_table(_unique(rows), METRIC_COLUMNS)


def results_manifest(out: str | Path) -> dict[str, Any]:
    """The manifest of the sweep folder ``out``, to read its results.

    Raises:
        SweepFolderError: ``out`` is missing, not a folder, or not a sweep folder (no sweep
            manifest, or one that is not a sweep's).
    """
    folder = file_path("out", out)
    valid = "valid: a folder that delta-pin sweep wrote (--out DIR)"
    if not folder.is_dir():
        what = "a file, not a folder" if folder.exists() else "no such folder"
        raise SweepFolderError(folder, f"{what}; {valid}")
    manifest = read_sweep_manifest(folder)
    if manifest is None:
        raise SweepFolderError(folder, f"no {MANIFEST}: not a sweep folder; {valid}")
    return manifest


def load_results(out: str | Path) -> Any:
    """The results of a sweep folder as a ``pyarrow.Table`` (``.to_pandas()`` for pandas),
    from its rows: complete even when the sweep was killed before consolidating (a sweep
    killed before its first row is an empty table).

    Raises:
        SweepFolderError: ``out`` is not a sweep folder (:func:`results_manifest`), or a row
            is malformed (naming its line).
        OptionalDependencyError: pyarrow is not installed (:data:`PARQUET_HINT`; the rows
            are in ``rows.jsonl``, one JSON object a line).
    """
    results_manifest(out)
    return rows_table(read_rows(Path(out) / ROWS))


def _clean(value: Any) -> Any:
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


class SweepStore:
    """The folder of one sweep, locked for writing while open (a context manager).

    The folder is checked (:func:`check_folder`) before anything is created in it, and again
    under the lock; with ``ids`` (the plan's case ids), a row of another case is refused.

    Raises:
        SweepFolderError: ``out`` is a file, not a sweep folder of this plan (rows without a
            manifest, another spec's manifest, other files), or holds a malformed row.
        SweepEngineError: another driver holds the folder.
    """

    def __init__(self, out: str | Path, digest: str, ids: Iterable[str] | None = None) -> None:
        self.out = Path(out)
        self.digest = digest
        self.ids = ids
        check_folder(self.out, digest)  # before anything is written
        try:
            self.out.mkdir(parents=True, exist_ok=True)
        except (OSError, ValueError) as exc:  # ValueError: a NUL in the path
            reason = f"cannot create it ({getattr(exc, 'strerror', None) or exc})"
            raise SweepFolderError(self.out, f"{reason}; valid: {_VALID_OUT}") from None
        self._lock: IO[Any] | None = None
        self._rows: IO[bytes] | None = None
        self._manifest: dict[str, Any] | None = None
        self.done: dict[str, str] = {}  # case_id -> status

    def __enter__(self) -> SweepStore:
        self._lock = open(self.out / LOCK, "a+", encoding="utf-8")
        try:
            import fcntl

            fcntl.flock(self._lock.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
        except ImportError:  # pragma: no cover - not POSIX: no lock
            pass
        except OSError as exc:
            self._lock.close()
            raise SweepEngineError(f"another sweep is writing into {self.out}") from exc
        try:
            self._manifest = check_folder(self.out, self.digest)  # again, under the lock
            self.done = done_rows(self.out, self.ids)
            self._repair()
            self._rows = open(self.out / ROWS, "ab", buffering=0)  # noqa: SIM115
        except BaseException:
            self.close()
            raise
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def close(self) -> None:
        if self._rows is not None:
            self._rows.close()  # unbuffered: nothing left to write
            self._rows = None
        if self._lock is not None:
            self._lock.close()  # releases the flock
            self._lock = None

    def _repair(self) -> None:
        """Cut a torn last line (a kill during a write) so the next row starts on its own
        (:func:`read_rows` has checked the file: every line before it is a row, and it is
        at most :data:`MAX_ROW_BYTES`)."""
        path = self.out / ROWS
        if not path.is_file() or path.stat().st_size == 0:
            return
        with open(path, "rb+") as fh:
            size = fh.seek(0, os.SEEK_END)
            start = max(0, size - MAX_ROW_BYTES - 1)
            fh.seek(start)
            tail = fh.read()
            if tail.endswith(b"\n"):
                return
            fh.truncate(start + tail.rfind(b"\n") + 1)

    @property
    def runs_dir(self) -> Path:
        return self.out / RUNS

    def append(self, row: Mapping[str, Any]) -> None:
        """Write one finished row and make it durable (fsync) before returning.

        Raises:
            SweepWriteError: the row cannot be written or made durable (a full disk): the
                file is cut back to before it (or left with a torn last line, cut when the
                folder is reopened), so the case stays unfinished and a resume runs it.
        """
        assert self._rows is not None, "the store is not open"
        line = json.dumps({k: _clean(v) for k, v in row.items()}, allow_nan=False)
        encoded = (line + "\n").encode("utf-8")
        data = memoryview(encoded)
        fd = self._rows.fileno()
        size = os.fstat(fd).st_size
        cut = False
        try:
            while data:
                data = data[os.write(fd, data) :]
            os.fsync(fd)
        except OSError as exc:
            cut = True
            with contextlib.suppress(OSError):
                os.ftruncate(fd, size)
            reason = exc.strerror or str(exc)
            path = self.out / ROWS
            raise SweepWriteError(path, exc.errno, reason, row["case_id"], self.out) from exc
        finally:
            # the row counts once its every byte is in the file, also when a signal's
            # exception (Ctrl-C, SIGTERM) left this call during the fsync or after the
            # write: the manifest written on the way out then counts what the file holds
            if not cut and os.fstat(fd).st_size >= size + len(encoded):
                self.done.setdefault(row["case_id"], row["status"])

    def consolidate(self) -> Path | None:
        """Rewrite ``results.parquet`` from the rows, atomically; returns its path (``None``,
        nothing written, without pyarrow: :func:`has_parquet`)."""
        if not has_parquet():
            return None
        import pyarrow.parquet as pq

        table = rows_table(read_rows(self.out / ROWS))
        path = self.out / TABLE
        with atomic_write(path, "wb") as fh:
            pq.write_table(table, fh)
        return path

    def manifest(self) -> dict[str, Any] | None:
        """The folder's manifest (checked: :func:`read_sweep_manifest`), ``None`` if none."""
        return read_sweep_manifest(self.out)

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
