"""The closed loop by blocks in lockstep (delta_pin.batch.lockstep): every robot's run the
same, to the bit, as when it runs alone on the one-robot loop, whatever the others in its
block do (end early, diverge, leave the joint range, take more plant steps a period, switch
their payload), recorded or not; and the compiled blocks are their plain-Python twin."""

from __future__ import annotations

from dataclasses import replace
from typing import Any

import numpy as np
import pytest

from delta_pin.batch import lockstep, loop
from delta_pin.batch.engine import _Cache, _load, _prepare, _run_chunk
from delta_pin.batch.lanes import LANES
from delta_pin.batch.layout import CHAINS_AT, CROSS_AT
from delta_pin.robot.parameters import DeltaParameters
from delta_pin.sim.config import RunConfig

PAPER = DeltaParameters.paper()
#: Cases that differ in every way a block must keep apart: controllers, scenarios (payload
#: switches), durations (periods), control rates and plant steps (plant steps a period),
#: friction, encoder noise and quantisation, torque limits, mass models, speeds, and runs
#: that end early (divergence, the joint range).
CASES: list[tuple[dict[str, Any], DeltaParameters]] = [
    ({"controller": "pd-bsnn", "scenario": 2}, PAPER),
    ({"controller": "pd", "scenario": 1, "duration_s": 0.31}, PAPER),
    ({"controller": "pid", "scenario": 2}, PAPER),
    ({"controller": "computed-torque", "scenario": 2, "controller_model": "full"}, PAPER),
    ({"controller": "pd-gravity", "scenario": 1}, PAPER),
    ({"controller": "pd-bsnn", "scenario": 2, "friction_viscous_Nms_rad": 0.02,
      "friction_coulomb_Nm": 0.05, "friction_passive_viscous_Nms_rad": 0.01}, PAPER),
    ({"controller": "pd-bsnn", "encoder_noise_rad": 1e-4, "encoder_velocity_noise_rad_s": 1e-3,
      "encoder_seed": 3}, PAPER),
    ({"controller": "pd", "encoder_bits": 12}, PAPER),
    ({"controller": "pd", "torque_limit_Nm": 1.5, "scenario": 2}, PAPER),
    ({"controller": "pd-bsnn", "mass_model": "lumped", "speed_scale": 1.3}, PAPER),
    ({"controller": "pd", "max_error_rad": 0.002}, PAPER),  # diverges early
    ({"controller": "pd-bsnn", "control_rate_hz": 500.0, "plant_dt_s": 0.0005}, PAPER),
    ({"controller": "pd", "control_rate_hz": 250.0, "plant_dt_s": 0.001}, PAPER),
    ({"controller": "pd-bsnn", "scenario": 2}, PAPER.replace(q_max=0.4)),  # the joint range
    ({"controller": "pid", "duration_s": 0.12}, PAPER),
    ({"controller": "pd-bsnn", "scenario": 2, "payload_mass_kg": 1.4}, PAPER),
    ({"controller": "computed-torque", "model_error": {"m_fa": -0.1}}, PAPER),
    ({"controller": "pd", "duration_s": 0.05, "scenario": 2}, PAPER),
    ({"controller": "pd-bsnn", "speed_scale": 0.8, "duration_s": 0.45}, PAPER),
    ({"controller": "pd", "max_error_rad": 0.01, "scenario": 2}, PAPER),  # diverges later
]  # fmt: skip
#: And each again, a little slower: 16 runs of PD + BSNN (one block), 24 of the others (two).
CASES += [({**k, "speed_scale": 0.9 * k.get("speed_scale", 1.0)}, p) for k, p in CASES]


def _prepared(cases: list[tuple[dict[str, Any], DeltaParameters]]) -> list[Any]:
    """The cases, prepared for one chunk; a robot with a narrower joint range is prepared as
    the paper's (its cycle would not fit its range) and runs with its own range."""
    cache = _Cache()
    out = []
    for i, (knobs, params) in enumerate(cases):
        config = RunConfig(**{"plant": "full", "duration_s": 0.4, **knobs})
        p = _prepare(i, config, None, PAPER, cache)
        _load(p, cache)
        out.append(replace(p, params=params))
    return out


