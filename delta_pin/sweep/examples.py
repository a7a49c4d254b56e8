"""The sweep specs shipped with delta-pin (package data, ``delta_pin/specs/``): the example
``small`` and the documentation's studies (``speed``, ``robustness``, ``scenario2``,
``border``, each with a ``-small`` sibling). ``delta-pin sweep --example NAME`` runs one;
:func:`example_spec` gives its path, to read or copy as the start of one's own spec."""

from __future__ import annotations

from importlib import resources
from pathlib import Path

from ..errors import InvalidParameterError

__all__ = ["example_names", "example_spec", "examples_dir"]


def examples_dir() -> Path:
    """The folder of the shipped specs (inside the installed package)."""
    return Path(str(resources.files("delta_pin"))) / "specs"


def example_names() -> tuple[str, ...]:
    """The names of the shipped specs, sorted (a file ``NAME.toml`` each)."""
    return tuple(sorted(p.stem for p in examples_dir().glob("*.toml")))


def example_spec(name: str) -> Path:
    """The path of the shipped spec ``name``.

    Raises:
        InvalidParameterError: ``name`` is not one of :func:`example_names`.
    """
    names = example_names()
    if not isinstance(name, str) or name not in names:
        raise InvalidParameterError("example", name, f"one of {', '.join(names)}")
    return examples_dir() / f"{name}.toml"
