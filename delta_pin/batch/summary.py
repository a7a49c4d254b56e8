"""A run's metrics accumulated during the loop, without recording its signals.

:func:`~delta_pin.sim.metrics.compute_metrics` reads the recorded errors and torques of a
run; a sweep needs only those metrics, so the batch engine can keep, per robot, a few sums
and extremes instead of every period's signals (``run_batch(..., record=False)``): a
constant-size accumulator row (:func:`accumulator_size`) instead of about 0.65 MB for each
robot and 2 s at 1 kHz.

Per control sample k the loop calls :func:`accumulate` with the true angles q, the platform
centre X, the torque tau and the reference; :func:`windows` says beforehand which samples
fall in each rest's steady-state window and in each move's settling window, as
:func:`~delta_pin.sim.metrics.steady_state_errors` and
:func:`~delta_pin.sim.metrics.settling_times` select them; :func:`metrics_of` turns a row
back into the same :class:`~delta_pin.sim.metrics.Metrics`. The sums run in sample order
(compute_metrics' numpy means sum pairwise), so the two agree to rounding, not to the bit
(tests/batch/test_summary.py).

Accumulator row (:data:`SUMS` = 12 slots, then 3 a window):
0 sum |e_x|^2 [m^2], 1 sum |e_q|^2 [rad^2], 2 max |e_x|^2 [m^2], 3-5 max |e_qi| [rad],
6-8 sum tau_i^2 [N^2 m^2], 9-11 max |tau_i| [N m]; a rest window: sum |e_q| [rad],
sum |e_x| [m], samples; a move window: the last sample index outside the band (-1: none),
unused, samples.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..robot.parameters import DeltaParameters
from ..sim.metrics import (
    _M_TO_CM,
    _RAD_TO_DEG,
    _TIME_TOL,
    DEFAULT_SETTLING_BAND,
    DEFAULT_STEADY_WINDOW,
    Metrics,
    RestError,
    Settling,
    SettlingStatus,
)
from ..sim.scenarios import Scenario
from ..trajectory.cycle import CartesianTrajectory
from ..typing import Array

__all__ = [
    "SUMS", "REST", "MOVE", "HELPERS", "accumulate", "accumulator_size", "empty_row", "windows",
    "metrics_of", "RunSummary",
]  # fmt: skip

#: Slots before the windows'.
SUMS = 12
#: Window kinds (column 0 of a window row).
REST, MOVE = 0.0, 1.0


def accumulate(
    acc: np.ndarray,
    x_d: np.ndarray,
    q_d: np.ndarray,
    q: np.ndarray,
    x: np.ndarray,
    tau: np.ndarray,
    win: np.ndarray,
    n_win: int,
    k: int,
) -> None:
    """Add control sample k to the accumulator row ``acc``: the reference x_d [m], q_d [rad]
    (3,), the true angles q [rad], the platform centre x [m], the torque tau [N m];
    ``win`` (W, 4) the case's windows (kind, first and last sample, band [m]), n_win used."""
    ex0, ex1, ex2 = x_d[0] - x[0], x_d[1] - x[1], x_d[2] - x[2]
    nx2 = ex0 * ex0 + ex1 * ex1 + ex2 * ex2
    nq2 = 0.0
    for j in range(3):
        e = q_d[j] - q[j]
        nq2 += e * e
        acc[3 + j] = max(acc[3 + j], abs(e))
        acc[6 + j] += tau[j] * tau[j]
        acc[9 + j] = max(acc[9 + j], abs(tau[j]))
    acc[0] += nx2
    acc[1] += nq2
    acc[2] = max(acc[2], nx2)
    for w in range(n_win):
        if win[w, 1] <= k <= win[w, 2]:
            o = SUMS + 3 * w
            acc[o + 2] += 1.0
            if win[w, 0] == REST:
                acc[o] += math.sqrt(nq2)
                acc[o + 1] += math.sqrt(nx2)
            elif math.sqrt(nx2) > win[w, 3]:
                acc[o] = k


#: The functions :mod:`.kernels` compiles.
HELPERS: tuple[str, ...] = ("accumulate",)


def accumulator_size(n_windows: int) -> int:
    """Slots of an accumulator row with ``n_windows`` windows."""
    return SUMS + 3 * n_windows


def empty_row(win: Array) -> Array:
    """A fresh accumulator row for the windows ``win`` (the moves' last-outside at -1)."""
    row = np.zeros(accumulator_size(len(win)))
    for w in range(len(win)):
        if win[w, 0] == MOVE:
            row[SUMS + 3 * w] = -1.0
    return row


def windows(
    t: Array,
    cycle: CartesianTrajectory,
    window: float = DEFAULT_STEADY_WINDOW,
    band: float = DEFAULT_SETTLING_BAND,
) -> Array:
    """The windows (W, 4) of ``cycle`` on the sample times t [s]: one row per rest (its
    steady-state window t_end - min(window, duration) <= t_k <= t_end) and per move (its
    settling window t_end <= t_k <= the next move's start, the last for the last move), with
    the first and last sample index (first > last: empty) and the band [m] (moves)."""
    out: list[tuple[float, float, float, float]] = []
    for seg in cycle.rests:
        w = min(window, seg.duration)
        sel = np.flatnonzero((t >= seg.t_end - w - _TIME_TOL) & (t <= seg.t_end + _TIME_TOL))
        out.append((REST, *_span(sel), 0.0))
    timeline = cycle.timeline
    for seg in cycle.moves:
        nxt = next((s for s in timeline[seg.index + 1 :] if s.kind == "move"), None)
        hi = np.inf if nxt is None else nxt.t_start + _TIME_TOL
        sel = np.flatnonzero((t >= seg.t_end - _TIME_TOL) & (t <= hi))
        out.append((MOVE, *_span(sel), band))
    return np.array(out, dtype=float).reshape(len(out), 4)


