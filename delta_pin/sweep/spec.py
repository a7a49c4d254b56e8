"""Sweep specifications: a TOML file (or a mapping) with a grid and/or seeded random samples
over the knobs of :mod:`delta_pin.sweep.knobs`, validated before anything runs.

Format (every table optional; units in the knob names)::

    [sweep]
    name = "payload robustness"      # label (default: the file's stem)
    description = "..."
    max_cases = 100000               # refuse a larger spec (at most 10_000_000)
    save_runs = false                # also write runs/<case_id>.npz (the replay arrays)

    [base]                           # values shared by every case (else the knob's default)
    plant = "full"
    scenario = 2
    encoder.bits = 17                # dotted keys are knobs of a group

    [grid]                           # the Cartesian product of these lists
    controller = ["pd", "pd-bsnn"]
    controller_options.kp = [800.0, 1045.0]

    [random]                         # `samples` seeded draws for every grid point
    samples = 8
    seed = 1
    payload_mass_kg = { uniform = [0.0, 2.0] }
    model_error.m_p = { normal = [0.0, 0.1] }

Distributions: ``uniform = [lo, hi]``, ``loguniform = [lo, hi]`` (lo > 0),
``normal = [mean, std]``, ``integers = [lo, hi]`` (both included), ``choice = [v, ...]``.
The number of cases is the product of the grid's lengths times ``samples``.
"""

from __future__ import annotations

import difflib
import math
import sys
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import DeltaError, SweepSpecError
from .knobs import GROUPS, KNOBS, MODEL_ERROR_FIELDS, check_value, is_knob

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - Python 3.10
    import tomli as tomllib

__all__ = [
    "Distribution",
    "SweepSpec",
    "parse_spec",
    "load_spec",
    "DEFAULT_MAX_CASES",
    "MAX_CASES_CEILING",
    "DISTRIBUTIONS",
]

#: Largest number of cases a spec may describe unless its ``max_cases`` says more.
DEFAULT_MAX_CASES = 100_000
#: ``max_cases`` may not exceed this (a sweep holds its cases in memory).
MAX_CASES_CEILING = 10_000_000
#: The random distributions a spec may use.
DISTRIBUTIONS: tuple[str, ...] = ("uniform", "loguniform", "normal", "integers", "choice")

_TOP = {"sweep", "base", "grid", "random"}
_SWEEP_KEYS = {"name", "description", "max_cases", "save_runs"}
_RANDOM_KEYS = {"samples", "seed"}
#: First components of dotted knob names: a table under one of these is a namespace.
_PREFIXES = frozenset({n.partition(".")[0] for n in KNOBS if "." in n} | set(GROUPS))


@dataclass(frozen=True)
class Distribution:
    """One random knob: ``kind`` (one of :data:`DISTRIBUTIONS`) and its arguments."""

    kind: str
    args: tuple[Any, ...]

    def draw(self, rng: np.random.Generator) -> Any:
        """One value drawn with ``rng`` (floats, or the exact type of a ``choice``)."""
        a = self.args
        if self.kind == "uniform":
            return float(rng.uniform(a[0], a[1]))
        if self.kind == "loguniform":
            return float(math.exp(rng.uniform(math.log(a[0]), math.log(a[1]))))
        if self.kind == "normal":
            return float(rng.normal(a[0], a[1]))
        if self.kind == "integers":
            return int(rng.integers(a[0], a[1], endpoint=True))
        return a[int(rng.integers(len(a)))]

    def ends(self) -> tuple[Any, ...]:
        """The values that bound the draws (every value of a ``choice``; none for ``normal``)."""
        if self.kind == "normal":
            return ()
        if self.kind == "choice":
            return self.args
        return (self.args[0], self.args[1])

    def to_dict(self) -> dict[str, list[Any]]:
        return {self.kind: list(self.args)}


@dataclass(frozen=True)
class SweepSpec:
    """A validated sweep: ``base`` values, ``grid`` lists and ``random`` distributions, each
    keyed by knob name (flat, dotted); see the module docstring for the file format."""

    name: str
    base: dict[str, Any]
    grid: dict[str, tuple[Any, ...]]
    random: dict[str, Distribution]
    samples: int = 0
    seed: int = 0
    max_cases: int = DEFAULT_MAX_CASES
    save_runs: bool = False
    description: str = ""
    source: Path | None = None
    folder: Path = field(default_factory=Path.cwd)
    raw: dict[str, Any] = field(default_factory=dict)

    @property
    def n_cases(self) -> int:
        """Product of the grid's lengths, times ``samples`` when there are random knobs."""
        return _count(self.grid, self.samples if self.random else 1)

    @property
    def grid_points(self) -> int:
        return _count(self.grid, 1)

    def to_dict(self) -> dict[str, Any]:
        """The spec in its file structure, JSON-ready (flat dotted keys), for the manifest."""
        out: dict[str, Any] = {
            "sweep": {
                "name": self.name,
                "description": self.description,
                "max_cases": self.max_cases,
                "save_runs": self.save_runs,
            },
            "base": dict(self.base),
            "grid": {k: list(v) for k, v in self.grid.items()},
        }
        if self.random:
            out["random"] = {"samples": self.samples, "seed": self.seed}
            out["random"].update({k: d.to_dict() for k, d in self.random.items()})
        return out


