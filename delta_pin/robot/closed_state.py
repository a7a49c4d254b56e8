"""The tree's closed state (q, v) from the motor angles and velocities, in closed form
(:func:`closed_state`): the hot path of the full plant in motor coordinates."""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike

from ..typing import Array
from .kinematics import AZIMUTHS
from .kinematics_one import terms_one
from .model import DeltaModel

__all__ = ["closed_state"]

_COS = tuple(math.cos(a) for a in AZIMUTHS)
_SIN = tuple(math.sin(a) for a in AZIMUTHS)


def closed_state(model: DeltaModel, q_act: ArrayLike, dq_act: ArrayLike) -> tuple[Array, Array]:
    """(q (nq,), v (nv,)) of the closed loop at motor angles q_act [rad] moving at dq_act
    [rad/s], the arms' range and working mode not checked.

    q is :meth:`DeltaModel.assemble`'s (the same closed form); v is its time derivative,
    with X' = J dq_act (Eq. 3-4): per chain, (P_i - A_i) / l = (d_x, d_y, d_z) in (u_i, v_i, z),
    the elbow's first angle atan2(-d_x, -d_z) - q_i - beta turns at
    (d_z d_x' - d_x d_z') / (d_x^2 + d_z^2) - dq_i and its second, asin(d_y), at
    d_y' / sqrt(d_x^2 + d_z^2); the platform's slides move at X', its rotations not at all.
    Equal to :meth:`DeltaModel.assemble_velocity` (the closure Jacobian's null space) to
    rounding (tests/robot/test_closed_state.py). The tree's joints must all have one dof
    (nq = nv, as in the Delta's URDF), where a joint's v index is its q index. Raises what
    :func:`~delta_pin.robot.kinematics_one.terms_one` raises (no platform position, a
    singular Jacobian, a non-finite input)."""
    p = model.params
    jac, _, x = terms_one(q_act, dq_act, p)
    qa = np.array(q_act, dtype=float)
    q = model._assemble(qa, np.array(x))  # terms_one checked the angles, and found X
    m = model.model
    dqa = [float(a) for a in np.asarray(dq_act, dtype=float)]
    (j11, j12, j13), (j21, j22, j23), (j31, j32, j33) = jac
    xd0 = j11 * dqa[0] + j12 * dqa[1] + j13 * dqa[2]
    xd1 = j21 * dqa[0] + j22 * dqa[1] + j23 * dqa[2]
    xd2 = j31 * dqa[0] + j32 * dqa[1] + j33 * dqa[2]
    x0, x1, x2 = x
    v = np.zeros(m.nv)  # one-dof joints: a joint's v index is its q index
    for k, (motor, e1a, e2a, e1b, e2b) in enumerate(model._chain_index):
        c, s = _COS[k], _SIN[k]
        qk, wk = float(qa[k]), dqa[k]
        ck, sk = math.cos(qk), math.sin(qk)
        dx = (x0 * c + x1 * s + p.Rp - p.Rb - p.L * ck) / p.l
        dz = (x2 + p.L * sk) / p.l
        ddx = (xd0 * c + xd1 * s + p.L * sk * wk) / p.l
        ddy = (-xd0 * s + xd1 * c) / p.l
        ddz = (xd2 + p.L * ck * wk) / p.l
        v[motor] = wk
        v[e1a] = v[e1b] = (dz * ddx - dx * ddz) / (dx * dx + dz * dz) - wk
        v[e2a] = v[e2b] = ddy / math.hypot(dx, dz)  # sqrt(1 - dy^2): the rod's unit length
    px, py, pz = model._platform_index
    v[px], v[py], v[pz] = xd0, xd1, xd2
    return q, v
