"""The Delta in Pinocchio: the cut tree, its six ball-joint closures, and the moves between
the three actuated angles and a full closed configuration of the 21 tree joints."""

from __future__ import annotations

import math
import tempfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray

from ..errors import (
    ClosureViolationError,
    InvalidInputError,
    InvalidParameterError,
    ModelFileError,
    SingularityError,
)
from ..files import write_text_atomic
from ..typing import Array
from ..validation import choice, finite_result, flag, positive, vector
from . import closed_loop as cl
from . import kinematics as kin
from .bodies import rod_hang_angle
from .closures import closures_yaml, frame_id
from .files import model_files
from .mass_model import MASS_MODELS, MassModel
from .naming import CHAINS, NAMES, PLATFORM_JOINTS
from .parameters import DeltaParameters, as_params
from .reading import PinocchioDescription, read_description, read_srdf, tree_description
from .srdf import disabled_collision_pairs, named_poses, srdf_string
from .urdf import urdf_string
from .wrench import InverseDynamics, payload_inertia, platform_wrench

__all__ = ["DeltaModel", "MassModel", "MASS_MODELS", "generate_description", "named_poses"]

_COS_AZ = tuple(math.cos(a) for a in kin.AZIMUTHS)
_SIN_AZ = tuple(math.sin(a) for a in kin.AZIMUTHS)


@dataclass
class _Closure:
    rod_frame: int
    ball_frame: int


