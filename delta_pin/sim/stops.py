"""The errors a closed-loop run stops with at a control instant (the runner's own loop and
the compiled one, :mod:`.fast_loop`, raise the same)."""

from __future__ import annotations

import numpy as np

from ..errors import SimulationDivergedError
from ..typing import Array

__all__ = ["_state_diverged", "_torque_diverged"]


def _state_diverged(t: float, q: Array, dq: Array, e: Array, lim: float) -> SimulationDivergedError:
    """The stop at time t [s] with the true angles q [rad], dq [rad/s] and the tracking
    error e [rad] beyond ``lim`` [rad] (or not finite)."""
    if not (np.isfinite(q).all() and np.isfinite(dq).all()):
        return SimulationDivergedError(t, q, dq, "the plant's state is not finite")
    return SimulationDivergedError(
        t,
        q,
        dq,
        f"joint tracking error |q_d - q| = {float(np.sqrt(e @ e)):.4g} rad exceeds "
        f"max_error = {lim:g} rad",
    )


def _torque_diverged(
    t: float, q: Array, dq: Array, tau: Array, ctrl_name: str
) -> SimulationDivergedError:
    """The stop at time t [s] where the controller returned torques tau [N m] whose square
    is not finite."""
    if not np.isfinite(dq).all():
        return SimulationDivergedError(t, q, dq, "the plant's velocity is not finite")
    what = "a non-finite" if not np.isfinite(tau).all() else "an overflowing"
    return SimulationDivergedError(
        t, q, dq, f"controller {ctrl_name!r} returned {what} torque {tau.tolist()} [N m]"
    )
