"""Writing files and result folders so that an interrupted run never leaves half of either.

A file is written to a temporary name beside it and renamed; a results folder is built in a
staging folder beside it and swapped in whole, with a manifest written last, so a reader can
tell a complete folder from anything else (:func:`read_manifest`).
"""

from __future__ import annotations

import contextlib
import errno
import glob
import hashlib
import json
import os
import shutil
import signal
from collections.abc import Iterator
from pathlib import Path
from types import FrameType
from typing import IO, Any

from .errors import InvalidParameterError, ModelFileError, OutputFolderError

__all__ = [
    "MANIFEST",
    "atomic_write",
    "write_text_atomic",
    "STAGED_JOBS",
    "check_results_folder",
    "staged_folder",
    "read_manifest",
    "sigterm_as_interrupt",
    "Terminated",
]

#: Name of the manifest a complete results folder holds (written last).
MANIFEST = "manifest.json"

#: The jobs that write staged results folders. A folder that one of them wrote may be
#: written again by any of them: the files of the job that writes are replaced, the files
#: of the others are carried into the new folder. Anything else in the way is refused.
STAGED_JOBS = ("reproduce", "study", "optimize")

_VALID_OUT = (
    "a new or empty folder, or a results folder that delta-pin's reproduce, study or "
    "optimize wrote and that holds nothing its manifest does not list"
)


def _make_folder(folder: Path) -> None:
    """Create ``folder`` and its parents; :class:`ModelFileError` naming what is in the way."""
    for parent in (folder, *folder.parents):
        if parent.exists():
            if not parent.is_dir():
                raise ModelFileError(parent, "a file stands where a folder is needed")
            break
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except (OSError, ValueError) as exc:
        reason = getattr(exc, "strerror", None) or exc
        raise ModelFileError(folder, f"cannot create the folder: {reason}") from exc


def _pid_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def _remove_stale_temporaries(final: Path) -> None:
    """Delete ``.NAME.PID.tmp`` files beside ``final`` left by processes that no longer run
    (a SIGKILL leaves them: no handler can run)."""
    with contextlib.suppress(OSError):
        for tmp in final.parent.glob(f".{glob.escape(final.name)}.*.tmp"):
            pid = tmp.name[len(final.name) + 2 : -4]
            if pid.isdigit() and int(pid) != os.getpid() and not _pid_alive(int(pid)):
                tmp.unlink(missing_ok=True)


@contextlib.contextmanager
def atomic_write(path: str | os.PathLike[str], mode: str = "w") -> Iterator[IO[Any]]:
    """Open a temporary file beside ``path``; rename it to ``path`` only when the block ends
    without an exception, else delete it (KeyboardInterrupt and, under
    :func:`sigterm_as_interrupt`, SIGTERM included). ``mode``: ``"w"`` (text, UTF-8, newlines
    as written) or ``"wb"``. The folder is created; the file gets the usual permissions."""
    if mode not in ("w", "wb"):
        raise InvalidParameterError("mode", mode, "'w' or 'wb'")
    final = Path(path)
    _make_folder(final.parent)
    if final.is_dir():
        raise ModelFileError(final, "a folder stands where the file is to be written")
    _remove_stale_temporaries(final)
    tmp = final.with_name(f".{final.name}.{os.getpid()}.tmp")
    try:  # from before the temporary exists, so an interrupt at any point removes it
        try:
            fh: IO[Any] = (
                open(tmp, "wb") if mode == "wb" else open(tmp, "w", encoding="utf-8", newline="")
            )
        except OSError as exc:
            raise ModelFileError(final, f"cannot write: {exc.strerror or exc}") from exc
        with fh:
            yield fh
            try:
                fh.flush()
                os.fsync(fh.fileno())
            except OSError as exc:  # e.g. the disk is full
                raise ModelFileError(final, f"cannot write: {exc.strerror or exc}") from exc
        try:
            os.replace(tmp, final)
        except OSError as exc:
            raise ModelFileError(final, f"cannot write: {exc.strerror or exc}") from exc
    except BaseException:
        with contextlib.suppress(OSError):
            tmp.unlink(missing_ok=True)
        raise