def _span(sel: Any) -> tuple[float, float]:
    return (float(sel[0]), float(sel[-1])) if sel.size else (1.0, 0.0)


def metrics_of(acc: Array, n: int, t: Array, cycle: CartesianTrajectory, win: Array) -> Metrics:
    """The :class:`~delta_pin.sim.metrics.Metrics` of a run from its accumulator row after
    its first n samples (times t [s], at least n of them) on ``cycle`` with the windows
    ``win`` (:func:`windows`).

    Raises:
        InvalidInputError: n < 1, or a sum is not finite (a run that left the workspace),
            as compute_metrics refuses non-finite errors.
    """
    from ..errors import InvalidInputError

    if n < 1:
        raise InvalidInputError("n_samples", n, "at least one sample")
    if not np.isfinite(acc).all():
        raise InvalidInputError("e_x", "non-finite", "finite tracking errors (the run's sums)")
    last_t = float(t[n - 1])
    rests: list[RestError] = []
    settle: list[Settling] = []
    w = 0
    for seg in cycle.rests:
        o = SUMS + 3 * w
        count = int(acc[o + 2])
        rests.append(
            RestError(
                index=seg.index, name=seg.name, t_start=seg.t_start, t_end=seg.t_end,
                duration=seg.duration, payload=seg.payload,
                window=min(DEFAULT_STEADY_WINDOW, seg.duration), n_samples=count,
                joint_error_deg=acc[o] / count * _RAD_TO_DEG if count else math.nan,
                cartesian_error_cm=acc[o + 1] / count * _M_TO_CM if count else math.nan,
            )
        )  # fmt: skip
        w += 1
    timeline = cycle.timeline
    for seg in cycle.moves:
        o = SUMS + 3 * w
        nxt = next((s for s in timeline[seg.index + 1 :] if s.kind == "move"), None)
        end = nxt.t_start if nxt is not None else last_t
        count = int(acc[o + 2])
        last_in = min(int(win[w, 2]), n - 1)  # the window's last sample the run reached
        outside_at = int(acc[o])
        ts = math.nan
        at_once = nxt is not None and nxt.t_start <= seg.t_end + _TIME_TOL
        status: SettlingStatus = "no_window" if at_once else "not_reached"
        if count and end > seg.t_end:
            if outside_at < 0:
                ts, status = 0.0, "settled"
            elif outside_at < last_in:
                ts, status = max(float(t[outside_at + 1]) - seg.t_end, 0.0), "settled"
            elif last_t >= end - _TIME_TOL:
                status = "never_settled"
        settle.append(
            Settling(
                index=seg.index, name=seg.name, t_end=seg.t_end, window_end=end,
                distance=seg.distance, band=float(win[w, 3]), settling_time=ts, status=status,
            )
        )  # fmt: skip
        w += 1
    tq_rms = tuple(math.sqrt(acc[6 + j] / n) for j in range(3))
    tq_max = tuple(float(acc[9 + j]) for j in range(3))
    return Metrics(
        rmse_cartesian_cm=math.sqrt(acc[0] / n) * _M_TO_CM,
        rmse_joint_deg=math.sqrt(acc[1] / n) * _RAD_TO_DEG,
        max_cartesian_error_cm=math.sqrt(acc[2]) * _M_TO_CM,
        max_joint_error_deg=_three(acc[3:6] * _RAD_TO_DEG),
        torque_rms=_three(tq_rms),
        torque_max=_three(tq_max),
        steady_state=tuple(rests),
        settling=tuple(settle),
        duration=float(t[n - 1] - t[0]),
        n_samples=n,
    )


def _three(a: Any) -> tuple[float, float, float]:
    return (float(a[0]), float(a[1]), float(a[2]))


@dataclass(eq=False, slots=True)
class RunSummary:
    """A batched run without its signals (``run_batch(..., record=False)``): what a sweep's
    row reads of a :class:`~delta_pin.sim.results.RunResult` (its name, kinds, length,
    last time, loop wall time, :attr:`metrics`, completeness), from the accumulators.

    Attributes:
        n_samples: control samples the run reached; t: the reference's sample times [s]
            (shared, at least n_samples); window: the windows (:func:`windows`, shared);
        accumulators: the run's accumulator row; wall_time: the loop's wall time [s];
        closure_residual: ``None`` (the closed form has no cut joints).
    """

    name: str
    plant: str
    controller: str
    scenario: Scenario
    trajectory: CartesianTrajectory
    control_dt: float
    n_samples: int
    t: Array = field(repr=False)
    window: Array = field(repr=False)
    accumulators: Array = field(repr=False)
    wall_time: float = 0.0
    params: DeltaParameters | None = None
    complete: bool = True
    failure: str | None = None
    closure_residual: float | None = None

    def __len__(self) -> int:
        return self.n_samples

    @property
    def t_last(self) -> float:
        """The time of the last sample [s] (0 without one)."""
        return float(self.t[self.n_samples - 1]) if self.n_samples else 0.0

    @property
    def metrics(self) -> Metrics:
        """The run's :class:`~delta_pin.sim.metrics.Metrics` (:func:`metrics_of`), computed
        at each access and not kept: a summary stays a few hundred bytes."""
        return metrics_of(self.accumulators, self.n_samples, self.t, self.trajectory, self.window)
