"""Tracking performance metrics: the paper's RMSE (Eqs. 19-20, Tables IV-V) and
more (maximum errors, torque RMS, steady-state error at the end of each rest,
settling time after each move).

Inputs are sampled signals on a common time base:

* ``t``: times [s], shape (N,), strictly increasing;
* ``e_q``: joint tracking errors e_q = q_d - q [rad], shape (N, 3);
* ``e_x``: Cartesian tracking errors e_x = X_d - X [m], shape (N, 3);
* ``tau``: motor torques [N m], shape (N, 3).

SI units inside; the paper-style outputs are in centimetres (Cartesian) and
degrees (joint), as in Tables IV-V, and say so in their names (``_cm``, ``_deg``).
In the dictionaries of :meth:`Metrics.to_dict` (the ``metrics`` of a run file) every
field with a unit ends with it (``_s``, ``_m``, ``_N_m``, ...: :data:`UNIT_SUFFIXES`).
Every sample counts equally (the paper's 1/N), so the signals should be
sampled uniformly. Bad arrays raise :class:`~delta_pin.errors.InvalidInputError`,
bad scalars :class:`~delta_pin.errors.InvalidParameterError`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields, is_dataclass
from typing import Any, Literal

import numpy as np
from numpy.typing import ArrayLike

from ..trajectory.cycle import CartesianTrajectory
from ..typing import Array
from ..validation import non_negative, positive, real, series
from .jsonfile import json_ready

__all__ = [
    "rmse_cartesian_cm",
    "rmse_joint_deg",
    "improvement_percent",
    "max_cartesian_error_cm",
    "max_joint_error_deg",
    "torque_rms",
    "steady_state_errors",
    "settling_times",
    "RestError",
    "Settling",
    "Metrics",
    "SettlingStatus",
    "UNIT_SUFFIXES",
    "compute_metrics",
    "DEFAULT_STEADY_WINDOW",
    "DEFAULT_SETTLING_BAND",
]


#: Averaging window at the end of each rest for the steady-state error [s].
DEFAULT_STEADY_WINDOW = 0.05
#: Default settling band on the Cartesian error norm [m] (0.1 mm).
DEFAULT_SETTLING_BAND = 1e-4

#: How a unit is spelt at the end of a field name in the files: ``<name>_<suffix>``.
UNIT_SUFFIXES = {"s": "s", "m": "m", "N m": "N_m", "cm": "cm", "deg": "deg"}

#: How the settling after a move ended: "settled" (``settling_time`` finite);
#: "never_settled" (outside the band at the end of its observed window); "not_reached"
#: (the data ends before the window does, outside the band: a partial run, or one
#: shorter than the cycle); "no_window" (the next move starts at once: no time to settle).
SettlingStatus = Literal["settled", "never_settled", "not_reached", "no_window"]

_M_TO_CM = 100.0
_RAD_TO_DEG = 180.0 / math.pi
_TIME_TOL = 1e-9  # [s], slack when comparing sample times with segment times


def _rms_norm(e: Array) -> float:
    return float(np.sqrt(np.mean(np.sum(e**2, axis=1))))


# --------------------------------------------------------------------------------------
# Paper metrics


def rmse_cartesian_cm(e_x: ArrayLike) -> float:
    """Cartesian RMSE of Eq. 19 [cm]: sqrt(1/N sum_k (e_x^2 + e_y^2 + e_z^2)).

    ``e_x`` is the Cartesian error [m], (N, 3); the result is converted to cm
    (Tables IV-V).
    """
    return _rms_norm(series("e_x", e_x, 3)) * _M_TO_CM


def rmse_joint_deg(e_q: ArrayLike) -> float:
    """Joint RMSE of Eq. 20 [deg]: sqrt(1/N sum_k (e_q1^2 + e_q2^2 + e_q3^2)).

    Over the robot's three joints (the paper's e_q4 is a typo). ``e_q`` is the
    joint error [rad], (N, 3); the result is in degrees (Tables IV-V).
    """
    return _rms_norm(series("e_q", e_q, 3)) * _RAD_TO_DEG


def improvement_percent(baseline: float, value: float) -> float:
    """Improvement of ``value`` over ``baseline`` [%]: 100 (baseline - value) / baseline.

    As in Tables IV-V; both finite, ``baseline > 0``.
    """
    b = positive("baseline", baseline)
    return 100.0 * (b - real("value", value)) / b


def max_cartesian_error_cm(e_x: ArrayLike) -> float:
    """Largest Cartesian error norm max_k |e_x(k)| [cm] (``e_x`` in [m], (N, 3))."""
    return float(np.linalg.norm(series("e_x", e_x, 3), axis=1).max()) * _M_TO_CM


def max_joint_error_deg(e_q: ArrayLike) -> Array:
    """Largest absolute joint error per joint max_k |e_qi(k)| [deg], shape (3,)
    (``e_q`` in [rad], (N, 3))."""
    worst: Array = np.abs(series("e_q", e_q, 3)).max(axis=0) * _RAD_TO_DEG  # max(axis=): Any
    return worst


def torque_rms(tau: ArrayLike) -> Array:
    """RMS torque per joint sqrt(1/N sum_k tau_i(k)^2) [N m], shape (3,)."""
    arr = series("tau", tau, 3)
    rms: Array = np.sqrt(np.mean(arr**2, axis=0))  # numpy's mean(axis=) is Any
    return rms


# --------------------------------------------------------------------------------------
# Rests and moves


@dataclass(frozen=True)
class RestError:
    """Steady-state error at the end of one rest.

    Attributes:
        index: the rest's segment index in the cycle.
        name: the rest's name (or ``None``).
        t_start, t_end: the rest [s].
        duration: t_end - t_start [s].
        payload: whether the payload is carried during the rest.
        window: the averaging window actually used [s] (``min(window, duration)``).
        n_samples: samples in the window (0 when the data does not cover it).
        joint_error_deg: mean over the window of |e_q(k)| (Euclidean norm over the
            three joints) [deg]; NaN without samples.
        cartesian_error_cm: mean over the window of |e_x(k)| [cm]; NaN without samples.
    """

    index: int
    name: str | None
    t_start: float = field(metadata={"unit": "s"})
    t_end: float = field(metadata={"unit": "s"})
    duration: float = field(metadata={"unit": "s"})
    payload: bool
    window: float = field(metadata={"unit": "s"})
    n_samples: int
    joint_error_deg: float
    cartesian_error_cm: float

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready, each field with a unit named with it (``t_end_s``); NaN as ``None``."""
        return _with_units(self)


