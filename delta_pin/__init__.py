"""delta-pin: a Delta parallel robot in the Pinocchio ecosystem."""

from __future__ import annotations

from . import kinematics, metrics, trajectory
from .comparison import ModelComparison, compare_models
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
from .integrator import ConstrainedIntegrator
from .metrics import Metrics, compute_metrics
from .model import DeltaModel, model_dir, model_files
from .paper_model import PaperModel
from .parameters import GRAVITY, DeltaParameters
from .plant import Encoder, Friction, FullPlant, Payload, Plant, SimplifiedPlant
from .trajectory import (
    CartesianTrajectory,
    CycleFormatError,
    Move,
    PickAndPlaceCycle,
    Rest,
    check_workspace,
    default_cycle,
    load_cycle,
    save_cycle,
)

__version__ = "0.1.0"

__all__ = [
    "__version__",
    "kinematics",
    "metrics",
    "trajectory",
    "DeltaParameters",
    "GRAVITY",
    "DeltaModel",
    "model_dir",
    "model_files",
    "PaperModel",
    "FullPlant",
    "SimplifiedPlant",
    "Plant",
    "Payload",
    "Friction",
    "Encoder",
    "ConstrainedIntegrator",
    "CartesianTrajectory",
    "PickAndPlaceCycle",
    "Move",
    "Rest",
    "CycleFormatError",
    "check_workspace",
    "default_cycle",
    "load_cycle",
    "save_cycle",
    "Metrics",
    "compute_metrics",
    "ModelComparison",
    "compare_models",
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
