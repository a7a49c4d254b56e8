"""The paper's simplified model (Eq. 12) as a plant."""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from ..defaults import PLANT_DT_MAX_S
from ..errors import InvalidInputError, SimulationDivergedError
from ..robot import kinematics as kin
from ..robot.parameters import DeltaParameters
from ..typing import Array
from ..validation import choice, positive, positive_or_none, real, vector
from .base import JOINT_RANGES, JointRange, check_payload, check_range, check_torque
from .encoder import Encoder
from .friction import Friction
from .paper_model import PaperModel
from .payload import Payload
from .schemes import FLOATS3, INTEGRATORS, SCHEMES, Integrator

__all__ = ["SimplifiedPlant"]


class SimplifiedPlant:
    """:class:`PaperModel` (Eq. 12) integrated by a scheme of :mod:`.schemes`; the state is
    (q [rad], dq [rad/s]) of the three motors. A payload adds its mass to the platform
    (its centre of mass and inertia are ignored, as in the model).

    Args:
        params: the robot (default: the paper's).
        dt: integration step [s].
        integrator: ``"rk4"`` (default), ``"midpoint"`` or ``"semi-implicit"``.
        torque_limit [N m] (symmetric saturation), friction, encoder: as for
            :class:`~delta_pin.dynamics.full_plant.FullPlant`.
        joint_range: ``"error"`` (default) or ``"free"``, as for
            :class:`~delta_pin.dynamics.full_plant.FullPlant`.

    A step that would leave a non-finite state raises :class:`SimulationDivergedError`
    and keeps the last finite state.
    """

    def __init__(
        self,
        params: DeltaParameters | None = None,
        *,
        dt: float = PLANT_DT_MAX_S,
        integrator: Integrator = "rk4",
        torque_limit: float | None = None,
        friction: Friction | None = None,
        encoder: Encoder | None = None,
        joint_range: JointRange = "error",
    ) -> None:
        self.paper_model = PaperModel(params)
        self.params = self.paper_model.params
        self.dt = positive("dt", dt, "s")
        self.integrator: Integrator = choice("integrator", integrator, INTEGRATORS)
        self._scheme = SCHEMES[integrator]
        self.torque_limit = positive_or_none("torque_limit", torque_limit, "N m")
        self.friction = friction if friction is not None and friction.active else None
        self.encoder = encoder
        self.joint_range: JointRange = choice("joint_range", joint_range, JOINT_RANGES)
        self._limited = joint_range == "error"
        self.payload: Payload | None = None
        self._m_t = self.params.m_t
        self.q = np.zeros(3)
        self.dq = np.zeros(3)
        self.time = 0.0
        self.last_tau = np.zeros(3)
        #: ``(plant_step, plant_array)``: a compiled build of this step and the plant as
        #: its numbers (:mod:`delta_pin.batch.simplified`, the same operations, the same
        #: bits), set by the runner (:func:`delta_pin.sim.compiled.compile_simplified`);
        #: ``None``: the scheme on Python floats.
        self.compiled: tuple[Callable[..., int], Callable[[Any], Array]] | None = None
        self._key: tuple[Any, ...] = ()
        self._array = np.zeros(0)

    def reset(self, q_act: ArrayLike, dq_act: ArrayLike | None = None, time: float = 0.0) -> None:
        """Put the robot at motor angles q_act [rad] (velocities dq_act [rad/s]) at ``time``
        [s] (a finite number); a refused input leaves the state as it was."""
        start = real("time", time, "s")
        q = vector("q_act", q_act, 3, "rad")
        p = self.params
        if not ((q >= p.q_min - 1e-9) & (q <= p.q_max + 1e-9)).all():
            raise InvalidInputError(
                "q_act", q_act, f"the arms' range is [{p.q_min}, {p.q_max}] rad"
            )
        x = kin.forward_kinematics(q, p)  # raises if it does not assemble
        if np.abs(kin.inverse_kinematics(x, p) - q).max() > 1e-8:
            raise InvalidInputError("q_act", q_act, "not the robot's working mode (elbows out)")
        dq = np.zeros(3) if dq_act is None else vector("dq_act", dq_act, 3, "rad/s")
        self.q = q.copy()
        self.dq = dq.copy()
        self.time = start
        if self.encoder is not None:
            self.encoder.reset()

    def set_payload(self, payload: Payload | None) -> None:
        """Add the payload's mass to the platform (``None`` removes it)."""
        self.payload = check_payload(payload)
        self._m_t = self.params.m_t + (0.0 if payload is None else payload.mass)

    def step(self, tau: ArrayLike) -> None:
        """Advance by dt with the motor torques tau [N m] held (zero-order hold)."""
        t = check_torque(tau, self.time)
        if self.torque_limit is not None:
            t = np.clip(t, -self.torque_limit, self.torque_limit)
        self.last_tau = t
        if self.compiled is not None:  # any stop is left to the code below (its own error)
            key = (self.paper_model, self._m_t, self.dt, self.integrator, self.torque_limit,
                   self.friction, self._limited)  # fmt: skip
            plant_step, plant_array = self.compiled
            if key != self._key:
                self._array, self._key = plant_array(self), key
            out = np.empty(9)
            if plant_step(self._array, self.q, self.dq, t, out) == 0:
                self.q, self.dq = out[0:3], out[3:6]
                self.time += self.dt
                return
        try:
            q, dq = self._scheme(
                self.q.tolist(), self.dq.tolist(), self.dt, self._acceleration(t), FLOATS3
            )
        except (ArithmeticError, ValueError) as exc:
            raise SimulationDivergedError(self.time, self.q, self.dq, str(exc)) from exc
        if not math.isfinite(sum(q) + sum(dq)) and not all(math.isfinite(v) for v in q + dq):
            raise SimulationDivergedError(self.time, self.q, self.dq, "state is not finite")
        if self._limited:
            p = self.params
            check_range(q, p.q_min, p.q_max, self.time + self.dt, q, dq)
        self.q, self.dq = np.array(q), np.array(dq)
        self.time += self.dt

    def _acceleration(self, tau: Array) -> Callable[[list[float], list[float]], list[float]]:
        """ddq(q, dq) [rad/s^2] on Python floats under the held torques tau, friction included."""
        forward, m_t, held = self.paper_model.forward_floats, self._m_t, tau.tolist()
        if self.friction is None:
            return lambda q, dq: forward(q, dq, held, m_t)
        friction = self.friction.torque

        t0, t1, t2 = held

        def acc(q: list[float], dq: list[float]) -> list[float]:
            f0, f1, f2 = friction(dq)
            return forward(q, dq, [t0 + f0, t1 + f1, t2 + f2], m_t)

        return acc

    def actuated_position(self) -> Array:
        """Motor angles [rad]."""
        q: Array = self.q.copy()  # numpy's copy() is Any at py3.10
        return q

    def actuated_velocity(self) -> Array:
        """Motor velocities [rad/s]."""
        dq: Array = self.dq.copy()  # numpy's copy() is Any at py3.10
        return dq

    def measure(self) -> tuple[Array, Array]:
        """(angles [rad], velocities [rad/s]) as the encoders report them."""
        if self.encoder is None:
            return self.q.copy(), self.dq.copy()
        return self.encoder(self.q, self.dq)

    def platform_position(self) -> Array:
        """Platform centre X [m] (forward kinematics of the motor angles)."""
        return kin.forward_kinematics(self.q, self.params)