@dataclass
class DeltaModel:
    """The Delta in Pinocchio: model, geometry, closures and closed configurations.

    Build it with :meth:`load` or :meth:`from_files`. ``model``: the cut tree (nq = nv = 21)
    with armature I_act on the motors and, read from an SRDF, ``referenceConfigurations``
    and the rotor parameters; ``visual_model``, ``collision_model`` (without the SRDF's
    ignored pairs); ``constraint_models``: six CONTACT_3D closures (LOCAL); ``motor_q`` /
    ``motor_v``: the motors' indices in q and v; ``mass_model``: ``"distributed"`` or
    ``"lumped"``.
    """

    params: DeltaParameters
    model: pin.Model
    visual_model: pin.GeometryModel
    collision_model: pin.GeometryModel
    constraint_models: pin.StdVec_RigidConstraintModel
    motor_joints: tuple[str, ...]
    mass_model: str = "distributed"
    closure_pairs: tuple[tuple[str, str], ...] = ()
    data: pin.Data = field(init=False, repr=False)
    motor_q: NDArray[np.intp] = field(init=False, repr=False)
    motor_v: NDArray[np.intp] = field(init=False, repr=False)
    passive_v: NDArray[np.intp] = field(init=False, repr=False)
    platform_joint: int = field(init=False, repr=False)
    platform_frame: int = field(init=False, repr=False)
    _closures: list[_Closure] = field(init=False, repr=False)
    _q_index: dict[str, int] = field(init=False, repr=False)
    _chain_index: list[tuple[int, ...]] = field(init=False, repr=False)
    _platform_index: tuple[int, ...] = field(init=False, repr=False)
    #: (q indices of the x, y, z slides, offset [m]) when X = offset + q[slides] exactly
    _slides: tuple[NDArray[np.intp], Array] | None = field(init=False, repr=False)
    _constraint_datas: pin.StdVec_RigidConstraintData = field(init=False, repr=False)

    def __post_init__(self) -> None:
        m = self.model
        self.data = m.createData()
        self._q_index = {m.names[j]: m.joints[j].idx_q for j in range(1, m.njoints)}
        missing = [j for j in self.motor_joints if not m.existJointName(j)]
        if missing:
            raise ModelFileError("name_mot", f"motor joints {missing} not in the model")
        _check_layout(m)
        if len(self.motor_joints) != 3 or len(self.closure_pairs) != len(NAMES.closures):
            raise ModelFileError(
                "closures",
                f"not the Delta's closures: {len(self.motor_joints)} motors and "
                f"{len(self.closure_pairs)} closures, expected 3 and {len(NAMES.closures)}",
            )
        if any(cm.type != pin.ContactType.CONTACT_3D for cm in self.constraint_models):
            raise ModelFileError("closures", "the Delta's closures are ball joints (type 3d)")
        self.motor_q = np.array([m.joints[m.getJointId(j)].idx_q for j in self.motor_joints])
        self.motor_v = np.array([m.joints[m.getJointId(j)].idx_v for j in self.motor_joints])
        self.passive_v = np.setdiff1d(np.arange(m.nv), self.motor_v)
        names = [
            (NAMES.motor(i), *(NAMES.elbow(i, s, k) for s in ("a", "b") for k in (1, 2)))
            for i in CHAINS
        ]
        self._chain_index = [tuple(self._q_index[n] for n in chain) for chain in names]
        self._platform_index = tuple(self._q_index[n] for n in PLATFORM_JOINTS[:3])
        self.platform_frame = m.getFrameId(NAMES.platform)
        self.platform_joint = m.frames[self.platform_frame].parentJoint
        self._slides = _slide_layout(m, self.platform_frame)
        self._constraint_datas = self.create_constraint_datas()
        self._closures = [_Closure(frame_id(m, a), frame_id(m, b)) for a, b in self.closure_pairs]

    # ------------------------------------------------------------------ loading

    @classmethod
    def load(
        cls,
        params: DeltaParameters | None = None,
        mass_model: MassModel = "distributed",
        *,
        geometry: bool = True,
    ) -> DeltaModel:
        """The Delta with ``params`` read from its URDF, closures YAML and SRDF: the shipped
        files for the paper's robot, else files generated once in a temporary folder
        (:func:`generate_description`), removed before the return.

        ``geometry=False``: the same ``model`` (tree, armature, gravity, mass model) and
        closures built in memory (:func:`~delta_pin.robot.reading.tree_description`), with
        empty visual and collision models and nothing of the SRDF."""
        p = as_params(params)
        choice("mass_model", mass_model, MASS_MODELS)
        if not flag("geometry", geometry):
            return cls._of(p, mass_model, tree_description(p, mass_model))
        if p == DeltaParameters.paper():
            files = model_files()
            return cls.from_files(files["urdf"], files["yaml"], p, mass_model, files["srdf"])
        with tempfile.TemporaryDirectory(prefix="delta-pin-") as tmp:
            return generate_description(Path(tmp), p, mass_model, durable=False)[1]

    @classmethod
    def from_files(
        cls,
        urdf: str | Path,
        closures: str | Path,
        params: DeltaParameters | None = None,
        mass_model: MassModel = "distributed",
        srdf: str | Path | None = None,
    ) -> DeltaModel:
        """A URDF and its closures YAML (and optionally the SRDF), read by
        :func:`~delta_pin.robot.reading.read_description`; ``params`` must be those the files
        were made from: a generated file's header records them (6 significant digits), and
        any that differ raise :class:`~delta_pin.errors.ModelFileError`, as does a URDF
        whose total mass is not the parameters'."""
        p = as_params(params)
        return cls._of(p, mass_model, read_description(urdf, closures, p, mass_model, srdf))

    @classmethod
    def _of(cls, p: DeltaParameters, mass_model: MassModel, d: PinocchioDescription) -> DeltaModel:
        return cls(
            params=p,
            model=d.model,
            visual_model=d.visual_model,
            collision_model=d.collision_model,
            constraint_models=d.constraint_models,
            motor_joints=d.motor_joints,
            mass_model=mass_model,
            closure_pairs=d.closure_pairs,
        )

    # --------------------------------------------------------------- structure

    def q_index(self, joint: str) -> int:
        """Index in q (and v) of a one-dof joint."""
        try:
            return self._q_index[joint]
        except (KeyError, TypeError) as exc:
            raise InvalidParameterError("joint", joint, f"one of {sorted(self._q_index)}") from exc

    def joint_values(self, q: ArrayLike) -> dict[str, float]:
        """{joint name: value [rad or m]} of a configuration (every joint is one-dof)."""
        qa = self._check_q(q)
        return {name: float(qa[i]) for name, i in self._q_index.items()}

    def create_constraint_datas(self) -> pin.StdVec_RigidConstraintData:
        """Fresh ``RigidConstraintData`` for :attr:`constraint_models`."""
        datas = pin.StdVec_RigidConstraintData()
        for cm in self.constraint_models:
            datas.append(cm.createData())
        return datas

    # ------------------------------------------------------------- assembly

    def assemble(self, q_act: ArrayLike, *, working_mode: bool = True) -> Array:
        """The full closed configuration (21,) for actuated angles q_act [rad], in the arms'
        range and the working mode (elbows out, platform below), else
        :class:`InvalidInputError`. Closed form; closure residual <= 1e-12 m.
        ``working_mode=False`` skips the elbows-out check (an inverse kinematics, most of the
        cost): the platform is still the one below, and the loop closed."""
        qa = vector("q_act", q_act, 3, "rad")
        p = self.params
        if not ((qa >= p.q_min - 1e-9) & (qa <= p.q_max + 1e-9)).all():
            raise InvalidInputError(
                "q_act", q_act, f"the arms' range is [{p.q_min:.6g}, {p.q_max:.6g}] rad"
            )
        x = kin.forward_kinematics_one(qa, p)
        if working_mode and np.abs(kin.inverse_kinematics(x, p) - qa).max() > 1e-8:
            raise InvalidInputError(
                "q_act", q_act, "these angles put an elbow on its inward branch (the IK "
                "of their platform position differs): not the robot's working mode",
            )  # fmt: skip
        return self._assemble(qa, x)

    def assemble_from_position(self, x: ArrayLike) -> Array:
        """The full closed configuration with the platform centre at X [m] (via IK)."""
        xa = vector("x", x, 3, "m")
        return self._assemble(kin.inverse_kinematics(xa, self.params), xa)

    def _assemble(self, qa: Array, x: Array) -> Array:
        """Each rod's universal joint points it along (P_i - A_i) / l; the platform joints
        hold X - X0 and the identity orientation."""
        p = self.params
        q = np.zeros(self.model.nq)
        beta = rod_hang_angle(p)
        x0, x1, x2 = float(x[0]), float(x[1]), float(x[2])
        for k, (motor, e1a, e2a, e1b, e2b) in enumerate(self._chain_index):
            c, s = _COS_AZ[k], _SIN_AZ[k]
            qk = float(qa[k])
            px, py = x0 * c + x1 * s, -x0 * s + x1 * c  # (P_i - A_i) / l in (u_i, v_i, z)
            dx = (px + p.Rp - p.Rb - p.L * math.cos(qk)) / p.l
            dy = py / p.l
            dz = (x2 + p.L * math.sin(qk)) / p.l
            q[motor] = qk
            q[e1a] = q[e1b] = math.atan2(-dx, -dz) - qk - beta
            q[e2a] = q[e2b] = math.asin(max(-1.0, min(1.0, dy)))
        px_, py_, pz_ = self._platform_index
        q[px_], q[py_], q[pz_] = x0, x1, x2 - p.home_height
        return q

    def assemble_velocity(self, q: ArrayLike, dq_act: ArrayLike) -> Array:
        """The full velocity (21,) with J_c v = 0 at q whose motor part is dq_act [rad/s]."""
        g = self.passive_velocity_map(q)
        dq = vector("dq_act", dq_act, 3, "rad/s")
        with np.errstate(over="ignore", invalid="ignore"):
            return finite_result(g @ dq, "dq_act", dq_act, "the full velocity")

    def passive_velocity_map(self, q: ArrayLike) -> Array:
        """G (21, 3) with v = G dq_act for the closed-loop velocities at q."""
        qf = self._check_q(q)
        jc = self.closure_jacobian(qf)
        g = np.zeros((self.model.nv, 3))
        g[self.motor_v] = np.eye(3)
        try:
            with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
                g[self.passive_v] = -np.linalg.solve(jc[:, self.passive_v], jc[:, self.motor_v])
        except np.linalg.LinAlgError as exc:
            raise SingularityError(self.actuated(qf), "parallel", 0.0) from exc
        if not np.isfinite(g).all():
            raise SingularityError(self.actuated(qf), "parallel", 0.0)
        return g

    def actuated(self, q: ArrayLike) -> Array:
        """The three actuated angles [rad] of a full configuration."""
        q_act: Array = self._check_q(q)[self.motor_q].copy()  # numpy's copy() is Any at py3.10
        return q_act

    def actuated_velocity(self, v: ArrayLike) -> Array:
        """The three actuated velocities [rad/s] of a full velocity."""
        v_act: Array = vector("v", v, self.model.nv)[self.motor_v].copy()  # as above
        return v_act

    # ------------------------------------------------------ closure geometry

    def platform_pose(self, q: ArrayLike) -> pin.SE3:
        """The platform frame's placement in the base frame."""
        pin.framesForwardKinematics(self.model, self.data, self._check_q(q))
        pose = self.data.oMf[self.platform_frame].copy()
        finite_result(pose.translation, "q", q, "the platform position")
        return pose

    @property
    def platform_slides(self) -> tuple[NDArray[np.intp], Array] | None:
        """(q indices of the three slides, offset [m]) when the platform position is read off
        q as ``q[indices] + offset`` (:meth:`platform_position`), else ``None``."""
        return self._slides

    def platform_position(self, q: Array) -> Array:
        """The platform frame's position [m] (3,) for a full configuration q (21,) [m, rad],
        trusted (finite, of the model's size: the plants' hot path). On the cut tree's layout
        (three slides along x, y, z from the base, then rotations) it is read off q, equal to
        the tree's forward kinematics to the last bit; otherwise through Pinocchio."""
        if self._slides is not None:
            index, offset = self._slides
            return q[index] + offset
        m, d = self.model, self.data
        pin.forwardKinematics(m, d, q)
        x: Array = pin.updateFramePlacement(m, d, self.platform_frame).translation.copy()  # untyped
        return x

    def closure_residual(self, q: ArrayLike) -> Array:
        """Position residuals (rod tip - platform ball) of the six closures [m], (6, 3)."""
        pin.framesForwardKinematics(self.model, self.data, self._check_q(q))
        of = self.data.oMf
        with np.errstate(over="ignore", invalid="ignore"):
            res = np.array(
                [of[c.rod_frame].translation - of[c.ball_frame].translation for c in self._closures]
            )
        return finite_result(res, "q", q, "the closure residual")

    def largest_closure_residual(self, qs: ArrayLike) -> tuple[float, int]:
        """(largest closure position residual [m], its row) over configurations qs (N, nq)
        (N >= 1); a row that is not finite counts as inf."""
        batch = np.asarray(qs, dtype=float)
        if batch.ndim != 2 or batch.shape[1] != self.model.nq or batch.shape[0] == 0:
            raise InvalidInputError("qs", qs, f"shape (N, {self.model.nq}), N >= 1")
        m, d, pairs = self.model, self.data, self._closures
        worst, where = -1.0, 0
        with np.errstate(over="ignore", invalid="ignore"):
            for k, q in enumerate(batch):
                pin.framesForwardKinematics(m, d, q)
                of = d.oMf
                gaps = [of[c.rod_frame].translation - of[c.ball_frame].translation for c in pairs]
                r = float(np.abs(gaps).max())
                r = r if math.isfinite(r) else math.inf  # NaN too
                if r > worst:
                    worst, where = r, k
        return worst, where

    def closure_jacobian(self, q: ArrayLike) -> Array:
        """J_c (18, 21): d(residual)/dt = J_c v, base-frame axes, closure-major."""
        m, d = self.model, self.data
        pin.computeJointJacobians(m, d, self._check_q(q))
        pin.updateFramePlacements(m, d)
        world = pin.LOCAL_WORLD_ALIGNED
        with np.errstate(over="ignore", invalid="ignore"):
            jac = np.vstack(
                [
                    pin.getFrameJacobian(m, d, c.rod_frame, world)[:3]
                    - pin.getFrameJacobian(m, d, c.ball_frame, world)[:3]
                    for c in self._closures
                ]
            )
        return finite_result(jac, "q", q, "the closure Jacobian")

    def closure_drift(self, q: ArrayLike, v: ArrayLike) -> Array:
        """dJ_c/dt v (18,) [m/s^2]: the closures' relative acceleration at zero joint
        acceleration, base-frame axes."""
        m, d = self.model, self.data
        pin.forwardKinematics(m, d, self._check_q(q), vector("v", v, m.nv), np.zeros(m.nv))
        pin.updateFramePlacements(m, d)
        world = pin.LOCAL_WORLD_ALIGNED
        with np.errstate(over="ignore", invalid="ignore"):
            drift = np.concatenate(
                [
                    pin.getFrameClassicalAcceleration(m, d, c.rod_frame, world).linear
                    - pin.getFrameClassicalAcceleration(m, d, c.ball_frame, world).linear
                    for c in self._closures
                ]
            )
        if not all(np.isfinite(d.oMi[j].translation).all() for j in range(m.njoints)):
            return finite_result(np.full(1, np.nan), "q", q, "the joint placements")
        return finite_result(drift, "v", v, "dJ_c/dt v")

    def check_closed(self, q: ArrayLike, tolerance: float = 1e-9) -> float:
        """Largest closure residual [m]; :class:`ClosureViolationError` above tolerance [m]."""
        tol = positive("tolerance", tolerance, "m")
        res = float(np.abs(self.closure_residual(q)).max())
        if not res <= tol:
            raise ClosureViolationError(res, tol)
        return res

    def _check_q(self, q: ArrayLike) -> Array:
        return vector("q", q, self.model.nq)

    # ------------------------------------------------------------- dynamics

    def inverse_dynamics(
        self,
        q: ArrayLike,
        dq: ArrayLike,
        ddq: ArrayLike,
        payload: Any = None,
        force: ArrayLike | None = None,
    ) -> InverseDynamics:
        """Motor torques and closure forces that move the closed loop with motor angles q
        [rad], velocities dq [rad/s] and accelerations ddq [rad/s^2] (the full plant's
        dynamics: this model's mass model and armature).

        ``payload``: a mass [kg] at the platform centre, a ``pin.Inertia`` or a
        :class:`delta_pin.Payload` (platform frame). ``force``: an external force (3,) [N] or
        wrench (6,) [N, N m] on the platform centre, base-frame axes. Computed with
        :func:`~delta_pin.robot.closed_loop.constrained_inverse_dynamics`; see
        :class:`~delta_pin.robot.wrench.InverseDynamics` for the frames.
        """
        qa = vector("q", q, 3, "rad")
        dqa, ddqa = vector("dq", dq, 3, "rad/s"), vector("ddq", ddq, 3, "rad/s^2")
        qf = self.assemble(qa)
        model, data = self.model, self.data
        if payload is not None:
            model = self.model.copy()
            model.inertias[self.platform_joint] = model.inertias[
                self.platform_joint
            ] + payload_inertia(payload)
            data = model.createData()
        fext = (
            None if force is None else platform_wrench(model, data, qf, self.platform_joint, force)
        )
        cms, cds = self.constraint_models, self._constraint_datas
        given = {"dq": dq, "ddq": ddq, "force": force}
        try:
            v = cl.closed_loop_velocity(model, data, cms, cds, qf, dqa, self.motor_v)
            a = cl.closed_loop_acceleration(model, data, cms, cds, qf, v, ddqa, self.motor_v)
            tau, lam = cl.constrained_inverse_dynamics(
                model, data, cms, cds, qf, v, a, self.motor_v, fext
            )
        except InvalidInputError as exc:
            name = _OURS.get(exc.name)
            if name is None:
                raise
            raise InvalidInputError(name, given[name], exc.valid) from exc
        pin.framesForwardKinematics(model, data, qf)
        forces = np.array(
            [
                -data.oMf[c.rod_frame].rotation @ lam[3 * k : 3 * k + 3]
                for k, c in enumerate(self._closures)
            ]
        )
        return InverseDynamics(tau, forces, qf, v, a)

    def statics(
        self, q: ArrayLike, payload: Any = None, force: ArrayLike | None = None
    ) -> InverseDynamics:
        """:meth:`inverse_dynamics` at rest: the torques that hold motor angles q [rad] with
        ``payload`` and the external ``force`` on the platform."""
        return self.inverse_dynamics(q, np.zeros(3), np.zeros(3), payload, force)


