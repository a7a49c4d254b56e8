"""The entries of a sweep spec's tables: dotted knob names flattened and checked, the grid
tables (one product each) and their ``variants``; the parts of :mod:`delta_pin.sweep.spec`
that read one table. ``fail(where, reason)`` builds the spec's error."""

from __future__ import annotations

import difflib
import json
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from ..errors import DeltaError, SweepSpecError
from .knobs import GROUPS, KNOBS, MODEL_ERROR_FIELDS, check_value, is_knob

__all__ = [
    "VARIANTS",
    "PREFIXES",
    "grid_table",
    "variants",
    "table_of",
    "known",
    "hint",
    "flatten",
    "unknown_knob",
    "checked",
    "integer",
    "freeze",
]

#: The grid's key whose values are tables of knobs set together.
VARIANTS = "variants"
#: First components of dotted knob names: a table under one of these is a namespace.
PREFIXES = frozenset({n.partition(".")[0] for n in KNOBS if "." in n} | set(GROUPS))


def grid_table(
    at: str,
    table: Mapping[str, Any],
    base_raw: Mapping[str, Any],
    rand_raw: Mapping[str, Any],
    fail: Any,
    src: Path | None,
) -> dict[str, tuple[Any, ...]]:
    """One product table (``at``: its place in the spec), checked against [base] and
    [random]."""
    table = dict(table)
    variants_raw = table.pop(VARIANTS, None)
    grid_raw = flatten(table, at, fail)
    for name in grid_raw:
        if name in base_raw:
            raise fail(f"{at}.{name}", "also set in [base]; set a knob in one place")
        if name in rand_raw:
            raise fail(f"random.{name}", "also set in [grid]; set a knob in one place")
    grid: dict[str, tuple[Any, ...]] = {}
    for name, values in grid_raw.items():
        where = f"{at}.{name}"
        if not isinstance(values, list):
            raise fail(where, "a list of values (a single value belongs in [base])")
        if not values:
            raise SweepSpecError(where, "an empty list: the grid has no case", 0, src)
        clean = [checked(f"{where}[{i}]", name, v, fail) for i, v in enumerate(values)]
        if len({freeze(v) for v in clean}) != len(clean):
            raise fail(where, f"repeated values in {values!r}: each case would run twice")
        grid[name] = tuple(clean)
    if variants_raw is not None:
        taken = {**{k: "base" for k in base_raw}, **{k: "grid" for k in grid_raw}}
        taken.update({k: "random" for k in rand_raw})
        grid[VARIANTS] = variants(f"{at}.{VARIANTS}", variants_raw, taken, fail, src)
    return grid


def variants(
    where: str, raw: Any, taken: Mapping[str, str], fail: Any, src: Path | None
) -> tuple[dict[str, Any], ...]:
    if not isinstance(raw, list) or not all(isinstance(v, Mapping) for v in raw):
        raise fail(where, "a list of tables, each a set of knob values applied together")
    if not raw:
        raise SweepSpecError(where, "an empty list: the grid has no case", 0, src)
    out: list[dict[str, Any]] = []
    for i, table in enumerate(raw):
        flat = flatten(table, f"{where}[{i}]", fail)
        if not flat:
            raise fail(f"{where}[{i}]", "an empty table (it would repeat the base case)")
        for name in flat:
            if name in taken:
                raise fail(
                    f"{where}[{i}].{name}", f"also set in [{taken[name]}]; set a knob in one place"
                )
        out.append({n: checked(f"{where}[{i}].{n}", n, v, fail) for n, v in flat.items()})
    keys = [json.dumps(v, sort_keys=True, default=str) for v in out]
    if len(set(keys)) != len(keys):
        raise fail(where, "repeated variants: each case would run twice")
    return tuple(out)


def table_of(data: Mapping[str, Any], key: str, fail: Any) -> Mapping[str, Any]:
    value = data.get(key, {})
    if not isinstance(value, Mapping):
        raise fail(key, f"must be a table ([{key}])")
    return value


def known(where: str, given: Mapping[str, Any], valid: set[str], fail: Any) -> None:
    for key in given:
        if key not in valid:
            name = f"{where}.{key}" if where else key
            raise fail(name, f"unknown key; valid: {sorted(valid)}{hint(key, valid)}")


def hint(key: str, valid: Any) -> str:
    close = difflib.get_close_matches(str(key), sorted(valid), n=1)
    return f" (did you mean {close[0]!r}?)" if close else ""


def flatten(table: Mapping[str, Any], where: str, fail: Any) -> dict[str, Any]:
    """Nested tables under a group prefix become dotted knob names; unknown knobs refused."""
    out: dict[str, Any] = {}

    def walk(t: Mapping[str, Any], prefix: str) -> None:
        for key, value in t.items():
            name = f"{prefix}{key}"
            if name in PREFIXES and isinstance(value, Mapping):
                walk(value, name + ".")
                continue
            if fail is not None and not is_knob(name):
                raise fail(f"{where}.{name}", unknown_knob(name))
            out[name] = value

    walk(table, "")
    return out


def unknown_knob(name: str) -> str:
    group, _, member = name.partition(".")
    if group == "model_error":
        close = hint(member, MODEL_ERROR_FIELDS)
        return f"not a model parameter; valid: {list(MODEL_ERROR_FIELDS)}{close}"
    valid = sorted(KNOBS) + [f"{g}.<name>" for g in GROUPS]
    return f"unknown knob; valid: {valid}{hint(name, KNOBS)}"


def checked(where: str, name: str, value: Any, fail: Any) -> Any:
    if isinstance(value, Mapping) and name.startswith("controller_options."):
        raise fail(where, "a controller option is a number, a string, a boolean or a list")
    try:
        return check_value(name, value)
    except DeltaError as exc:
        raise fail(where, str(exc)) from None


def integer(value: Any, where: str, minimum: int, fail: Any) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or value < minimum:
        raise fail(where, f"an integer >= {minimum}, got {value!r}")
    return int(value)


def freeze(value: Any) -> Any:
    return tuple(freeze(v) for v in value) if isinstance(value, list) else value
