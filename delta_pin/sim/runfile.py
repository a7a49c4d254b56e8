"""The run record: the ``.npz`` file of one run (written by the runner, replayed by the viewer).

The file holds ``t`` and ``q`` and, when known, the other arrays of :class:`RunRecord`, under
the field names; keys it does not know are ignored on reading (and never decompressed).
Reading trusts nothing in the file: the archive is opened without numpy's loader (so nothing
is ever unpickled), each array's header is checked (real numbers only, a shape its data
fills exactly) and the total size is bounded before anything is allocated.
"""

from __future__ import annotations

import math
import os
import stat
import struct
import warnings
import zipfile
import zlib
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import IO, Any

import numpy as np
from numpy.lib import format as npy
from numpy.typing import NDArray

from ..errors import (
    InvalidInputError,
    InvalidParameterError,
    ModelFileError,
    OpenLoopWarning,
    RunFileError,
)
from ..files import atomic_write
from ..typing import Array
from ..validation import array, file_path, flags, positive, positive_int

__all__ = ["RunRecord", "KEYS", "MAX_BYTES", "CLOSURE_TOLERANCE", "warn_open_loops"]

#: The arrays of a run file, in the order they are written.
KEYS = (
    "t",
    "q",
    "x_desired",
    "x",
    "payload",
    "q_actuated",
    "q_desired_actuated",
    "tau",
    "payload_mass",
)

#: The largest run file read unless told otherwise (``max_bytes``): the arrays it declares,
#: counted as float64 in memory [bytes] (docs/meshcat.md).
MAX_BYTES = 1 << 30

#: The largest closure position residual [m] of an exported configuration (a run file, an
#: HTML animation) without an :class:`~delta_pin.errors.OpenLoopWarning`: the full plant's
#: default divergence residual, so that a run it finished never warns.
CLOSURE_TOLERANCE = 1e-4


def warn_open_loops(model: Any, t: Array, q: Array, what: str, stacklevel: int = 3) -> float:
    """Warn (:class:`~delta_pin.errors.OpenLoopWarning`) if a configuration of ``q`` (N, nq)
    at times ``t`` [s] is off ``model``'s closed loops (a
    :class:`~delta_pin.robot.model.DeltaModel`) by more than :data:`CLOSURE_TOLERANCE`;
    ``what`` names the export. Returns the largest residual [m]."""
    residual, k = model.largest_closure_residual(q)
    residual = float(residual)
    if not residual <= CLOSURE_TOLERANCE:
        warning = OpenLoopWarning(residual, CLOSURE_TOLERANCE, k, float(t[k]), what)
        warnings.warn(warning, stacklevel=stacklevel)
    return residual


_WHAT = "a .npz run file (a zip archive of .npy arrays, as `simulate --out` and `reproduce` write)"
_MIB = float(1 << 20)
# What a corrupt or hostile archive can raise while it is parsed or decompressed.
_CORRUPT = (
    OSError,
    EOFError,
    ValueError,
    zipfile.BadZipFile,
    zlib.error,
    struct.error,
    NotImplementedError,  # an unknown compression method
    RuntimeError,  # an encrypted member
    OverflowError,
)


def _one_line(exc: BaseException) -> str:
    return " ".join(f"{type(exc).__name__}: {exc}".split())[:200]


def _open_file(path: Path) -> IO[bytes]:
    """The file opened for reading, if it is a regular file (never blocks on a FIFO)."""
    try:
        fd = os.open(path, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0))
    except (FileNotFoundError, NotADirectoryError):
        raise RunFileError(path, None, f"no such file: expected {_WHAT}") from None
    except (OSError, ValueError) as exc:
        reason = exc.strerror if isinstance(exc, OSError) and exc.strerror else exc
        raise RunFileError(path, None, f"cannot be read ({reason})") from exc
    mode = os.fstat(fd).st_mode
    if not stat.S_ISREG(mode):
        os.close(fd)
        kind = "a folder" if stat.S_ISDIR(mode) else "not a regular file"
        raise RunFileError(path, None, f"is {kind}: expected {_WHAT}")
    return os.fdopen(fd, "rb")


def _not_a_zip(head: bytes) -> str:
    """Why a file that does not open as a zip archive is not a run file."""
    if not head:
        return f"the file is empty: expected {_WHAT}"
    if head.startswith(npy.MAGIC_PREFIX):
        return f"a single .npy array (numpy.save), not {_WHAT}"
    if head.startswith(b"PK"):
        return f"a truncated or corrupt zip archive: expected {_WHAT}"
    try:
        text = head.decode("utf-8")
    except UnicodeDecodeError:
        text = ""
    if text and all(c.isprintable() or c.isspace() for c in text):
        return f"a text file (CSV? JSON?), not {_WHAT}"
    return f"not {_WHAT}"