def write_text_atomic(path: str | os.PathLike[str], text: str) -> Path:
    """Write ``text`` (UTF-8) to ``path`` through :func:`atomic_write`; return the path."""
    with atomic_write(path) as fh:
        fh.write(text)
    return Path(path)


def _sha256(path: Path) -> str:
    digest = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


@contextlib.contextmanager
def _signals_deferred() -> Iterator[None]:
    """Hold SIGINT and SIGTERM until the block ends (they are delivered then)."""
    held = {signal.SIGINT, signal.SIGTERM}
    try:
        previous = signal.pthread_sigmask(signal.SIG_BLOCK, held)
    except (AttributeError, ValueError, OSError):  # no pthread_sigmask here
        yield
        return
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, previous)


def _entries(root: Path) -> list[Path]:
    """Every entry under ``root`` (files, folders, links; links not followed), sorted."""
    found: list[Path] = []
    for here, dirs, names in os.walk(root, onerror=_raise):
        found += [Path(here, n) for n in (*dirs, *names)]
    return sorted(found)


def _raise(exc: OSError) -> None:
    raise exc


def _listed_files(manifest: dict[str, Any]) -> dict[str, str]:
    """{relative path: the job that wrote it} of a verified staged manifest (older manifests
    have no per-file job: their files are the manifest's job's)."""
    return {
        Path(name).as_posix(): str(entry.get("job", manifest["job"]))
        for name, entry in manifest.get("files", {}).items()
    }


def check_results_folder(out: Any, job: str) -> tuple[Path, dict[str, str]]:
    """Check, before any work, that the results folder ``out`` of ``job`` (one of
    :data:`STAGED_JOBS`) may be written: it does not exist, is empty, or holds a complete
    folder written by a staged job, unchanged since (every listed file of the same size and
    SHA-256), with nothing its manifest does not list. The current folder, its parents, a
    symbolic link and an empty path are refused.

    Returns:
        The path to stage beside, and {relative path: job} of the files the folder holds now
        ({} when it is new or empty).

    Raises:
        OutputFolderError: naming the path, what is in the way and what is valid.
    """
    if job not in STAGED_JOBS:
        raise InvalidParameterError("job", job, f"one of {list(STAGED_JOBS)}")
    if not isinstance(out, (str, os.PathLike)) or not str(out).strip() or "\0" in str(out):
        raise OutputFolderError(out, "not a folder path", _VALID_OUT)
    path = Path(out)
    if path.is_symlink():
        raise OutputFolderError(out, "a symbolic link stands there (give its target)", _VALID_OUT)
    full = path.resolve()
    cwd = Path.cwd().resolve()
    if full == cwd or full in cwd.parents:
        what = "the current folder" if full == cwd else "a parent of the current folder"
        raise OutputFolderError(out, f"it is {what}, which the results would replace", _VALID_OUT)
    if path.name in ("", ".", ".."):
        path = full  # a staging folder beside it needs a name
    if not path.exists():
        return path, {}
    if not path.is_dir():
        raise OutputFolderError(out, "a file stands there", _VALID_OUT)
    try:
        entries = _entries(path)
    except OSError as exc:
        raise OutputFolderError(out, f"cannot list it: {exc.strerror or exc}", _VALID_OUT) from exc
    if not entries:
        return path, {}
    if not (path / MANIFEST).is_file() or (path / MANIFEST).is_symlink():
        first = entries[0].relative_to(path)
        raise OutputFolderError(
            out,
            f"it holds {first} and no delta-pin manifest: it is not a results folder",
            _VALID_OUT,
        )
    try:
        manifest = read_manifest(path)
        if manifest.get("job") not in STAGED_JOBS:
            raise ValueError(f"its manifest is of the job {manifest.get('job')!r}")
        listed = _listed_files(manifest)
    except (ModelFileError, ValueError) as exc:
        reason = str(exc)  # a ModelFileError's names the file
        raise OutputFolderError(
            out, f"not a results folder delta-pin can replace: {reason}", _VALID_OUT
        ) from None
    parents = {p.as_posix() for name in listed for p in Path(name).parents}
    unlisted = []
    for entry in entries:  # a link is never written by a staged job
        rel = entry.relative_to(path).as_posix()
        if entry.is_symlink():
            unlisted.append(rel)
        elif not ((rel == MANIFEST or rel in listed) and entry.is_file()) and not (
            rel in parents and entry.is_dir()
        ):
            unlisted.append(rel)
    if unlisted:
        shown = ", ".join(unlisted[:3]) + (f" and {len(unlisted) - 3} more" if unlisted[3:] else "")
        raise OutputFolderError(
            out,
            f"it holds what its manifest does not list (delta-pin did not write it): {shown}",
            _VALID_OUT,
        )
    return path, listed


