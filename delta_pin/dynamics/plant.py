"""Plants: the full closed-loop multibody Delta (Pinocchio) and the paper's simplified model.

Both take three motor torques [N m] and advance by a fixed step; both expose the
actuated angles and velocities a controller measures. :class:`FullPlant`
simulates the 21-joint cut tree with its six ball-joint closures through
``pin.constraintDynamics`` (proximal solver, Baumgarte stabilisation), keeps the
closures by an exact closed-form projection every few steps, and can carry a
payload, joint friction, motor torque limits and encoder quantisation and noise.
:class:`SimplifiedPlant` integrates :class:`~delta_pin.paper_model.PaperModel`.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike

from ..errors import (
    ClosureViolationError,
    InvalidInputError,
    InvalidParameterError,
    SimulationDivergedError,
)
from ..robot import kinematics as kin
from ..robot.model import DeltaModel, MassModel
from ..robot.parameters import DeltaParameters
from ..typing import Array
from .integrator import INTEGRATORS, ConstrainedIntegrator, Integrator, default_baumgarte
from .paper_model import PaperModel

__all__ = [
    "Payload",
    "Friction",
    "Encoder",
    "Plant",
    "FullPlant",
    "SimplifiedPlant",
    "INTEGRATORS",
]


def _vec3(value: ArrayLike, name: str) -> Array:
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InvalidParameterError(name, value, "a number or three numbers") from exc
    if arr.shape == ():
        arr = np.full(3, float(arr))
    if arr.shape != (3,):
        raise InvalidParameterError(name, value, "a number or three numbers")
    if not np.isfinite(arr).all():
        raise InvalidParameterError(name, value, "must be finite")
    return arr


@dataclass(frozen=True)
class Payload:
    """A rigid load fixed to the platform.

    mass [kg] (>= 0); com [m]: its centre of mass in the platform frame;
    inertia [kg m^2]: its rotational inertia about its centre of mass (3x3).
    The paper's scenario 2 carries 1 kg; the simplified model only sees the mass.
    """

    mass: float
    com: tuple[float, float, float] = (0.0, 0.0, 0.0)
    inertia: tuple[tuple[float, float, float], ...] = ((0.0,) * 3,) * 3

    def __post_init__(self) -> None:
        if not (isinstance(self.mass, (int, float)) and math.isfinite(self.mass)):
            raise InvalidParameterError("payload.mass", self.mass, "a finite number [kg]")
        if self.mass < 0.0:
            raise InvalidParameterError("payload.mass", self.mass, "must be >= 0 [kg]")
        com = np.asarray(self.com, dtype=float)
        if com.shape != (3,) or not np.isfinite(com).all():
            raise InvalidParameterError("payload.com", self.com, "three finite numbers [m]")
        ine = np.asarray(self.inertia, dtype=float)
        if ine.shape != (3, 3) or not np.isfinite(ine).all():
            raise InvalidParameterError("payload.inertia", self.inertia, "a finite 3x3 matrix")
        if not np.allclose(ine, ine.T) or np.linalg.eigvalsh(0.5 * (ine + ine.T)).min() < -1e-12:
            raise InvalidParameterError(
                "payload.inertia", self.inertia, "symmetric positive semi-definite"
            )

    @classmethod
    def box(
        cls, mass: float, size: tuple[float, float, float], com: tuple[float, float, float]
    ) -> Payload:
        """A solid box of ``size`` [m] with its centre at ``com`` (platform frame)."""
        x, y, z = size
        i = mass / 12.0 * np.diag([y * y + z * z, x * x + z * z, x * x + y * y])
        return cls(mass, com, tuple(tuple(float(v) for v in row) for row in i))

    def pin_inertia(self) -> pin.Inertia:
        return pin.Inertia(
            float(self.mass), np.asarray(self.com, float), np.asarray(self.inertia, float)
        )


@dataclass(frozen=True)
class Friction:
    """Joint friction on the motors: tau_f = -viscous dq - coulomb tanh(dq / smoothing).

    viscous [N m s/rad], coulomb [N m] (numbers or three per-motor values),
    smoothing [rad/s]: the velocity scale of the smooth Coulomb law (tanh), which
    keeps the dynamics Lipschitz for the fixed-step integrators. ``passive_viscous``
    [N m s/rad] damps the passive joints (elbows and platform joints). Off by
    default, as in the paper.
    """

    viscous: float | tuple[float, float, float] = 0.0
    coulomb: float | tuple[float, float, float] = 0.0
    smoothing: float = 1e-2
    passive_viscous: float = 0.0

    def __post_init__(self) -> None:
        for name in ("viscous", "coulomb"):
            arr = _vec3(getattr(self, name), f"friction.{name}")
            if (arr < 0.0).any():
                raise InvalidParameterError(f"friction.{name}", getattr(self, name), "must be >= 0")
        _positive_or_none("friction.smoothing", self.smoothing, "rad/s")
        _non_negative("friction.passive_viscous", self.passive_viscous, "N m s/rad")

    @property
    def active(self) -> bool:
        return bool(
            _vec3(self.viscous, "viscous").any()
            or _vec3(self.coulomb, "coulomb").any()
            or self.passive_viscous > 0.0
        )


@dataclass
class Encoder:
    """Motor encoders: quantisation and white noise on the measured angles.

    resolution [rad]: quantisation step (``None``: exact), e.g. 2 pi / 2**17 for
    a 17-bit encoder. noise [rad]: standard deviation of Gaussian noise on the
    angle; velocity_noise [rad/s]: on the velocity. ``seed`` makes runs repeatable.
    Off by default.
    """

    resolution: float | None = None
    noise: float = 0.0
    velocity_noise: float = 0.0
    seed: int = 0
    _rng: np.random.Generator = field(init=False, repr=False)

    def __post_init__(self) -> None:
        _positive_or_none("encoder.resolution", self.resolution, "rad")
        _non_negative("encoder.noise", self.noise, "rad")
        _non_negative("encoder.velocity_noise", self.velocity_noise, "rad/s")
        self.reset()

    def reset(self) -> None:
        self._rng = np.random.default_rng(self.seed)

    def __call__(self, q: Array, dq: Array) -> tuple[Array, Array]:
        qm = q.copy()
        dqm = dq.copy()
        if self.noise > 0.0:
            qm += self._rng.normal(0.0, self.noise, 3)
        if self.velocity_noise > 0.0:
            dqm += self._rng.normal(0.0, self.velocity_noise, 3)
        if self.resolution is not None:
            qm = np.round(qm / self.resolution) * self.resolution
        return qm, dqm


class Plant(Protocol):
    """What a closed-loop run needs from a plant (both plants satisfy it)."""

    dt: float
    time: float

    def reset(self, q_act: ArrayLike, dq_act: ArrayLike | None = None) -> None: ...

    def step(self, tau: ArrayLike) -> None: ...

    def measure(self) -> tuple[Array, Array]: ...

    def actuated_position(self) -> Array: ...

    def actuated_velocity(self) -> Array: ...

    def platform_position(self) -> Array: ...

    def set_payload(self, payload: Payload | None) -> None: ...


def _positive_or_none(name: str, value: object, unit: str) -> float | None:
    """A finite number > 0, or None; :class:`InvalidParameterError` naming it otherwise."""
    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not value > 0.0:
        raise InvalidParameterError(name, value, f"a finite number > 0 [{unit}] or None")
    if not math.isfinite(value):
        raise InvalidParameterError(name, value, f"a finite number > 0 [{unit}] or None")
    return float(value)


def _non_negative(name: str, value: object, unit: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not value >= 0.0:
        raise InvalidParameterError(name, value, f"a finite number >= 0 [{unit}]")
    if not math.isfinite(value):
        raise InvalidParameterError(name, value, f"a finite number >= 0 [{unit}]")
    return float(value)


def _check_dt(dt: float) -> float:
    if not (isinstance(dt, (int, float)) and math.isfinite(dt) and dt > 0.0):
        raise InvalidParameterError("dt", dt, "must be a finite step > 0 [s]")
    return float(dt)


def _as_motor(value: ArrayLike, name: str, unit: str) -> Array:
    """Three finite numbers (one per motor), or :class:`InvalidInputError` naming them."""
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InvalidInputError(name, value, f"three finite numbers [{unit}]") from exc
    if arr.shape != (3,) or not np.isfinite(arr).all():
        raise InvalidInputError(name, value, f"three finite numbers [{unit}]")
    return arr


def _check_tau(tau: ArrayLike, time: float) -> Array:
    arr = np.asarray(tau, dtype=float)
    if arr.shape != (3,):
        raise InvalidInputError(
            "tau", tau, f"expected three motor torques [N m], shape {arr.shape}"
        )
    if not (math.isfinite(arr[0]) and math.isfinite(arr[1]) and math.isfinite(arr[2])):
        raise InvalidInputError("tau", tau, f"motor torques must be finite (t={time:.6f} s)")
    return arr


class FullPlant:
    """The full closed-loop Delta: Pinocchio's constrained dynamics on the cut tree.

    Args:
        model: a :class:`DeltaModel` (default: ``DeltaModel.load(params, mass_model)``);
            the plant works on its own copy of the Pinocchio model (payloads edit it).
        params: robot parameters when ``model`` is not given.
        mass_model: ``"distributed"`` (default, rods with their own inertia) or
            ``"lumped"`` (the paper's assumptions).
        dt: integration step [s].
        integrator: ``"rk4"`` (default: four dynamics calls a step, fourth order;
            measured closure drift 1e-11 m over a moving 5 s run at dt = 1 ms),
            ``"midpoint"`` (two calls, second order: the fastest at a 1e-6 rad
            accuracy, see benchmarks/bench_mujoco.py) or
            ``"semi-implicit"`` (symplectic Euler: one call a step, first order; its
            position update leaves the curved closure manifold by O(dt^2 v^2 / l) a
            step, 1e-7 m at 1 ms, which Baumgarte bounds but cannot remove).
        baumgarte: (Kp [1/s^2], Kd [1/s]) of the closures' Baumgarte stabilisation:
            the constraint solver asks for a relative acceleration -Kp e - Kd de/dt.
            Default: :meth:`default_baumgarte`.
        projection_every: every so many steps, put the state back on the closure
            manifold exactly: the passive joints are re-assembled in closed form from
            the actuated angles and the velocity is projected on the null space of
            the closure Jacobian (0, the default, disables it; RK4 with Baumgarte
            needs none). The actuated state is not changed.
        proximal: (accuracy, mu, max_iter) of ``pin.ProximalSettings``; mu > 0 keeps
            the solver regular near singular constraint sets.
        friction, torque_limit [N m] (symmetric saturation), encoder: see the classes.
        check_every: every so many steps, check the state is finite and on the
            manifold (else :class:`SimulationDivergedError`).
        divergence_residual: closure residual [m] taken as divergence.
    """

    def __init__(
        self,
        model: DeltaModel | None = None,
        *,
        params: DeltaParameters | None = None,
        mass_model: MassModel = "distributed",
        dt: float = 1e-3,
        integrator: Integrator = "rk4",
        baumgarte: tuple[float, float] | None = None,
        projection_every: int = 0,
        proximal: tuple[float, float, int] = (1e-12, 1e-10, 10),
        friction: Friction | None = None,
        torque_limit: float | None = None,
        encoder: Encoder | None = None,
        check_every: int = 100,
        divergence_residual: float = 1e-4,
    ) -> None:
        self.dt = _check_dt(dt)
        self.integrator = integrator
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
            baumgarte=baumgarte,
            proximal=proximal,
        )
        self.data = self.integ.data
        self.baumgarte = self.integ.baumgarte
        self.proximal = self.integ.proximal
        self.constraint_models = self.integ.constraint_models
        self.constraint_datas = self.integ.constraint_datas
        if not (isinstance(projection_every, int) and projection_every >= 0):
            raise InvalidParameterError("projection_every", projection_every, "an integer >= 0")
        self.projection_every = projection_every
        if not (isinstance(check_every, int) and check_every >= 1):
            raise InvalidParameterError("check_every", check_every, "an integer >= 1")
        self.check_every = check_every
        if divergence_residual is None:
            raise InvalidParameterError("divergence_residual", None, "a finite number > 0 [m]")
        self.divergence_residual = float(
            _positive_or_none("divergence_residual", divergence_residual, "m")  # type: ignore[arg-type]
        )
        self.friction = friction if friction is not None and friction.active else None
        if self.friction is not None:
            self._viscous = _vec3(self.friction.viscous, "friction.viscous")
            self._coulomb = _vec3(self.friction.coulomb, "friction.coulomb")
        self.torque_limit = _positive_or_none("torque_limit", torque_limit, "N m")
        self.encoder = encoder
        self._motor_v = model.motor_v
        self._motor_q = model.motor_q
        self._platform_joint = model.platform_joint
        self._platform_inertia = self.model.inertias[self._platform_joint].copy()
        self._tau = np.zeros(self.model.nv)
        self.payload: Payload | None = None
        self.time = 0.0
        self.steps = 0
        self.q = model.assemble(np.zeros(3))
        self.v = np.zeros(self.model.nv)
        self.last_tau = np.zeros(3)

    default_baumgarte = staticmethod(default_baumgarte)

    # ------------------------------------------------------------------ state

    def reset(self, q_act: ArrayLike, dq_act: ArrayLike | None = None, time: float = 0.0) -> None:
        """Put the robot at actuated angles q_act [rad] (velocities dq_act [rad/s]), closed."""
        self.q = self.delta.assemble(q_act)
        self.v = (
            np.zeros(self.model.nv)
            if dq_act is None
            else self.delta.assemble_velocity(self.q, dq_act)
        )
        self.time = float(time)
        self.steps = 0
        if self.encoder is not None:
            self.encoder.reset()

    def reset_to_position(self, x: ArrayLike, time: float = 0.0) -> None:
        """Put the platform at rest at X [m]."""
        self.reset(kin.inverse_kinematics(x, self.params), None, time)

    def set_state(self, q: ArrayLike, v: ArrayLike, tolerance: float = 1e-6) -> None:
        """Set the full state; :class:`ClosureViolationError` if off the manifold."""
        qf = self.delta._check_q(q)
        vf = np.asarray(v, dtype=float)
        if vf.shape != (self.model.nv,) or not np.isfinite(vf).all():
            raise InvalidInputError(
                "v", v, f"expected a finite velocity of shape ({self.model.nv},)"
            )
        self.delta.check_closed(qf, tolerance)
        vres = float(np.abs(self.delta.closure_jacobian(qf) @ vf).max())
        if vres > tolerance:
            raise ClosureViolationError(vres, tolerance, "velocity")
        self.q, self.v = qf.copy(), vf.copy()

    def set_payload(self, payload: Payload | None) -> None:
        """Fix a payload to the platform (``None`` removes it); takes effect at the next step."""
        base = self._platform_inertia
        self.model.inertias[self._platform_joint] = (
            base if payload is None or payload.mass == 0.0 else base + payload.pin_inertia()
        )
        self.payload = payload

    def actuated_position(self) -> Array:
        """Motor angles [rad]."""
        return self.q[self._motor_q].copy()

    def actuated_velocity(self) -> Array:
        """Motor velocities [rad/s]."""
        return self.v[self._motor_v].copy()

    def measure(self) -> tuple[Array, Array]:
        """(angles, velocities) as the encoders report them."""
        q, dq = self.q[self._motor_q], self.v[self._motor_v]
        if self.encoder is None:
            return q.copy(), dq.copy()
        return self.encoder(q, dq)

    def platform_position(self) -> Array:
        """Platform centre X [m] from the tree's forward kinematics (its frame only)."""
        m, d = self.model, self.data
        pin.forwardKinematics(m, d, self.q)
        return pin.updateFramePlacement(m, d, self.delta.platform_frame).translation.copy()

    def platform_pose(self) -> pin.SE3:
        return self.delta.platform_pose(self.q)

    def closure_residual(self) -> float:
        """Largest closure position residual [m]."""
        return float(np.abs(self.delta.closure_residual(self.q)).max())

    def constraint_forces(self) -> Array:
        """Forces of the six ball joints at the last dynamics call, (6, 3) [N], each in the
        rod-tip frame (Pinocchio's LOCAL), as ``data.lambda_c``."""
        return np.array(self.data.lambda_c).reshape(-1, 3).copy()

    # --------------------------------------------------------------- dynamics

    def _friction(self, v: Array) -> Array:
        """Friction torques on every joint [N m, N] at velocity v."""
        fr = self.friction
        assert fr is not None
        out = np.zeros(self.model.nv)
        if fr.passive_viscous > 0.0:
            out -= fr.passive_viscous * v
            out[self._motor_v] = 0.0
        dq = v[self._motor_v]
        out[self._motor_v] -= self._viscous * dq + self._coulomb * np.tanh(dq / fr.smoothing)
        return out

    def acceleration(self, q: Array, v: Array, tau: Array) -> Array:
        """Joint accelerations (21,) [rad/s^2, m/s^2] of the constrained dynamics under
        motor torques tau (3,) [N m] (friction included)."""
        full = np.zeros(self.model.nv)
        full[self._motor_v] = tau
        if self.friction is not None:
            full += self._friction(v)
        return self.integ.acceleration(q, v, full).copy()

    def step(self, tau: ArrayLike) -> None:
        """Advance by dt with the motor torques tau [N m] held (zero-order hold)."""
        t = _check_tau(tau, self.time)
        if self.torque_limit is not None:
            t = np.clip(t, -self.torque_limit, self.torque_limit)
        self.last_tau = t
        full = self._tau
        full[self._motor_v] = t
        if self.friction is None:
            self.q, self.v = self.integ.step(self.q, self.v, full)
        else:
            fric = self._friction
            self.q, self.v = self.integ.step(self.q, self.v, full, lambda q, v: full + fric(v))
        self._after_step()

    def _after_step(self) -> None:
        self.steps += 1
        self.time += self.dt
        n = self.steps
        if self.projection_every and n % self.projection_every == 0:
            self.project()
        if n % self.check_every == 0:
            self._check_divergence()

    def advance(self, tau: ArrayLike, duration: float) -> None:
        """Hold tau [N m] for ``duration`` [s] (a whole number of steps, rounded)."""
        for _ in range(max(1, round(duration / self.dt))):
            self.step(tau)

    def step_feedback(self, law: Callable[[Array, Array], ArrayLike]) -> None:
        """Advance by dt under a continuous-time motor torque law tau = law(q_act, dq_act),
        evaluated at every integrator stage (no zero-order hold): for conservative or
        analytic inputs, e.g. the energy test's spring."""
        mv, mq = self._motor_v, self._motor_q

        def torque(q: Array, v: Array) -> Array:
            full = np.zeros(self.model.nv)
            full[mv] = _check_tau(law(q[mq], v[mv]), self.time)
            if self.friction is not None:
                full += self._friction(v)
            return full

        self.q, self.v = self.integ.step(self.q, self.v, None, torque)
        self._after_step()

    def project(self) -> None:
        """Put the state exactly back on the closure manifold (see ``projection_every``)."""
        if not (np.isfinite(self.q).all() and np.isfinite(self.v).all()):
            self._diverged("state is not finite")
        qa = self.q[self._motor_q]
        try:
            self.q = self.delta.assemble(qa)
            self.v = self.delta.assemble_velocity(self.q, self.v[self._motor_v])
        except Exception as exc:  # noqa: BLE001 - any failure here means the run left the model
            self._diverged(f"projection failed: {exc}")

    def _check_divergence(self) -> None:
        if not (np.isfinite(self.q).all() and np.isfinite(self.v).all()):
            self._diverged("state is not finite")
        res = self.closure_residual()
        if not res <= self.divergence_residual:
            self._diverged(f"closure residual {res:.3e} m > {self.divergence_residual:.1e} m")

    def _diverged(self, reason: str) -> None:
        raise SimulationDivergedError(self.time, self.q, self.v, reason)

    # ------------------------------------------------- analysis (not the hot path)

    def energy(self) -> tuple[float, float]:
        """(kinetic, gravity potential) energy [J] of the current state (armature included)."""
        m, d = self.model, self.data
        mass = pin.crba(m, d, self.q)
        mass = np.triu(mass) + np.triu(mass, 1).T
        kinetic = 0.5 * float(self.v @ mass @ self.v)
        potential = float(pin.computePotentialEnergy(m, d, self.q))
        return kinetic, potential

    def inverse_dynamics(
        self, q_act: ArrayLike, dq_act: ArrayLike, ddq_act: ArrayLike
    ) -> tuple[Array, Array]:
        """Constrained inverse dynamics: the motor torques [N m] that produce ddq_act.

        With G the closed-loop velocity map (v = G dq), the tree's joint
        accelerations a = G ddq + (closure drift term), and its RNEA torques tau_t:
        the passive joints carry no torque, so the closure forces f solve
        Jc_p^T f = tau_t,p and the motors need tau = tau_t,a - Jc_a^T f.
        Returns (tau (3,), f (18,)) with f in world axes.
        """
        dm, m, d = self.delta, self.model, self.data
        q = dm.assemble(q_act)
        v = dm.assemble_velocity(q, dq_act)
        dd = _as_motor(ddq_act, "ddq_act", "rad/s^2")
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
        return g.T @ mass @ g

    def reduced_gravity(self, q_act: ArrayLike) -> Array:
        """G^T g(q) (3,) [N m]: the motor torques that hold the closed loop still."""
        q = self.delta.assemble(q_act)
        g = self.delta.passive_velocity_map(q)
        return g.T @ pin.computeGeneralizedGravity(self.model, self.data, q)

    def forward_dynamics(self, q_act: ArrayLike, dq_act: ArrayLike, tau: ArrayLike) -> Array:
        """Motor accelerations [rad/s^2] at a closed state under motor torques tau [N m]."""
        q = self.delta.assemble(q_act)
        v = self.delta.assemble_velocity(q, dq_act)
        a = self.acceleration(q, v, _check_tau(tau, self.time))
        return a[self._motor_v].copy()


class SimplifiedPlant:
    """The paper's simplified model (Eq. 12) as a plant, integrated with RK4 or semi-implicit Euler.

    The state is (q, dq) of the three motors; a payload adds its mass to the
    platform (its centre of mass and inertia are ignored, as in the model).
    """

    def __init__(
        self,
        params: DeltaParameters | None = None,
        *,
        dt: float = 1e-3,
        integrator: Integrator = "rk4",
        torque_limit: float | None = None,
        friction: Friction | None = None,
        encoder: Encoder | None = None,
    ) -> None:
        self.model = PaperModel(params)
        self.params = self.model.params
        self.dt = _check_dt(dt)
        if integrator not in INTEGRATORS:
            raise InvalidParameterError("integrator", integrator, f"one of {INTEGRATORS}")
        self.integrator = integrator
        self.torque_limit = _positive_or_none("torque_limit", torque_limit, "N m")
        self.friction = friction if friction is not None and friction.active else None
        if self.friction is not None:
            self._viscous = _vec3(self.friction.viscous, "friction.viscous")
            self._coulomb = _vec3(self.friction.coulomb, "friction.coulomb")
        self.encoder = encoder
        self.payload: Payload | None = None
        self._m_t = self.params.m_t
        self.q = np.zeros(3)
        self.dq = np.zeros(3)
        self.time = 0.0
        self.last_tau = np.zeros(3)

    def reset(self, q_act: ArrayLike, dq_act: ArrayLike | None = None, time: float = 0.0) -> None:
        q = np.asarray(q_act, dtype=float)
        if q.shape != (3,) or not np.isfinite(q).all():
            raise InvalidInputError("q_act", q_act, "three finite angles [rad]")
        p = self.params
        if not ((q >= p.q_min - 1e-9) & (q <= p.q_max + 1e-9)).all():
            raise InvalidInputError(
                "q_act", q_act, f"the arms' range is [{p.q_min}, {p.q_max}] rad"
            )
        x = kin.forward_kinematics(q, p)  # raises if it does not assemble
        if np.abs(kin.inverse_kinematics(x, p) - q).max() > 1e-8:
            raise InvalidInputError("q_act", q_act, "not the robot's working mode (elbows out)")
        dq = np.zeros(3) if dq_act is None else np.asarray(dq_act, dtype=float)
        if dq.shape != (3,) or not np.isfinite(dq).all():
            raise InvalidInputError("dq_act", dq_act, "three finite velocities [rad/s]")
        self.q = q.copy()
        self.dq = dq.copy()
        self.time = float(time)
        if self.encoder is not None:
            self.encoder.reset()

    def reset_to_position(self, x: ArrayLike, time: float = 0.0) -> None:
        self.reset(kin.inverse_kinematics(x, self.params), None, time)

    def set_payload(self, payload: Payload | None) -> None:
        self.payload = payload
        self._m_t = self.params.m_t + (0.0 if payload is None else payload.mass)

    def _accel(self, q: list[float], dq: list[float], tau: list[float]) -> list[float]:
        if self.friction is not None:
            fr = self.friction
            tau = [
                tau[k]
                - float(self._viscous[k]) * dq[k]
                - float(self._coulomb[k]) * math.tanh(dq[k] / fr.smoothing)
                for k in range(3)
            ]
        return self.model.forward_floats(q, dq, tau, self._m_t)

    def step(self, tau: ArrayLike) -> None:
        """Advance by dt with tau [N m] held; RK4 or semi-implicit Euler on Python floats."""
        t = _check_tau(tau, self.time)
        if self.torque_limit is not None:
            t = np.clip(t, -self.torque_limit, self.torque_limit)
        self.last_tau = t
        dt = self.dt
        tl = [float(t[0]), float(t[1]), float(t[2])]
        q = [float(self.q[0]), float(self.q[1]), float(self.q[2])]
        dq = [float(self.dq[0]), float(self.dq[1]), float(self.dq[2])]
        acc = self._accel
        try:
            if self.integrator == "semi-implicit":
                a = acc(q, dq, tl)
                dq_new = [dq[k] + dt * a[k] for k in range(3)]
                q_new = [q[k] + dt * dq_new[k] for k in range(3)]
            elif self.integrator == "midpoint":
                h = 0.5 * dt
                k1 = acc(q, dq, tl)
                v2 = [dq[k] + h * k1[k] for k in range(3)]
                k2 = acc([q[k] + h * dq[k] for k in range(3)], v2, tl)
                q_new = [q[k] + dt * v2[k] for k in range(3)]
                dq_new = [dq[k] + dt * k2[k] for k in range(3)]
            else:
                h = 0.5 * dt
                k1 = acc(q, dq, tl)
                v2 = [dq[k] + h * k1[k] for k in range(3)]
                k2 = acc([q[k] + h * dq[k] for k in range(3)], v2, tl)
                v3 = [dq[k] + h * k2[k] for k in range(3)]
                k3 = acc([q[k] + h * v2[k] for k in range(3)], v3, tl)
                v4 = [dq[k] + dt * k3[k] for k in range(3)]
                k4 = acc([q[k] + dt * v3[k] for k in range(3)], v4, tl)
                c = dt * dt / 6.0
                q_new = [q[k] + dt * dq[k] + c * (k1[k] + k2[k] + k3[k]) for k in range(3)]
                dq_new = [
                    dq[k] + (dt / 6.0) * (k1[k] + 2.0 * k2[k] + 2.0 * k3[k] + k4[k])
                    for k in range(3)
                ]
        except (ArithmeticError, ValueError) as exc:
            raise SimulationDivergedError(self.time, self.q, self.dq, str(exc)) from exc
        if not all(math.isfinite(v) for v in q_new + dq_new):
            raise SimulationDivergedError(self.time, self.q, self.dq, "state is not finite")
        self.q, self.dq = np.array(q_new), np.array(dq_new)
        self.time += dt

    def advance(self, tau: ArrayLike, duration: float) -> None:
        for _ in range(max(1, round(duration / self.dt))):
            self.step(tau)

    def actuated_position(self) -> Array:
        return self.q.copy()

    def actuated_velocity(self) -> Array:
        return self.dq.copy()

    def measure(self) -> tuple[Array, Array]:
        if self.encoder is None:
            return self.q.copy(), self.dq.copy()
        return self.encoder(self.q, self.dq)

    def platform_position(self) -> Array:
        return kin.forward_kinematics(self.q, self.params)
