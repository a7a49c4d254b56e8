"""Read the description files (URDF, closures YAML, optional SRDF) into Pinocchio objects."""

from __future__ import annotations

from pathlib import Path
from typing import NamedTuple

import numpy as np
import pinocchio as pin

from ..errors import ModelFileError
from ..validation import choice
from .closures import build_constraints, read_closures
from .mass_model import MASS_MODELS, MassModel, make_lumped
from .parameters import DeltaParameters

__all__ = ["PinocchioDescription", "read_description"]


class PinocchioDescription(NamedTuple):
    """The files as Pinocchio objects: the tree (gravity and armature set), its geometry, the
    closures and the names they came with."""

    model: pin.Model
    visual_model: pin.GeometryModel
    collision_model: pin.GeometryModel
    constraint_models: pin.StdVec_RigidConstraintModel
    motor_joints: tuple[str, ...]
    closure_pairs: tuple[tuple[str, str], ...]


def read_description(
    urdf: str | Path,
    closures: str | Path,
    params: DeltaParameters,
    mass_model: MassModel = "distributed",
    srdf: str | Path | None = None,
) -> PinocchioDescription:
    """Pinocchio's reading of a URDF and its closures YAML.

    ``params`` are those the files were made from: gravity g [m/s^2], the lumped mass model
    and, where the YAML has no ``rotor_inertia``, the armature I_act [kg m^2]. ``srdf`` adds
    its named configurations (``model.referenceConfigurations``) and rotor parameters, and
    removes its ignored collision pairs.
    """
    choice("mass_model", mass_model, MASS_MODELS)
    urdf, closures = Path(urdf), Path(closures)
    for path in (urdf, closures):
        if not path.is_file():
            raise ModelFileError(path, "no such file")
    try:
        model = pin.buildModelFromUrdf(str(urdf))
        visual = pin.buildGeomFromUrdf(model, str(urdf), pin.GeometryType.VISUAL)
        collision = pin.buildGeomFromUrdf(model, str(urdf), pin.GeometryType.COLLISION)
    except (RuntimeError, ValueError) as exc:
        raise ModelFileError(urdf, f"Pinocchio cannot read it: {exc}") from exc
    spec = read_closures(closures)
    model.gravity = pin.Motion(np.array([0.0, 0.0, -params.g, 0.0, 0.0, 0.0]))
    pairs = tuple((str(a), str(b)) for a, b in spec["closed_loop"])
    constraints = build_constraints(model, pairs, spec["type"], closures)
    rotor = spec.get("rotor_inertia") or {}
    for name in spec["name_mot"]:
        if not model.existJointName(name):
            raise ModelFileError(closures, f"motor joint '{name}' is not in {urdf.name}")
        idx_v = model.joints[model.getJointId(name)].idx_v
        model.armature[idx_v] = float(rotor.get(name, params.I_act))
    if mass_model == "lumped":
        make_lumped(model, params)
    collision.addAllCollisionPairs()
    if srdf is not None:
        _read_srdf(model, collision, Path(srdf))
    return PinocchioDescription(
        model, visual, collision, constraints, tuple(spec["name_mot"]), pairs
    )


def _read_srdf(model: pin.Model, collision: pin.GeometryModel, srdf: Path) -> None:
    """Apply the SRDF: reference configurations, ignored collision pairs, and its rotor
    parameters, which must agree with the armature already set (``pin.loadRotorParameters``
    adds rotor inertia x gear ratio^2 to the armature)."""
    armature = np.array(model.armature).copy()
    try:
        pin.removeCollisionPairs(model, collision, str(srdf))
        pin.loadReferenceConfigurations(model, str(srdf), False)
        rotors = "<rotor_params" in srdf.read_text(encoding="utf-8")
        if rotors:
            model.armature[:] = 0.0
            pin.loadRotorParameters(model, str(srdf), False)
    except (OSError, RuntimeError, ValueError) as exc:
        raise ModelFileError(srdf, f"Pinocchio cannot read it: {exc}") from exc
    from_srdf = np.array(model.armature)
    if rotors and not np.allclose(from_srdf, armature, rtol=1e-12, atol=0.0):
        raise ModelFileError(
            srdf,
            f"its rotor parameters give the armature {from_srdf}, the closures file {armature}",
        )
