"""Every module the package imports is declared (issue 20, item 1): a module imported at
module level by a runtime dependency, one imported inside a function (where it is used) or
under a ``try`` by a runtime dependency or an extra; yourdfpy (the tests' second URDF
reader) by none."""

from __future__ import annotations

import ast
import sys
from importlib import metadata
from pathlib import Path

from packaging.requirements import Requirement
from packaging.utils import canonicalize_name

try:
    import tomllib
except ModuleNotFoundError:  # Python 3.10
    import tomli as tomllib

ROOT = Path(__file__).resolve().parent.parent
FIRST_PARTY = {"delta_pin", "controllers"}


def _declared() -> tuple[set[str], set[str]]:
    """(runtime, runtime and every extra) distribution names, canonical."""
    project = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))["project"]
    runtime = {canonicalize_name(Requirement(r).name) for r in project["dependencies"]}
    extras = {
        canonicalize_name(Requirement(r).name)
        for reqs in project["optional-dependencies"].values()
        for r in reqs
    }
    return runtime, runtime | extras


def _imports(source: str) -> list[tuple[str, bool]]:
    """(top-level module, lazy) of every absolute import in ``source``: lazy when inside a
    function, or in the body of a ``try`` (whose handler names the missing extra)."""
    found: list[tuple[str, bool]] = []

    def visit(node: ast.AST, in_function: bool) -> None:
        for child in ast.iter_child_nodes(node):
            inner = in_function or isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef))
            inner = inner or (isinstance(node, ast.Try) and child in node.body)  # guarded
            if isinstance(child, ast.Import):
                found.extend((a.name.split(".")[0], inner) for a in child.names)
            elif isinstance(child, ast.ImportFrom) and child.level == 0 and child.module:
                found.append((child.module.split(".")[0], inner))
            visit(child, inner)

    visit(ast.parse(source), False)
    return found


def _third_party() -> dict[str, list[tuple[Path, bool]]]:
    out: dict[str, list[tuple[Path, bool]]] = {}
    for package in sorted(FIRST_PARTY):
        for path in sorted((ROOT / package).rglob("*.py")):
            sources = [path.read_text(encoding="utf-8")]
            if path.name == "server.py":  # the Meshcat server's script, run in a child
                from delta_pin.view.server import _SERVER_SCRIPT

                sources.append(_SERVER_SCRIPT)
            for source in sources:
                for module, lazy in _imports(source):
                    if module in FIRST_PARTY or module in sys.stdlib_module_names:
                        continue
                    out.setdefault(module, []).append((path.relative_to(ROOT), lazy))
    return out


#: Modules that importlib.metadata does not map to their distribution: pin's cmeel wheel
#: installs pinocchio under cmeel.prefix/, which a .pth file puts on the path.
_UNMAPPED = {"pinocchio": "pin"}


def _distributions(module: str) -> set[str]:
    if module in _UNMAPPED:
        return {_UNMAPPED[module]}
    names = metadata.packages_distributions().get(module, [])
    return {canonicalize_name(n) for n in names} or {canonicalize_name(module)}


def test_every_imported_module_is_declared() -> None:
    runtime, anywhere = _declared()
    imported = _third_party()
    assert {"pinocchio", "numpy", "zmq", "umsgpack", "tornado"} <= set(imported)
    for module, places in imported.items():
        dists = _distributions(module)
        eager = [p for p, lazy in places if not lazy]
        if eager:
            assert dists & runtime, f"{module} ({dists}) imported at module level in {eager}"
        assert dists & anywhere, f"{module} ({dists}) is declared nowhere ({places})"


def test_pyarrow_is_an_extra_imported_where_used_and_yourdfpy_is_for_the_tests() -> None:
    runtime, anywhere = _declared()
    imported = _third_party()
    assert "yourdfpy" not in imported and "yourdfpy" not in runtime and "yourdfpy" in anywhere
    assert "pyarrow" not in runtime
    assert all(lazy for _, lazy in imported["pyarrow"]), imported["pyarrow"]
