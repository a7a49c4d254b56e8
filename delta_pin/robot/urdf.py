"""The URDF writer: the Delta's cut tree (URDF cannot describe loops) from
:class:`DeltaParameters`, primitive geometry only.

The tree (docs/model.md, "Modelling choices"): motors ``motor_i`` (revolute about the chain tangent
v_i at radius Rb), arms, each rod on a universal joint at the elbow (``elbow_i{a,b}_1`` about
v_i, then ``elbow_i{a,b}_2`` about the rod's cross axis, through a massless link), and the
platform hanging from the base on three slides and three hinges (``PLATFORM_JOINTS``). Each
cut ball joint has a frame on both sides (fixed dummy links ``rod_*_tip`` and
``platform_ball_*``); the closures YAML pairs them. The zero configuration is assembled.

The massless links are the only thing MuJoCo's URDF compiler refuses; the file carries
MuJoCo's own ``<mujoco><compiler .../></mujoco>`` extension (:data:`MUJOCO_COMPILER`), which
every other reader ignores, so that MuJoCo bounds their mass and inertia from below while
Pinocchio, yourdfpy and urdfdom read the same robot as without it.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET

import numpy as np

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
from .generated import header
from .naming import AZIMUTHS, CHAINS, NAMES, PLATFORM_JOINTS, SIDES
from .parameters import DeltaParameters, as_params

__all__ = ["MUJOCO_COMPILER", "build_urdf", "urdf_string"]

#: Attributes of the ``<mujoco><compiler/>`` element: lower bounds on body mass [kg] and
#: inertia [kg m^2] (MuJoCo's mjMINVAL is 1e-15), fixed links kept as bodies (their frames).
MUJOCO_COMPILER = {"boundmass": "1e-12", "boundinertia": "1e-15", "fusestatic": "false"}

#: The motors' effort limit [N m] in the URDF and the MJCF's ctrlrange/forcerange (not in
#: the paper).
MOTOR_EFFORT = 50.0
_VELOCITY = 20.0  # [rad/s] the motors' URDF velocity limit (not in the paper)
_PASSIVE_VELOCITY = 100.0  # [rad/s, m/s] the passive joints' URDF velocity limit
_SLIDE_RANGE = 1.5  # [m] the platform slides' URDF limits
_QUARTER = (0.5 * math.pi, 0.0, 0.0)  # rpy of a cylinder drawn along y


def _num(value: float) -> str:
    """Shortest text that reads back as the same float (no negative zero)."""
    v = float(value)
    return repr(0.0 if v == 0.0 else v)


def _vec(values: object) -> str:
    return " ".join(_num(v) for v in np.asarray(values, dtype=float))


def build_urdf(params: DeltaParameters | None = None, name: str = "delta") -> ET.Element:
    """The URDF document (``<robot>``) of the Delta with ``params`` (default: the paper's)."""
    p = as_params(params)
    n = NAMES
    sub = ET.SubElement
    root = ET.Element("robot", name=name)
    root.append(ET.Comment(" " + "\n     ".join(header(p)) + " "))
    sub(sub(root, "mujoco"), "compiler", MUJOCO_COMPILER)
    for mname, rgba in COLORS.items():
        sub(sub(root, "material", name=mname), "color", rgba=_vec(rgba))
    joints: list[ET.Element] = []

    def origin(parent: ET.Element, xyz: object = (0, 0, 0), rpy: object = (0, 0, 0)) -> None:
        sub(parent, "origin", xyz=_vec(xyz), rpy=_vec(rpy))

    def link(lname: str) -> ET.Element:
        return sub(root, "link", name=lname)

    def inertial(parent: ET.Element, mass: float, com: object, inertia: np.ndarray) -> None:
        el = sub(parent, "inertial")
        origin(el, com)
        sub(el, "mass", value=_num(mass))
        entries = {"ixx": (0, 0), "ixy": (0, 1), "ixz": (0, 2), "iyy": (1, 1), "iyz": (1, 2)}
        entries["izz"] = (2, 2)
        sub(el, "inertia", {k: _num(inertia[ij]) for k, ij in entries.items()})

    def shape(
        parent: ET.Element,
        sname: str,
        geometry: tuple[str, dict[str, str]],
        xyz: object,
        rpy: object,
        color: str,
        collide: bool = True,
    ) -> None:
        kinds = (("visual", True), ("collision", collide))
        for kind, wanted in kinds:
            if not wanted:
                continue
            el = sub(parent, kind, name=f"{sname}_{kind}")
            sub(sub(el, "geometry"), geometry[0], geometry[1])
            origin(el, xyz, rpy)
            if kind == "visual":
                sub(sub(el, "material", name=color), "color", rgba=_vec(COLORS[color]))

    def cylinder(radius: float, length: float) -> tuple[str, dict[str, str]]:
        return "cylinder", {"radius": _num(radius), "length": _num(length)}

    def joint(
        jname: str,
        kind: str,
        parent: str,
        child: str,
        xyz: object = (0, 0, 0),
        rpy: object = (0, 0, 0),
        axis: object | None = None,
        limits: tuple[float, float, float, float] | None = None,
    ) -> None:
        el = ET.Element("joint", name=jname, type=kind)
        sub(el, "parent", link=parent)
        sub(el, "child", link=child)
        origin(el, xyz, rpy)
        if axis is not None:
            sub(el, "axis", xyz=_vec(axis))
        if limits is not None:
            keys = ("effort", "velocity", "lower", "upper")
            sub(el, "limit", {k: _num(x) for k, x in zip(keys, limits, strict=True)})
        joints.append(el)

    free = (0.0, _PASSIVE_VELOCITY, -math.pi, math.pi)
    base = link(n.base)
    shape(
        base,
        n.base,
        cylinder(p.Rb + 0.03, BASE_THICKNESS),
        (0, 0, 0.5 * BASE_THICKNESS + 0.02),
        (0, 0, 0),
        "grey",
    )
    beta = rod_hang_angle(p)
    for i, phi in zip(CHAINS, AZIMUTHS, strict=True):
        u = np.array([math.cos(phi), math.sin(phi), 0.0])
        arm = link(n.arm(i))
        joint(
            n.motor(i),
            "revolute",
            n.base,
            n.arm(i),
            p.Rb * u,
            (0, 0, phi),
            (0, 1, 0),
            (MOTOR_EFFORT, _VELOCITY, p.q_min, p.q_max),
        )
        inertial(arm, p.m_a, (p.lc, 0, 0), arm_inertia(p))
        box = ("box", {"size": _vec((p.L, ARM_WIDTH, ARM_HEIGHT))})
        shape(arm, n.arm(i), box, (0.5 * p.L, 0, 0), (0, 0, 0), "blue")
        elbow = cylinder(0.008, p.rod_spacing)
        shape(arm, f"{n.arm(i)}_elbow", elbow, (p.L, 0, 0), _QUARTER, "dark", False)
        motor = cylinder(0.025, 0.05)
        shape(arm, f"{n.arm(i)}_motor", motor, (0, 0, 0), _QUARTER, "dark", False)
        for side in SIDES:
            off = 0.5 * p.rod_spacing * (1.0 if side == "a" else -1.0)
            cross, rod, tip = f"{n.rod(i, side)}_cross", n.rod(i, side), n.rod_tip(i, side)
            link(cross)
            joint(
                n.elbow(i, side, 1), "revolute", n.arm(i), cross, (p.L, off, 0), (0, beta, 0),
                (0, 1, 0), free,
            )  # fmt: skip
            rod_link = link(rod)
            joint(n.elbow(i, side, 2), "revolute", cross, rod, axis=(1, 0, 0), limits=free)
            m_rod = 0.5 * p.m_fa
            inertial(rod_link, m_rod, (0, 0, -0.5 * p.l), rod_inertia(m_rod, p.l, p.rod_radius))
            shape(
                rod_link, rod, cylinder(p.rod_radius, p.l), (0, 0, -0.5 * p.l), (0, 0, 0), "silver"
            )
            link(tip)
            joint(f"{tip}_joint", "fixed", rod, tip, (0, 0, -p.l))

    parents = [n.base] + [f"{j}_link" for j in PLATFORM_JOINTS[:-1]]
    children = [f"{j}_link" for j in PLATFORM_JOINTS[:-1]] + [n.platform]
    axes = [(1, 0, 0), (0, 1, 0), (0, 0, 1)] * 2
    for k, (jname, parent, child, axis) in enumerate(
        zip(PLATFORM_JOINTS, parents, children, axes, strict=True)
    ):
        xyz = (0, 0, p.home_height) if k == 0 else (0, 0, 0)
        if k < 3:
            slide = (0.0, _PASSIVE_VELOCITY, -_SLIDE_RANGE, _SLIDE_RANGE)
            joint(jname, "prismatic", parent, child, xyz, axis=axis, limits=slide)
        else:
            joint(jname, "revolute", parent, child, xyz, axis=axis, limits=free)
        if child != n.platform:
            link(child)
    plat = link(n.platform)
    inertial(plat, p.m_p, (0, 0, 0), platform_inertia(p.m_p, p))
    disc = cylinder(p.Rp + 0.012, PLATFORM_THICKNESS)
    shape(plat, n.platform, disc, (0, 0, 0), (0, 0, 0), "orange")
    tool = cylinder(0.01, 0.04)
    shape(plat, f"{n.platform}_tool", tool, (0, 0, -0.025), (0, 0, 0), "dark", False)
    for i, phi in zip(CHAINS, AZIMUTHS, strict=True):
        u = np.array([math.cos(phi), math.sin(phi), 0.0])
        v = np.array([-math.sin(phi), math.cos(phi), 0.0])
        for side in SIDES:
            ball = n.ball(i, side)
            pos = p.Rp * u + 0.5 * p.rod_spacing * (1.0 if side == "a" else -1.0) * v
            sphere = ("sphere", {"radius": _num(1.6 * p.rod_radius)})
            shape(link(ball), ball, sphere, (0, 0, 0), (0, 0, 0), "dark", False)
            joint(f"{ball}_joint", "fixed", n.platform, ball, pos)
    root.extend(joints)
    return root


def urdf_string(params: DeltaParameters | None = None) -> str:
    """The URDF text of the Delta with ``params`` (default: the paper's robot)."""
    root = build_urdf(params)
    ET.indent(root, space="  ")
    return '<?xml version="1.0" encoding="utf-8"?>\n' + ET.tostring(root, "unicode") + "\n"
