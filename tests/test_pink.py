"""pink with the Delta's closures as hard constraints (delta_pin.BallClosureTask): the QP
imposes the three position rows of each ball joint; the six rows of a RelativeFrameTask
(orientation included) leave it infeasible."""

from __future__ import annotations

import runpy
import sys
from pathlib import Path

import numpy as np
import pytest

import delta_pin
from delta_pin import InvalidInputError, OptionalDependencyError

pink = pytest.importorskip("pink")
qpsolvers = pytest.importorskip("qpsolvers")
pin = pytest.importorskip("pinocchio")

EXAMPLE = Path(__file__).resolve().parent.parent / "examples" / "pink_ik.py"
TARGET = np.array([0.08, -0.05, -0.72])
SOLVERS = [s for s in ("daqp", "proxqp", "quadprog") if s in qpsolvers.available_solvers]


def test_two_qp_solvers_are_available() -> None:
    """The test extra installs daqp and quadprog: the example is checked with both."""
    assert len(SOLVERS) >= 2, qpsolvers.available_solvers


@pytest.mark.parametrize("solver", SOLVERS)
def test_closures_as_constraints_reach_the_closed_form(solver: str) -> None:
    out = runpy.run_path(str(EXAMPLE))["main"](solver)
    assert out["iterations"] <= 10
    np.testing.assert_allclose(out["motors"], out["closed_form_motors"], rtol=0, atol=1e-12)
    np.testing.assert_allclose(out["platform"], TARGET, rtol=0, atol=1e-12)
    assert out["closure_residual"] < 1e-12


def test_the_jacobian_is_the_derivative_of_the_gap() -> None:
    """At a closed configuration moved off the loop, J dq predicts the change of the gap to
    second order (central difference over the tangent space)."""
    robot = delta_pin.load()
    task = delta_pin.closure_tasks(robot)[2]
    rng = np.random.default_rng(3)
    q = pin.integrate(robot.model, robot.q0, 0.05 * rng.standard_normal(robot.model.nv))
    conf = pink.Configuration(robot.model, robot.data, q)
    jac = task.compute_jacobian(conf)
    assert jac.shape == (3, robot.model.nv)
    h = 1e-6
    for k in range(robot.model.nv):
        dq = np.zeros(robot.model.nv)
        dq[k] = h
        plus = task.compute_error(pink.Configuration(robot.model, robot.data, q + dq))
        minus = task.compute_error(pink.Configuration(robot.model, robot.data, q - dq))
        np.testing.assert_allclose((plus - minus) / (2 * h), jac[:, k], rtol=0, atol=1e-8)


@pytest.mark.parametrize("solver", SOLVERS)
def test_relative_frame_tasks_as_constraints_are_infeasible(solver: str) -> None:
    """Why the three-row task: pink imposes all six rows of a RelativeFrameTask, and the
    platform's orientation cannot follow six rod tips' frames at once."""
    robot = delta_pin.load()
    conf = pink.Configuration(robot.model, robot.data, robot.q0)
    platform = pink.tasks.FrameTask("platform", position_cost=1.0, orientation_cost=0.0)
    platform.set_target(pin.SE3(np.eye(3), TARGET))
    six_rows = []
    for cm in robot.constraint_models:
        a, b = cm.name.split("__")
        task = pink.tasks.RelativeFrameTask(a, b, position_cost=1.0, orientation_cost=0.0)
        task.set_target(pin.SE3.Identity())
        six_rows.append(task)
    with pytest.raises(pink.exceptions.NoSolutionFound):
        pink.solve_ik(conf, [platform], 0.1, solver=solver, constraints=six_rows)


def test_refusals() -> None:
    with pytest.raises(InvalidInputError, match="cost"):
        delta_pin.BallClosureTask("a", "b", cost=0.0)
    with pytest.raises(InvalidInputError, match="gain"):
        delta_pin.BallClosureTask("a", "b", gain=1.5)
    robot = delta_pin.load()
    conf = pink.Configuration(robot.model, robot.data, robot.q0)
    with pytest.raises(InvalidInputError, match="no_such_frame"):
        delta_pin.BallClosureTask("platform", "no_such_frame").compute_error(conf)


def test_without_pink_the_hint_names_the_install(monkeypatch: pytest.MonkeyPatch) -> None:
    for name in [m for m in sys.modules if m == "pink" or m.startswith("pink.")]:
        monkeypatch.setitem(sys.modules, name, None)
    monkeypatch.delitem(sys.modules, "delta_pin.robot.pink_closures", raising=False)
    monkeypatch.delattr(delta_pin.robot, "pink_closures", raising=False)
    with pytest.raises(OptionalDependencyError, match="pip install pin-pink"):
        delta_pin.closure_tasks  # noqa: B018
