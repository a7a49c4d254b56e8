"""The MJCF writer (MuJoCo's format) and Pinocchio's reading of the file back.

The mechanism of ``delta.urdf`` + ``delta.yaml``: the same 21 joints (names, axes, assembled
zero configuration), masses and inertias, the rotor inertia I_act as the motors' ``armature``,
the six platform ball joints as ``<equality><connect>``, a ``<motor>`` per motor (``ctrl`` is
the torque [N m], limited to the URDF's effort limit), a keyframe per named configuration
(:mod:`delta_pin.robot.mjcf_scene`, which also writes the scene), no contacts. The layout
that MuJoCo and Pinocchio's MJCF parser both read
(one root body, no massless body, the platform's three slides and three hinges in one body)
and the stiff solver settings (:data:`DEFAULT_TIMESTEP`, :data:`DEFAULT_SOLREF`,
:data:`DEFAULT_SOLIMP`) are argued in docs/other-tools.md ("MuJoCo (MJCF)").
"""

from __future__ import annotations

import math
import tempfile
import xml.etree.ElementTree as ET
from collections.abc import Iterable
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from ..errors import ModelFileError
from ..files import write_text_atomic
from .bodies import (
    ARM_HEIGHT,
    ARM_WIDTH,
    BASE_THICKNESS,
    COLORS,
    PLATFORM_THICKNESS,
    arm_inertia,
    platform_inertia,
    rod_hang_angle,
    rod_inertia,
)
from .files import model_files
from .generated import header, number
from .mjcf_scene import add_keyframes
from .naming import AZIMUTHS, CHAINS, NAMES, PLATFORM_JOINTS, SIDES
from .parameters import DeltaParameters, as_params
from .reading import check_xml, file_path
from .urdf import MOTOR_EFFORT

if TYPE_CHECKING:
    import pinocchio as pin

__all__ = [
    "DEFAULT_TIMESTEP",
    "DEFAULT_SOLREF",
    "DEFAULT_SOLIMP",
    "COMPOSITE_PREFIX",
    "build_mjcf",
    "mjcf_string",
    "write_mjcf",
    "body_joint_names",
    "pinocchio_coordinate_names",
    "load_pinocchio",
]

#: Integration step written in the file [s].
DEFAULT_TIMESTEP = 1e-4
#: solref of the loop closures: (time constant [s], damping ratio [-]); 2 x timestep,
#: critically damped.
DEFAULT_SOLREF = (2.0e-4, 1.0)
#: solimp of the loop closures (dmin, dmax, width [m], midpoint, power): the largest
#: impedance MuJoCo accepts (0.9999), independent of the violation.
DEFAULT_SOLIMP = (0.9999, 0.9999, 0.001, 0.5, 2.0)
#: Prefix of the names Pinocchio gives a body's several joints merged into one.
COMPOSITE_PREFIX = "Composite_"

_SITE_SIZE = 0.004  # [m] drawn radius of the sites (frames of the closures)


def _num(value: float) -> str:
    return number(value)


def _vec(values: Iterable[float]) -> str:
    return " ".join(_num(v) for v in values)


def _quat_z(angle: float) -> tuple[float, float, float, float]:
    """Quaternion (w, x, y, z) of a rotation by ``angle`` [rad] about z."""
    return (math.cos(0.5 * angle), 0.0, 0.0, math.sin(0.5 * angle))


def _quat_y(angle: float) -> tuple[float, float, float, float]:
    """Quaternion (w, x, y, z) of a rotation by ``angle`` [rad] about y."""
    return (math.cos(0.5 * angle), 0.0, math.sin(0.5 * angle), 0.0)


def _header(params: DeltaParameters) -> str:
    lines = header(params) + [
        "The mechanism of delta.urdf + delta.yaml: same joints, masses, inertias",
        "(armature = motor rotor inertia), the six ball joints as <connect>.",
        "Written in the assembled zero configuration. Units: SI (m, kg, s, rad).",
    ]
    return " " + "\n     ".join(lines) + " "


