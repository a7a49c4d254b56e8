"""The Delta's robot description, generated from :class:`DeltaParameters`.

Writes three files in the layout of example-robot-data and the "Extended URDF"
convention of Pinocchio's parallel-robot tools (Batto, de Matteis, Mansard 2025):

- ``delta.urdf``: the cut tree of the mechanism. URDF cannot describe loops,
  so the six loops through the platform are cut at the platform's ball joints;
  each cut has a named frame (a dummy link) on both sides.
- ``delta.yaml``: the loop closures: frame pairs, their type (``3d``: a ball
  joint, which only constrains the positions of the two frames to coincide),
  and the names of the motor joints.
- ``delta.srdf``: named configurations (``home``, ``pick``, ``place``; full
  closed configurations, every passive joint included) and the collision pairs
  to ignore, in example-robot-data's style.

Modelling choices (each argued here because the paper shows no drawing):

- Arms: revolute joints ``motor_i`` about the tangent v_i of chain i, at radius
  Rb. The arm's inertial puts m_a at L_c with an inertia about the motor axis of
  exactly I_arm (Table II); the motor rotor I_act is Pinocchio's ``armature``,
  which URDF cannot hold: :mod:`delta_pin.model` sets it (and the YAML records it
  under ``rotor_inertia`` for other readers).
- Forearms: each is a parallelogram of two rods, m_fa / 2 each. A rod hangs from
  the elbow on a universal joint (``elbow_i{a,b}_1`` about v_i, then
  ``elbow_i{a,b}_2`` about the rod's cross axis) and meets the platform at a ball
  joint (the cut). A real Delta has ball joints at both ends; the second ball
  only adds the rod's spin about its own axis, an idle freedom that moves nothing
  else. The universal joint removes it, so the tree's closed-loop mobility is
  exactly 3 (Grubler: 60 - 15 - 24 - 18) and the constraints are independent.
- Platform: its own body, hanging from the base on three prismatic joints
  (x, y, z) and three revolute joints (x, y, z), so that its orientation is free
  and held by the parallelograms (a ball joint written as three hinges; near
  identity, where the Delta keeps it, these coordinates are far from their
  singularity at 90 degrees of pitch). Prismatic and revolute joints, unlike a
  ``floating`` joint, are understood by every URDF reader (yourdfpy ignores the
  configuration of floating joints).
- The zero configuration is assembled: arms horizontal (q = 0) and the platform
  at (0, 0, z0) with z0 = -sqrt(l^2 - (Rb + L - Rp)^2).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import yaml
from numpy.typing import NDArray

from .kinematics import AZIMUTHS
from .parameters import DeltaParameters

__all__ = [
    "CHAINS",
    "SIDES",
    "PLATFORM_JOINTS",
    "Naming",
    "NAMES",
    "build_urdf",
    "urdf_string",
    "closures_yaml",
    "srdf_string",
    "DESCRIPTION_FILES",
]

CHAINS = (1, 2, 3)
SIDES = ("a", "b")
#: The platform's six joints, from the base, in tree order.
PLATFORM_JOINTS = (
    "platform_x",
    "platform_y",
    "platform_z",
    "platform_rx",
    "platform_ry",
    "platform_rz",
)
#: File names written by :func:`write_description`.
DESCRIPTION_FILES = ("delta.urdf", "delta.yaml", "delta.srdf")

_EFFORT = 50.0  # [N m] URDF effort limit of the motors (not in the paper)
_VELOCITY = 20.0  # [rad/s] URDF velocity limit of the motors (not in the paper)


@dataclass(frozen=True)
class Naming:
    """Names of the links, joints and frames of the description."""

    base: str = "base_link"
    platform: str = "platform"

    def motor(self, i: int) -> str:
        return f"motor_{i}"

    def arm(self, i: int) -> str:
        return f"arm_{i}"

    def elbow(self, i: int, side: str, k: int) -> str:
        return f"elbow_{i}{side}_{k}"

    def rod(self, i: int, side: str) -> str:
        return f"rod_{i}{side}"

    def rod_tip(self, i: int, side: str) -> str:
        return f"rod_{i}{side}_tip"

    def ball(self, i: int, side: str) -> str:
        return f"platform_ball_{i}{side}"

    @property
    def motors(self) -> tuple[str, ...]:
        return tuple(self.motor(i) for i in CHAINS)

    @property
    def closures(self) -> tuple[tuple[str, str], ...]:
        """(rod-side frame, platform-side frame) of each cut, chain-major."""
        return tuple((self.rod_tip(i, s), self.ball(i, s)) for i in CHAINS for s in SIDES)


NAMES = Naming()


def _side_sign(side: str) -> float:
    return 1.0 if side == "a" else -1.0


def _transform(
    xyz: NDArray[np.float64] | tuple[float, ...], rot: NDArray[np.float64] | None = None
):
    t = np.eye(4)
    t[:3, 3] = np.asarray(xyz, dtype=float)
    if rot is not None:
        t[:3, :3] = rot
    return t


def _rot_y(angle: float) -> NDArray[np.float64]:
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def _rot_z(angle: float) -> NDArray[np.float64]:
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def rod_hang_angle(params: DeltaParameters) -> float:
    """beta [rad]: the rods' inclination in the zero configuration (about v_i).

    At q = 0 the rod direction is (-(Rb + L - Rp) u_i + z0 z) / l, which is the
    rod frame's -z axis rotated by beta about v_i: sin(beta) = (Rb + L - Rp) / l.
    """
    return math.asin((params.Rb + params.L - params.Rp) / params.l)


def _box_inertia(mass: float, size: tuple[float, float, float]) -> NDArray[np.float64]:
    x, y, z = size
    return mass / 12.0 * np.diag([y * y + z * z, x * x + z * z, x * x + y * y])


def _rod_inertia(mass: float, length: float, radius: float) -> NDArray[np.float64]:
    """Solid cylinder along z, about its centre of mass [kg m^2]."""
    transverse = mass * (3.0 * radius**2 + length**2) / 12.0
    return np.diag([transverse, transverse, 0.5 * mass * radius**2])


def arm_inertia(params: DeltaParameters) -> NDArray[np.float64]:
    """Arm inertia about its centre of mass, arm frame (x along the arm, y the motor axis).

    I_yy = I_arm - m_a L_c^2 so that the inertia about the motor axis is I_arm
    (Table II). The other two moments are those of the drawn box scaled to keep
    the tensor physical (they never act: the arm only turns about y).
    """
    iyy = params.I_arm - params.m_a * params.lc**2
    ixx = params.m_a * (ARM_WIDTH**2 + ARM_HEIGHT**2) / 12.0
    izz = iyy
    ixx = min(ixx, iyy + izz)  # triangle inequality
    return np.diag([ixx, iyy, izz])


def platform_inertia(mass: float, params: DeltaParameters) -> NDArray[np.float64]:
    """A disc of radius Rp and thickness PLATFORM_THICKNESS about its centre [kg m^2]."""
    r, h = params.Rp, PLATFORM_THICKNESS
    ixx = mass * (3.0 * r * r + h * h) / 12.0
    return np.diag([ixx, ixx, 0.5 * mass * r * r])


#: Drawn sizes [m] (shared by the URDF and the MJCF): the arm's cross-section, the
#: platform's and the base's thickness.
ARM_WIDTH, ARM_HEIGHT = 0.03, 0.02
PLATFORM_THICKNESS = 0.01  # drawn platform thickness [m]
BASE_THICKNESS = 0.012  # drawn base thickness [m]


def build_urdf(params: DeltaParameters | None = None, name: str = "delta"):
    """The cut tree as a ``yourdfpy.URDF`` object (primitive geometry only)."""
    import yourdfpy as yd

    p = DeltaParameters.paper() if params is None else params
    n = NAMES
    beta = rod_hang_angle(p)
    z0 = p.home_height

    def material(mname: str, rgba: tuple[float, float, float, float]):
        return yd.Material(name=mname, color=yd.Color(rgba=np.array(rgba)))

    grey = material("grey", (0.6, 0.6, 0.62, 1.0))
    blue = material("blue", (0.15, 0.35, 0.75, 1.0))
    silver = material("silver", (0.85, 0.85, 0.85, 1.0))
    orange = material("orange", (0.95, 0.55, 0.1, 1.0))
    dark = material("dark", (0.2, 0.2, 0.2, 1.0))

    def geom_box(size: tuple[float, float, float]):
        return yd.Geometry(box=yd.Box(size=np.array(size)))

    def geom_cyl(radius: float, length: float):
        return yd.Geometry(cylinder=yd.Cylinder(radius=radius, length=length))

    def geom_sphere(radius: float):
        return yd.Geometry(sphere=yd.Sphere(radius=radius))

    def shape(lname: str, geometry, origin, mat):
        return (
            yd.Visual(name=f"{lname}_visual", origin=origin, geometry=geometry, material=mat),
            yd.Collision(name=f"{lname}_collision", origin=origin, geometry=geometry),
        )

    def revolute(jname, parent, child, origin, axis, lower, upper, effort=0.0, velocity=100.0):
        return yd.Joint(
            name=jname,
            type="revolute",
            parent=parent,
            child=child,
            origin=origin,
            axis=np.array(axis, dtype=float),
            limit=yd.Limit(effort=effort, velocity=velocity, lower=lower, upper=upper),
        )

    def fixed(jname, parent, child, origin):
        return yd.Joint(name=jname, type="fixed", parent=parent, child=child, origin=origin)

    links = []
    joints = []

    base_r = p.Rb + 0.03
    bv, bc = shape(
        n.base,
        geom_cyl(base_r, BASE_THICKNESS),
        _transform((0, 0, 0.5 * BASE_THICKNESS + 0.02)),
        grey,
    )
    links.append(yd.Link(name=n.base, visuals=[bv], collisions=[bc]))

    for i, phi in zip(CHAINS, AZIMUTHS, strict=True):
        rz = _rot_z(float(phi))
        u = rz[:, 0]
        arm = n.arm(i)
        joints.append(
            revolute(
                n.motor(i),
                n.base,
                arm,
                _transform(p.Rb * u, rz),
                (0, 1, 0),
                p.q_min,
                p.q_max,
                _EFFORT,
                _VELOCITY,
            )
        )
        av, ac = shape(
            arm, geom_box((p.L, ARM_WIDTH, ARM_HEIGHT)), _transform((0.5 * p.L, 0, 0)), blue
        )
        ev = yd.Visual(
            name=f"{arm}_elbow_visual",
            origin=_transform((p.L, 0, 0), np.array([[1, 0, 0], [0, 0, -1], [0, 1, 0]], float)),
            geometry=geom_cyl(0.008, p.rod_spacing),
            material=dark,
        )
        mv = yd.Visual(
            name=f"{arm}_motor_visual",
            origin=_transform((0, 0, 0), np.array([[1, 0, 0], [0, 0, -1], [0, 1, 0]], float)),
            geometry=geom_cyl(0.025, 0.05),
            material=dark,
        )
        links.append(
            yd.Link(
                name=arm,
                inertial=yd.Inertial(
                    origin=_transform((p.lc, 0, 0)), mass=p.m_a, inertia=arm_inertia(p)
                ),
                visuals=[av, ev, mv],
                collisions=[ac],
            )
        )
        for side in SIDES:
            off = 0.5 * p.rod_spacing * _side_sign(side)
            cross = f"{n.rod(i, side)}_cross"
            rod = n.rod(i, side)
            joints.append(
                revolute(
                    n.elbow(i, side, 1),
                    arm,
                    cross,
                    _transform((p.L, off, 0), _rot_y(beta)),
                    (0, 1, 0),
                    -math.pi,
                    math.pi,
                )
            )
            links.append(yd.Link(name=cross))
            joints.append(
                revolute(
                    n.elbow(i, side, 2),
                    cross,
                    rod,
                    _transform((0, 0, 0)),
                    (1, 0, 0),
                    -math.pi,
                    math.pi,
                )
            )
            m_rod = 0.5 * p.m_fa
            rv, rc = shape(rod, geom_cyl(p.rod_radius, p.l), _transform((0, 0, -0.5 * p.l)), silver)
            links.append(
                yd.Link(
                    name=rod,
                    inertial=yd.Inertial(
                        origin=_transform((0, 0, -0.5 * p.l)),
                        mass=m_rod,
                        inertia=_rod_inertia(m_rod, p.l, p.rod_radius),
                    ),
                    visuals=[rv],
                    collisions=[rc],
                )
            )
            joints.append(
                fixed(
                    f"{n.rod_tip(i, side)}_joint", rod, n.rod_tip(i, side), _transform((0, 0, -p.l))
                )
            )
            links.append(yd.Link(name=n.rod_tip(i, side)))

    # The platform: three slides and three hinges from the base.
    parents = [n.base] + [f"{j}_link" for j in PLATFORM_JOINTS[:-1]]
    children = [f"{j}_link" for j in PLATFORM_JOINTS[:-1]] + [n.platform]
    axes = [(1, 0, 0), (0, 1, 0), (0, 0, 1)] * 2
    for k, (jname, parent, child, axis) in enumerate(
        zip(PLATFORM_JOINTS, parents, children, axes, strict=True)
    ):
        origin = _transform((0, 0, z0)) if k == 0 else _transform((0, 0, 0))
        if k < 3:
            joints.append(
                yd.Joint(
                    name=jname,
                    type="prismatic",
                    parent=parent,
                    child=child,
                    origin=origin,
                    axis=np.array(axis, dtype=float),
                    limit=yd.Limit(effort=0.0, velocity=100.0, lower=-1.5, upper=1.5),
                )
            )
        else:
            joints.append(revolute(jname, parent, child, origin, axis, -math.pi, math.pi))
        if child != n.platform:
            links.append(yd.Link(name=child))
    pv, pc = shape(
        n.platform, geom_cyl(p.Rp + 0.012, PLATFORM_THICKNESS), _transform((0, 0, 0)), orange
    )
    tool = yd.Visual(
        name=f"{n.platform}_tool_visual",
        origin=_transform((0, 0, -0.025)),
        geometry=geom_cyl(0.01, 0.04),
        material=dark,
    )
    links.append(
        yd.Link(
            name=n.platform,
            inertial=yd.Inertial(
                origin=_transform((0, 0, 0)), mass=p.m_p, inertia=platform_inertia(p.m_p, p)
            ),
            visuals=[pv, tool],
            collisions=[pc],
        )
    )
    for i, phi in zip(CHAINS, AZIMUTHS, strict=True):
        rz = _rot_z(float(phi))
        u, v = rz[:, 0], rz[:, 1]
        for side in SIDES:
            ball = n.ball(i, side)
            pos = p.Rp * u + 0.5 * p.rod_spacing * _side_sign(side) * v
            joints.append(fixed(f"{ball}_joint", n.platform, ball, _transform(pos)))
            bv2 = yd.Visual(
                name=f"{ball}_visual",
                origin=_transform((0, 0, 0)),
                geometry=geom_sphere(1.6 * p.rod_radius),
                material=dark,
            )
            links.append(yd.Link(name=ball, visuals=[bv2]))

    robot = yd.Robot(
        name=name, links=links, joints=joints, materials=[grey, blue, silver, orange, dark]
    )
    return yd.URDF(robot=robot, build_scene_graph=True, load_meshes=False)


def _pretty_xml(tree) -> str:
    from lxml import etree

    root = tree.getroot() if hasattr(tree, "getroot") else tree
    etree.indent(root, space="  ")
    return etree.tostring(root, pretty_print=True, xml_declaration=True, encoding="utf-8").decode()


def _header(params: DeltaParameters) -> str:
    values = ", ".join(f"{k}={v:g}" for k, v in params.to_dict().items())
    return (
        "Generated by delta-pin (delta-pin urdf) from DeltaParameters; do not edit by hand.\n"
        f"Parameters: {values}"
    )


def urdf_string(params: DeltaParameters | None = None) -> str:
    """The URDF text of the cut tree, with a header comment naming the parameters."""
    from lxml import etree

    p = DeltaParameters.paper() if params is None else params
    tree = build_urdf(p).write_xml()
    root = tree.getroot()
    root.insert(0, etree.Comment(" " + _header(p).replace("\n", "\n     ") + " "))
    return _pretty_xml(root)


def closures_yaml(params: DeltaParameters | None = None) -> str:
    """The loop closures in the Extended-URDF YAML convention (plus ``rotor_inertia``)."""
    p = DeltaParameters.paper() if params is None else params
    n = NAMES
    doc = {
        "closed_loop": [list(pair) for pair in n.closures],
        "type": ["3d"] * len(n.closures),
        "name_mot": list(n.motors),
        "rotor_inertia": {m: float(p.I_act) for m in n.motors},
    }
    comment = "# " + _header(p).replace("\n", "\n# ") + "\n"
    comment += (
        "# closed_loop: frame pairs that coincide (cut ends); type 3d: a ball joint.\n"
        "# rotor_inertia [kg m^2]: motor rotor inertia, Pinocchio's model.armature.\n"
    )
    return comment + yaml.safe_dump(doc, sort_keys=False, default_flow_style=None, width=100)


def srdf_string(
    configurations: dict[str, dict[str, float]],
    params: DeltaParameters | None = None,
    disabled: list[tuple[str, str, str]] | None = None,
) -> str:
    """SRDF with named full configurations (``group_state``) and ignored collision pairs."""
    from lxml import etree

    p = DeltaParameters.paper() if params is None else params
    root = etree.Element("robot", name="delta")
    root.append(etree.Comment(" " + _header(p).replace("\n", "\n     ") + " "))
    for cname, values in configurations.items():
        gs = etree.SubElement(root, "group_state", name=cname, group="all")
        for jname, value in values.items():
            etree.SubElement(gs, "joint", name=jname, value=_fmt(value))
    for a, b, reason in disabled or []:
        etree.SubElement(root, "disable_collisions", link1=a, link2=b, reason=reason)
    return _pretty_xml(root)


def _fmt(value: float) -> str:
    """Joint values for the SRDF: 14 significant digits, round-off below 1e-14 written as 0,
    so the file does not change with the last bits of a platform's libm."""
    return "0" if abs(value) < 1e-14 else f"{value:.14g}"
