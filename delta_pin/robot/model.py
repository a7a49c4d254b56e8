"""Load the Delta into Pinocchio: the cut tree, its loop closures, and closed configurations.

:class:`DeltaModel` bundles the Pinocchio ``Model``, the visual and collision
``GeometryModel`` s, the six ball-joint closures as
``pin.StdVec_RigidConstraintModel``, and the tools to move between the three
actuated angles and a full closed configuration of the 21 tree joints.
"""

from __future__ import annotations

import math
import tempfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Literal

import numpy as np
import pinocchio as pin
import yaml
from numpy.typing import ArrayLike, NDArray

from ..errors import (
    ClosureViolationError,
    InvalidInputError,
    InvalidParameterError,
    ModelFileError,
    SingularityError,
)
from ..typing import Array
from . import kinematics as kin
from .description import (
    CHAINS,
    NAMES,
    PLATFORM_JOINTS,
    SIDES,
    closures_yaml,
    platform_inertia,
    rod_hang_angle,
    urdf_string,
)
from .files import model_files
from .parameters import DeltaParameters

__all__ = [
    "DeltaModel",
    "MassModel",
    "named_poses",
    "srdf_disabled_pairs",
]

MassModel = Literal["distributed", "lumped"]
MASS_MODELS: tuple[str, ...] = ("distributed", "lumped")

#: Mass of each rod in the ``lumped`` model, as a fraction of its real mass. The
#: paper's model has massless forearms; Pinocchio's constrained dynamics needs a
#: positive-definite tree mass matrix, so the rods keep a negligible mass.
LUMPED_ROD_MASS_FRACTION = 1e-9

_COS_AZ = tuple(math.cos(a) for a in kin.AZIMUTHS)
_SIN_AZ = tuple(math.sin(a) for a in kin.AZIMUTHS)


def named_poses(params: DeltaParameters | None = None) -> dict[str, Array]:
    """The SRDF's named platform positions [m]: home, pick and place.

    home: arms horizontal (q = 0). pick and place: 0.3 m apart along x at
    z = -0.70 m for the paper's robot (the default cycle of
    :mod:`delta_pin.trajectory`), scaled with L + l for other sizes.
    """
    p = DeltaParameters.paper() if params is None else params
    s = (p.L + p.l) / (0.3 + 0.624)
    return {
        "home": np.array([0.0, 0.0, p.home_height]),
        "pick": np.array([-0.15 * s, 0.0, -0.70 * s]),
        "place": np.array([0.15 * s, 0.0, -0.70 * s]),
    }


@dataclass
class _Closure:
    rod_frame: int
    ball_frame: int
    rod_joint: int
    platform_joint: int


