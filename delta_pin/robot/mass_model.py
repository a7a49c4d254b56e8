"""The two mass models of the full Delta: ``distributed`` (the files' inertias: each rod a
cylinder of m_fa / 2) and ``lumped`` (the paper's assumptions, Section II)."""

from __future__ import annotations

from typing import Literal

import numpy as np
import pinocchio as pin

from .bodies import platform_inertia
from .naming import CHAINS, NAMES, SIDES
from .parameters import DeltaParameters

__all__ = ["MassModel", "MASS_MODELS", "LUMPED_ROD_MASS_FRACTION", "make_lumped"]

MassModel = Literal["distributed", "lumped"]
MASS_MODELS: tuple[str, ...] = ("distributed", "lumped")

#: Mass of each rod in the ``lumped`` model, as a fraction of its real mass: the paper's rods
#: are massless, and Pinocchio's constrained dynamics needs a positive-definite tree.
LUMPED_ROD_MASS_FRACTION = 1e-9


def make_lumped(model: pin.Model, p: DeltaParameters) -> None:
    """Turn ``model`` (the distributed tree, in place) into the paper's mass distribution:
    m_fa / 2 at each elbow, the platform m_t = m_p + 3 m_fa / 2, the rods (almost) massless."""
    for i in CHAINS:
        jid = model.getJointId(NAMES.motor(i))
        elbow_mass = pin.Inertia(0.5 * p.m_fa, np.array([p.L, 0.0, 0.0]), np.zeros((3, 3)))
        model.inertias[jid] = model.inertias[jid] + elbow_mass
        for side in SIDES:
            rid = model.getJointId(NAMES.elbow(i, side, 2))
            ine = model.inertias[rid]
            model.inertias[rid] = pin.Inertia(
                ine.mass * LUMPED_ROD_MASS_FRACTION,
                ine.lever,
                ine.inertia * LUMPED_ROD_MASS_FRACTION,
            )
    pid = model.frames[model.getFrameId(NAMES.platform)].parentJoint
    model.inertias[pid] = pin.Inertia(p.m_t, np.zeros(3), platform_inertia(p.m_t, p))
