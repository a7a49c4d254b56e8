"""The MuJoCo model folder the Menagerie way: keyframes in the robot file, a ``scene.xml``
(floor, light, sky) that includes it (the loader: :func:`delta_pin.mujoco_model`).

The robot file (``delta.xml``, :func:`delta_pin.robot.mjcf.build_mjcf`) carries one keyframe
per named configuration of the SRDF (``home``, ``pick``, ``place``): the closed
configuration (21 joint values in the file's order) and, as ``ctrl``, the motor torques
[N m] that hold it at rest under gravity (closed-loop statics). The scene puts the floor
:data:`~delta_pin.robot.loader.FLOOR_CLEARANCE` below the lowest reach, where
``delta_pin.load().mount`` puts it; the floor is drawn only (the robot file disables
contacts). The folder's README says how to use them: ``urdf/README.md``.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

from ..files import write_text_atomic
from .generated import number
from .parameters import DeltaParameters, as_params
from .reading import file_path

__all__ = ["SCENE_FILE", "add_keyframes", "scene_string", "write_scene"]

#: The scene's file name, next to ``delta.xml``.
SCENE_FILE = "scene.xml"


def add_keyframes(root: ET.Element, params: DeltaParameters) -> None:
    """Append ``<keyframe>`` to the MJCF document ``root``: a ``<key>`` per named
    configuration, its ``qpos`` the assembled configuration in the order of the file's
    joints and its ``ctrl`` the holding torques [N m] of the motors (in the order of the
    file's actuators)."""
    from .model import DeltaModel
    from .srdf import named_poses

    delta = DeltaModel.load(params)
    joints = [j.get("name", "") for j in root.iter("joint")]
    motors = [a.get("joint", "") for a in root.iter("motor")]
    motor_q = [delta.q_index(m) for m in motors]
    keyframe = ET.SubElement(root, "keyframe")
    for name, x in named_poses(params).items():
        q = delta.assemble_from_position(x)
        tau = delta.statics(q[motor_q]).tau
        ET.SubElement(
            keyframe,
            "key",
            name=name,
            qpos=" ".join(number(q[delta.q_index(j)]) for j in joints),
            ctrl=" ".join(number(t) for t in tau),
        )


def scene_string(params: DeltaParameters | None = None, robot_file: str = "delta.xml") -> str:
    """The scene's MJCF text: ``robot_file`` included, a floor plane at the height of
    ``delta_pin.load().mount``'s floor [m], a directional light, a sky and a view on the
    workspace. MuJoCo resolves ``robot_file`` relative to the scene's folder."""
    from .loader import FLOOR_CLEARANCE

    p = as_params(params)
    floor = -(p.L + p.l + FLOOR_CLEARANCE)
    sub = ET.SubElement
    root = ET.Element("mujoco", model="delta scene")
    root.append(ET.Comment(" The Delta on a floor: load this file, not delta.xml, to view it. "))
    sub(root, "include", file=robot_file)
    sub(root, "statistic", center=f"0 0 {number(0.5 * floor)}", extent=number(-floor))
    visual = sub(root, "visual")
    sub(visual, "headlight", diffuse="0.6 0.6 0.6", ambient="0.3 0.3 0.3", specular="0 0 0")
    sub(visual, "global", azimuth="120", elevation="-20")
    asset = sub(root, "asset")
    sub(
        asset,
        "texture",
        type="skybox",
        builtin="gradient",
        rgb1="0.3 0.5 0.7",
        rgb2="0 0 0",
        width="512",
        height="3072",
    )
    sub(
        asset,
        "texture",
        type="2d",
        name="groundplane",
        builtin="checker",
        mark="edge",
        rgb1="0.2 0.3 0.4",
        rgb2="0.1 0.2 0.3",
        markrgb="0.8 0.8 0.8",
        width="300",
        height="300",
    )
    sub(
        asset,
        "material",
        name="groundplane",
        texture="groundplane",
        texuniform="true",
        texrepeat="5 5",
        reflectance="0.2",
    )
    world = sub(root, "worldbody")
    sub(world, "light", pos="0 0 1.5", dir="0 0 -1", directional="true")
    sub(
        world,
        "geom",
        name="floor",
        type="plane",
        size="0 0 0.05",
        pos=f"0 0 {number(floor)}",
        material="groundplane",
    )
    ET.indent(root, space="  ")
    return ET.tostring(root, encoding="unicode") + "\n"


def write_scene(path: str | Path, params: DeltaParameters | None = None) -> Path:
    """Write :func:`scene_string` to ``path`` (next to ``delta.xml``), atomically."""
    return write_text_atomic(file_path("path", path), scene_string(params))
