"""Read the description files (URDF, closures YAML, optional SRDF) into Pinocchio objects,
or build the same tree and closures in memory without its geometry (:func:`tree_description`)."""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np
import pinocchio as pin

from ..errors import ModelFileError
from ..validation import choice, file_path
from .closures import build_constraints, closures_spec, read_closures
from .generated import parameter_mismatch
from .mass_model import MASS_MODELS, MassModel, make_lumped
from .parameters import DeltaParameters, as_params
from .urdf import urdf_string

__all__ = [
    "MAX_XML_DEPTH",
    "PinocchioDescription",
    "check_made_from",
    "check_xml",
    "file_path",
    "read_description",
    "read_srdf",
    "tree_description",
]

#: Deepest element nesting of an XML description handed to Pinocchio (its SRDF and MJCF
#: parsers recurse, and crash the interpreter on a file nested thousands deep); the Delta's
#: files nest fewer than 15 levels.
MAX_XML_DEPTH = 256

#: The source named by the errors of :func:`tree_description` (there is no file).
_GENERATED = "delta.urdf (generated in memory)"


def check_xml(path: Path, what: str) -> None:
    """``path`` is a readable XML file nested at most :data:`MAX_XML_DEPTH` deep (else
    :class:`ModelFileError`), so that Pinocchio's parsers can be given it."""
    depth = deepest = 0
    try:
        for event, _ in ET.iterparse(path, events=("start", "end")):
            depth += 1 if event == "start" else -1
            deepest = max(deepest, depth)
            if deepest > MAX_XML_DEPTH:
                break
    except (ET.ParseError, OSError, ValueError) as exc:
        raise ModelFileError(path, f"not a readable {what} (XML): {exc}") from exc
    if deepest > MAX_XML_DEPTH:
        raise ModelFileError(path, f"nested deeper than {MAX_XML_DEPTH} levels: not a {what}")


def check_made_from(path: Path, params: DeltaParameters) -> None:
    """:class:`ModelFileError` if the header of the generated file ``path`` records other
    parameters than ``params`` (a file without the header is not checked here)."""
    try:
        text = path.read_text(encoding="utf-8", errors="replace")
    except OSError as exc:
        raise ModelFileError(path, f"cannot read it: {exc.strerror}") from exc
    diff = parameter_mismatch(text, params)
    if diff is not None:
        raise ModelFileError(
            path,
            f"made from other parameters ({diff}): give the DeltaParameters it was "
            "written from, or write the files for these (write_description, delta-pin urdf)",
        )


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
    """Pinocchio's reading of a URDF and its closures YAML (the collision model with all its
    pairs), and of the SRDF if given (:func:`read_srdf`).

    ``params`` are those the files were made from: gravity g [m/s^2], the lumped mass model
    and, where the YAML has no ``rotor_inertia``, the armature I_act [kg m^2].
    """
    choice("mass_model", mass_model, MASS_MODELS)
    urdf, closures = file_path("urdf", urdf), file_path("closures", closures)
    srdf = None if srdf is None else file_path("srdf", srdf)
    for path in (urdf, closures, *(() if srdf is None else (srdf,))):
        if not path.is_file():
            raise ModelFileError(path, "no such file")
    check_xml(urdf, "URDF")
    for path in (urdf, closures, *(() if srdf is None else (srdf,))):
        check_made_from(path, params)
    try:
        model = pin.buildModelFromUrdf(str(urdf))
        visual = pin.buildGeomFromUrdf(model, str(urdf), pin.GeometryType.VISUAL)
        collision = pin.buildGeomFromUrdf(model, str(urdf), pin.GeometryType.COLLISION)
    except (RuntimeError, ValueError) as exc:
        raise ModelFileError(urdf, f"Pinocchio cannot read it: {exc}") from exc
    constraints, motors, pairs = _complete(model, closures, params, mass_model, urdf)
    collision.addAllCollisionPairs()
    if srdf is not None:
        read_srdf(model, collision, srdf)
    return PinocchioDescription(model, visual, collision, constraints, motors, pairs)


def tree_description(
    params: DeltaParameters | None = None, mass_model: MassModel = "distributed"
) -> PinocchioDescription:
    """What :func:`read_description` gives for the files of ``params`` (default: the paper's
    robot), the same tree and closures, built in memory from :func:`urdf_string` and
    :func:`closures_spec` (no file, no SRDF): empty visual and collision models."""
    p = as_params(params)
    choice("mass_model", mass_model, MASS_MODELS)
    try:
        model = pin.buildModelFromXML(urdf_string(p))
    except (RuntimeError, ValueError) as exc:
        raise ModelFileError(_GENERATED, f"Pinocchio cannot read it: {exc}") from exc
    constraints, motors, pairs = _complete(model, closures_spec(p), p, mass_model, _GENERATED)
    return PinocchioDescription(
        model, pin.GeometryModel(), pin.GeometryModel(), constraints, motors, pairs
    )


