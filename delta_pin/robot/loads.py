"""What the platform carries, as Pinocchio sees it: a payload's inertia and an external wrench,
and the result of the Delta's closed-loop inverse dynamics."""

from __future__ import annotations

from typing import Any, NamedTuple

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike

from ..errors import InvalidInputError, InvalidParameterError
from ..typing import Array
from ..validation import non_negative

__all__ = ["InverseDynamics", "payload_inertia", "platform_wrench"]


class InverseDynamics(NamedTuple):
    """The Delta's closed-loop inverse dynamics at one state.

    tau: motor torques (3,) [N m]. closure_forces: (6, 3) [N], row k the force rod k (the
    YAML's k-th closure, chain-major: 1a, 1b, 2a, ...) exerts on the platform at its ball
    joint, in base-frame axes (Pinocchio's ``lambda_c`` is the opposite force, on the rod, in
    the rod-tip frame). q, v, a: the full closed configuration, velocity and acceleration
    (21,) of the tree [rad, m; per s; per s^2].
    """

    tau: Array
    closure_forces: Array
    q: Array
    v: Array
    a: Array


def payload_inertia(payload: Any) -> pin.Inertia:
    """A payload as a ``pin.Inertia`` in the platform frame: a mass [kg] at the platform
    centre, a ``pin.Inertia``, or an object with ``pin_inertia()`` (:class:`delta_pin.Payload`)."""
    if isinstance(payload, pin.Inertia):
        return payload.copy()
    if hasattr(payload, "pin_inertia"):
        inertia = payload.pin_inertia()
        if isinstance(inertia, pin.Inertia):
            return inertia
    try:
        mass = non_negative("payload", payload, "kg")
    except InvalidParameterError:
        raise InvalidParameterError(
            "payload", payload, "a mass >= 0 [kg], a pin.Inertia or a delta_pin.Payload"
        ) from None
    return pin.Inertia(mass, np.zeros(3), np.zeros((3, 3)))


def platform_wrench(
    model: pin.Model, data: pin.Data, q: Array, joint: int, force: ArrayLike
) -> pin.StdVec_Force:
    """External forces for ``pin.rnea``: ``force`` (3,) [N], or a wrench (6,) [N, N m] (force,
    then moment about the platform centre), in base-frame axes, applied at the origin of
    ``joint`` (the platform's) at configuration q; zero on every other joint."""
    try:
        w = np.asarray(force, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InvalidInputError("force", force, "3 or 6 finite numbers [N, N m]") from exc
    if w.shape not in ((3,), (6,)) or not np.isfinite(w).all():
        raise InvalidInputError("force", force, "3 or 6 finite numbers [N, N m]")
    pin.forwardKinematics(model, data, q)
    origin = data.oMi[joint]
    moment = w[3:] if w.size == 6 else np.zeros(3)
    # The wrench at the world origin, then in the joint's frame.
    at_world = pin.Force(w[:3], moment + np.cross(origin.translation, w[:3]))
    out = pin.StdVec_Force()
    for _ in range(model.njoints):
        out.append(pin.Force.Zero())
    out[joint] = origin.actInv(at_world)
    return out