def _count(grid: Mapping[str, Any], samples: int) -> int:
    n = samples
    for values in grid.values():
        n *= len(values) if isinstance(values, (list, tuple)) else 1
    return n


def load_spec(path: str | Path) -> SweepSpec:
    """Read and validate a spec file (TOML); cycle paths in it are relative to its folder.

    Raises:
        SweepSpecError: an unreadable file, invalid TOML, or any refusal of :func:`parse_spec`.
    """
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise SweepSpecError("file", f"cannot read it: {exc}", source=p) from exc
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise SweepSpecError("file", f"invalid TOML: {exc}", source=p) from exc
    return parse_spec(data, source=p)


def parse_spec(data: Mapping[str, Any], *, source: str | Path | None = None) -> SweepSpec:
    """Validate a spec given as a mapping (the parsed TOML).

    Refused with :class:`~delta_pin.errors.SweepSpecError` (naming the entry, the reason and
    the case count): unknown tables or keys (with the valid ones), a grid entry that is not a
    non-empty list of distinct values, a value outside its knob's bounds, a knob set in two
    places, a bad distribution, and more cases than ``max_cases``.
    """
    src = None if source is None else Path(source)
    n_guess = _guess_count(data)

    def fail(where: str, reason: str) -> SweepSpecError:
        return SweepSpecError(where, reason, n_guess, src)

    if not isinstance(data, Mapping):
        raise fail("top level", "must be a table")
    _known("", data, _TOP, fail)
    sweep = _table(data, "sweep", fail)
    _known("sweep", sweep, _SWEEP_KEYS, fail)
    base_raw = _flatten(_table(data, "base", fail), "base", fail)
    grid_raw = _flatten(_table(data, "grid", fail), "grid", fail)
    rnd = dict(_table(data, "random", fail))
    meta = {k: rnd.pop(k) for k in _RANDOM_KEYS if k in rnd}
    rand_raw = _flatten(rnd, "random", fail)

    for name in grid_raw:
        if name in base_raw:
            raise fail(f"grid.{name}", "also set in [base]; set a knob in one place")
    for name in rand_raw:
        for other, table in (("base", base_raw), ("grid", grid_raw)):
            if name in table:
                raise fail(f"random.{name}", f"also set in [{other}]; set a knob in one place")

    base = {name: _checked(f"base.{name}", name, v, fail) for name, v in base_raw.items()}
    grid: dict[str, tuple[Any, ...]] = {}
    for name, values in grid_raw.items():
        where = f"grid.{name}"
        if not isinstance(values, list):
            raise fail(where, "a list of values (a single value belongs in [base])")
        if not values:
            raise SweepSpecError(where, "an empty list: the grid has no case", 0, src)
        clean = [_checked(f"{where}[{i}]", name, v, fail) for i, v in enumerate(values)]
        if len({_freeze(v) for v in clean}) != len(clean):
            raise fail(where, f"repeated values in {values!r}: each case would run twice")
        grid[name] = tuple(clean)
    random = {name: _distribution(f"random.{name}", name, d, fail) for name, d in rand_raw.items()}

    samples = 0
    seed = 0
    if random:
        if "samples" not in meta:
            raise fail("random.samples", "missing: how many draws per grid point (>= 1)")
        samples = _int(meta["samples"], "random.samples", 1, fail)
    elif "samples" in meta:
        raise fail("random.samples", "no random knob to draw: add a distribution, or drop it")
    if "seed" in meta:
        seed = _int(meta["seed"], "random.seed", 0, fail)

    max_cases = _int(sweep.get("max_cases", DEFAULT_MAX_CASES), "sweep.max_cases", 1, fail)
    if max_cases > MAX_CASES_CEILING:
        raise fail("sweep.max_cases", f"at most {MAX_CASES_CEILING}")
    save_runs = sweep.get("save_runs", False)
    if not isinstance(save_runs, bool):
        raise fail("sweep.save_runs", "true or false")
    for key in ("name", "description"):
        if key in sweep and not isinstance(sweep[key], str):
            raise fail(f"sweep.{key}", "a string")
    spec = SweepSpec(
        name=sweep.get("name", src.stem if src is not None else "sweep"),
        description=sweep.get("description", ""),
        base=base,
        grid=grid,
        random=random,
        samples=samples,
        seed=seed,
        max_cases=max_cases,
        save_runs=save_runs,
        source=src,
        folder=src.parent if src is not None else Path.cwd(),
        raw=dict(data),
    )
    n = spec.n_cases
    if n > max_cases:
        raise SweepSpecError(
            "size",
            f"{n} cases exceed max_cases = {max_cases} (raise [sweep] max_cases, at most "
            f"{MAX_CASES_CEILING}, or shrink the grid)",
            n,
            src,
        )
    return spec


# --------------------------------------------------------------------------------------


