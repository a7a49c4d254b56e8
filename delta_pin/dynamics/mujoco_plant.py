"""The Delta simulated by MuJoCo, on the MJCF of :mod:`delta_pin.mjcf`.

:class:`MujocoPlant` is a thin, typed wrapper with the interface of the Pinocchio
plant (:class:`~delta_pin.dynamics.full_plant.FullPlant`, the ``Plant`` protocol):
``reset(q_act)``, ``step(tau)``, ``actuated_position()``, ``actuated_velocity()``,
``measure()``, ``platform_position()``, ``set_payload()``, ``time``, ``dt``. It is the
second opinion of the benchmarks: the same robot through another simulator (soft
constraints, its own integrators).

MuJoCo is optional (``pip install 'delta-pin[mujoco]'``); it is imported when a
plant is built, and its absence raises
:class:`~delta_pin.errors.OptionalDependencyError`.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike

from ..errors import (
    ClosureViolationError,
    InvalidParameterError,
    ModelFileError,
    OptionalDependencyError,
    SimulationDivergedError,
)
from ..robot.files import model_files
from ..robot.mjcf import DEFAULT_SOLIMP, DEFAULT_SOLREF, DEFAULT_TIMESTEP, mjcf_string
from ..robot.model import DeltaModel
from ..robot.naming import NAMES
from ..robot.parameters import DeltaParameters
from ..typing import Array
from ..validation import choice, numbers, positive, real
from .base import JOINT_RANGES, JointRange, check_payload, check_range, check_torque

if TYPE_CHECKING:
    from .payload import Payload

__all__ = ["MujocoPlant", "INTEGRATORS", "import_mujoco", "full_mass_matrix"]


#: Integrator names accepted by :class:`MujocoPlant` (case-insensitive) -> mjtIntegrator.
INTEGRATORS = {
    "euler": "mjINT_EULER",
    "rk4": "mjINT_RK4",
    "implicit": "mjINT_IMPLICIT",
    "implicitfast": "mjINT_IMPLICITFAST",
}

#: MuJoCo warnings after which its state is not the robot's any more (it resets
#: the data on a bad acceleration).
_FATAL_WARNINGS = ("mjWARN_BADQACC", "mjWARN_BADQPOS", "mjWARN_BADQVEL", "mjWARN_BADCTRL")

#: Largest closure residual [m] accepted right after :meth:`MujocoPlant.reset`.
RESET_TOLERANCE = 1e-9


def import_mujoco() -> Any:
    """The ``mujoco`` module, or :class:`OptionalDependencyError` with an install hint."""
    try:
        import mujoco
    except ImportError as exc:
        raise OptionalDependencyError(
            "mujoco", "the MuJoCo plant", "pip install 'delta-pin[mujoco]'"
        ) from exc
    return mujoco


def full_mass_matrix(model: Any, data: Any) -> Array:
    """MuJoCo's dense joint-space mass matrix (nv, nv) [SI] after ``mj_forward``.

    ``mj_fullM`` takes ``(m, dst, qM)`` up to MuJoCo 3 and ``(m, d, dst)`` from
    MuJoCo 4 on (``d.qM`` is gone there); the version decides which.
    """
    from packaging.version import Version

    mujoco = import_mujoco()
    dense = np.zeros((model.nv, model.nv))
    if Version(mujoco.__version__) >= Version("4"):
        mujoco.mj_fullM(model, data, dense)
    else:  # pragma: no cover - exercised only where MuJoCo 3 is installed
        mujoco.mj_fullM(model, dense, data.qM)
    return dense


class MujocoPlant:
    """The Delta in MuJoCo, driven by motor torques.

    Args:
        path: an MJCF file written by :func:`delta_pin.mjcf.write_mjcf` (default: the
            shipped ``delta.xml``, or the MJCF generated for ``params`` when they are
            not the paper's).
        dt: integration step [s] (> 0), overrides the file's.
        integrator: ``"RK4"`` (default), ``"Euler"``, ``"implicit"`` or ``"implicitfast"``.
        solref: the closures' (time constant [s], damping ratio), or the direct form
            (-stiffness [1/s^2], -damping [1/s]); overrides the file's.
        solimp: the closures' impedance (dmin, dmax, width [m], midpoint, power).
        params: the robot the file describes (default: the paper's); used to assemble
            closed configurations in :meth:`reset`.
        joint_range: ``"error"`` (default): :class:`~delta_pin.errors.JointLimitError` at
            the first step that takes a motor angle out of [q_min, q_max] (the file's motor
            limits never act before); ``"free"``: every joint limit of the file switched off.

    Raises:
        OptionalDependencyError: MuJoCo is not installed.
        ModelFileError: the file is missing, MuJoCo refuses it, or its joints are not
            the Delta's.
        InvalidParameterError: a bad ``dt``, ``integrator``, ``solref`` or ``solimp``.
    """

    def __init__(
        self,
        path: str | Path | None = None,
        dt: float = DEFAULT_TIMESTEP,
        integrator: str = "RK4",
        solref: Sequence[float] = DEFAULT_SOLREF,
        solimp: Sequence[float] = DEFAULT_SOLIMP,
        params: DeltaParameters | None = None,
        joint_range: JointRange = "error",
    ) -> None:
        mj = import_mujoco()
        self.joint_range: JointRange = choice("joint_range", joint_range, JOINT_RANGES)
        self._broken: SimulationDivergedError | None = None
        self._mj = mj
        self.params = DeltaParameters.paper() if params is None else params
        dt = positive("dt", dt, "s")
        key = str(integrator).lower()
        if key not in INTEGRATORS:
            raise InvalidParameterError("integrator", integrator, f"one of {sorted(INTEGRATORS)}")
        ref = numbers("solref", solref, 2)
        imp = numbers("solimp", solimp, 5)
        if not (0.0 < imp[0] < 1.0 and 0.0 < imp[1] < 1.0 and imp[2] >= 0.0):
            raise InvalidParameterError(
                "solimp", solimp, "five finite numbers with dmin, dmax in (0, 1), width >= 0"
            )

        try:
            if path is None and self.params != DeltaParameters.paper():
                self.path: Path | None = None
                self.mj_model = mj.MjModel.from_xml_string(mjcf_string(self.params))
            else:
                self.path = Path(model_files()["mjcf"] if path is None else path)
                if not self.path.is_file():
                    raise ModelFileError(self.path, "no such file")
                self.mj_model = mj.MjModel.from_xml_path(str(self.path))
        except ValueError as exc:
            raise ModelFileError(self.path or "<mjcf>", f"MuJoCo cannot load it: {exc}") from exc
        m = self.mj_model
        m.opt.timestep = float(dt)
        m.opt.integrator = getattr(mj.mjtIntegrator, INTEGRATORS[key])
        m.eq_solref[:] = ref
        m.eq_solimp[:] = imp
        self.mj_data = mj.MjData(m)
        self.delta = DeltaModel.load(self.params)

        where = self.path or "<mjcf>"
        self._qpos: dict[str, int] = {}
        self._dof: dict[str, int] = {}
        for name in self.delta.joint_values(np.zeros(self.delta.model.nq)):
            jid = mj.mj_name2id(m, mj.mjtObj.mjOBJ_JOINT, name)
            if jid < 0:
                raise ModelFileError(where, f"no joint '{name}' (not a Delta of delta-pin?)")
            if int(m.jnt_type[jid]) not in (
                int(mj.mjtJoint.mjJNT_HINGE),
                int(mj.mjtJoint.mjJNT_SLIDE),
            ):
                raise ModelFileError(where, f"joint '{name}' is not a hinge or a slide")
            self._qpos[name] = int(m.jnt_qposadr[jid])
            self._dof[name] = int(m.jnt_dofadr[jid])
        if m.nq != len(self._qpos) or m.nv != len(self._dof):
            raise ModelFileError(where, f"nq={m.nq}, nv={m.nv}; expected {len(self._qpos)}")
        # Permutations: MuJoCo index of each DeltaModel coordinate.
        order = list(self._qpos)
        self._to_mj_q = np.array([self._qpos[n] for n in order])
        self._to_mj_v = np.array([self._dof[n] for n in order])
        self._from_delta = np.array([self.delta.q_index(n) for n in order])
        self._motor_q = np.array([self._qpos[n] for n in self.delta.motor_joints])
        self._motor_v = np.array([self._dof[n] for n in self.delta.motor_joints])
        self._bounds = (self.params.q_min, self.params.q_max)
        if joint_range == "free":  # no joint limit at all, as the Pinocchio plants (docs/model.md)
            m.jnt_limited[:] = 0
        self._platform = int(mj.mj_name2id(m, mj.mjtObj.mjOBJ_BODY, NAMES.platform))
        if self._platform < 0:
            raise ModelFileError(where, f"no body '{NAMES.platform}'")
        self._platform_inertial = (
            float(m.body_mass[self._platform]),
            m.body_ipos[self._platform].copy(),
            m.body_iquat[self._platform].copy(),
            m.body_inertia[self._platform].copy(),
        )
        self.payload: Payload | None = None
        self._warnings_seen = self._warning_counts()
        members = self._mj.mjtWarning.__members__
        # only the fatal counters are read each step (reading all of them cost ~11 us)
        self._fatal = [(name, int(members[name])) for name in _FATAL_WARNINGS]
        self.reset(np.zeros(3))

    # ------------------------------------------------------------------ state

    @property
    def time(self) -> float:
        """Simulated time [s] since the last :meth:`reset`."""
        return float(self.mj_data.time)

    @property
    def dt(self) -> float:
        """Integration step [s]."""
        return float(self.mj_model.opt.timestep)

    @property
    def q(self) -> Array:
        """Full configuration in :class:`~delta_pin.model.DeltaModel`'s order (21,) [m, rad]."""
        self._live()
        out = np.empty(len(self._to_mj_q))
        out[self._from_delta] = self.mj_data.qpos[self._to_mj_q]
        return out

    @property
    def v(self) -> Array:
        """Full velocity in :class:`~delta_pin.model.DeltaModel`'s order (21,) [m/s, rad/s]."""
        self._live()
        out = np.empty(len(self._to_mj_v))
        out[self._from_delta] = self.mj_data.qvel[self._to_mj_v]
        return out

    def actuated_position(self) -> Array:
        """The motor angles q_act (3,) [rad]."""
        self._live()
        q_act: Array = self.mj_data.qpos[self._motor_q].copy()  # mujoco is untyped
        return q_act

    def actuated_velocity(self) -> Array:
        """The motor velocities dq_act (3,) [rad/s]."""
        self._live()
        dq_act: Array = self.mj_data.qvel[self._motor_v].copy()  # mujoco is untyped
        return dq_act

    def measure(self) -> tuple[Array, Array]:
        """(motor angles [rad], motor velocities [rad/s]) as ideal encoders report them."""
        return self.actuated_position(), self.actuated_velocity()

    def platform_position(self) -> Array:
        """The platform centre in the base frame (3,) [m]."""
        self._live()
        x: Array = self.mj_data.xpos[self._platform].copy()  # mujoco is untyped
        return x

    def closure_residual(self) -> Array:
        """Position residuals of the six ``connect`` s (6, 3) [m]: body1's anchor minus
        body2's, from the body poses of the last step."""
        self._live()
        m, d = self.mj_model, self.mj_data
        out = np.empty((m.neq, 3))
        for k in range(m.neq):
            b1, b2 = m.eq_obj1id[k], m.eq_obj2id[k]
            p1 = d.xpos[b1] + d.xmat[b1].reshape(3, 3) @ m.eq_data[k, 0:3]
            p2 = d.xpos[b2] + d.xmat[b2].reshape(3, 3) @ m.eq_data[k, 3:6]
            out[k] = p1 - p2
        return out

    def warnings(self) -> dict[str, int]:
        """MuJoCo's warning counters that are non-zero, by name (``mjWARN_*``)."""
        return {k: v for k, v in self._warning_counts().items() if v}

    def _warning_counts(self) -> dict[str, int]:
        members = self._mj.mjtWarning.__members__
        return {
            name: int(self.mj_data.warning[int(w)].number)
            for name, w in members.items()
            if name != "mjNWARNING"
        }

    def closure_baumgarte(self) -> tuple[float, float]:
        """(Kp [1/s^2], Kd [1/s]): the Baumgarte gains with which Pinocchio's closures
        follow the same error dynamics as MuJoCo's (for the first ``connect``).

        MuJoCo asks a constraint for the reference acceleration
        a_ref = -b de/dt - k d e and reaches a = (1 - d) a_0 + d a_ref, d the impedance,
        so the closure error e obeys e'' = -(d b) e' - (d^2 k) e as d -> 1. With
        solref = (tc, zeta) (tc at least 2 timesteps when MuJoCo's ``refsafe`` is on):
        b = 2 / (dmax tc), k = 1 / (dmax tc zeta)^2; with the direct form
        (-stiffness, -damping): b = damping / dmax, k = stiffness / dmax^2.
        """
        m = self.mj_model
        ref = m.eq_solref[0]
        imp = m.eq_solimp[0]
        dmax = float(imp[1])
        d = float(imp[0]) if imp[0] == imp[1] else dmax  # impedance at the (tiny) violation
        if ref[0] > 0.0:
            tc = float(ref[0])
            refsafe = not (m.opt.disableflags & int(self._mj.mjtDisableBit.mjDSBL_REFSAFE))
            if refsafe:
                tc = max(tc, 2.0 * m.opt.timestep)
            b = 2.0 / (dmax * tc)
            k = 1.0 / (dmax * tc * float(ref[1])) ** 2
        else:
            b = -float(ref[1]) / dmax
            k = -float(ref[0]) / dmax**2
        return d * d * k, d * b

    def set_payload(self, payload: Payload | None) -> None:
        """Fix a rigid payload (:class:`~delta_pin.dynamics.payload.Payload`: mass [kg], centre of
        mass [m] in the platform frame, inertia [kg m^2]) to the platform; ``None``
        removes it. Takes effect at the next step."""
        import pinocchio as pin

        check_payload(payload)
        mj, m = self._mj, self.mj_model
        mass, ipos, iquat, diag = self._platform_inertial
        rot = np.empty(9)
        mj.mju_quat2Mat(rot, iquat)
        r = rot.reshape(3, 3)
        total = pin.Inertia(mass, ipos, r @ np.diag(diag) @ r.T)
        if payload is not None and payload.mass > 0.0:
            total = total + payload.pin_inertia()
        moments, axes = np.linalg.eigh(0.5 * (total.inertia + total.inertia.T))
        if np.linalg.det(axes) < 0.0:
            axes[:, 0] = -axes[:, 0]
        quat = np.empty(4)
        mj.mju_mat2Quat(quat, np.ascontiguousarray(axes).reshape(9))
        b = self._platform
        m.body_mass[b] = total.mass
        m.body_ipos[b] = total.lever
        m.body_iquat[b] = quat
        m.body_inertia[b] = moments
        mj.mj_setConst(m, mj.MjData(m))  # the constraint regularisation uses the inertias
        self.payload = payload

    # ------------------------------------------------------------------ motion

    def reset(self, q_act: ArrayLike, dq_act: ArrayLike | None = None, time: float = 0.0) -> None:
        """Restart at ``time`` [s] in the closed configuration of motor angles q_act [rad]
        (from :meth:`DeltaModel.assemble`, set joint by joint by name), at rest or with
        motor velocities dq_act [rad/s] (the passive joints follow on the closures).

        Raises:
            InvalidInputError: q_act or dq_act is not three finite numbers.
            InvalidParameterError: time is not a finite number.
            AssemblyError: q_act does not assemble.
            ClosureViolationError: the file is not the robot of ``params``.
        """
        start = real("time", time, "s")
        mj, m, d = self._mj, self.mj_model, self.mj_data
        q = self.delta.assemble(q_act)
        v = np.zeros(self.delta.model.nv)
        if dq_act is not None:
            v = self.delta.assemble_velocity(q, dq_act)
        self._broken = None
        mj.mj_resetData(m, d)
        d.qpos[self._to_mj_q] = q[self._from_delta]
        d.qvel[self._to_mj_v] = v[self._from_delta]
        d.time = start
        mj.mj_forward(m, d)
        self._warnings_seen = self._warning_counts()
        residual = float(np.abs(self.closure_residual()).max())
        if not residual <= RESET_TOLERANCE:
            raise ClosureViolationError(
                residual, RESET_TOLERANCE, "the MJCF's zero pose with these parameters"
            )

    def step(self, tau: ArrayLike) -> None:
        """Advance one step dt with motor torques tau (3,) [N m] held over the step.

        The torques are applied as generalised forces on the motor joints
        (``qfrc_applied``), whatever actuators the file has.

        Raises:
            InvalidInputError: tau is not three finite numbers.
            SimulationDivergedError: the state is not finite, or MuJoCo reported a bad
                acceleration or an unstable simulation (it would then silently reset).
        """
        self._live()
        t = check_torque(tau, self.time)
        d = self.mj_data
        d.qfrc_applied[self._motor_v] = t
        self._mj.mj_step(self.mj_model, d)
        warning = d.warning
        bad = [
            name
            for name, index in self._fatal
            if warning[index].number > self._warnings_seen.get(name, 0)
        ]
        if bad:
            self._warnings_seen = self._warning_counts()
        if bad or not (np.isfinite(d.qpos).all() and np.isfinite(d.qvel).all()):
            reason = f"MuJoCo warnings {bad}" if bad else "NaN or inf in the state"
            self._broken = SimulationDivergedError(d.time, d.qpos, d.qvel, reason)
            raise self._broken
        if self.joint_range == "error":
            lo, hi = self._bounds
            try:
                check_range(d.qpos[self._motor_q].tolist(), lo, hi, d.time, d.qpos, d.qvel)
            except SimulationDivergedError as exc:
                self._broken = exc
                raise

    def _live(self) -> None:
        """Raise the divergence again if the state is the one that diverged."""
        if self._broken is not None:
            raise self._broken
