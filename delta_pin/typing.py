"""Type aliases shared by the package (``controllers`` keeps its own: it imports only errors)."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

#: A float64 array: positions [m], angles [rad], torques [N m], ... (the caller's docstring says).
Array = NDArray[np.float64]
#: A boolean array (payload flags, masks).
BoolArray = NDArray[np.bool_]
#: A point in the base frame [m].
Point = tuple[float, float, float]

__all__ = ["Array", "BoolArray", "Point"]
