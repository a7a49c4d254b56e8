"""Closed-form kinematics of the Delta (Clavel; R. L. Williams II, "The Delta
Parallel Robot: Kinematics Solutions").

Conventions (docs/model.md, "Modelling choices"): base frame at the centre of the base
triangle, z up, platform below (z < 0). Chain i = 1, 2, 3 at azimuth 0, 120, 240 degrees with
radial unit vector u_i. Actuated angle q_i = 0 with arm i horizontal pointing
outwards, positive when it swings down. The elbow is

    A_i = (Rb + L cos q_i) u_i - L sin q_i z,

the platform ball point is P_i = X + Rp u_i, and each chain closes with
|A_i - P_i| = l.

Every function accepts one point, shape (3,), or a batch, shape (N, 3), and
returns the matching shape. ``params=None`` means the paper's robot. For finite inputs
each returns finite numbers or raises a :class:`~delta_pin.errors.DeltaError` naming the
input: positions (:mod:`.positions`), velocities (:mod:`.jacobians`), a trajectory's joint
reference (:mod:`.reference`), sampling (:mod:`.sampling`), one state on Python floats
(:mod:`.kinematics_one`).
"""

from __future__ import annotations

from .jacobians import (
    SingularityMeasures,
    inverse_jacobian,
    jacobian,
    jacobian_derivative,
    joint_acceleration,
    joint_rates,
    joint_velocity,
    singularity_measures,
)
from .kinematics_one import SINGULAR_TOL, forward_kinematics_one, terms_one
from .kinematics_one import _solve3 as _solve3  # used by dynamics.paper_model
from .positions import (
    AZIMUTHS,
    FAR_FACTOR,
    ball_positions,
    chain_axes,
    elbow_positions,
    far_limit,
    forward_kinematics,
    inverse_kinematics,
    is_reachable,
    reachability,
)
from .reference import joint_reference
from .sampling import sample_workspace

__all__ = [
    "AZIMUTHS",
    "FAR_FACTOR",
    "SINGULAR_TOL",
    "chain_axes",
    "far_limit",
    "elbow_positions",
    "ball_positions",
    "inverse_kinematics",
    "forward_kinematics",
    "jacobian",
    "inverse_jacobian",
    "jacobian_derivative",
    "joint_velocity",
    "joint_acceleration",
    "joint_rates",
    "joint_reference",
    "reachability",
    "is_reachable",
    "sample_workspace",
    "singularity_measures",
    "SingularityMeasures",
    "terms_one",
    "forward_kinematics_one",
]
