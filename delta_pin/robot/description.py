"""The Delta's description files in one import: the names they use and their writers.

``delta.urdf`` (the cut tree, :mod:`.urdf`), ``delta.yaml`` (the loop closures,
:mod:`.closures`), ``delta.srdf`` (named configurations, rotor parameters, ignored collision
pairs, :mod:`.srdf`) and ``delta.xml`` (MJCF, :mod:`.mjcf`); :mod:`.write` writes them all.
"""

from __future__ import annotations

from .closures import closures_yaml
from .naming import CHAINS, NAMES, PLATFORM_JOINTS, SIDES, Naming
from .srdf import srdf_string
from .urdf import build_urdf, urdf_string

__all__ = [
    "CHAINS",
    "SIDES",
    "PLATFORM_JOINTS",
    "Naming",
    "NAMES",
    "build_urdf",
    "urdf_string",
    "closures_yaml",
    "srdf_string",
    "DESCRIPTION_FILES",
]

#: File names written by :func:`~delta_pin.robot.write.write_description`.
DESCRIPTION_FILES = ("delta.urdf", "delta.yaml", "delta.srdf")
