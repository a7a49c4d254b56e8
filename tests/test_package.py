"""The package's shape: public API, no import-time side effects, no import cycle."""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

import delta_pin

ROOT = Path(__file__).resolve().parent.parent


def test_public_api_is_complete() -> None:
    for name in delta_pin.__all__:
        assert hasattr(delta_pin, name), name
    assert issubclass(delta_pin.UnreachablePoseError, delta_pin.DeltaError)
    assert (ROOT / "delta_pin" / "py.typed").is_file()
    assert (ROOT / "controllers" / "py.typed").is_file()


def test_importing_is_light_and_side_effect_free() -> None:
    code = (
        "import sys, delta_pin\n"
        "mods = ('meshcat', 'mujoco', 'matplotlib.pyplot', 'controllers', 'playwright')\n"
        "heavy = [m for m in mods if m in sys.modules]\n"
        "print(','.join(heavy))\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == ""


def _module_level_imports(path: Path) -> set[str]:
    tree = ast.parse(path.read_text())
    names: set[str] = set()
    for node in tree.body:
        if isinstance(node, ast.Import):
            names.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module:
            names.add(("." * node.level) + node.module)
    return names


def test_no_import_cycle_between_controllers_and_delta_pin() -> None:
    """controllers may use delta_pin.errors only; delta_pin never imports controllers at
    module level (the command line imports them inside the commands that need them)."""
    for path in (ROOT / "controllers").glob("*.py"):
        for name in _module_level_imports(path):
            if name.startswith("delta_pin"):
                assert name == "delta_pin.errors", (path.name, name)
    for path in (ROOT / "delta_pin").glob("*.py"):
        for name in _module_level_imports(path):
            assert not name.startswith("controllers"), (path.name, name)
