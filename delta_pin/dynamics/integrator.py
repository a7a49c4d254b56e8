"""Pinocchio's (constrained) forward dynamics of any model, stepped by :mod:`.schemes`.

The generic core of :class:`~delta_pin.dynamics.full_plant.FullPlant`: nothing here
knows about the Delta (tests/dynamics/test_integrator.py checks it on a double pendulum).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
import pinocchio as pin

from ..defaults import PLANT_DT_MAX_S
from ..errors import InvalidParameterError
from ..jit import compile_module
from ..typing import Array
from ..validation import choice, non_negative, numbers, positive, positive_int
from . import stages
from .schemes import ARRAYS, EVALUATIONS, INTEGRATORS, SCHEMES, Integrator, Space

__all__ = ["ConstrainedIntegrator", "INTEGRATORS", "default_baumgarte"]


def default_baumgarte(dt: float) -> tuple[float, float]:
    """Baumgarte gains (Kp [1/s^2], Kd [1/s]) for step dt [s]: critically damped
    (Kd = 2 sqrt(Kp)) with Kd dt = 0.1, a time constant of 20 steps."""
    kd = 0.1 / dt
    return (0.25 * kd * kd, kd)


class ConstrainedIntegrator:
    """Advance (q, v) of a Pinocchio model under joint torques, with rigid constraints.

    Args:
        model: the Pinocchio model (kept by reference: edit its inertias to change a payload).
        constraints: ``RigidConstraintModel`` s (any sequence), copied and given the
            Baumgarte gains; empty: plain ``aba``.
        dt: step [s].
        integrator: a scheme of :data:`INTEGRATORS` (:mod:`.schemes`).
        baumgarte: (Kp [1/s^2], Kd [1/s]) closure stabilisation, default :func:`default_baumgarte`.
        proximal: (accuracy, mu, max_iter) of ``pin.ProximalSettings``.

    Configurations move with ``pin.integrate``, or q + dv when every joint is a one-dof
    revolute or prismatic joint (nq = nv).
    """

    def __init__(
        self,
        model: pin.Model,
        constraints: object = (),
        *,
        dt: float = PLANT_DT_MAX_S,
        integrator: Integrator = "rk4",
        baumgarte: tuple[float, float] | None = None,
        proximal: tuple[float, float, int] = (1e-12, 1e-10, 10),
    ) -> None:
        self.dt = positive("dt", dt, "s")
        self.integrator: Integrator = choice("integrator", integrator, INTEGRATORS)
        self._scheme = SCHEMES[integrator]
        self.model = model
        self.data = model.createData()
        gains = default_baumgarte(self.dt) if baumgarte is None else baumgarte
        kp, kd = (float(g) for g in numbers("baumgarte", gains, 2, "Kp 1/s^2, Kd 1/s", minimum=0.0))
        self.baumgarte = (kp, kd)
        self.proximal = _proximal(proximal)
        self.constraint_models = pin.StdVec_RigidConstraintModel()
        for cm in constraints:  # type: ignore[attr-defined]
            c = pin.RigidConstraintModel(cm)
            c.setBaumgarteCorrectorParameters(pin.BaumgarteCorrectorParameters(kp, kd))
            self.constraint_models.append(c)
        self.constraint_datas = pin.StdVec_RigidConstraintData()
        for c in self.constraint_models:
            self.constraint_datas.append(c.createData())
        self.constrained = len(self.constraint_models) > 0
        if self.constrained:
            pin.initConstraintDynamics(
                model, self.data, self.constraint_models, self.constraint_datas
            )
        euclidean = model.nq == model.nv and all(j.nq == 1 and j.nv == 1 for j in model.joints[1:])
        #: Whether q (+) h v = q + h v (every joint one-dof, revolute or prismatic): then
        #: :meth:`step_held` runs compiled between the dynamics calls.
        self.euclidean = euclidean
        self._space: Space[Array, Array] = ARRAYS if euclidean else Space(ARRAYS.axpy, self._move)
        self._tau = np.zeros(model.nv)
        self._held = self._held_acceleration()
        self._stages: Any = None  # the compiled kernels of .stages, built at the first use
        self._buffers = [np.empty(model.nv) for _ in range(6)]  # stage states (q_i, v_i)

    @property
    def evaluations_per_step(self) -> int:
        """Dynamics calls per step (1, 2 or 4)."""
        return EVALUATIONS[self.integrator]

    def acceleration(self, q: Array, v: Array, tau: Array) -> Array:
        """Joint accelerations under joint torques tau (a new array: pinocchio 4 returns
        copies, which the schemes keep; tests/dynamics/test_integrator.py checks it)."""
        acc: Array  # pinocchio is untyped
        if self.constrained:
            acc = pin.constraintDynamics(
                self.model,
                self.data,
                q,
                v,
                tau,
                self.constraint_models,
                self.constraint_datas,
                self.proximal,
            )
        else:
            acc = pin.aba(self.model, self.data, q, v, tau)
        return acc

    def step(
        self,
        q: Array,
        v: Array,
        tau: Array | None = None,
        torque: Callable[[Array, Array], Array] | None = None,
    ) -> tuple[Array, Array]:
        """One step from (q, v) under joint torques tau (held), or under the torque law
        ``torque(q, v)`` evaluated at every stage; returns the new (q, v)."""
        if torque is not None:
            acc = self._law(torque)
        elif tau is not None:
            self._tau = tau
            acc = self._held
        else:
            raise InvalidParameterError("tau", tau, "joint torques, or a torque law")
        return self._scheme(q, v, self.dt, acc, self._space)

    def step_held(
        self, q: Array, v: Array, tau: Array, iq: Any, lo: float, hi: float
    ) -> tuple[Array, Array, int]:
        """:meth:`step` under held joint torques tau, with the arithmetic between the dynamics
        calls compiled (:mod:`.stages`: the same bits); Euclidean models only
        (:attr:`euclidean`). Returns the new (q, v), new arrays, and their
        :func:`~delta_pin.dynamics.stages.state_status` for the coordinates q[iq] and the
        range [lo, hi] (-inf, inf: none)."""
        if not self.constrained:  # plain aba: the numpy schemes
            q_new, v_new = self.step(q, v, tau)
            return q_new, v_new, stages.state_status(q_new, v_new, iq, lo, hi)
        k = self._stages
        if k is None:
            k = self._stages = compile_module(stages, stages.KERNELS)
        m, d = self.model, self.data
        cms, cds, prox = self.constraint_models, self.constraint_datas, self.proximal
        cd = pin.constraintDynamics  # looked up at each call, as in _held_acceleration
        n = q.shape[0]
        q_new, v_new = np.empty(n), np.empty(n)
        name, dt = self.integrator, self.dt
        if name == "midpoint":
            q2, v2 = self._buffers[0], self._buffers[1]
            k.stage(q, v, v, cd(m, d, q, v, tau, cms, cds, prox), 0.5 * dt, q2, v2)
            a2 = cd(m, d, q2, v2, tau, cms, cds, prox)
            status = k.end_midpoint(q, v, v2, a2, dt, q_new, v_new, iq, lo, hi)
        elif name == "rk4":
            q2, v2, q3, v3, q4, v4 = self._buffers
            h = 0.5 * dt
            k1 = cd(m, d, q, v, tau, cms, cds, prox)
            k.stage(q, v, v, k1, h, q2, v2)
            k2 = cd(m, d, q2, v2, tau, cms, cds, prox)
            k.stage(q, v, v2, k2, h, q3, v3)
            k3 = cd(m, d, q3, v3, tau, cms, cds, prox)
            k.stage(q, v, v3, k3, dt, q4, v4)
            k4 = cd(m, d, q4, v4, tau, cms, cds, prox)
            status = k.end_rk4(q, v, k1, k2, k3, k4, dt, q_new, v_new, iq, lo, hi)
        else:
            a1 = cd(m, d, q, v, tau, cms, cds, prox)
            status = k.end_semi_implicit(q, v, a1, dt, q_new, v_new, iq, lo, hi)
        return q_new, v_new, int(status)

    def _law(self, torque: Callable[[Array, Array], Array]) -> Callable[[Array, Array], Array]:
        """The acceleration under the torque law torque(q, v)."""
        accel = self.acceleration
        return lambda q, v: accel(q, v, torque(q, v))

    def _held_acceleration(self) -> Callable[[Array, Array], Array]:
        """The acceleration under the held torques ``self._tau``, by direct calls (the hot
        path; ``pin`` is looked up at each call, so a benchmark may instrument it)."""
        m, d = self.model, self.data
        if not self.constrained:
            return lambda q, v: pin.aba(m, d, q, v, self._tau)
        cms, cds, prox = self.constraint_models, self.constraint_datas, self.proximal
        return lambda q, v: pin.constraintDynamics(m, d, q, v, self._tau, cms, cds, prox)

    def _move(self, q: Array, h: float, v: Array) -> Array:
        q_next: Array = pin.integrate(self.model, q, h * v)  # pinocchio is untyped
        return q_next


def _proximal(value: tuple[float, float, int]) -> pin.ProximalSettings:
    """``pin.ProximalSettings`` from (accuracy > 0, mu >= 0, max_iter >= 1)."""
    valid = "(accuracy > 0, mu >= 0, max_iter an integer >= 1)"
    try:
        accuracy, mu, max_iter = value
        return pin.ProximalSettings(
            positive("proximal", accuracy),
            non_negative("proximal", mu),
            positive_int("proximal", max_iter),
        )
    except (TypeError, ValueError) as exc:
        raise InvalidParameterError("proximal", value, valid) from exc