def _header(path: Path, zf: zipfile.ZipFile, info: zipfile.ZipInfo, key: str) -> tuple[int, ...]:
    """The shape of one member's array, once its .npy header is checked: real numbers, and
    data that fills the shape exactly (RunFileError naming ``key``)."""

    def bad(reason: str) -> RunFileError:
        return RunFileError(path, key, reason)

    if info.flag_bits & 0x1:
        raise bad("the member is encrypted: a run file's arrays are plain .npy")
    try:
        with zf.open(info) as fp:
            try:
                version = npy.read_magic(fp)
                if version == (1, 0):
                    shape, _, dtype = npy.read_array_header_1_0(fp)
                elif version == (2, 0):
                    shape, _, dtype = npy.read_array_header_2_0(fp)
                else:
                    raise bad(f".npy format version {version} is not read (1.0 and 2.0 are)")
            except _CORRUPT as exc:
                raise bad("not a .npy array (its header is missing or malformed)") from exc
            data = info.file_size - fp.tell()
    except RunFileError:
        raise
    except _CORRUPT as exc:
        raise bad(
            f"cannot be read: the archive is truncated or corrupt ({_one_line(exc)})"
        ) from exc
    if dtype.hasobject:
        raise bad(
            "holds Python objects (dtype object), which are never loaded: "
            "a run file's arrays hold numbers (float, int or bool)"
        )
    if dtype.kind not in "biuf":
        raise bad(
            f"holds values of dtype {dtype}: a run file's arrays hold real numbers "
            "(float, int or bool)"
        )
    if any(n < 0 for n in shape):
        raise bad(f"declares the shape {shape}: lengths must be >= 0")
    size = math.prod(shape) * dtype.itemsize
    if size != data:
        raise bad(
            f"declares the shape {shape} of {dtype} ({size} bytes) but holds {data} bytes: "
            "truncated or corrupt"
        )
    return tuple(shape)


def _read_member(path: Path, zf: zipfile.ZipFile, info: zipfile.ZipInfo, key: str) -> Array:
    """One member's array, its header checked by :func:`_header`; zipfile checks the CRC."""
    try:
        with zf.open(info) as fp:
            arr = npy.read_array(fp, allow_pickle=False)
            fp.read(1)  # reach the member's end, where zipfile compares the CRC
    except _CORRUPT as exc:
        raise RunFileError(
            path, key, f"cannot be read: the archive is truncated or corrupt ({_one_line(exc)})"
        ) from exc
    return np.asarray(arr)


def _read_npz(path: Path, max_bytes: int) -> tuple[dict[str, Array], list[str]]:
    """The arrays of :data:`KEYS` in the run file at ``path``, and the names of all its
    members. Every header is checked, and the total (as float64) against ``max_bytes``,
    before any data is read."""
    with _open_file(path) as fh:
        try:
            head = fh.read(64)
            fh.seek(0)
        except OSError as exc:
            raise RunFileError(path, None, f"cannot be read ({exc.strerror or exc})") from exc
        try:
            zf = zipfile.ZipFile(fh)
        except _CORRUPT as exc:
            raise RunFileError(path, None, _not_a_zip(head)) from exc
        with zf:
            members = {info.filename: info for info in zf.infolist()}
            found = {
                key: info
                for key in KEYS
                if (info := members.get(f"{key}.npy", members.get(key))) is not None
            }
            shapes = {key: _header(path, zf, info, key) for key, info in found.items()}
            total = sum(8 * math.prod(shape) for shape in shapes.values())
            if total > max_bytes:
                big = max(shapes, key=lambda k: math.prod(shapes[k]))
                raise RunFileError(
                    path,
                    big,
                    f"declares the shape {shapes[big]}: the arrays take {total / _MIB:.1f} MiB "
                    f"as float64, more than the limit of {max_bytes / _MIB:.1f} MiB (max_bytes)",
                )
            arrays = {key: _read_member(path, zf, info, key) for key, info in found.items()}
    names = [n[:-4] if n.endswith(".npy") else n for n in members]
    return arrays, names


