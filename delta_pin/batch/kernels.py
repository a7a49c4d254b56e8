"""The compiled kernels: numba ``@njit(cache=True)`` builds of the very functions of
:mod:`delta_pin.batch.closed_form` (their plain-Python twins), plain arrays in and out.

Each function of :data:`~delta_pin.batch.closed_form.KERNELS` and its helpers is compiled
from a copy of itself whose globals see the compiled helpers (and ``numba.prange`` for the
batch loops, ``parallel=True``), so the source is written once. ``error_model="numpy"``: a
division is IEEE (no zero check; about 20 % faster): the kernels divide only by quantities
their status checks keep away from zero (the sphere distances, det J_x, and c2 = cos theta_2,
which the serial check bounds) or test first (det M in the forward dynamics), so on every
state they return OK for, the twin, which would raise ZeroDivisionError instead, computes
the same bits.

Compiled code is cached on disk (numba's ``__pycache__`` beside each source file, or
``NUMBA_CACHE_DIR``), keyed on the function's source and the argument types (a C-contiguous
array and a read-only one are two signatures), not on the options here: clear the cache after
changing them. The first compile of a process that misses the cache is announced once on
stderr (:data:`COMPILE_MESSAGE`).

Signatures (float64 arrays, C-contiguous; ``robot`` from
:func:`delta_pin.batch.robot.robot_array`; each returns its status,
:data:`~delta_pin.batch.closed_form.OK` = 0):

    platform_position(robot, q, x_out)
    dynamics(robot, q, dq, m_out, b_out, g_out, x_out)
    mass_matrix(robot, q, m_out); bias(robot, q, dq, b_out); gravity(robot, q, g_out)
    forward_dynamics(robot, q, dq, tau, ddq_out, x_out)
    dynamics_batch(robots, q, dq, m_out, b_out, g_out, x_out, status_out)       (None)
    forward_dynamics_batch(robots, q, dq, tau, ddq_out, x_out, status_out)      (None)
    forward_dynamics_lanes(robots, q, dq, tau, ddq_out, x_out, status_out)      (None)

and the controllers' (:mod:`.model_based`, :func:`~.simplified.model_terms`,
:func:`~.simplified.model_gravity`): ``model_torque``, ``paper_model_terms``,
``paper_model_gravity``.
"""

from __future__ import annotations

import types
from collections.abc import Callable
from pathlib import Path
from typing import Any, Literal

from ..errors import OptionalDependencyError
from ..progress import say

try:
    import numba
    from numba.core import event
    from numba.core import options as numba_options
except ImportError as _exc:  # numba missing: the sweeps fall back (docs/install.md)
    raise OptionalDependencyError(
        "numba", "the compiled batch engine", "pip install numba"
    ) from _exc
from . import (
    bodies,
    chain_kinematics,
    control,
    lanes,
    layout,
    lockstep,
    loop,
    model_based,
    passive,
    simplified,
    summary,
)
from . import closed_form as cf

__all__ = [
    "COMPILE_MESSAGE",
    "platform_position",
    "dynamics",
    "mass_matrix",
    "bias",
    "gravity",
    "forward_dynamics",
    "dynamics_batch",
    "forward_dynamics_batch",
    "forward_dynamics_lanes",
    "model_torque",
    "paper_model_terms",
    "paper_model_gravity",
    "advance",
    "positions",
    "run_loop",
]

#: Written on stderr, once a process, when numba compiles (a disk cache miss).
COMPILE_MESSAGE = "delta-pin: compiling the batch kernels (first use, cached on disk)..."

