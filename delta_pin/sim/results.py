"""The result of a closed-loop run: its time series, metrics, and files
(``<name>.json`` metrics and configuration, ``<name>.csv`` time series, ``<name>.npz``
for the playback), each written atomically."""

from __future__ import annotations

import csv
import io
import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..defaults import CONFIG_EVERY
from ..errors import ModelFileError
from ..files import write_text_atomic
from ..robot.model import DeltaModel
from ..robot.parameters import DeltaParameters
from ..trajectory.cycle import CartesianTrajectory
from ..typing import Array
from ..validation import file_stem, output_folder, positive_int
from .jsonfile import json_ready, write_json
from .metrics import Metrics, compute_metrics
from .runfile import RunRecord, warn_open_loops
from .scenarios import Scenario

__all__ = ["RunResult", "run_name", "DEFAULT_CONFIG_EVERY"]

#: Control periods between two full configurations kept for the playback (10 ms at 1 kHz).
DEFAULT_CONFIG_EVERY = CONFIG_EVERY


def run_name(plant: str, scenario: int | Scenario, controller: str) -> str:
    """The file-name stem of a run: ``<plant>-s<scenario>-<controller>``."""
    n = scenario.number if isinstance(scenario, Scenario) else int(scenario)
    stem = f"{plant}-s{n}-{controller}"
    return "".join(c if c.isalnum() or c in "-_." else "_" for c in stem)