def _guess_count(data: Any) -> int | None:
    """The case count of a spec not yet validated, when its shape allows counting."""
    try:
        grid = _flatten(data.get("grid", {}), "grid", None)
        rnd = dict(data.get("random", {}))
        samples = rnd.pop("samples", 1)
        rnd.pop("seed", None)
        n = _count(grid, int(samples) if rnd else 1)
        return n if n >= 0 else None
    except Exception:
        return None


def _table(data: Mapping[str, Any], key: str, fail: Any) -> Mapping[str, Any]:
    value = data.get(key, {})
    if not isinstance(value, Mapping):
        raise fail(key, f"must be a table ([{key}])")
    return value


def _known(where: str, given: Mapping[str, Any], valid: set[str], fail: Any) -> None:
    for key in given:
        if key not in valid:
            name = f"{where}.{key}" if where else key
            raise fail(name, f"unknown key; valid: {sorted(valid)}{_hint(key, valid)}")


def _hint(key: str, valid: Any) -> str:
    close = difflib.get_close_matches(str(key), sorted(valid), n=1)
    return f" (did you mean {close[0]!r}?)" if close else ""


def _flatten(table: Mapping[str, Any], where: str, fail: Any) -> dict[str, Any]:
    """Nested tables under a group prefix become dotted knob names; unknown knobs refused."""
    out: dict[str, Any] = {}

    def walk(t: Mapping[str, Any], prefix: str) -> None:
        for key, value in t.items():
            name = f"{prefix}{key}"
            if name in _PREFIXES and isinstance(value, Mapping):
                walk(value, name + ".")
                continue
            if fail is not None and not is_knob(name):
                raise fail(f"{where}.{name}", _unknown_knob(name))
            out[name] = value

    walk(table, "")
    return out


def _unknown_knob(name: str) -> str:
    group, _, member = name.partition(".")
    if group == "model_error":
        hint = _hint(member, MODEL_ERROR_FIELDS)
        return f"not a model parameter; valid: {list(MODEL_ERROR_FIELDS)}{hint}"
    valid = sorted(KNOBS) + [f"{g}.<name>" for g in GROUPS]
    return f"unknown knob; valid: {valid}{_hint(name, KNOBS)}"


def _checked(where: str, name: str, value: Any, fail: Any) -> Any:
    if isinstance(value, Mapping) and name.startswith("controller_options."):
        raise fail(where, "a controller option is a number, a string, a boolean or a list")
    try:
        return check_value(name, value)
    except DeltaError as exc:
        raise fail(where, str(exc)) from None


def _int(value: Any, where: str, minimum: int, fail: Any) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or value < minimum:
        raise fail(where, f"an integer >= {minimum}, got {value!r}")
    return int(value)


def _distribution(where: str, name: str, d: Any, fail: Any) -> Distribution:
    if not isinstance(d, Mapping) or len(d) != 1:
        raise fail(where, f"a table with one distribution, one of {list(DISTRIBUTIONS)}")
    ((kind, args),) = d.items()
    if kind not in DISTRIBUTIONS:
        raise fail(where, f"unknown distribution {kind!r}; valid: {list(DISTRIBUTIONS)}")
    numeric = name not in KNOBS or KNOBS[name].numeric
    if not isinstance(args, list) or not args:
        raise fail(f"{where}.{kind}", "a non-empty list")
    if kind == "choice":
        clean = [_checked(f"{where}.choice[{i}]", name, v, fail) for i, v in enumerate(args)]
        return Distribution(kind, tuple(clean))
    if not numeric:
        raise fail(where, f"{name} is not a number: only `choice` can draw it")
    if len(args) != 2 or not all(
        isinstance(v, (int, float)) and not isinstance(v, bool) for v in args
    ):
        raise fail(f"{where}.{kind}", "two numbers")
    a, b = (float(v) for v in args)
    if not (math.isfinite(a) and math.isfinite(b)):
        raise fail(f"{where}.{kind}", "two finite numbers")
    if kind == "normal":
        if name.startswith("controller_options."):
            raise fail(where, "normal is unbounded: draw controller options from a bounded range")
        if not b > 0.0:
            raise fail(f"{where}.normal", f"[mean, std] with std > 0, got {args!r}")
        return Distribution(kind, (a, b))
    if not a < b:
        raise fail(f"{where}.{kind}", f"[lo, hi] with lo < hi, got {args!r}")
    if kind == "loguniform" and not a > 0.0:
        raise fail(f"{where}.loguniform", f"lo > 0, got {args!r}")
    if kind == "integers":
        if not all(isinstance(v, int) for v in args):
            raise fail(f"{where}.integers", f"two integers, got {args!r}")
        ends: tuple[Any, ...] = (int(args[0]), int(args[1]))
    else:
        ends = (a, b)
    for i, v in enumerate(ends):
        _checked(f"{where}.{kind}[{i}]", name, v, fail)
    return Distribution(kind, ends)


def _freeze(value: Any) -> Any:
    return tuple(_freeze(v) for v in value) if isinstance(value, list) else value
