"""PD with B-spline neural network compensation: the paper's controller (Section III).

    tau = Kp e + Kd de + sigma_hat                                    (Eq. 13)
    sigma_hat = a(x)^T w                                              (Eq. 14)
    a(x): the B-spline basis functions of order K at the input x      (Eq. 15)
    Delta w = gamma sigma_tilde a / ||a||^2                           (Eq. 16)

with e = q_d - q [rad], one network per joint, and x the normalised error.
The paper leaves three things open; each is an argument of :class:`PDBSNN`,
and its docstring argues the defaults:

(a) the network input: x = clip(input_scale * e, lambda_0, lambda_{n-1});
(b) the training signal sigma_tilde of Eq. 16: "error" or "feedback";
(c) the order K of the basis functions, 1 to 4.

:func:`bspline_basis` and :class:`BSNN` are the equations themselves
(dense basis vectors, usable for plots and tests); :meth:`BSNN.learn` is the
per-step fast path the controller uses.
"""

from __future__ import annotations

import math
import operator
from bisect import bisect_right
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from delta_pin.errors import ControllerConfigError, InvalidInputError

from .base import N_JOINTS, Array, Controller, gain_vector, raise_not_finite, real_number
from .pd import KD_PAPER, KP_PAPER

__all__ = [
    "KNOTS_PAPER",
    "GAMMA_PAPER",
    "ORDER_DEFAULT",
    "INPUT_SCALE_DEFAULT",
    "TRAINING_RULES",
    "clamped_knot_vector",
    "bspline_basis",
    "BSNN",
    "PDBSNN",
]

#: The 11 control points lambda_j of Table III: -1.5, -1.2, ..., 1.2, 1.5 (network units).
KNOTS_PAPER: Array = np.linspace(-1.5, 1.5, 11)
KNOTS_PAPER.setflags(write=False)
#: The learning rate gamma of Table III (Eq. 16).
GAMMA_PAPER = 0.53
#: Default order K of the basis functions: quadratic (see :class:`PDBSNN`).
ORDER_DEFAULT = 3
#: Default input normalisation [1/rad]: +-1.5 <-> +-15 mrad (see :class:`PDBSNN`).
INPUT_SCALE_DEFAULT = 100.0
#: Default k_e [N m/rad] of the "error" training rule (see PDBSNN, (b)).
ERROR_GAIN_DEFAULT = 3.0
#: The two readings of the training signal sigma_tilde of Eq. 16.
TRAINING_RULES = ("error", "feedback")


# --------------------------------------------------------------------------------------
# Basis functions (Eq. 15)


def _check_knots(knots: Any) -> Array:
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


def _check_order(order: Any) -> int:
    valid = "an integer from 1 to 4 (paper, Eq. 15)"
    if isinstance(order, (bool, np.bool_)):
        raise ControllerConfigError("order", order, valid)
    try:
        k = operator.index(order)
    except TypeError as exc:
        raise ControllerConfigError("order", order, valid) from exc
    if not 1 <= k <= 4:
        raise ControllerConfigError("order", order, valid)
    return k


def clamped_knot_vector(knots: ArrayLike, order: int) -> Array:
    """The paper's control points with each end repeated ``order - 1`` more times.

    On the plain control points lambda_0 < ... < lambda_{n-1}, the B-splines of
    order K sum to one only on [lambda_{K-1}, lambda_{n-K}]; repeating each end
    point K - 1 times (the "clamped" or "open uniform" knot vector of de Boor)
    gives n + K - 2 basis functions that sum to one on the whole range
    [lambda_0, lambda_{n-1}]. The 11 control points of Table III give 10 + K
    functions: 10 boxes (K = 1), 11 hats centred on the control points (K = 2),
    12 quadratics (K = 3), 13 cubics (K = 4).

    Args:
        knots: strictly increasing control points lambda_j (network units).
        order: K, 1 to 4.

    Returns:
        The extended knot vector, length n + 2 (K - 1); this is the ``t`` of
        ``scipy.interpolate.BSpline(t, c, k=K - 1)``.
    """
    lam = _check_knots(knots)
    k = _check_order(order)
    return np.concatenate([np.full(k - 1, lam[0]), lam, np.full(k - 1, lam[-1])])


