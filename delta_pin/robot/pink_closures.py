"""The Delta's ball-joint closures as pink tasks of three rows, for ``solve_ik(constraints=)``.

pink (``pip install pin-pink``) takes a hard equality constraint as a task: the QP imposes
``J dq = -gain e`` for every row of the task's error. A ``RelativeFrameTask`` has six rows,
the relative orientation included, whatever its costs, and a ball joint leaves that
orientation free, so six of them over-constrain the Delta and no QP solver finds a
solution. :class:`BallClosureTask` has the three position rows only: the world-frame gap
from one frame's origin to the other's. Why: docs/pink.md.

This module imports pink; ``delta_pin.BallClosureTask`` and ``delta_pin.closure_tasks``
load it on first use and raise :class:`~delta_pin.errors.OptionalDependencyError` with the
install command when pink is missing.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pinocchio as pin

from ..errors import InvalidInputError, OptionalDependencyError

try:  # pink is optional (the test extra); delta_pin.BallClosureTask loads this on first use
    from pink.tasks import Task
except ImportError as _exc:
    raise OptionalDependencyError(
        "pin-pink", "the pink closure tasks", "pip install pin-pink daqp"
    ) from _exc
from ..typing import Array

__all__ = ["BallClosureTask", "closure_tasks"]


class BallClosureTask(Task):  # type: ignore[misc]  # pink is untyped
    """Frame ``frame_a``'s origin at frame ``frame_b``'s origin; orientation free.

    Error ``e(q) = p_a(q) - p_b(q)`` [m] in the world frame (3 rows); Jacobian
    ``J = J_a - J_b`` [m/rad, m/m], the linear rows of both frames' Jacobians in the
    world-aligned frame at their origins, so that ``J dq`` is the first-order change of
    ``e``. As a task (cost [cost/m]) it pulls the gap to zero; in ``solve_ik(...,
    constraints=[...])`` the QP imposes ``J dq = -gain e`` exactly.

    Args:
        frame_a, frame_b: frame names of the model the configuration holds (checked on
            first use: :class:`~delta_pin.errors.InvalidInputError` naming the frame).
        cost: weight of the three rows when used as a task [cost/m] (> 0).
        gain: pink's task gain in (0, 1] (1: dead-beat).
    """

    def __init__(self, frame_a: str, frame_b: str, cost: float = 1.0, gain: float = 1.0) -> None:
        if not (np.isfinite(cost) and cost > 0.0):
            raise InvalidInputError("cost", cost, "a finite number > 0 [cost/m]")
        if not (np.isfinite(gain) and 0.0 < gain <= 1.0):
            raise InvalidInputError("gain", gain, "a number in (0, 1]")
        super().__init__(cost=float(cost), gain=float(gain), lm_damping=0.0)
        self.frame_a = frame_a
        self.frame_b = frame_b

    def _ids(self, model: Any) -> tuple[int, int]:
        ids = []
        for key, name in (("frame_a", self.frame_a), ("frame_b", self.frame_b)):
            if not model.existFrame(name):
                raise InvalidInputError(key, name, "a frame of the configuration's model")
            ids.append(int(model.getFrameId(name)))
        return ids[0], ids[1]

    def compute_error(self, configuration: Any) -> Array:
        """The gap p_a - p_b [m] (3,), from the configuration's frame placements."""
        a, b = self._ids(configuration.model)
        placements = configuration.data.oMf
        gap: Array = placements[a].translation - placements[b].translation
        return gap

    def compute_jacobian(self, configuration: Any) -> Array:
        """d(p_a - p_b)/dq (3, nv), from the configuration's joint Jacobians."""
        a, b = self._ids(configuration.model)
        model, data = configuration.model, configuration.data
        frame = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
        j_a = pin.getFrameJacobian(model, data, a, frame)[:3]
        j_b = pin.getFrameJacobian(model, data, b, frame)[:3]
        jac: Array = j_a - j_b
        return jac

    def __repr__(self) -> str:
        return (
            f"BallClosureTask(frame_a={self.frame_a!r}, frame_b={self.frame_b!r}, "
            f"cost={self.cost}, gain={self.gain})"
        )


def closure_tasks(robot: Any, gain: float = 1.0) -> list[BallClosureTask]:
    """One :class:`BallClosureTask` per closure of ``robot`` (``delta_pin.load()``'s wrapper):
    its ``constraint_models`` are named ``<rod tip frame>__<platform ball frame>``.

    Raises:
        InvalidInputError: a closure that is not a 3-D contact or not named that way.
    """
    tasks = []
    for cm in robot.constraint_models:
        if cm.type != pin.ContactType.CONTACT_3D:
            raise InvalidInputError("constraint_models", cm.name, "ball closures (3-D contacts)")
        names = cm.name.split("__")
        if len(names) != 2:
            raise InvalidInputError("constraint_models", cm.name, "'<frame a>__<frame b>'")
        tasks.append(BallClosureTask(names[0], names[1], gain=gain))
    return tasks
