"""Compare the paper's simplified dynamics with the full closed-loop plant.

Along a trajectory: the motor torques each model needs (for the full plant, from
constrained inverse dynamics, :meth:`FullPlant.inverse_dynamics`). Over the
workspace: the joint-space mass matrices M(q) (the full plant's G^T M G) and
gravity torques G(q). Summaries give max, RMS and relative differences.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import ModelFileError
from ..files import atomic_write, write_text_atomic
from ..robot import kinematics as kin
from ..robot.model import MASS_MODELS, MassModel
from ..robot.parameters import DeltaParameters
from ..trajectory.cycle import CartesianTrajectory, default_cycle
from ..typing import Array
from ..validation import allocation, choice, positive_int
from .full_plant import FullPlant
from .paper_model import PaperModel

__all__ = ["ModelComparison", "compare_models", "plot_comparison", "write_comparison"]


def _stats(diff: Array, reference: Array) -> dict[str, float]:
    """max |diff|, RMS of diff, and max |diff| / max |reference| (relative)."""
    scale = float(np.abs(reference).max())
    return {
        "max": float(np.abs(diff).max()),
        "rms": float(np.sqrt(np.mean(diff**2))),
        "relative": float(np.abs(diff).max() / scale) if scale > 0 else float("nan"),
    }


@dataclass
class ModelComparison:
    """The result of :func:`compare_models` (SI units: [N m], [kg m^2])."""

    mass_model: str
    t: Array
    tau_paper: Array
    tau_full: Array
    workspace_points: Array
    mass_paper: Array
    mass_full: Array
    gravity_paper: Array
    gravity_full: Array
    params: DeltaParameters = field(default_factory=DeltaParameters.paper)

    @property
    def summary(self) -> dict[str, dict[str, float]]:
        """Statistics of the differences (full - paper)."""
        mass_rel = np.linalg.norm(self.mass_full - self.mass_paper, axis=(1, 2)) / np.linalg.norm(
            self.mass_paper, axis=(1, 2)
        )
        return {
            "torque_along_path_N_m": _stats(self.tau_full - self.tau_paper, self.tau_paper),
            "mass_matrix_kg_m2": {
                **_stats(self.mass_full - self.mass_paper, self.mass_paper),
                "relative_frobenius_max": float(mass_rel.max()),
                "relative_frobenius_mean": float(mass_rel.mean()),
            },
            "gravity_N_m": _stats(self.gravity_full - self.gravity_paper, self.gravity_paper),
        }

    def to_dict(self) -> dict[str, Any]:
        return {
            "mass_model": self.mass_model,
            "parameters": self.params.to_dict(),
            "path_samples": len(self.t),
            "workspace_points": len(self.workspace_points),
            "summary": self.summary,
        }


def compare_models(
    params: DeltaParameters | None = None,
    mass_model: MassModel = "distributed",
    trajectory: CartesianTrajectory | None = None,
    dt: float = 0.01,
    n_points: int = 300,
    seed: int = 0,
    payload: float = 0.0,
) -> ModelComparison:
    """Torques along ``trajectory`` (default cycle, sampled every ``dt`` [s]) and M, G at
    ``n_points`` seeded random workspace points, for the paper model and the full plant."""
    p = DeltaParameters.paper() if params is None else params
    choice("mass_model", mass_model, MASS_MODELS)
    n_points = positive_int("n_points", n_points)
    # one full plant solve and a few 3x3 matrices a point: about 1 kB each
    allocation("n_points", n_points, n_points, 1000.0)
    seed = positive_int("seed", seed, minimum=0)
    paper = PaperModel(p)
    plant = FullPlant(params=p, mass_model=mass_model)
    if payload:
        from .payload import Payload

        plant.set_payload(Payload(payload))
    traj = default_cycle(p) if trajectory is None else trajectory
    ref = traj.precompute(dt)
    tau_paper = paper.inverse_dynamics(ref.q, ref.dq, ref.ddq, payload)
    tau_full = np.array(
        [
            plant.inverse_dynamics(q, dq, ddq)[0]
            for q, dq, ddq in zip(ref.q, ref.dq, ref.ddq, strict=True)
        ]
    )
    x = kin.sample_workspace(n_points, p, seed=seed)
    q = kin.inverse_kinematics(x, p)
    mass_paper = paper.mass_matrix(q, payload)
    gravity_paper = paper.gravity(q, payload)
    mass_full = np.array([plant.reduced_mass_matrix(qq) for qq in q])
    gravity_full = np.array([plant.reduced_gravity(qq) for qq in q])
    return ModelComparison(
        mass_model=mass_model,
        t=ref.t,
        tau_paper=tau_paper,
        tau_full=tau_full,
        workspace_points=x,
        mass_paper=mass_paper,
        mass_full=mass_full,
        gravity_paper=gravity_paper,
        gravity_full=gravity_full,
        params=p,
    )


def plot_comparison(cmp: ModelComparison, path: str | Path) -> Path:
    """A PNG: torques along the path (both models) and their difference; M differences
    over the workspace against the platform height."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, 2, figsize=(11, 7), constrained_layout=True)
    for j in range(3):
        axes[0, 0].plot(cmp.t, cmp.tau_paper[:, j], f"C{j}-", lw=1.2, label=f"paper, motor {j + 1}")
        axes[0, 0].plot(cmp.t, cmp.tau_full[:, j], f"C{j}--", lw=1.2, label=f"full, motor {j + 1}")
        axes[0, 1].plot(cmp.t, (cmp.tau_full - cmp.tau_paper)[:, j] * 1e3, f"C{j}-", lw=1.2)
    axes[0, 0].set(xlabel="t [s]", ylabel="motor torque [N m]", title="Torque along the cycle")
    axes[0, 0].legend(fontsize=7, ncol=2)
    axes[0, 1].set(
        xlabel="t [s]", ylabel="full - paper [mN m]", title=f"Difference ({cmp.mass_model} plant)"
    )
    z = cmp.workspace_points[:, 2]
    rel = np.linalg.norm(cmp.mass_full - cmp.mass_paper, axis=(1, 2)) / np.linalg.norm(
        cmp.mass_paper, axis=(1, 2)
    )
    axes[1, 0].scatter(z, rel * 100, s=6)
    axes[1, 0].set(
        xlabel="platform z [m]", ylabel="|M_full - M_paper| / |M_paper| [%]", title="Mass matrix"
    )
    grel = np.abs(cmp.gravity_full - cmp.gravity_paper).max(axis=1)
    axes[1, 1].scatter(z, grel, s=6, color="C3")
    axes[1, 1].set(xlabel="platform z [m]", ylabel="max |G_full - G_paper| [N m]", title="Gravity")
    out = Path(path)
    with atomic_write(out, "wb") as fh:
        fig.savefig(fh, dpi=110, format="png")
    plt.close(fig)
    return out


def write_comparison(cmp: ModelComparison, out_dir: str | Path) -> dict[str, Path]:
    """compare_models.json (summary) and compare_models.png in ``out_dir`` (atomic writes)."""
    out = Path(out_dir)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ModelFileError(out, f"cannot create the folder: {exc}") from exc
    js = out / f"compare_models_{cmp.mass_model}.json"
    write_text_atomic(js, json.dumps(cmp.to_dict(), indent=2))
    png = plot_comparison(cmp, out / f"compare_models_{cmp.mass_model}.png")
    return {"json": js, "png": png}
