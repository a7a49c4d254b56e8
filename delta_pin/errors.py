"""The exceptions of delta-pin: one root, :class:`DeltaError`, and subclasses
that carry the offending data so that callers can react to it.

Errors raised by Pinocchio, MuJoCo or the viewer are wrapped in one of these
(with the original as ``__cause__``) so that users only have to catch ours.
"""

from __future__ import annotations

import errno as errno_codes
import math
import os
import reprlib
from pathlib import Path
from typing import Any

import numpy as np

__all__ = [
    "DeltaError",
    "InvalidParameterError",
    "InvalidInputError",
    "UnreachablePoseError",
    "SingularityError",
    "AssemblyError",
    "ModelFileError",
    "ClosureViolationError",
    "SimulationDivergedError",
    "JointLimitError",
    "TrajectoryError",
    "WorkspaceViolationError",
    "DefaultCycleError",
    "ControllerConfigError",
    "ViewerError",
    "RunFileError",
    "OptionalDependencyError",
    "IncompatibleEnvironmentError",
    "IncompatibleEnvironmentWarning",
    "SweepSpecError",
    "SweepEngineError",
    "SweepWriteError",
    "SweepFolderError",
    "CycleFormatError",
    "InvalidValueError",
    "InfeasibleTimingError",
    "SizeLimitError",
    "OutputFolderError",
    "DeltaWarning",
    "OpenLoopWarning",
]


class DeltaError(Exception):
    """Root of every error raised by delta-pin.

    Every one pickles (a worker process sends it back whole): its message and its attributes
    are restored without calling the subclass's ``__init__``, whose arguments differ.
    """

    def __reduce__(self) -> tuple[Any, ...]:
        return _rebuild, (type(self), self.args, dict(self.__dict__))


def _rebuild(cls: type[DeltaError], args: tuple[Any, ...], state: dict[str, Any]) -> DeltaError:
    """The unpickled error: ``cls`` with the message ``args`` and the attributes ``state``."""
    err = cls.__new__(cls)
    # the built-in base's own initialiser (ImportError sets msg, OSError errno and strerror)
    builtin = next(b for b in cls.__mro__ if not issubclass(b, DeltaError))
    builtin.__init__(err, *args)
    err.__dict__.update(state)
    return err


class InvalidValueError(DeltaError, ValueError):
    """Base of the errors about one named value: a parameter, an array argument, a
    controller option (catch this one for all three).

    Attributes:
        name: the value's name (e.g. ``"L"``).
        value: the offending value (as given).
        valid: a human-readable description of what is valid.
    """

    #: What the value is, in the message ("invalid <what>name=value: valid").
    what = ""

    def __init__(self, name: str, value: Any, valid: str) -> None:
        self.name = name
        self.value = value
        self.valid = valid
        super().__init__(f"invalid {self.what}{name}={shown(value)}: {valid}")


class InvalidParameterError(InvalidValueError):
    """A parameter has a value outside its valid range (``name``, ``value``, ``valid`` as
    for :class:`InvalidValueError`)."""


class InvalidInputError(InvalidValueError):
    """An array argument has the wrong shape, or holds NaN or inf (``name``, ``value``,
    ``valid`` as for :class:`InvalidValueError`)."""


class SizeLimitError(InvalidParameterError):
    """An input that would make the package allocate more memory than its limit
    (:func:`delta_pin.validation.max_bytes`): checked before anything is allocated.

    Attributes:
        name, value, valid: as for :class:`InvalidParameterError`.
        count: how many samples (or items) the input asks for.
        nbytes: the memory that would take [bytes] (an estimate).
        limit: the limit [bytes].
    """

    def __init__(
        self, name: str, value: Any, count: float, nbytes: float, limit: int, detail: str = ""
    ) -> None:
        self.count = count
        self.nbytes = float(nbytes)
        self.limit = limit
        context = f"{detail}, it " if detail else ""
        need = (
            f"needs {count:.3g} samples, about {_bytes(nbytes)} of memory"
            if np.isfinite(nbytes)
            else "needs more samples than can be counted"
        )
        super().__init__(
            name,
            value,
            f"{context}{need}, beyond the limit of {_bytes(limit)} (raise it with the "
            "environment variable DELTA_PIN_MAX_BYTES, or the max_bytes keyword)",
        )


