"""Run files from elsewhere: whatever the bytes, :meth:`RunRecord.load` (and ``play`` /
``export_file``, which read through it) returns a valid record or raises a one-line
:class:`RunFileError` naming the file; never another exception, never a hang, never a hint
to unpickle, never an allocation the file only claims to need."""

from __future__ import annotations

import io
import math
import os
import re
import time
import tracemalloc
import zipfile
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from pages import flat, page

from delta_pin.errors import InvalidParameterError, RunFileError
from delta_pin.sim.runfile import KEYS, MAX_BYTES, RunRecord
from delta_pin.view import export_file, play_file, running_servers

NQ = 21
HYPOTHESIS = settings(
    max_examples=150,
    deadline=None,
    database=None,
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
)


def _good(n: int = 6) -> RunRecord:
    t = np.linspace(0.0, 0.5, n)
    q = np.outer(t, np.arange(NQ, dtype=float))
    x = np.column_stack([t, -t, 0 * t - 0.6])
    return RunRecord(t, q, x, x, t > 0.2, 0.3, q[:, :3], q[:, :3], 2 * q[:, :3])


@pytest.fixture(scope="module")
def valid_files(tmp_path_factory: pytest.TempPathFactory) -> dict[str, bytes]:
    """A run file as the runner writes it (compressed) and as np.savez writes it (stored)."""
    folder = tmp_path_factory.mktemp("valid")
    rec = _good()
    compressed = rec.save(folder / "c.npz").read_bytes()
    np.savez(folder / "s.npz", **rec.arrays())
    return {"compressed": compressed, "stored": (folder / "s.npz").read_bytes()}


def _refused(path: Path, key: str | None = None, **kw: Any) -> RunFileError:
    """The RunFileError loading ``path`` raises, checked for what every such error says."""
    with pytest.raises(RunFileError) as info:
        RunRecord.load(path, **kw)
    err = info.value
    text = str(err)
    assert str(path) in text and "\n" not in text, text
    assert "pickle" not in text.lower(), text  # never a hint to load data unsafely
    assert err.path == path and err.key == key, (err.key, text)
    return err


def _load_or_refuse(path: Path, nq: int | None = None) -> RunRecord | None:
    """The record at ``path``, or None if RunFileError (any other exception fails)."""
    try:
        return RunRecord.load(path, nq=nq)
    except RunFileError as err:
        text = str(err)
        assert str(path) in text and "\n" not in text and "pickle" not in text.lower(), text
        return None


def _check_valid(rec: RunRecord, nq: int | None = None) -> None:
    """What a record that loaded promises (RunRecord's contract, checked independently)."""
    n = rec.t.shape[0]
    assert rec.t.shape == (n,) and n >= 1 and rec.t.dtype == np.float64
    assert np.isfinite(rec.t).all() and (np.diff(rec.t) >= 0).all()
    assert math.isfinite(float(rec.t[-1]) - float(rec.t[0]))
    assert rec.q.ndim == 2 and rec.q.shape[0] == n and rec.q.shape[1] >= 1
    assert nq is None or rec.q.shape[1] == nq
    for name in ("x_desired", "x"):
        a = getattr(rec, name)
        assert a is None or (a.ndim == 2 and a.shape[0] >= 1 and a.shape[1] == 3)
    for name in ("q_actuated", "q_desired_actuated", "tau"):
        a = getattr(rec, name)
        assert a is None or a.shape == (n, 3)
    for a in (rec.q, rec.x_desired, rec.x, rec.q_actuated, rec.q_desired_actuated, rec.tau):
        assert a is None or (a.dtype == np.float64 and np.isfinite(a).all())
    assert rec.payload is None or (rec.payload.shape == (n,) and rec.payload.dtype == bool)
    assert rec.payload_mass is None or (
        isinstance(rec.payload_mass, float) and 0 < rec.payload_mass < math.inf
    )


def _npy(header: str, data: bytes = b"") -> bytes:
    """A .npy member with a hand-written header (format 1.0)."""
    padded = header + " " * (-(10 + len(header) + 1) % 64) + "\n"
    return b"\x93NUMPY\x01\x00" + len(padded).to_bytes(2, "little") + padded.encode() + data


def _zip(path: Path, members: dict[str, bytes], method: int = zipfile.ZIP_STORED) -> Path:
    with zipfile.ZipFile(path, "w", compression=method) as zf:
        for name, data in members.items():
            zf.writestr(name, data)
    return path


# --------------------------------------------------------------------------- each class


