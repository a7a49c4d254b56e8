"""The layout of a robot array of the closed form (:func:`delta_pin.batch.robot.robot_array`
writes it, :mod:`.closed_form` reads it) and the kernels' status codes."""

from __future__ import annotations

__all__ = [
    "L_AT", "LL_AT", "RB_AT", "RP_AT", "GRAVITY_AT", "PLATFORM_AT", "ARMATURE_AT", "CHAINS_AT",
    "BODY_SIZE", "ARM_AT", "CROSS_AT", "ROD_AT", "CHAIN_SIZE", "ROBOT_SIZE", "OK",
    "NO_ASSEMBLY", "SERIAL", "PARALLEL", "SHAPE", "SINGULAR_TOL",
]  # fmt: skip

#: Offsets in a robot array: lengths [m] L, l, Rb, Rp; gravity (3,) [m/s^2], base axes.
L_AT, LL_AT, RB_AT, RP_AT = 0, 1, 2, 3
GRAVITY_AT = 4
#: Masses [kg] that move with the platform's x, y and z (the slides' stages, payload in).
PLATFORM_AT = 7
#: The motors' armature (rotor inertia) [kg m^2].
ARMATURE_AT = 10
#: First chain block; each holds u_i (x, y), then three bodies: arm, cross link, rod pair.
CHAINS_AT = 13
#: A body: mass [kg], centre of mass (3,) [m] and inertia about it (3x3 row-major) [kg m^2],
#: in the body's joint frame.
BODY_SIZE = 13
ARM_AT, CROSS_AT, ROD_AT = 2, 2 + BODY_SIZE, 2 + 2 * BODY_SIZE
CHAIN_SIZE = 2 + 3 * BODY_SIZE
#: Length of a robot array.
ROBOT_SIZE = CHAINS_AT + 3 * CHAIN_SIZE

#: Status codes: assembled; the three spheres do not meet; serial or parallel singularity;
#: the arrays' shapes are not the kernel's (nothing written: numba checks no bounds).
OK, NO_ASSEMBLY, SERIAL, PARALLEL, SHAPE = 0, 1, 2, 3, 4
#: Threshold of the normalised singularity measures, as
#: :data:`delta_pin.robot.kinematics_one.SINGULAR_TOL` (tests/batch checks they are equal).
SINGULAR_TOL = 1e-7
