"""The whole robot in one line (``delta_pin.load()``, a ``pinocchio.RobotWrapper``) shown
with Pinocchio's own ``MeshcatVisualizer``, standing above Meshcat's ground grid.

Meshcat draws its grid at z = 0 and our base frame is at the top of the robot (the platform
hangs at z < 0), so the root node is placed at ``robot.mount`` (the base 0.1 m above the
workspace's lowest reach).

Run: python examples/meshcat_viewer.py  (starts a Meshcat server on 127.0.0.1, this machine
only, and prints its address; open it in a browser). Meshcat's own server
(``meshcat.Visualizer()``) listens on every network interface, so the example starts
delta_pin's (``delta_pin.view.server``: the same bridge, bound to the given host) and
points Pinocchio's visualizer at it. ``--offline`` records the commands instead of sending
them, and checks the lowest point of the drawing against the grid.
"""

from __future__ import annotations

import argparse
from typing import Any

import meshcat
import numpy as np
import pinocchio as pin
from pinocchio.visualize import MeshcatVisualizer

import delta_pin
from delta_pin.view.server import (
    DEFAULT_HOST,
    DEFAULT_WEB_PORT,
    DEFAULT_ZMQ_PORT,
    Server,
    start_server,
    stop_server,
)


class Recorder:
    """A Meshcat window that keeps the commands instead of sending them to a server."""

    def __init__(self) -> None:
        self.commands: list[Any] = []

    def send(self, command: Any) -> None:
        self.commands.append(command)


def lowest_point(robot: delta_pin.DeltaRobot, root: np.ndarray, q: np.ndarray) -> float:
    """Height [m] above the grid of the lowest point of the visual geometry at q, with the
    root node at ``root`` (4x4): boxes, cylinders (along their z) and spheres."""
    data = robot.visual_model.createData()
    pin.forwardKinematics(robot.model, robot.data, q)
    pin.updateGeometryPlacements(robot.model, robot.data, robot.visual_model, data)
    low = np.inf
    for obj, placement in zip(robot.visual_model.geometryObjects, data.oMg, strict=True):
        world = root @ placement.homogeneous
        r, z = world[:3, :3], world[2, 3]
        shape = obj.geometry
        if isinstance(shape, pin.hppfcl.Box):
            low = min(low, z - np.abs(r[2]) @ shape.halfSide)
        elif isinstance(shape, pin.hppfcl.Cylinder):
            axial = abs(r[2, 2])
            low = min(low, z - axial * shape.halfLength - shape.radius * np.sqrt(1 - axial**2))
        elif isinstance(shape, pin.hppfcl.Sphere):
            low = min(low, z - shape.radius)
        else:
            raise TypeError(f"{obj.name}: {type(shape).__name__} is not handled")
    return float(low)


def show(offline: bool, host: str = DEFAULT_HOST) -> dict[str, object]:
    """Draw the robot at pick; online, on a server whose web page listens on ``host`` only
    (returned as ``server``: stop it with ``stop_server``)."""
    robot = delta_pin.load()
    recorder = Recorder() if offline else None
    server: Server | None = None
    if offline:
        viewer = meshcat.Visualizer(window=recorder)
    else:
        server = start_server(host, DEFAULT_WEB_PORT, DEFAULT_ZMQ_PORT, 30.0, True)
        viewer = meshcat.Visualizer(zmq_url=server.zmq_url)
    viz = MeshcatVisualizer(robot.model, robot.collision_model, robot.visual_model)
    viz.initViewer(viewer=viewer)
    viz.loadViewerModel()
    root = robot.mount.homogeneous
    viz.viewer[viz.viewerRootNodeName].set_transform(root)
    q = robot.model.referenceConfigurations["pick"]
    viz.display(q)
    out: dict[str, object] = {"root": root}
    if server is not None:
        out.update(server=server, url=viewer.url())
    if recorder is not None:
        sent = [c for c in recorder.commands if type(c).__name__ == "SetTransform"]
        node = f"/meshcat/{viz.viewerRootNodeName}"
        root_sent = np.asarray([c.matrix for c in sent if c.path.lower() == node][-1])
        # The lowest drawing at home, at pick and with the arms straight down (lowest reach).
        lowest = min(
            lowest_point(robot, root_sent, robot.delta.assemble(qa))
            for qa in ([0.0, 0.0, 0.0], q[robot.actuated_q], [np.pi / 2] * 3)
        )
        out["root_sent"] = root_sent
        out.update(transforms_sent=len(sent), lowest_point_above_grid=lowest)
    return out


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--offline", action="store_true", help="record instead of serving")
    args = parser.parse_args()
    shown = show(args.offline)
    for key, value in shown.items():
        if key != "server":
            print(f"{key}: {value}")
    running = shown.get("server")
    if isinstance(running, Server):
        try:
            input(f"Meshcat at {shown['url']}: press Enter to quit")
        finally:
            stop_server(running)
