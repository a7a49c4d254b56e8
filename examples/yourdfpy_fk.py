"""yourdfpy: a second reader of the URDF (its own parser and forward kinematics of the cut
tree), set to a closed configuration from the SRDF.

Run: python examples/yourdfpy_fk.py
"""

from __future__ import annotations

import xml.etree.ElementTree as ET

import numpy as np
import yourdfpy

import delta_pin

FILES = delta_pin.model_files()  # the package's copies: urdf, yaml, srdf, mjcf


def named_configuration(name: str) -> dict[str, float]:
    """{joint: value} of a ``group_state`` of the SRDF."""
    root = ET.parse(FILES["srdf"]).getroot()
    (state,) = (s for s in root.iter("group_state") if s.get("name") == name)
    return {j.get("name", ""): float(j.get("value", "nan")) for j in state.iter("joint")}


def main() -> dict[str, object]:
    robot = yourdfpy.URDF.load(str(FILES["urdf"]), load_meshes=False)
    pick = named_configuration("pick")
    robot.update_cfg(pick)
    tips = {
        f"{i}{s}": robot.get_transform(f"rod_{i}{s}_tip")[:3, 3] for i in (1, 2, 3) for s in "ab"
    }
    balls = {k: robot.get_transform(f"platform_ball_{k}")[:3, 3] for k in tips}
    return {
        "actuated_joints": len(robot.actuated_joint_names),
        "platform_at_pick": robot.get_transform("platform")[:3, 3],
        "closure_residual": max(float(np.abs(tips[k] - balls[k]).max()) for k in tips),
    }


if __name__ == "__main__":
    for key, value in main().items():
        print(f"{key}: {value}")
