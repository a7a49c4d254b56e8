"""The environment delta-pin runs in: the oldest Pinocchio it supports and the combinations of
Pinocchio with a neighbour tool that are known to break (checked when delta_pin is imported).

* pin older than :data:`OLDEST_PIN` (e.g. 3.8.0, which ``pip install placo`` installs in
  place of pin 4) is an :class:`~delta_pin.errors.IncompatibleEnvironmentError`: delta-pin
  builds its model with pin 4's API and would fail later with a bare ``TypeError``;
* a combination of :data:`KNOWN_BAD` (crocoddyl 3.2.1 beside pin 4.1) is an
  :class:`~delta_pin.errors.IncompatibleEnvironmentWarning`: delta-pin itself does not use
  the tool, so it works, but the tool in this environment does not.

Each is one line naming the versions found and the fix. Versions are the installed
distributions' (``importlib.metadata``), compared with ``packaging.version``. Why the
check is made at import, and the measurements behind :data:`KNOWN_BAD`: docs/environment.md.
"""

from __future__ import annotations

import sys
import warnings
from collections.abc import Callable
from dataclasses import dataclass
from importlib import metadata
from types import TracebackType

from packaging.specifiers import SpecifierSet
from packaging.version import InvalidVersion, Version

from .errors import IncompatibleEnvironmentError, IncompatibleEnvironmentWarning

__all__ = ["OLDEST_PIN", "KNOWN_BAD", "KnownBad", "installed_version", "check_environment"]

#: The oldest pin (Pinocchio's wheel) delta-pin supports: pyproject's ``pin>=4.0``.
OLDEST_PIN = Version("4.0")

#: The distributions Pinocchio comes as (the index's wheel, then conda-forge's name).
PIN_DISTRIBUTIONS = ("pin", "pinocchio")


@dataclass(frozen=True)
class KnownBad:
    """A neighbour tool whose versions ``tool_versions`` break beside pin ``pin_versions``.

    Attributes:
        tool: the tool's distribution name.
        tool_versions, pin_versions: the version ranges that break together.
        what: what goes wrong (measured).
        fix: what to do instead.
    """

    tool: str
    tool_versions: SpecifierSet
    pin_versions: SpecifierSet
    what: str
    fix: str


#: Combinations measured to break (docs/environment.md): a warning names them at import.
KNOWN_BAD: tuple[KnownBad, ...] = (
    KnownBad(
        "crocoddyl",
        SpecifierSet("<=3.2.1"),
        SpecifierSet(">=4.1"),
        "computes free dynamics wrong (by 28.9 rad/s^2 on a tree) and crashes on a contact model",
        "pip install 'pin==4.0.*' (crocoddyl is exact there; delta-pin supports it), or keep "
        "crocoddyl in a separate venv",
    ),
)

# Tools that downgrade pin below OLDEST_PIN when installed, and the fix to name then.
_DOWNGRADERS = {
    "placo": "install placo in a separate venv (python3 -m venv placo-env), then "
    "pip install 'pin>=4.0' here",
}


def installed_version(distribution: str) -> str | None:
    """The installed version of ``distribution``, ``None`` if it is not installed."""
    try:
        return metadata.version(distribution)
    except metadata.PackageNotFoundError:
        return None


def _parse(text: str | None) -> Version | None:
    if text is None:
        return None
    try:
        return Version(text)
    except InvalidVersion:
        return None


def check_environment(version: Callable[[str], str | None] | None = None) -> list[str]:
    """Check pin's version and the known-bad combinations; ``version(name)`` gives a
    distribution's installed version (``None``: not installed).

    Returns:
        The warnings issued (each also issued as an
        :class:`~delta_pin.errors.IncompatibleEnvironmentWarning`).

    Raises:
        IncompatibleEnvironmentError: pin is older than :data:`OLDEST_PIN` (the message
            names the tool that downgraded it when one is installed, and the fix).
    """
    version = installed_version if version is None else version
    pin_text = next((v for d in PIN_DISTRIBUTIONS if (v := version(d)) is not None), None)
    pin = _parse(pin_text)
    if pin is None:  # not installed as a distribution we know, or unreadable: no judgement
        return []
    if pin < OLDEST_PIN:
        present = {tool: version(tool) for tool in _DOWNGRADERS}
        culprits = {tool: v for tool, v in present.items() if v is not None}
        if culprits:
            tool, tool_version = next(iter(culprits.items()))
            cause = f" (placed by {tool} {tool_version}, which requires it)"
            fix = _DOWNGRADERS[tool]
        else:
            cause, fix = "", "pip install 'pin>=4.0'"
        raise IncompatibleEnvironmentError(
            "pin", str(pin), f">={OLDEST_PIN}", f"delta-pin needs pin>={OLDEST_PIN}, found "
            f"pin {pin}{cause}: {fix}",
        )  # fmt: skip
    issued = []
    for bad in KNOWN_BAD:
        found = _parse(version(bad.tool))
        if found is None:
            continue
        if bad.tool_versions.contains(found, prereleases=True) and bad.pin_versions.contains(
            pin, prereleases=True
        ):
            text = f"{bad.tool} {found} with pin {pin} {bad.what}: {bad.fix}"
            warnings.warn(IncompatibleEnvironmentWarning(bad.tool, str(found), text), stacklevel=3)
            issued.append(text)
    return issued


_Hook = Callable[[type[BaseException], BaseException, TracebackType | None], object]


def one_line_hook(previous: _Hook) -> _Hook:
    """An ``sys.excepthook`` that prints an uncaught
    :class:`~delta_pin.errors.IncompatibleEnvironmentError` as its one line (the command line
    and scripts stop on it at import, before delta-pin's own error handling exists); other
    exceptions go to ``previous``."""

    def hook(kind: type[BaseException], exc: BaseException, tb: TracebackType | None) -> object:
        if isinstance(exc, IncompatibleEnvironmentError):
            try:
                sys.stderr.write(f"delta-pin: error: {exc}\n")
            except (OSError, ValueError, AttributeError):  # no stderr: nothing to say
                pass
            return None
        return previous(kind, exc, tb)

    return hook


def check_at_import() -> None:
    """:func:`check_environment` as delta_pin's import runs it: on an error, an uncaught one
    prints as one line (:func:`one_line_hook`) before it is raised."""
    try:
        check_environment()
    except IncompatibleEnvironmentError:
        sys.excepthook = one_line_hook(sys.excepthook)
        raise