@dataclass
class RunRecord:
    """One recorded run, as :func:`~delta_pin.view.play_file` and
    :func:`~delta_pin.view.export_file` read it.

    Attributes:
        t: times [s], (N,), non-decreasing.
        q: full configurations, (N, nq).
        x_desired: desired platform positions [m], (M, 3), or None.
        x: actual platform positions [m], (K, 3), or None (the viewer computes them from q).
        payload: (N,) booleans, True while the payload is carried, or None.
        payload_mass: the payload's mass [kg], or None.
        q_actuated, q_desired_actuated: true and desired actuated angles [rad], (N, 3), or None.
        tau: joint torques [N m], (N, 3), or None.
    """

    t: Array
    q: Array
    x_desired: Array | None = None
    x: Array | None = None
    payload: NDArray[np.bool_] | None = None
    payload_mass: float | None = None
    q_actuated: Array | None = None
    q_desired_actuated: Array | None = None
    tau: Array | None = None

    @classmethod
    def load(
        cls, path: str | os.PathLike[str], nq: int | None = None, *, max_bytes: int = MAX_BYTES
    ) -> RunRecord:
        """Read and validate a run file; ``nq`` checks the width of ``q``; ``max_bytes``
        bounds the arrays read (as float64 [bytes], default :data:`MAX_BYTES`).

        Anything else than a valid run file (missing, a folder, empty, truncated, text,
        objects, too large, an invalid array) raises :class:`~delta_pin.errors.RunFileError`
        naming the file, the array and what is valid.
        """
        file = file_path("path", path)
        if nq is not None:
            nq = positive_int("nq", nq)
        max_bytes = positive_int("max_bytes", max_bytes)
        arrays, names = _read_npz(file, max_bytes)
        for key in ("t", "q"):
            if key not in arrays:
                there = sorted(names)
                listed = f"{there[:12]}{' ...' if len(there) > 12 else ''}" if there else "none"
                raise RunFileError(
                    file,
                    key,
                    f"missing: a run file holds the arrays 't' and 'q' (and optionally "
                    f"{list(KEYS[2:])}); this one holds {listed}",
                )
        return cls.from_arrays(arrays, nq=nq, source=file)

    @classmethod
    def from_arrays(
        cls,
        arrays: Mapping[str, Any],
        nq: int | None = None,
        source: str | os.PathLike[str] = "<arrays>",
    ) -> RunRecord:
        """Validate arrays keyed as in the file (:class:`~delta_pin.errors.RunFileError`
        naming ``source`` and the key); keys not in :data:`KEYS` are ignored."""
        if not isinstance(arrays, Mapping):
            raise InvalidParameterError("arrays", type(arrays).__name__, "a mapping key -> array")
        if nq is not None:
            nq = positive_int("nq", nq)

        def real_numbers(key: str) -> Any:
            value = arrays[key]
            try:
                kind: str = np.asarray(value).dtype.kind
            except (TypeError, ValueError, OverflowError):
                kind = ""  # ragged or odd: the checks below say what is valid
            if kind == "c":
                raise RunFileError(source, key, "complex numbers: the arrays hold real numbers")
            return value

        def field(key: str, shape: tuple[int | None, ...], unit: str = "") -> Array:
            try:
                return array(key, real_numbers(key), shape, unit)
            except InvalidInputError as exc:
                raise RunFileError(source, key, exc.valid) from exc

        for key in ("t", "q"):
            if key not in arrays:
                raise RunFileError(
                    source, key, f"missing (there are {sorted(arrays) or 'no arrays'})"
                )
        # A float128 or int beyond float64 becomes inf (refused as not finite), silently.
        with np.errstate(over="ignore", invalid="ignore"):
            t = field("t", (None,), "s")
            if np.any(np.diff(t) < 0):
                raise RunFileError(source, "t", "times must be non-decreasing")
            if not math.isfinite(float(t[-1]) - float(t[0])):
                raise RunFileError(source, "t", "the run's duration t[-1] - t[0] is not finite")
            out = cls(t=t, q=field("q", (t.size, nq)))
            for key in ("x_desired", "x"):
                if key in arrays:
                    setattr(out, key, field(key, (None, 3), "m"))
            for key in ("q_actuated", "q_desired_actuated", "tau"):
                if key in arrays:
                    setattr(out, key, field(key, (t.size, 3)))
            try:
                if "payload" in arrays:
                    out.payload = flags("payload", real_numbers("payload"), t.size)
                if "payload_mass" in arrays:
                    mass = np.asarray(arrays["payload_mass"])[()]
                    out.payload_mass = positive("payload_mass", mass, "kg")
            except (InvalidInputError, InvalidParameterError) as exc:
                raise RunFileError(source, exc.name, exc.valid) from exc
        return out

    def arrays(self) -> dict[str, Any]:
        """The file's arrays: those set, in :data:`KEYS` order (``payload_mass`` 0-d float64)."""
        out: dict[str, Any] = {}
        for key in KEYS:
            value = getattr(self, key)
            if value is not None:
                out[key] = np.float64(value) if key == "payload_mass" else value
        return out

    def save(self, path: str | os.PathLike[str]) -> Path:
        """Write the record as a compressed ``.npz`` at ``path`` (atomically); return the path."""
        with atomic_write(path, "wb") as fh:
            try:
                np.savez_compressed(fh, **self.arrays())
            except OSError as exc:  # e.g. the disk is full
                raise ModelFileError(path, f"cannot write: {exc.strerror or exc}") from exc
        return Path(path)
