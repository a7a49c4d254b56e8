"""The full closed-loop Delta: Pinocchio's constrained dynamics on the cut tree."""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike

from ..defaults import PLANT_DT_MAX_S
from ..errors import (
    ClosureViolationError,
    InvalidInputError,
    InvalidParameterError,
    SimulationDivergedError,
)
from ..robot.model import DeltaModel, MassModel
from ..robot.parameters import DeltaParameters
from ..typing import Array
from ..validation import (
    choice,
    numbers,
    positive,
    positive_int,
    positive_or_none,
    real,
    vector,
)
from .base import JOINT_RANGES, JointRange, check_payload, check_range, check_torque
from .encoder import Encoder
from .friction import Friction
from .integrator import ConstrainedIntegrator
from .motor_coordinates import COORDINATES, MOTORS, Coordinates, MotorCoordinates, StageFailed
from .payload import Payload
from .schemes import Integrator
from .stages import FINITE_OK

__all__ = ["FullPlant"]


class FullPlant:
    """The 21-joint cut tree with its six ball-joint closures (``pin.constraintDynamics``,
    proximal solver, Baumgarte stabilisation), driven by three motor torques.

    Args:
        model: a :class:`DeltaModel` (default ``DeltaModel.load(params, mass_model)``);
            the plant works on its own copy of the Pinocchio model (payloads edit it).
        params: robot parameters when ``model`` is not given.
        mass_model: ``"distributed"`` (default, rods with their own inertia) or
            ``"lumped"`` (the paper's assumptions).
        dt: integration step [s].
        integrator: ``"rk4"`` (default), ``"midpoint"`` or ``"semi-implicit"`` (:mod:`.schemes`).
        coordinates: what the scheme integrates (:data:`~.motor_coordinates.COORDINATES`):
            ``"tree"`` (default), the tree's 21 coordinates; ``"motors"``, the three motor
            angles, the tree assembled closed at every stage (no drift; the cost of a step:
            docs/dynamics.md).
        baumgarte: (Kp [1/s^2], Kd [1/s]) of the closures' stabilisation (the solver asks
            for the relative acceleration -Kp e - Kd de/dt); default
            :func:`~delta_pin.dynamics.integrator.default_baumgarte`; (0, 0), and no other,
            in ``"motors"``.
        projection_every: every so many steps, put the state exactly back on the closure
            manifold (:meth:`project`); 0 (default) never, and only 0 in ``"motors"``.
        proximal: (accuracy, mu, max_iter) of ``pin.ProximalSettings``.
        friction, torque_limit [N m] (symmetric saturation), encoder: see the classes.
        check_every: every so many steps, check the state is closed (it is checked finite,
            and in range, at every step).
        divergence_residual: closure residual [m] taken as divergence
            (:class:`SimulationDivergedError`).
        joint_range: ``"error"`` (default): :class:`~delta_pin.errors.JointLimitError` at
            the first step that takes a motor angle out of [q_min, q_max]; ``"free"``: no
            limit (:data:`~delta_pin.dynamics.base.JOINT_RANGES`).

    After a :class:`SimulationDivergedError` every state accessor raises it again until
    :meth:`reset` or :meth:`set_state`.
    """

    def __init__(
        self,
        model: DeltaModel | None = None,
        *,
        params: DeltaParameters | None = None,
        mass_model: MassModel = "distributed",
        dt: float = PLANT_DT_MAX_S,
        integrator: Integrator = "rk4",
        coordinates: Coordinates = "tree",
        baumgarte: tuple[float, float] | None = None,
        projection_every: int = 0,
        proximal: tuple[float, float, int] = (1e-12, 1e-10, 10),
        friction: Friction | None = None,
        torque_limit: float | None = None,
        encoder: Encoder | None = None,
        check_every: int = 100,
        divergence_residual: float = 1e-4,
        joint_range: JointRange = "error",
    ) -> None:
        self.dt = positive("dt", dt, "s")
        self.coordinates: Coordinates = choice("coordinates", coordinates, COORDINATES)
        motors = coordinates == MOTORS
        # the tree's gains are checked where they are used (ConstrainedIntegrator)
        if (
            motors
            and baumgarte is not None
            and tuple(numbers("baumgarte", baumgarte, 2, "Kp 1/s^2, Kd 1/s")) != (0.0, 0.0)
        ):
            raise InvalidParameterError(
                "baumgarte", baumgarte, "(0, 0) or None with coordinates='motors' (no drift)"
            )
        if motors and projection_every != 0:
            raise InvalidParameterError(
                "projection_every", projection_every, "0 with coordinates='motors' (no drift)"
            )
        if model is None:
            model = DeltaModel.load(params, mass_model)
        self.delta = model
        self.params = model.params
        self.mass_model = model.mass_model
        self.model = model.model.copy()
        self.integ = ConstrainedIntegrator(
            self.model,
            model.constraint_models,
            dt=self.dt,
            integrator=integrator,
            baumgarte=(0.0, 0.0) if motors else baumgarte,
            proximal=proximal,
        )
        self.integrator = self.integ.integrator
        self.data = self.integ.data
        self.baumgarte = self.integ.baumgarte
        self.proximal = self.integ.proximal
        self.constraint_models = self.integ.constraint_models
        self.constraint_datas = self.integ.constraint_datas
        self.projection_every = positive_int("projection_every", projection_every, minimum=0)
        self.check_every = positive_int("check_every", check_every)
        self.divergence_residual = positive("divergence_residual", divergence_residual, "m")
        self.friction = friction if friction is not None and friction.active else None
        self.torque_limit = positive_or_none("torque_limit", torque_limit, "N m")
        self.encoder = encoder
        self.joint_range: JointRange = choice("joint_range", joint_range, JOINT_RANGES)
        self._limited = joint_range == "error"
        self._bounds = (self.params.q_min, self.params.q_max)
        self._broken: SimulationDivergedError | None = None
        self._motor_v = model.motor_v
        self._motor_q = model.motor_q
        self._motor_q_list: list[int] = model.motor_q.tolist()
        self._platform_joint = model.platform_joint
        self._platform_inertia = self.model.inertias[self._platform_joint].copy()
        self._tau = np.zeros(self.model.nv)
        # held torques without friction on a Euclidean tree: the compiled step, which also
        # makes _after_step's finite and range checks (the coordinates and their range)
        self._euclidean = self.integ.euclidean
        lo, hi = self._bounds if self._limited else (-math.inf, math.inf)
        self._range = (np.asarray(model.motor_q, dtype=np.int64), float(lo), float(hi))
        self.payload: Payload | None = None
        self.time = 0.0
        self.steps = 0
        self.q = model.assemble(np.zeros(3))
        self.v = np.zeros(self.model.nv)
        self.last_tau = np.zeros(3)
        self._motors = (
            MotorCoordinates(model, self.integ.acceleration, self.integrator, self.dt)
            if motors
            else None
        )

    # ------------------------------------------------------------------ state

    def reset(self, q_act: ArrayLike, dq_act: ArrayLike | None = None, time: float = 0.0) -> None:
        """Put the robot at motor angles q_act [rad] (velocities dq_act [rad/s]), closed, at
        ``time`` [s] (a finite number); a refused input leaves the state as it was."""
        start = real("time", time, "s")
        q = self.delta.assemble(q_act)
        v = np.zeros(self.model.nv) if dq_act is None else self.delta.assemble_velocity(q, dq_act)
        if self._motors is not None:  # the motor coordinates' own closed state
            try:
                q, v = self._motors.closed_state(q[self._motor_q], v[self._motor_v])
            except StageFailed as exc:  # a singular Jacobian: no motor coordinates there
                raise InvalidInputError("q_act", q_act, exc.reason) from None
        self.q, self.v = q, v
        self.time = start
        self.steps = 0
        self._broken = None
        if self.encoder is not None:
            self.encoder.reset()

    def set_state(self, q: ArrayLike, v: ArrayLike, tolerance: float = 1e-6) -> None:
        """Set the full state (21,) [m, rad], (21,) [m/s, rad/s]; :class:`ClosureViolationError`
        if its closure residual exceeds ``tolerance`` [m, m/s]. In ``"motors"`` the state
        must also be the closed state of its motor angles and velocities to ``tolerance``
        (else :class:`~delta_pin.errors.InvalidInputError`), which then replaces it."""
        qf = self.delta._check_q(q)
        vf = vector("v", v, self.model.nv, "m/s, rad/s")
        self.delta.check_closed(qf, tolerance)
        vres = float(np.abs(self.delta.closure_jacobian(qf) @ vf).max())
        if vres > tolerance:
            raise ClosureViolationError(vres, tolerance, "velocity")
        if self._motors is not None:
            self.q, self.v = self._motors.check_state(qf, vf, tolerance)
        else:
            self.q, self.v = qf.copy(), vf.copy()
        self._broken = None

    def set_payload(self, payload: Payload | None) -> None:
        """Fix a payload to the platform (``None`` removes it); takes effect at the next step."""
        check_payload(payload)
        base = self._platform_inertia
        self.model.inertias[self._platform_joint] = (
            base if payload is None or payload.mass == 0.0 else base + payload.pin_inertia()
        )
        self.payload = payload

    def actuated_position(self) -> Array:
        """Motor angles [rad]."""
        self._live()
        return self.q[self._motor_q]  # a copy (index arrays copy)

    def actuated_velocity(self) -> Array:
        """Motor velocities [rad/s]."""
        self._live()
        return self.v[self._motor_v]  # a copy (index arrays copy)

    def measure(self) -> tuple[Array, Array]:
        """(angles [rad], velocities [rad/s]) as the encoders report them."""
        self._live()
        q, dq = self.q[self._motor_q], self.v[self._motor_v]  # indexing copies
        if self.encoder is None:
            return q, dq
        return self.encoder(q, dq)

    def platform_position(self) -> Array:
        """Platform centre X [m] of the tree (:meth:`DeltaModel.platform_position`)."""
        self._live()
        return self.delta.platform_position(self.q)

    def closure_residual(self) -> float:
        """Largest closure position residual [m] of the plant's state."""
        self._live()
        return float(np.abs(self.delta.closure_residual(self.q)).max())

    # --------------------------------------------------------------- dynamics

    def constraint_forces(self) -> Array:
        """Forces of the six ball joints at the last dynamics call, (6, 3) [N], each in its
        rod-tip frame (Pinocchio's LOCAL), as ``data.lambda_c``;
        tests/dynamics/test_inverse_dynamics.py checks them against
        :meth:`DeltaModel.inverse_dynamics`'s ``closure_forces``."""
        forces: Array = np.array(self.data.lambda_c).reshape(-1, 3).copy()  # pinocchio is untyped
        return forces

    def _friction(self, v: Array) -> Array:
        """Friction torques on every joint [N m, N] at the joint velocities v."""
        fr = self.friction
        assert fr is not None
        out = -fr.passive_viscous * v if fr.passive_viscous > 0.0 else np.zeros(self.model.nv)
        out[self._motor_v] = fr.torque(v[self._motor_v].tolist())
        return out

    def acceleration(self, q: Array, v: Array, tau: Array) -> Array:
        """Joint accelerations (21,) [rad/s^2, m/s^2] of the constrained dynamics under
        motor torques tau (3,) [N m], friction included."""
        full = np.zeros(self.model.nv)
        full[self._motor_v] = tau
        if self.friction is not None:
            full += self._friction(v)
        return self.integ.acceleration(q, v, full)

    def step(self, tau: ArrayLike) -> None:
        """Advance by dt with the motor torques tau [N m] held (zero-order hold)."""
        self._live()
        t = check_torque(tau, self.time)
        if self.torque_limit is not None:
            t = np.clip(t, -self.torque_limit, self.torque_limit)
        self.last_tau = t
        full = self._tau
        full[self._motor_v] = t
        if self._motors is not None:
            fr = self._friction if self.friction is not None else None
            self._step_motors(lambda q, v: full if fr is None else full + fr(v))
            return
        if self.friction is None and self._euclidean:
            self.q, self.v, status = self.integ.step_held(self.q, self.v, full, *self._range)
            if status == FINITE_OK:  # the checks of _after_step passed: the rest of it
                self.steps = n = self.steps + 1
                self.time += self.dt
                if self.projection_every and n % self.projection_every == 0:
                    self.project()
                if n % self.check_every == 0:
                    self._check_divergence()
                return
        elif self.friction is None:
            self.q, self.v = self.integ.step(self.q, self.v, full)
        else:
            fric = self._friction
            self.q, self.v = self.integ.step(self.q, self.v, None, lambda q, v: full + fric(v))
        self._after_step()

    def step_feedback(self, law: Callable[[Array, Array], ArrayLike]) -> None:
        """Advance by dt under the motor torque law tau = law(q_act, dq_act) [N m],
        evaluated at every stage of the scheme (no zero-order hold)."""
        self._live()
        mv, mq = self._motor_v, self._motor_q

        def torque(q: Array, v: Array) -> Array:
            full = np.zeros(self.model.nv)
            full[mv] = check_torque(law(q[mq], v[mv]), self.time)
            if self.friction is not None:
                full += self._friction(v)
            return full

        if self._motors is not None:
            self._step_motors(torque)
        else:
            self.q, self.v = self.integ.step(self.q, self.v, None, torque)
            self._after_step()

    def _step_motors(self, torque: Callable[[Array, Array], Array]) -> None:
        """One step in the motor coordinates; a stage with no closed state is a divergence
        at the step's start."""
        assert self._motors is not None
        try:
            self.q, self.v = self._motors.step(self.q, self.v, torque)
        except StageFailed as exc:
            self._diverged(exc.reason)
        self._after_step()

    def _live(self) -> None:
        """Raise the divergence again if the state is the one that diverged."""
        if self._broken is not None:
            raise self._broken

    def _after_step(self) -> None:
        self.steps += 1
        self.time += self.dt
        q, v = self.q, self.v
        qs = q.tolist()
        if not math.isfinite(sum(qs) + sum(v.tolist())):  # NaN, inf (or an overflowing sum)
            self._check_finite()
        if self._limited:
            lo, hi = self._bounds
            i, j, k = self._motor_q_list
            try:
                check_range((qs[i], qs[j], qs[k]), lo, hi, self.time, q, v)
            except SimulationDivergedError as exc:
                self._broken = exc
                raise
        n = self.steps
        if self.projection_every and n % self.projection_every == 0:
            self.project()
        if n % self.check_every == 0:
            self._check_divergence()

    def project(self) -> None:
        """Put the state exactly on the closure manifold: the passive joints re-assembled
        in closed form from the motor angles, the velocity from the motor velocities."""
        if not (np.isfinite(self.q).all() and np.isfinite(self.v).all()):
            self._diverged("state is not finite")
        qa = self.q[self._motor_q]
        try:
            if self._motors is not None:  # the motor coordinates' closed state: no change
                self.q, self.v = self._motors.closed_state(qa, self.v[self._motor_v])
                return
            self.q = self.delta.assemble(qa)
            self.v = self.delta.assemble_velocity(self.q, self.v[self._motor_v])
        except Exception as exc:  # noqa: BLE001 - any failure here means the run left the model
            self._diverged(f"projection failed: {exc}")

    def _check_finite(self) -> None:
        """:class:`SimulationDivergedError` if the state holds NaN or inf."""
        if not (np.isfinite(self.q).all() and np.isfinite(self.v).all()):
            self._diverged("state is not finite")

    def _check_divergence(self) -> None:
        self._check_finite()
        res = self.closure_residual()
        if not res <= self.divergence_residual:
            self._diverged(f"closure residual {res:.3e} m > {self.divergence_residual:.1e} m")

    def _diverged(self, reason: str) -> None:
        self._broken = SimulationDivergedError(self.time, self.q, self.v, reason)
        raise self._broken

    # ------------------------------------------------- analysis (not the hot path)

    def energy(self) -> tuple[float, float]:
        """(kinetic, gravity potential) energy [J] of the current state (armature included)."""
        self._live()
        m, d = self.model, self.data
        mass = pin.crba(m, d, self.q)
        mass = np.triu(mass) + np.triu(mass, 1).T
        kinetic = 0.5 * float(self.v @ mass @ self.v)
        potential = float(pin.computePotentialEnergy(m, d, self.q))
        return kinetic, potential

    def inverse_dynamics(
        self, q_act: ArrayLike, dq_act: ArrayLike, ddq_act: ArrayLike
    ) -> tuple[Array, Array]:
        """Constrained inverse dynamics: the motor torques tau (3,) [N m] that produce the
        motor accelerations ddq_act [rad/s^2], and the closure forces f (18,) [N] (world axes).

        With G the closed-loop velocity map (v = G dq) and the tree's RNEA torques tau_t
        at the closed accelerations, the passive joints carry no torque, so
        Jc_p^T f = tau_t,p and tau = tau_t,a - Jc_a^T f.
        """
        dm, m, d = self.delta, self.model, self.data
        q = dm.assemble(q_act)
        v = dm.assemble_velocity(q, dq_act)
        dd = vector("ddq_act", ddq_act, 3, "rad/s^2")
        jc = dm.closure_jacobian(q)
        drift = dm.closure_drift(q, v)
        a = np.zeros(m.nv)
        a[dm.motor_v] = dd
        a[dm.passive_v] = -np.linalg.solve(jc[:, dm.passive_v], drift + jc[:, dm.motor_v] @ dd)
        tau_tree = pin.rnea(m, d, q, v, a)
        f = np.linalg.solve(jc[:, dm.passive_v].T, tau_tree[dm.passive_v])
        tau = tau_tree[dm.motor_v] - jc[:, dm.motor_v].T @ f
        return tau, f

    def reduced_mass_matrix(self, q_act: ArrayLike) -> Array:
        """G^T M G (3, 3) [kg m^2]: the joint-space mass matrix of the closed loop."""
        q = self.delta.assemble(q_act)
        g = self.delta.passive_velocity_map(q)
        mass = pin.crba(self.model, self.data, q)
        mass = np.triu(mass) + np.triu(mass, 1).T
        m_act: Array = g.T @ mass @ g  # pinocchio is untyped, numpy's .T Any at py3.10
        return m_act

    def reduced_gravity(self, q_act: ArrayLike) -> Array:
        """G^T g(q) (3,) [N m]: the motor torques that hold the closed loop still."""
        q = self.delta.assemble(q_act)
        g = self.delta.passive_velocity_map(q)
        g_act: Array = g.T @ pin.computeGeneralizedGravity(self.model, self.data, q)  # as above
        return g_act

    def forward_dynamics(self, q_act: ArrayLike, dq_act: ArrayLike, tau: ArrayLike) -> Array:
        """Motor accelerations [rad/s^2] at a closed state under motor torques tau [N m]."""
        q = self.delta.assemble(q_act)
        v = self.delta.assemble_velocity(q, dq_act)
        a = self.acceleration(q, v, check_torque(tau, self.time))
        ddq_act: Array = a[self._motor_v].copy()  # numpy's copy() is Any at py3.10
        return ddq_act
