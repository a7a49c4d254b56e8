"""Closed-loop kinematics and inverse dynamics for any Pinocchio model with loop closures
(``RigidConstraintModel`` s): nothing here knows the Delta.

Conventions are Pinocchio's (``pin.constraintDynamics``): the constraint Jacobian J
(``pin.getConstraintsJacobian``) is expressed in each constraint's LOCAL frame (its first
joint's side), and the equations of motion read

    M(q) a + h(q, v) = S^T tau + J(q)^T lambda  (+ the external forces),

so lambda (``data.lambda_c``) is the force the constraint applies to its first body, in
that body's contact frame. The closures must hold at q (a closed configuration).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import NamedTuple

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray

from ..errors import InvalidInputError, InvalidParameterError
from ..typing import Array
from ..validation import vector

__all__ = [
    "ConstrainedInverseDynamics",
    "constraint_jacobian",
    "constraint_drift",
    "closed_loop_velocity",
    "closed_loop_acceleration",
    "constrained_inverse_dynamics",
]


class ConstrainedInverseDynamics(NamedTuple):
    """tau: the actuated joints' efforts [N m or N]; forces: lambda [N], Pinocchio's
    convention (module docstring), 3 entries per 3D constraint."""

    tau: Array
    forces: Array


def _indices(
    actuated: Sequence[int] | NDArray[np.intp], nv: int
) -> tuple[NDArray[np.intp], NDArray[np.intp]]:
    act = np.asarray(actuated, dtype=np.intp).ravel()
    if act.size == 0 or len(set(act.tolist())) != act.size or (act < 0).any() or (act >= nv).any():
        raise InvalidParameterError("actuated", actuated, f"distinct velocity indices in [0, {nv})")
    return act, np.setdiff1d(np.arange(nv), act)


def constraint_jacobian(
    model: pin.Model,
    data: pin.Data,
    constraint_models: pin.StdVec_RigidConstraintModel,
    constraint_datas: pin.StdVec_RigidConstraintData,
    q: ArrayLike,
) -> Array:
    """J(q) (constraint rows, nv), each constraint in its LOCAL frame (Pinocchio's)."""
    qf = vector("q", q, model.nq)
    pin.computeJointJacobians(model, data, qf)
    for cm, cd in zip(constraint_models, constraint_datas, strict=True):
        cm.calc(model, data, cd)
    return np.asarray(
        pin.getConstraintsJacobian(model, data, constraint_models, constraint_datas), dtype=float
    )


def constraint_drift(
    model: pin.Model,
    data: pin.Data,
    constraint_models: pin.StdVec_RigidConstraintModel,
    q: ArrayLike,
    v: ArrayLike,
) -> Array:
    """gamma(q, v) with d/dt (J v) = J a + gamma on the closure manifold [m/s^2], 3D
    (ball-joint) constraints only: R1^T (the two contact points' classical accelerations at
    a = 0, difference), R1 the first contact frame's orientation."""
    qf, vf = vector("q", q, model.nq), vector("v", v, model.nv)
    pin.forwardKinematics(model, data, qf, vf, np.zeros(model.nv))
    out = []
    for cm in constraint_models:
        if cm.type != pin.ContactType.CONTACT_3D:
            raise InvalidParameterError("constraint_models", cm.name, "3D (ball-joint) closures")
        world = []
        for joint, placement in (
            (cm.joint1_id, cm.joint1_placement),
            (cm.joint2_id, cm.joint2_placement),
        ):
            vel = placement.actInv(data.v[joint])
            w, u = vel.angular, vel.linear  # classical: spatial linear part + w x u
            acc = placement.actInv(data.a[joint]).linear + pin.skew(w) @ u
            world.append((data.oMi[joint] * placement).rotation @ acc)
        rotation = (data.oMi[cm.joint1_id] * cm.joint1_placement).rotation
        out.append(rotation.T @ (world[0] - world[1]))
    return np.concatenate(out) if out else np.zeros(0)


def _complete(
    j: Array, act: NDArray[np.intp], passive: NDArray[np.intp], known: Array, rhs: Array
) -> Array:
    """x (nv,) with x[act] = known and J x = rhs, the passive part of least norm."""
    x = np.zeros(j.shape[1])
    x[act] = known
    x[passive] = np.linalg.lstsq(j[:, passive], rhs - j[:, act] @ known, rcond=None)[0]
    return x


def closed_loop_velocity(
    model: pin.Model,
    data: pin.Data,
    constraint_models: pin.StdVec_RigidConstraintModel,
    constraint_datas: pin.StdVec_RigidConstraintData,
    q: ArrayLike,
    v_actuated: ArrayLike,
    actuated: Sequence[int] | NDArray[np.intp],
) -> Array:
    """The velocity v (nv,) with J(q) v = 0 whose actuated entries are ``v_actuated``
    (velocity indices ``actuated``); the passive part of least norm if it is not unique."""
    act, passive = _indices(actuated, model.nv)
    va = vector("v_actuated", v_actuated, act.size)
    j = constraint_jacobian(model, data, constraint_models, constraint_datas, q)
    return _complete(j, act, passive, va, np.zeros(j.shape[0]))


def closed_loop_acceleration(
    model: pin.Model,
    data: pin.Data,
    constraint_models: pin.StdVec_RigidConstraintModel,
    constraint_datas: pin.StdVec_RigidConstraintData,
    q: ArrayLike,
    v: ArrayLike,
    a_actuated: ArrayLike,
    actuated: Sequence[int] | NDArray[np.intp],
) -> Array:
    """The acceleration a (nv,) with J(q) a + gamma(q, v) = 0 whose actuated entries are
    ``a_actuated``; ``v`` must satisfy the closures (J v = 0)."""
    act, passive = _indices(actuated, model.nv)
    aa = vector("a_actuated", a_actuated, act.size)
    j = constraint_jacobian(model, data, constraint_models, constraint_datas, q)
    gamma = constraint_drift(model, data, constraint_models, q, v)
    return _complete(j, act, passive, aa, -gamma)


def constrained_inverse_dynamics(
    model: pin.Model,
    data: pin.Data,
    constraint_models: pin.StdVec_RigidConstraintModel,
    constraint_datas: pin.StdVec_RigidConstraintData,
    q: ArrayLike,
    v: ArrayLike,
    a: ArrayLike,
    actuated: Sequence[int] | NDArray[np.intp],
    fext: pin.StdVec_Force | None = None,
    tolerance: float = 1e-8,
) -> ConstrainedInverseDynamics:
    """The actuated efforts and the constraint forces that produce the closed-loop motion
    (q, v, a), the other joints passive (no effort).

    ``pin.rnea`` (with the external forces ``fext``, one ``pin.Force`` per joint in its
    LOCAL frame) gives M a + h = S^T tau + J^T lambda; its passive rows J_p^T lambda =
    rnea_p fix lambda, then tau = rnea_a - J_a^T lambda. Redundant constraints (rank(J_p) <
    rows of J) leave lambda undetermined along the null space of J_p^T: the least-norm
    lambda is returned (tau does not depend on that choice). Motions the actuated joints
    cannot produce (the passive rows leave a residual above ``tolerance`` [N m, N] relative
    to the largest generalised force) raise :class:`InvalidInputError`.
    """
    act, passive = _indices(actuated, model.nv)
    qf, vf, af = vector("q", q, model.nq), vector("v", v, model.nv), vector("a", a, model.nv)
    j = constraint_jacobian(model, data, constraint_models, constraint_datas, qf)
    tree = np.asarray(
        pin.rnea(model, data, qf, vf, af)
        if fext is None
        else pin.rnea(model, data, qf, vf, af, fext),
        dtype=float,
    )
    jp = j[:, passive]
    forces = np.linalg.lstsq(jp.T, tree[passive], rcond=None)[0]
    residual = float(np.abs(jp.T @ forces - tree[passive]).max(initial=0.0))
    if residual > tolerance * max(1.0, float(np.abs(tree).max())):
        raise InvalidInputError(
            "actuated",
            act,
            f"these joints cannot produce the motion: the passive joints would need "
            f"{residual:.3e} N m of effort",
        )
    tau = tree[act] - j[:, act].T @ forces
    return ConstrainedInverseDynamics(tau, forces)
