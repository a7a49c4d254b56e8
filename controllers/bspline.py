"""The B-spline basis functions of the paper's network (Eq. 15), dense and as polynomial
pieces for the controller's per-step path."""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from delta_pin.errors import ControllerConfigError, InvalidInputError

from .base import Array, integer

__all__ = ["clamped_knot_vector", "bspline_basis", "check_knots", "check_order", "pieces"]


def check_knots(knots: Any) -> Array:
    """The control points as a read-only array, or ControllerConfigError naming them."""
    valid = "a 1-D sequence of at least 2 finite, strictly increasing control points"
    if isinstance(knots, (str, bytes)):
        raise ControllerConfigError("knots", knots, valid)
    try:
        lam = np.array(knots, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise ControllerConfigError("knots", knots, valid) from exc
    if lam.ndim != 1 or lam.size < 2:
        raise ControllerConfigError("knots", knots, valid)
    if not np.isfinite(lam).all():
        raise ControllerConfigError("knots", knots, valid)
    if not (np.diff(lam) > 0.0).all():
        raise ControllerConfigError("knots", knots, valid + " (they are not strictly increasing)")
    lam.setflags(write=False)
    return lam


def check_order(order: Any) -> int:
    """The order K (1 to 4) as an int, or ControllerConfigError naming it."""
    k = integer("order", order, 1, 4, "an integer from 1 to 4 (paper, Eq. 15)")
    return k


def clamped_knot_vector(knots: ArrayLike, order: int) -> Array:
    """The control points with each end repeated ``order - 1`` more times (de Boor's clamped
    knot vector): its n + K - 2 basis functions of order K sum to one on the whole range
    [lambda_0, lambda_{n-1}] (Table III's 11 points give 10 + K of them).

    Args:
        knots: strictly increasing control points lambda_j (network units).
        order: K, 1 to 4.

    Returns:
        The knot vector, length n + 2 (K - 1): the ``t`` of
        ``scipy.interpolate.BSpline(t, c, k=K - 1)``.
    """
    lam = check_knots(knots)
    k = check_order(order)
    return np.concatenate([np.full(k - 1, lam[0]), lam, np.full(k - 1, lam[-1])])


def bspline_basis(x: ArrayLike, knots: ArrayLike, order: int) -> Array:
    """All B-spline basis functions of order K (degree K - 1) at x, by the Cox-de Boor
    recursion over :func:`clamped_knot_vector` (Eq. 15; terms with a zero denominator are 0)::

        a_1^j(x) = 1 on the j-th knot interval, 0 elsewhere;
        a_K^j(x) = (x - lambda_{j-K}) / (lambda_{j-1} - lambda_{j-K}) a_{K-1}^{j-1}(x)
                 + (lambda_j - x) / (lambda_j - lambda_{j-K+1}) a_{K-1}^j(x).

    The intervals are half-open, [lambda_j, lambda_{j+1}), except the last, which is
    closed: the functions are >= 0 and sum to one on [lambda_0, lambda_{n-1}]. An input
    outside the control points is clamped to the nearest end one.

    Args:
        x: the input(s) in the knots' units: a scalar or a 1-D array (one per joint).
        knots: the n strictly increasing control points lambda_j.
        order: K, 1 to 4.

    Returns:
        Shape (len(x), n + K - 2), row i the basis vector of input i ((n + K - 2,) for a
        scalar x).

    Raises:
        ControllerConfigError: bad knots or order.
        InvalidInputError: x holds NaN or inf, or has more than one dimension.
    """
    t = clamped_knot_vector(knots, order)
    k = check_order(order)
    xa = np.asarray(x, dtype=np.float64)
    if xa.ndim > 1:
        raise InvalidInputError("x", x, "a scalar or a 1-D array")
    if not np.isfinite(xa).all():
        raise InvalidInputError("x", x, "must be finite")
    u = np.clip(np.atleast_1d(xa), t[0], t[-1])[:, None]
    # Order 1: indicator of [t_i, t_{i+1}) (empty for the repeated end knots) ...
    b = ((t[:-1] <= u) & (u < t[1:])).astype(np.float64)
    # ... and the last non-empty interval closed on the right.
    last = int(np.flatnonzero(np.diff(t) > 0.0)[-1])
    b[u[:, 0] == t[-1], last] = 1.0
    for kk in range(2, k + 1):
        # Function i of order kk has support [t_i, t_{i+kk}].
        d_left = t[kk - 1 : -1] - t[:-kk]
        d_right = t[kk:] - t[1 : len(t) - kk + 1]
        inv_left = np.divide(1.0, d_left, out=np.zeros_like(d_left), where=d_left > 0.0)
        inv_right = np.divide(1.0, d_right, out=np.zeros_like(d_right), where=d_right > 0.0)
        b = (u - t[:-kk]) * inv_left * b[:, :-1] + (t[kk:] - u) * inv_right * b[:, 1:]
    return b[0] if xa.ndim == 0 else b


#: :func:`pieces` already computed, by (control points' bytes, order): a sweep builds one
#: network per case, most on the same knots (at most this many kept).
_PIECES: dict[tuple[bytes, int], tuple[Array, Array, Array, NDArray[np.intp]]] = {}
_PIECES_KEPT = 64


def pieces(lam: Array, order: int) -> tuple[Array, Array, Array, NDArray[np.intp]]:
    """The basis as polynomial pieces, for :meth:`~controllers.bsnn.BSNN.learn` (read-only
    arrays, computed once per control points and order: :func:`_pieces`)."""
    key = (np.asarray(lam, dtype=np.float64).tobytes(), int(order))
    out = _PIECES.get(key)
    if out is None:
        out = _pieces(lam, order)
        for a in out:
            a.setflags(write=False)
        if len(_PIECES) >= _PIECES_KEPT:
            _PIECES.pop(next(iter(_PIECES)))
        _PIECES[key] = out
    return out


def _pieces(lam: Array, order: int) -> tuple[Array, Array, Array, NDArray[np.intp]]:
    """The basis as polynomial pieces.

    Piece p = ``searchsorted(lambda, x, "right")``: 1, ..., n - 1 the knot intervals, 0 and
    n the clamped ends (constant). On piece p, with xi = (x - start[p]) inv_h[p], the
    non-zero functions are ``active[p, r]``, r < K, of value sum_d coef[p, d, r] xi^d,
    interpolated from :func:`bspline_basis` at K Chebyshev points (exact: degree K - 1).

    Returns:
        start (n + 1,), inv_h (n + 1,), coef (n + 1, K, K), active (n + 1, K) int.
    """
    n = lam.size
    k = order
    nodes = 0.5 - 0.5 * np.cos(np.pi * (np.arange(k) + 0.5) / k)
    vander = nodes[:, None] ** np.arange(k)[None, :]
    h = np.diff(lam)
    start = np.zeros(n + 1)
    inv_h = np.zeros(n + 1)
    start[1:n] = lam[:-1]
    inv_h[1:n] = 1.0 / h
    coef = np.zeros((n + 1, k, k))
    active = np.empty((n + 1, k), dtype=np.intp)
    for s in range(n - 1):
        values = bspline_basis(lam[s] + h[s] * nodes, lam, k)[:, s : s + k]
        coef[s + 1] = np.linalg.solve(vander, values)
        active[s + 1] = np.arange(s, s + k)
    coef[0, 0] = bspline_basis(lam[0], lam, k)[:k]
    active[0] = active[1]
    coef[n, 0] = bspline_basis(lam[-1], lam, k)[n - 2 :]
    active[n] = active[n - 1]
    return start, inv_h, coef, active
