"""The loop closures: the Extended-URDF YAML file (write, read) and the Pinocchio constraint
models built from it.

The file follows the convention of Pinocchio's parallel-robot tools (Batto, de Matteis,
Mansard 2025): ``closed_loop`` (frame pairs that coincide), ``type`` (``3d``: a ball joint),
``name_mot`` (the motor joints); plus ``rotor_inertia`` [kg m^2] per motor, which other tools
ignore (the SRDF's ``<rotor_params>`` carries it for Pinocchio's own reader).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pinocchio as pin
import yaml

from ..errors import InvalidParameterError, ModelFileError
from ..validation import non_negative
from .generated import header
from .naming import NAMES
from .parameters import DeltaParameters, as_params

__all__ = [
    "CLOSURE_TYPES",
    "closures_spec",
    "closures_yaml",
    "read_closures",
    "frame_id",
    "build_constraints",
]

#: Closure types of the YAML and the Pinocchio contact type of each.
CLOSURE_TYPES = {"3d": pin.ContactType.CONTACT_3D, "6d": pin.ContactType.CONTACT_6D}


def closures_spec(params: DeltaParameters | None = None) -> dict[str, Any]:
    """The closures of the Delta with ``params`` (default: the paper's robot) as the
    dictionary :func:`closures_yaml` writes and :func:`read_closures` reads back (equal)."""
    p = as_params(params)
    return {
        "closed_loop": [list(pair) for pair in NAMES.closures],
        "type": ["3d"] * len(NAMES.closures),
        "name_mot": list(NAMES.motors),
        "rotor_inertia": {m: float(p.I_act) for m in NAMES.motors},
    }


def closures_yaml(params: DeltaParameters | None = None) -> str:
    """The closures YAML text of the Delta with ``params`` (default: the paper's robot)."""
    p = as_params(params)
    doc = closures_spec(p)
    comment = "".join(f"# {line}\n" for line in header(p))
    comment += (
        "# closed_loop: frame pairs that coincide (cut ends); type 3d: a ball joint.\n"
        "# rotor_inertia [kg m^2]: motor rotor inertia, Pinocchio's model.armature.\n"
    )
    body: str = yaml.safe_dump(doc, sort_keys=False, default_flow_style=None, width=100)  # untyped
    return comment + body


def read_closures(path: str | Path) -> dict[str, Any]:
    """The closures YAML file as a dictionary, its keys checked: ``closed_loop`` pairs of frame
    names, one ``type`` name per pair, ``name_mot`` joint names, an optional
    ``rotor_inertia`` {motor: finite number >= 0 [kg m^2]} (:class:`ModelFileError` naming
    the file and the problem)."""
    path = Path(path)
    try:
        spec = yaml.safe_load(path.read_text(encoding="utf-8"))
    except (OSError, ValueError, yaml.YAMLError, RecursionError) as exc:
        raise ModelFileError(path, f"cannot read the closures: {str(exc)[:200]}") from None
    if not isinstance(spec, dict):
        raise ModelFileError(path, "expected a mapping with closed_loop, type and name_mot")
    for key in ("closed_loop", "type", "name_mot"):
        if key not in spec:
            raise ModelFileError(path, f"missing key '{key}'")
        if not isinstance(spec[key], list):
            raise ModelFileError(path, f"'{key}' must be a list")
    if len(spec["type"]) != len(spec["closed_loop"]):
        raise ModelFileError(path, "'type' must have one entry per 'closed_loop' pair")
    for k, pair in enumerate(spec["closed_loop"]):
        names = isinstance(pair, list) and all(isinstance(n, str) for n in pair)
        if not (names and len(pair) == 2):
            raise ModelFileError(path, f"closed_loop[{k}] must be a pair of frame names")
    for key in ("type", "name_mot"):
        for k, name in enumerate(spec[key]):
            if not isinstance(name, str):
                raise ModelFileError(path, f"{key}[{k}] must be a name, not {name!r}")
    rotor = spec.get("rotor_inertia")
    if rotor is not None:
        if not isinstance(rotor, dict):
            raise ModelFileError(path, "'rotor_inertia' must map motor names to numbers")
        for name, value in rotor.items():
            try:
                non_negative(f"rotor_inertia.{name}", value, "kg m^2")
            except InvalidParameterError as exc:
                raise ModelFileError(path, str(exc)) from None
    return spec


def frame_id(model: pin.Model, name: str) -> int:
    """The id of frame ``name`` (:class:`ModelFileError` listing the frames if absent)."""
    if not model.existFrame(name):
        names = sorted({f.name for f in model.frames})
        raise ModelFileError(name, f"no frame of that name; frames are {names}")
    return int(model.getFrameId(name))


def build_constraints(
    model: pin.Model,
    pairs: tuple[tuple[str, str], ...],
    types: list[str],
    source: str | Path = "closures",
) -> pin.StdVec_RigidConstraintModel:
    """One ``RigidConstraintModel`` (LOCAL, named ``<a>__<b>``) per frame pair (a, b), of the
    pair's type (:data:`CLOSURE_TYPES`)."""
    out = pin.StdVec_RigidConstraintModel()
    for (a, b), kind in zip(pairs, types, strict=True):
        if kind not in CLOSURE_TYPES:
            raise ModelFileError(
                source, f"closure type '{kind}' is not one of {sorted(CLOSURE_TYPES)}"
            )
        fa, fb = model.frames[frame_id(model, a)], model.frames[frame_id(model, b)]
        cm = pin.RigidConstraintModel(
            CLOSURE_TYPES[kind],
            model,
            fa.parentJoint,
            fa.placement,
            fb.parentJoint,
            fb.placement,
            pin.ReferenceFrame.LOCAL,
        )
        cm.name = f"{a}__{b}"
        out.append(cm)
    return out