@contextlib.contextmanager
def staged_folder(out: str | os.PathLike[str], about: dict[str, Any]) -> Iterator[Path]:
    """Build a results folder in a staging folder beside ``out`` and swap it in whole.

    ``about["job"]`` names the job (one of :data:`STAGED_JOBS`); ``out`` must pass
    :func:`check_results_folder` on entry (before any work) and again once the new files
    are hashed; with signals held, the folder's entries are listed a last time (a file put
    there meanwhile is refused, not deleted), the files of the other jobs are carried into
    the new folder (hard links where the file system allows, else copies), the manifest
    (``about`` plus every file's size [bytes], SHA-256 and job, ``"complete": true``) is
    written last and the folders are swapped. Empty folders the block left are dropped. On
    any exception or interrupt the staging folder is deleted and ``out`` is left as it
    was: a folder is always either the old complete one or the new complete one. A
    previous folder that a killed process left moved aside (``out`` missing) is put back
    first.
    """
    job = str(about.get("job"))
    final, _ = check_results_folder(out, job)
    _make_folder(final.parent)
    if _recover(final):  # a killed swap's previous folder is back: check it as it is
        final, _ = check_results_folder(out, job)
    for suffix in (".staging", ".old"):  # left by a SIGKILL: no handler could run
        for stale in final.parent.glob(f".{glob.escape(final.name)}.*{suffix}"):
            pid = stale.name[len(final.name) + 2 : -len(suffix)]
            if pid.isdigit() and not _pid_alive(int(pid)):
                shutil.rmtree(stale, ignore_errors=True)
    stage = final.with_name(f".{final.name}.{os.getpid()}.staging")
    old = final.with_name(f".{final.name}.{os.getpid()}.old")
    try:
        shutil.rmtree(stage, ignore_errors=True)
        try:
            stage.mkdir()
        except OSError as exc:
            raise ModelFileError(final, f"cannot write: {exc.strerror or exc}") from exc
        yield stage
        _drop_empty_folders(stage)
        written = {p.relative_to(stage).as_posix() for p in stage.rglob("*") if p.is_file()}
        files = {
            name: {
                "size_bytes": (stage / name).stat().st_size,
                "sha256": _sha256(stage / name),
                "job": job,
            }
            for name in written
        }
        _, before = check_results_folder(final, job)  # hashed and listed again
        entries = set(_entries(final)) if final.exists() else set()
        old_files = read_manifest(final, verify=False)["files"] if before else {}
        with _signals_deferred():  # from the last look to the swap, nothing can come between
            if (set(_entries(final)) if final.exists() else set()) != entries:
                check_results_folder(final, job)  # names what came in
                raise OutputFolderError(
                    out, "it changed while the results were written", _VALID_OUT
                )
            for name, owner in before.items():
                if owner != job and name not in written:
                    _carry(final / name, stage / name, out)
                    files[name] = {**old_files[name], "job": owner}
            manifest = {**about, "complete": True, "files": dict(sorted(files.items()))}
            text = json.dumps(manifest, indent=2, sort_keys=True) + "\n"
            write_text_atomic(stage / MANIFEST, text)
            if final.exists():
                os.replace(final, old)
            os.replace(stage, final)
            shutil.rmtree(old, ignore_errors=True)
    except BaseException:  # Python runs a signal's handler late: possibly mid-swap
        shutil.rmtree(stage, ignore_errors=True)
        if old.exists():
            if final.exists():  # the new folder is in place: the old one is garbage
                shutil.rmtree(old, ignore_errors=True)
            else:
                os.replace(old, final)
        raise