def generate_description(
    out_dir: Path,
    params: DeltaParameters,
    mass_model: MassModel = "distributed",
    *,
    durable: bool = True,
) -> tuple[dict[str, Path], DeltaModel]:
    """Write delta.urdf and delta.yaml for ``params`` into the existing folder ``out_dir``,
    read them, write delta.srdf (its named configurations assembled on the tree just read)
    and apply it: the three paths (keys the file names) and the :class:`DeltaModel`, the same
    as :meth:`DeltaModel.from_files` on the three files. Each file is written once, to a
    temporary name then renamed and synced to disk (``durable=False``, for a private folder
    removed after the read: written plainly, not synced), and read once."""
    write = write_text_atomic if durable else _write_plain
    urdf = write(out_dir / "delta.urdf", urdf_string(params))
    yml = write(out_dir / "delta.yaml", closures_yaml(params))
    d = read_description(urdf, yml, params, mass_model)
    tree = DeltaModel._of(params, mass_model, d)
    configs = {
        name: tree.joint_values(tree.assemble_from_position(x))
        for name, x in named_poses(params).items()
    }
    text = srdf_string(configs, params, disabled_collision_pairs())
    srdf = write(out_dir / "delta.srdf", text)
    read_srdf(d.model, d.collision_model, srdf)
    paths = {"delta.urdf": urdf, "delta.yaml": yml, "delta.srdf": srdf}
    return paths, DeltaModel._of(params, mass_model, d)


