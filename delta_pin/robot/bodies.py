"""The bodies of the Delta: inertias, the rods' hanging angle and the drawn shapes, shared by
the URDF and MJCF writers so that both files describe the same robot."""

from __future__ import annotations

import math

import numpy as np

from ..typing import Array
from .parameters import DeltaParameters

__all__ = [
    "ARM_WIDTH",
    "ARM_HEIGHT",
    "PLATFORM_THICKNESS",
    "BASE_THICKNESS",
    "COLORS",
    "rod_hang_angle",
    "rod_inertia",
    "arm_inertia",
    "platform_inertia",
]

#: Drawn sizes [m]: the arm's cross-section, the platform's and the base's thickness.
ARM_WIDTH, ARM_HEIGHT = 0.03, 0.02
PLATFORM_THICKNESS = 0.01
BASE_THICKNESS = 0.012
#: Materials of the drawing (RGBA).
COLORS: dict[str, tuple[float, float, float, float]] = {
    "grey": (0.6, 0.6, 0.62, 1.0),
    "blue": (0.15, 0.35, 0.75, 1.0),
    "silver": (0.85, 0.85, 0.85, 1.0),
    "orange": (0.95, 0.55, 0.1, 1.0),
    "dark": (0.2, 0.2, 0.2, 1.0),
}


def rod_hang_angle(params: DeltaParameters) -> float:
    """beta [rad]: the rods' inclination about v_i in the zero configuration,
    sin(beta) = (Rb + L - Rp) / l."""
    return math.asin((params.Rb + params.L - params.Rp) / params.l)


def rod_inertia(mass: float, length: float, radius: float) -> Array:
    """A solid cylinder along z about its centre of mass [kg m^2]."""
    transverse = mass * (3.0 * radius**2 + length**2) / 12.0
    return np.diag([transverse, transverse, 0.5 * mass * radius**2])


def arm_inertia(params: DeltaParameters) -> Array:
    """The arm's inertia about its centre of mass [kg m^2], arm frame (x along the arm, y the
    motor axis): I_yy = I_arm - m_a L_c^2, so that it is I_arm about the motor axis (Table II);
    the two moments that never act are the drawn box's, kept physical."""
    iyy = params.I_arm - params.m_a * params.lc**2
    ixx = min(params.m_a * (ARM_WIDTH**2 + ARM_HEIGHT**2) / 12.0, 2.0 * iyy)
    return np.diag([ixx, iyy, iyy])


def platform_inertia(mass: float, params: DeltaParameters) -> Array:
    """A disc of radius Rp and thickness PLATFORM_THICKNESS about its centre [kg m^2]."""
    r, h = params.Rp, PLATFORM_THICKNESS
    ixx = mass * (3.0 * r * r + h * h) / 12.0
    return np.diag([ixx, ixx, 0.5 * mass * r * r])
