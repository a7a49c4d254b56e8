"""Writing files and result folders so that an interrupted run never leaves half of either.

A file is written to a temporary name beside it and renamed; a results folder is built in a
staging folder beside it and swapped in whole, with a manifest written last, so a reader can
tell a complete folder from anything else (:func:`read_manifest`).
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import os
import shutil
import signal
from collections.abc import Iterator
from pathlib import Path
from types import FrameType
from typing import IO, Any

from .errors import InvalidParameterError, ModelFileError

__all__ = [
    "MANIFEST",
    "atomic_write",
    "write_text_atomic",
    "staged_folder",
    "read_manifest",
    "sigterm_as_interrupt",
    "Terminated",
]

#: Name of the manifest a complete results folder holds (written last).
MANIFEST = "manifest.json"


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
        for tmp in final.parent.glob(f".{final.name}.*.tmp"):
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


@contextlib.contextmanager
def staged_folder(out: str | os.PathLike[str], about: dict[str, Any]) -> Iterator[Path]:
    """Build a results folder in a staging folder beside ``out`` and swap it in whole.

    The block writes into the yielded staging path. When it ends without an exception, a
    manifest (``about`` plus every file's size [bytes] and SHA-256, ``"complete": true``) is
    written last, the old ``out`` (if any) is moved aside and the staging folder takes its
    place. On any exception or interrupt the staging folder is deleted and ``out`` is left
    as it was: a folder is always either the old complete one or the new complete one.
    """
    final = Path(out)
    if final.exists() and not final.is_dir():
        raise ModelFileError(final, "a file stands where the results folder is to be written")
    _make_folder(final.parent)
    for suffix in (".staging", ".old"):  # left by a SIGKILL: no handler could run
        for stale in final.parent.glob(f".{final.name}.*{suffix}"):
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
        files = {
            str(p.relative_to(stage)): {"size_bytes": p.stat().st_size, "sha256": _sha256(p)}
            for p in sorted(stage.rglob("*"))
            if p.is_file()
        }
        manifest = {**about, "complete": True, "files": files}
        write_text_atomic(stage / MANIFEST, json.dumps(manifest, indent=2, sort_keys=True) + "\n")
        with _signals_deferred():  # the swap and the removal of the old folder are one step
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
        for name, entry in manifest.get("files", {}).items():
            p = root / name
            if not p.is_file() or p.stat().st_size != entry["size_bytes"]:
                raise ModelFileError(p, "listed in the manifest but missing or of another size")
            if _sha256(p) != entry["sha256"]:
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