def bspline_basis(x: ArrayLike, knots: ArrayLike, order: int) -> Array:
    """All B-spline basis functions of order K at x, by the Cox-de Boor recursion (Eq. 15).

    a_1^j(x) = 1 on the j-th knot interval, 0 elsewhere; and for K > 1

        a_K^j(x) = (x - lambda_{j-K}) / (lambda_{j-1} - lambda_{j-K}) a_{K-1}^{j-1}(x)
                 + (lambda_j - x) / (lambda_j - lambda_{j-K+1}) a_{K-1}^j(x),

    over the clamped knot vector of :func:`clamped_knot_vector` (terms with a zero
    denominator, from the repeated end knots, are zero). Order K means degree
    K - 1: K = 1 piecewise constant, K = 2 linear "hats", K = 3 quadratic,
    K = 4 cubic; at any x at most K functions are non-zero.

    Conventions:
        * the intervals are half-open, [lambda_j, lambda_{j+1}), except the last,
          which is closed, so the functions are non-negative and sum to one at
          every x in [lambda_0, lambda_{n-1}], the end points included;
        * an input outside the control points is CLAMPED to the nearest end one
          (the network saturates: its output stays that of the end point).

    Args:
        x: the network input(s), in the units of the knots (for the controller,
            input_scale * e): a scalar or a 1-D array (one value per joint).
        knots: the n strictly increasing control points lambda_j.
        order: K, 1 to 4.

    Returns:
        Shape (len(x), n + K - 2) (or (n + K - 2,) for a scalar x): row i holds
        the basis vector a of input i.

    Raises:
        ControllerConfigError: bad knots or order.
        InvalidInputError: x holds NaN or inf, or has more than one dimension.
    """
    t = clamped_knot_vector(knots, order)
    k = _check_order(order)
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


