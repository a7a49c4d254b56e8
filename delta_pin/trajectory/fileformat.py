"""The cycle file format: one dictionary, written as TOML or JSON.

TOML shown (``delta_pin/trajectory/default_cycle.toml`` is a full example)::

    name = "my cycle"                 # optional
    description = "free text"         # optional
    start = [0.0, 0.0, -0.62]         # [m], required

    [[segments]]
    type = "move"                     # "move", "rest" or "sampled", required
    to = [-0.15, 0.0, -0.62]          # [m], required for a move, not allowed for a rest
    duration = 0.5                    # [s], > 0, required
    payload = false                   # optional (default false)
    name = "above_pick"               # optional, unique, not "start"

A sampled segment (a planned timing, :mod:`delta_pin.timing`) gives the platform's
samples instead of a target; cubic Hermite pieces join them (:mod:`.sampled`)::

    [[segments]]
    type = "sampled"
    duration = 0.2                    # [s], the last of times
    times = [0.0, 0.1, 0.2]           # [s] from the segment's start, 0 first, increasing
    points = [[...], [...], [...]]    # [m], one row a time, the first where the cycle is
    velocities = [[...], [...], [...]]  # [m/s], one row a time
    payload = true                    # optional, as for a move

Every bad input raises :class:`CycleFormatError` naming the file, the segment
(``segments[i]``, 0-based) and the field.

A field may also be spelt with its unit, as the results files embed a cycle
(:func:`cycle_dict` with ``units=True``): ``start_m``, ``to_m``, ``duration_s``,
``times_s``, ``points_m``, ``velocities_m_per_s``; each field once, in either spelling.
"""

from __future__ import annotations

import json
import sys
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import tomli_w

from ..errors import shown
from ..typing import Point
from .sampled import Sampled, Segment
from .segments import CycleFormatError, Move, Rest, point_field

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - Python 3.10
    import tomli as tomllib

__all__ = ["CycleSpec", "SUFFIXES", "parse_cycle", "cycle_dict", "file_type", "decode", "encode"]

#: The file types of cycles, by suffix.
SUFFIXES = (".toml", ".json")
_TOP_KEYS = ("name", "description", "start", "segments")
_SEGMENT_KEYS = {
    "move": ("type", "to", "duration", "payload", "name"),
    "rest": ("type", "duration", "payload", "name"),
    "sampled": ("type", "duration", "times", "points", "velocities", "payload", "name"),
}
_REQUIRED = {
    "move": ("to", "duration"),
    "rest": ("duration",),
    "sampled": ("duration", "times", "points", "velocities"),
}
_HEADER = "# delta-pin cycle. Units: positions [m], durations and times [s], velocities [m/s].\n"
#: The fields' spellings with their unit: {spelling with unit: field}.
_TOP_UNITS = {"start_m": "start"}
_SEGMENT_UNITS = {
    "to_m": "to",
    "duration_s": "duration",
    "times_s": "times",
    "points_m": "points",
    "velocities_m_per_s": "velocities",
}
_PLAIN = ("start", "to", "duration")
_SAMPLED = ("times", "points", "velocities")


@dataclass(frozen=True)
class CycleSpec:
    """A cycle's validated fields: start point [m], segments, optional labels."""

    start: Point
    segments: tuple[Segment, ...]
    name: str | None = None
    description: str | None = None


def _unknown(given: Mapping[Any, Any], allowed: Sequence[str]) -> list[str]:
    return sorted(str(k) for k in given if not isinstance(k, str) or k not in allowed)


def parse_cycle(data: Any, source: str | Path | None = None) -> CycleSpec:
    """The fields of the dictionary ``data`` (see the module docstring), checked.

    Raises:
        CycleFormatError: unknown keys, missing fields, wrong types, bad values; it
            names ``source`` (a file), the segment index and the field.
    """
    if not isinstance(data, Mapping):
        raise CycleFormatError(
            f"the top level must be a table / object, got {type(data).__name__}", path=source
        )
    data = _without_units(data, _TOP_UNITS, source)
    unknown = _unknown(data, _TOP_KEYS)
    if unknown:
        raise CycleFormatError(
            f"unknown key(s) {shown(unknown)}; allowed: {sorted(_TOP_KEYS)}",
            path=source,
            field=unknown[0],
        )
    for key in ("start", "segments"):
        if key not in data:
            raise CycleFormatError("missing required field", path=source, field=key)
    for key in ("name", "description"):
        if key in data and not isinstance(data[key], str):
            raise CycleFormatError(
                f"must be a string, got {shown(data[key])}", path=source, field=key
            )
    try:
        start = point_field(data["start"], "start")
    except CycleFormatError as exc:
        raise exc.located(source) from None
    raw = data["segments"]
    if isinstance(raw, (str, bytes, Mapping)) or not isinstance(raw, Sequence):
        raise CycleFormatError(
            "must be a list of segment tables ([[segments]] in TOML)", path=source, field="segments"
        )
    if len(raw) == 0:
        raise CycleFormatError("a cycle needs at least one segment", path=source, field="segments")
    segments = tuple(_segment(item, i, source) for i, item in enumerate(raw))
    return CycleSpec(start, segments, data.get("name"), data.get("description"))


