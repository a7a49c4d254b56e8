"""The model-based controllers of :mod:`controllers` (``PDGravity``, ``ComputedTorque``) as
compiled leaves for the batch engine, on either model a case may give them: the paper's
(Eq. 12, :class:`~delta_pin.dynamics.PaperModel`, through
:func:`~delta_pin.batch.simplified.model_terms` and ``model_gravity``) or the full closed
loop's (:class:`~delta_pin.dynamics.FullModel`, through
:func:`~delta_pin.batch.closed_form.dynamics`), one robot per call, plain
arrays in and out. The model, its robot and the payload it assumes are read off the
controller object (:func:`model_array`), never retyped.

:func:`model_torque` is written in the subset of Python that numba compiles (the batch loop
compiles :data:`HELPERS` with its kernels); as plain Python it is the twin the compiled build
equals. Against the objects' ``step`` (tests/batch/test_model_based.py): PD + gravity on the
paper's model to the last bit; computed torque on it to rounding, because the object's
M (Kp e + Kd de) is numpy's matrix product, whose BLAS kernel (chosen at run time for the
CPU) may fuse the products, while this one rounds each product and sums left to right; on
the full model to the closed form's agreement with Pinocchio (docs/batch.md).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..errors import InvalidParameterError
from ..typing import Array
from .closed_form import OK, ROBOT_SIZE, dynamics
from .simplified import PAPER_SIZE, model_gravity, model_terms, paper_array

__all__ = [
    "MODEL_PAPER",
    "MODEL_FULL",
    "MODEL_SIZE",
    "model_array",
    "model_torque",
    "HELPERS",
]

#: The models, as the codes in row 2 of a model-based controller's gains.
MODEL_PAPER, MODEL_FULL = 0, 1
#: Length of a model array: the full model's robot array, or the paper's array, then the
#: platform mass it assumes (payload in) [kg], then zeros.
MODEL_SIZE = ROBOT_SIZE


def model_array(controller: Any) -> tuple[int, Array]:
    """(the model's code, its array (:data:`MODEL_SIZE`,)) of a model-based controller:
    the paper's model as :func:`~delta_pin.batch.simplified.paper_array` of its parameters
    and the platform mass m_t + payload [kg] (as ``PaperModel`` sums it); the full model as
    :func:`~delta_pin.batch.robot.robot_array_of` its Pinocchio model with the payload's mass
    (``FullModel`` adds it when > 0). Raises :class:`InvalidParameterError` for another
    model (the batch runs it on the single-case path)."""
    from ..dynamics.full_model import FullModel
    from ..dynamics.paper_model import PaperModel

    model, payload = controller.model, float(controller.payload)
    if type(model) is PaperModel:
        out = np.zeros(MODEL_SIZE)
        out[:PAPER_SIZE] = paper_array(model.params)
        out[PAPER_SIZE] = model.params.m_t + payload
        return MODEL_PAPER, out
    if type(model) is FullModel:
        from .robot import robot_array_of

        return MODEL_FULL, robot_array_of(model.delta, payload if payload > 0.0 else None)
    raise InvalidParameterError("model", model, "a PaperModel or a FullModel")


def model_torque(
    computed: bool,
    gains: Array,
    model: Array,
    q: Array,
    dq: Array,
    e: Array,
    de: Array,
    ddq_d: Array,
    out: Array,
    terms: Array,
    work: Array,
) -> int:
    """The torque [N m] (3,) of PD + gravity (``computed`` False: Kp e + Kd de + G(q)) or of
    computed torque (True: M(q) (ddq_d + Kp e + Kd de) + C(q, dq) dq + G(q), Eq. 12) at the
    measured q [rad], dq [rad/s] with e, de the errors [rad], [rad/s] and ddq_d [rad/s^2]
    (3,), into ``out``; terms[0] the feedback (Kp e + Kd de, or M (Kp e + Kd de)), terms[1]
    the model's term (G, or M ddq_d + C dq + G). ``gains`` (6, 3): Kp, Kd ([N m/rad],
    [N m s/rad] for PD + gravity; [1/s^2], [1/s] for computed torque), row 2 the model's
    code; ``model`` its array (:func:`model_array`). Returns the model's status (OK, 0; else
    the state left its kinematics, and nothing is written). ``work`` (7, 3): the scratch
    (nothing is allocated)."""
    fb = (
        gains[0, 0] * e[0] + gains[1, 0] * de[0],
        gains[0, 1] * e[1] + gains[1, 1] * de[1],
        gains[0, 2] * e[2] + gains[1, 2] * de[2],
    )
    full = gains[2, 0] == MODEL_FULL
    m, c, g, x, mid = work[0:3], work[3], work[4], work[5], work[6]
    if not computed:
        if full:
            for i in range(3):
                mid[i] = 0.0
            status = dynamics(model, q, mid, m, c, g, x)  # gravity(): dq = 0
            if status != OK:
                return status
        else:
            status, gp = model_gravity(model, float(model[PAPER_SIZE]), (q[0], q[1], q[2]))
            if status != OK:
                return status
            g[0], g[1], g[2] = gp[0], gp[1], gp[2]
        for i in range(3):
            terms[0, i], terms[1, i] = fb[i], g[i]
            out[i] = fb[i] + g[i]
        return OK
    if full:
        status = dynamics(model, q, dq, m, c, g, x)
        if status != OK:
            return status
        for i in range(3):
            mid[i] = (m[i, 0] * ddq_d[0] + m[i, 1] * ddq_d[1] + m[i, 2] * ddq_d[2] + c[i]) + g[i]
    else:
        status, mm, load = model_terms(
            model, float(model[PAPER_SIZE]), (q[0], q[1], q[2]), (dq[0], dq[1], dq[2])
        )
        if status != OK:
            return status
        for i in range(3):
            m[i, 0], m[i, 1], m[i, 2] = mm[3 * i], mm[3 * i + 1], mm[3 * i + 2]
            # PaperModel.inverse_dynamics: load + (M ddq), the product summed left to right
            mid[i] = load[i] + (m[i, 0] * ddq_d[0] + m[i, 1] * ddq_d[1] + m[i, 2] * ddq_d[2])
    for i in range(3):
        f = m[i, 0] * fb[0] + m[i, 1] * fb[1] + m[i, 2] * fb[2]
        terms[0, i], terms[1, i] = f, mid[i]
        out[i] = f + mid[i]
    return OK


#: The functions the batch loop compiles (in this order: each may call the ones before).
HELPERS: tuple[str, ...] = ("model_torque",)
