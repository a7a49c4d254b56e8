"""Checks at the public boundary: each returns the clean value or raises a typed error that
names the input and what is valid. Inside the package, values that passed are trusted."""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence
from typing import Any

import numpy as np

from .errors import InvalidInputError, InvalidParameterError
from .typing import Array

__all__ = [
    "real",
    "positive",
    "non_negative",
    "positive_or_none",
    "positive_int",
    "vector",
    "numbers",
    "choice",
    "choices",
    "known_keys",
]


def real(name: str, value: Any, unit: str = "") -> float:
    """A finite real number (Python or numpy scalar, not bool) as a float."""
    u = f" [{unit}]" if unit else ""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, float, np.number)):
        raise InvalidParameterError(name, value, f"a finite number{u}")
    if isinstance(value, np.complexfloating):
        raise InvalidParameterError(name, value, f"a finite real number{u}")
    v = float(value)
    if not math.isfinite(v):
        raise InvalidParameterError(name, value, f"a finite number{u}")
    return v


def positive(name: str, value: Any, unit: str = "") -> float:
    """A finite number > 0 as a float."""
    u = f" [{unit}]" if unit else ""
    try:
        v = real(name, value, unit)
    except InvalidParameterError:
        raise InvalidParameterError(name, value, f"a finite number > 0{u}") from None
    if not v > 0.0:
        raise InvalidParameterError(name, value, f"a finite number > 0{u}")
    return v


def non_negative(name: str, value: Any, unit: str = "") -> float:
    """A finite number >= 0 as a float."""
    u = f" [{unit}]" if unit else ""
    try:
        v = real(name, value, unit)
    except InvalidParameterError:
        raise InvalidParameterError(name, value, f"a finite number >= 0{u}") from None
    if not v >= 0.0:
        raise InvalidParameterError(name, value, f"a finite number >= 0{u}")
    return v


def positive_or_none(name: str, value: Any, unit: str = "") -> float | None:
    """None, or a finite number > 0 as a float."""
    if value is None:
        return None
    u = f" [{unit}]" if unit else ""
    try:
        return positive(name, value, unit)
    except InvalidParameterError:
        raise InvalidParameterError(name, value, f"a finite number > 0{u} or None") from None


def positive_int(name: str, value: Any, minimum: int = 1) -> int:
    """An integer (Python or numpy, not bool) >= ``minimum``."""
    if (
        isinstance(value, (bool, np.bool_))
        or not isinstance(value, (int, np.integer))
        or value < minimum
    ):
        raise InvalidParameterError(name, value, f"an integer >= {minimum}")
    return int(value)


def vector(name: str, value: Any, size: int = 3, unit: str = "") -> Array:
    """``size`` finite numbers as a float64 array of shape (size,)."""
    u = f" [{unit}]" if unit else ""
    valid = f"{size} finite numbers{u}"
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError, OverflowError) as exc:
        raise InvalidInputError(name, _shown(value), valid) from exc
    if arr.shape != (size,):
        raise InvalidInputError(name, arr, f"{valid}, got shape {arr.shape}")
    if not np.isfinite(arr).all():
        raise InvalidInputError(name, arr, valid)
    return arr


def numbers(
    name: str,
    value: Any,
    size: int,
    unit: str = "",
    *,
    minimum: float | None = None,
    broadcast: bool = False,
) -> Array:
    """A parameter of ``size`` finite numbers, each >= ``minimum`` (when given), as a float64
    array of shape (size,); with ``broadcast``, one number stands for all ``size``.
    :class:`InvalidParameterError` otherwise (:func:`vector` is its input twin)."""
    u = f" [{unit}]" if unit else ""
    bound = "" if minimum is None else f" >= {minimum:g}"
    valid = f"{'one number or ' if broadcast else ''}{size} finite numbers{bound}{u}"
    if isinstance(value, (str, bytes)):
        raise InvalidParameterError(name, value, valid)
    try:
        arr = np.array(value, dtype=float)
    except (TypeError, ValueError, OverflowError) as exc:
        raise InvalidParameterError(name, _shown(value), valid) from exc
    if broadcast and arr.shape == ():
        arr = np.full(size, float(arr))
    if arr.shape != (size,) or not np.isfinite(arr).all():
        raise InvalidParameterError(name, value, valid)
    if minimum is not None and not (arr >= minimum).all():
        raise InvalidParameterError(name, value, valid)
    return arr


def choice(name: str, value: Any, valid: Iterable[Any]) -> Any:
    """``value`` if it is one of ``valid``."""
    options = list(valid)
    try:
        ok = value in options
    except TypeError:
        ok = False
    if not ok:
        raise InvalidParameterError(name, value, f"one of {options}")
    return value


def choices(name: str, values: Iterable[Any], valid: Sequence[Any]) -> list[Any]:
    """A non-empty list of distinct members of ``valid``, in the given order."""
    out = list(values)
    if not out:
        raise InvalidParameterError(name, out, f"at least one of {list(valid)}")
    for v in out:
        choice(name, v, valid)
    return list(dict.fromkeys(out))


def known_keys(name: str, given: Mapping[str, Any], valid: Iterable[str]) -> None:
    """Refuse keys of ``given`` not in ``valid``: a misspelt option names the valid ones."""
    options = sorted(valid)
    unknown = sorted(k for k in given if k not in options)
    if unknown:
        raise InvalidParameterError(
            name, unknown[0] if len(unknown) == 1 else unknown, f"unknown option; valid: {options}"
        )


def _shown(value: Any) -> Any:
    """Something an error message can print even when ``value`` is ragged or odd."""
    try:
        return np.asarray(value, dtype=object)
    except (TypeError, ValueError):
        return repr(value)[:200]
