"""The run record: the ``.npz`` file of one run (written by the runner, replayed by the viewer).

The file holds ``t`` and ``q`` and, when known, the other arrays of :class:`RunRecord`, under
the field names; keys it does not know are ignored on reading.
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..errors import InvalidInputError, InvalidParameterError, RunFileError
from ..files import atomic_write
from ..typing import Array
from ..validation import array, flags, positive

__all__ = ["RunRecord", "KEYS"]

#: The arrays of a run file, in the order they are written.
KEYS = (
    "t",
    "q",
    "x_desired",
    "x",
    "payload",
    "q_actuated",
    "q_desired_actuated",
    "tau",
    "payload_mass",
)


@dataclass
class RunRecord:
    """One recorded run, as :func:`~delta_pin.view.play_file` and
    :func:`~delta_pin.view.export_file` read it.

    Attributes:
        t: times [s], (N,), non-decreasing.
        q: full configurations, (N, nq).
        x_desired: desired platform positions [m], (M, 3), or None.
        x: actual platform positions [m], (K, 3), or None (the viewer computes them from q).
        payload: (N,) booleans, True while the payload is carried, or None.
        payload_mass: the payload's mass [kg], or None.
        q_actuated, q_desired_actuated: true and desired actuated angles [rad], (N, 3), or None.
        tau: joint torques [N m], (N, 3), or None.
    """

    t: Array
    q: Array
    x_desired: Array | None = None
    x: Array | None = None
    payload: NDArray[np.bool_] | None = None
    payload_mass: float | None = None
    q_actuated: Array | None = None
    q_desired_actuated: Array | None = None
    tau: Array | None = None

    @classmethod
    def load(cls, path: str | os.PathLike[str], nq: int | None = None) -> RunRecord:
        """Read and validate a run file; ``nq`` checks the width of ``q``.

        Raises :class:`~delta_pin.errors.RunFileError` naming the file and the key.
        """
        path = Path(path)
        if not path.is_file():
            raise RunFileError(path, None, "no such file")
        try:
            with np.load(path, allow_pickle=False) as npz:
                arrays = {k: np.asarray(npz[k]) for k in npz.files}
        except (OSError, ValueError, EOFError) as exc:
            raise RunFileError(path, None, f"not a readable .npz file: {exc}") from exc
        return cls.from_arrays(arrays, nq=nq, source=path)

    @classmethod
    def from_arrays(
        cls,
        arrays: Mapping[str, Any],
        nq: int | None = None,
        source: str | os.PathLike[str] = "<arrays>",
    ) -> RunRecord:
        """Validate arrays keyed as in the file (:class:`~delta_pin.errors.RunFileError`)."""

        def field(key: str, shape: tuple[int | None, ...], unit: str = "") -> Array:
            try:
                return array(key, arrays[key], shape, unit)
            except InvalidInputError as exc:
                raise RunFileError(source, key, exc.valid) from exc

        for key in ("t", "q"):
            if key not in arrays:
                raise RunFileError(
                    source, key, f"missing (there are {sorted(arrays) or 'no arrays'})"
                )
        t = field("t", (None,), "s")
        if np.any(np.diff(t) < 0):
            raise RunFileError(source, "t", "times must be non-decreasing")
        out = cls(t=t, q=field("q", (t.size, nq)))
        for key in ("x_desired", "x"):
            if key in arrays:
                setattr(out, key, field(key, (None, 3), "m"))
        for key in ("q_actuated", "q_desired_actuated", "tau"):
            if key in arrays:
                setattr(out, key, field(key, (t.size, 3)))
        try:
            if "payload" in arrays:
                out.payload = flags("payload", arrays["payload"], t.size)
            if "payload_mass" in arrays:
                mass = np.asarray(arrays["payload_mass"])[()]
                out.payload_mass = positive("payload_mass", mass, "kg")
        except (InvalidInputError, InvalidParameterError) as exc:
            raise RunFileError(source, exc.name, exc.valid) from exc
        return out

    def arrays(self) -> dict[str, Any]:
        """The file's arrays: those set, in :data:`KEYS` order (``payload_mass`` 0-d float64)."""
        out: dict[str, Any] = {}
        for key in KEYS:
            value = getattr(self, key)
            if value is not None:
                out[key] = np.float64(value) if key == "payload_mass" else value
        return out

    def save(self, path: str | os.PathLike[str]) -> Path:
        """Write the record as a compressed ``.npz`` at ``path`` (atomically); return the path."""
        with atomic_write(path, "wb") as fh:
            np.savez_compressed(fh, **self.arrays())
        return Path(path)
