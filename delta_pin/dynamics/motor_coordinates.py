"""The full plant's state coordinates: the cut tree's 21, or the closed loop's three motor
angles (docs/dynamics.md, "The full plant's coordinates").

In ``"motors"`` the scheme of :mod:`.schemes` advances (q_a, dq_a) (3,) [rad, rad/s]; at
each stage the tree's closed state is assembled from them in closed form
(:func:`~delta_pin.robot.closed_state.closed_state`, equal to the closure Jacobian's null
space to rounding) and Pinocchio's constrained dynamics give the motor accelerations. The
state stays on the closure manifold to rounding, with no drift to correct.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Literal

from ..errors import DeltaError, InvalidInputError, InvalidParameterError
from ..robot.closed_state import closed_state
from ..robot.model import DeltaModel
from ..typing import Array
from .schemes import ARRAYS, SCHEMES

__all__ = ["Coordinates", "COORDINATES", "MOTORS", "MotorCoordinates", "StageFailed"]

#: The names of the full plant's coordinates.
Coordinates = Literal["tree", "motors"]

#: The full plant's coordinates, by name: what the scheme integrates.
COORDINATES: dict[str, str] = {
    "tree": "the cut tree's 21 coordinates, the closures held by Baumgarte stabilisation",
    "motors": "the three motor angles, the tree assembled closed at every stage",
}
#: The name of the motor coordinates.
MOTORS = "motors"


class StageFailed(Exception):
    """A stage's angles have no closed state (no platform position, or a singular
    velocity map): the step cannot be taken. ``reason`` says why."""

    def __init__(self, reason: str) -> None:
        super().__init__(reason)
        self.reason = reason


class MotorCoordinates:
    """One step of a Delta's closed-loop dynamics in its three motor coordinates.

    Args:
        delta: the robot (its closed-form assembly), a tree of one-dof joints (nq = nv;
            else :class:`~delta_pin.errors.InvalidParameterError`).
        acceleration: ``acceleration(q, v, tau)``: the tree's constrained joint
            accelerations (nv,) at the closed state (q, v) under joint torques tau (nv,).
        integrator: a scheme of :data:`~.schemes.SCHEMES`.
        dt: the step [s].
    """

    def __init__(
        self,
        delta: DeltaModel,
        acceleration: Callable[[Array, Array, Array], Array],
        integrator: str,
        dt: float,
    ) -> None:
        m = delta.model
        if m.nq != m.nv:
            raise InvalidParameterError(
                "coordinates", MOTORS, f"a tree of one-dof joints (nq = nv; here {m.nq}, {m.nv})"
            )
        self.delta = delta
        self._acceleration = acceleration
        self._scheme = SCHEMES[integrator]
        self.dt = dt
        self._mq, self._mv = delta.motor_q, delta.motor_v

    def closed_state(self, q_act: Array, dq_act: Array) -> tuple[Array, Array]:
        """The tree's closed state (q (nq,), v (nv,)) at motor angles q_act [rad] and
        velocities dq_act [rad/s], the arms' range and working mode not checked;
        :class:`StageFailed` if the angles have none."""
        try:
            return closed_state(self.delta, q_act, dq_act)
        except DeltaError as exc:
            a, b, c = (float(x) for x in q_act)
            where = f"({a:.6g}, {b:.6g}, {c:.6g}) rad"
            raise StageFailed(f"no closed state at motor angles {where}: {exc}") from exc

    def check_state(self, q: Array, v: Array, tolerance: float) -> tuple[Array, Array]:
        """The closed state of (q, v)'s motor part, which must be (q, v) to ``tolerance``
        [m, rad, m/s, rad/s], else :class:`InvalidInputError`: another assembly of the same
        motor angles (the platform above, an elbow turned by 2 pi) is not a state of the
        motor coordinates."""
        try:
            qc, vc = closed_state(self.delta, q[self._mq], v[self._mv])
        except DeltaError as exc:
            raise InvalidInputError("q", q, f"a state of the motor coordinates: {exc}") from exc
        gap = max(float(abs(q - qc).max()), float(abs(v - vc).max()))
        if not gap <= tolerance:
            raise InvalidInputError(
                "q", q, f"the closed state of its motor angles (the working mode's assembly, "
                f"platform below) within {tolerance:g}; it is {gap:.3g} from it",
            )  # fmt: skip
        return qc, vc

    def step(
        self, q: Array, v: Array, torque: Callable[[Array, Array], Array]
    ) -> tuple[Array, Array]:
        """One step from (q, v), the closed state of its motor part (:meth:`closed_state`),
        under the joint torques ``torque(q, v)`` (nv,) [N m, N], evaluated at every stage;
        returns the new closed state."""
        mv = self._mv
        closed, accel = self.closed_state, self._acceleration
        q0, v0 = q[self._mq], v[mv]

        def motor_acceleration(qa: Array, dqa: Array) -> Array:
            # the first stage is the step's start, (q, v) itself
            qs, vs = (q, v) if qa is q0 and dqa is v0 else closed(qa, dqa)
            a: Array = accel(qs, vs, torque(qs, vs))[mv]  # index arrays copy
            return a

        qa, dqa = self._scheme(q0, v0, self.dt, motor_acceleration, ARRAYS)
        return closed(qa, dqa)
