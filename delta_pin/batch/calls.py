"""Checked Python entries to the batch kernels: arrays validated (typed errors) and made
C-contiguous float64, outputs allocated, the compiled loops called (numba is imported on the
first call, not with this module)."""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike

from ..errors import InvalidInputError
from ..typing import Array
from .closed_form import ROBOT_SIZE, SHAPE

__all__ = ["BatchDynamics", "BatchForward", "batch_dynamics", "batch_forward_dynamics"]


class BatchDynamics(NamedTuple):
    """M (N, 3, 3) [kg m^2], bias C dq and gravity G (N, 3) [N m], platform X (N, 3) [m] and
    each state's status (N,) (:data:`~delta_pin.batch.closed_form.OK` = 0; NaN rows
    otherwise)."""

    M: Array
    bias: Array
    G: Array
    X: Array
    status: np.ndarray


class BatchForward(NamedTuple):
    """ddq (N, 3) [rad/s^2], platform X (N, 3) [m], status (N,)."""

    ddq: Array
    X: Array
    status: np.ndarray


def _robots(robots: ArrayLike) -> Array:
    arr = np.array(robots, dtype=np.float64, order="C")  # a writeable copy: one signature
    if arr.ndim == 1:
        arr = arr[None]
    if arr.ndim != 2 or arr.shape[1] != ROBOT_SIZE or arr.shape[0] < 1:
        raise InvalidInputError(
            "robots", robots, f"one robot array ({ROBOT_SIZE},) or a stack (1 or N, {ROBOT_SIZE})"
        )
    if not np.isfinite(arr).all():
        raise InvalidInputError("robots", robots, "finite numbers")
    return arr


def _states(name: str, value: ArrayLike, n: int | None, unit: str) -> Array:
    try:
        arr = np.array(value, dtype=np.float64, order="C")
    except (TypeError, ValueError) as exc:
        raise InvalidInputError(name, value, f"an array (N, 3) [{unit}]") from exc
    if arr.ndim != 2 or arr.shape[1] != 3 or (n is not None and arr.shape[0] != n):
        rows = "N" if n is None else str(n)
        raise InvalidInputError(name, value, f"an array ({rows}, 3) [{unit}]")
    if not np.isfinite(arr).all():
        raise InvalidInputError(name, value, f"finite numbers [{unit}]")
    return arr


def _check(robots: Array, n: int) -> None:
    if robots.shape[0] not in (1, n):
        raise InvalidInputError("robots", robots, f"1 or {n} robots (one per state)")


def batch_dynamics(robots: ArrayLike, q: ArrayLike, dq: ArrayLike) -> BatchDynamics:
    """M, C dq, G and X at N states q [rad], dq [rad/s] (N, 3) of ``robots`` (one robot
    array, or one per state), by :func:`delta_pin.batch.kernels.dynamics_batch`.
    :class:`InvalidInputError` for a wrong shape or a non-finite number."""
    from . import kernels

    r = _robots(robots)
    qa = _states("q", q, None, "rad")
    n = qa.shape[0]
    dqa = _states("dq", dq, n, "rad/s")
    _check(r, n)
    m, b, g, x = np.empty((n, 3, 3)), np.empty((n, 3)), np.empty((n, 3)), np.empty((n, 3))
    status = np.empty(n, dtype=np.int64)
    done = kernels.dynamics_batch(r, qa, dqa, m, b, g, x, status)
    assert done != SHAPE  # the shapes were checked above
    return BatchDynamics(m, b, g, x, status)


def batch_forward_dynamics(
    robots: ArrayLike, q: ArrayLike, dq: ArrayLike, tau: ArrayLike
) -> BatchForward:
    """ddq = M^-1 (tau - C dq - G) and X at N states q [rad], dq [rad/s] under torques tau
    [N m] (N, 3), by :func:`delta_pin.batch.kernels.forward_dynamics_lanes` (the bits of
    :func:`~delta_pin.batch.kernels.forward_dynamics_batch`, 16 states per vector loop).
    :class:`InvalidInputError` for a wrong shape or a non-finite number."""
    from . import kernels

    r = _robots(robots)
    qa = _states("q", q, None, "rad")
    n = qa.shape[0]
    dqa = _states("dq", dq, n, "rad/s")
    taua = _states("tau", tau, n, "N m")
    _check(r, n)
    ddq, x, status = np.empty((n, 3)), np.empty((n, 3)), np.empty(n, dtype=np.int64)
    done = kernels.forward_dynamics_lanes(r, qa, dqa, taua, ddq, x, status)
    assert done != SHAPE
    return BatchForward(ddq, x, status)
