"""The exceptions: one root, and every one survives pickling (a worker process sends it back
whole: type, message and the offending data it carries)."""

from __future__ import annotations

import pickle
from concurrent.futures import ProcessPoolExecutor
from multiprocessing import get_context
from typing import Any

import numpy as np
import pytest

import delta_pin.errors as errors
from delta_pin.robot.parameters import DeltaParameters

Q = np.array([0.1, 0.2, 0.3])
#: One instance of every exception of delta_pin.errors.__all__, with typical arguments.
SAMPLES: dict[str, Any] = {
    "DeltaError": lambda: errors.DeltaError("plain"),
    "DeltaWarning": lambda: errors.DeltaWarning("plain"),
    "OpenLoopWarning": lambda: errors.OpenLoopWarning(2e-3, 1e-4, 7, 0.07, "run x"),
    "InvalidParameterError": lambda: errors.InvalidParameterError("L", -1.0, "positive [m]"),
    "InvalidInputError": lambda: errors.InvalidInputError("q", [np.nan] * 3, "finite"),
    "InfeasibleTimingError": lambda: errors.InfeasibleTimingError(
        [1.0, 1.0, 1.0], 2, 2.5, "needs at least 2.5 N m to hold the platform"
    ),
    "UnreachablePoseError": lambda: errors.UnreachablePoseError(Q, 2, None, "too far"),
    "SingularityError": lambda: errors.SingularityError(Q, "parallel", 1e-9, 4),
    "AssemblyError": lambda: errors.AssemblyError(Q, "the forearms cannot meet"),
    "ModelFileError": lambda: errors.ModelFileError("/no/such.urdf", "missing"),
    "ClosureViolationError": lambda: errors.ClosureViolationError(1e-3, 1e-6, "velocity"),
    "SimulationDivergedError": lambda: errors.SimulationDivergedError(
        1.5, Q, 2 * Q, "state is not finite", {"partial": [1, 2]}
    ),
    "JointLimitError": lambda: errors.JointLimitError(0.3, Q, Q, 1, 1.7, (-0.8, 1.6)),
    "TrajectoryError": lambda: errors.TrajectoryError("no segments"),
    "WorkspaceViolationError": lambda: errors.WorkspaceViolationError(2.0, Q, "outside"),
    "DefaultCycleError": lambda: errors.DefaultCycleError(
        0.23, Q, "out of reach", DeltaParameters(L=0.2, l=0.45), 0.7
    ),
    "ControllerConfigError": lambda: errors.ControllerConfigError("gamma", 3.0, "in (0, 2)"),
    "ViewerError": lambda: errors.ViewerError("no browser"),
    "RunFileError": lambda: errors.RunFileError("run.npz", "q", "missing"),
    "OptionalDependencyError": lambda: errors.OptionalDependencyError(
        "mujoco", "the MuJoCo plant", "pip install mujoco"
    ),
    "IncompatibleEnvironmentError": lambda: errors.IncompatibleEnvironmentError(
        "pin", "3.8.0", ">=4.0", "delta-pin needs pin>=4.0, found pin 3.8.0"
    ),
    "IncompatibleEnvironmentWarning": lambda: errors.IncompatibleEnvironmentWarning(
        "crocoddyl", "3.2.1", "crocoddyl 3.2.1 with pin 4.1.0 ..."
    ),
    "SweepSpecError": lambda: errors.SweepSpecError("[grid]", "empty", 0, "spec.toml"),
    "SweepEngineError": lambda: errors.SweepEngineError("scheduler gone"),
    "SweepFolderError": lambda: errors.SweepFolderError("out", "not a row", "rows.jsonl", 3),
    "SweepWriteError": lambda: errors.SweepWriteError(
        "out/runs/c.npz", 28, "No space left on device", "c", "out"
    ),
    "SizeLimitError": lambda: errors.SizeLimitError("duration", 1e12, 1e15, 1e17, 2**31),
    "OutputFolderError": lambda: errors.OutputFolderError("proj", "it holds thesis.tex", "new"),
    "CycleFormatError": lambda: errors.CycleFormatError(
        "bad", path="a.toml", segment=2, field="to"
    ),
    "InvalidValueError": lambda: errors.InvalidValueError("x", 1, "positive"),
}


def _same(a: BaseException, b: BaseException) -> None:
    assert type(a) is type(b) and str(a) == str(b) and a.args == b.args
    for builtin in ("msg", "errno", "strerror", "filename"):  # ImportError's, OSError's
        assert getattr(a, builtin, None) == getattr(b, builtin, None)
    assert a.__dict__.keys() == b.__dict__.keys()
    for key, value in a.__dict__.items():
        np.testing.assert_equal(b.__dict__[key], value)


def test_every_exception_has_a_sample() -> None:
    assert set(SAMPLES) == set(errors.__all__)


@pytest.mark.parametrize("name", sorted(SAMPLES))
def test_every_exception_pickles_whole(name: str) -> None:
    err = SAMPLES[name]()
    assert isinstance(err, (errors.DeltaError, errors.DeltaWarning))
    for protocol in range(2, pickle.HIGHEST_PROTOCOL + 1):
        _same(err, pickle.loads(pickle.dumps(err, protocol)))


def _raise(name: str) -> None:
    raise SAMPLES[name]()


def test_an_error_raised_in_a_spawned_worker_arrives_typed() -> None:
    with ProcessPoolExecutor(1, mp_context=get_context("spawn")) as pool:
        for name in ("JointLimitError", "SweepSpecError", "SizeLimitError", "OutputFolderError"):
            with pytest.raises(getattr(errors, name)) as info:
                pool.submit(_raise, name).result()
            _same(SAMPLES[name](), info.value)


def test_every_error_is_defined_in_errors_and_exported_at_the_top() -> None:
    import importlib
    import inspect
    import pkgutil

    import controllers
    import delta_pin

    assert set(errors.__all__) <= set(delta_pin.__all__)
    for pkg in (delta_pin, controllers):
        for info in pkgutil.walk_packages(pkg.__path__, pkg.__name__ + "."):
            if info.name.endswith("__main__"):
                continue
            mod = importlib.import_module(info.name)
            for name, obj in vars(mod).items():
                if inspect.isclass(obj) and issubclass(obj, errors.DeltaError):
                    assert obj.__module__ == "delta_pin.errors", f"{info.name}.{name}"
                    assert obj.__name__ in errors.__all__, obj


def test_the_named_value_errors_share_one_base() -> None:
    for cls in (
        errors.InvalidParameterError,
        errors.InvalidInputError,
        errors.ControllerConfigError,
    ):
        err = cls("x", 1, "positive")
        assert isinstance(err, errors.InvalidValueError) and isinstance(err, ValueError)
        assert (err.name, err.value, err.valid) == ("x", 1, "positive")