@dataclass
class DeltaModel:
    """The Delta in Pinocchio: model, geometry, closures and closed configurations.

    Build it with :meth:`load` (the shipped files, or generated for other
    parameters) or :meth:`from_files`. Attributes:

    - ``model``: ``pin.Model`` of the cut tree (nq = nv = 21), armature = I_act on the motors.
    - ``visual_model``, ``collision_model``: ``pin.GeometryModel``.
    - ``constraint_models``: ``pin.StdVec_RigidConstraintModel`` (six CONTACT_3D, LOCAL).
    - ``motor_joints``: names; ``motor_q``/``motor_v``: their indices in q and v.
    - ``mass_model``: ``"distributed"`` (rods with their own mass and inertia) or
      ``"lumped"`` (the paper's: half of each forearm at the elbow, half on the
      platform, rods nearly massless, see :data:`LUMPED_ROD_MASS_FRACTION`).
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

    def __post_init__(self) -> None:
        m = self.model
        self.data = m.createData()
        self._q_index = {}
        for jid in range(1, m.njoints):
            self._q_index[m.names[jid]] = m.joints[jid].idx_q
        missing = [j for j in self.motor_joints if not m.existJointName(j)]
        if missing:
            raise ModelFileError("name_mot", f"motor joints {missing} not in the model")
        self.motor_q = np.array([m.joints[m.getJointId(j)].idx_q for j in self.motor_joints])
        self.motor_v = np.array([m.joints[m.getJointId(j)].idx_v for j in self.motor_joints])
        self.passive_v = np.setdiff1d(np.arange(m.nv), self.motor_v)
        self._chain_index = [
            tuple(
                self._q_index[name]
                for name in (
                    NAMES.motor(i),
                    NAMES.elbow(i, "a", 1),
                    NAMES.elbow(i, "a", 2),
                    NAMES.elbow(i, "b", 1),
                    NAMES.elbow(i, "b", 2),
                )
            )
            for i in CHAINS
        ]
        self._platform_index = tuple(self._q_index[n] for n in PLATFORM_JOINTS[:3])
        self.platform_frame = m.getFrameId(NAMES.platform)
        self.platform_joint = m.frames[self.platform_frame].parentJoint
        self._closures = []
        for a, b in self.closure_pairs:
            fa, fb = _frame_id(m, a), _frame_id(m, b)
            self._closures.append(
                _Closure(fa, fb, m.frames[fa].parentJoint, m.frames[fb].parentJoint)
            )

    # ------------------------------------------------------------------ loading

    @classmethod
    def load(
        cls,
        params: DeltaParameters | None = None,
        mass_model: MassModel = "distributed",
    ) -> DeltaModel:
        """The Delta with ``params`` (default: the shipped files of the paper's robot)."""
        p = DeltaParameters.paper() if params is None else params
        if p == DeltaParameters.paper():
            files = model_files()
            return cls.from_files(files["urdf"], files["yaml"], p, mass_model=mass_model)
        with tempfile.TemporaryDirectory(prefix="delta-pin-") as tmp:
            urdf = Path(tmp) / "delta.urdf"
            yml = Path(tmp) / "delta.yaml"
            urdf.write_text(urdf_string(p), encoding="utf-8")
            yml.write_text(closures_yaml(p), encoding="utf-8")
            return cls.from_files(urdf, yml, p, mass_model=mass_model)

    @classmethod
    def from_files(
        cls,
        urdf: str | Path,
        closures: str | Path,
        params: DeltaParameters | None = None,
        mass_model: MassModel = "distributed",
        srdf: str | Path | None = None,
    ) -> DeltaModel:
        """Load a URDF and its Extended-URDF YAML of closures.

        ``params`` must be the parameters the files were generated with (they set
        the lumped mass model and the rotor inertia). ``srdf`` (optional) adds the
        named configurations to ``model.referenceConfigurations`` and removes the
        listed collision pairs.
        """
        p = DeltaParameters.paper() if params is None else params
        if mass_model not in MASS_MODELS:
            raise InvalidParameterError("mass_model", mass_model, f"one of {MASS_MODELS}")
        urdf, closures = Path(urdf), Path(closures)
        for path in (urdf, closures):
            if not path.is_file():
                raise ModelFileError(path, "no such file")
        try:
            model = pin.buildModelFromUrdf(str(urdf))
            visual = pin.buildGeomFromUrdf(model, str(urdf), pin.GeometryType.VISUAL)
            collision = pin.buildGeomFromUrdf(model, str(urdf), pin.GeometryType.COLLISION)
        except (RuntimeError, ValueError) as exc:
            raise ModelFileError(urdf, f"Pinocchio cannot read it: {exc}") from exc
        spec = read_closures(closures)
        model.gravity = pin.Motion(np.array([0.0, 0.0, -p.g, 0.0, 0.0, 0.0]))
        pairs = tuple((a, b) for a, b in spec["closed_loop"])
        constraints = build_constraints(model, pairs, spec["type"], closures)
        rotor = spec.get("rotor_inertia") or {}
        for name in spec["name_mot"]:
            if not model.existJointName(name):
                raise ModelFileError(closures, f"motor joint '{name}' is not in {urdf.name}")
            jid = model.getJointId(name)
            model.armature[model.joints[jid].idx_v] = float(rotor.get(name, p.I_act))
        if mass_model == "lumped":
            _make_lumped(model, p)
        collision.addAllCollisionPairs()
        if srdf is not None:
            try:
                pin.removeCollisionPairs(model, collision, str(srdf))
                pin.loadReferenceConfigurations(model, str(srdf), False)
            except (RuntimeError, ValueError) as exc:
                raise ModelFileError(srdf, f"Pinocchio cannot read it: {exc}") from exc
        return cls(
            params=p,
            model=model,
            visual_model=visual,
            collision_model=collision,
            constraint_models=constraints,
            motor_joints=tuple(spec["name_mot"]),
            mass_model=mass_model,
            closure_pairs=pairs,
        )

    # --------------------------------------------------------------- structure

    def q_index(self, joint: str) -> int:
        """Index in q (and v) of a one-dof joint."""
        try:
            return self._q_index[joint]
        except KeyError as exc:
            raise InvalidParameterError("joint", joint, f"one of {sorted(self._q_index)}") from exc

    def joint_values(self, q: ArrayLike) -> dict[str, float]:
        """{joint name: value} of a configuration (every joint is one-dof here)."""
        qa = self._check_q(q)
        return {name: float(qa[i]) for name, i in self._q_index.items()}

    def create_constraint_datas(self) -> pin.StdVec_RigidConstraintData:
        """Fresh ``RigidConstraintData`` for :attr:`constraint_models`."""
        datas = pin.StdVec_RigidConstraintData()
        for cm in self.constraint_models:
            datas.append(cm.createData())
        return datas

    # ------------------------------------------------------------- assembly

    def assemble(self, q_act: ArrayLike) -> Array:
        """The full closed configuration (21 joints) for actuated angles q_act [rad].

        The angles must lie in the arms' range [q_min, q_max] and in the robot's
        working mode (elbows out, platform below), else :class:`InvalidInputError`.
        Closed form: FK gives the platform X; each rod's universal joint then
        points it along (P_i - A_i) / l; the platform joints hold X - X0 and
        identity orientation. Residual of every closure <= 1e-12 m.
        """
        qa = _as3(q_act, "q_act")
        p = self.params
        if not ((qa >= p.q_min - 1e-9) & (qa <= p.q_max + 1e-9)).all():
            raise InvalidInputError(
                "q_act", q_act, f"the arms' range is [{p.q_min:.6g}, {p.q_max:.6g}] rad"
            )
        x = kin.forward_kinematics_one(qa, p)
        if np.abs(kin.inverse_kinematics(x, p) - qa).max() > 1e-8:
            raise InvalidInputError(
                "q_act", q_act, "these angles put an elbow on its inward branch (the IK "
                "of their platform position differs): not the robot's working mode",
            )  # fmt: skip
        return self._assemble(qa, x)

    def assemble_from_position(self, x: ArrayLike) -> Array:
        """The full closed configuration with the platform centre at X [m] (via IK)."""
        xa = _as3(x, "x")
        qa = kin.inverse_kinematics(xa, self.params)
        return self._assemble(qa, xa)

    def _assemble(self, qa: Array, x: Array) -> Array:
        p = self.params
        q = np.zeros(self.model.nq)
        beta = rod_hang_angle(p)
        x0, x1, x2 = float(x[0]), float(x[1]), float(x[2])
        idx = self._chain_index
        for k in range(3):
            c, s = _COS_AZ[k], _SIN_AZ[k]
            qk = float(qa[k])
            # (P_i - A_i) / l in the chain frame (u_i, v_i, z)
            px, py = x0 * c + x1 * s, -x0 * s + x1 * c
            dx = (px + p.Rp - p.Rb - p.L * math.cos(qk)) / p.l
            dy = py / p.l
            dz = (x2 + p.L * math.sin(qk)) / p.l
            theta2 = math.asin(max(-1.0, min(1.0, dy)))
            theta1 = math.atan2(-dx, -dz) - qk - beta
            motor, e1a, e2a, e1b, e2b = idx[k]
            q[motor] = qk
            q[e1a] = q[e1b] = theta1
            q[e2a] = q[e2b] = theta2
        px_, py_, pz_ = self._platform_index
        q[px_], q[py_], q[pz_] = x0, x1, x2 - p.home_height
        return q

    def assemble_velocity(self, q: ArrayLike, dq_act: ArrayLike) -> Array:
        """The full velocity (21,) in the null space of the closure Jacobian at q,
        whose motor part is dq_act [rad/s]."""
        qf = self._check_q(q)
        dqa = _as3(dq_act, "dq_act")
        jc = self.closure_jacobian(qf)
        v = np.zeros(self.model.nv)
        v[self.motor_v] = dqa
        v[self.passive_v] = -self._solve_passive(jc, jc[:, self.motor_v] @ dqa, qf)
        return v

    def _solve_passive(self, jc: Array, rhs: Array, q: Array) -> Array:
        jp = jc[:, self.passive_v]
        try:
            sol = np.linalg.solve(jp, rhs)
        except np.linalg.LinAlgError as exc:
            raise SingularityError(self.actuated(q), "parallel", 0.0) from exc
        return sol

    def passive_velocity_map(self, q: ArrayLike) -> Array:
        """G (21, 3) with v = G dq_act for closed-loop velocities at q."""
        qf = self._check_q(q)
        jc = self.closure_jacobian(qf)
        g = np.zeros((self.model.nv, 3))
        g[self.motor_v] = np.eye(3)
        g[self.passive_v] = -self._solve_passive(jc, jc[:, self.motor_v], qf)
        return g

    def actuated(self, q: ArrayLike) -> Array:
        """The three actuated angles [rad] of a full configuration."""
        return self._check_q(q)[self.motor_q].copy()

    def actuated_velocity(self, v: ArrayLike) -> Array:
        """The three actuated velocities [rad/s] of a full velocity."""
        va = np.asarray(v, dtype=float)
        if va.shape != (self.model.nv,):
            raise InvalidInputError("v", v, f"expected shape ({self.model.nv},)")
        return va[self.motor_v].copy()

    # ------------------------------------------------------ closure geometry

    def platform_pose(self, q: ArrayLike) -> pin.SE3:
        """The platform frame's placement in the base frame."""
        qf = self._check_q(q)
        pin.framesForwardKinematics(self.model, self.data, qf)
        return self.data.oMf[self.platform_frame].copy()

    def closure_residual(self, q: ArrayLike) -> Array:
        """Position residuals (rod tip - platform ball) of the six closures [m], (6, 3)."""
        qf = self._check_q(q)
        pin.framesForwardKinematics(self.model, self.data, qf)
        of = self.data.oMf
        return np.array(
            [of[c.rod_frame].translation - of[c.ball_frame].translation for c in self._closures]
        )

    def closure_jacobian(self, q: ArrayLike) -> Array:
        """Jc (18, 21): d(residual)/dt = Jc v, world-aligned, closure-major."""
        qf = self._check_q(q)
        m, d = self.model, self.data
        pin.computeJointJacobians(m, d, qf)
        pin.updateFramePlacements(m, d)
        rows = []
        for c in self._closures:
            ja = pin.getFrameJacobian(m, d, c.rod_frame, pin.LOCAL_WORLD_ALIGNED)[:3]
            jb = pin.getFrameJacobian(m, d, c.ball_frame, pin.LOCAL_WORLD_ALIGNED)[:3]
            rows.append(ja - jb)
        return np.vstack(rows)

    def closure_drift(self, q: ArrayLike, v: ArrayLike) -> Array:
        """dJc/dt v (18,): the closures' relative acceleration at zero joint acceleration."""
        qf = self._check_q(q)
        vf = np.asarray(v, dtype=float)
        m, d = self.model, self.data
        pin.forwardKinematics(m, d, qf, vf, np.zeros(m.nv))
        pin.updateFramePlacements(m, d)
        out = []
        for c in self._closures:
            aa = pin.getFrameClassicalAcceleration(m, d, c.rod_frame, pin.LOCAL_WORLD_ALIGNED)
            ab = pin.getFrameClassicalAcceleration(m, d, c.ball_frame, pin.LOCAL_WORLD_ALIGNED)
            out.append(aa.linear - ab.linear)
        return np.concatenate(out)

    def check_closed(self, q: ArrayLike, tolerance: float = 1e-9) -> float:
        """Largest closure residual [m]; :class:`ClosureViolationError` above tolerance."""
        res = float(np.abs(self.closure_residual(q)).max())
        if not res <= tolerance:
            raise ClosureViolationError(res, tolerance)
        return res

    def _check_q(self, q: ArrayLike) -> Array:
        qa = np.asarray(q, dtype=float)
        if qa.shape != (self.model.nq,):
            raise InvalidInputError(
                "q", q, f"expected a full configuration of shape ({self.model.nq},)"
            )
        if not np.isfinite(qa).all():
            raise InvalidInputError("q", q, "must be finite")
        return qa


def _frame_id(model: pin.Model, name: str) -> int:
    if not model.existFrame(name):
        names = sorted({f.name for f in model.frames})
        raise ModelFileError(name, f"no frame of that name; frames are {names}")
    return model.getFrameId(name)


def _as3(value: ArrayLike, name: str) -> Array:
    arr = np.asarray(value, dtype=float)
    if arr.shape != (3,):
        raise InvalidInputError(name, value, f"expected shape (3,), got {arr.shape}")
    if not np.isfinite(arr).all():
        raise InvalidInputError(name, value, "must be finite")
    return arr


def read_closures(path: str | Path) -> dict:
    """Read and validate an Extended-URDF closure YAML file."""
    path = Path(path)
    try:
        spec = yaml.safe_load(path.read_text(encoding="utf-8"))
    except (OSError, yaml.YAMLError) as exc:
        raise ModelFileError(path, f"cannot read the closures: {exc}") from exc
    if not isinstance(spec, dict):
        raise ModelFileError(path, "expected a mapping with closed_loop, type and name_mot")
    for key in ("closed_loop", "type", "name_mot"):
        if key not in spec:
            raise ModelFileError(path, f"missing key '{key}'")
    if len(spec["type"]) != len(spec["closed_loop"]):
        raise ModelFileError(path, "'type' must have one entry per 'closed_loop' pair")
    for k, pair in enumerate(spec["closed_loop"]):
        if not (isinstance(pair, (list, tuple)) and len(pair) == 2):
            raise ModelFileError(path, f"closed_loop[{k}] must be a pair of frame names")
    return spec


def build_constraints(
    model: pin.Model,
    pairs: tuple[tuple[str, str], ...],
    types: list[str],
    source: str | Path = "closures",
) -> pin.StdVec_RigidConstraintModel:
    """RigidConstraintModels for frame pairs: '3d' -> CONTACT_3D, '6d' -> CONTACT_6D (LOCAL)."""
    kinds = {"3d": pin.ContactType.CONTACT_3D, "6d": pin.ContactType.CONTACT_6D}
    out = pin.StdVec_RigidConstraintModel()
    for (a, b), kind in zip(pairs, types, strict=True):
        if kind not in kinds:
            raise ModelFileError(source, f"closure type '{kind}' is not one of {sorted(kinds)}")
        fa, fb = model.frames[_frame_id(model, a)], model.frames[_frame_id(model, b)]
        cm = pin.RigidConstraintModel(
            kinds[kind],
            model,
            fa.parentJoint,
            fa.placement,
            fb.parentJoint,
            fb.placement,
            pin.ReferenceFrame.LOCAL,
        )
        cm.name = f"{a}__{b}"
        out.append(cm)
    return out


def _make_lumped(model: pin.Model, p: DeltaParameters) -> None:
    """The paper's mass distribution (Section II): m_fa / 2 at each elbow, 3 m_fa / 2 on the
    platform, rods massless (kept at LUMPED_ROD_MASS_FRACTION of their mass)."""
    for i in CHAINS:
        jid = model.getJointId(NAMES.motor(i))
        elbow_mass = pin.Inertia(0.5 * p.m_fa, np.array([p.L, 0.0, 0.0]), np.zeros((3, 3)))
        model.inertias[jid] = model.inertias[jid] + elbow_mass
        for side in SIDES:
            rid = model.getJointId(NAMES.elbow(i, side, 2))
            ine = model.inertias[rid]
            model.inertias[rid] = pin.Inertia(
                ine.mass * LUMPED_ROD_MASS_FRACTION,
                ine.lever,
                ine.inertia * LUMPED_ROD_MASS_FRACTION,
            )
    pid = model.frames[model.getFrameId(NAMES.platform)].parentJoint
    model.inertias[pid] = pin.Inertia(p.m_t, np.zeros(3), platform_inertia(p.m_t, p))


def srdf_disabled_pairs(dm: DeltaModel) -> list[tuple[str, str, str]]:
    """Link pairs whose collision is ignored: they touch by design (joints, parallelograms)."""
    n = NAMES
    out: list[tuple[str, str, str]] = []
    for i in CHAINS:
        out.append((n.base, n.arm(i), "Adjacent"))
        out.append((n.rod(i, "a"), n.rod(i, "b"), "Never"))
        for side in SIDES:
            out.append((n.arm(i), n.rod(i, side), "Adjacent"))
            out.append((n.rod(i, side), n.platform, "Adjacent"))
    return out
