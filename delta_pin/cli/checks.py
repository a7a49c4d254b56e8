"""The up-front check of a closed-loop run on the command line: before any work, a run is
refused when its control rate cannot resolve the cycle or when it is beyond the memory
limit, in the words of the options (``--control-rate``, ``--duration``, ``--trajectory``)."""

from __future__ import annotations

from pathlib import Path

from ..errors import InvalidParameterError, SizeLimitError
from ..sim.plan import MIN_PERIODS_PER_SEGMENT, describe, run_periods, shortest_segment
from ..trajectory.cycle import CartesianTrajectory

__all__ = ["check_run", "cycle"]


def check_run(
    traj: CartesianTrajectory, rate: float, duration: float | None, path: Path | None
) -> float:
    """The control period [s] of ``--control-rate`` ``rate`` [Hz] if a run of ``traj`` (the
    cycle of ``--trajectory`` ``path``, ``None`` for the default one) for ``duration`` [s]
    can be done: every segment at least :data:`MIN_PERIODS_PER_SEGMENT` periods, the run as
    many, its size within the memory limit. Errors name the option and what would do."""
    n = MIN_PERIODS_PER_SEGMENT
    dt = 1.0 / rate
    source = "the default cycle" if path is None else str(path)
    seg = shortest_segment(traj)
    if seg.duration < n * dt * (1.0 - 1e-9):
        raise InvalidParameterError(
            "--control-rate",
            rate,
            f"the control rate [Hz] must resolve every segment of {source} (at least {n} "
            f"control periods each); the shortest, {describe(seg)}, gets "
            f"{seg.duration * rate:.3g}: use --control-rate >= {n / seg.duration:g} Hz",
        )
    if duration is not None and duration < n * dt * (1.0 - 1e-9):
        raise InvalidParameterError(
            "--duration",
            duration,
            f"a run must last at least {n} control periods: at --control-rate {rate:g} Hz, "
            f"--duration >= {n * dt:g} s",
        )
    try:
        run_periods(traj, dt, duration)
    except SizeLimitError as exc:
        detail = f"at --control-rate {rate:g} Hz"
        value: object
        if duration is not None:
            name, value = "--duration", duration
        elif path is not None:
            name, value = "--trajectory", str(path)
            detail = f"a cycle of {traj.duration:g} s {detail}"
        else:
            name, value = "--control-rate", rate
            detail = f"over the default cycle's {traj.duration:g} s"
        raise SizeLimitError(name, value, exc.count, exc.nbytes, exc.limit, detail) from None
    return dt


def cycle(path: Path | None) -> CartesianTrajectory:
    """The cycle of ``--trajectory`` (``None``: the default one)."""
    from ..trajectory import default_cycle, load_cycle

    return default_cycle() if path is None else load_cycle(path)
