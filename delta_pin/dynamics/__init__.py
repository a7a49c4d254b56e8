"""Dynamics: the paper's simplified model and the full closed-loop one in joint space, the
plants (simplified, full closed-loop, MuJoCo), the integration schemes and the constrained
integrator, payload, friction and encoders, and the model comparison."""

from __future__ import annotations

from .base import Plant
from .comparison import ModelComparison, compare_models
from .encoder import Encoder
from .friction import Friction
from .full_model import FullModel
from .full_plant import FullPlant
from .integrator import ConstrainedIntegrator
from .paper_model import PaperModel
from .payload import Payload
from .simplified_plant import SimplifiedPlant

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
