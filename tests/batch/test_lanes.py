"""The lane kernel (delta_pin.batch.lanes): 16 robots per vector loop, the bits of the
one-state kernel on every state, whether it assembles or not, and of its own plain-Python
twin; a block with a robot the lanes do not cover runs state by state."""

from __future__ import annotations

import os
import platform
import subprocess
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from delta_pin import DeltaParameters
from delta_pin.batch import batch_forward_dynamics, lanes, robot_array
from delta_pin.batch import kernels as kn
from delta_pin.batch.layout import (
    CHAIN_SIZE,
    CHAINS_AT,
    CROSS_AT,
    NO_ASSEMBLY,
    OK,
    ROD_AT,
    SHAPE,
)

ROOT = Path(__file__).resolve().parents[2]
ROBOTS = {
    "distributed": robot_array(),
    "lumped": robot_array(mass_model="lumped"),
    "payload": robot_array(payload=0.7),
    "other lengths": robot_array(DeltaParameters.paper().replace(L=0.22, l=0.5)),
}


def _states(n: int, seed: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    # wide enough that some states do not assemble (their outputs NaN, the status set)
    return (rng.uniform(-1.5, 2.5, (n, 3)), rng.uniform(-8.0, 8.0, (n, 3)),
            rng.uniform(-20.0, 20.0, (n, 3)))  # fmt: skip


def _both(robots: np.ndarray, q: np.ndarray, dq: np.ndarray, tau: np.ndarray) -> list[Any]:
    out = []
    for f in (kn.forward_dynamics_batch, kn.forward_dynamics_lanes):
        n = len(q)
        ddq, x, status = np.empty((n, 3)), np.empty((n, 3)), np.full(n, -1, dtype=np.int64)
        assert f(robots, q, dq, tau, ddq, x, status) == OK
        out.append((ddq, x, status))
    return out


def _equal(one: Any, other: Any) -> None:
    for a, b in zip(one, other, strict=True):
        assert np.array_equal(a, b, equal_nan=True)


@pytest.mark.parametrize("name", sorted(ROBOTS))
@pytest.mark.parametrize("n", [1, 15, 16, 17, 200])
def test_the_lanes_give_the_one_state_kernel_s_bits(name: str, n: int) -> None:
    r = ROBOTS[name]
    assert lanes.lane_ready(r)
    q, dq, tau = _states(n, n)
    single, block = _both(r[None], q, dq, tau)
    _equal(single, block)
    if n == 200:  # the range reaches states that do not assemble: NaN and their status
        assert (single[2] == OK).any() and (single[2] == NO_ASSEMBLY).any()
        assert np.isnan(block[0][block[2] == NO_ASSEMBLY]).all()


def test_a_robot_per_state_and_a_block_the_lanes_do_not_cover() -> None:
    n = 70
    q, dq, tau = _states(n, 1)
    other = ROBOTS["distributed"].copy()
    other[CHAINS_AT + CHAIN_SIZE + CROSS_AT] = 0.01  # a cross link with mass: not lane-ready
    assert not lanes.lane_ready(other)
    names = sorted(ROBOTS)
    robots = np.stack([ROBOTS[names[i % len(names)]] for i in range(n)])
    robots[40] = other  # its block (states 32-47) runs state by state
    single, block = _both(robots, q, dq, tau)
    _equal(single, block)
    alone, _ = _both(other[None], q[:20], dq[:20], tau[:20])
    _equal(alone, _both(other[None], q[:20], dq[:20], tau[:20])[1])


def test_a_rod_pair_off_its_axis_is_not_lane_ready() -> None:
    r = ROBOTS["distributed"].copy()
    r[CHAINS_AT + 2 * CHAIN_SIZE + ROD_AT + 1] = 1e-3  # centre of mass off the rods' axis
    assert not lanes.lane_ready(r)


def test_the_compiled_lanes_equal_their_plain_python_twin() -> None:
    n = 37
    q, dq, tau = _states(n, 5)
    robots = np.stack([ROBOTS["payload" if i % 3 else "lumped"] for i in range(n)])
    got = _both(robots, q, dq, tau)[1]
    ddq, x, status = np.empty((n, 3)), np.empty((n, 3)), np.empty(n, dtype=np.int64)
    assert lanes.forward_dynamics_lanes(robots, q, dq, tau, ddq, x, status) == OK
    _equal(got, (ddq, x, status))


@settings(max_examples=40, deadline=None)
@given(
    n=st.integers(1, 40),
    q=st.tuples(*[st.floats(-3.2, 3.2)] * 3),
    dq=st.tuples(*[st.floats(-50.0, 50.0)] * 3),
    tau=st.tuples(*[st.floats(-100.0, 100.0)] * 3),
)
def test_any_state_any_count(
    n: int, q: tuple[float, ...], dq: tuple[float, ...], tau: tuple[float, ...]
) -> None:
    rng = np.random.default_rng(n)
    qa = np.asarray(q) + rng.uniform(-0.3, 0.3, (n, 3))
    dqa = np.asarray(dq) + rng.uniform(-1.0, 1.0, (n, 3))
    taua = np.asarray(tau) + np.zeros((n, 3))
    single, block = _both(ROBOTS["distributed"][None], qa, dqa, taua)
    _equal(single, block)


def test_wrong_shapes_write_nothing() -> None:
    r = ROBOTS["distributed"]
    q = np.zeros((4, 3))
    out = np.full((4, 3), 7.0)
    status = np.full(4, 9, dtype=np.int64)
    assert kn.forward_dynamics_lanes(r[None], q, q, q[:3], out, out, status) == SHAPE
    assert kn.forward_dynamics_lanes(np.stack([r, r]), q, q, q, out, out, status) == SHAPE
    assert kn.forward_dynamics_lanes(r[None, :-1], q, q, q, out, out, status) == SHAPE
    assert (out == 7.0).all() and (status == 9).all()


def test_the_public_call_runs_on_the_lanes() -> None:
    q, dq, tau = _states(33, 2)
    got = batch_forward_dynamics(ROBOTS["distributed"], q, dq, tau)
    single = _both(ROBOTS["distributed"][None], q, dq, tau)[0]
    _equal((got.ddq, got.X, got.status), single)


_ASM = """
import re
import numpy as np
from delta_pin.batch import kernels as kn, lanes
from delta_pin.batch.layout import ROBOT_SIZE
forward = kn._namespace["forward_lanes"]
forward(np.zeros(ROBOT_SIZE * lanes.LANES), np.zeros(lanes.STATE_ROWS * lanes.LANES))
asm = "\\n".join(forward.inspect_asm().values())
print(len(re.findall(r"\\bv?divpd\\b", asm)), len(re.findall(r"\\bv?divsd\\b", asm)))
"""


@pytest.mark.slow
@pytest.mark.skipif(platform.machine() not in ("x86_64", "AMD64"), reason="x86 instructions")
def test_the_lane_loop_is_vectorised(tmp_path: Path) -> None:
    """Structure, not speed: the lane loop, compiled afresh (numba shows no assembly of
    cached code), divides packed vectors (divpd: every x86-64 has it), as no scalar loop
    does; a change that stops LLVM vectorising it (an inner loop, a branch with a store, a
    call) fails here."""
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path), "PYTHONPATH": str(ROOT)}
    out = subprocess.run(
        [sys.executable, "-c", _ASM], capture_output=True, text=True, env=env, cwd=ROOT, check=True
    )
    packed, _ = (int(v) for v in out.stdout.split())
    assert packed > 0, out.stdout