def build_mjcf(params: DeltaParameters | None = None, name: str = "delta") -> ET.Element:
    """The MJCF document as an ``xml.etree.ElementTree`` element (``<mujoco>``).

    Args:
        params: the robot (default: the paper's, :meth:`DeltaParameters.paper`).
        name: the model's name.
    """
    p = as_params(params)
    n = NAMES
    beta = rod_hang_angle(p)
    z0 = p.home_height
    sub = ET.SubElement

    root = ET.Element("mujoco", model=name)
    root.append(ET.Comment(_header(p)))
    sub(root, "compiler", angle="radian", inertiafromgeom="false", autolimits="true")
    opt = sub(
        root,
        "option",
        timestep=_num(DEFAULT_TIMESTEP),
        integrator="RK4",
        gravity=_vec((0.0, 0.0, -p.g)),
    )
    sub(opt, "flag", contact="disable")

    default = sub(root, "default")
    sub(default, "geom", contype="0", conaffinity="0")
    sub(default, "site", type="sphere", size=_num(_SITE_SIZE), rgba="0.9 0.1 0.1 1")

    asset = sub(root, "asset")
    for mname, rgba in COLORS.items():
        sub(asset, "material", name=mname, rgba=_vec(rgba))

    world = sub(root, "worldbody")
    base = sub(world, "body", name=n.base, pos="0 0 0")
    sub(base, "inertial", pos="0 0 0", mass="0", diaginertia="0 0 0")
    sub(
        base,
        "geom",
        name=f"{n.base}_visual",
        type="cylinder",
        size=_vec((p.Rb + 0.03, 0.5 * BASE_THICKNESS)),
        pos=_vec((0.0, 0.0, 0.5 * BASE_THICKNESS + 0.02)),
        material="grey",
    )

    def hinge(
        body: ET.Element, jname: str, axis: tuple[float, ...], lo: float, hi: float
    ) -> ET.Element:
        return sub(body, "joint", name=jname, type="hinge", axis=_vec(axis), range=_vec((lo, hi)))

    for i, phi in zip(CHAINS, AZIMUTHS, strict=True):
        phi = float(phi)
        u = np.array([math.cos(phi), math.sin(phi), 0.0])
        arm = sub(base, "body", name=n.arm(i), pos=_vec(p.Rb * u), quat=_vec(_quat_z(phi)))
        motor = hinge(arm, n.motor(i), (0, 1, 0), p.q_min, p.q_max)
        motor.set("armature", _num(p.I_act))
        sub(
            arm,
            "inertial",
            pos=_vec((p.lc, 0.0, 0.0)),
            mass=_num(p.m_a),
            diaginertia=_vec(np.diag(arm_inertia(p))),
        )
        sub(
            arm,
            "geom",
            name=f"{n.arm(i)}_visual",
            type="box",
            size=_vec((0.5 * p.L, 0.5 * ARM_WIDTH, 0.5 * ARM_HEIGHT)),
            pos=_vec((0.5 * p.L, 0.0, 0.0)),
            material="blue",
        )
        half = 0.5 * p.rod_spacing
        sub(
            arm,
            "geom",
            name=f"{n.arm(i)}_elbow_visual",
            type="cylinder",
            size="0.008",
            fromto=_vec((p.L, -half, 0.0, p.L, half, 0.0)),
            material="dark",
        )
        sub(
            arm,
            "geom",
            name=f"{n.arm(i)}_motor_visual",
            type="cylinder",
            size="0.025",
            fromto="0 -0.025 0 0 0.025 0",
            material="dark",
        )
        for side in SIDES:
            off = half if side == "a" else -half
            m_rod = 0.5 * p.m_fa
            rod = sub(
                arm,
                "body",
                name=n.rod(i, side),
                pos=_vec((p.L, off, 0.0)),
                quat=_vec(_quat_y(beta)),
            )
            hinge(rod, n.elbow(i, side, 1), (0, 1, 0), -math.pi, math.pi)
            hinge(rod, n.elbow(i, side, 2), (1, 0, 0), -math.pi, math.pi)
            sub(
                rod,
                "inertial",
                pos=_vec((0.0, 0.0, -0.5 * p.l)),
                mass=_num(m_rod),
                diaginertia=_vec(np.diag(rod_inertia(m_rod, p.l, p.rod_radius))),
            )
            sub(
                rod,
                "geom",
                name=f"{n.rod(i, side)}_visual",
                type="cylinder",
                size=_num(p.rod_radius),
                fromto=_vec((0.0, 0.0, 0.0, 0.0, 0.0, -p.l)),
                material="silver",
            )
            sub(rod, "site", name=n.rod_tip(i, side), pos=_vec((0.0, 0.0, -p.l)))

    plat = sub(base, "body", name=n.platform, pos=_vec((0.0, 0.0, z0)))
    axes = [(1, 0, 0), (0, 1, 0), (0, 0, 1)] * 2
    for k, (jname, axis) in enumerate(zip(PLATFORM_JOINTS, axes, strict=True)):
        if k < 3:
            sub(plat, "joint", name=jname, type="slide", axis=_vec(axis), range="-1.5 1.5")
        else:
            hinge(plat, jname, axis, -math.pi, math.pi)
    sub(
        plat,
        "inertial",
        pos="0 0 0",
        mass=_num(p.m_p),
        diaginertia=_vec(np.diag(platform_inertia(p.m_p, p))),
    )
    sub(
        plat,
        "geom",
        name=f"{n.platform}_visual",
        type="cylinder",
        size=_vec((p.Rp + 0.012, 0.5 * PLATFORM_THICKNESS)),
        material="orange",
    )
    sub(
        plat,
        "geom",
        name=f"{n.platform}_tool_visual",
        type="cylinder",
        size="0.01 0.02",
        pos="0 0 -0.025",
        material="dark",
    )
    for i, phi in zip(CHAINS, AZIMUTHS, strict=True):
        phi = float(phi)
        u = np.array([math.cos(phi), math.sin(phi), 0.0])
        v = np.array([-math.sin(phi), math.cos(phi), 0.0])
        for side in SIDES:
            off = 0.5 * p.rod_spacing * (1.0 if side == "a" else -1.0)
            pos = _vec(p.Rp * u + off * v)
            sub(
                plat,
                "geom",
                name=f"{n.ball(i, side)}_visual",
                type="sphere",
                size=_num(1.6 * p.rod_radius),
                pos=pos,
                material="dark",
            )
            sub(plat, "site", name=n.ball(i, side), pos=pos)

    equality = sub(root, "equality")
    for rod_tip, ball in n.closures:
        rod_body = rod_tip.removesuffix("_tip")
        sub(
            equality,
            "connect",
            name=f"{rod_tip}__{ball}",
            body1=rod_body,
            body2=n.platform,
            anchor=_vec((0.0, 0.0, -p.l)),
            solref=_vec(DEFAULT_SOLREF),
            solimp=_vec(DEFAULT_SOLIMP),
        )

    actuator = sub(root, "actuator")
    for motor_joint in n.motors:
        sub(
            actuator,
            "motor",
            name=motor_joint,
            joint=motor_joint,
            gear="1",
            ctrlrange=_vec((-MOTOR_EFFORT, MOTOR_EFFORT)),
            forcerange=_vec((-MOTOR_EFFORT, MOTOR_EFFORT)),
        )
    add_keyframes(root, p)
    return root


