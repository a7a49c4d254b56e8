"""The fixed-step schemes of both plants, for dq/dt = v, dv/dt = acc(q, v).

Each scheme advances (q, v) by one step dt [s] and is generic over the state: a
:class:`Space` says how a velocity is updated (``axpy``) and how a configuration
moves along a velocity (``move``: q (+) h v, ``pin.integrate`` on a Lie group).
``acc`` must return an array the scheme may keep (not overwritten by the next call).

* ``"semi-implicit"``: symplectic Euler, v' = v + dt a(q, v), q' = q (+) dt v'; first order,
  one evaluation.
* ``"midpoint"``: explicit midpoint; second order, two evaluations.
* ``"rk4"``: classical Runge-Kutta on (q, v); four evaluations; fourth order where
  q (+) h v = q + h v (one-dof joints: the Delta), second order on a Lie group (a ball
  joint), where it adds stage velocities of different tangent spaces.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Generic, Literal, TypeVar

from ..typing import Array

__all__ = [
    "Integrator",
    "INTEGRATORS",
    "EVALUATIONS",
    "SCHEMES",
    "Space",
    "ARRAYS",
    "FLOATS3",
    "semi_implicit",
    "midpoint",
    "rk4",
]

Q = TypeVar("Q")  # a configuration
V = TypeVar("V")  # a velocity (a tangent vector)

#: The names of the schemes.
Integrator = Literal["semi-implicit", "midpoint", "rk4"]


@dataclass(frozen=True)
class Space(Generic[Q, V]):
    """How a scheme combines states: ``axpy(v, h, a) = v + h a`` and
    ``move(q, h, v) = q (+) h v``."""

    axpy: Callable[[V, float, V], V]
    move: Callable[[Q, float, V], Q]


def _axpy_arrays(x: Array, h: float, y: Array) -> Array:
    return x + h * y


def _axpy_floats3(x: list[float], h: float, y: list[float]) -> list[float]:
    x0, x1, x2 = x
    y0, y1, y2 = y
    return [x0 + h * y0, x1 + h * y1, x2 + h * y2]


#: States as numpy arrays of any size, q (+) h v = q + h v.
ARRAYS: Space[Array, Array] = Space(_axpy_arrays, _axpy_arrays)
#: States as three Python floats (lists), q (+) h v = q + h v: small states, where
#: numpy's fixed cost per operation exceeds the arithmetic.
FLOATS3: Space[list[float], list[float]] = Space(_axpy_floats3, _axpy_floats3)


def semi_implicit(
    q: Q, v: V, dt: float, acc: Callable[[Q, V], V], space: Space[Q, V]
) -> tuple[Q, V]:
    """Symplectic Euler: v' = v + dt a(q, v), q' = q (+) dt v'."""
    v_new = space.axpy(v, dt, acc(q, v))
    return space.move(q, dt, v_new), v_new


def midpoint(q: Q, v: V, dt: float, acc: Callable[[Q, V], V], space: Space[Q, V]) -> tuple[Q, V]:
    """Explicit midpoint: the slopes at the half step, from an Euler half step."""
    axpy, move = space.axpy, space.move
    h = 0.5 * dt
    v2 = axpy(v, h, acc(q, v))
    k2 = acc(move(q, h, v), v2)
    return move(q, dt, v2), axpy(v, dt, k2)


def rk4(q: Q, v: V, dt: float, acc: Callable[[Q, V], V], space: Space[Q, V]) -> tuple[Q, V]:
    """Classical RK4 on (q, v): stage velocities v_i, stage accelerations k_i.

    q' = q (+) dt (v + 2 v2 + 2 v3 + v4) / 6, written q (+) dt (v + dt (k1 + k2 + k3) / 6)
    (the same, since v2 = v + dt k1 / 2, ...); v' = v + dt (k1 + 2 k2 + 2 k3 + k4) / 6.
    """
    axpy, move = space.axpy, space.move
    h = 0.5 * dt
    k1 = acc(q, v)
    v2 = axpy(v, h, k1)
    k2 = acc(move(q, h, v), v2)
    v3 = axpy(v, h, k2)
    k3 = acc(move(q, h, v2), v3)
    v4 = axpy(v, dt, k3)
    k4 = acc(move(q, dt, v3), v4)
    k23 = axpy(k2, 1.0, k3)
    sixth = dt / 6.0
    q_new = move(q, dt, axpy(v, sixth, axpy(k1, 1.0, k23)))
    v_new = axpy(v, sixth, axpy(axpy(k1, 2.0, k23), 1.0, k4))
    return q_new, v_new


#: Each scheme by name: ``SCHEMES[name](q, v, dt, acc, space) -> (q, v)``.
SCHEMES: dict[str, Callable[..., tuple[Any, Any]]] = {
    "semi-implicit": semi_implicit,
    "midpoint": midpoint,
    "rk4": rk4,
}
#: The names the plants accept, in order of cost.
INTEGRATORS: tuple[str, ...] = tuple(SCHEMES)
#: Evaluations of ``acc`` per step.
EVALUATIONS: dict[str, int] = {"semi-implicit": 1, "midpoint": 2, "rk4": 4}