@dataclass
class RunResult:
    """One closed-loop run, sampled every ``record_every`` control periods.

    The time series hold N samples each, in SI units.

    Time series:
        t: times [s], (N,).
        q: measured actuated angles [rad] (what the controller saw), (N, 3).
        q_true: true actuated angles [rad], (N, 3) (equal to ``q`` without encoder model).
        dq: measured actuated velocities [rad/s], (N, 3).
        q_desired, dq_desired: joint references [rad], [rad/s], (N, 3).
        x: platform position [m], (N, 3): the full plant's own forward kinematics
            (the truth), the closed form for the simplified plant.
        x_desired: Cartesian reference [m], (N, 3).
        tau: motor torques [N m] applied over [t_k, t_k + T), (N, 3).
        terms: the controller's torque components [N m] (e.g. "feedback",
            "compensation"), each (N, 3).
        payload: whether the payload is on the platform, (N,) bool.

    Full configurations:
        Full plant only, every ``config_every`` control periods.
        t_config: [s], (M,); q_config: (M, nq) (``None`` for the simplified plant,
        whose configurations :meth:`configurations` assembles on demand).

    Other attributes:
        name: file-name stem; plant, controller: kinds/names; scenario; trajectory;
        config: how the run was set up (JSON-ready); control_dt [s];
        closure_residual: the full plant's largest closure residual at the end [m]
        (``None`` otherwise); wall_time: the loop's wall-clock time [s];
        complete: ``False`` for the partial result of a diverged run;
        failure: the divergence message of a partial result.
    """

    name: str
    plant: str
    controller: str
    scenario: Scenario
    trajectory: CartesianTrajectory
    control_dt: float
    t: Array
    q: Array
    q_true: Array
    dq: Array
    q_desired: Array
    dq_desired: Array
    x: Array
    x_desired: Array
    tau: Array
    terms: dict[str, Array]
    payload: NDArray[np.bool_]
    t_config: Array | None = None
    q_config: Array | None = None
    closure_residual: float | None = None
    wall_time: float = 0.0
    complete: bool = True
    failure: str | None = None
    config: dict[str, Any] = field(default_factory=dict)
    params: DeltaParameters | None = None
    _metrics: Metrics | None = field(default=None, init=False, repr=False)
    _configs: dict[int, tuple[Array, Array]] = field(default_factory=dict, init=False, repr=False)

    def __len__(self) -> int:
        return int(self.t.shape[0])

    @property
    def t_last(self) -> float:
        """The time of the last sample [s] (0 without one)."""
        return float(self.t[-1]) if len(self) else 0.0

    @property
    def e_q(self) -> Array:
        """Joint tracking error q_d - q [rad] (true angles), (N, 3)."""
        return self.q_desired - self.q_true

    @property
    def e_x(self) -> Array:
        """Cartesian tracking error X_d - X [m], (N, 3)."""
        return self.x_desired - self.x

    @property
    def metrics(self) -> Metrics:
        """:func:`~delta_pin.metrics.compute_metrics` of the run (computed once)."""
        if self._metrics is None:
            self._metrics = compute_metrics(self.t, self.e_q, self.e_x, self.tau, self.trajectory)
        return self._metrics

    @property
    def payload_mass(self) -> float:
        """The scenario's payload mass [kg] (0 without one)."""
        return self.scenario.payload_mass

    def configurations(self, every: int | None = None) -> tuple[Array, Array]:
        """(t (M,), q (M, nq)): full closed configurations for the Meshcat playback.

        The full plant's are recorded during the run; the simplified plant's are
        assembled in closed form from the true actuated angles every ``every``
        samples (default: :data:`DEFAULT_CONFIG_EVERY` control periods).
        """
        if self.q_config is not None and self.t_config is not None and every is None:
            return self.t_config, self.q_config
        step = every
        if step is None:
            rec = int(self.config.get("record_every", 1)) or 1
            step = max(1, DEFAULT_CONFIG_EVERY // rec)
        step = positive_int("every", step)
        if step not in self._configs:  # assembled once per step (the run file and the HTML)
            dm = DeltaModel.load(self.params)
            idx = np.arange(0, len(self), step)
            qs = np.array([dm.assemble(self.q_true[i], working_mode=False) for i in idx])
            self._configs[step] = (self.t[idx], qs)
        t, qs = self._configs[step]
        return t.copy(), qs.copy()

    # -- export -----------------------------------------------------------------------

    def to_dict(self) -> dict[str, Any]:
        """Metrics, configuration and summary, JSON-ready (what ``<name>.json`` holds)."""
        m = self.metrics
        return json_ready(
            {
                "name": self.name,
                "plant": self.plant,
                "controller": self.controller,
                "scenario": self.scenario.to_dict(),
                "complete": self.complete,
                "failure": self.failure,
                "metrics": m.to_dict(),
                "closure_residual_m": self.closure_residual,
                "wall_time_s": self.wall_time,
                "n_samples": len(self),
                "duration_s": float(self.t[-1] - self.t[0]) if len(self) else 0.0,
                "config": self.config,
            }
        )

    def to_json(self, indent: int | None = 2) -> str:
        """:meth:`to_dict` as a JSON string."""
        return json.dumps(self.to_dict(), indent=indent, allow_nan=False)

    def columns(self) -> tuple[list[str], Array]:
        """The CSV's header and data (N, n_columns): time, payload flag, true and
        measured angles, velocities, references, errors, platform positions, torques
        and the controller's terms, with their SI units in the column names."""
        joints = ("1", "2", "3")
        axes = ("x", "y", "z")
        blocks: list[tuple[list[str], Array]] = [
            (["t_s"], self.t[:, None]),
            (["payload"], self.payload[:, None].astype(float)),
        ]

        def add(names: list[str], arr: Array) -> None:
            blocks.append((names, np.asarray(arr, dtype=float)))

        add([f"q{i}_rad" for i in joints], self.q_true)
        add([f"q{i}_measured_rad" for i in joints], self.q)
        add([f"dq{i}_rad_per_s" for i in joints], self.dq)
        add([f"q{i}_desired_rad" for i in joints], self.q_desired)
        add([f"dq{i}_desired_rad_per_s" for i in joints], self.dq_desired)
        add([f"e_q{i}_rad" for i in joints], self.e_q)
        add([f"{a}_m" for a in axes], self.x)
        add([f"{a}_desired_m" for a in axes], self.x_desired)
        add([f"e_{a}_m" for a in axes], self.e_x)
        add([f"tau{i}_N_m" for i in joints], self.tau)
        for key, arr in self.terms.items():
            add([f"{key}{i}_N_m" for i in joints], arr)
        header = [h for names, _ in blocks for h in names]
        return header, np.hstack([arr for _, arr in blocks])

    def write_csv(self, path: str | Path) -> Path:
        """The time series as CSV (one header row, then one row per sample), atomically."""
        header, data = self.columns()
        buf = io.StringIO()
        csv.writer(buf, lineterminator="\n").writerow(header)
        np.savetxt(buf, data, fmt="%.10g", delimiter=",")
        return write_text_atomic(path, buf.getvalue())

    def replay_arrays(self) -> dict[str, Any]:
        """The arrays of the run file (:class:`~delta_pin.sim.runfile.RunRecord`): t, q (M, nq)
        full configurations, x_desired, x (M, 3), payload (M,) bool, payload_mass [kg],
        q_actuated, q_desired_actuated (M, 3) [rad] and tau (M, 3) [N m]."""
        tc, qc = self.configurations()
        idx = np.clip(np.rint((tc - self.t[0]) / self._sample_dt()).astype(int), 0, len(self) - 1)
        record = RunRecord(
            t=tc,
            q=qc,
            x_desired=self.x_desired[idx],
            x=self.x[idx],
            payload=self.payload[idx],
            payload_mass=self.scenario.payload_mass if self.scenario.carries else None,
            q_actuated=self.q_true[idx],
            q_desired_actuated=self.q_desired[idx],
            tau=self.tau[idx],
        )
        return record.arrays()

    def _sample_dt(self) -> float:
        if len(self) > 1:
            return float(self.t[1] - self.t[0])
        return self.control_dt

    def write_npz(self, path: str | Path) -> Path:
        """The run file (:meth:`replay_arrays`, a :class:`~delta_pin.sim.runfile.RunRecord`)
        as a compressed ``.npz``, atomically; an
        :class:`~delta_pin.errors.OpenLoopWarning` if its configurations are off the closed
        loops (:func:`~delta_pin.sim.runfile.warn_open_loops`)."""
        arrays = self.replay_arrays()
        warn_open_loops(DeltaModel.load(self.params), arrays["t"], arrays["q"], f"run {self.name}")
        return RunRecord(**arrays).save(path)

    def save(
        self, folder: str | Path, *, csv_file: bool = True, npz: bool = True
    ) -> dict[str, Path]:
        """Write ``<name>.json``, ``<name>.csv`` and ``<name>.npz`` into ``folder``
        (created if needed), each atomically. Returns {"json": path, ...}."""
        out_dir = output_folder("folder", folder)
        file_stem("name", self.name)
        try:
            out_dir.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise ModelFileError(out_dir, f"cannot create the folder: {exc.strerror}") from exc
        paths: dict[str, Path] = {}
        if csv_file:
            paths["csv"] = self.write_csv(out_dir / f"{self.name}.csv")
        if npz:
            paths["npz"] = self.write_npz(out_dir / f"{self.name}.npz")
        paths["json"] = write_json(out_dir / f"{self.name}.json", self.to_dict())
        return paths

    def summary(self) -> str:
        """A few human-readable lines: RMSEs, maxima, torque RMS, rests and settling."""
        m = self.metrics
        lines = [
            f"{self.name}: {self.controller} on the {self.plant} plant, scenario "
            f"{self.scenario.number} ({self.scenario.name}), {m.duration:.3f} s, "
            f"{m.n_samples} samples" + ("" if self.complete else f" (PARTIAL: {self.failure})"),
            f"  RMSE_C {m.rmse_cartesian_cm:.5f} cm   RMSE_J {m.rmse_joint_deg:.5f} deg",
            f"  max |e_x| {m.max_cartesian_error_cm:.5f} cm   max |e_q| "
            + " ".join(f"{v:.5f}" for v in m.max_joint_error_deg)
            + " deg",
        ]
        if m.torque_rms is not None:
            lines.append("  torque RMS " + " ".join(f"{v:.4f}" for v in m.torque_rms) + " N m")
        for r in m.steady_state:
            loaded = ", payload" if r.payload and self.scenario.carries else ""
            where = f"  end of rest {r.name or r.index} ({r.duration:g} s{loaded}): "
            if r.n_samples == 0:
                lines.append(where + "not reached")
                continue
            lines.append(
                where + f"|e_q| {r.joint_error_deg:.3e} deg, |e_x| {r.cartesian_error_cm:.3e} cm"
            )
        settle = []
        for s in m.settling:
            label = s.name or str(s.index)
            if s.status == "settled":
                settle.append(f"{label} {s.settling_time:.3f}")
            else:
                settle.append(f"{label} {s.status.replace('_', ' ')}")
        if settle:
            lines.append(
                f"  settling time to {m.settling[0].band * 1e3:g} mm [s]: " + ", ".join(settle)
            )
        if self.closure_residual is not None:
            lines.append(f"  closure residual at the end {self.closure_residual:.3e} m")
        lines.append(f"  wall time {self.wall_time:.2f} s")
        return "\n".join(lines)
