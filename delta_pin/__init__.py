"""delta-pin: a Delta parallel robot in the Pinocchio ecosystem."""

from __future__ import annotations

# _preflight first: it checks pin's version before anything uses pin (delta_pin.environment)
from . import _preflight, trajectory  # noqa: F401
from ._version import __version__
from .dynamics import Encoder, Friction, FullPlant, Payload, Plant, SimplifiedPlant
from .dynamics.comparison import ModelComparison, compare_models
from .dynamics.integrator import ConstrainedIntegrator
from .dynamics.paper_model import PaperModel
from .errors import (
    AssemblyError,
    ClosureViolationError,
    ControllerConfigError,
    CycleFormatError,
    DefaultCycleError,
    DeltaError,
    DeltaWarning,
    IncompatibleEnvironmentError,
    IncompatibleEnvironmentWarning,
    InfeasibleTimingError,
    InvalidInputError,
    InvalidParameterError,
    InvalidValueError,
    JointLimitError,
    ModelFileError,
    OpenLoopWarning,
    OptionalDependencyError,
    OutputFolderError,
    RunFileError,
    SimulationDivergedError,
    SingularityError,
    SizeLimitError,
    SweepEngineError,
    SweepFolderError,
    SweepSpecError,
    SweepWriteError,
    TrajectoryError,
    UnreachablePoseError,
    ViewerError,
    WorkspaceViolationError,
)
from .paper import reproduce, study
from .robot import kinematics
from .robot.files import model_dir, model_files
from .robot.loader import load
from .robot.model import DeltaModel
from .robot.mujoco_model import mujoco_model
from .robot.parameters import GRAVITY, DeltaParameters
from .sim import SCENARIOS, RunResult, Scenario, make_plant, metrics, run_closed_loop, simulate
from .sim.metrics import Metrics, compute_metrics
from .sweep import run_sweep
from .trajectory import (
    CartesianTrajectory,
    Move,
    PickAndPlaceCycle,
    Rest,
    Sampled,
    check_workspace,
    default_cycle,
    load_cycle,
    save_cycle,
)


def __getattr__(name: str) -> object:
    """The viewer and the pink closure tasks are imported on first use: meshcat is heavy and
    pink optional."""
    if name in ("DeltaViewer", "export_html"):
        from . import view as viewer

        return getattr(viewer, name)
    if name in ("BallClosureTask", "closure_tasks"):
        from .robot import pink_closures  # OptionalDependencyError without pink

        return getattr(pink_closures, name)
    raise AttributeError(f"module 'delta_pin' has no attribute {name!r}")


__all__ = [
    "__version__",
    "kinematics",
    "metrics",
    "trajectory",
    "DeltaParameters",
    "GRAVITY",
    "DeltaModel",
    "load",
    "model_dir",
    "model_files",
    "mujoco_model",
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
    "Sampled",
    "CycleFormatError",
    "check_workspace",
    "default_cycle",
    "load_cycle",
    "save_cycle",
    "Metrics",
    "compute_metrics",
    "ModelComparison",
    "compare_models",
    "SCENARIOS",
    "Scenario",
    "RunResult",
    "make_plant",
    "run_closed_loop",
    "simulate",
    "run_sweep",
    "reproduce",
    "study",
    "DeltaViewer",
    "export_html",
    "BallClosureTask",
    "closure_tasks",
    "AssemblyError",
    "ClosureViolationError",
    "ControllerConfigError",
    "DeltaError",
    "InvalidInputError",
    "InvalidParameterError",
    "JointLimitError",
    "ModelFileError",
    "OptionalDependencyError",
    "SimulationDivergedError",
    "SingularityError",
    "TrajectoryError",
    "UnreachablePoseError",
    "ViewerError",
    "RunFileError",
    "SizeLimitError",
    "OutputFolderError",
    "DeltaWarning",
    "OpenLoopWarning",
    "WorkspaceViolationError",
    "DefaultCycleError",
    "InvalidValueError",
    "InfeasibleTimingError",
    "SweepSpecError",
    "SweepEngineError",
    "SweepFolderError",
    "SweepWriteError",
    "IncompatibleEnvironmentError",
    "IncompatibleEnvironmentWarning",
]
