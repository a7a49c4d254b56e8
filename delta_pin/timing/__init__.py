"""Time-optimal timing of a pick-and-place path under the motors' torque limits, on the
full closed-loop model or the paper's (toppra: ``pip install "delta-pin[timing]"``,
imported when a timing is planned).

- :func:`plan_timing`: the timing (a :class:`Timing`, its cycle a sampled segment per move);
- :func:`verify`: its torques recomputed by the full model on a grid ten times finer;
- :func:`uniform_scaling`: the best uniform time scaling of the same path, the baseline;
- :func:`run_timing`: the timed cycle on the full plant, tracking and saturation.

The choices where toppra meets this package are in ``docs/timing.md``.
"""

from .check import ACTIVE, REFINE, Check, UniformScaling, uniform_scaling, verify
from .closed_loop import CONTROLLERS, TrackedRun, run_timing
from .models import MODELS, inverse_dynamics, payload_of, urdf_effort
from .path import PATHS, TEST_PATH_MM, geometric_path, test_path
from .planner import DEFAULT_GRID, LinePlan, Timing, import_toppra, plan_timing

__all__ = [
    "ACTIVE",
    "CONTROLLERS",
    "Check",
    "DEFAULT_GRID",
    "LinePlan",
    "MODELS",
    "PATHS",
    "REFINE",
    "TEST_PATH_MM",
    "Timing",
    "TrackedRun",
    "UniformScaling",
    "geometric_path",
    "import_toppra",
    "inverse_dynamics",
    "payload_of",
    "plan_timing",
    "run_timing",
    "test_path",
    "uniform_scaling",
    "urdf_effort",
    "verify",
]