def _write_plain(path: Path, text: str) -> Path:
    """``text`` (UTF-8) into ``path`` of a private temporary folder (no rename, no sync)."""
    path.write_text(text, encoding="utf-8", newline="")
    return path


#: The closed-loop functions' names of the inputs of :meth:`DeltaModel.inverse_dynamics`.
_OURS = {"v_actuated": "dq", "v": "dq", "a_actuated": "ddq", "a": "ddq", "fext": "force"}


_SLIDES = ("JointModelPX", "JointModelPY", "JointModelPZ")


def _slide_layout(model: pin.Model, frame: int) -> tuple[NDArray[np.intp], Array] | None:
    """(q indices of the slides, offset [m]) when the platform frame sits on three prismatic
    joints along x, y, z hung from the base with an unrotated placement, followed only by
    joints that do not move their origin and by identity placements; else ``None``."""
    chain = []
    j = model.frames[frame].parentJoint
    if not _exactly_identity(model.frames[frame].placement):
        return None
    while j > 0:
        chain.append(j)
        j = model.parents[j]
    chain.reverse()  # from the base
    kinds = [model.joints[j].shortname() for j in chain]
    if tuple(kinds[:3]) != _SLIDES or any(k not in _ROTATIONS for k in kinds[3:]):
        return None
    first = model.jointPlacements[chain[0]]
    if not np.array_equal(first.rotation, np.eye(3)):
        return None
    if not all(_exactly_identity(model.jointPlacements[j]) for j in chain[1:]):
        return None
    index = np.array([model.joints[j].idx_q for j in chain[:3]], dtype=np.intp)
    return index, first.translation.copy()


_ROTATIONS = ("JointModelRX", "JointModelRY", "JointModelRZ", "JointModelSpherical")


def _exactly_identity(placement: pin.SE3) -> bool:
    """The placement is the identity to the bit (``SE3.isIdentity`` allows 1e-12)."""
    return bool(np.array_equal(placement.homogeneous, np.eye(4)))


def _check_layout(model: pin.Model) -> None:
    """The Delta's joints and platform frame are in ``model`` (a URDF of another robot is a
    :class:`ModelFileError`, not a ``KeyError`` later)."""
    joints = [NAMES.elbow(i, s, k) for i in CHAINS for s in ("a", "b") for k in (1, 2)]
    missing = [j for j in (*joints, *PLATFORM_JOINTS) if not model.existJointName(j)]
    if missing:
        raise ModelFileError("urdf", f"not the Delta's tree: joints {missing} are missing")
    if not model.existFrame(NAMES.platform):
        raise ModelFileError("urdf", f"not the Delta's tree: no frame '{NAMES.platform}'")
