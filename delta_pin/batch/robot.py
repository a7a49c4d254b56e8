"""One robot as a flat float64 array: the numbers the closed-form kernels need, read from the
Pinocchio model the full plant integrates (one truth: no second table of inertias).

Layout (offsets in :mod:`delta_pin.batch.closed_form`): the lengths L, l, Rb, Rp [m]; the
model's gravity (3,) [m/s^2]; the masses [kg] moving with the platform's x, y and z (the
bodies on the slides ``platform_x``, ``platform_y``, then everything from ``platform_z`` on:
the platform, payload included); the motors' armature [kg m^2]; per chain u_i (x, y) and
three bodies (arm on ``motor_i``, cross links on ``elbow_i{a,b}_1``, rods on
``elbow_i{a,b}_2``, each pair summed in its own frame), each as mass [kg], centre of mass
(3,) [m] and rotational inertia about it (3x3) [kg m^2] in its joint's frame, exactly as
``model.inertias`` holds them.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pinocchio as pin

from ..errors import InvalidParameterError, ModelFileError
from ..robot.model import DeltaModel, MassModel
from ..robot.naming import AZIMUTHS, CHAINS, NAMES, PLATFORM_JOINTS, SIDES
from ..robot.parameters import DeltaParameters
from ..robot.wrench import payload_inertia
from ..typing import Array
from . import closed_form as cf

__all__ = ["ROBOT_SIZE", "robot_array", "robot_array_of"]

#: Length of one robot's array.
ROBOT_SIZE = cf.ROBOT_SIZE

_KINDS = {"motor": "JointModelRY", "elbow1": "JointModelRY", "elbow2": "JointModelRX"}
_PLATFORM_KINDS = (
    "JointModelPX",
    "JointModelPY",
    "JointModelPZ",
    "JointModelRX",
    "JointModelRY",
    "JointModelRZ",
)
#: Relative agreement asked of the model's placements with the parameters' geometry.
_GEOMETRY_TOL = 1e-12


def robot_array(
    params: DeltaParameters | None = None,
    mass_model: MassModel = "distributed",
    payload: Any = None,
) -> Array:
    """The robot array (ROBOT_SIZE,) of ``params`` (default the paper's robot) with
    ``mass_model`` (``"distributed"`` or ``"lumped"``) and ``payload``, from the model
    ``DeltaModel.load(params, mass_model, geometry=False)`` (:func:`robot_array_of`)."""
    return robot_array_of(DeltaModel.load(params, mass_model, geometry=False), payload)


def robot_array_of(model: DeltaModel, payload: Any = None) -> Array:
    """The robot array (ROBOT_SIZE,) of a :class:`~delta_pin.robot.DeltaModel`: its Pinocchio
    model's inertias, armature and gravity, its parameters' lengths (checked equal to the
    model's joint and frame placements, relative 1e-12, else :class:`ModelFileError`).

    ``payload``: ``None``, a mass [kg] at the platform centre, a ``pin.Inertia`` or a
    :class:`delta_pin.Payload` (platform frame), validated as
    :func:`~delta_pin.robot.wrench.payload_inertia` does. Only its mass enters: the platform
    only translates (its orientation is held by the parallelograms), so a centre of mass
    off the platform centre and a rotational inertia change no motor torque.

    The closed form covers the tree this package writes (:mod:`delta_pin.robot.urdf`):
    a model with armature on a passive joint, or another joint layout, is refused
    (:class:`ModelFileError`).
    """
    if not isinstance(model, DeltaModel):
        raise InvalidParameterError("model", model, "a delta_pin DeltaModel")
    m = model.model
    p = model.params
    extra = 0.0 if payload is None else float(payload_inertia(payload).mass)
    out = np.zeros(ROBOT_SIZE)
    out[cf.L_AT], out[cf.LL_AT], out[cf.RB_AT], out[cf.RP_AT] = p.L, p.l, p.Rb, p.Rp
    out[cf.GRAVITY_AT : cf.GRAVITY_AT + 3] = np.asarray(m.gravity.linear, dtype=float)
    if not np.isfinite(out[cf.GRAVITY_AT : cf.GRAVITY_AT + 3]).all():
        raise ModelFileError("model", "its gravity is not finite")
    # the platform's stages: the bodies on the slides x, y, then z and after
    ids = [_joint(m, name) for name in PLATFORM_JOINTS]
    for jid, kind in zip(ids, _PLATFORM_KINDS, strict=True):
        _kind(m, jid, kind)
    for parent, child in zip(ids, ids[1:], strict=False):
        if m.parents[child] != parent:
            raise ModelFileError("model", f"joint '{m.names[child]}' does not follow its slide")
    if m.parents[ids[0]] != 0 or not np.array_equal(m.jointPlacements[ids[0]].rotation, np.eye(3)):
        raise ModelFileError(
            "model", "the platform's first slide must hang unrotated from the base"
        )
    for jid in ids[1:]:
        _identity(m, jid)
    masses = [float(m.inertias[j].mass) for j in ids]
    out[cf.PLATFORM_AT] = sum(masses) + extra
    out[cf.PLATFORM_AT + 1] = sum(masses[1:]) + extra
    out[cf.PLATFORM_AT + 2] = sum(masses[2:]) + extra
    armature = np.asarray(m.armature, dtype=float)
    passive = np.delete(armature, model.motor_v)
    if np.any(passive != 0.0):
        raise ModelFileError("model", "the closed form has no armature on passive joints")
    platform = ids[-1]
    for k, (i, phi) in enumerate(zip(CHAINS, AZIMUTHS, strict=True)):
        base = cf.CHAINS_AT + k * cf.CHAIN_SIZE
        ux, uy = float(np.cos(phi)), float(np.sin(phi))  # as kinematics_one's _UX, _UY
        out[base], out[base + 1] = ux, uy
        motor = _joint(m, NAMES.motor(i))
        if NAMES.motor(i) != model.motor_joints[k]:
            raise ModelFileError("model", f"motor {k + 1} is not '{NAMES.motor(i)}'")
        _kind(m, motor, _KINDS["motor"])
        out[cf.ARMATURE_AT + k] = armature[m.joints[motor].idx_v]
        _check_motor(m, motor, p, ux, uy)
        _put(out, base + cf.ARM_AT, m.inertias[motor])
        cross, rods = pin.Inertia.Zero(), pin.Inertia.Zero()
        for side in SIDES:
            e1, e2 = _joint(m, NAMES.elbow(i, side, 1)), _joint(m, NAMES.elbow(i, side, 2))
            _kind(m, e1, _KINDS["elbow1"])
            _kind(m, e2, _KINDS["elbow2"])
            if m.parents[e1] != motor or m.parents[e2] != e1:
                raise ModelFileError("model", f"the elbow of rod {i}{side} is not on arm {i}")
            _check_elbow(m, e1, e2, p)
            _check_ball(m, platform, NAMES.ball(i, side), NAMES.rod_tip(i, side), e2, p, ux, uy)
            cross = cross + m.inertias[e1]
            rods = rods + m.inertias[e2]
        _put(out, base + cf.CROSS_AT, cross)
        _put(out, base + cf.ROD_AT, rods)
    _check_total(m, out, extra)
    out.flags.writeable = False
    return out


# ----------------------------------------------------------------------------- helpers
def _joint(m: pin.Model, name: str) -> int:
    if not m.existJointName(name):
        raise ModelFileError("model", f"no joint '{name}': not the Delta's tree")
    return int(m.getJointId(name))


def _kind(m: pin.Model, jid: int, kind: str) -> None:
    got = m.joints[jid].shortname()
    if got != kind:
        raise ModelFileError("model", f"joint '{m.names[jid]}' is a {got}, expected {kind}")


def _identity(m: pin.Model, jid: int) -> None:
    if not np.array_equal(m.jointPlacements[jid].homogeneous, np.eye(4)):
        raise ModelFileError("model", f"joint '{m.names[jid]}' must sit on its parent's origin")


def _close(a: Any, b: Any, scale: float, what: str) -> None:
    if not np.allclose(a, b, rtol=0.0, atol=_GEOMETRY_TOL * scale):
        raise ModelFileError(
            "model", f"{what} is {np.asarray(a)}, the parameters give {np.asarray(b)}"
        )


def _check_motor(m: pin.Model, jid: int, p: DeltaParameters, ux: float, uy: float) -> None:
    """motor_i at Rb u_i, its frame R_z(phi_i), hung from the base."""
    place = m.jointPlacements[jid]
    if m.parents[jid] != 0:
        raise ModelFileError("model", f"motor '{m.names[jid]}' does not hang from the base")
    _close(place.translation, p.Rb * np.array([ux, uy, 0.0]), p.Rb, f"{m.names[jid]}'s origin")
    rot = np.array([[ux, -uy, 0.0], [uy, ux, 0.0], [0.0, 0.0, 1.0]])
    _close(place.rotation, rot, 1.0, f"{m.names[jid]}'s orientation")


def _check_elbow(m: pin.Model, e1: int, e2: int, p: DeltaParameters) -> None:
    """elbow_1 at (L, +-spacing/2, 0) on the arm, rotated about y only; elbow_2 on it."""
    place = m.jointPlacements[e1]
    _close(place.translation[[0, 2]], [p.L, 0.0], p.L, f"{m.names[e1]}'s origin")
    rot = place.rotation
    beta = math.atan2(rot[0, 2], rot[0, 0])
    ry = np.array(
        [
            [math.cos(beta), 0.0, math.sin(beta)],
            [0.0, 1.0, 0.0],
            [-math.sin(beta), 0.0, math.cos(beta)],
        ]
    )
    _close(rot, ry, 1.0, f"{m.names[e1]}'s orientation (a rotation about y)")
    _identity(m, e2)


def _check_ball(
    m: pin.Model,
    platform: int,
    ball: str,
    tip: str,
    rod: int,
    p: DeltaParameters,
    ux: float,
    uy: float,
) -> None:
    """The rod's tip frame at (0, 0, -l) on the rod; the ball frame on the platform at
    Rp u_i + (the elbow's offset along v_i): the two rods of a parallelogram alike."""
    for name, parent in ((tip, rod), (ball, platform)):
        if not m.existFrame(name) or m.frames[m.getFrameId(name)].parentJoint != parent:
            raise ModelFileError("model", f"frame '{name}' is not on joint '{m.names[parent]}'")
    tip_at = m.frames[m.getFrameId(tip)].placement.translation
    _close(tip_at, [0.0, 0.0, -p.l], p.l, f"frame '{tip}'")
    elbow = m.jointPlacements[m.parents[rod]].translation
    ball_at = m.frames[m.getFrameId(ball)].placement.translation
    v = np.array([-uy, ux, 0.0])
    _close(ball_at, p.Rp * np.array([ux, uy, 0.0]) + elbow[1] * v, p.Rp, f"frame '{ball}'")
    if m.frames[m.getFrameId(ball)].parentJoint != platform:
        raise ModelFileError("model", f"frame '{ball}' is not on the platform")


def _put(out: Array, at: int, inertia: pin.Inertia) -> None:
    out[at] = float(inertia.mass)
    out[at + 1 : at + 4] = np.asarray(inertia.lever, dtype=float)
    out[at + 4 : at + 13] = np.asarray(inertia.inertia, dtype=float).reshape(9)


def _check_total(m: pin.Model, out: Array, extra: float) -> None:
    """Every body's mass is in the array (the tree has no other body)."""
    total = float(pin.computeTotalMass(m)) + extra
    counted = out[cf.PLATFORM_AT]
    for k in range(3):
        base = cf.CHAINS_AT + k * cf.CHAIN_SIZE
        counted += out[base + cf.ARM_AT] + out[base + cf.CROSS_AT] + out[base + cf.ROD_AT]
    if not abs(counted - total) <= 1e-12 * max(total, 1.0):
        raise ModelFileError(
            "model", f"the closed form holds {counted:.12g} kg of the tree's {total:.12g} kg"
        )
