"""Where the shipped description files are: package data in a wheel, ``urdf/`` in a checkout."""

from __future__ import annotations

from importlib import resources
from pathlib import Path

from ..errors import ModelFileError


def model_dir() -> Path:
    """The folder holding delta.urdf, delta.yaml, delta.srdf (and delta.xml).

    An installed wheel ships it as package data (``delta_pin/urdf``); a source
    checkout (editable install) has it at the repository's top level (``urdf/``).
    """
    packaged = Path(str(resources.files("delta_pin"))) / "urdf"
    if (packaged / "delta.urdf").is_file():
        return packaged
    source = Path(__file__).resolve().parents[2] / "urdf"
    if (source / "delta.urdf").is_file():
        return source
    raise ModelFileError(
        packaged, "the model files are missing (looked in the package and in the source tree)"
    )


def model_files() -> dict[str, Path]:
    """Paths of the shipped description files: keys urdf, yaml, srdf, mjcf."""
    d = model_dir()
    return {
        "urdf": d / "delta.urdf",
        "yaml": d / "delta.yaml",
        "srdf": d / "delta.srdf",
        "mjcf": d / "delta.xml",
    }