class InfeasibleTimingError(InvalidParameterError):
    """A path no timing can follow within the motors' limits (:mod:`delta_pin.timing`):
    the torque limits are too low for it (the motors cannot even hold the platform
    somewhere on it), or the planner found no feasible velocity.

    Attributes:
        name: the limit (``"torque_limit_N_m"``).
        value: the limits as given [N m] (per motor).
        valid: what would be accepted.
        segment: the 0-based index of the cycle's segment that fails.
        needed: the least torque limit [N m] that holds the platform along that segment
            (``nan`` when it is not the holding torque that fails).
    """

    def __init__(self, value: Any, segment: int, needed: float, reason: str) -> None:
        self.segment = int(segment)
        self.needed = float(needed)
        super().__init__(
            "torque_limit_N_m",
            value,
            f"too low for the path: segments[{segment}] {reason}",
        )


class UnreachablePoseError(DeltaError, ValueError):
    """A platform position no chain configuration reaches.

    Attributes:
        point: the platform position [m] (shape (3,)).
        chain: the first chain (1, 2 or 3) that cannot reach it.
        index: index of the point in a batch (``None`` for a single point).
    """

    def __init__(self, point: Any, chain: int, index: int | None = None, detail: str = "") -> None:
        self.point = np.asarray(point, dtype=float)
        self.chain = chain
        self.index = index
        where = "" if index is None else f" (batch index {index})"
        extra = f": {detail}" if detail else ""
        super().__init__(
            f"platform position {np.array2string(self.point, precision=6)} m{where} is out of "
            f"reach of chain {chain}{extra}"
        )


class SingularityError(DeltaError, ArithmeticError):
    """A configuration at (or numerically at) a kinematic singularity.

    Attributes:
        q: the actuated angles [rad] (shape (3,)).
        kind: ``"serial"`` (an arm aligned with its forearm: workspace boundary)
            or ``"parallel"`` (the forearm directions are linearly dependent).
        measure: the value of the singularity measure that failed.
        index: index in a batch, or ``None``.
    """

    def __init__(self, q: Any, kind: str, measure: float, index: int | None = None) -> None:
        self.q = np.asarray(q, dtype=float)
        self.kind = kind
        self.measure = float(measure)
        self.index = index
        where = "" if index is None else f" (batch index {index})"
        super().__init__(
            f"{kind} singularity at q={np.array2string(self.q, precision=6)} rad{where} "
            f"(measure {self.measure:.3e})"
        )


class AssemblyError(DeltaError, ValueError):
    """Actuated angles for which the three forearms cannot meet at one platform.

    Attributes:
        q: the actuated angles [rad] (shape (3,)).
        index: index in a batch, or ``None``.
    """

    def __init__(self, q: Any, detail: str, index: int | None = None) -> None:
        self.q = np.asarray(q, dtype=float)
        self.index = index
        where = "" if index is None else f" (batch index {index})"
        super().__init__(
            f"actuated angles q={np.array2string(self.q, precision=6)} rad{where} do not "
            f"assemble: {detail}"
        )


class ModelFileError(DeltaError, OSError):
    """A model file (URDF, YAML, SRDF, MJCF) is missing or cannot be read.

    Attributes:
        path: the file.
        reason: what went wrong.
    """

    def __init__(self, path: Any, reason: str) -> None:
        self.path = path
        self.reason = reason
        super().__init__(f"{path}: {reason}")


class OutputFolderError(InvalidParameterError):
    """A results folder that delta-pin will not write: replacing it would delete what the
    package did not write for that job (checked before any work, and again before the swap).

    Attributes:
        name: ``"out_dir"``.
        value: the path as given.
        reason: what is in the way.
        valid: what would be accepted.
    """

    def __init__(self, path: Any, reason: str, valid: str) -> None:
        self.name = "out_dir"
        self.value = path
        self.reason = reason
        self.valid = valid
        ValueError.__init__(self, f"refused results folder {str(path)!r}: {reason}; valid: {valid}")


class DeltaWarning(UserWarning):
    """Root of the warnings of delta-pin (filter them with this category). Every one
    pickles whole, as a :class:`DeltaError` does."""

    def __reduce__(self) -> tuple[Any, ...]:
        return _rebuild_warning, (type(self), self.args, dict(self.__dict__))


def _rebuild_warning(
    cls: type[DeltaWarning], args: tuple[Any, ...], state: dict[str, Any]
) -> DeltaWarning:
    warning = cls.__new__(cls)
    UserWarning.__init__(warning, *args)
    warning.__dict__.update(state)
    return warning


