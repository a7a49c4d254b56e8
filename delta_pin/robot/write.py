"""Write the description files (URDF, Extended-URDF YAML, SRDF) for a set of parameters."""

from __future__ import annotations

from pathlib import Path

from ..errors import ModelFileError
from ..files import write_text_atomic
from .description import closures_yaml, srdf_string, urdf_string
from .model import DeltaModel, named_poses, srdf_disabled_pairs
from .parameters import DeltaParameters


def write_description(
    out_dir: str | Path, params: DeltaParameters | None = None
) -> dict[str, Path]:
    """Write delta.urdf, delta.yaml and delta.srdf into ``out_dir``; return their paths.

    The SRDF's named configurations are assembled with Pinocchio from the URDF
    just written (see :mod:`delta_pin.model`). Files are written to a temporary
    name and renamed, so an interrupted run leaves no half-written file.
    """
    p = DeltaParameters.paper() if params is None else params
    out = Path(out_dir)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ModelFileError(out, f"cannot create the folder: {exc}") from exc
    texts = {"delta.urdf": urdf_string(p), "delta.yaml": closures_yaml(p)}
    paths: dict[str, Path] = {}
    for fname, text in texts.items():
        paths[fname] = write_text_atomic(out / fname, text)
    model = DeltaModel.from_files(paths["delta.urdf"], paths["delta.yaml"], params=p, srdf=None)
    configs = {}
    for pose_name, x in named_poses(p).items():
        q = model.assemble_from_position(x)
        configs[pose_name] = model.joint_values(q)
    srdf = srdf_string(configs, p, srdf_disabled_pairs(model))
    paths["delta.srdf"] = write_text_atomic(out / "delta.srdf", srdf)
    return paths