def test_the_classes_of_non_run_files_are_refused_by_name(tmp_path: Path) -> None:
    good = _good().save(tmp_path / "good.npz")
    raw = good.read_bytes()
    cases: dict[str, tuple[Callable[[Path], object], str]] = {
        "empty.npz": (lambda p: p.write_bytes(b""), "empty"),
        "data.csv": (lambda p: p.write_text("t,q0,q1\n0,0.1,0.2\n"), "text file"),
        "random.npz": (lambda p: p.write_bytes(bytes(range(256)) * 4), "not a .npz"),
        "half.npz": (lambda p: p.write_bytes(raw[: len(raw) // 2]), "truncated"),
        "nohead.npz": (lambda p: p.write_bytes(raw[:-1]), "truncated"),
        "array.npy": (lambda p: np.save(p, np.zeros(3)), "single .npy"),
        "folder.npz": (lambda p: p.mkdir(), "a folder"),
        "fifo.npz": (lambda p: os.mkfifo(p), "not a regular file"),  # would block a reader
    }
    for name, (make, why) in cases.items():
        path = tmp_path / name
        make(path)
        start = time.monotonic()
        err = _refused(path)
        assert why in str(err) and time.monotonic() - start < 1.0, (name, err)
    assert "no such file" in str(_refused(tmp_path / "missing.npz"))
    with pytest.raises(InvalidParameterError, match="path"):
        RunRecord.load(3)  # type: ignore[arg-type]


def test_arrays_of_objects_strings_or_complex_numbers_are_never_loaded(tmp_path: Path) -> None:
    rec = _good()
    t, q = rec.t, rec.q
    objects = np.empty(t.size, dtype=object)
    objects[:] = [float(v) for v in t]  # numbers, but pickled: refused from the header
    for key, value, why in (
        ("t", objects, "Python objects"),
        ("q", q.astype(np.complex128), "complex128"),
        ("t", t.astype("U8"), "<U8"),
        ("q", np.zeros(t.size, dtype=[("a", "f8")]), "dtype"),
        ("t", t.astype("datetime64[s]"), "datetime64"),
    ):
        arrays = {"t": t, "q": q, key: value}
        np.savez(tmp_path / "bad.npz", **arrays)
        err = _refused(tmp_path / "bad.npz", key)
        assert why in str(err) and "numbers" in str(err), err
    # An unknown member is never read, even when it holds a pickle.
    np.savez(tmp_path / "extra.npz", t=t, q=q, notes=objects)
    assert RunRecord.load(tmp_path / "extra.npz").q.shape == q.shape


def test_declared_shapes_are_checked_before_anything_is_allocated(tmp_path: Path) -> None:
    huge = "{'descr': '<f8', 'fortran_order': False, 'shape': (100000000000,), }"
    path = _zip(tmp_path / "huge.npz", {"t.npy": _npy(huge, bytes(16)), "q.npy": _npy(huge)})
    tracemalloc.start()
    try:
        err = _refused(path, "t")
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert "(100000000000,)" in str(err) and "holds 16 bytes" in str(err)
    assert peak < 5_000_000, peak  # 800 GB declared: nothing of it allocated
    negative = "{'descr': '<f8', 'fortran_order': False, 'shape': (-4,), }"
    _refused(_zip(tmp_path / "neg.npz", {"t.npy": _npy(negative)}), "t")
    for bad_header in ("{'descr': '<f8'}", "not a dict", "{'descr': 'zz', 'shape': (1,)}"):
        _refused(_zip(tmp_path / "hdr.npz", {"t.npy": _npy(bad_header, bytes(8))}), "t")
    _refused(_zip(tmp_path / "raw.npz", {"t.npy": b"raw bytes, no header"}), "t")


def test_the_size_limit_counts_every_array_as_float64(tmp_path: Path) -> None:
    t = np.linspace(0.0, 1.0, 100)
    q = np.zeros((100, NQ), dtype=np.float32)  # 4 bytes on disk, 8 in memory
    np.savez(tmp_path / "run.npz", t=t, q=q)
    need = 8 * (100 + 100 * NQ)
    assert RunRecord.load(tmp_path / "run.npz", max_bytes=need).q.dtype == np.float64
    err = _refused(tmp_path / "run.npz", "q", max_bytes=need - 1)
    assert "max_bytes" in str(err)
    for bad in (0, 1.5, True):
        with pytest.raises(InvalidParameterError, match="max_bytes"):
            RunRecord.load(tmp_path / "run.npz", max_bytes=bad)


def test_a_corrupt_member_is_caught_by_its_crc(
    tmp_path: Path, valid_files: dict[str, bytes]
) -> None:
    raw = bytearray(valid_files["stored"])
    start = raw.index(b"\x93NUMPY", raw.index(b"q.npy"))
    raw[start + 200] ^= 0x01  # a bit of q's data: the file still parses
    (tmp_path / "flip.npz").write_bytes(bytes(raw))
    err = _refused(tmp_path / "flip.npz", "q")
    assert "corrupt" in str(err)


def test_times_whose_span_overflows_and_floats_beyond_float64(tmp_path: Path) -> None:
    q = np.zeros((2, NQ))
    np.savez(tmp_path / "span.npz", t=np.array([-1e308, 1e308]), q=q)
    assert "duration" in str(_refused(tmp_path / "span.npz", "t"))
    if np.finfo(np.longdouble).max > np.finfo(np.float64).max:  # x86: 80-bit long double
        big = np.array([0.0, 1.0], dtype=np.longdouble) * np.longdouble("1e400")
        np.savez(tmp_path / "long.npz", t=big, q=q)
        assert "finite" in str(_refused(tmp_path / "long.npz", "t"))


def test_play_and_export_refuse_before_starting_or_writing(tmp_path: Path) -> None:
    (tmp_path / "run.npz").write_text("t,q\n")
    before = running_servers(os.getpid())
    with pytest.raises(RunFileError, match="text file"):
        play_file(tmp_path / "run.npz")
    assert running_servers(os.getpid()) == before
    with pytest.raises(RunFileError, match="text file"):
        export_file(tmp_path / "run.npz")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run.npz"]


# --------------------------------------------------------------------------- properties


@HYPOTHESIS
@given(data=st.binary(max_size=4096), zip_magic=st.booleans())
def test_random_bytes_are_refused(tmp_path: Path, data: bytes, zip_magic: bool) -> None:
    path = tmp_path / "random.npz"
    path.write_bytes((b"PK\x03\x04" if zip_magic else b"") + data)
    _refused(path)


@HYPOTHESIS
@given(kind=st.sampled_from(["compressed", "stored"]), cut=st.floats(0.0, 1.0, exclude_max=True))
def test_every_truncation_of_a_valid_file_is_refused(
    tmp_path: Path, valid_files: dict[str, bytes], kind: str, cut: float
) -> None:
    raw = valid_files[kind]
    path = tmp_path / "cut.npz"
    path.write_bytes(raw[: int(cut * len(raw))])
    _refused(path)


@HYPOTHESIS
@given(
    kind=st.sampled_from(["compressed", "stored"]),
    where=st.floats(0.0, 1.0, exclude_max=True),
    byte=st.integers(0, 255),
)
def test_a_changed_byte_gives_a_valid_record_or_a_run_file_error(
    tmp_path: Path, valid_files: dict[str, bytes], kind: str, where: float, byte: int
) -> None:
    raw = bytearray(valid_files[kind])
    raw[int(where * len(raw))] = byte
    path = tmp_path / "changed.npz"
    path.write_bytes(bytes(raw))
    rec = _load_or_refuse(path, NQ)
    if rec is not None:
        _check_valid(rec, NQ)


_DTYPES = st.sampled_from(
    ["<f8", ">f8", "<f4", "<f2", "<i8", "<u1", "|b1", "<c16", "<U3", "|S2", "<M8[s]", "|O"]
)
_SPECIAL = st.sampled_from([0.0, -0.0, 1.0, -1.0, 1e300, np.nan, np.inf, -np.inf, 0.5, 3.0])


@st.composite
def _arrays(draw: st.DrawFn) -> dict[str, np.ndarray]:
    """Arrays under a random set of the run file's keys (and another), each with a
    one-in-six chance of an odd shape, an odd dtype and odd values (NaN, inf, 1e300 ...)."""

    def odd() -> bool:
        return draw(st.integers(0, 5)) == 0

    n = draw(st.integers(0, 5)) if odd() else draw(st.integers(1, 5))
    keys = draw(st.sets(st.sampled_from([*KEYS, "extra"]), max_size=len(KEYS) + 1))
    out: dict[str, np.ndarray] = {}
    for key in sorted(keys | ({"t", "q"} if not odd() else set())):
        natural = {
            "t": (n,),
            "q": (n, NQ),
            "x_desired": (draw(st.integers(1, 4)), 3),
            "x": (n, 3),
            "payload": (n,),
            "payload_mass": (),
        }.get(key, (n, 3))
        shape = tuple(draw(st.lists(st.integers(0, 4), max_size=3))) if odd() else natural
        dtype = np.dtype(draw(_DTYPES) if odd() else "<f8")
        size = math.prod(shape)
        numbers = _SPECIAL if odd() else st.floats(0.01, 10.0)
        values = np.array(draw(st.lists(numbers, min_size=size, max_size=size)), dtype=float)
        if key == "t":
            values = np.sort(values)
        with np.errstate(all="ignore"):
            if dtype.kind in "fc":
                arr = values.astype(dtype)
            elif dtype.kind in "iub":
                arr = np.nan_to_num(values, nan=0.0, posinf=1.0, neginf=-1.0).astype(dtype)
            elif dtype.kind in "US":
                arr = values.astype(str).astype(dtype)
            elif dtype.kind == "M":
                arr = np.zeros(size, dtype=dtype)
            else:  # objects
                arr = np.empty(size, dtype=object)
                arr[:] = list(values)
        out[key] = arr.reshape(shape)
    return out


def _expected_valid(arrays: dict[str, np.ndarray], nq: int | None) -> bool:
    """The run file's rules, written out from the documentation (not from the code)."""
    if "t" not in arrays or "q" not in arrays:
        return False
    for key in KEYS:
        if key in arrays and arrays[key].dtype.kind not in "biuf":
            return False
    with np.errstate(all="ignore"):
        a = {k: v.astype(float) if v.dtype != bool else v for k, v in arrays.items() if k in KEYS}
    t = a["t"]
    if t.ndim != 1 or t.size < 1 or not np.isfinite(t).all() or (np.diff(t) < 0).any():
        return False
    if not math.isfinite(float(t[-1]) - float(t[0])):
        return False
    n = t.size
    shapes_ok = {
        "q": lambda s: len(s) == 2 and s[0] == n and s[1] >= 1 and (nq is None or s[1] == nq),
        "x_desired": lambda s: len(s) == 2 and s[0] >= 1 and s[1] == 3,
        "x": lambda s: len(s) == 2 and s[0] >= 1 and s[1] == 3,
        "q_actuated": lambda s: s == (n, 3),
        "q_desired_actuated": lambda s: s == (n, 3),
        "tau": lambda s: s == (n, 3),
        "payload": lambda s: s == (n,),
        "payload_mass": lambda s: s == (),
    }
    for key, ok in shapes_ok.items():
        if key not in a:
            continue
        if not ok(a[key].shape):
            return False
        if a[key].dtype != bool and not np.isfinite(a[key]).all():
            return False
    if "payload_mass" in a:
        mass = a["payload_mass"][()]
        return bool(a["payload_mass"].dtype != bool and mass > 0)
    return True


@HYPOTHESIS
@given(arrays=_arrays(), nq=st.sampled_from([None, NQ]), compressed=st.booleans())
def test_random_key_sets_dtypes_and_shapes(
    tmp_path: Path, arrays: dict[str, np.ndarray], nq: int | None, compressed: bool
) -> None:
    buf = io.BytesIO()
    (np.savez_compressed if compressed else np.savez)(buf, **arrays)
    path = tmp_path / "gen.npz"
    path.write_bytes(buf.getvalue())
    rec = _load_or_refuse(path, nq)
    assert (rec is not None) == _expected_valid(arrays, nq), {
        k: (v.dtype.str, v.shape) for k, v in arrays.items()
    }
    if rec is not None:
        _check_valid(rec, nq)
        np.testing.assert_array_equal(rec.t, arrays["t"].astype(float))
        np.testing.assert_array_equal(rec.q, arrays["q"].astype(float))


def test_the_pages_size_limit_is_the_loaders(tmp_path: Path) -> None:
    text = flat(page("meshcat.md"))
    m = re.search(
        r"at most (\d+) GiB of arrays is read \(`max_bytes=`; a (\d+) s run "
        r"sampled at (\d+) kHz takes ([\d.]+) MB\)",
        text,
    )
    assert m, "docs/meshcat.md no longer states the run file's size limit"
    assert MAX_BYTES == int(m.group(1)) * 2**30
    seconds, khz = int(m.group(2)), int(m.group(3))
    n = seconds * khz * 1000 + 1
    t = np.linspace(0.0, seconds, n)
    three = np.zeros((n, 3))
    rec = RunRecord(t, np.zeros((n, NQ)), three, three, t > 1.0, 0.5, three, three, three)
    path = rec.save(tmp_path / "run.npz")
    need = sum(8 * np.asarray(a).size for a in rec.arrays().values())
    assert f"{need / 1e6:.1f}" == m.group(4)
    assert RunRecord.load(path, max_bytes=need).t.size == n  # the limit is exact
    _refused(path, "q", max_bytes=need - 1)
