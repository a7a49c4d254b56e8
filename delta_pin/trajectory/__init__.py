"""Reference trajectories: segments, the pick-and-place cycle, the workspace check, cycle files."""

from .cycle import (
    CartesianTrajectory,
    PickAndPlaceCycle,
    SampledReference,
    cycle_from_dict,
    default_cycle,
)
from .io import load_cycle, save_cycle
from .sampled import Sampled, Segment
from .segments import (
    CycleFormatError,
    Move,
    Rest,
    TimedSegment,
    quintic,
    quintic_point_to_point,
)
from .workspace import (
    DEFAULT_CHECK_DT,
    DEFAULT_JOINT_MARGIN,
    DEFAULT_MARGIN,
    DEFAULT_MIN_MEASURE,
    check_workspace,
)

__all__ = [
    "CycleFormatError",
    "Move",
    "Rest",
    "Sampled",
    "Segment",
    "TimedSegment",
    "CartesianTrajectory",
    "PickAndPlaceCycle",
    "SampledReference",
    "quintic",
    "quintic_point_to_point",
    "check_workspace",
    "default_cycle",
    "cycle_from_dict",
    "load_cycle",
    "save_cycle",
    "DEFAULT_MARGIN",
    "DEFAULT_JOINT_MARGIN",
    "DEFAULT_MIN_MEASURE",
    "DEFAULT_CHECK_DT",
]