def _pieces(lam: Array, order: int) -> tuple[Array, Array, Array, NDArray[np.intp]]:
    """The basis as polynomial pieces, for the fast path of :meth:`BSNN.learn`.

    Piece p = 1, ..., n - 1 is the knot interval [lambda_{p-1}, lambda_p]; piece
    0 is x < lambda_0 and piece n is x >= lambda_{n-1}, where the clamped basis is
    constant (that of the end point). So ``p = searchsorted(lambda, x, "right")``
    finds the piece of x, clamping included, and on piece p, with the local
    coordinate xi = (x - start[p]) * inv_h[p] (in [0, 1), or 0 on the end pieces),
    the only non-zero functions are ``active[p, r]``, r = 0, ..., K - 1, with
    values sum_d coef[p, d, r] xi^d.

    The coefficients are obtained once by interpolating :func:`bspline_basis` at
    K Chebyshev points of each interval: exact up to rounding, since the
    functions are polynomials of degree K - 1 there (tests compare both).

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


# --------------------------------------------------------------------------------------
# The network (Eqs. 14 and 16)


class BSNN:
    """One B-spline neural network per joint, evaluated together (Eqs. 14-16).

    Network i maps its scalar input x_i (clamped to the control points) to
    sigma_hat_i = a(x_i)^T w_i (Eq. 14), a being the :func:`bspline_basis`
    vector and w_i the network's weights, all zero at construction and after
    :meth:`reset`. The weights carry the unit of the output ([N m] in the
    controller).

    Args:
        knots: the control points lambda_j (network units), strictly increasing,
            at least 2. Default Table III: -1.5, -1.2, ..., 1.5.
        order: K, 1 to 4 (Eq. 15). Default :data:`ORDER_DEFAULT` = 3.
        gamma: learning rate of Eq. 16, in (0, 2), where the normalised LMS rule
            is stable (each update shrinks the instantaneous error by the factor
            |1 - gamma| < 1). Default Table III: 0.53.
        n_networks: number of independent networks (joints). Default 3.

    Attributes:
        knots, order, gamma, n_networks: as given (validated).
        n_basis: basis functions per network, len(knots) + order - 2.

    Raises:
        ControllerConfigError: an invalid argument (naming it).
    """

    def __init__(
        self,
        knots: ArrayLike = KNOTS_PAPER,
        order: int = ORDER_DEFAULT,
        gamma: float = GAMMA_PAPER,
        n_networks: int = N_JOINTS,
    ) -> None:
        self.knots: Array = _check_knots(knots)
        self.order: int = _check_order(order)
        self.gamma: float = real_number(
            "gamma", gamma, low=0.0, high=2.0, low_open=True, high_open=True
        )
        valid = "a positive integer"
        if isinstance(n_networks, (bool, np.bool_)):
            raise ControllerConfigError("n_networks", n_networks, valid)
        try:
            n_net = operator.index(n_networks)
        except TypeError as exc:
            raise ControllerConfigError("n_networks", n_networks, valid) from exc
        if n_net < 1:
            raise ControllerConfigError("n_networks", n_networks, valid)
        self.n_networks: int = n_net
        self.n_basis: int = self.knots.size + self.order - 2
        # Tables of the fast path, as Python floats (see learn()).
        start, inv_h, coef, active = _pieces(self.knots, self.order)
        self._knots_list: list[float] = self.knots.tolist()
        self._start: list[float] = start.tolist()
        self._inv_h: list[float] = inv_h.tolist()
        # Per piece, per active function: its coefficients, highest degree first (Horner).
        self._coef: list[list[tuple[float, ...]]] = [
            [tuple(coef[p, ::-1, r].tolist()) for r in range(self.order)]
            for p in range(coef.shape[0])
        ]
        self._active: list[list[int]] = active.tolist()
        self._w: list[list[float]] = []
        self.reset()

    # --- state ---------------------------------------------------------------------

    @property
    def weights(self) -> Array:
        """The weights w, shape (n_networks, n_basis) (a copy; assign to set them)."""
        return np.array(self._w, dtype=np.float64)

    @weights.setter
    def weights(self, value: ArrayLike) -> None:
        w = np.asarray(value, dtype=np.float64)
        if w.shape != (self.n_networks, self.n_basis) or not np.isfinite(w).all():
            raise InvalidInputError(
                "weights", value, f"finite, shape ({self.n_networks}, {self.n_basis})"
            )
        self._w = w.tolist()

    def reset(self) -> None:
        """All weights back to zero (the state at construction)."""
        self._w = [[0.0] * self.n_basis for _ in range(self.n_networks)]

    # --- the equations, with dense basis vectors -------------------------------------

    def basis(self, x: ArrayLike) -> Array:
        """The basis vectors a(x_i) (Eq. 15), shape (n_networks, n_basis); x is clamped."""
        xa = np.asarray(x, dtype=np.float64)
        if xa.shape != (self.n_networks,):
            raise InvalidInputError("x", x, f"shape ({self.n_networks},)")
        return bspline_basis(xa, self.knots, self.order)

    def output(self, x: ArrayLike) -> Array:
        """sigma_hat_i = a(x_i)^T w_i (Eq. 14), shape (n_networks,)."""
        return np.einsum("ij,ij->i", self.basis(x), self.weights)

    def update(self, a: ArrayLike, target_error: ArrayLike) -> None:
        """The normalised LMS step of Eq. 16: w_i += gamma sigma_tilde_i a_i / ||a_i||^2.

        ``target_error`` is sigma_tilde = target - output. (The paper's text
        calls sigma the actual output and sigma_hat the desired one, the reverse
        of Eq. 14; this sign is the one that descends the squared error.) After
        the update the output at the same input is output + gamma sigma_tilde,
        i.e. its distance to the target is (1 - gamma) times what it was: one
        step removes exactly the fraction gamma of the instantaneous error. A
        row with ||a_i|| = 0 is left unchanged (a basis vector of this network
        never has it: its entries sum to one, so ||a||^2 >= 1 / K).

        Args:
            a: basis vectors, shape (n_networks, n_basis), as from :meth:`basis`.
            target_error: sigma_tilde, shape (n_networks,).
        """
        av = np.asarray(a, dtype=np.float64)
        err = np.asarray(target_error, dtype=np.float64)
        if av.shape != (self.n_networks, self.n_basis) or not np.isfinite(av).all():
            raise InvalidInputError("a", a, f"finite, shape ({self.n_networks}, {self.n_basis})")
        if err.shape != (self.n_networks,) or not np.isfinite(err).all():
            raise InvalidInputError(
                "target_error", target_error, f"finite, shape ({self.n_networks},)"
            )
        norm2 = np.einsum("ij,ij->i", av, av)
        gain = np.divide(self.gamma * err, norm2, out=np.zeros_like(norm2), where=norm2 > 0.0)
        self._w = (self.weights + gain[:, None] * av).tolist()

    # --- the per-step fast path ------------------------------------------------------

    def learn(self, x: Array, target_error: Array) -> Array:
        """Output, then one update at the same input; returns the output before it.

        Same result as ``s = output(x); update(basis(x), target_error); return s``
        (the a-priori output of Eq. 14, then Eq. 16), in a few microseconds:
        only the K basis functions that are non-zero at x are evaluated (from
        their precomputed polynomial pieces, see ``_pieces``) and only their
        weights are touched. It is a loop over the networks in Python floats:
        on 3-element arrays NumPy's fixed cost per operation (about 0.5 us, for
        some 25 operations) is several times the arithmetic.

        Args:
            x: network inputs, shape (n_networks,) (clamped, not validated).
            target_error: sigma_tilde, shape (n_networks,).

        Returns:
            sigma_hat, shape (n_networks,).
        """
        knots, start, inv_h = self._knots_list, self._start, self._inv_h
        coefs, actives, gamma = self._coef, self._active, self.gamma
        out = []
        for xj, tj, wj in zip(x.tolist(), target_error.tolist(), self._w, strict=True):
            p = bisect_right(knots, xj)  # piece 0 .. n (0 and n: clamped ends)
            xi = (xj - start[p]) * inv_h[p]
            a = []
            for c in coefs[p]:
                v = 0.0
                for cd in c:
                    v = v * xi + cd
                a.append(v)
            idx = actives[p]
            sigma_hat = 0.0
            norm2 = 0.0
            for ar, i in zip(a, idx, strict=True):
                sigma_hat += ar * wj[i]
                norm2 += ar * ar
            step = gamma * tj / norm2  # norm2 >= 1 / K > 0 (partition of unity)
            for ar, i in zip(a, idx, strict=True):
                wj[i] += step * ar
            out.append(sigma_hat)
        return np.array(out)

    def __repr__(self) -> str:
        return (
            f"BSNN(knots={self.knots.tolist()}, order={self.order}, gamma={self.gamma}, "
            f"n_networks={self.n_networks})"
        )


# --------------------------------------------------------------------------------------
# The controller (Eq. 13)


class PDBSNN(Controller):
    """PD + B-spline neural network compensation, tau = Kp e + Kd de + sigma_hat (Eq. 13).

    One network per joint (:class:`BSNN`); at every call of :meth:`step` the
    torque uses the network's output with the current weights, then the weights
    take exactly one NLMS step (Eq. 16) at the same input. Nothing else is
    learnt or stored: :meth:`reset` zeroes the weights.

    Args:
        kp: proportional gain [N m/rad], scalar or 3 values. Default 1045 (Table III).
        kd: derivative gain [N m s/rad], scalar or 3 values. Default 63 (Table III).
        gamma: learning rate of Eq. 16, in (0, 2). Default 0.53 (Table III).
        knots: the control points lambda_j, in network units. Default Table III's
            11 points -1.5, -1.2, ..., 1.5 (``np.linspace(-1.5, 1.5, 11)``).
        order: K, 1 to 4. Default 3 (quadratic), see (c).
        training: what sigma_tilde is, "error" (default) or "feedback", see (b).
        input_scale: the normalisation of the input [1/rad], > 0, scalar or 3
            values. Default 100, see (a).
        error_gain: k_e [N m/rad] of the "error" rule, >= 0, scalar or 3 values.
            Default 3 (:data:`ERROR_GAIN_DEFAULT`), see (b). Only for training="error".

    (a) Input. The paper says the input is e_q and that the control points "are
    defined according to the range of possible values of the error signal",
    after "a 1-dimensional space to normalized inputs". The knots span -1.5..1.5
    while e is of order 1e-3 rad, so the input is normalised:
    x = clip(input_scale * e, lambda_0, lambda_{n-1}) (outside, the network
    saturates at its end value). With input_scale = 100 1/rad the knots cover
    e in +-15 mrad (+-0.86 deg), one knot spacing is 3 mrad (0.17 deg), and the
    PD's static error on the paper's robot (1.4 N m / 1045 = 1.3 mrad, RMSE_J
    0.06 deg in Table IV) lands at x = 0.13: every error the PD makes in the
    paper's scenarios lies inside the knots, with a margin of 4 to 10 for
    transients (start, payload changes). The scale must not be much smaller:
    if all errors fall in one cell, the network is a plain integrator (see (b))
    of gain gamma k_e / dt, and with k_e = Kp at 1 kHz (5.5e5 N m/(rad s)) the
    loop M s^3 + Kd s^2 + Kp s + Ki is unstable above M = Kd dt / gamma = 0.12
    kg m^2 (a loaded Delta reaches that). On a decoupled fake plant (M = 0.2 kg
    m^2, 1.4 N m gravity, quintic moves) input_scale = 1 gave oscillations with
    torques of 50 to 130 N m (0.01 diverged), while 10 to 1000 tracked
    stably: errors spread over several cells, so an oscillation does not
    integrate coherently. Over 30 to 1000 the RMSE stayed 11 to 80 times below
    the PD's (M = 0.08 and 0.2 kg m^2) (larger scales were somewhat better, as the learnt slope of
    sigma_hat(e) adds stiffness, at the price of saturating sooner).

    (b) Training signal. Eq. 16 needs sigma_tilde = target - output, and the
    paper never says what the target is. "error" (default): sigma_tilde =
    k_e e, the network is trained to drive the tracking error to zero, with
    k_e = error_gain mapping the error to a torque. Since the output at the same
    input moves by exactly gamma sigma_tilde per update, the weights of the
    active cells accumulate gamma k_e e at each step: a discrete integrator of e
    with gain gamma k_e per step, i.e. an integral action of gain
    Ki = gamma k_e / dt, localised by the basis functions (each error level has
    its own integrator). Its equilibrium is e = 0 with sigma_hat(0) = the load
    (gravity), which is what the paper reports (the network "cancels the effects
    produced by gravity"); it cannot learn anything that is not an integral of
    past error (its input is e, not the desired trajectory).

    The default k_e = 3 N m/rad follows from that reading. The loop of a joint of
    inertia M is then M s^3 + Kd s^2 + Kp s + Ki. With Table III's gains at 1 kHz,
    k_e = Kp (the PD's proportional torque as the target) gives Ki = 5.5e5
    N m/(rad s): a pair of poles at 94 rad/s (15 Hz) with a damping ratio of 0.03
    to 0.05 for M = 0.05 to 0.08 kg m^2, unstable above M = Kd Kp / Ki = 0.12
    kg m^2; on the Delta it rings at 16 Hz after the start and after every
    payload change. Every k_e up to about 10 is well damped (k_e = 10: damping
    ratio 0.91; 30: 0.52; 100: 0.27). Within that range the paper itself sets
    the value, since it gives neither k_e nor its control period: k_e = 3
    (Ki = 1.6e3, an integral time constant Kp / Ki of 0.66 s, no oscillating
    pole) reproduces Table IV's scenario-1 improvements on the simplified plant
    (RMSE_J 76 %, RMSE_C 70 %; the paper: 77.6 % and 71.8 %), where k_e = 10
    gives 85 % / 81 % and k_e = 1 gives 62 % / 53 %. Pass error_gain=Kp for the
    other reading.
    "feedback" (Kawato's feedback-error learning): sigma_tilde = Kp e + Kd de,
    the PD torque. With e as the input (Kawato's network sees the desired
    trajectory), the same argument gives an integral of the PD torque:
    integral gain gamma Kp / dt plus an extra stiffness gamma Kd / dt
    (3.3e4 N m/rad at 1 kHz, 32 Kp), i.e. a much stiffer PID. Both remove the
    static error; note that the rule is per step, so its speed in seconds scales
    with 1 / dt (the paper's control period is not known).

    (c) Order. Eq. 15 allows K = 1 to 4 and the text of Eq. 14 lets the basis
    vector have P = 1 to 4 active entries (in a 1-D B-spline network K entries
    are non-zero inside a knot interval), so the paper does not fix K. K = 1
    (boxes) makes sigma_hat jump when x crosses a knot: on the fake plant it
    chattered, with an RMSE 4 times the PD's. K = 2 (hats) is continuous but its
    slope (an extra stiffness dsigma_hat/de) jumps at the knots; K = 3 is the
    lowest order with a continuous slope. On the fake plant K = 3 gave the
    lowest RMSE and the smoothest torque of K = 2, 3, 4 with the "error" rule
    (all three were equal with "feedback"), and K = 4 costs one more active
    function per joint. So K = 3 (quadratic, 3 of 12 functions active per
    joint with the clamped knot vector of Table III's 11 points).

    ``terms`` = {"feedback": Kp e + Kd de, "compensation": sigma_hat} (the
    compensation is what the paper plots in Fig. 7).

    Raises:
        ControllerConfigError: an invalid argument (naming it); also error_gain
            with training="feedback", where it has no meaning.
        InvalidInputError: from :meth:`step`, a state with NaN or inf (before the
            weights are touched, so one bad sample cannot poison the network).
    """

    name = "pd-bsnn"
    term_names = ("feedback", "compensation")

    def __init__(
        self,
        kp: Any = KP_PAPER,
        kd: Any = KD_PAPER,
        gamma: float = GAMMA_PAPER,
        knots: ArrayLike = KNOTS_PAPER,
        order: int = ORDER_DEFAULT,
        training: str = "error",
        input_scale: Any = INPUT_SCALE_DEFAULT,
        error_gain: Any = None,
    ) -> None:
        self.kp: Array = gain_vector("kp", kp)
        self.kd: Array = gain_vector("kd", kd)
        self.network: BSNN = BSNN(knots=knots, order=order, gamma=gamma, n_networks=N_JOINTS)
        if not isinstance(training, str) or training not in TRAINING_RULES:
            raise ControllerConfigError(
                "training", training, f"one of {', '.join(map(repr, TRAINING_RULES))}"
            )
        self.training: str = training
        self.input_scale: Array = gain_vector("input_scale", input_scale, positive=True)
        if training == "feedback" and error_gain is not None:
            raise ControllerConfigError("error_gain", error_gain, "only used with training='error'")
        self.error_gain: Array = gain_vector(
            "error_gain", ERROR_GAIN_DEFAULT if error_gain is None else error_gain
        )
        self._use_error = training == "error"
        super().__init__()

    @property
    def gamma(self) -> float:
        """The learning rate of Eq. 16."""
        return self.network.gamma

    @property
    def knots(self) -> Array:
        """The control points lambda_j (network units)."""
        return self.network.knots

    @property
    def order(self) -> int:
        """The order K of the basis functions (Eq. 15)."""
        return self.network.order

    @property
    def weights(self) -> Array:
        """The networks' weights, shape (3, n_basis) [N m] (a copy)."""
        return self.network.weights

    def reset(self) -> None:
        """Weights back to zero (the state at construction), terms to zero."""
        super().reset()
        self.network.reset()

    def network_input(self, e: ArrayLike) -> Array:
        """The network's input x = clip(input_scale * e, knots[0], knots[-1]); e in [rad]."""
        x = self.input_scale * np.asarray(e, dtype=np.float64)
        return np.clip(x, self.knots[0], self.knots[-1])

    def step(
        self,
        t: float,
        q: Array,
        dq: Array,
        q_d: Array,
        dq_d: Array,
        ddq_d: Array,
    ) -> Array:
        """tau = Kp e + Kd de + sigma_hat [N m] (Eq. 13), then one update (Eq. 16).

        sigma_hat = a(x)^T w with the weights of the previous step (the a-priori
        output), x the normalised error; then w takes one NLMS step at the same
        x with sigma_tilde = error_gain e ("error") or Kp e + Kd de ("feedback").
        """
        e = q_d - q
        feedback = self.kp * e + self.kd * (dq_d - dq)
        if not math.isfinite(feedback.sum()):  # keep NaN and inf out of the weights
            raise_not_finite(("q", "dq", "q_d", "dq_d"), (q, dq, q_d, dq_d))
        target = self.error_gain * e if self._use_error else feedback
        sigma_hat = self.network.learn(self.input_scale * e, target)
        self._terms = {"feedback": feedback, "compensation": sigma_hat}
        return feedback + sigma_hat

    def _describe(self) -> str:
        return (
            f"kp={self.kp.tolist()}, kd={self.kd.tolist()}, gamma={self.gamma}, "
            f"order={self.order}, training={self.training!r}, "
            f"input_scale={self.input_scale.tolist()}, error_gain={self.error_gain.tolist()}, "
            f"n_knots={self.knots.size}"
        )
