"""Plain Pinocchio from the MJCF (urdf/delta.xml): its parser reads the six ball joints
(``<equality><connect>``) as point constraints, unnamed, and merges each body's joints into
one composite joint (``Composite_<first joint>``).

Run: python examples/pinocchio_mjcf.py
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

import delta_pin

MJCF = delta_pin.model_files()["mjcf"]  # the package's copy of urdf/delta.xml


def main() -> dict[str, object]:
    model, constraints = pin.buildModelAndLegacyConstraintsFromMJCF(str(MJCF))
    model.gravity = pin.Motion(np.array([0.0, 0.0, -9.81, 0.0, 0.0, 0.0]))  # the file's is not read
    models = pin.StdVec_RigidConstraintModel()
    for cm in constraints:
        models.append(cm)
    data = model.createData()
    datas = pin.StdVec_RigidConstraintData()
    for cm in models:
        datas.append(cm.createData())
    pin.initConstraintDynamics(model, data, models, datas)
    motors_v = [model.joints[model.getJointId(f"motor_{i}")].idx_v for i in (1, 2, 3)]
    q = pin.neutral(model)  # the file is written in the assembled zero configuration
    v, tau = np.zeros(model.nv), np.zeros(model.nv)
    tau[motors_v] = [-1.0, -1.5, -1.5]  # motor torques [N m]
    settings = pin.ProximalSettings(1e-12, 1e-10, 20)
    a = pin.constraintDynamics(model, data, q, v, tau, models, datas, settings)
    return {
        "nq": model.nq,
        "joints": [model.names[j] for j in range(1, model.njoints)][:4],
        "constraints": len(models),
        "armature": np.array(model.armature)[motors_v],
        "motor_accelerations": np.array(a)[motors_v],
    }


if __name__ == "__main__":
    for key, value in main().items():
        print(f"{key}: {value}")
