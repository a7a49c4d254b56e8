"""The Delta as an MJCF file (MuJoCo's format), generated from :class:`DeltaParameters`.

The same mechanism as ``delta.urdf`` + ``delta.yaml`` (:mod:`delta_pin.description`):
same joints (names, axes, zero configuration), same masses and inertias, the motor
rotor inertia I_act as the motors' ``armature``, and the six platform ball joints as
``<equality><connect>`` constraints. The file is read by MuJoCo and by Pinocchio's
MJCF parser (``pin.buildModelAndConstraintsFromMJCF``,
``pin.buildModelAndLegacyConstraintsFromMJCF``); both must see the same robot, which
fixes the layout:

- One root body. Pinocchio parses only the first body under ``<worldbody>``, so the
  whole robot hangs in ``base_link`` (fixed to the world): the three arms and, beside
  them, the platform.
- No massless bodies. MuJoCo refuses a moving body without mass, so the URDF's dummy
  links are merged: each rod carries its universal joint as two hinges in one body
  (``elbow_i{a,b}_1`` about the chain tangent, then ``elbow_i{a,b}_2`` about the rod's
  cross axis; in MuJoCo, as in the URDF, the second axis turns with the first), and the
  platform carries ``platform_x, _y, _z`` (slides) and ``platform_rx, _ry, _rz``
  (hinges) in one body, in the URDF's order. Frames the URDF has as fixed dummy links
  (``rod_*_tip``, ``platform_ball_*``) are ``<site>`` s.
- The platform's orientation: three hinges rather than a ball joint. They are the
  URDF's joints, so the MJCF and the URDF have the same 21 coordinates with the same
  meaning and can be compared joint by joint; a ball joint would have a quaternion
  (nq = 4, nv = 3) and another zero. Their gimbal singularity (platform_ry = +-90
  degrees) is far from the Delta's motion: the parallelograms keep the platform level.
- Pinocchio reads a body with several joints as one ``JointModelComposite`` named
  ``Composite_<first joint>``; :func:`pinocchio_coordinate_names` recovers the names
  of its coordinates from the file.
- The zero configuration is assembled (arms horizontal, platform at (0, 0, z0)), as in
  the URDF. Both MuJoCo and Pinocchio compute a ``connect``'s point on ``body2`` from
  the pose written in the file, so it must be closed there.
- Inertias are explicit ``<inertial>`` s (``inertiafromgeom="false"``): the geoms are
  drawings only (primitives: boxes, cylinders, spheres) and carry no mass. The base
  has a zero ``<inertial>`` (it is welded to the world; Pinocchio needs the element).
- No contacts: ``<flag contact="disable"/>`` and ``contype = conaffinity = 0`` on every
  geom. The robot is simulated without collisions.
- Motors: a ``<motor>`` actuator per motor joint (gear 1, no control range, so
  ``ctrl`` is the joint torque [N m]).

Solver settings written in the file (:data:`DEFAULT_TIMESTEP`, :data:`DEFAULT_SOLREF`,
:data:`DEFAULT_SOLIMP`). MuJoCo's constraints are soft: it drives each closure error r
with a reference acceleration -b dr/dt - k r (a Baumgarte stabilisation) and lets it
be violated in proportion to (1 - d) / d, d the impedance. The defaults make the
closures as stiff as MuJoCo allows so that it agrees with Pinocchio's rigid
constrained dynamics (``tests/test_mjcf.py``, a PD-held pick-and-place: 2e-10 rad with
Pinocchio's Baumgarte gains set to MuJoCo's reference dynamics, 3e-9 rad with
:class:`~delta_pin.plant.FullPlant`'s defaults):

- ``timestep = 1e-4`` s with ``integrator = "RK4"``;
- ``solref = "0.0002 1"``: time constant 2e-4 s (2 x timestep, the smallest MuJoCo
  accepts before it clamps it: its ``refsafe``), damping ratio 1 (critical), i.e.
  b = 2 / (dmax tc) ~ 1e4 1/s and k = 1 / (dmax tc)^2 ~ 2.5e7 1/s^2. The time-constant
  form stays stable if the timestep is raised (MuJoCo raises tc with it); the direct
  form ``"-1e8 -2e4"`` diverges at a timestep of 5e-4 s;
- ``solimp = "0.9999 0.9999 0.001 0.5 2"``: the largest impedance MuJoCo accepts,
  independent of the violation.

Softer values (MuJoCo's defaults, ``solref = "0.02 1"``, ``solimp = "0.9 0.95 0.001"``)
move the joints by about 1e-4 rad from the rigid solution.
:class:`~delta_pin.mujoco_plant.MujocoPlant` can override all three.
"""

from __future__ import annotations

import math
import tempfile
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

