"""PD with B-spline neural network compensation: the paper's controller (Section III).

    tau = Kp e + Kd de + sigma_hat                                    (Eq. 13)
    sigma_hat = a(x)^T w                                              (Eq. 14)
    a(x): the B-spline basis functions of order K at the input x      (Eq. 15)
    Delta w = gamma sigma_tilde a / ||a||^2                           (Eq. 16)

with e = q_d - q [rad], one network per joint and x the normalised error. What the paper
leaves open (the input normalisation, the training signal sigma_tilde, the order K) is an
argument of :class:`PDBSNN`; docs/controllers.md argues the defaults.
The basis functions (Eq. 15) are in :mod:`controllers.bspline`; :class:`BSNN` holds the
equations with dense basis vectors and :meth:`BSNN.learn`, the per-step fast path.
"""

from __future__ import annotations

import math
from bisect import bisect_right
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from delta_pin.errors import ControllerConfigError, InvalidInputError

from .base import (
    N_JOINTS,
    Array,
    Controller,
    gain_vector,
    integer,
    raise_not_finite,
    real_number,
)
from .bspline import bspline_basis, check_knots, check_order, clamped_knot_vector, pieces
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
#: Default order K of the basis functions: quadratic.
ORDER_DEFAULT = 3
#: Default input normalisation [1/rad]: the knots' +-1.5 cover e = +-15 mrad.
INPUT_SCALE_DEFAULT = 100.0
#: Default k_e [N m/rad] of the "error" training rule.
ERROR_GAIN_DEFAULT = 3.0
#: The two readings of the training signal sigma_tilde of Eq. 16.
TRAINING_RULES = ("error", "feedback")


# --------------------------------------------------------------------------------------
# The network (Eqs. 14 and 16)