def _complete(
    model: pin.Model,
    closures: Path | dict[str, Any],
    params: DeltaParameters,
    mass_model: MassModel,
    urdf: str | Path,
) -> tuple[pin.StdVec_RigidConstraintModel, tuple[str, ...], tuple[tuple[str, str], ...]]:
    """The tree just parsed from ``urdf`` checked (finite, the parameters' total mass) and
    completed in place: gravity, armature (the closures' ``rotor_inertia``, else I_act), the
    mass model; with the closures (a YAML file, read after the checks, or its dictionary):
    (constraint models, motor joints, closure pairs)."""
    _check_finite(model, urdf)
    mass, expected = pin.computeTotalMass(model), params.m_p + 3.0 * (params.m_a + params.m_fa)
    if not abs(mass - expected) <= 1e-9 * expected:
        raise ModelFileError(
            urdf,
            f"its total mass is {mass:.9g} kg, the parameters' m_p + 3 (m_a + m_fa) = "
            f"{expected:.9g} kg: the files were made from other parameters",
        )
    source = closures if isinstance(closures, Path) else "closures"
    spec = read_closures(closures) if isinstance(closures, Path) else closures
    model.gravity = pin.Motion(np.array([0.0, 0.0, -params.g, 0.0, 0.0, 0.0]))
    pairs = tuple((str(a), str(b)) for a, b in spec["closed_loop"])
    constraints = build_constraints(model, pairs, spec["type"], source)
    rotor = spec.get("rotor_inertia") or {}
    for name in spec["name_mot"]:
        if not model.existJointName(name):
            raise ModelFileError(source, f"motor joint '{name}' is not in {Path(urdf).name}")
        idx_v = model.joints[model.getJointId(name)].idx_v
        model.armature[idx_v] = float(rotor.get(name, params.I_act))
    if mass_model == "lumped":
        make_lumped(model, params)
    return constraints, tuple(spec["name_mot"]), pairs


def read_srdf(model: pin.Model, collision: pin.GeometryModel, srdf: str | Path) -> None:
    """Apply an SRDF to a tree read by :func:`read_description`: its named configurations
    (``model.referenceConfigurations``), its ignored collision pairs (removed from
    ``collision``) and its rotor parameters (``model.rotorInertia`` [kg m^2],
    ``model.rotorGearRatio``). These must give the armature already set (rotor inertia x gear
    ratio^2, relative 1e-12), else :class:`ModelFileError`; the armature is left as it was."""
    srdf = file_path("srdf", srdf)
    if not srdf.is_file():
        raise ModelFileError(srdf, "no such file")
    check_xml(srdf, "SRDF")
    armature = np.array(model.armature).copy()
    try:
        pin.removeCollisionPairs(model, collision, str(srdf))
        pin.loadReferenceConfigurations(model, str(srdf), False)
        rotors = "<rotor_params" in srdf.read_text(encoding="utf-8")
        if rotors:
            model.armature[:] = 0.0
            pin.loadRotorParameters(model, str(srdf), False)
        from_srdf = np.array(model.armature).copy()
    except (OSError, RuntimeError, ValueError) as exc:
        raise ModelFileError(srdf, f"Pinocchio cannot read it: {exc}") from exc
    finally:
        model.armature[:] = armature
    if rotors and not np.allclose(from_srdf, armature, rtol=1e-12, atol=0.0):
        raise ModelFileError(
            srdf,
            f"its rotor parameters give the armature {from_srdf}, the closures file {armature}",
        )


def _check_finite(model: pin.Model, path: str | Path) -> None:
    """Every inertia, joint placement and frame placement of ``model`` is finite, every mass
    >= 0 (a URDF may write ``nan``; Pinocchio takes it)."""
    for jid in range(model.njoints):
        ine = model.inertias[jid]
        if not (np.isfinite(ine.matrix()).all() and ine.mass >= 0.0):
            raise ModelFileError(
                path, f"joint '{model.names[jid]}' carries a non-finite or negative inertia"
            )
        if not np.isfinite(model.jointPlacements[jid].homogeneous).all():
            raise ModelFileError(path, f"joint '{model.names[jid]}' has a non-finite placement")
    for frame in model.frames:
        if not np.isfinite(frame.placement.homogeneous).all():
            raise ModelFileError(path, f"frame '{frame.name}' has a non-finite placement")
    limits = (model.lowerPositionLimit, model.upperPositionLimit, model.velocityLimit)
    if any(np.isnan(np.asarray(lim)).any() for lim in limits):
        raise ModelFileError(path, "a joint limit is not a number")