from ..errors import ModelFileError
from ..files import write_text_atomic
from .description import (
    ARM_HEIGHT,
    ARM_WIDTH,
    BASE_THICKNESS,
    CHAINS,
    NAMES,
    PLATFORM_JOINTS,
    PLATFORM_THICKNESS,
    SIDES,
    arm_inertia,
    platform_inertia,
    rod_hang_angle,
)
from .files import model_files
from .kinematics import AZIMUTHS
from .parameters import DeltaParameters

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

_COLORS = {
    "grey": (0.6, 0.6, 0.62, 1.0),
    "blue": (0.15, 0.35, 0.75, 1.0),
    "silver": (0.85, 0.85, 0.85, 1.0),
    "orange": (0.95, 0.55, 0.1, 1.0),
    "dark": (0.2, 0.2, 0.2, 1.0),
}
_SITE_SIZE = 0.004  # [m] drawn radius of the sites (frames of the closures)


def _num(value: float) -> str:
    """A number for the file: 15 significant digits (the text does not change with the
    last bits of a platform's libm), no negative zero."""
    text = f"{float(value):.15g}"
    return "0" if text == "-0" else text


def _vec(values) -> str:
    return " ".join(_num(v) for v in values)


def _quat_z(angle: float) -> tuple[float, float, float, float]:
    """Quaternion (w, x, y, z) of a rotation by ``angle`` [rad] about z."""
    return (math.cos(0.5 * angle), 0.0, 0.0, math.sin(0.5 * angle))


def _quat_y(angle: float) -> tuple[float, float, float, float]:
    """Quaternion (w, x, y, z) of a rotation by ``angle`` [rad] about y."""
    return (math.cos(0.5 * angle), 0.0, math.sin(0.5 * angle), 0.0)


def _header(params: DeltaParameters) -> str:
    values = ", ".join(f"{k}={v:g}" for k, v in params.to_dict().items())
    return (
        " Generated by delta-pin (delta-pin urdf) from DeltaParameters; do not edit by hand.\n"
        f"     Parameters: {values}\n"
        "     The mechanism of delta.urdf + delta.yaml: same joints, masses, inertias\n"
        "     (armature = motor rotor inertia), the six ball joints as <connect>.\n"
        "     Written in the assembled zero configuration. Units: SI (m, kg, s, rad). "
    )


def build_mjcf(params: DeltaParameters | None = None, name: str = "delta") -> ET.Element:
    """The MJCF document as an ``xml.etree.ElementTree`` element (``<mujoco>``).

    Args:
        params: the robot (default: the paper's, :meth:`DeltaParameters.paper`).
        name: the model's name.
    """
    p = DeltaParameters.paper() if params is None else params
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
    for mname, rgba in _COLORS.items():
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

    def hinge(body: ET.Element, jname: str, axis: tuple[float, ...], lo: float, hi: float):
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
            transverse = m_rod * (3.0 * p.rod_radius**2 + p.l**2) / 12.0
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
                diaginertia=_vec((transverse, transverse, 0.5 * m_rod * p.rod_radius**2)),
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
    for motor in n.motors:
        sub(actuator, "motor", name=motor, joint=motor, gear="1")
    return root


def mjcf_string(params: DeltaParameters | None = None) -> str:
    """The MJCF text of the Delta with ``params`` (default: the paper's robot)."""
    root = build_mjcf(params)
    ET.indent(root, space="  ")
    return ET.tostring(root, encoding="unicode", xml_declaration=False) + "\n"


def write_mjcf(path: str | Path, params: DeltaParameters | None = None) -> Path:
    """Write :func:`mjcf_string` to ``path`` (a temporary name, then renamed, so an
    interrupted run leaves no half-written file). Returns the path."""
    return write_text_atomic(path, mjcf_string(params))


# ----------------------------------------------------------------- reading it back


def _read_root(source: str | Path) -> ET.Element:
    """The ``<mujoco>`` element of a file path, or of MJCF text (a string starting with '<')."""
    if isinstance(source, str) and source.lstrip().startswith("<"):
        try:
            return ET.fromstring(source)
        except ET.ParseError as exc:
            raise ModelFileError("<string>", f"not XML: {exc}") from exc
    path = Path(source)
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


def pinocchio_coordinate_names(model, source: str | Path) -> list[str]:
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
):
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

    p = DeltaParameters.paper() if params is None else params
    if path is None and params is not None and params != DeltaParameters.paper():
        with tempfile.TemporaryDirectory(prefix="delta-pin-") as tmp:
            return load_pinocchio(write_mjcf(Path(tmp) / "delta.xml", p), p, legacy)
    if path is None:
        path = model_files()["mjcf"]
    path = Path(path)
    if not path.is_file():
        raise ModelFileError(path, "no such file")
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
