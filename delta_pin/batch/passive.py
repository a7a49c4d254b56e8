"""The passive joints' viscous friction of the full plant in the motor angles: the damping
matrix D(q) = G_p^T G_p of the closed form (:mod:`.closed_form`'s rod geometry), plain
arrays in and out, in the subset of Python numba compiles (:mod:`.kernels` compiles it; as
plain Python it is the twin the compiled build equals). docs/batch.md derives it."""

from __future__ import annotations

import math

import numpy as np

from .bodies import _rod
from .chain_kinematics import _axpy, _cross, _dot, _kinematics
from .layout import CHAIN_SIZE, CHAINS_AT, OK

__all__ = ["HELPERS", "passive_damping"]


def _outer_add(d: np.ndarray, s: float, g: tuple[float, float, float]) -> None:
    """d += s g g^T (3, 3)."""
    for a in range(3):
        for b in range(3):
            d[a, b] += s * g[a] * g[b]


def passive_damping(robot: np.ndarray, q: np.ndarray, zero: np.ndarray, d_out: np.ndarray) -> int:
    """D(q) = G_p^T G_p (3, 3) into ``d_out``, G_p the passive joints' velocities per unit
    motor velocity (the full plant's ``passive_velocity_map`` without the motors' rows): the
    motors' torques of a viscous friction c [N m s/rad] on every passive joint are -c D dq
    [N m]. The passive joints: per chain, elbow joint 1 (rate psi' - q_k') and joint 2 (rate
    omega_rod . e_x, e_x its axis) of each of the two rods (a parallelogram's rods turn
    alike), and the platform's three slides (rates dX/dt = J dq; its three rotations do not
    turn). ``zero``: (3,) zeros (nothing allocated). The status (NaN on failure)."""
    status, x, jac, _, sc = _kinematics(robot, q, zero)
    if status != OK:
        for a in range(3):
            for b in range(3):
                d_out[a, b] = math.nan
        return status
    for a in range(3):
        for b in range(3):
            d_out[a, b] = jac[a] * jac[b] + jac[3 + a] * jac[3 + b] + jac[6 + a] * jac[6 + b]
    for k in range(3):
        _, _, _, d, col0, col1, col2, du, dv, dz, rc, _, psi_j = _rod(
            robot, k, sc[k], sc[3 + k], x, jac
        )
        g1 = (psi_j[0] - (k == 0), psi_j[1] - (k == 1), psi_j[2] - (k == 2))
        ux, uy = robot[CHAINS_AT + k * CHAIN_SIZE], robot[CHAINS_AT + k * CHAIN_SIZE + 1]
        rcos = math.sqrt(rc)
        ex = (-dz * rcos * ux, -dz * rcos * uy, du * rcos)
        g2 = (
            _dot(_axpy(dv * psi_j[0], d, _cross(d, col0)), ex),
            _dot(_axpy(dv * psi_j[1], d, _cross(d, col1)), ex),
            _dot(_axpy(dv * psi_j[2], d, _cross(d, col2)), ex),
        )
        _outer_add(d_out, 2.0, g1)
        _outer_add(d_out, 2.0, g2)
    return status


#: The functions :mod:`.kernels` compiles, in order.
HELPERS: tuple[str, ...] = ("_outer_add", "passive_damping")