@dataclass(frozen=True)
class Settling:
    """Settling after one move.

    Attributes:
        index: the move's segment index in the cycle.
        name: the move's name (or ``None``).
        t_end: end of the move [s].
        window_end: end of the observation window [s]: the start of the next move,
            or the last sample for the last move.
        distance: the move's length [m].
        band: the band on |e_x| [m].
        settling_time: time after ``t_end`` [s] from which |e_x| <= band up to
            ``window_end``; 0 if already inside at ``t_end``; NaN if it is still
            outside at the end of the window (never settles) or the window holds
            no sample (e.g. a move followed directly by another move).
        status: why (:data:`SettlingStatus`): "settled", "never_settled",
            "not_reached" or "no_window".
    """

    index: int
    name: str | None
    t_end: float = field(metadata={"unit": "s"})
    window_end: float = field(metadata={"unit": "s"})
    distance: float = field(metadata={"unit": "m"})
    band: float = field(metadata={"unit": "m"})
    settling_time: float = field(metadata={"unit": "s"})
    status: SettlingStatus = "settled"

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready, each field with a unit named with it (``band_m``); NaN as ``None``
        (``status`` says why a settling time is missing)."""
        return _with_units(self)


def steady_state_errors(
    t: ArrayLike,
    e_q: ArrayLike,
    e_x: ArrayLike,
    cycle: CartesianTrajectory,
    window: float = DEFAULT_STEADY_WINDOW,
) -> list[RestError]:
    """Steady-state error at the end of each rest of ``cycle``.

    For each rest [t_start, t_end], the norms |e_q(k)| [rad -> deg] and |e_x(k)|
    [m -> cm] are averaged over the samples with t_end - w <= t_k <= t_end,
    w = min(window, rest duration) [s] (default 50 ms). A rest the data does not
    reach gives NaN.
    """
    tt = series("t", t, increasing=True, unit="s")
    eq = series("e_q", e_q, 3, length=tt.shape[0])
    ex = series("e_x", e_x, 3, length=tt.shape[0])
    window = positive("window", window, "s")
    nq = np.linalg.norm(eq, axis=1)
    nx = np.linalg.norm(ex, axis=1)
    out: list[RestError] = []
    for seg in cycle.rests:
        w = min(window, seg.duration)
        sel = (tt >= seg.t_end - w - _TIME_TOL) & (tt <= seg.t_end + _TIME_TOL)
        n = int(sel.sum())
        out.append(
            RestError(
                index=seg.index,
                name=seg.name,
                t_start=seg.t_start,
                t_end=seg.t_end,
                duration=seg.duration,
                payload=seg.payload,
                window=w,
                n_samples=n,
                joint_error_deg=float(nq[sel].mean()) * _RAD_TO_DEG if n else math.nan,
                cartesian_error_cm=float(nx[sel].mean()) * _M_TO_CM if n else math.nan,
            )
        )
    return out


def settling_times(
    t: ArrayLike,
    e_x: ArrayLike,
    cycle: CartesianTrajectory,
    band: float = DEFAULT_SETTLING_BAND,
    rel_band: float = 0.0,
) -> list[Settling]:
    """Settling time after each move of ``cycle``.

    The band on the Cartesian error norm is max(``band`` [m], ``rel_band`` x the
    move's length) (default: a fixed 0.1 mm; ``band=0, rel_band=0.02`` gives the
    classical 2 % criterion). The observation window runs from the move's end to
    the start of the next move (covering the rests in between), or to the last
    sample for the last move. The settling time [s] is the time after the move's
    end from which |e_x| stays within the band until the end of the window; NaN
    if the error is outside the band at the window's last sample, or the window
    holds no sample, and then :attr:`Settling.status` says which.
    """
    tt = series("t", t, increasing=True, unit="s")
    ex = series("e_x", e_x, 3, length=tt.shape[0])
    band = non_negative("band", band, "m")
    rel_band = non_negative("rel_band", rel_band)
    nx = np.linalg.norm(ex, axis=1)
    timeline = cycle.timeline
    out: list[Settling] = []
    for seg in cycle.moves:
        nxt = next((s for s in timeline[seg.index + 1 :] if s.kind != "rest"), None)
        end = nxt.t_start if nxt is not None else float(tt[-1])
        b = max(band, rel_band * seg.distance)
        sel = np.flatnonzero((tt >= seg.t_end - _TIME_TOL) & (tt <= end + _TIME_TOL))
        ts = math.nan
        at_once = nxt is not None and nxt.t_start <= seg.t_end + _TIME_TOL
        status: SettlingStatus = "no_window" if at_once else "not_reached"
        if sel.size and end > seg.t_end:
            outside = nx[sel] > b
            if not outside.any():
                ts, status = 0.0, "settled"
            elif not outside[-1]:
                last = int(np.flatnonzero(outside)[-1])
                ts, status = max(float(tt[sel[last + 1]]) - seg.t_end, 0.0), "settled"
            elif tt[-1] >= end - _TIME_TOL:
                status = "never_settled"
        out.append(
            Settling(
                index=seg.index,
                name=seg.name,
                t_end=seg.t_end,
                window_end=end,
                distance=seg.distance,
                band=b,
                settling_time=ts,
                status=status,
            )
        )
    return out


# --------------------------------------------------------------------------------------
# Bundle


@dataclass(frozen=True)
class Metrics:
    """Tracking metrics of one run (see :func:`compute_metrics`).

    Attributes:
        rmse_cartesian_cm: Eq. 19 [cm].
        rmse_joint_deg: Eq. 20 over the three joints [deg].
        max_cartesian_error_cm: max_k ``|e_x(k)|`` [cm].
        max_joint_error_deg: max_k ``|e_qi(k)|`` per joint [deg], 3 values.
        torque_rms: RMS torque per joint [N m], 3 values (``None`` without torques).
        torque_max: max_k ``|tau_i(k)|`` per joint [N m], 3 values (``None`` without torques).
        steady_state: one :class:`RestError` per rest.
        settling: one :class:`Settling` per move.
        duration: t[-1] - t[0] [s].
        n_samples: N.
    """

    rmse_cartesian_cm: float
    rmse_joint_deg: float
    max_cartesian_error_cm: float
    max_joint_error_deg: tuple[float, float, float]
    torque_rms: tuple[float, float, float] | None = field(metadata={"unit": "N m"})
    torque_max: tuple[float, float, float] | None = field(metadata={"unit": "N m"})
    steady_state: tuple[RestError, ...]
    settling: tuple[Settling, ...]
    duration: float = field(metadata={"unit": "s"})
    n_samples: int

    def to_dict(self) -> dict[str, Any]:
        """Plain JSON-ready dictionary (lists instead of tuples, NaN as ``None``), each
        field with a unit named with it (``torque_rms_N_m``, ``settling[].band_m``)."""
        return _with_units(self)

    def improvement_over(self, baseline: Metrics) -> dict[str, float]:
        """Improvement [%] of these RMSEs over a baseline run's (Tables IV-V):
        ``{"cartesian": ..., "joint": ...}``."""
        return {
            "cartesian": improvement_percent(baseline.rmse_cartesian_cm, self.rmse_cartesian_cm),
            "joint": improvement_percent(baseline.rmse_joint_deg, self.rmse_joint_deg),
        }


def _with_units(obj: Any) -> dict[str, Any]:
    """The fields of the dataclass ``obj``, JSON-ready, each name suffixed with its unit."""
    out: dict[str, Any] = {}
    for f in fields(obj):
        value = getattr(obj, f.name)
        unit = f.metadata.get("unit")
        key = f"{f.name}_{UNIT_SUFFIXES[unit]}" if unit else f.name
        if isinstance(value, tuple) and value and is_dataclass(value[0]):
            out[key] = [_with_units(v) for v in value]
        else:
            out[key] = json_ready(value)
    return out


def _triple(a: Array) -> tuple[float, float, float]:
    return (float(a[0]), float(a[1]), float(a[2]))


def compute_metrics(
    t: ArrayLike,
    e_q: ArrayLike,
    e_x: ArrayLike,
    tau: ArrayLike | None,
    cycle: CartesianTrajectory,
    *,
    window: float = DEFAULT_STEADY_WINDOW,
    band: float = DEFAULT_SETTLING_BAND,
    rel_band: float = 0.0,
) -> Metrics:
    """All metrics of a run.

    Args:
        t: times [s], (N,), strictly increasing.
        e_q: joint errors q_d - q [rad], (N, 3).
        e_x: Cartesian errors X_d - X [m], (N, 3).
        tau: motor torques [N m], (N, 3), or ``None``.
        cycle: the trajectory that was tracked (its rests and moves).
        window: steady-state averaging window [s] (:func:`steady_state_errors`).
        band, rel_band: settling band (:func:`settling_times`).

    Raises:
        InvalidInputError: mismatched shapes, empty arrays, NaN or inf.
    """
    tt = series("t", t, increasing=True, unit="s")
    n = tt.shape[0]
    eq = series("e_q", e_q, 3, length=n)
    ex = series("e_x", e_x, 3, length=n)
    tq = None if tau is None else series("tau", tau, 3, length=n)
    return Metrics(
        rmse_cartesian_cm=rmse_cartesian_cm(ex),
        rmse_joint_deg=rmse_joint_deg(eq),
        max_cartesian_error_cm=max_cartesian_error_cm(ex),
        max_joint_error_deg=_triple(max_joint_error_deg(eq)),
        torque_rms=None if tq is None else _triple(torque_rms(tq)),
        torque_max=None if tq is None else _triple(np.abs(tq).max(axis=0)),
        steady_state=tuple(steady_state_errors(tt, eq, ex, cycle, window)),
        settling=tuple(settling_times(tt, ex, cycle, band, rel_band)),
        duration=float(tt[-1] - tt[0]),
        n_samples=n,
    )
