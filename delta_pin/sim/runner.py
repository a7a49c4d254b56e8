"""Closed-loop runs: a controller on a plant along a trajectory, in one of the paper's scenarios.

The loop (:func:`run_closed_loop`) is the paper's simulation (Section IV):

* the reference is precomputed on the control grid t_k = k T (T = ``control_dt``,
  default 1 ms, i.e. 1 kHz) by :meth:`CartesianTrajectory.precompute`;
* at each t_k the controller reads the plant's measured actuated state (q, dq)
  and the reference (q_d, dq_d, ddq_d) and returns three motor torques [N m];
* the torques are held constant (zero-order hold) over [t_k, t_k + T), during
  which the plant takes ``T / plant.dt`` integration steps (a whole number, else
  :class:`~delta_pin.errors.InvalidParameterError`);
* the payload of the scenario is put on or taken off at control-period
  boundaries, following the trajectory's ``payload`` flags.

Controllers are any object with ``reset()``, ``step(t, q, dq, q_d, dq_d, ddq_d)
-> tau`` and a ``terms`` dictionary (:mod:`controllers`); model-based ones get
their dynamics through the :class:`controllers.DynamicsModel` interface
(:func:`make_model` gives the paper's :class:`~delta_pin.paper_model.PaperModel`),
so ``controllers`` never imports the plants and the plants never import
``controllers``.

A run returns a :class:`RunResult`: the recorded time series (SI units), the
metrics of :mod:`delta_pin.metrics`, and ``save(folder)`` writing
``<name>.json`` (metrics and configuration), ``<name>.csv`` (time series) and
``<name>.npz`` (arrays for the Meshcat playback of :mod:`delta_pin.viewer`),
each written to a temporary name and renamed, so that an interrupted run never
leaves a partial file.

A run that diverges (non-finite state or torque, tracking error beyond
``max_error``, the plant's own divergence checks) raises
:class:`~delta_pin.errors.SimulationDivergedError` whose ``partial`` attribute
holds the :class:`RunResult` recorded up to that time.
"""

from __future__ import annotations

import csv
import io
import json
import math
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Protocol

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..dynamics.paper_model import PaperModel
from ..dynamics.plant import FullPlant, Payload, Plant, SimplifiedPlant
from ..errors import (
    AssemblyError,
    InvalidInputError,
    InvalidParameterError,
    SimulationDivergedError,
    SingularityError,
)
from ..files import atomic_write
from ..robot import kinematics as kin
from ..robot.parameters import DeltaParameters
from ..trajectory.cycle import CartesianTrajectory, SampledReference
from ..typing import Array
from .metrics import Metrics, compute_metrics

__all__ = [
    "Scenario",
    "SCENARIOS",
    "SCENARIO_2_PAYLOAD",
    "PLANT_KINDS",
    "DEFAULT_CONTROL_DT",
    "DEFAULT_MAX_ERROR",
    "DEFAULT_CONFIG_EVERY",
    "ControllerLike",
    "RunResult",
    "get_scenario",
    "make_plant",
    "make_model",
    "default_plant_dt",
    "plant_kind",
    "run_name",
    "run_closed_loop",
    "simulate",
    "atomic_write",
    "write_json",
]

Progress = Callable[[int, int], None]

#: Default control period [s] (1 kHz, as in the paper).
DEFAULT_CONTROL_DT = 1e-3
#: Default divergence threshold on the joint tracking error [rad] (about 28.6 deg):
#: far beyond any useful tracking (the paper's errors are below 0.1 deg).
DEFAULT_MAX_ERROR = 0.5
#: Default number of control periods between two full configurations kept for the
#: Meshcat playback (10 ms at 1 kHz: 100 frames per second).
DEFAULT_CONFIG_EVERY = 10
#: The plant kinds :func:`make_plant` builds.
PLANT_KINDS: tuple[str, ...] = ("simplified", "full")

#: Scenario 2's load: 1 kg, a 6 cm cube hanging under the platform (centre of mass
#: 3.5 cm below the platform centre). The simplified plant only sees its mass.
SCENARIO_2_PAYLOAD = Payload.box(1.0, (0.06, 0.06, 0.06), com=(0.0, 0.0, -0.035))