def _bits(outcome: Any) -> tuple[Any, ...]:
    """Everything a row is made of, as bytes and exact reprs."""
    r = outcome.result
    arrays = []
    for name in ("q", "q_true", "dq", "tau", "x", "t", "accumulators"):
        a = getattr(r, name, None)
        if a is not None:
            arrays.append(np.ascontiguousarray(a).tobytes())
    terms = getattr(r, "terms", None)
    if terms is not None:
        arrays += [terms[k].tobytes() for k in sorted(terms)]
    error = None if outcome.error is None else (type(outcome.error), str(outcome.error))
    return (outcome.engine, error, repr(r.metrics), repr(r.t_last), repr(r.failure), *arrays)


def _groups(prepared: list[Any]) -> list[list[Any]]:
    """The cases by the arrays a chunk shares (the BSNN's tables), as run_batch groups them."""
    groups: dict[tuple[Any, ...], list[Any]] = {}
    for p in prepared:
        a = p.arrays
        groups.setdefault((a.knots.tobytes(), a.coef.shape, a.state.shape), []).append(p)
    return list(groups.values())


@pytest.fixture(scope="module")
def prepared() -> list[Any]:
    return _prepared(CASES)


@pytest.mark.parametrize("record", [True, False], ids=["recorded", "metrics"])
def test_each_robot_of_a_block_runs_as_it_runs_alone(prepared: list[Any], record: bool) -> None:
    groups = _groups(prepared)
    assert sorted(len(g) for g in groups) == [16, 24]  # one block, two blocks of 12
    ended = set()
    for group in groups:
        together = _run_chunk(group, record=record)
        ended |= {type(o.error) for o in together if o.error is not None}
        for p, got in zip(group, together, strict=True):
            (alone,) = _run_chunk([p], record=record)  # one robot: the one-robot loop
            assert _bits(got) == _bits(alone), p.config
    assert len(ended) >= 2  # the early ends happen, of two kinds


def test_the_robots_fit_the_lanes(prepared: list[Any]) -> None:
    robots = np.stack([p.robots for p in prepared])
    n = len(prepared)
    assert lockstep._lanes_fit(loop.FULL, robots, n)
    assert lockstep._lanes_fit(loop.FULL, robots[: lockstep.LANE_MIN], lockstep.LANE_MIN)
    assert not lockstep._lanes_fit(loop.FULL, robots, lockstep.LANE_MIN - 1)
    assert not lockstep._lanes_fit(loop.SIMPLIFIED, robots, n)
    other = robots.copy()
    other[3, 1, CHAINS_AT + CROSS_AT] = 0.01  # chain 1's cross link with mass, payload side
    assert not lockstep._lanes_fit(loop.FULL, other, n)


@pytest.mark.parametrize("n", [LANES + 1, 3 * LANES - 1])
def test_blocks_hold_8_to_16_robots_each(n: int) -> None:
    blocks = -(-n // LANES)
    sizes = [((b + 1) * n) // blocks - (b * n) // blocks for b in range(blocks)]
    assert sum(sizes) == n and min(sizes) >= lockstep.LANE_MIN and max(sizes) <= LANES


def test_the_compiled_blocks_are_their_plain_python_twin(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """One block of nine short runs (seven spare lanes), numba against CPython running
    lockstep.run_loop as written."""
    from delta_pin.batch import kernels

    picked = [CASES[i] for i in (0, 5, 6, 9, 11, 13, 15, 18, 20)]  # PD + BSNN
    cases = _prepared([({**k, "duration_s": 0.03}, p) for k, p in picked])
    compiled = _run_chunk(cases)
    with monkeypatch.context() as m:
        m.setattr(kernels, "run_loop", lockstep.run_loop)
        twin = _run_chunk(cases)
    for a, b in zip(compiled, twin, strict=True):
        assert _bits(a)[2:] == _bits(b)[2:]  # not the wall time in the error's text
