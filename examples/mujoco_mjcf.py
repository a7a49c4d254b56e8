"""MuJoCo with the loops: urdf/delta.xml (the six ball joints as ``<equality><connect>``),
held at rest by the motor torques that delta_pin's closed-loop statics computes.

Run: python examples/mujoco_mjcf.py
"""

from __future__ import annotations

import mujoco
import numpy as np

import delta_pin

MJCF = delta_pin.model_files()["mjcf"]


def main(duration: float = 0.5) -> dict[str, object]:
    m = mujoco.MjModel.from_xml_path(str(MJCF))  # 21 joints, 6 connects, RK4 at 0.1 ms
    d = mujoco.MjData(m)
    motors = [m.joint(f"motor_{i}").qposadr[0] for i in (1, 2, 3)]
    pick = delta_pin.kinematics.inverse_kinematics([-0.15, 0.0, -0.70])
    dm = delta_pin.DeltaModel.load()
    q = dm.assemble(pick)  # the closed configuration, joint by joint
    for j in range(m.njnt):
        d.qpos[m.joint(j).qposadr[0]] = q[dm.q_index(m.joint(j).name)]
    d.ctrl[:] = dm.statics(pick).tau  # holding torques [N m]
    mujoco.mj_forward(m, d)
    for _ in range(round(duration / m.opt.timestep)):
        mujoco.mj_step(m, d)
    return {
        "joints": m.njnt,
        "connects": int((m.eq_type == mujoco.mjtEq.mjEQ_CONNECT).sum()),
        "holding_torques": np.array(d.ctrl),
        "motor_drift": np.abs(d.qpos[motors] - pick).max(),
        "closure_violation": float(np.abs(d.efc_pos[:18]).max()),
    }


if __name__ == "__main__":
    for key, value in main().items():
        print(f"{key}: {value}")
