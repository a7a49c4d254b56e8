"""Fixed-step integration of Pinocchio's (constrained) forward dynamics for any model.

This is the generic core of :class:`~delta_pin.plant.FullPlant`: nothing here knows
about the Delta, so it is tested on example-robot-data's double pendulum against
plain Pinocchio (``tests/test_integrator.py``).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Literal

import pinocchio as pin

from ..errors import InvalidParameterError
from ..typing import Array

__all__ = ["ConstrainedIntegrator", "INTEGRATORS", "default_baumgarte"]

Integrator = Literal["semi-implicit", "midpoint", "rk4"]
INTEGRATORS: tuple[str, ...] = ("semi-implicit", "midpoint", "rk4")
_EVALUATIONS = {"semi-implicit": 1, "midpoint": 2, "rk4": 4}


def default_baumgarte(dt: float) -> tuple[float, float]:
    """Baumgarte gains (Kp [1/s^2], Kd [1/s]) for step dt: a critically damped closure
    error (Kd = 2 sqrt(Kp)) with a time constant of 20 steps (Kd dt = 0.1), fast
    enough to cancel drift and far from the explicit stability limit Kd dt ~ 2."""
    kd = 0.1 / dt
    return (0.25 * kd * kd, kd)


class ConstrainedIntegrator:
    """Advance (q, v) of a Pinocchio model under joint torques, with rigid constraints.

    Args:
        model: the Pinocchio model (the integrator keeps a reference: edit its
            inertias to change a payload).
        constraints: ``RigidConstraintModel`` s (any sequence); empty: plain ``aba``.
            They are copied and given the Baumgarte gains.
        dt: step [s].
        integrator: ``"rk4"`` (classical fourth order on (q, v), 4 dynamics calls a
            step), ``"midpoint"`` (explicit midpoint, second order, 2 calls) or
            ``"semi-implicit"`` (symplectic Euler: v += dt a, q = q (+) dt v; 1 call).
        baumgarte: (Kp, Kd) closure stabilisation gains, default :func:`default_baumgarte`.
        proximal: (accuracy, mu, max_iter) of ``pin.ProximalSettings``.

    Configurations are advanced with ``pin.integrate``, except when every joint is a
    one-dof revolute or prismatic joint (nq = nv), where q (+) dv is q + dv.
    """

    def __init__(
        self,
        model: pin.Model,
        constraints: object = (),
        *,
        dt: float = 1e-3,
        integrator: Integrator = "rk4",
        baumgarte: tuple[float, float] | None = None,
        proximal: tuple[float, float, int] = (1e-12, 1e-10, 10),
    ) -> None:
        if not (isinstance(dt, (int, float)) and math.isfinite(dt) and dt > 0.0):
            raise InvalidParameterError("dt", dt, "must be a finite step > 0 [s]")
        if integrator not in INTEGRATORS:
            raise InvalidParameterError("integrator", integrator, f"one of {INTEGRATORS}")
        self.dt = float(dt)
        self.integrator = integrator
        self.model = model
        self.data = model.createData()
        gains = default_baumgarte(self.dt) if baumgarte is None else baumgarte
        try:
            kp, kd = (float(g) for g in gains)
        except (TypeError, ValueError) as exc:
            raise InvalidParameterError("baumgarte", baumgarte, "two gains (Kp, Kd) >= 0") from exc
        if not (math.isfinite(kp) and math.isfinite(kd) and kp >= 0.0 and kd >= 0.0):
            raise InvalidParameterError("baumgarte", baumgarte, "two finite gains >= 0")
        self.baumgarte = (kp, kd)
        valid = "(accuracy > 0, mu >= 0, max_iter >= 1)"
        try:
            acc, mu, iters = (float(proximal[0]), float(proximal[1]), int(proximal[2]))
        except (TypeError, ValueError, IndexError) as exc:
            raise InvalidParameterError("proximal", proximal, valid) from exc
        if len(proximal) != 3 or not (acc > 0.0 and mu >= 0.0 and iters >= 1):
            raise InvalidParameterError("proximal", proximal, valid)
        self.proximal = pin.ProximalSettings(float(acc), float(mu), int(iters))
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
        self.euclidean = model.nq == model.nv and all(
            j.nq == 1 and j.nv == 1 for j in model.joints[1:]
        )

    @property
    def evaluations_per_step(self) -> int:
        """Dynamics calls per step (1, 2 or 4)."""
        return _EVALUATIONS[self.integrator]

    def acceleration(self, q: Array, v: Array, tau: Array) -> Array:
        """Joint accelerations; a view into Pinocchio's data (copy it to keep it)."""
        if self.constrained:
            return pin.constraintDynamics(
                self.model,
                self.data,
                q,
                v,
                tau,
                self.constraint_models,
                self.constraint_datas,
                self.proximal,
            )
        return pin.aba(self.model, self.data, q, v, tau)

    def _move(self, q: Array, dv: Array) -> Array:
        return q + dv if self.euclidean else pin.integrate(self.model, q, dv)

    def step(
        self,
        q: Array,
        v: Array,
        tau: Array | None = None,
        torque: Callable[[Array, Array], Array] | None = None,
    ) -> tuple[Array, Array]:
        """One step from (q, v) under joint torques (held); returns the new (q, v).

        ``torque`` (optional) is a function (q, v) -> joint torques evaluated at
        each stage (velocity-dependent friction); else ``tau`` is used.
        """
        dt = self.dt
        if torque is None and self.euclidean and self.constrained:
            return self._step_lean(q, v, tau)
        acc = self.acceleration
        f = (lambda qq, vv: tau) if torque is None else torque
        if self.integrator == "semi-implicit":
            v_new = v + dt * acc(q, v, f(q, v))
            return self._move(q, dt * v_new), v_new
        h = 0.5 * dt
        if self.integrator == "midpoint":
            k1 = acc(q, v, f(q, v))
            q2, v2 = self._move(q, h * v), v + h * k1
            k2 = acc(q2, v2, f(q2, v2))
            return self._move(q, dt * v2), v + dt * k2
        k1 = acc(q, v, f(q, v)).copy()
        q2, v2 = self._move(q, h * v), v + h * k1
        k2 = acc(q2, v2, f(q2, v2)).copy()
        q3, v3 = self._move(q, h * v2), v + h * k2
        k3 = acc(q3, v3, f(q3, v3)).copy()
        q4, v4 = self._move(q, dt * v3), v + dt * k3
        k4 = acc(q4, v4, f(q4, v4))
        q_new = self._move(q, (dt / 6.0) * (v + 2.0 * v2 + 2.0 * v3 + v4))
        v_new = v + (dt / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        return q_new, v_new

    def _step_lean(self, q: Array, v: Array, tau: Array) -> tuple[Array, Array]:
        """The same schemes for the common case (constant torque, q (+) dv = q + dv,
        closures): direct calls, no per-stage closures. The hot path of the plant."""
        dt, m, d = self.dt, self.model, self.data
        cms, cds, prox = self.constraint_models, self.constraint_datas, self.proximal
        cd = pin.constraintDynamics
        if self.integrator == "semi-implicit":
            v_new = v + dt * cd(m, d, q, v, tau, cms, cds, prox)
            return q + dt * v_new, v_new
        h = 0.5 * dt
        if self.integrator == "midpoint":
            v2 = v + h * cd(m, d, q, v, tau, cms, cds, prox)
            k2 = cd(m, d, q + h * v, v2, tau, cms, cds, prox)
            return q + dt * v2, v + dt * k2
        k1 = cd(m, d, q, v, tau, cms, cds, prox).copy()
        v2 = v + h * k1
        k2 = cd(m, d, q + h * v, v2, tau, cms, cds, prox).copy()
        v3 = v + h * k2
        k3 = cd(m, d, q + h * v2, v3, tau, cms, cds, prox).copy()
        v4 = v + dt * k3
        k4 = cd(m, d, q + dt * v3, v4, tau, cms, cds, prox)
        q_new = q + (dt / 6.0) * (v + 2.0 * (v2 + v3) + v4)
        v_new = v + (dt / 6.0) * (k1 + 2.0 * (k2 + k3) + k4)
        return q_new, v_new
