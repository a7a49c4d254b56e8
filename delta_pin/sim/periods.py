"""What follows each control instant of a run, on every loop of
:func:`~delta_pin.sim.runner.run_closed_loop` (its own, and the compiled instant's of
:mod:`.fast_loop`): one home for the end of a period."""

from __future__ import annotations

from typing import Any

from ..dynamics import FullPlant, Plant
from .scenarios import Scenario

__all__ = ["PeriodEnd"]


class PeriodEnd:
    """Called with (k, tau) after control instant k: the full plant's configuration every
    ``cfg_every`` periods (into ``cfg_q``, ``cfg_t``; :attr:`c` counts them), then, unless
    k is the last period, the plant's ``substeps`` steps under the held torque tau [N m],
    the payload of period k + 1 (``on``: a flag a period) and the progress report every
    1/200 of the run. Returns whether the run goes on."""

    __slots__ = ("plant", "full", "payload", "on", "t", "substeps", "cfg_every", "cfg_q",
                 "cfg_t", "progress", "n", "every", "last", "c", "payload_now")  # fmt: skip

    def __init__(
        self,
        plant: Plant,
        scenario: Scenario,
        on: list[bool],
        t: list[float],
        substeps: int,
        cfg_every: int,
        cfg_q: Any,
        cfg_t: Any,
        progress: Any,
    ) -> None:
        self.plant = plant
        self.full = plant if isinstance(plant, FullPlant) else None
        self.payload = scenario.payload
        self.on, self.t = on, t
        self.substeps, self.cfg_every = substeps, cfg_every
        self.cfg_q, self.cfg_t = cfg_q, cfg_t
        self.progress = progress
        self.n = len(t)
        self.every = max(1, self.n // 200)
        self.last = self.n - 1
        self.c = 0
        self.payload_now = on[0]

    def __call__(self, k: int, tau: Any) -> bool:
        full = self.full
        if full is not None and k % self.cfg_every == 0:
            self.cfg_q[self.c] = full.q
            self.cfg_t[self.c] = self.t[k]
            self.c += 1
        if k == self.last:
            return False
        step = self.plant.step
        for _ in range(self.substeps):
            step(tau)
        now = self.on[k + 1]
        if now != self.payload_now:
            self.payload_now = now
            self.plant.set_payload(self.payload if now else None)
        if self.progress is not None and (k + 1) % self.every == 0:
            self.progress(k + 1, self.n)
        return True
