"""The full closed-loop Delta as a joint-space model: what a model-based controller needs
(``controllers.DynamicsModel``) from the same multibody model the full plant integrates.

On the closure manifold every velocity of the cut tree is v = S(q) dq, with dq the three motor
velocities and S = [I; -J_p^-1 J_a] (J = J_a, J_p the closure Jacobian's motor and passive
columns; :meth:`~delta_pin.robot.DeltaModel.passive_velocity_map`). The passive joints carry
no torque, so projecting the tree's equations M a + C_t v + g = tau_tree (Pinocchio's CRBA,
Coriolis matrix and generalised gravity, armature included) on S gives the closed loop in the
form of the paper's Eq. 12:

    M_r = S^T M S,   C_r = S^T (M dS/dt + C_t S),   G_r = S^T g,

with dS/dt = [0; -J_p^-1 dJ/dt S] (from J S = 0; dJ/dt is Pinocchio's Jacobian time
variation). M_r ddq + C_r dq + G_r equals the constrained inverse dynamics
(:meth:`~delta_pin.robot.DeltaModel.inverse_dynamics`), and dM_r/dt - 2 C_r is skew.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike

from ..errors import AssemblyError, InvalidInputError, InvalidParameterError
from ..robot.closures import frame_id
from ..robot.model import DeltaModel, MassModel
from ..robot.parameters import DeltaParameters
from ..robot.wrench import payload_inertia
from ..typing import Array
from ..validation import non_negative, vector

__all__ = ["FullModel"]

_WORLD = pin.LOCAL_WORLD_ALIGNED


class FullModel:
    """The closed-loop multibody model in joint space (a ``controllers.DynamicsModel``).

    Args:
        model: a :class:`~delta_pin.robot.DeltaModel` (default: ``DeltaModel.load(params,
            mass_model, geometry=False)``: its tree and closures are all this class reads);
            its Pinocchio model is copied, never changed.
        params: the robot when ``model`` is not given (e.g. with a model error).
        mass_model: ``"distributed"`` (rods with their inertia, the full plant's default) or
            ``"lumped"`` (the paper's assumptions).

    Every method takes one state (motor angles q [rad], velocities dq [rad/s], shape (3,))
    and a ``payload`` mass [kg] at the platform centre (a point mass). The last state's
    kinematics are kept, so the three calls of a computed-torque step share them.
    """

    def __init__(
        self,
        model: DeltaModel | None = None,
        *,
        params: DeltaParameters | None = None,
        mass_model: MassModel = "distributed",
    ) -> None:
        if model is None:
            model = DeltaModel.load(params, mass_model, geometry=False)
        elif not isinstance(model, DeltaModel):
            raise InvalidParameterError("model", model, "a delta_pin DeltaModel or None")
        self.delta = model
        self.params = model.params
        self.mass_model = model.mass_model
        self._base = model.model.copy()
        self._models: dict[float, tuple[pin.Model, pin.Data]] = {}
        self._frames = [
            (frame_id(self._base, a), frame_id(self._base, b)) for a, b in model.closure_pairs
        ]
        self._act = model.motor_v
        self._pas = model.passive_v
        self._key: tuple[bytes, float] | None = None
        self._lower = np.tril_indices(self._base.nv, -1)
        self._state: dict[str, Any] = {}

    def __repr__(self) -> str:
        return f"FullModel(mass_model={self.mass_model!r}, params={self.params!r})"

    # ------------------------------------------------------------------ internals

    def _pin(self, payload: float) -> tuple[pin.Model, pin.Data]:
        if payload not in self._models:
            m = self._base.copy()
            if payload > 0.0:
                j = self.delta.platform_joint
                m.inertias[j] = m.inertias[j] + payload_inertia(payload)
            self._models[payload] = (m, m.createData())
        return self._models[payload]

    def _at(self, q: ArrayLike, payload: float) -> dict[str, Any]:
        """The kinematics and the tree's mass matrix at motor angles q (cached)."""
        qa = vector("q", q, 3, "rad")
        mass = non_negative("payload", payload, "kg")
        key = (qa.tobytes(), mass)
        if key == self._key:
            return self._state
        try:  # the dynamics of the closed loop hold on either elbow branch: no mode check
            qf = self.delta.assemble(qa, working_mode=False)
        except InvalidInputError as exc:  # the state left the arms' range or the workspace
            raise AssemblyError(qa.copy(), str(exc)) from None
        m, d = self._pin(mass)
        pin.computeJointJacobians(m, d, qf)
        pin.updateFramePlacements(m, d)
        jc = np.vstack(
            [
                pin.getFrameJacobian(m, d, a, _WORLD)[:3]
                - pin.getFrameJacobian(m, d, b, _WORLD)[:3]
                for a, b in self._frames
            ]
        )
        try:
            jp_inv = np.linalg.inv(jc[:, self._pas])
        except np.linalg.LinAlgError:
            raise AssemblyError(qa, "the closures' passive Jacobian is singular") from None
        s = np.zeros((m.nv, 3))
        s[self._act] = np.eye(3)
        s[self._pas] = -jp_inv @ jc[:, self._act]
        tree = pin.crba(m, d, qf).copy()  # its upper triangle: mirror it below
        tree[self._lower] = tree.T[self._lower]
        self._key = key
        self._state = {"q": qf, "S": s, "Jp_inv": jp_inv, "M": tree, "m": m, "d": d}
        return self._state

    # ------------------------------------------------------------ Eq. 12 terms

    def mass_matrix(self, q: ArrayLike, payload: float = 0.0) -> Array:
        """M_r(q) = S^T M S, (3, 3) [kg m^2]."""
        st = self._at(q, payload)
        s = st["S"]
        out: Array = s.T @ st["M"] @ s
        return out

    def coriolis_matrix(self, q: ArrayLike, dq: ArrayLike, payload: float = 0.0) -> Array:
        """C_r(q, dq) = S^T (M dS/dt + C_t S), (3, 3) [N m s/rad]."""
        st = self._at(q, payload)
        dqa = vector("dq", dq, 3, "rad/s")
        m, d, qf, s = st["m"], st["d"], st["q"], st["S"]
        v = s @ dqa
        pin.computeJointJacobiansTimeVariation(m, d, qf, v)
        pin.updateFramePlacements(m, d)
        jdot_s = np.vstack(
            [
                (
                    pin.getFrameJacobianTimeVariation(m, d, a, _WORLD)[:3]
                    - pin.getFrameJacobianTimeVariation(m, d, b, _WORLD)[:3]
                )
                @ s
                for a, b in self._frames
            ]
        )
        s_dot = np.zeros_like(s)
        s_dot[self._pas] = -st["Jp_inv"] @ jdot_s
        c_tree = pin.computeCoriolisMatrix(m, d, qf, v)
        out: Array = s.T @ (st["M"] @ s_dot + c_tree @ s)
        return out

    def gravity(self, q: ArrayLike, payload: float = 0.0) -> Array:
        """G_r(q) = S^T g(q), (3,) [N m]: the motor torques that hold the robot still."""
        st = self._at(q, payload)
        g = pin.computeGeneralizedGravity(st["m"], st["d"], st["q"])
        out: Array = st["S"].T @ g
        return out

    def inverse_dynamics(
        self, q: ArrayLike, dq: ArrayLike, ddq: ArrayLike, payload: float = 0.0
    ) -> Array:
        """tau = M_r ddq + C_r dq + G_r [N m], (3,), in one recursive Newton-Euler pass:
        S^T rnea(q, v, a) with v = S dq and a = S ddq + dS/dt dq, where dS/dt dq =
        [0; -J_p^-1 dJ/dt v] (equal to the three terms' sum to rounding)."""
        st = self._at(q, payload)
        dqa, ddqa = vector("dq", dq, 3, "rad/s"), vector("ddq", ddq, 3, "rad/s^2")
        m, d, qf, s = st["m"], st["d"], st["q"], st["S"]
        v = s @ dqa
        pin.forwardKinematics(m, d, qf, v, np.zeros(m.nv))
        pin.updateFramePlacements(m, d)
        acc = pin.getFrameClassicalAcceleration
        jdot_v = np.concatenate(
            [acc(m, d, a, _WORLD).linear - acc(m, d, b, _WORLD).linear for a, b in self._frames]
        )
        a_tree = s @ ddqa
        a_tree[self._pas] -= st["Jp_inv"] @ jdot_v
        out: Array = s.T @ pin.rnea(m, d, qf, v, a_tree)
        return out
