"""A controller written in numpy runs a batch at once (``run_with``): a user's PD on arrays
of shape (N, 3) gives the built-in PD's result, on both plants, to the last bit."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

import controllers
from delta_pin.batch.engine import run_batch, run_with
from delta_pin.errors import InvalidParameterError
from delta_pin.sim.config import RunConfig

pytest.importorskip("numba")


class NumpyPD:
    """The user's PD, all robots at once: Kp (q_d - q) + Kd (dq_d - dq) per row."""

    name = "my-pd"

    def __init__(self, kp: Any, kd: Any) -> None:
        self.kp, self.kd = np.asarray(kp, float), np.asarray(kd, float)

    def reset(self, n: int) -> None:
        self.calls = 0

    def step(self, t: float, q: Any, dq: Any, q_d: Any, dq_d: Any, ddq_d: Any) -> Any:
        self.calls += 1
        return self.kp * (q_d - q) + self.kd * (dq_d - dq)


#: Payloads [kg] and torque limits [N m]: the first three one robot per thread, all ten by
#: blocks on the lanes (delta_pin.batch.lockstep) on the full plant.
PAYLOADS = ((0.5, None), (1.5, 6.0), (1.0, None), (0.2, 3.0), (0.8, None), (1.2, None),
            (0.3, 4.0), (0.6, None), (1.4, None), (0.9, 5.0))  # fmt: skip


@pytest.mark.parametrize("n", [3, 10])
@pytest.mark.parametrize("plant", ["full", "simplified"])
def test_a_numpy_pd_gives_the_built_in_pd_s_result(plant: str, n: int) -> None:
    configs = [
        RunConfig(plant=plant, controller="pd", scenario=2, payload_schedule="always",
                  payload_mass_kg=m, torque_limit_Nm=lim, duration_s=0.5)
        for m, lim in PAYLOADS[:n]
    ]  # fmt: skip
    pd = controllers.make_controller("pd")
    mine = NumpyPD(pd.kp, pd.kd)
    got = run_with(mine, configs)
    ref = run_batch(configs)
    assert mine.calls == len(ref[0].result)
    for g, r in zip(got, ref, strict=True):
        assert g.error is None and r.error is None
        for name in ("q", "dq", "tau", "x"):
            assert (getattr(g.result, name) == getattr(r.result, name)).all(), name
        assert g.result.controller == "my-pd"


def test_a_diverging_robot_stops_and_the_others_go_on() -> None:
    configs = [
        RunConfig(plant="full", controller="pd", duration_s=0.3),
        RunConfig(plant="full", controller="pd", max_error_rad=1e-4, duration_s=0.3),
    ]
    pd = controllers.make_controller("pd")
    good, bad = run_with(NumpyPD(pd.kp, pd.kd), configs)
    ref = run_batch(configs)
    assert good.error is None and bad.error is not None
    assert bad.error.time == ref[1].error.time and len(bad.result) == len(ref[1].result)


def test_what_it_cannot_run_is_refused() -> None:
    pd = NumpyPD(1045.0, 63.0)
    with pytest.raises(InvalidParameterError, match="encoder"):
        run_with(pd, [RunConfig(plant="full", encoder_bits=12, duration_s=0.1)])
    with pytest.raises(InvalidParameterError, match="grid"):
        run_with(
            pd, [RunConfig(plant="full", duration_s=0.1), RunConfig(plant="full", duration_s=0.2)]
        )
    with pytest.raises(InvalidParameterError, match="controller"):
        run_with(object(), [RunConfig(plant="full", duration_s=0.1)])  # type: ignore[arg-type]

    class Wrong(NumpyPD):
        def step(self, *a: Any) -> Any:
            return np.zeros(3)

    with pytest.raises(InvalidParameterError, match="shape"):
        run_with(Wrong(1.0, 1.0), [RunConfig(plant="full", duration_s=0.1)] * 2)
