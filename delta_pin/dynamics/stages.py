"""The fixed-step schemes of :mod:`.schemes` on Euclidean states (q (+) h v = q + h v), cut
at their dynamics calls: the array arithmetic between two calls is one kernel, written in the
subset of Python numba compiles (:func:`delta_pin.jit.compile_module` builds them for
:class:`~delta_pin.dynamics.full_plant.FullPlant`'s hot path). Plain arrays in and out,
outputs preallocated by the caller; the same IEEE operations in the same order as the
schemes' numpy expressions, so the same bits (tests/dynamics/test_stages.py).

Stage by stage, with a_i the accelerations of the i-th call and h = dt / 2:

* semi-implicit: a1 = acc(q, v); :func:`end_semi_implicit`.
* midpoint: a1 = acc(q, v); :func:`stage` (q + h v, v + h a1) -> (q2, v2);
  a2 = acc(q2, v2); :func:`stage` with the end check, :func:`end_midpoint`.
* rk4: k1 = acc(q, v); stage(q, v, v, k1, h) -> (q2, v2); k2 = acc(q2, v2);
  stage(q, v, v2, k2, h) -> (q3, v3); k3 = acc(q3, v3); stage(q, v, v3, k3, dt) -> (q4, v4);
  k4 = acc(q4, v4); :func:`end_rk4`.

The end kernels also judge the new state: :data:`FINITE_OK` if every entry is finite and the
motor angles q[iq] are in [lo, hi], else :data:`NOT_FINITE` or :data:`OUT_OF_RANGE` (the
plant then raises its own error from the state).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..typing import Array

__all__ = [
    "FINITE_OK",
    "NOT_FINITE",
    "OUT_OF_RANGE",
    "KERNELS",
    "state_status",
    "stage",
    "end_semi_implicit",
    "end_midpoint",
    "end_rk4",
]

#: Status of a new state: finite and in range; an entry NaN or inf; a motor angle out of range.
FINITE_OK, NOT_FINITE, OUT_OF_RANGE = 0, 1, 2


def state_status(q: Array, v: Array, iq: Any, lo: float, hi: float) -> int:
    """:data:`FINITE_OK`, :data:`NOT_FINITE` (an entry of q or v) or :data:`OUT_OF_RANGE`
    (a motor angle q[iq] [rad] outside [lo, hi]; -inf, inf: no range)."""
    for i in range(q.shape[0]):
        if not np.isfinite(q[i]):
            return NOT_FINITE
    for i in range(v.shape[0]):
        if not np.isfinite(v[i]):
            return NOT_FINITE
    for i in range(iq.shape[0]):
        a = q[iq[i]]
        if not (lo <= a <= hi):
            return OUT_OF_RANGE
    return FINITE_OK


def stage(q: Array, v: Array, w: Array, a: Array, h: float, q_out: Array, v_out: Array) -> None:
    """q_out = q + h w [m, rad], v_out = v + h a [m/s, rad/s] (a step h [s] of the stage
    velocity w and acceleration a)."""
    for i in range(q.shape[0]):
        q_out[i] = q[i] + h * w[i]
        v_out[i] = v[i] + h * a[i]


def end_semi_implicit(
    q: Array, v: Array, a: Array, dt: float, q_out: Array, v_out: Array, iq: Any, lo: float,
    hi: float,
) -> int:  # fmt: skip
    """Symplectic Euler's step: v_out = v + dt a, q_out = q + dt v_out; the new state's status."""
    for i in range(q.shape[0]):
        v_out[i] = v[i] + dt * a[i]
        q_out[i] = q[i] + dt * v_out[i]
    return state_status(q_out, v_out, iq, lo, hi)


def end_midpoint(
    q: Array, v: Array, v2: Array, a2: Array, dt: float, q_out: Array, v_out: Array, iq: Any,
    lo: float, hi: float,
) -> int:  # fmt: skip
    """The midpoint's step: q_out = q + dt v2, v_out = v + dt a2; the new state's status."""
    stage(q, v, v2, a2, dt, q_out, v_out)
    return state_status(q_out, v_out, iq, lo, hi)


def end_rk4(
    q: Array, v: Array, k1: Array, k2: Array, k3: Array, k4: Array, dt: float, q_out: Array,
    v_out: Array, iq: Any, lo: float, hi: float,
) -> int:  # fmt: skip
    """RK4's step, as :func:`~delta_pin.dynamics.schemes.rk4` writes it: with
    k23 = k2 + k3, q_out = q + dt (v + dt/6 (k1 + k23)), v_out = v + dt/6 ((k1 + 2 k23) + k4);
    the new state's status."""
    sixth = dt / 6.0
    for i in range(q.shape[0]):
        k23 = k2[i] + 1.0 * k3[i]
        q_out[i] = q[i] + dt * (v[i] + sixth * (k1[i] + 1.0 * k23))
        v_out[i] = v[i] + sixth * ((k1[i] + 2.0 * k23) + 1.0 * k4[i])
    return state_status(q_out, v_out, iq, lo, hi)


#: The functions compiled, in order (each may call the ones before).
KERNELS: tuple[str, ...] = ("state_status", "stage", "end_semi_implicit", "end_midpoint", "end_rk4")