#: The functions that neither allocate nor return an array: compiled without numba's runtime
#: (``_nrt=False``), their array arguments borrowed from the caller instead of reference
#: counted. numba's atomic increments and decrements on every array passed to an inlined
#: helper were a sixth of a dynamics call and a quarter of a plant step (docs/batch.md).
_BORROWING: dict[str, frozenset[str]] = {
    cf.__name__: frozenset({"dynamics", "forward_dynamics_into", "position_into"}),
    lanes.__name__: frozenset({"lane_ready", "pack_robot", "forward_lanes", "_block"}),
    passive.__name__: frozenset(passive.HELPERS),
    loop.__name__: frozenset({"friction_torque", "frictional_row", "_held", "_acc",
                              "_stage_state", "_combine", "full_rk4", "_clip", "_settle",
                              "full_step", "simplified_code", "plant_period", "_finish",
                              "_control", "_run_one"}),
    lockstep.__name__: frozenset({"_lanes_fit", "_block_step", "_block_period", "_run_block",
                                  "_advance_block"}),
    control.__name__: frozenset(control.HELPERS),
    model_based.__name__: frozenset(model_based.HELPERS),
    summary.__name__: frozenset({"accumulate"}),
    simplified.__name__: frozenset(simplified.HELPERS),
}  # fmt: skip
#: numba's option for it (a CPU target option since numba 0.4x; without it, every function
#: keeps the runtime: the same results, slower)
_NRT_OPTION = hasattr(numba_options.DefaultOptions, "_nrt")
_PARALLEL = frozenset(
    {"dynamics_batch", "forward_dynamics_batch", "forward_dynamics_lanes", "run_loop",
     "advance", "positions"}
)  # fmt: skip


def _sources_digest() -> str:
    """A digest of every module the compiled functions come from, and of this one (its
    options). numba keys a cached function on its own file only: run_loop's cache would
    outlive a change to control.py. Each compiled copy's name carries this digest, so a
    change to any of these files makes every cached kernel a miss (the old files stay,
    unused; docs/batch.md)."""
    import hashlib

    h = hashlib.sha256()
    for mod in (layout, chain_kinematics, bodies, cf, lanes, control, loop, lockstep,
                model_based, passive, simplified, summary):  # fmt: skip
        h.update(Path(mod.__file__ or "").read_bytes())
    h.update(Path(__file__).read_bytes())
    return h.hexdigest()[:12]


_DIGEST = _sources_digest()
#: The closed form's helpers that take arrays, inlined by numba where they are called (an
#: array argument costs reference counting that LLVM's own inlining leaves in place): a
#: dynamics call about 20 % cheaper for 10 % more compile time. The small helpers on tuples
#: LLVM inlines by itself; inlining them at numba's level too, or the dynamics into the
#: plant step, tripled the compile time (docs/batch.md). Inlined, a helper is typed and
#: optimised again in each caller: the kinematics and the rod geometry are inlined in the
#: dynamics only, and called as one compiled copy each (:data:`_OUTLINED`) elsewhere.
_INLINE = frozenset(
    {"_row", "_empty", "_axial", "_body", "_axial_terms", "_add", "_chain", "_rod", "_rod_at",
     "_arm_at", "_rates_at", "_kinematics", "_kinematics_at", "_world_inertia", "_platform",
     "_chain_acc"}
)  # fmt: skip
#: The helpers (and their modules) that the platform position (once a control period, beside
#: four dynamics calls) and the passive joints' damping (only with their friction) call as
#: one compiled copy each; the dynamics inline them (docs/batch.md).
_OUTLINED = {"_kinematics": chain_kinematics, "_rod": bodies}
# one namespace for every compiled function: each module's names, then the compiled builds
_namespace: dict[str, Any] = {
    **vars(summary),
    **vars(control),
    **vars(model_based),
    **vars(loop),
    **vars(lockstep),
    **vars(passive),
    **vars(chain_kinematics),
    **vars(bodies),
    **vars(cf),
    **vars(lanes),
}
_namespace["prange"] = numba.prange
_ours: set[int] = set()
_announced = False


