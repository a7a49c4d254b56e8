"""The loop of :func:`~delta_pin.sim.runner.run_closed_loop` for a built-in controller: at
each control instant one compiled call (:func:`~delta_pin.sim.compiled.control_instant`:
the tracking check, the controller's step, the torque check, the recording) between the
plant's steps; the same operations as the runner's own loop, so the same bits
(tests/sim/test_compiled.py)."""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..dynamics import FullPlant, Plant, SimplifiedPlant
from ..trajectory.cycle import SampledReference
from .compiled import OK, REFUSED, STATE_DIVERGED, CompiledController, kernels
from .periods import PeriodEnd
from .recorder import Recorder
from .scenarios import Scenario
from .stops import _state_diverged, _torque_diverged

__all__ = ["run_compiled"]


def run_compiled(
    cc: CompiledController,
    plant: Plant,
    ref: SampledReference,
    rc: Recorder,
    sc: Scenario,
    on: NDArray[np.bool_],
    substeps: int,
    cfg_every: int,
    lim: float,
    progress: Any,
    ctrl_name: str,
    counts: list[int],
) -> None:
    """Run the periods of ``ref`` (the plant reset, the payload of period 0 on, the
    controller reset): ``rc`` filled as the runner's loop fills it; ``counts`` is set to
    [samples, configurations] recorded, also when a stop raises. The controller object gets
    its state back at the end (:meth:`CompiledController.sync`), also after a stop."""
    instant = kernels().control_instant
    n, rec = len(ref), rc.rec
    full = plant if isinstance(plant, FullPlant) else None
    ref_q, ref_dq = ref.q, ref.dq
    block = np.empty((4,) + rc.q.shape)  # measured q, true q, dq, tau: the recorder's rows
    rc.q, rc.q_true, rc.dq, rc.tau = block[0], block[1], block[2], block[3]
    rec_terms = np.empty((len(cc.term_names),) + rc.q.shape)
    rec_x = rc.x
    measure, actual = plant.measure, plant.actuated_position
    exact = getattr(plant, "encoder", False) is None  # measured angles are the true ones
    platform = None if isinstance(plant, SimplifiedPlant) else plant.platform_position
    kind, terms = cc.kind, cc.terms
    gains, state, knots, start, inv_h, coef, active = cc.args
    t_list: list[float] = ref.t.tolist()
    on_list: list[bool] = on.tolist()
    lim2 = lim * lim
    empty = np.empty
    j = 0
    slides = None if full is None or full.encoder is not None else full.delta.platform_slides
    if full is not None and slides is not None:
        _run_full(cc, full, ref, rc, block, rec_terms, slides, sc, on_list, substeps,
                  cfg_every, lim, progress, ctrl_name, counts)  # fmt: skip
        return
    end = PeriodEnd(plant, sc, on_list, t_list, substeps, cfg_every, rc.cfg_q, rc.cfg_t, progress)
    try:
        for k in range(n):
            q, dq = measure()
            qt = q if exact else actual()
            jk = j if k % rec == 0 else -1
            tau = empty(3)
            status = instant(kind, k, jk, q, dq, qt, ref_q, ref_dq, lim2, gains, state, knots,
                             start, inv_h, coef, active, tau, terms, block, rec_terms)  # fmt: skip
            if status != OK:
                _stop(status, k, cc, rc, rec_terms, t_list, q, dq, qt, ref, tau, lim, ctrl_name)
            if k == 0:
                cc.stepped = True
                rc.terms = dict(zip(cc.term_names, rec_terms, strict=True))
            if jk >= 0:
                if platform is not None:
                    rec_x[j] = platform()
                j += 1
            if not end(k, tau):
                break
    finally:
        counts[:] = [j, end.c]
        cc.sync()


def _run_full(
    cc: CompiledController, plant: FullPlant, ref: SampledReference, rc: Recorder,
    block: Any, rec_terms: Any, slides: Any, sc: Scenario, on_list: list[bool],
    substeps: int, cfg_every: int, lim: float, progress: Any, ctrl_name: str,
    counts: list[int],
) -> None:  # fmt: skip
    """:func:`run_compiled`'s loop on the full plant without an encoder: the instant gathers
    the motor state and records the platform position itself
    (:func:`~delta_pin.sim.compiled.control_instant_full`)."""
    instant = kernels().control_instant_full
    n, rec = len(ref), rc.rec
    ref_q, ref_dq = ref.q, ref.dq
    iq = np.asarray(plant.delta.motor_q, dtype=np.int64)
    iv = np.asarray(plant.delta.motor_v, dtype=np.int64)
    index, offset = np.asarray(slides[0], dtype=np.int64), np.asarray(slides[1], dtype=float)
    rec_x = rc.x
    kind, terms = cc.kind, cc.terms
    gains, state, knots, start, inv_h, coef, active = cc.args
    t_list: list[float] = ref.t.tolist()
    lim2 = lim * lim
    empty = np.empty
    q, dq = empty(3), empty(3)
    j = 0
    end = PeriodEnd(plant, sc, on_list, t_list, substeps, cfg_every, rc.cfg_q, rc.cfg_t, progress)
    try:
        for k in range(n):
            jk = j if k % rec == 0 else -1
            tau = empty(3)
            status = instant(kind, k, jk, plant.q, plant.v, iq, iv, index, offset, ref_q,
                             ref_dq, lim2, gains, state, knots, start, inv_h, coef, active,
                             tau, terms, block, rec_terms, rec_x, q, dq)  # fmt: skip
            if status != OK:
                qk, dqk = q.copy(), dq.copy()
                _stop(status, k, cc, rc, rec_terms, t_list, qk, dqk, qk, ref, tau, lim, ctrl_name)
            if k == 0:
                cc.stepped = True
                rc.terms = dict(zip(cc.term_names, rec_terms, strict=True))
            if jk >= 0:
                j += 1
            if not end(k, tau):
                break
    finally:
        counts[:] = [j, end.c]
        cc.sync()


def _stop(
    status: int, k: int, cc: CompiledController, rc: Recorder, rec_terms: Any, t_list: Any,
    q: Any, dq: Any, qt: Any, ref: SampledReference, tau: Any, lim: float, ctrl_name: str,
) -> None:  # fmt: skip
    """Raise what the runner's loop raises at this stop."""
    if status == STATE_DIVERGED:
        raise _state_diverged(t_list[k], qt, dq, ref.q[k] - qt, lim)
    if status == REFUSED:  # the object refuses the same input, with its own error
        cc.sync()
        cc.controller.step(t_list[k], q, dq, ref.q[k], ref.dq[k], ref.ddq[k])
        raise AssertionError("the compiled controller refused a step its object takes")
    if k == 0:  # the runner's loop has made the terms before it checks the torque
        cc.stepped = True
        rc.terms = dict(zip(cc.term_names, rec_terms, strict=True))
    raise _torque_diverged(t_list[k], qt, dq, tau, ctrl_name)
