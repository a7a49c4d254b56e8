"""The robot: its parameters, closed-form kinematics, its description files (URDF, Extended-URDF
YAML, SRDF, MJCF) and the Pinocchio model with its loop closures."""

from __future__ import annotations

from .files import model_dir, model_files
from .model import DeltaModel, MassModel, named_poses
from .parameters import GRAVITY, DeltaParameters

__all__ = [
    "DeltaParameters",
    "GRAVITY",
    "DeltaModel",
    "MassModel",
    "named_poses",
    "model_dir",
    "model_files",
]
