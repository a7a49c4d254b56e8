"""Points drawn in the Delta's workspace: rejection sampling with a bounded number of draws."""

from __future__ import annotations

import numbers

import numpy as np

from ..errors import InvalidParameterError
from ..typing import Array
from ..validation import positive_int, real
from .jacobians import singularity_measures
from .parameters import DeltaParameters, as_params
from .positions import _margins, inverse_kinematics, is_reachable

__all__ = ["MAX_POINTS", "MIN_ACCEPTANCE", "sample_workspace"]

#: The most points one call draws.
MAX_POINTS = 1_000_000
#: The sampler gives up when fewer than this fraction of its candidates pass (after at least
#: :data:`_MIN_DRAWS` of them): the asked-for region is empty or too thin to sample.
MIN_ACCEPTANCE = 1e-4
_MIN_DRAWS = 1 << 18
_BATCH = 1 << 16


def _rng(seed: object) -> np.random.Generator:
    if isinstance(seed, np.random.Generator):
        return seed
    if seed is None:
        return np.random.default_rng()
    if isinstance(seed, (bool, np.bool_)) or not isinstance(seed, numbers.Integral) or seed < 0:
        raise InvalidParameterError("seed", seed, "an integer >= 0, a numpy Generator or None")
    return np.random.default_rng(int(seed))


def sample_workspace(
    n: int,
    params: DeltaParameters | None = None,
    seed: int | np.random.Generator | None = 0,
    margin: float = 0.05,
    min_measure: float = 0.05,
) -> Array:
    """n platform positions [m] drawn uniformly in the reachable workspace, shape (n, 3).

    Rejection sampling in the bounding box of the workspace; a point is kept when
    :func:`~delta_pin.robot.positions.is_reachable` holds with reachability margin
    ``margin`` in [0, 1) (joint range and assembly mode included) and both singularity
    measures exceed ``min_measure`` in [0, 1) (well-conditioned points). ``n`` in
    0..:data:`MAX_POINTS`. When fewer than :data:`MIN_ACCEPTANCE` of the candidates pass,
    :class:`InvalidParameterError` names the condition that fails and the best value the
    candidates reached.
    """
    count_wanted = positive_int("n", n, minimum=0, maximum=MAX_POINTS)
    p = as_params(params)
    mg = real("margin", margin)
    if not 0.0 <= mg < 1.0:
        raise InvalidParameterError("margin", margin, "a reachability margin in [0, 1)")
    mm = real("min_measure", min_measure)
    if not 0.0 <= mm < 1.0:
        raise InvalidParameterError("min_measure", min_measure, "a measure in [0, 1)")
    rng = _rng(seed)
    reach = p.L + p.l
    lo = np.array([-reach, -reach, -reach])
    hi = np.array([reach, reach, -min(1e-3, 0.01 * reach)])
    out: list[Array] = []
    count = drawn = 0
    best_margin = best_measure = -np.inf
    while count < count_wanted:
        if drawn >= _MIN_DRAWS and count < MIN_ACCEPTANCE * drawn:
            _give_up(p, drawn, count, mg, mm, best_margin, best_measure)
        size = max(4 * (count_wanted - count), 64)
        if count < 0.01 * drawn:  # a thin region: grow the batches
            size = max(size, drawn)
        size = min(size, _BATCH)
        cand = rng.uniform(lo, hi, size=(size, 3))
        drawn += size
        cand = cand[is_reachable(cand, p)]
        if len(cand):
            q = inverse_kinematics(cand, p)
            m = singularity_measures(q, p, x=cand)
            measure = np.minimum(m.serial.min(axis=1), m.parallel)
            depth = -_margins(cand, p).max(axis=1)
            good = measure > mm
            best_measure = max(best_measure, float(measure.max()))
            if good.any():
                best_margin = max(best_margin, float(depth[good].max()))
            cand = cand[good & (depth >= mg)]
        out.append(cand)
        count += len(cand)
    return np.concatenate(out)[:count_wanted] if count_wanted else np.zeros((0, 3))


def _give_up(
    params: DeltaParameters,
    drawn: int,
    count: int,
    margin: float,
    min_measure: float,
    best_margin: float,
    best: float,
) -> None:
    head = f"{count} of {drawn} candidates passed (fewer than {MIN_ACCEPTANCE:g})"
    if best == -np.inf:
        raise InvalidParameterError(
            "params",
            (params.q_min, params.q_max),
            f"{head}: none was reachable with the arms in their range [q_min, q_max] = "
            f"[{params.q_min:.6g}, {params.q_max:.6g}] rad; widen it",
        )
    if best <= min_measure:
        raise InvalidParameterError(
            "min_measure",
            min_measure,
            f"{head}: the largest singularity measure of the reachable candidates was "
            f"{best:.3g}; ask for less",
        )
    if best_margin < margin:
        raise InvalidParameterError(
            "margin",
            margin,
            f"{head}: the largest reachability margin of the reachable candidates with "
            f"measures > {min_measure:g} was {best_margin:.3g}; ask for less",
        )
    raise InvalidParameterError(
        "margin",
        margin,
        f"{head}: points with margin >= {margin:g} and measures > {min_measure:g} exist but "
        f"are too rare to sample; lower margin or min_measure",
    )
