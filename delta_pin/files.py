"""Writing result and model files so that an interrupted run never leaves half a file."""

from __future__ import annotations

import contextlib
import os
from collections.abc import Iterator
from pathlib import Path
from typing import IO, Any

from .errors import InvalidParameterError, ModelFileError

__all__ = ["atomic_write", "write_text_atomic"]


@contextlib.contextmanager
def atomic_write(path: str | os.PathLike[str], mode: str = "w") -> Iterator[IO[Any]]:
    """Open a temporary file beside ``path`` for writing; rename it to ``path`` only
    when the block ends without an exception (including KeyboardInterrupt), else
    delete it. ``mode``: ``"w"`` (text, UTF-8, newline as written) or ``"wb"``.
    The folder is created; the file gets the usual permissions (umask), not a
    temporary file's 0600."""
    if mode not in ("w", "wb"):
        raise InvalidParameterError("mode", mode, "'w' or 'wb'")
    final = Path(path)
    try:
        final.parent.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ModelFileError(final.parent, f"cannot create the folder: {exc}") from exc
    tmp = final.with_name(f".{final.name}.{os.getpid()}.tmp")
    try:
        fh: IO[Any] = (
            open(tmp, "wb") if mode == "wb" else open(tmp, "w", encoding="utf-8", newline="")
        )
    except OSError as exc:
        raise ModelFileError(final, f"cannot write: {exc}") from exc
    try:
        with fh:
            yield fh
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, final)
    except BaseException:
        with contextlib.suppress(OSError):
            tmp.unlink()
        raise


def write_text_atomic(path: str | os.PathLike[str], text: str) -> Path:
    """Write ``text`` (UTF-8) to ``path`` through :func:`atomic_write`; return the path."""
    with atomic_write(path) as fh:
        fh.write(text)
    return Path(path)
