"""Closed-loop inverse kinematics with pink (pip install pin-pink daqp): put the Delta's
platform at a target while the six ball joints stay closed.

Each closure is a pink ``RelativeFrameTask`` (rod tip relative to its platform ball: position
only, the ball joint leaves the orientation free) given to ``solve_ik`` as an equality
constraint; the platform's position is a ``FrameTask``. Run: python examples/pink_ik.py
"""

from __future__ import annotations

import numpy as np
import pink
import pinocchio as pin
from pink.tasks import FrameTask, RelativeFrameTask

import delta_pin


def solve(target: np.ndarray, steps: int = 200, dt: float = 0.1) -> dict[str, object]:
    """Drive the platform from home to ``target`` [m]; return the motors [rad], the platform
    position [m] and the largest closure residual [m]."""
    robot = delta_pin.load()
    configuration = pink.Configuration(robot.model, robot.data, robot.q0)
    platform = FrameTask("platform", position_cost=1.0, orientation_cost=0.0)
    platform.set_target(pin.SE3(np.eye(3), np.asarray(target, dtype=float)))
    closures = []
    for cm in robot.constraint_models:
        tip, ball = cm.name.split("__")
        task = RelativeFrameTask(tip, ball, position_cost=1.0, orientation_cost=0.0)
        task.set_target(pin.SE3.Identity())  # the tip at the ball
        closures.append(task)
    for _ in range(steps):
        velocity = pink.solve_ik(configuration, [platform, *closures], dt, solver="daqp")
        configuration.integrate_inplace(velocity, dt)
        if np.linalg.norm(velocity) * dt < 1e-13:
            break
    q = configuration.q
    return {
        "motors": q[robot.actuated_q].copy(),
        "platform": robot.delta.platform_pose(q).translation.copy(),
        "closure_residual": float(np.abs(robot.delta.closure_residual(q)).max()),
    }


def main() -> dict[str, object]:
    target = np.array([0.08, -0.05, -0.72])
    out = solve(target)
    out["closed_form_motors"] = delta_pin.kinematics.inverse_kinematics(target)
    return out


if __name__ == "__main__":
    for key, value in main().items():
        print(f"{key}: {value}")
