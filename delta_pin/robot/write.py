"""Write the description files (URDF, closures YAML, SRDF) for a set of parameters."""

from __future__ import annotations

from pathlib import Path

from ..errors import ModelFileError
from ..files import write_text_atomic
from .closures import closures_yaml
from .model import DeltaModel
from .parameters import DeltaParameters, as_params
from .reading import file_path
from .srdf import disabled_collision_pairs, named_poses, srdf_string
from .urdf import urdf_string

__all__ = ["write_description"]


def write_description(
    out_dir: str | Path, params: DeltaParameters | None = None
) -> dict[str, Path]:
    """Write delta.urdf, delta.yaml and delta.srdf into ``out_dir``; return their paths.

    The SRDF's named configurations are assembled with Pinocchio from the URDF just
    written. Each file is written to a temporary name and renamed (no half-written file).
    """
    p = as_params(params)
    out = file_path("out_dir", out_dir)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ModelFileError(out, f"cannot create the folder: {exc}") from exc
    paths = {
        "delta.urdf": write_text_atomic(out / "delta.urdf", urdf_string(p)),
        "delta.yaml": write_text_atomic(out / "delta.yaml", closures_yaml(p)),
    }
    model = DeltaModel.from_files(paths["delta.urdf"], paths["delta.yaml"], params=p)
    configs = {
        name: model.joint_values(model.assemble_from_position(x))
        for name, x in named_poses(p).items()
    }
    srdf = srdf_string(configs, p, disabled_collision_pairs())
    paths["delta.srdf"] = write_text_atomic(out / "delta.srdf", srdf)
    return paths
