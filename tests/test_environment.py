"""The environment's check at import (delta_pin.environment): a pin too old is one line
naming the versions and the fix, a known-bad neighbour a warning; faked versions, nothing
installed."""

from __future__ import annotations

import os
import subprocess
import sys
from importlib import metadata
from pathlib import Path

import pytest
from hypothesis import given
from hypothesis import strategies as st
from packaging.requirements import Requirement
from packaging.version import Version

from delta_pin import environment

try:
    import tomllib
except ModuleNotFoundError:  # Python 3.10
    import tomli as tomllib
from delta_pin.errors import (
    DeltaError,
    IncompatibleEnvironmentError,
    IncompatibleEnvironmentWarning,
)

ROOT = Path(__file__).resolve().parent.parent


def _fake(monkeypatch: pytest.MonkeyPatch, versions: dict[str, str]) -> None:
    """importlib.metadata.version answers ``versions`` (anything else: not installed)."""

    def version(name: str) -> str:
        if name not in versions:
            raise metadata.PackageNotFoundError(name)
        return versions[name]

    monkeypatch.setattr(metadata, "version", version)


def test_oldest_pin_is_the_one_pyproject_declares() -> None:
    data = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))
    (pin,) = [Requirement(r) for r in data["project"]["dependencies"] if r.startswith("pin")]
    assert str(pin.specifier) == f">={environment.OLDEST_PIN}"


def test_placo_downgrade_is_one_line_naming_both_versions_and_a_separate_venv(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    _fake(monkeypatch, {"pin": "3.8.0", "placo": "0.10.2"})
    with pytest.raises(IncompatibleEnvironmentError) as info:
        environment.check_environment()
    text = str(info.value)
    assert "\n" not in text
    for part in ("pin>=4.0", "pin 3.8.0", "placo 0.10.2", "separate venv"):
        assert part in text, (part, text)
    assert isinstance(info.value, DeltaError) and isinstance(info.value, ImportError)
    assert (info.value.package, info.value.version, info.value.valid) == ("pin", "3.8.0", ">=4.0")


def test_old_pin_without_placo_says_how_to_upgrade(monkeypatch: pytest.MonkeyPatch) -> None:
    _fake(monkeypatch, {"pin": "3.7.0"})
    with pytest.raises(IncompatibleEnvironmentError, match=r"found pin 3\.7\.0: pip install"):
        environment.check_environment()


def test_conda_forge_pinocchio_is_read_when_pin_is_absent(monkeypatch: pytest.MonkeyPatch) -> None:
    _fake(monkeypatch, {"pinocchio": "2.7.1"})
    with pytest.raises(IncompatibleEnvironmentError, match="pin 2.7.1"):
        environment.check_environment()


@pytest.mark.parametrize("pin", ["4.0.0", "4.1.0", "5.0.0rc1"])
def test_a_supported_pin_alone_passes_silently(monkeypatch: pytest.MonkeyPatch, pin: str) -> None:
    _fake(monkeypatch, {"pin": pin})
    assert environment.check_environment() == []


def test_no_or_unreadable_pin_is_not_judged(monkeypatch: pytest.MonkeyPatch) -> None:
    _fake(monkeypatch, {})
    assert environment.check_environment() == []
    _fake(monkeypatch, {"pin": "not a version"})
    assert environment.check_environment() == []


def test_crocoddyl_with_pin_4_1_warns_once_with_the_fix(monkeypatch: pytest.MonkeyPatch) -> None:
    _fake(monkeypatch, {"pin": "4.1.0", "crocoddyl": "3.2.1"})
    with pytest.warns(IncompatibleEnvironmentWarning) as record:
        issued = environment.check_environment()
    assert len(record) == 1 and len(issued) == 1
    text = str(record[0].message)
    assert "\n" not in text
    for part in ("crocoddyl 3.2.1", "pin 4.1.0", "pin==4.0.*", "separate venv"):
        assert part in text, (part, text)
    assert record[0].message.tool == "crocoddyl"  # type: ignore[union-attr]


def test_crocoddyl_with_pin_4_0_is_fine(monkeypatch: pytest.MonkeyPatch) -> None:
    _fake(monkeypatch, {"pin": "4.0.0", "crocoddyl": "3.2.1"})
    assert environment.check_environment() == []


@given(
    pin=st.tuples(st.integers(0, 6), st.integers(0, 12), st.integers(0, 12)),
    croc=st.none() | st.tuples(st.integers(1, 4), st.integers(0, 9), st.integers(0, 9)),
)
def test_the_verdict_follows_the_version_order(
    pin: tuple[int, int, int], croc: tuple[int, int, int] | None
) -> None:
    """Fails exactly below 4.0; warns exactly for crocoddyl <= 3.2.1 beside pin >= 4.1."""
    versions = {"pin": ".".join(map(str, pin))}
    if croc is not None:
        versions["crocoddyl"] = ".".join(map(str, croc))
    if Version(versions["pin"]) < Version("4.0"):
        with pytest.raises(IncompatibleEnvironmentError):
            environment.check_environment(versions.get)
        return
    bad = croc is not None and croc <= (3, 2, 1) and pin >= (4, 1, 0)
    if bad:
        with pytest.warns(IncompatibleEnvironmentWarning):
            assert len(environment.check_environment(versions.get)) == 1
    else:
        assert environment.check_environment(versions.get) == []


@pytest.mark.slow
def test_the_command_line_stops_with_one_line_on_a_faked_pin_3_8(tmp_path: Path) -> None:
    """A fake ``pin 3.8.0`` and ``placo`` distribution ahead of the real ones on the path:
    ``python -m delta_pin`` prints one line and exits 1, no traceback."""
    for name, version in (("pin", "3.8.0"), ("placo", "0.10.2")):
        info = tmp_path / f"{name}-{version}.dist-info"
        info.mkdir()
        (info / "METADATA").write_text(
            f"Metadata-Version: 2.1\nName: {name}\nVersion: {version}\n", encoding="utf-8"
        )
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(tmp_path), str(ROOT)]))
    out = subprocess.run(
        [sys.executable, "-m", "delta_pin", "--version"],
        capture_output=True,
        text=True,
        env=env,
        cwd=tmp_path,
        timeout=120,
    )
    assert out.returncode == 1
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1, out.stderr
    assert "found pin 3.8.0 (placed by placo 0.10.2" in lines[0]
    assert lines[0].startswith("delta-pin: error: ")
