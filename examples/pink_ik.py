"""Closed-loop inverse kinematics with pink (pip install pin-pink daqp): put the Delta's
platform at a target while the six ball joints stay closed.

The closures are hard constraints: ``delta_pin.closure_tasks(robot)`` gives one three-row
``BallClosureTask`` per ball joint (rod tip at its platform ball, orientation free) and
``solve_ik(..., constraints=...)`` imposes them exactly at every step; the platform's
position is a ``FrameTask``, the only cost. Run: python examples/pink_ik.py [solver]
"""

from __future__ import annotations

import sys

import numpy as np
import pink
import pinocchio as pin
from pink.tasks import FrameTask

import delta_pin


def solve(
    target: np.ndarray, solver: str = "daqp", steps: int = 100, dt: float = 0.1
) -> dict[str, object]:
    """Drive the platform from home to ``target`` [m] with the QP solver ``solver``; return
    the motors [rad], the platform position [m], the largest closure residual [m] and the
    number of iterations until a step moved q by less than 1e-13."""
    robot = delta_pin.load()
    configuration = pink.Configuration(robot.model, robot.data, robot.q0)
    platform = FrameTask("platform", position_cost=1.0, orientation_cost=0.0)
    platform.set_target(pin.SE3(np.eye(3), np.asarray(target, dtype=float)))
    closures = delta_pin.closure_tasks(robot)
    iterations = steps
    for k in range(steps):
        velocity = pink.solve_ik(configuration, [platform], dt, solver=solver, constraints=closures)
        configuration.integrate_inplace(velocity, dt)
        if np.linalg.norm(velocity) * dt < 1e-13:
            iterations = k + 1
            break
    q = configuration.q
    return {
        "solver": solver,
        "iterations": iterations,
        "motors": q[robot.actuated_q].copy(),
        "platform": robot.delta.platform_pose(q).translation.copy(),
        "closure_residual": float(np.abs(robot.delta.closure_residual(q)).max()),
    }


def main(solver: str = "daqp") -> dict[str, object]:
    target = np.array([0.08, -0.05, -0.72])
    out = solve(target, solver)
    out["closed_form_motors"] = delta_pin.kinematics.inverse_kinematics(target)
    return out


if __name__ == "__main__":
    for key, value in main(*sys.argv[1:2]).items():
        print(f"{key}: {value}")