class ControllerLike(Protocol):
    """What :func:`run_closed_loop` needs from a controller (every :mod:`controllers` one)."""

    name: str

    def reset(self) -> None: ...

    def step(
        self, t: float, q: Array, dq: Array, q_d: Array, dq_d: Array, ddq_d: Array
    ) -> Array: ...

    @property
    def terms(self) -> Mapping[str, Array]: ...


# --------------------------------------------------------------------------------------
# Scenarios


@dataclass(frozen=True)
class Scenario:
    """A payload schedule.

    Attributes:
        number: the scenario's number (the paper's 1 and 2; any int for custom ones).
        name: a short label.
        description: one sentence.
        payload: the load put on the platform while the trajectory's segments say
            ``payload = true`` (its ``payload_intervals``), or ``None`` (never).
    """

    number: int
    name: str
    description: str = ""
    payload: Payload | None = None

    def __post_init__(self) -> None:
        if isinstance(self.number, bool) or not isinstance(self.number, int):
            raise InvalidParameterError("scenario.number", self.number, "an integer")
        if self.payload is not None and not isinstance(self.payload, Payload):
            raise InvalidParameterError(
                "scenario.payload", self.payload, "a delta_pin.plant.Payload or None"
            )

    @property
    def carries(self) -> bool:
        """Whether the scenario ever puts a (non-zero) payload on the platform."""
        return self.payload is not None and self.payload.mass > 0.0

    @property
    def payload_mass(self) -> float:
        """The payload's mass [kg] (0 without one)."""
        return 0.0 if self.payload is None else float(self.payload.mass)

    def schedule(
        self,
        t: ArrayLike,
        flags: ArrayLike,
        intervals: Sequence[tuple[float, float]] = (),
        tol: float = 1e-9,
    ) -> NDArray[np.bool_]:
        """Whether the payload is on the platform at the control instants t [s], (N,) bool.

        ``flags`` are the trajectory's payload flags at t (``SampledReference.payload``);
        a control instant within ``tol`` [s] of an end of one of its half-open
        ``intervals`` [s] follows the interval (on at its start, off at its end), so
        that rounding in the cycle's cumulated durations (0.2 + 0.2 + 0.2 s is not
        0.6 s in floating point) does not move a switch by a whole control period.
        """
        tt = np.asarray(t, dtype=float)
        f = np.asarray(flags, dtype=bool).copy()
        if f.shape != tt.shape:
            raise InvalidInputError("flags", flags, f"shape {tt.shape} like t")
        if not self.carries:
            return np.zeros(f.shape, dtype=bool)
        for a, b in intervals:
            f[np.abs(tt - a) <= tol] = True
            f[np.abs(tt - b) <= tol] = False
        return f

    def with_payload(self, payload: Payload | None) -> Scenario:
        """The same schedule with another load (e.g. another mass)."""
        return Scenario(self.number, self.name, self.description, payload)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready description (payload mass [kg], com [m], inertia [kg m^2])."""
        p = self.payload
        return {
            "number": self.number,
            "name": self.name,
            "description": self.description,
            "payload": None
            if p is None
            else {
                "mass_kg": float(p.mass),
                "com_m": [float(v) for v in p.com],
                "inertia_kg_m2": [[float(v) for v in row] for row in p.inertia],
            },
        }


#: The paper's two scenarios (Section IV).
SCENARIOS: dict[int, Scenario] = {
    1: Scenario(1, "no payload", "the cycle without any load on the platform"),
    2: Scenario(
        2,
        "1 kg payload",
        "1 kg added to the platform while it is carried from pick to place "
        "(the cycle's payload intervals)",
        SCENARIO_2_PAYLOAD,
    ),
}


def get_scenario(scenario: int | str | Scenario) -> Scenario:
    """A :class:`Scenario` from its number (1, 2, "1", "2") or itself.

    Raises:
        InvalidParameterError: an unknown scenario.
    """
    if isinstance(scenario, Scenario):
        return scenario
    key: Any = scenario
    if isinstance(scenario, str) and scenario.strip().isdigit():
        key = int(scenario.strip())
    if isinstance(key, bool) or key not in SCENARIOS:
        raise InvalidParameterError(
            "scenario", scenario, f"one of {sorted(SCENARIOS)} or a Scenario"
        )
    return SCENARIOS[key]


# --------------------------------------------------------------------------------------
# Plants and models


def default_plant_dt(control_dt: float, max_dt: float = 1e-3) -> float:
    """The largest plant step [s] <= ``max_dt`` that divides ``control_dt`` [s]
    (1 ms at 1 kHz, 0.5 ms at 2 kHz, 1 ms with two steps a period at 500 Hz)."""
    _check_period(control_dt, "control_dt")
    _check_period(max_dt, "max_dt")
    n = max(1, math.ceil(control_dt / max_dt - 1e-9))
    return control_dt / n


def make_plant(
    kind: str,
    *,
    dt: float = 1e-3,
    integrator: str = "rk4",
    mass_model: str = "distributed",
    params: DeltaParameters | None = None,
    **options: Any,
) -> FullPlant | SimplifiedPlant:
    """A plant by kind: ``"simplified"`` (the paper's model, Eq. 12) or ``"full"``
    (the closed-loop multibody Delta in Pinocchio).

    Args:
        kind: one of :data:`PLANT_KINDS`.
        dt: integration step [s].
        integrator: ``"rk4"``, ``"midpoint"`` or ``"semi-implicit"``.
        mass_model: the full plant's ``"distributed"`` (rods with their inertia) or
            ``"lumped"`` (the paper's assumptions); ignored by the simplified plant.
        params: the robot (``None``: the paper's).
        **options: other keyword arguments of the plant's class (``torque_limit``,
            ``friction``, ``encoder``, ...).

    Raises:
        InvalidParameterError: unknown kind or invalid option value.
    """
    key = kind.strip().lower() if isinstance(kind, str) else kind
    if key == "simplified":
        return SimplifiedPlant(params, dt=dt, integrator=integrator, **options)  # type: ignore[arg-type]
    if key == "full":
        return FullPlant(
            params=params,
            mass_model=mass_model,  # type: ignore[arg-type]
            dt=dt,
            integrator=integrator,  # type: ignore[arg-type]
            **options,
        )
    raise InvalidParameterError("plant", kind, f"one of {', '.join(PLANT_KINDS)}")


def make_model(params: DeltaParameters | None = None) -> PaperModel:
    """The dynamics model handed to model-based controllers: the paper's Eq. 12
    (a :class:`controllers.DynamicsModel`), whatever the plant."""
    return PaperModel(params)


def plant_kind(plant: object) -> str:
    """``"full"``, ``"simplified"``, or the class name in lower case for another plant."""
    if isinstance(plant, FullPlant):
        return "full"
    if isinstance(plant, SimplifiedPlant):
        return "simplified"
    return type(plant).__name__.lower()


def _plant_config(plant: object) -> dict[str, Any]:
    out: dict[str, Any] = {
        "kind": plant_kind(plant),
        "class": type(plant).__name__,
        "dt_s": float(getattr(plant, "dt", math.nan)),
    }
    for attr in ("integrator", "mass_model", "torque_limit", "baumgarte"):
        if hasattr(plant, attr):
            value = getattr(plant, attr)
            out[attr] = list(value) if isinstance(value, tuple) else value
    for attr in ("friction", "encoder"):
        if getattr(plant, attr, None) is not None:
            out[attr] = repr(getattr(plant, attr))
    return out


def run_name(plant: str, scenario: int | Scenario, controller: str) -> str:
    """The file-name stem of a run: ``<plant>-s<scenario>-<controller>``."""
    n = scenario.number if isinstance(scenario, Scenario) else int(scenario)
    stem = f"{plant}-s{n}-{controller}"
    return "".join(c if c.isalnum() or c in "-_." else "_" for c in stem)


def _json_ready(value: Any) -> Any:
    """Plain JSON types; NaN and inf become ``None``."""
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        v = float(value)
        return v if math.isfinite(v) else None
    if isinstance(value, np.ndarray):
        return _json_ready(value.tolist())
    if isinstance(value, Mapping):
        return {str(k): _json_ready(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_json_ready(v) for v in value]
    if isinstance(value, Path):
        return str(value)
    return value


def write_json(path: str | Path, data: Any) -> Path:
    """Write ``data`` as indented JSON (NaN as ``null``), atomically; returns the path."""
    text = json.dumps(_json_ready(data), indent=2, allow_nan=False) + "\n"
    with atomic_write(path, "w") as fh:
        fh.write(text)
    return Path(path)


# --------------------------------------------------------------------------------------
# Results


@dataclass
class RunResult:
    """One closed-loop run, sampled every ``record_every`` control periods.

    Time series (N samples, SI units):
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

    Full configurations (full plant only, every ``config_every`` control periods):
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

    def __len__(self) -> int:
        return int(self.t.shape[0])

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
        if isinstance(step, bool) or not isinstance(step, int) or step < 1:
            raise InvalidParameterError("every", every, "an integer >= 1")
        from ..robot.model import DeltaModel

        dm = DeltaModel.load(self.params)
        idx = np.arange(0, len(self), step)
        qs = np.array([dm.assemble(self.q_true[i]) for i in idx])
        return self.t[idx].copy(), qs

    # -- export -----------------------------------------------------------------------

    def to_dict(self) -> dict[str, Any]:
        """Metrics, configuration and summary, JSON-ready (what ``<name>.json`` holds)."""
        m = self.metrics
        return _json_ready(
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
        add([f"dq{i}_rad_s" for i in joints], self.dq)
        add([f"q{i}_desired_rad" for i in joints], self.q_desired)
        add([f"dq{i}_desired_rad_s" for i in joints], self.dq_desired)
        add([f"e_q{i}_rad" for i in joints], self.e_q)
        add([f"{a}_m" for a in axes], self.x)
        add([f"{a}_desired_m" for a in axes], self.x_desired)
        add([f"e_{a}_m" for a in axes], self.e_x)
        add([f"tau{i}_Nm" for i in joints], self.tau)
        for key, arr in self.terms.items():
            add([f"{key}{i}_Nm" for i in joints], arr)
        header = [h for names, _ in blocks for h in names]
        return header, np.hstack([arr for _, arr in blocks])

    def write_csv(self, path: str | Path) -> Path:
        """The time series as CSV (one header row, then one row per sample), atomically."""
        header, data = self.columns()
        buf = io.StringIO()
        csv.writer(buf, lineterminator="\n").writerow(header)
        np.savetxt(buf, data, fmt="%.10g", delimiter=",")
        with atomic_write(path, "w") as fh:
            fh.write(buf.getvalue())
        return Path(path)

    def replay_arrays(self) -> dict[str, Any]:
        """The arrays of the run file (:class:`~delta_pin.sim.record.RunRecord`): t, q (M, nq)
        full configurations, x_desired, x (M, 3), payload (M,) bool, payload_mass [kg],
        q_actuated, q_desired_actuated (M, 3) [rad] and tau (M, 3) [N m]."""
        from .record import RunRecord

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
        """The run file (:meth:`replay_arrays`, a :class:`~delta_pin.sim.record.RunRecord`)
        as a compressed ``.npz``, atomically."""
        from .record import RunRecord

        return RunRecord(**self.replay_arrays()).save(path)

    def save(
        self, folder: str | Path, *, csv_file: bool = True, npz: bool = True
    ) -> dict[str, Path]:
        """Write ``<name>.json``, ``<name>.csv`` and ``<name>.npz`` into ``folder``
        (created if needed), each atomically. Returns {"json": path, ...}."""
        out_dir = Path(folder)
        if out_dir.exists() and not out_dir.is_dir():
            raise InvalidParameterError("folder", str(folder), "a folder (this is a file)")
        out_dir.mkdir(parents=True, exist_ok=True)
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
        t_last = float(self.t[-1]) if len(self) else -math.inf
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
            if math.isfinite(s.settling_time):
                settle.append(f"{label} {s.settling_time:.3f}")
            else:
                settle.append(f"{label} {'not reached' if s.t_end > t_last else 'never'}")
        if settle:
            lines.append(
                f"  settling time to {m.settling[0].band * 1e3:g} mm [s]: " + ", ".join(settle)
            )
        if self.closure_residual is not None:
            lines.append(f"  closure residual at the end {self.closure_residual:.3e} m")
        lines.append(f"  wall time {self.wall_time:.2f} s")
        return "\n".join(lines)


# --------------------------------------------------------------------------------------
# The loop


def _check_period(value: Any, name: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.floating)):
        raise InvalidParameterError(name, value, "a finite period > 0 [s]")
    v = float(value)
    if not (math.isfinite(v) and v > 0.0):
        raise InvalidParameterError(name, value, "a finite period > 0 [s]")
    return v


def _substeps(plant_dt: float, control_dt: float) -> int:
    ratio = control_dt / plant_dt
    n = int(round(ratio))
    if n < 1 or abs(ratio - n) > 1e-9 * max(1.0, ratio):
        raise InvalidParameterError(
            "control_dt",
            control_dt,
            f"must be a whole multiple of the plant's step dt = {plant_dt:g} s "
            f"(control_dt / dt = {ratio:.6g})",
        )
    return n


def _positive_int(value: Any, name: str) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 1:
        raise InvalidParameterError(name, value, "an integer >= 1")
    return int(value)


def run_closed_loop(
    plant: Plant,
    controller: ControllerLike,
    trajectory: CartesianTrajectory,
    scenario: int | Scenario = 1,
    control_dt: float = DEFAULT_CONTROL_DT,
    record_every: int = 1,
    progress: Progress | None = None,
    *,
    duration: float | None = None,
    name: str | None = None,
    max_error: float | None = DEFAULT_MAX_ERROR,
    config_every: int = DEFAULT_CONFIG_EVERY,
    reference: SampledReference | None = None,
) -> RunResult:
    """Run ``controller`` on ``plant`` along ``trajectory`` in ``scenario``.

    Args:
        plant: a :class:`~delta_pin.plant.Plant` (reset here to the trajectory's
            start at rest; its payload is set by the scenario).
        controller: reset here, then stepped once every ``control_dt``.
        trajectory: the cycle to track (its rests and moves also define the metrics).
        scenario: 1, 2 or a :class:`Scenario`.
        control_dt: control period T [s]; ``plant.dt`` must divide it.
        record_every: keep one sample every so many control periods (1: all; the
            metrics assume uniform samples).
        progress: called as ``progress(done, total)`` (control periods) about 200
            times during the run and once at its end.
        duration: simulated time [s] (default: the trajectory's; after its end the
            reference holds the final point).
        name: the result's file-name stem (default :func:`run_name`).
        max_error: divergence threshold on the norm |q_d - q| over the three joints
            [rad]; ``None``: none.
        config_every: for the full plant, keep its full configuration every so many
            control periods (for the Meshcat playback).
        reference: a precomputed ``trajectory.precompute(control_dt, duration)``
            (to share it between runs); computed here when ``None``.

    Returns:
        A :class:`RunResult`.

    Raises:
        InvalidParameterError: a bad period, ``record_every``, ``config_every`` or
            ``max_error``, or ``plant.dt`` not dividing ``control_dt``.
        InvalidInputError: a reference sampled at another period, or a controller
            that does not return three torques.
        SimulationDivergedError: the run diverged (non-finite state or torque,
            tracking error above ``max_error``, or the plant's own check); its
            ``partial`` holds the :class:`RunResult` up to that time.
    """
    sc = get_scenario(scenario)
    if not isinstance(trajectory, CartesianTrajectory):
        raise InvalidParameterError("trajectory", trajectory, "a CartesianTrajectory")
    dt_c = _check_period(control_dt, "control_dt")
    substeps = _substeps(_check_period(plant.dt, "plant.dt"), dt_c)
    rec = _positive_int(record_every, "record_every")
    cfg_every = _positive_int(config_every, "config_every")
    if max_error is not None and not (
        isinstance(max_error, (int, float))
        and not isinstance(max_error, bool)
        and math.isfinite(max_error)
        and max_error > 0.0
    ):
        raise InvalidParameterError("max_error", max_error, "a finite angle > 0 [rad] or None")
    lim = math.inf if max_error is None else float(max_error)
    if reference is None:
        ref = trajectory.precompute(dt_c, duration)
    else:
        ref = reference
        if abs(ref.dt - dt_c) > 1e-12 * dt_c:
            raise InvalidInputError("reference", ref.dt, f"a reference sampled at {dt_c} s")
    kind = plant_kind(plant)
    ctrl_name = str(getattr(controller, "name", type(controller).__name__))
    label = run_name(kind, sc, ctrl_name) if name is None else name
    on = sc.schedule(ref.t, ref.payload, trajectory.payload_intervals)
    full = plant if isinstance(plant, FullPlant) else None
    rc = _Recorder(len(ref), rec, cfg_every, full)
    rc.config = {
        "plant": _plant_config(plant),
        "controller": {"name": ctrl_name, "repr": repr(controller)},
        "scenario": sc.to_dict(),
        "trajectory": {
            "name": trajectory.name,
            "duration_s": trajectory.duration,
            "cycle": trajectory.to_dict(),
        },
        "control_dt_s": dt_c,
        "control_rate_hz": 1.0 / dt_c,
        "plant_substeps": substeps,
        "simulated_duration_s": float(ref.t[-1]),
        "record_every": rec,
        "config_every": cfg_every if full is not None else None,
        "max_error_rad": max_error,
    }

    def finish(j: int, c: int, wall: float) -> RunResult:
        return rc.result(j, c, wall, label, kind, ctrl_name, sc, trajectory, ref, on, plant)

    plant.reset(ref.q[0])
    controller.reset()
    payload_now = bool(on[0])
    plant.set_payload(sc.payload if payload_now else None)

    # Local names: the loop runs 10^4 times per run.
    n = len(ref)
    t_ref, q_ref, dq_ref, ddq_ref = ref.t, ref.q, ref.dq, ref.ddq
    rec_q, rec_qt, rec_dq, rec_x, rec_tau = rc.q, rc.q_true, rc.dq, rc.x, rc.tau
    cfg_q, cfg_t = rc.cfg_q, rc.cfg_t
    measure, actual, step_plant = plant.measure, plant.actuated_position, plant.step
    # Without an encoder model the measured angles are the true ones: skip the copy.
    exact = getattr(plant, "encoder", False) is None
    platform = None if isinstance(plant, SimplifiedPlant) else plant.platform_position
    step_ctrl = controller.step
    t_list: list[float] = t_ref.tolist()
    on_list: list[bool] = on.tolist()
    lim2 = lim * lim
    every = max(1, n // 200)
    term_keys: tuple[str, ...] = ()
    rec_terms: list[Array] = []
    j = 0  # samples recorded
    c = 0  # configurations recorded
    t0 = time.perf_counter()
    try:
        for k in range(n):
            q, dq = measure()
            qt = q if exact else actual()
            qd = q_ref[k]
            e = qd - qt
            if not e @ e <= lim2:  # also catches NaN
                raise _state_diverged(t_list[k], qt, dq, e, lim)
            tau = step_ctrl(t_list[k], q, dq, qd, dq_ref[k], ddq_ref[k])
            if k == 0:
                tau = np.asarray(tau, dtype=float)
                if tau.shape != (3,):
                    raise InvalidInputError(
                        "tau", tau, f"controller {ctrl_name!r} must return three torques [N m]"
                    )
                term_keys = tuple(controller.terms)
                rc.add_terms(term_keys)
                rec_terms = [rc.terms[key] for key in term_keys]
            if not tau @ tau < math.inf:  # NaN, inf (or beyond 1e154 N m)
                raise _torque_diverged(t_list[k], qt, dq, tau, ctrl_name)
            if k % rec == 0:
                rec_q[j] = q
                rec_qt[j] = qt
                rec_dq[j] = dq
                rec_tau[j] = tau
                if term_keys:
                    terms = controller.terms
                    for key, arr in zip(term_keys, rec_terms, strict=True):
                        arr[j] = terms[key]
                if platform is not None:
                    rec_x[j] = platform()
                j += 1
            if full is not None and k % cfg_every == 0:
                cfg_q[c] = full.q
                cfg_t[c] = t_list[k]
                c += 1
            if k == n - 1:
                break
            for _ in range(substeps):
                step_plant(tau)
            if on_list[k + 1] != payload_now:
                payload_now = on_list[k + 1]
                plant.set_payload(sc.payload if payload_now else None)
            if progress is not None and (k + 1) % every == 0:
                progress(k + 1, n)
    except SimulationDivergedError as exc:
        part = finish(j, c, time.perf_counter() - t0)
        part.complete = False
        part.failure = exc.reason
        exc.partial = part
        raise
    except (SingularityError, AssemblyError) as exc:
        # the state left the region where the kinematics (of the plant or of a
        # controller's model) exist: a divergence too, and the run so far is kept
        part = finish(j, c, time.perf_counter() - t0)
        part.complete = False
        part.failure = str(exc)
        state = plant.actuated_position(), plant.actuated_velocity()
        err = SimulationDivergedError(plant.time, state[0], state[1], str(exc), part)
        raise err from exc
    wall = time.perf_counter() - t0
    if progress is not None:
        progress(n, n)
    result = finish(j, c, wall)
    if full is not None:
        result.closure_residual = float(full.closure_residual())
    return result


class _Recorder:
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


def _state_diverged(t: float, q: Array, dq: Array, e: Array, lim: float) -> SimulationDivergedError:
    if not (np.isfinite(q).all() and np.isfinite(dq).all()):
        return SimulationDivergedError(t, q, dq, "the plant's state is not finite")
    return SimulationDivergedError(
        t,
        q,
        dq,
        f"joint tracking error |q_d - q| = {float(np.sqrt(e @ e)):.4g} rad exceeds "
        f"max_error = {lim:g} rad",
    )


def _torque_diverged(
    t: float, q: Array, dq: Array, tau: Array, ctrl_name: str
) -> SimulationDivergedError:
    if not np.isfinite(dq).all():
        return SimulationDivergedError(t, q, dq, "the plant's velocity is not finite")
    what = "a non-finite" if not np.isfinite(tau).all() else "an overflowing"
    return SimulationDivergedError(
        t, q, dq, f"controller {ctrl_name!r} returned {what} torque {tau.tolist()} [N m]"
    )


def _fk_or_nan(q: Array, params: DeltaParameters | None) -> Array:
    try:
        return np.asarray(kin.forward_kinematics(q, params), dtype=float)
    except (ArithmeticError, ValueError):
        return np.full(3, np.nan)


# --------------------------------------------------------------------------------------
# One case, from names


def simulate(
    controller: str = "pd-bsnn",
    plant: str = "simplified",
    scenario: int | Scenario = 1,
    trajectory: CartesianTrajectory | str | Path | None = None,
    *,
    control_dt: float = DEFAULT_CONTROL_DT,
    plant_dt: float | None = None,
    integrator: str = "rk4",
    mass_model: str = "distributed",
    duration: float | None = None,
    params: DeltaParameters | None = None,
    controller_options: Mapping[str, Any] | None = None,
    plant_options: Mapping[str, Any] | None = None,
    record_every: int = 1,
    progress: Progress | None = None,
    name: str | None = None,
    max_error: float | None = DEFAULT_MAX_ERROR,
) -> RunResult:
    """Build a plant, a controller and a trajectory by name and run them.

    Args:
        controller: a name of :func:`controllers.make_controller` ("pd", "pd-bsnn",
            "pid", "pd-gravity", "computed-torque"); model-based ones get
            :func:`make_model`.
        plant: "simplified" or "full".
        scenario: 1, 2 or a :class:`Scenario`.
        trajectory: a cycle, a cycle file (.toml / .json, see
            :func:`~delta_pin.trajectory.load_cycle`) or ``None`` (the default cycle).
        control_dt: control period [s]. plant_dt: the plant's step [s] (default
            :func:`default_plant_dt`). integrator, mass_model: see :func:`make_plant`.
        duration: simulated time [s] (default: the trajectory's).
        params: the robot (``None``: the paper's).
        controller_options: keyword arguments of the controller (gains, order, ...).
        plant_options: other keyword arguments of the plant.
        record_every, progress, name, max_error: see :func:`run_closed_loop`.
    """
    import controllers as ctl

    from ..trajectory.cycle import default_cycle, load_cycle

    if trajectory is None:
        traj = default_cycle(params)
    elif isinstance(trajectory, CartesianTrajectory):
        traj = trajectory
    else:
        traj = load_cycle(trajectory, params)
    dt_c = _check_period(control_dt, "control_dt")
    dt_p = default_plant_dt(dt_c) if plant_dt is None else _check_period(plant_dt, "plant_dt")
    plant_obj = make_plant(
        plant,
        dt=dt_p,
        integrator=integrator,
        mass_model=mass_model,
        params=params,
        **dict(plant_options or {}),
    )
    ctrl = ctl.make_controller(
        controller, make_model(params), dt=dt_c, **dict(controller_options or {})
    )
    return run_closed_loop(
        plant_obj,
        ctrl,
        traj,
        scenario,
        dt_c,
        record_every,
        progress,
        duration=duration,
        name=name,
        max_error=max_error,
    )