class _Announce(event.Listener):
    """Writes :data:`COMPILE_MESSAGE` when one of these kernels starts compiling."""

    def on_start(self, ev: event.Event) -> None:
        global _announced
        if not _announced and id(ev.data.get("dispatcher")) in _ours:
            _announced = True
            say(COMPILE_MESSAGE)  # dropped when stderr is closed or broken

    def on_end(self, ev: event.Event) -> None:
        pass


event.register("numba:compile", _Announce())  # type: ignore[no-untyped-call]  # numba is untyped


def _compiled(
    name: str, module: Any = cf, namespace: dict[str, Any] | None = None, outlined: bool = False
) -> Callable[..., Any]:
    """The numba dispatcher of ``module``'s ``name``, its globals the compiled namespace
    (``namespace`` when given: the simplified plant's names stay apart). ``outlined``: never
    inlined and borrowing its arrays (:data:`_OUTLINED`'s copies), named apart from the
    inlined build in numba's cache."""
    space = _namespace if namespace is None else namespace
    f = getattr(module, name)
    g = types.FunctionType(f.__code__, space, f.__name__, f.__defaults__, f.__closure__)
    tag = "_outlined" if outlined else ""
    g.__qualname__ = f"{f.__qualname__}_{_DIGEST}{tag}"
    g.__module__, g.__doc__ = f.__module__, f.__doc__
    g.__annotations__ = {}
    inline: Literal["always", "never"] = "always" if name in _INLINE and not outlined else "never"
    borrows = _NRT_OPTION and (outlined or name in _BORROWING.get(module.__name__, ()))
    options: dict[str, Any] = {"_nrt": False} if borrows else {}
    dispatcher: Callable[..., Any] = numba.njit(
        cache=True, parallel=name in _PARALLEL, error_model="numpy", inline=inline, **options
    )(g)
    space[name] = dispatcher
    _ours.add(id(dispatcher))
    return dispatcher


for _module in (chain_kinematics, bodies, cf):
    for _name in _module.HELPERS:
        if _name != "position_into":
            _compiled(_name, _module)
# the namespace of the callers of the outlined helpers (every other name the same build)
_outer: dict[str, Any] = dict(_namespace)
for _name, _module in _OUTLINED.items():
    _compiled(_name, _module, _outer, outlined=True)
_namespace["position_into"] = _compiled("position_into", cf, _outer, outlined=True)

platform_position = _compiled("platform_position")
dynamics = _compiled("dynamics")
mass_matrix = _compiled("mass_matrix")
bias = _compiled("bias")
gravity = _compiled("gravity")
forward_dynamics_into = _compiled("forward_dynamics_into")
forward_dynamics = _compiled("forward_dynamics")
dynamics_batch = _compiled("dynamics_batch")
forward_dynamics_batch = _compiled("forward_dynamics_batch")
for _name in lanes.HELPERS:
    _compiled(_name, lanes)
forward_dynamics_lanes = _compiled("forward_dynamics_lanes", lanes)
for _name in control.HELPERS:
    _compiled(_name, control)
_simplified: dict[str, Any] = dict(vars(simplified))
for _name in simplified.HELPERS:
    _compiled(_name, simplified, _simplified)
_namespace["simplified_step"] = _simplified["plant_step"]
_namespace["sp"] = simplified
for _name in ("model_terms", "model_gravity"):  # the paper's model for the controllers
    _namespace[_name] = _simplified[_name]
for _name in model_based.HELPERS[:-1]:
    _compiled(_name, model_based)
model_torque = _compiled("model_torque", model_based)
paper_model_terms = _simplified["model_terms"]
paper_model_gravity = _simplified["model_gravity"]
for _name in passive.HELPERS:
    _namespace[_name] = _compiled(_name, passive, _outer, outlined=True)
for _name in summary.HELPERS:
    _compiled(_name, summary)
for _name in loop.HELPERS:
    _compiled(_name, loop)
positions = _namespace["positions"]
for _name in lockstep.HELPERS[:-2]:
    _compiled(_name, lockstep)
advance = _compiled("advance", lockstep)
run_loop = _compiled("run_loop", lockstep)