def mjcf_string(params: DeltaParameters | None = None) -> str:
    """The MJCF text of the Delta with ``params`` (default: the paper's robot)."""
    root = build_mjcf(params)
    ET.indent(root, space="  ")
    return ET.tostring(root, encoding="unicode", xml_declaration=False) + "\n"


def write_mjcf(path: str | Path, params: DeltaParameters | None = None) -> Path:
    """Write :func:`mjcf_string` to ``path`` (a temporary name, then renamed, so an
    interrupted run leaves no half-written file). Returns the path."""
    return write_text_atomic(file_path("path", path), mjcf_string(params))


# ----------------------------------------------------------------- reading it back


def _read_root(source: str | Path) -> ET.Element:
    """The ``<mujoco>`` element of a file path, or of MJCF text (a string starting with '<')."""
    if isinstance(source, str) and source.lstrip().startswith("<"):
        try:
            return ET.fromstring(source)
        except ET.ParseError as exc:
            raise ModelFileError("<string>", f"not XML: {exc}") from exc
    path = file_path("source", source)
    check_xml(path, "MJCF")
    try:
        return ET.parse(path).getroot()
    except (OSError, ET.ParseError) as exc:
        raise ModelFileError(path, f"cannot read the MJCF: {exc}") from exc


def body_joint_names(source: str | Path) -> dict[str, tuple[str, ...]]:
    """{body name: its joints' names in file order} for the bodies of an MJCF (path or text)."""
    root = _read_root(source)
    out: dict[str, tuple[str, ...]] = {}
    for body in root.iter("body"):
        out[body.get("name", "")] = tuple(j.get("name", "") for j in body.findall("joint"))
    return out


