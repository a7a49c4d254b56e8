"""delta-pin: a Delta parallel robot in the Pinocchio ecosystem."""

from __future__ import annotations

from . import kinematics
from .errors import (
    AssemblyError,
    ClosureViolationError,
    ControllerConfigError,
    DeltaError,
    InvalidInputError,
    InvalidParameterError,
    ModelFileError,
    OptionalDependencyError,
    SimulationDivergedError,
    SingularityError,
    TrajectoryError,
    UnreachablePoseError,
    ViewerError,
    WorkspaceViolationError,
)
from .parameters import GRAVITY, DeltaParameters

__version__ = "0.1.0"

__all__ = [
    "__version__",
    "kinematics",
    "DeltaParameters",
    "GRAVITY",
    "AssemblyError",
    "ClosureViolationError",
    "ControllerConfigError",
    "DeltaError",
    "InvalidInputError",
    "InvalidParameterError",
    "ModelFileError",
    "OptionalDependencyError",
    "SimulationDivergedError",
    "SingularityError",
    "TrajectoryError",
    "UnreachablePoseError",
    "ViewerError",
    "WorkspaceViolationError",
]
