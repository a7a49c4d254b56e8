"""What a closed-loop run needs from a plant, and the motor-torque check every plant makes."""

from __future__ import annotations

import math
from typing import Any, Literal, Protocol

import numpy as np
from numpy.typing import ArrayLike

from ..errors import InvalidInputError, InvalidParameterError, JointLimitError
from ..typing import Array
from ..validation import _floats
from .payload import Payload

__all__ = ["Plant", "check_torque", "check_payload", "JOINT_RANGES", "JointRange", "check_range"]


class Plant(Protocol):
    """Three motor torques [N m] in, a fixed step dt [s], the motor state out."""

    dt: float
    time: float

    def reset(self, q_act: ArrayLike, dq_act: ArrayLike | None = None) -> None: ...

    def step(self, tau: ArrayLike) -> None: ...

    def measure(self) -> tuple[Array, Array]: ...

    def actuated_position(self) -> Array: ...

    def actuated_velocity(self) -> Array: ...

    def platform_position(self) -> Array: ...

    def set_payload(self, payload: Payload | None) -> None: ...


def check_torque(tau: ArrayLike, time: float) -> Array:
    """Three finite motor torques [N m] as an array, or :class:`InvalidInputError` with the
    simulated time [s]. Made at every step: cheaper than :func:`~delta_pin.validation.vector`
    for a float array; anything else (a list, text, a ragged list) takes the slow path."""
    if type(tau) is np.ndarray and tau.dtype == _FLOAT64:  # the common case, fast
        arr = tau
    else:
        arr = _torques(tau)
    if arr.shape != (3,):
        raise InvalidInputError(
            "tau", tau, f"expected three motor torques [N m], shape {arr.shape}"
        )
    a, b, c = arr.tolist()
    if not (math.isfinite(a) and math.isfinite(b) and math.isfinite(c)):
        raise InvalidInputError("tau", tau, f"motor torques must be finite (t={time:.6f} s)")
    return arr


_FLOAT64 = np.dtype(np.float64)


def _torques(tau: Any) -> Array:
    """``tau`` as a float64 array (any shape), or :class:`InvalidInputError` if it is not
    real numbers (text, complex numbers, a ragged list, an object)."""
    try:
        arr = np.asarray(tau)  # a ragged list raises here
        return arr.astype(float, copy=False) if arr.dtype.kind == "f" else _floats(arr)
    except (TypeError, ValueError, OverflowError):
        raise InvalidInputError(
            "tau", tau, "three motor torques [N m] (real numbers, shape (3,))"
        ) from None


#: How a plant treats the arms' range [q_min, q_max]: ``"error"`` raises
#: :class:`~delta_pin.errors.JointLimitError` at the first step that leaves it; ``"free"``
#: lets the arms pass (MuJoCo's limits then switched off). docs/model.md, "Modelling choices".
JointRange = Literal["error", "free"]
JOINT_RANGES: tuple[JointRange, ...] = ("error", "free")


def check_payload(payload: Any) -> Any:
    """``payload`` if it is a :class:`Payload` or ``None``, else :class:`InvalidParameterError`."""
    if payload is None or isinstance(payload, Payload):
        return payload
    raise InvalidParameterError(
        "payload", payload, "a Payload (e.g. Payload(mass=1.0) [kg]) or None"
    )


def check_range(qa: Any, lo: float, hi: float, time: float, q: Any, v: Any) -> None:
    """:class:`JointLimitError` if a motor angle of qa (three floats) [rad] is outside
    [lo, hi]; q, v: the full state reported with it."""
    for k in range(3):
        a = qa[k]
        if not lo <= a <= hi:
            raise JointLimitError(time, q, v, k, a, (lo, hi))
