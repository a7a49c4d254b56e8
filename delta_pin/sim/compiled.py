"""The single-case runner's compiled control instant: the built-in controllers of
:mod:`controllers` (PD, PID, PD + BSNN) stepped by the batch engine's kernels
(:mod:`delta_pin.batch.control`, equal to the objects' ``step`` to the last bit), with the
tracking check, the torque check and the recording in the same compiled call.

:func:`control_instant` is the leaf (plain arrays in and out, the plain-Python twin of its
numba build, :func:`kernels`); :class:`CompiledController` holds one controller's arrays
and gives the state back to the object (:meth:`CompiledController.sync`), so that after a
run the object is as its own ``step`` would have left it. The loop that calls them is
:func:`delta_pin.sim.fast_loop.run_compiled`.
"""

from __future__ import annotations

import sys
from typing import Any

import numpy as np

from ..batch import control
from ..batch.control import (
    PD,
    PID,
    controller_arrays,
    pd_torque,
    pdbsnn_torque,
    pid_torque,
)
from ..jit import compile_module
from ..typing import Array

__all__ = [
    "OK",
    "STATE_DIVERGED",
    "REFUSED",
    "TORQUE_DIVERGED",
    "control_instant",
    "control_instant_full",
    "kernels",
    "CompiledController",
    "compiled_controller",
    "compile_simplified",
]

#: Status of :func:`control_instant`: the torque computed (and recorded); the tracking error
#: above its limit or not finite (nothing touched); the controller refused its input (its
#: state untouched: its own ``step`` raises the error); the torque not finite or overflowing
#: (the controller's state updated, nothing recorded).
OK, STATE_DIVERGED, REFUSED, TORQUE_DIVERGED = 0, 1, 2, 3

#: The controller kernels in the order they call each other (``_basis`` before
#: ``pdbsnn_torque``, which calls it): the batch engine's own list.
_CONTROL = control.HELPERS


def control_instant(
    kind: int, k: int, j: int, q: Array, dq: Array, qt: Array, ref_q: Array, ref_dq: Array,
    lim2: float, gains: Array, state: Array, knots: Array, start: Array, inv_h: Array,
    coef: Array, active: Any, tau: Array, terms: Array, rec: Array, rec_terms: Array,
) -> int:  # fmt: skip
    """One control instant k of a run: the check |q_d - q_true|^2 <= lim2 [rad^2], the
    torque tau (3,) [N m] of the controller ``kind`` (:data:`~delta_pin.batch.control.PD`,
    ``PID``, ``PD_BSNN``; its arrays as :class:`~delta_pin.batch.control.ControllerArrays`,
    ``state`` updated in place) on the measured q [rad], dq [rad/s] and the reference rows
    k of ref_q, ref_dq (N, 3), its terms (2, 3); the check tau . tau < inf; then, when
    j >= 0, row j of rec (4, M, 3) (measured q, true q, dq, tau) and of rec_terms (T, M, 3)
    (the first T terms). Returns :data:`OK` or the status that stopped it."""
    norm = 0.0
    for i in range(3):
        ei = ref_q[k, i] - qt[i]
        norm += ei * ei
    if not norm <= lim2:  # also NaN
        return STATE_DIVERGED
    e = np.empty(3)
    de = np.empty(3)
    for i in range(3):
        e[i] = ref_q[k, i] - q[i]
        de[i] = ref_dq[k, i] - dq[i]
    if kind == PD:
        pd_torque(e, de, gains, tau, terms)
    elif kind == PID:
        if not pid_torque(e, de, gains, state, tau, terms):
            return REFUSED
    elif not pdbsnn_torque(e, de, gains, state, knots, start, inv_h, coef, active, tau, terms):
        return REFUSED
    if not tau[0] * tau[0] + tau[1] * tau[1] + tau[2] * tau[2] < np.inf:  # NaN, inf, overflow
        return TORQUE_DIVERGED
    if j >= 0:
        for i in range(3):
            rec[0, j, i] = q[i]
            rec[1, j, i] = qt[i]
            rec[2, j, i] = dq[i]
            rec[3, j, i] = tau[i]
            for r in range(rec_terms.shape[0]):
                rec_terms[r, j, i] = terms[r, i]
    return OK


