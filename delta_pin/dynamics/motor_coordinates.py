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

from ..errors import DeltaError
from ..robot.closed_state import closed_state
from ..robot.model import DeltaModel
from ..typing import Array
from .schemes import ARRAYS, SCHEMES

__all__ = ["Coordinates", "COORDINATES", "MotorCoordinates", "StageFailed"]

#: The names of the full plant's coordinates.
Coordinates = Literal["tree", "motors"]

#: The full plant's coordinates, by name: what the scheme integrates.
COORDINATES: dict[str, str] = {
    "tree": "the cut tree's 21 coordinates, the closures held by Baumgarte stabilisation",
    "motors": "the three motor angles, the tree assembled closed at every stage",
}


class StageFailed(Exception):
    """A stage's angles have no closed state (no platform position, or a singular
    velocity map): the step cannot be taken. ``reason`` says why."""

    def __init__(self, reason: str) -> None:
        super().__init__(reason)
        self.reason = reason


class MotorCoordinates:
    """One step of a Delta's closed-loop dynamics in its three motor coordinates.

    Args:
        delta: the robot (its closed-form assembly and closure Jacobian).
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

    def step(
        self, q: Array, v: Array, torque: Callable[[Array, Array], Array]
    ) -> tuple[Array, Array]:
        """One step from the closed state (q, v) under the joint torques ``torque(q, v)``
        (nv,) [N m, N], evaluated at every stage; returns the new closed state."""
        mv = self._mv
        closed, accel = self.closed_state, self._acceleration

        def motor_acceleration(qa: Array, dqa: Array) -> Array:
            qs, vs = closed(qa, dqa)
            a: Array = accel(qs, vs, torque(qs, vs))[mv]  # index arrays copy
            return a

        qa, dqa = self._scheme(q[self._mq], v[mv], self.dt, motor_acceleration, ARRAYS)
        return closed(qa, dqa)