class BSNN:
    """One B-spline network per joint (Eqs. 14-16): network i maps its input x_i (clamped
    to the control points) to sigma_hat_i = a(x_i)^T w_i; the weights w (in the output's
    unit, [N m] in the controller) are zero at construction and after :meth:`reset`.

    Args:
        knots: the control points lambda_j (network units), strictly increasing, at
            least 2. Default Table III: -1.5, -1.2, ..., 1.5.
        order: K, 1 to 4 (Eq. 15). Default :data:`ORDER_DEFAULT` = 3.
        gamma: learning rate of Eq. 16, in (0, 2) (where the normalised LMS step shrinks
            the error, by ``|1 - gamma|``). Default Table III: 0.53.
        n_networks: number of independent networks (joints). Default 3.

    Attributes:
        knots, order, gamma, n_networks: as given; n_basis = len(knots) + order - 2.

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
        self.knots: Array = check_knots(knots)
        self.order: int = check_order(order)
        self.gamma: float = real_number(
            "gamma", gamma, low=0.0, high=2.0, low_open=True, high_open=True
        )
        self.n_networks: int = integer("n_networks", n_networks, 1, None, "a positive integer")
        self.n_basis: int = self.knots.size + self.order - 2
        # Tables of the fast path, as Python floats.
        start, inv_h, coef, active = pieces(self.knots, self.order)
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
        sigma: Array = np.einsum("ij,ij->i", self.basis(x), self.weights)  # numpy's einsum is Any
        return sigma

    def update(self, a: ArrayLike, target_error: ArrayLike) -> None:
        """The normalised LMS step of Eq. 16: w_i += gamma sigma_tilde_i a_i / ||a_i||^2.

        sigma_tilde = target - output (the sign that descends the squared error; the
        paper's text swaps sigma and sigma_hat). The output at the same input then moves
        by gamma sigma_tilde. A row with ||a_i|| = 0 is left unchanged (a basis vector
        never has it: its entries sum to one).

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
        """``s = output(x); update(basis(x), target_error); return s`` (Eq. 14, then Eq. 16),
        touching only the K active functions, on Python floats.

        Args:
            x: network inputs, shape (n_networks,) (clamped, not validated).
            target_error: sigma_tilde, shape (n_networks,).

        Returns:
            sigma_hat before the update, shape (n_networks,).
        """
        return np.array(self.learn_floats(x.tolist(), target_error.tolist()))

    def learn_floats(self, x: list[float], target_error: list[float]) -> list[float]:
        """:meth:`learn` on lists of Python floats (the controller's per-step path)."""
        if self.order == 3:
            return self._learn_quadratic(x, target_error)
        return self._learn_any(x, target_error)

    def _learn_any(self, x: list[float], target_error: list[float]) -> list[float]:
        """:meth:`learn` of any order, on Python floats."""
        knots, start, inv_h = self._knots_list, self._start, self._inv_h
        coefs, actives, gamma = self._coef, self._active, self.gamma
        out = []
        for xj, tj, wj in zip(x, target_error, self._w, strict=True):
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
        return out

    def _learn_quadratic(self, x: list[float], target_error: list[float]) -> list[float]:
        """:meth:`learn` for order 3 (Table III's) with its loops unrolled: the same
        operations in the same order (equal to the last bit), about 2.5 times faster."""
        knots, start, inv_h = self._knots_list, self._start, self._inv_h
        coefs, actives, gamma = self._coef, self._active, self.gamma
        out = []
        for xj, tj, wj in zip(x, target_error, self._w, strict=True):
            p = bisect_right(knots, xj)
            xi = (xj - start[p]) * inv_h[p]
            (c00, c01, c02), (c10, c11, c12), (c20, c21, c22) = coefs[p]
            a0 = (c00 * xi + c01) * xi + c02
            a1 = (c10 * xi + c11) * xi + c12
            a2 = (c20 * xi + c21) * xi + c22
            i0, i1, i2 = actives[p]
            # the loops' sums start from 0.0 (which turns a -0.0 into +0.0): so do these
            sigma_hat = 0.0 + a0 * wj[i0] + a1 * wj[i1] + a2 * wj[i2]
            step = gamma * tj / (0.0 + a0 * a0 + a1 * a1 + a2 * a2)  # >= 1/3 (unity partition)
            wj[i0] += step * a0
            wj[i1] += step * a1
            wj[i2] += step * a2
            out.append(sigma_hat)
        return out

    def __repr__(self) -> str:
        return (
            f"BSNN(knots={self.knots.tolist()}, order={self.order}, gamma={self.gamma}, "
            f"n_networks={self.n_networks})"
        )


# --------------------------------------------------------------------------------------
# The controller (Eq. 13)


def _errors(q: Any, dq: Any, q_d: Any, dq_d: Any) -> tuple[list[float], list[float]]:
    """(q_d - q, dq_d - dq) as lists of three floats, or :class:`InvalidInputError`."""
    arrays = [np.asarray(v, dtype=float) for v in (q, dq, q_d, dq_d)]
    for name, arr, value in zip(
        ("q", "dq", "q_d", "dq_d"), arrays, (q, dq, q_d, dq_d), strict=True
    ):
        if arr.shape != (N_JOINTS,):
            raise InvalidInputError(name, value, f"shape ({N_JOINTS},), got {arr.shape}")
    return (arrays[2] - arrays[0]).tolist(), (arrays[3] - arrays[1]).tolist()


class PDBSNN(Controller):
    """PD + B-spline neural network compensation, tau = Kp e + Kd de + sigma_hat (Eq. 13).

    At every :meth:`step` the torque uses the networks' output with the current weights,
    then the weights take one NLMS step (Eq. 16) at the same input; :meth:`reset` zeroes
    them. The defaults of what the paper leaves open are argued in
    docs/controllers.md ((a) to (c)).

    Args:
        kp: proportional gain [N m/rad], scalar or 3 values. Default 1045 (Table III).
        kd: derivative gain [N m s/rad], scalar or 3 values. Default 63 (Table III).
        gamma: learning rate of Eq. 16, in (0, 2). Default 0.53 (Table III).
        knots: the control points lambda_j, network units. Default Table III's 11 points
            -1.5, -1.2, ..., 1.5.
        order: K, 1 to 4 (Eq. 15). Default 3 (quadratic).
        training: sigma_tilde of Eq. 16: "error" (default, k_e e) or "feedback"
            (Kp e + Kd de, the PD torque: feedback-error learning).
        input_scale: [1/rad], > 0, scalar or 3 values: the network input is
            x = clip(input_scale e, knots[0], knots[-1]). Default 100.
        error_gain: k_e [N m/rad] of the "error" rule, >= 0, scalar or 3 values. Default
            :data:`ERROR_GAIN_DEFAULT` = 3; only with training="error".

    ``terms`` = {"feedback": Kp e + Kd de, "compensation": sigma_hat} (the paper's Fig. 7
    plots the compensation).

    Raises:
        ControllerConfigError: an invalid argument (naming it); error_gain with
            training="feedback".
        InvalidInputError: from :meth:`step`, a state with NaN or inf (raised before the
            weights are touched).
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
        """tau = Kp e + Kd de + sigma_hat [N m] (Eq. 13) with the a-priori output, then one
        update (Eq. 16) at the same input."""
        # on Python floats: numpy's cost per call exceeds three joints' arithmetic (the same
        # IEEE operations as the array expressions, so the same bits)
        try:
            e = [a - b for a, b in zip(q_d.tolist(), q.tolist(), strict=True)]
            de = [a - b for a, b in zip(dq_d.tolist(), dq.tolist(), strict=True)]
        except (AttributeError, TypeError, ValueError):  # not arrays of three floats
            e, de = _errors(q, dq, q_d, dq_d)
        kp, kd = self.kp.tolist(), self.kd.tolist()
        fb = [kp[i] * e[i] + kd[i] * de[i] for i in range(3)]
        if not math.isfinite(fb[0] + fb[1] + fb[2]):  # keep NaN and inf out of the weights
            raise_not_finite(("q", "dq", "q_d", "dq_d"), (q, dq, q_d, dq_d))
        if self._use_error:
            ke = self.error_gain.tolist()
            target = [ke[0] * e[0], ke[1] * e[1], ke[2] * e[2]]
        else:
            target = fb
        sc = self.input_scale.tolist()
        sigma = self.network.learn_floats([sc[0] * e[0], sc[1] * e[1], sc[2] * e[2]], target)
        self._terms = {"feedback": np.array(fb), "compensation": np.array(sigma)}
        return np.array([fb[0] + sigma[0], fb[1] + sigma[1], fb[2] + sigma[2]])

    def _describe(self) -> str:
        return (
            f"kp={self.kp.tolist()}, kd={self.kd.tolist()}, gamma={self.gamma}, "
            f"order={self.order}, training={self.training!r}, "
            f"input_scale={self.input_scale.tolist()}, error_gain={self.error_gain.tolist()}, "
            f"n_knots={self.knots.size}"
        )