def _without_units(
    given: Mapping[Any, Any],
    units: Mapping[str, str],
    source: str | Path | None,
    segment: int | None = None,
) -> Mapping[Any, Any]:
    """``given`` with the fields spelt with their unit (``duration_s``) spelt without; a
    field given in both spellings is refused."""
    if not any(isinstance(k, str) and k in units for k in given):
        return given
    out: dict[Any, Any] = {}
    for key, value in given.items():
        name = units.get(key, key) if isinstance(key, str) else key
        if name in out:
            unit = next(k for k, v in units.items() if v == name)
            raise CycleFormatError(
                f"given twice, as {name!r} and {unit!r}: give one",
                path=source,
                segment=segment,
                field=name,
            )
        out[name] = value
    return out


def _segment(item: Any, i: int, source: str | Path | None) -> Segment:
    if not isinstance(item, Mapping):
        raise CycleFormatError(
            f"must be a table / object, got {type(item).__name__}", path=source, segment=i
        )
    item = _without_units(item, _SEGMENT_UNITS, source, i)
    if "type" not in item:
        raise CycleFormatError(
            "missing required field ('move', 'rest' or 'sampled')",
            path=source,
            segment=i,
            field="type",
        )
    kind = item["type"]
    if not isinstance(kind, str) or kind not in _SEGMENT_KEYS:
        raise CycleFormatError(
            f"must be 'move', 'rest' or 'sampled', got {shown(kind)}",
            path=source,
            segment=i,
            field="type",
        )
    allowed = _SEGMENT_KEYS[kind]
    unknown = _unknown(item, allowed)
    if unknown:
        raise CycleFormatError(
            f"unknown key(s) {shown(unknown)} for a {kind}; allowed: {sorted(allowed)}",
            path=source,
            segment=i,
            field=unknown[0],
        )
    for key in _REQUIRED[kind]:
        if key not in item:
            raise CycleFormatError(
                f"missing required field of a {kind}", path=source, segment=i, field=key
            )
    fields = {k: item[k] for k in ("duration", "payload", "name") if k in item}
    try:
        if kind == "sampled":
            seg = Sampled(
                item["times"],
                item["points"],
                item["velocities"],
                fields.get("payload", False),
                fields.get("name"),
            )
            seg.check_duration(item["duration"])
            return seg
        return Move(to=item["to"], **fields) if kind == "move" else Rest(**fields)
    except CycleFormatError as exc:
        raise exc.located(source, i) from None


def cycle_dict(spec: CycleSpec, *, units: bool = False) -> dict[str, Any]:
    """The dictionary of ``spec``, ready for TOML or JSON (optional fields only when set);
    with ``units``, the fields with a unit are spelt with it (``start_m``, ``to_m``,
    ``duration_s``, as the results files embed a cycle; :func:`parse_cycle` reads both)."""
    start, to, duration = ("start_m", "to_m", "duration_s") if units else _PLAIN
    times, points, velocities = ("times_s", "points_m", "velocities_m_per_s") if units else _SAMPLED
    out: dict[str, Any] = {}
    if spec.name is not None:
        out["name"] = spec.name
    if spec.description is not None:
        out["description"] = spec.description
    out[start] = list(spec.start)
    segs: list[dict[str, Any]] = []
    for seg in spec.segments:
        d: dict[str, Any] = {"type": seg.kind}
        if isinstance(seg, Move):
            d[to] = list(seg.to)
        d[duration] = seg.duration
        if isinstance(seg, Sampled):
            d[times] = list(seg.times)
            d[points] = [list(p) for p in seg.points]
            d[velocities] = [list(v) for v in seg.velocities]
        if seg.payload:
            d["payload"] = True
        if seg.name is not None:
            d["name"] = seg.name
        segs.append(d)
    out["segments"] = segs
    return out


def file_type(path: str | Path) -> str:
    """``".toml"`` or ``".json"``, the type of ``path`` by its suffix."""
    suffix = Path(path).suffix.lower()
    if suffix not in SUFFIXES:
        raise CycleFormatError(
            f"unsupported file type {shown(Path(path).suffix)}; use .toml or .json", path=path
        )
    return suffix


def decode(text: str, path: str | Path) -> Any:
    """The dictionary in ``text``, TOML or JSON by the suffix of ``path`` (named in errors)."""
    suffix = file_type(path)
    try:
        return tomllib.loads(text) if suffix == ".toml" else json.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise CycleFormatError(f"invalid TOML: {exc}", path=path) from exc
    except json.JSONDecodeError as exc:
        raise CycleFormatError(
            f"invalid JSON at line {exc.lineno}, column {exc.colno}: {exc.msg}", path=path
        ) from exc
    except RecursionError:
        raise CycleFormatError(
            f"invalid {suffix[1:].upper()}: nested too deeply",
            path=path,
        ) from None
    except ValueError as exc:  # e.g. an integer of more digits than Python converts
        raise CycleFormatError(f"invalid {suffix[1:].upper()}: {exc}", path=path) from exc


def encode(data: Mapping[str, Any], path: str | Path) -> str:
    """``data`` as TOML or JSON text by the suffix of ``path``; floats keep every digit."""
    if file_type(path) == ".json":
        return json.dumps(data, indent=2) + "\n"
    return _HEADER + tomli_w.dumps(data)
