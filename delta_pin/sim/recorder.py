"""The preallocated arrays a closed-loop run fills, and the :class:`RunResult` they make."""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..dynamics import FullPlant, Plant, SimplifiedPlant
from ..robot import kinematics as kin
from ..robot.parameters import DeltaParameters
from ..trajectory.cycle import CartesianTrajectory, SampledReference
from ..typing import Array
from .results import RunResult
from .scenarios import Scenario

__all__ = ["Recorder"]


class Recorder:
    """The preallocated arrays of one run (N control periods, one sample every ``rec``)."""

    def __init__(self, n: int, rec: int, cfg_every: int, full: FullPlant | None) -> None:
        m = (n - 1) // rec + 1
        self.rec = rec
        self.q = np.empty((m, 3))
        self.q_true = np.empty((m, 3))
        self.dq = np.empty((m, 3))
        self.x = np.full((m, 3), np.nan)
        self.tau = np.empty((m, 3))
        self.terms: dict[str, Array] = {}
        n_cfg = (n - 1) // cfg_every + 1 if full is not None else 0
        nq = full.q.shape[0] if full is not None else 0
        self.cfg_q = np.empty((n_cfg, nq))
        self.cfg_t = np.empty(n_cfg)
        self.full = full is not None
        self.config: dict[str, Any] = {}

    def add_terms(self, keys: tuple[str, ...]) -> None:
        m = self.q.shape[0]
        self.terms = {key: np.empty((m, 3)) for key in keys}

    def result(
        self,
        j: int,
        c: int,
        wall: float,
        label: str,
        kind: str,
        ctrl_name: str,
        sc: Scenario,
        trajectory: CartesianTrajectory,
        ref: SampledReference,
        on: NDArray[np.bool_],
        plant: Plant,
    ) -> RunResult:
        """The first j samples (and c configurations) as a :class:`RunResult`."""
        rec = self.rec
        params = getattr(plant, "params", None)
        params = params if isinstance(params, DeltaParameters) else None
        qt = self.q_true[:j].copy()
        x = self.x[:j].copy()
        if isinstance(plant, SimplifiedPlant) and j:
            # The simplified plant's platform position is the closed-form FK of its angles.
            try:
                x = np.asarray(kin.forward_kinematics(qt, params), dtype=float).reshape(j, 3)
            except (ArithmeticError, ValueError):  # a diverged run may end off the workspace
                x = np.array([_fk_or_nan(row, params) for row in qt]).reshape(j, 3)
        return RunResult(
            name=label,
            plant=kind,
            controller=ctrl_name,
            scenario=sc,
            trajectory=trajectory,
            control_dt=ref.dt,
            t=ref.t[::rec][:j].copy(),
            q=self.q[:j].copy(),
            q_true=qt,
            dq=self.dq[:j].copy(),
            q_desired=ref.q[::rec][:j].copy(),
            dq_desired=ref.dq[::rec][:j].copy(),
            x=x,
            x_desired=ref.x[::rec][:j].copy(),
            tau=self.tau[:j].copy(),
            terms={key: arr[:j].copy() for key, arr in self.terms.items()},
            payload=on[::rec][:j].copy(),
            t_config=self.cfg_t[:c].copy() if self.full else None,
            q_config=self.cfg_q[:c].copy() if self.full else None,
            wall_time=wall,
            config=self.config,
            params=params,
        )


def _fk_or_nan(q: Array, params: DeltaParameters | None) -> Array:
    try:
        return np.asarray(kin.forward_kinematics(q, params), dtype=float)
    except (ArithmeticError, ValueError):
        return np.full(3, np.nan)