def _recover(final: Path) -> bool:
    """Put back the previous folder a killed process moved aside (``.NAME.PID.old`` of a
    dead PID, with a complete manifest) when ``final`` is missing; whether it did."""
    if final.exists() or final.is_symlink():
        return False
    for old in sorted(final.parent.glob(f".{glob.escape(final.name)}.*.old")):
        pid = old.name[len(final.name) + 2 : -4]
        if pid.isdigit() and not _pid_alive(int(pid)) and (old / MANIFEST).is_file():
            os.replace(old, final)
            return True
    return False


def _drop_empty_folders(root: Path) -> None:
    """Remove the folders under ``root`` that hold no file (deepest first)."""
    for here, _, _ in sorted(os.walk(root), key=lambda w: -len(w[0])):
        folder = Path(here)
        if folder != root and not any(folder.iterdir()):
            folder.rmdir()


#: The errors of ``os.link`` that mean "no hard link here": copy instead.
_NO_LINK = {errno.EXDEV, errno.EPERM, errno.EMLINK, errno.ENOTSUP, errno.EOPNOTSUPP}


def _carry(src: Path, dst: Path, out: Any) -> None:
    """``src`` at ``dst``: a hard link where the file system allows, else a copy; a name
    the new folder already has is refused (never overwritten)."""
    try:
        dst.parent.mkdir(parents=True, exist_ok=True)
        if dst.exists():
            raise FileExistsError(dst)
        try:
            os.link(src, dst)
        except OSError as exc:
            if exc.errno not in _NO_LINK:
                raise
            shutil.copy2(src, dst)
    except FileExistsError:
        raise OutputFolderError(
            out, f"{src.name} of another job collides with a new file", _VALID_OUT
        ) from None
    except OSError as exc:
        raise ModelFileError(dst, f"cannot carry {src}: {exc.strerror or exc}") from exc


def read_manifest(folder: str | os.PathLike[str], verify: bool = True) -> dict[str, Any]:
    """The manifest of a complete results folder; :class:`ModelFileError` if the folder is
    incomplete (no manifest) or, with ``verify``, a listed file is missing or changed."""
    root = Path(folder)
    path = root / MANIFEST
    try:
        manifest = json.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise ModelFileError(root, f"no {MANIFEST}: not a complete results folder") from None
    except (OSError, ValueError) as exc:
        raise ModelFileError(path, f"unreadable manifest: {exc}") from exc
    if not isinstance(manifest, dict) or manifest.get("complete") is not True:
        raise ModelFileError(path, "the manifest does not say the folder is complete")
    if verify:
        files = manifest.get("files", {})
        if not isinstance(files, dict):
            raise ModelFileError(path, "the manifest's 'files' entry is not a table")
        for name, entry in files.items():
            p = root / name
            if Path(name).is_absolute() or ".." in Path(name).parts or not isinstance(entry, dict):
                raise ModelFileError(path, f"the manifest lists {name!r}, not a file in the folder")
            if p.is_symlink() or not p.is_file() or p.stat().st_size != entry.get("size_bytes"):
                raise ModelFileError(p, "listed in the manifest but missing or of another size")
            if _sha256(p) != entry.get("sha256"):
                raise ModelFileError(p, "changed since the manifest was written")
    return manifest


class Terminated(KeyboardInterrupt):
    """SIGTERM, raised where the process is, so cleanup handlers run as for Ctrl-C
    (a KeyboardInterrupt: catch this class to tell the two apart)."""


@contextlib.contextmanager
def sigterm_as_interrupt() -> Iterator[None]:
    """Within the block, SIGTERM raises KeyboardInterrupt (in the main thread), so temporary
    files and staging folders are removed as on Ctrl-C. The previous handler is restored."""
    if signal.getsignal(signal.SIGTERM) is None:  # set from outside Python: leave it
        yield
        return

    def handler(signum: int, frame: FrameType | None) -> None:
        raise Terminated(f"signal {signum}")

    try:
        previous = signal.signal(signal.SIGTERM, handler)
    except ValueError:  # not the main thread
        yield
        return
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)
