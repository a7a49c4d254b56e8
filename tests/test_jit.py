"""The single path's numba builds (delta_pin.jit): a cached caller never keeps the old code
of a callee whose file changed (numba keys a cached function on its own file only)."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

pytest.importorskip("numba")

ROOT = Path(__file__).resolve().parents[1]

CALLER = """
def g(x):
    return f(x) + 1.0
"""

DRIVER = """
import sys
sys.path.insert(0, sys.argv[1])
import callee, caller
from delta_pin.jit import compile_module
inner = compile_module(callee, ["f"])
outer = compile_module(caller, ["g"], {"f": inner.f})
print(outer.g(1.0))
"""


def _run(folder: Path, cache: Path) -> float:
    env = dict(os.environ, NUMBA_CACHE_DIR=str(cache), PYTHONPATH=str(ROOT))
    out = subprocess.run(
        [sys.executable, "-c", DRIVER, str(folder)],
        env=env, capture_output=True, text=True, check=True, timeout=300,
    )  # fmt: skip
    return float(out.stdout.strip().splitlines()[-1])


@pytest.mark.slow
def test_an_edited_callee_reaches_its_cached_caller(tmp_path: Path) -> None:
    src, cache = tmp_path / "src", tmp_path / "cache"
    src.mkdir()
    (src / "caller.py").write_text(CALLER)
    (src / "callee.py").write_text("def f(x):\n    return 2.0 * x\n")
    assert _run(src, cache) == 3.0
    assert _run(src, cache) == 3.0  # from the cache
    (src / "callee.py").write_text("def f(x):\n    return 10.0 * x\n")
    assert _run(src, cache) == 11.0  # the caller's cached build is not reused