def pinocchio_coordinate_names(model: pin.Model, source: str | Path) -> list[str]:
    """The MJCF joint name of each coordinate of a Pinocchio model read from ``source``.

    Pinocchio merges a body's joints into one ``JointModelComposite`` named
    ``Composite_<first joint>``; this expands it with the body's joint list in the
    file. Every joint of the Delta has one coordinate, so the list indexes both q and v.

    Raises:
        ModelFileError: a joint of the model is not in the file, or has several
            coordinates per name.
    """
    groups = {names[0]: names for names in body_joint_names(source).values() if names}
    out: list[str] = [""] * model.nq
    for jid in range(1, model.njoints):
        jname = model.names[jid]
        joint = model.joints[jid]
        if jname.startswith(COMPOSITE_PREFIX) and jname[len(COMPOSITE_PREFIX) :] in groups:
            names = groups[jname[len(COMPOSITE_PREFIX) :]]
        else:
            names = (jname,)
        if joint.nq != len(names) or joint.nv != len(names):
            raise ModelFileError(
                source if isinstance(source, Path) else "<mjcf>",
                f"joint '{jname}' has nq={joint.nq}, nv={joint.nv}; expected {len(names)} "
                f"one-dof joints {names}",
            )
        for k, cname in enumerate(names):
            out[joint.idx_q + k] = cname
    return out


def load_pinocchio(
    path: str | Path | None = None, params: DeltaParameters | None = None, legacy: bool = True
) -> tuple[pin.Model, pin.StdVec_RigidConstraintModel, list[str]]:
    """Pinocchio's reading of an MJCF file: ``(model, constraint_models, names)``.

    Args:
        path: the file (default: the shipped ``delta.xml``; with ``params`` given and no
            path, generated for ``params`` in a temporary folder).
        params: sets ``model.gravity`` [m/s^2] from its g (Pinocchio 4.1 ignores the
            file's ``<option gravity>``); default the paper's robot.
        legacy: ``True``: read with ``pin.buildModelAndLegacyConstraintsFromMJCF``
            (``RigidConstraintModel`` s); ``False``: with
            ``pin.buildModelAndConstraintsFromMJCF`` (``PointAnchorConstraintModel`` s),
            converted by ``pin.convertToRigidConstraintModel``.

    Returns:
        The ``pin.Model``; its closures as ``pin.StdVec_RigidConstraintModel``
        (CONTACT_3D, LOCAL, file order, unnamed: Pinocchio drops the names); and the
        MJCF joint name of each coordinate (:func:`pinocchio_coordinate_names`).

    Raises:
        ModelFileError: the file is missing, Pinocchio cannot read it, or it has
            constraints other than point (ball-joint) closures.
    """
    import pinocchio as pin

    p = as_params(params)
    if path is None and params is not None and params != DeltaParameters.paper():
        with tempfile.TemporaryDirectory(prefix="delta-pin-") as tmp:
            return load_pinocchio(write_mjcf(Path(tmp) / "delta.xml", p), p, legacy)
    if path is None:
        path = model_files()["mjcf"]
    path = file_path("path", path)
    if not path.is_file():
        raise ModelFileError(path, "no such file")
    check_xml(path, "MJCF")
    constraints = pin.StdVec_RigidConstraintModel()
    try:
        if legacy:
            model, legacy_constraints = pin.buildModelAndLegacyConstraintsFromMJCF(str(path))
            for cm in legacy_constraints:
                constraints.append(cm)
        else:
            model, points, frames = pin.buildModelAndConstraintsFromMJCF(str(path))
            if len(frames):
                raise ModelFileError(path, f"{len(frames)} 6D (weld) constraints; expected none")
            for c in points:
                constraints.append(pin.convertToRigidConstraintModel(model, c))
    except (RuntimeError, ValueError) as exc:
        raise ModelFileError(path, f"Pinocchio cannot read it: {exc}") from exc
    model.gravity = pin.Motion(np.array([0.0, 0.0, -p.g, 0.0, 0.0, 0.0]))
    return model, constraints, pinocchio_coordinate_names(model, path)