class OpenLoopWarning(DeltaWarning):
    """A run is exported (a run file, an HTML animation) with configurations off the closed
    loops beyond :data:`~delta_pin.sim.runfile.CLOSURE_TOLERANCE`: its drawing shows rods
    apart from the platform.

    Attributes:
        residual: the largest closure position residual [m].
        tolerance: the tolerance it exceeded [m].
        index: the configuration's index (its time is in the message).
    """

    def __init__(self, residual: float, tolerance: float, index: int, time: float, what: str):
        self.residual = float(residual)
        self.tolerance = float(tolerance)
        self.index = int(index)
        super().__init__(
            f"{what}: configuration {index} (t={time:.6g} s) is {residual:.3g} m off the closed "
            f"loops (tolerance {tolerance:.1g} m): its rods are drawn apart from the platform"
        )


class ClosureViolationError(DeltaError, ValueError):
    """A state is off the closure manifold.

    Attributes:
        residual: the largest closure position residual [m].
        tolerance: the tolerance it exceeded [m].
    """

    def __init__(self, residual: float, tolerance: float, what: str = "configuration") -> None:
        self.residual = float(residual)
        self.tolerance = float(tolerance)
        super().__init__(
            f"{what} is off the closure manifold: residual {self.residual:.3e} "
            f"> tolerance {self.tolerance:.3e}"
        )


class SimulationDivergedError(DeltaError, RuntimeError):
    """A simulation left the valid state space (NaN, closure blow-up, ...).

    The trajectory computed so far is kept in ``partial``.

    Attributes:
        time: simulated time [s] at which divergence was detected.
        q, v: the state at that time.
        reason: what was detected.
        partial: the result recorded up to that time (or ``None``).
    """

    def __init__(
        self, time: float, q: Any, v: Any, reason: str, partial: Any | None = None
    ) -> None:
        self.time = float(time)
        self.q = np.asarray(q, dtype=float).copy()
        self.v = np.asarray(v, dtype=float).copy()
        self.reason = reason
        self.partial = partial
        super().__init__(f"simulation diverged at t={self.time:.6f} s: {reason}")


class JointLimitError(SimulationDivergedError):
    """A run took a motor angle out of the arms' range [q_min, q_max] (plants built with
    ``joint_range="error"``, the default; docs/model.md, "Modelling choices").

    Attributes (besides :class:`SimulationDivergedError`'s):
        joint: index (0, 1, 2) of the first motor out of range.
        angle: its angle [rad].
        bounds: (q_min, q_max) [rad].
    """

    def __init__(
        self, time: float, q: Any, v: Any, joint: int, angle: float, bounds: tuple[float, float]
    ) -> None:
        self.joint = int(joint)
        self.angle = float(angle)
        self.bounds = (float(bounds[0]), float(bounds[1]))
        super().__init__(
            time,
            q,
            v,
            f"motor {self.joint + 1} at {self.angle:.6f} rad left the range "
            f"[{self.bounds[0]:.6f}, {self.bounds[1]:.6f}] rad",
        )


class TrajectoryError(DeltaError, ValueError):
    """A trajectory description is invalid (file, fields, durations)."""


class WorkspaceViolationError(TrajectoryError):
    """A trajectory leaves the workspace (with its margin).

    Attributes:
        time: first offending time [s].
        point: the platform position there [m].
        reason: what failed (unreachable chain, joint margin, ...).
    """

    def __init__(self, time: float, point: Any, reason: str) -> None:
        self.time = float(time)
        self.point = np.asarray(point, dtype=float)
        self.reason = reason
        super().__init__(
            f"trajectory leaves the workspace at t={self.time:.4f} s, "
            f"X={np.array2string(self.point, precision=5)} m: {reason}"
        )


class CycleFormatError(TrajectoryError):
    """A cycle description (file, dictionary or constructor argument) is invalid.

    Attributes:
        reason: what is wrong.
        path: the file, or ``None`` for a cycle built in code.
        segment: the 0-based index of the offending segment, or ``None`` for a
            top-level field (``start``, ``segments``, ...) or the file itself.
        field: the offending field (``"duration"``, ``"to"``, ...), or ``None``.
    """

    def __init__(
        self,
        reason: str,
        *,
        path: str | Path | None = None,
        segment: int | None = None,
        field: str | None = None,
    ) -> None:
        self.reason = reason
        self.path = None if path is None else str(path)
        self.segment = segment
        self.field = field
        where = []
        if self.path is not None:
            where.append(self.path)
        loc = "" if segment is None else f"segments[{segment}]"
        if field is not None:
            label = field if field.isidentifier() else shown(field)  # a key of a file: any text
            loc = f"{loc}.{label}" if loc else label
        if loc:
            where.append(loc)
        prefix = ": ".join(where)
        super().__init__(f"{prefix}: {reason}" if prefix else reason)

    def located(self, path: str | Path | None, segment: int | None = None) -> CycleFormatError:
        """The same error, placed in ``path`` (and at ``segment`` when it had none)."""
        seg = self.segment if self.segment is not None else segment
        return CycleFormatError(self.reason, path=path, segment=seg, field=self.field)


