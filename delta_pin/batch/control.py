"""The built-in controllers of :mod:`controllers` as compiled leaves for the batch engine:
PD (Eq. 13 with sigma_hat = 0), PID and PD + BSNN (Eqs. 13-16), one robot per call, plain
arrays in and out (the model-based ones, PD + gravity and computed torque, are in
:mod:`.model_based`). The parameters of all five are read off the controller objects
(:func:`controller_arrays`), never retyped. The functions below are written in the subset
of Python that numba compiles (the batch loop compiles them with its own kernels); as plain
Python they are the twins the compiled builds equal, and the objects' own ``step`` is the
reference both equal to the last bit (tests/batch/test_control.py).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..errors import InvalidParameterError
from ..typing import Array

__all__ = [
    "PD",
    "PID",
    "PD_BSNN",
    "PD_GRAVITY",
    "COMPUTED_TORQUE",
    "KINDS",
    "ControllerArrays",
    "controller_arrays",
    "pd_torque",
    "pid_torque",
    "pdbsnn_torque",
    "HELPERS",
]

#: The kinds of built-in controller a batch runs compiled (their ``name``, as in
#: ``controllers.CONTROLLER_NAMES``), as the integer codes of the kernels.
PD, PID, PD_BSNN, PD_GRAVITY, COMPUTED_TORQUE = 0, 1, 2, 3, 4
KINDS: dict[str, int] = {
    "pd": PD,
    "pid": PID,
    "pd-bsnn": PD_BSNN,
    "pd-gravity": PD_GRAVITY,
    "computed-torque": COMPUTED_TORQUE,
}


@dataclass(frozen=True)
class ControllerArrays:
    """One controller as arrays (float64 unless said).

    Attributes:
        kind: :data:`PD`, :data:`PID`, :data:`PD_BSNN`, :data:`PD_GRAVITY` or
            :data:`COMPUTED_TORQUE`.
        gains: shape (6, 3): Kp [N m/rad], Kd [N m s/rad] (computed torque: [1/s^2],
            [1/s]), then per kind: PID: Ki dt [N m/rad], the integral limit [N m] (inf:
            none), unused, unused; PD + BSNN: the input scale [1/rad], k_e [N m/rad]
            (training on the error), gamma (row 4, all three), 1.0 when training on the
            error else 0.0 (row 5); the model-based ones: the model's code
            (:data:`~delta_pin.batch.model_based.MODEL_PAPER` or ``MODEL_FULL``, row 2).
        state: the state a run starts from (the controller's after ``reset()``: zeros),
            shape (3, n): PID: the integral [N m] (n = 1); PD + BSNN: the weights [N m]
            (n = n_basis); PD: n = 1, unused.
        knots, start, inv_h: the BSNN's control points and, per piece, its start and the
            inverse of its width (network units); empty for the others.
        coef: per piece and active function, the polynomial coefficients, highest degree
            first, shape (n_pieces, K, K); active: their basis indices (int64, (n_pieces, K)).
        model: the model-based ones' model with the payload it assumes
            (:func:`~delta_pin.batch.model_based.model_array`), shape (MODEL_SIZE,);
            empty for the others.
    """

    kind: int
    gains: Array
    state: Array
    knots: Array
    start: Array
    inv_h: Array
    coef: Array
    active: Any
    model: Array = field(default_factory=lambda: np.zeros(0))


def controller_arrays(controller: Any) -> ControllerArrays:
    """The arrays of a built-in controller object (``controllers.PD``, ``PID``, ``PDBSNN``,
    ``PDGravity`` or ``ComputedTorque``, the last two on a ``PaperModel`` or a
    ``FullModel``), read off the object. Raises :class:`InvalidParameterError` for another
    controller or model (the batch runs it on the single-case path)."""
    from controllers.bspline import pieces

    name = getattr(controller, "name", None)
    if name not in KINDS or type(controller).__module__.split(".")[0] != "controllers":
        raise InvalidParameterError(
            "controller", controller, f"a built-in controller of kind {sorted(KINDS)}"
        )
    gains = np.zeros((6, 3))
    gains[0], gains[1] = controller.kp, controller.kd
    empty, no_int = np.zeros(0), np.zeros((0, 0), dtype=np.int64)
    state = np.zeros((3, 1))
    knots = start = inv_h = empty
    coef = np.zeros((0, 0, 0))
    active: Any = no_int
    model = empty
    if name in ("pd-gravity", "computed-torque"):
        from .model_based import model_array

        code, model = model_array(controller)
        gains[2] = float(code)
    elif name == "pid":
        gains[2] = controller.ki * controller.dt  # as the controller's own _ki_dt
        limit = controller.integral_limit
        gains[3] = np.inf if limit is None else limit
        state = np.zeros((3, 1))  # reset(): the run starts from it
    elif name == "pd-bsnn":
        net = controller.network
        gains[2], gains[3] = controller.input_scale, controller.error_gain
        gains[4] = net.gamma
        gains[5] = 1.0 if controller.training == "error" else 0.0
        state = np.zeros((3, net.n_basis))  # reset(): the run starts from it
        knots = np.array(net.knots, dtype=np.float64)
        st, ih, cf, act = pieces(net.knots, net.order)
        # copies: the shared tables are read-only, and numba types a read-only array apart
        # (every PD + BSNN case would compile a run_loop of its own)
        start, inv_h = np.array(st, dtype=np.float64), np.array(ih, dtype=np.float64)
        coef = np.ascontiguousarray(np.asarray(cf, dtype=np.float64)[:, ::-1, :].transpose(0, 2, 1))
        active = np.array(act, dtype=np.int64)
    state = np.array(state, dtype=np.float64)
    return ControllerArrays(KINDS[name], gains, state, knots, start, inv_h, coef, active, model)


def pd_torque(e: Array, de: Array, gains: Array, out: Array, terms: Array) -> None:
    """out = Kp e + Kd de [N m] (Eq. 13 without compensation); e, de: (3,) [rad], [rad/s];
    terms[0] the feedback (the same)."""
    for i in range(3):
        out[i] = gains[0, i] * e[i] + gains[1, i] * de[i]
        terms[0, i] = out[i]


def pid_torque(e: Array, de: Array, gains: Array, state: Array, out: Array, terms: Array) -> bool:
    """out = Kp e + Kd de + I [N m] after I += Ki dt e and the clamp to +-limit (``state``
    [:, 0] is I, updated in place); terms[0] the feedback, terms[1] I. Returns False,
    leaving I as it was, when I would not be finite (the controller's own check)."""
    new = (
        state[0, 0] + gains[2, 0] * e[0],
        state[1, 0] + gains[2, 1] * e[1],
        state[2, 0] + gains[2, 2] * e[2],
    )
    if not math.isfinite(new[0] + new[1] + new[2]):
        return False
    for i in range(3):
        v = min(max(new[i], -gains[3, i]), gains[3, i])
        state[i, 0] = v
        fb = gains[0, i] * e[i] + gains[1, i] * de[i]
        terms[0, i], terms[1, i] = fb, v
        out[i] = fb + v
    return True


def _basis(coef: Array, p: int, r: int, k: int, xi: float) -> float:
    """The active basis function r of piece p at its local coordinate xi (Horner)."""
    v = 0.0
    for d in range(k):
        v = v * xi + coef[p, r, d]
    return v


def _bisect_right(a: np.ndarray, x: float) -> int:
    """How many entries of the ascending ``a`` are <= x: ``np.searchsorted(a, x, "right")``,
    a NaN x counting them all (numpy sorts NaN last), without the string handling numba
    compiles for the ``side`` argument."""
    lo, hi = 0, a.shape[0]
    while lo < hi:
        mid = (lo + hi) // 2
        if x < a[mid]:
            hi = mid
        else:
            lo = mid + 1
    return lo


def pdbsnn_torque(
    e: Array,
    de: Array,
    gains: Array,
    w: Array,
    knots: Array,
    start: Array,
    inv_h: Array,
    coef: Array,
    active: Any,
    out: Array,
    terms: Array,
) -> bool:
    """out = Kp e + Kd de + sigma_hat [N m] with the a-priori output sigma_hat = a(x)^T w
    (Eq. 14, x = input_scale e), then one normalised LMS step of the weights ``w`` (3,
    n_basis) in place (Eq. 16, sigma_tilde = k_e e or the PD torque); terms[0] the feedback,
    terms[1] sigma_hat. Returns False, touching nothing, when the PD torque is not finite."""
    fb = (
        gains[0, 0] * e[0] + gains[1, 0] * de[0],
        gains[0, 1] * e[1] + gains[1, 1] * de[1],
        gains[0, 2] * e[2] + gains[1, 2] * de[2],
    )
    if not math.isfinite(fb[0] + fb[1] + fb[2]):
        return False
    k = coef.shape[1]
    gamma = gains[4, 0]
    for j in range(3):
        target = gains[3, j] * e[j] if gains[5, 0] == 1.0 else fb[j]
        x = gains[2, j] * e[j]
        p = _bisect_right(knots, x)
        xi = (x - start[p]) * inv_h[p]
        s = 0.0
        norm2 = 0.0
        for r in range(k):  # a_r(x) by Horner, twice (before and after s): no array
            a = _basis(coef, p, r, k, xi)
            s += a * w[j, active[p, r]]
            norm2 += a * a
        step = gamma * target / norm2
        for r in range(k):
            w[j, active[p, r]] += step * _basis(coef, p, r, k, xi)
        terms[0, j], terms[1, j] = fb[j], s
        out[j] = fb[j] + s
    return True


#: The functions the batch loop compiles (in this order: each may call the ones before).
HELPERS: tuple[str, ...] = ("pd_torque", "pid_torque", "_basis", "_bisect_right", "pdbsnn_torque")
