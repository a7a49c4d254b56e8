"""Plain Pinocchio from the shipped files (delta_pin only finds them: ``model_files()``):
the URDF (the cut tree), the closures YAML (ball joints), the SRDF (rotor inertia, named
configurations).

Run: python examples/pinocchio_urdf.py
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import yaml

import delta_pin

FILES = delta_pin.model_files()  # the package's copies: urdf, yaml, srdf, mjcf


def load() -> tuple[pin.Model, pin.StdVec_RigidConstraintModel, dict]:
    model = pin.buildModelFromUrdf(str(FILES["urdf"]))
    spec = yaml.safe_load(FILES["yaml"].read_text())
    constraints = pin.StdVec_RigidConstraintModel()
    for (a, b), kind in zip(spec["closed_loop"], spec["type"], strict=True):
        assert kind == "3d"  # a ball joint: the two frames' origins coincide
        fa, fb = model.frames[model.getFrameId(a)], model.frames[model.getFrameId(b)]
        cm = pin.RigidConstraintModel(
            pin.ContactType.CONTACT_3D, model, fa.parentJoint, fa.placement,
            fb.parentJoint, fb.placement, pin.ReferenceFrame.LOCAL,
        )  # fmt: skip
        cm.name = f"{a}__{b}"
        constraints.append(cm)
    # The rotor inertia as armature (it adds to model.armature: apply it once), and the
    # named closed configurations home, pick, place.
    pin.loadRotorParameters(model, str(FILES["srdf"]))
    pin.loadReferenceConfigurations(model, str(FILES["srdf"]))
    return model, constraints, spec


def main() -> dict[str, object]:
    model, constraints, spec = load()
    data = model.createData()
    datas = pin.StdVec_RigidConstraintData()
    for cm in constraints:
        datas.append(cm.createData())
    pin.initConstraintDynamics(model, data, constraints, datas)
    motors_v = [model.joints[model.getJointId(n)].idx_v for n in spec["name_mot"]]
    q = model.referenceConfigurations["pick"]
    v, tau = np.zeros(model.nv), np.zeros(model.nv)
    tau[motors_v] = [-1.0, -1.5, -1.5]  # motor torques [N m]
    settings = pin.ProximalSettings(1e-12, 1e-10, 20)
    a = pin.constraintDynamics(model, data, q, v, tau, constraints, datas, settings)
    residual = 0.0
    pin.framesForwardKinematics(model, data, q)
    for a_name, b_name in spec["closed_loop"]:
        gap = data.oMf[model.getFrameId(a_name)].translation
        gap = gap - data.oMf[model.getFrameId(b_name)].translation
        residual = max(residual, float(np.abs(gap).max()))
    return {
        "nq": model.nq,
        "constraints": len(constraints),
        "armature": np.array(model.armature)[motors_v],
        "closure_residual_at_pick": residual,
        "motor_accelerations": np.array(a)[motors_v],
        "closure_forces": np.array(data.lambda_c).reshape(-1, 3),
    }


if __name__ == "__main__":
    for key, value in main().items():
        print(f"{key}: {value}")