class DefaultCycleError(WorkspaceViolationError):
    """The default cycle, scaled to a robot (:func:`~delta_pin.trajectory.default_cycle`),
    leaves that robot's workspace; the message names the robot's geometry and joint range.

    Attributes:
        time, point, reason: as for :class:`WorkspaceViolationError` ([s], [m]).
        params: the robot (a :class:`~delta_pin.robot.parameters.DeltaParameters`).
        scale: the factor s the paper's positions were multiplied by (dimensionless).
    """

    def __init__(self, time: float, point: Any, reason: str, params: Any, scale: float) -> None:
        super().__init__(time, point, reason)
        self.params = params
        self.scale = float(scale)
        lengths = ", ".join(f"{k}={getattr(params, k):g}" for k in ("L", "l", "Rb", "Rp"))
        lo, hi = (math.degrees(getattr(params, k)) for k in ("q_min", "q_max"))
        self.args = (
            f"the default cycle does not fit the robot {lengths} m, joints in "
            f"[{lo:g}, {hi:g}] deg (positions scaled by s={self.scale:.6g}): {self.args[0]}; "
            "give it a cycle of its own (load_cycle, --trajectory FILE)",
        )


class ControllerConfigError(InvalidValueError):
    """A controller parameter is invalid (``name``, ``value``, ``valid`` as for
    :class:`InvalidValueError`)."""

    what = "controller parameter "


class ViewerError(DeltaError, RuntimeError):
    """The Meshcat viewer could not start or talk to its server."""


class RunFileError(InvalidInputError):
    """A saved run (``.npz``) is missing, unreadable, or lacks a valid array.

    Attributes:
        path: the file.
        key: the offending array (``None`` when the file itself is the problem).
        name, value, valid: as for :class:`~delta_pin.errors.InvalidInputError`.
    """

    def __init__(self, path: Any, key: str | None, reason: str) -> None:
        self.path = Path(path)
        self.key = key
        self.name = key or "path"
        self.value = str(path)
        self.valid = reason
        where = f" (array '{key}')" if key else ""
        DeltaError.__init__(self, f"{self.path}{where}: {reason}")


class OptionalDependencyError(DeltaError, ImportError):
    """An optional dependency is missing.

    Attributes:
        package: the missing distribution.
        hint: the command that installs it.
    """

    def __init__(self, package: str, feature: str, hint: str | None = None) -> None:
        self.package = package
        self.hint = hint or f"pip install {package}"
        super().__init__(f"{feature} needs the package '{package}': {self.hint}")


class IncompatibleEnvironmentError(DeltaError, ImportError):
    """The environment holds a dependency delta-pin cannot work with (raised when delta_pin
    is imported: :mod:`delta_pin.environment`).

    Attributes:
        package: the distribution (``"pin"``).
        version: its installed version.
        valid: the versions delta-pin supports (``">=4.0"``).
    """

    def __init__(self, package: str, version: str, valid: str, message: str) -> None:
        self.package = package
        self.version = version
        self.valid = valid
        super().__init__(message)


class IncompatibleEnvironmentWarning(DeltaWarning):
    """A neighbour tool installed beside delta-pin is known to break with this environment's
    pin (:data:`delta_pin.environment.KNOWN_BAD`); delta-pin itself works.

    Attributes:
        tool: the tool's distribution name.
        version: its installed version.
    """

    def __init__(self, tool: str, version: str, message: str) -> None:
        self.tool = tool
        self.version = version
        super().__init__(message)


class SweepSpecError(DeltaError, ValueError):
    """A sweep specification is refused before any case runs.

    Attributes:
        where: the offending entry (``"grid.kp"``, ``"case 17: model_error.m_a"``, ...).
        reason: what is wrong and what is valid.
        n_cases: the number of cases the spec describes (``None`` when it cannot be counted).
        source: the spec file (``None`` for a spec given as a mapping).
    """

    def __init__(
        self, where: str, reason: str, n_cases: int | None = None, source: Any = None
    ) -> None:
        self.where = where
        self.reason = reason
        self.n_cases = n_cases
        self.source = None if source is None else Path(source)
        head = f"sweep spec {self.source}" if self.source is not None else "sweep spec"
        count = "" if n_cases is None else f" (the spec describes {n_cases} cases)"
        super().__init__(f"{head}: {where}: {reason}{count}")


