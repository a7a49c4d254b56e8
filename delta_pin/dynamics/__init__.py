"""Dynamics: the paper's simplified model and the full closed-loop one in joint space, the
plants (simplified, full closed-loop, MuJoCo), the constrained integrator, payload, friction
and encoders, and the model comparison."""

from __future__ import annotations

from .comparison import ModelComparison, compare_models
from .full_model import FullModel
from .integrator import ConstrainedIntegrator
from .paper_model import PaperModel
from .plant import Encoder, Friction, FullPlant, Payload, Plant, SimplifiedPlant

__all__ = [
    "PaperModel",
    "FullModel",
    "Plant",
    "FullPlant",
    "SimplifiedPlant",
    "Payload",
    "Friction",
    "Encoder",
    "ConstrainedIntegrator",
    "ModelComparison",
    "compare_models",
]
