"""MuJoCo from the URDF: the cut tree only (URDF has no loops, so MuJoCo has none; use
urdf/delta.xml for the closed robot). The URDF's ``<mujoco><compiler boundmass=...
boundinertia=... fusestatic="false"/></mujoco>`` element lets MuJoCo accept its massless
links (universal-joint crosses, the platform's intermediate links); other readers ignore it.
URDF cannot hold the rotor inertia, so MuJoCo's model has no armature either.

Run: python examples/mujoco_urdf.py
"""

from __future__ import annotations

import mujoco
import numpy as np
import pinocchio as pin

import delta_pin

URDF = delta_pin.model_files()["urdf"]


def main(samples: int = 20, seed: int = 0) -> dict[str, object]:
    m = mujoco.MjModel.from_xml_path(str(URDF))
    d = mujoco.MjData(m)
    tree = pin.buildModelFromUrdf(str(URDF))  # the same tree in Pinocchio, for comparison
    data = tree.createData()
    # MuJoCo's coordinate k is Pinocchio's perm[k] (matched by joint name).
    perm = [tree.joints[tree.getJointId(m.joint(k).name)].idx_q for k in range(m.njnt)]
    rng = np.random.default_rng(seed)
    mass_error = bias_error = 0.0
    for _ in range(samples):
        q, v = rng.uniform(-1.0, 1.0, tree.nq), rng.uniform(-1.0, 1.0, tree.nv)
        d.qpos[:], d.qvel[:] = q[perm], v[perm]
        mujoco.mj_forward(m, d)
        dense = np.zeros((m.nv, m.nv))
        if hasattr(d, "qM"):  # MuJoCo 3
            mujoco.mj_fullM(m, dense, d.qM)
        else:  # MuJoCo 4
            mujoco.mj_fullM(m, d, dense)
        mass = pin.crba(tree, data, q)
        mass = (np.triu(mass) + np.triu(mass, 1).T)[np.ix_(perm, perm)]
        bias = pin.rnea(tree, data, q, v, np.zeros(tree.nv))[perm]
        mass_error = max(mass_error, float(np.abs(dense - mass).max()))
        bias_error = max(bias_error, float(np.abs(d.qfrc_bias - bias).max()))
    return {
        "joints": m.njnt,
        "equality_constraints": m.neq,
        "lightest_body_mass": float(m.body_mass[1:].min()),
        "mass_matrix_difference": mass_error,
        "bias_force_difference": bias_error,
    }


if __name__ == "__main__":
    for key, value in main().items():
        print(f"{key}: {value}")