class SweepEngineError(DeltaError, RuntimeError):
    """A sweep's engine or folder cannot go on: the Dask scheduler is unreachable, another
    driver holds the output folder, ... (the finished cases stay recorded)."""


class SweepWriteError(SweepEngineError):
    """A sweep cannot write into its folder (the disk is full, over quota, read-only, ...):
    it stops, with every case recorded before kept and the case whose file could not be
    written left unfinished, so the same command run again into the same folder (once
    there is space) resumes and runs that case again. A failed write is the folder's
    failure, never the case's result: it is not written as the case's error row.

    Attributes:
        path: the file that could not be written (a run file, ``rows.jsonl``, ...).
        errno: the operating system's error number (``errno.ENOSPC`` for a full disk), or
            ``None`` when none was given.
        reason: the operating system's words (``"No space left on device"``).
        case_id: the case left unfinished (``None`` when the file is not a case's).
    """

    def __init__(
        self,
        path: Any,
        errno: int | None,
        reason: str,
        case_id: str | None = None,
        folder: Any = None,
    ) -> None:
        self.path = Path(path)
        self.errno = errno
        self.reason = reason
        self.case_id = case_id
        full = errno in _FULL
        disk = f"; the disk holding {_mount(self.path)} is full" if full else ""
        which = "" if case_id is None else f"; case {case_id} is left unfinished"
        again = "run the sweep again" + ("" if folder is None else f" into {folder}")
        fix = "free space, then " if full else "once it can be written, "
        super().__init__(
            f"cannot write {self.path}: {reason}{disk}{which}; the sweep stopped, keeping "
            f"the cases it recorded: {fix}{again} to resume"
        )


#: The error numbers of a full disk (EDQUOT: over quota; not on every OS).
_FULL = frozenset({errno_codes.ENOSPC, getattr(errno_codes, "EDQUOT", errno_codes.ENOSPC)})


def _mount(path: Path) -> Path:
    """The mount point of the file system that holds (or would hold) ``path``."""
    here = path
    while not here.exists() and here != here.parent:
        here = here.parent
    try:
        while not os.path.ismount(here) and here != here.parent:
            here = here.parent
    except OSError:  # pragma: no cover - an unreadable parent: name the path itself
        return path
    return here


class SweepFolderError(DeltaError, ValueError):
    """A sweep's results folder that delta-pin will not resume, read or write: not a sweep
    folder, a folder of another plan, or a file in it that is not what the package wrote
    (checked before anything runs; nothing in the folder is changed).

    Attributes:
        folder: the folder.
        file: the offending file in it (``"rows.jsonl"``, ``"manifest.json"``), or ``None``
            when the folder itself is the problem.
        line: the 1-based line of ``file`` (``None`` for the whole file).
        reason: what is wrong and what is valid.
    """

    def __init__(
        self, folder: Any, reason: str, file: str | None = None, line: int | None = None
    ) -> None:
        self.folder = Path(folder)
        self.file = file
        self.line = line
        self.reason = reason
        where = "" if file is None else f": {file}" + ("" if line is None else f" line {line}")
        super().__init__(f"sweep folder {self.folder}{where}: {reason}")


#: The most characters :func:`shown` gives a value (an error message stays one short line).
SHOWN_MAX = 200
_REPR = reprlib.Repr()
_REPR.maxlevel = 3
_REPR.maxlist = _REPR.maxtuple = _REPR.maxdict = _REPR.maxset = 6
_REPR.maxstring = _REPR.maxother = 60


def shown(value: Any) -> str:
    """``value`` as an error message prints it: short, whatever it is (a ragged or deeply
    nested list, a huge array, an object whose ``repr`` fails)."""
    try:
        if isinstance(value, np.ndarray) and value.dtype != object:
            text = " ".join(np.array2string(value, threshold=12).split())
        else:
            text = " ".join(_REPR.repr(value).split())
    except Exception:  # a user's object with a broken __repr__: still say what it is
        return f"<{type(value).__name__}>"
    return text if len(text) <= SHOWN_MAX else text[: SHOWN_MAX - 3] + "..."


def _bytes(n: float) -> str:
    """A size in bytes for people: ``1.5 GB``."""
    units = (("EB", 1e18), ("PB", 1e15), ("TB", 1e12), ("GB", 1e9), ("MB", 1e6), ("kB", 1e3))
    for unit, scale in units:
        if n >= scale:
            return f"{n / scale:.3g} {unit}"
    return f"{n:.0f} bytes"
