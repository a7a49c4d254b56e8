"""The loader of the MuJoCo model folder (``scene.xml`` including ``delta.xml``,
:mod:`delta_pin.robot.mjcf_scene`): a ``mujoco.MjModel``, MuJoCo imported when called."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from ..errors import ModelFileError, OptionalDependencyError
from .files import model_files
from .mjcf import mjcf_string
from .mjcf_scene import SCENE_FILE, scene_string
from .parameters import DeltaParameters, as_params

__all__ = ["mujoco_model"]


def mujoco_model(scene: bool = True, params: DeltaParameters | None = None) -> Any:
    """The Delta as a ``mujoco.MjModel``: the shipped ``scene.xml`` (``scene=True``) or
    ``delta.xml`` alone; for ``params`` other than the paper's, both generated in memory.

    Raises:
        OptionalDependencyError: MuJoCo is not installed (``pip install
            'delta-pin[mujoco]'``).
        ModelFileError: MuJoCo refuses the file (its message, and the file).
    """
    try:
        import mujoco as mj
    except ImportError as exc:
        raise OptionalDependencyError(
            "mujoco", "the MuJoCo model", "pip install 'delta-pin[mujoco]'"
        ) from exc
    p = as_params(params)
    robot = model_files()["mjcf"]
    where: Path | str = robot.parent / SCENE_FILE if scene else robot
    try:
        if p == DeltaParameters.paper():
            return mj.MjModel.from_xml_path(str(where))
        where = f"<{SCENE_FILE if scene else robot.name} for the given parameters>"
        text = mjcf_string(p)
        if not scene:
            return mj.MjModel.from_xml_string(text)
        return mj.MjModel.from_xml_string(scene_string(p), {robot.name: text.encode()})
    except ValueError as exc:
        raise ModelFileError(where, f"MuJoCo cannot load it: {str(exc)[:300]}") from exc
