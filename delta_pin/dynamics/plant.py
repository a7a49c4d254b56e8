"""Compatibility re-export of the plants' old home (use :mod:`delta_pin.dynamics`)."""

from __future__ import annotations

from .base import Plant
from .encoder import Encoder
from .friction import Friction
from .full_plant import FullPlant
from .payload import Payload
from .schemes import INTEGRATORS
from .simplified_plant import SimplifiedPlant

__all__ = ["Payload", "Friction", "Encoder", "Plant", "FullPlant", "SimplifiedPlant", "INTEGRATORS"]