def control_instant_full(
    kind: int, k: int, j: int, qf: Array, vf: Array, iq: Any, iv: Any, slides: Any,
    offset: Array, ref_q: Array, ref_dq: Array, lim2: float, gains: Array, state: Array,
    knots: Array, start: Array, inv_h: Array, coef: Array, active: Any, tau: Array,
    terms: Array, rec: Array, rec_terms: Array, rec_x: Array, q: Array, dq: Array,
) -> int:  # fmt: skip
    """:func:`control_instant` on the full plant without an encoder: the motor angles
    q = qf[iq] [rad] and velocities dq = vf[iv] [rad/s] gathered from the full state (into q,
    dq (3,), also the true angles), and, once recorded, row j of rec_x (M, 3) the platform
    position qf[slides] + offset [m] (the plant's own, read off the slide joints)."""
    for i in range(3):
        q[i] = qf[iq[i]]
        dq[i] = vf[iv[i]]
    status = control_instant(kind, k, j, q, dq, q, ref_q, ref_dq, lim2, gains, state, knots,
                             start, inv_h, coef, active, tau, terms, rec, rec_terms)  # fmt: skip
    if status == OK and j >= 0:
        for i in range(3):
            rec_x[j, i] = qf[slides[i]] + offset[i]
    return status


def kernels() -> Any:
    """The numba builds: the two instants and the controller kernels they call."""
    steps = compile_module(control, _CONTROL)
    extra = {name: getattr(steps, name) for name in _CONTROL}
    names = ("control_instant", "control_instant_full")
    return compile_module(sys.modules[__name__], names, extra)


class CompiledController:
    """A built-in controller as the arrays of :func:`control_instant` (its state as after
    ``reset()``), and the way back to the object."""

    def __init__(self, controller: Any) -> None:
        arrays = controller_arrays(controller)
        self.controller = controller
        self.kind = arrays.kind
        self.term_names: tuple[str, ...] = tuple(controller.term_names)
        self.args = (
            arrays.gains,
            arrays.state.copy(),
            arrays.knots,
            arrays.start,
            arrays.inv_h,
            arrays.coef,
            arrays.active,
        )
        self.terms = np.zeros((2, 3))
        self.stepped = False  # whether a step has run (the terms are then its)

    @property
    def state(self) -> Array:
        """PID: the integral (3, 1) [N m]; PD + BSNN: the weights (3, n_basis) [N m]."""
        state: Array = self.args[1]
        return state

    def sync(self) -> None:
        """Give the object the state and terms of the last step, as its own ``step`` leaves
        them (nothing if no step ran)."""
        if not self.stepped:
            return
        c, t = self.controller, self.terms
        if self.kind == PD:
            c._terms = {"feedback": t[0].copy()}
        elif self.kind == PID:
            c._integral = self.state[:, 0].copy()
            c._terms = {"feedback": t[0].copy(), "integral": c._integral}
        else:
            c.network.weights = self.state
            c._terms = {"feedback": t[0].copy(), "compensation": t[1].copy()}


def compiled_controller(controller: Any) -> CompiledController | None:
    """The compiled form of ``controller`` if it is a built-in PD, PID or PD + BSNN object
    (exactly those classes: a subclass may change ``step``), else ``None``."""
    import controllers

    if type(controller) not in (controllers.PD, controllers.PID, controllers.PDBSNN):
        return None
    return CompiledController(controller)


def compile_simplified(plant: Any) -> None:
    """Give a :class:`~delta_pin.dynamics.SimplifiedPlant` the batch engine's compiled step
    (:func:`delta_pin.batch.simplified.plant_step`, its ``compiled`` attribute): its steps
    then give the same bits faster; its range check is the plant's own (``joint_range`` as
    it was built)."""
    from ..batch import simplified

    def numbers(p: Any) -> Array:
        pa = simplified.plant_array(p)
        pa[simplified.RANGE_AT] = 1.0 if p._limited else 0.0
        return pa

    step = compile_module(simplified, simplified.HELPERS).plant_step
    plant.compiled = (step, numbers)
