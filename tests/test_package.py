"""The package's shape: public API, no import-time side effects, no import cycle."""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

import delta_pin

ROOT = Path(__file__).resolve().parent.parent

#: Every public name of the first release (0.1.0); each must still import.
RELEASED_DELTA_PIN = (
    "AssemblyError",
    "CartesianTrajectory",
    "ClosureViolationError",
    "ConstrainedIntegrator",
    "ControllerConfigError",
    "CycleFormatError",
    "DeltaError",
    "DeltaModel",
    "DeltaParameters",
    "DeltaViewer",
    "Encoder",
    "Friction",
    "FullPlant",
    "GRAVITY",
    "InvalidInputError",
    "InvalidParameterError",
    "Metrics",
    "ModelComparison",
    "ModelFileError",
    "Move",
    "OptionalDependencyError",
    "PaperModel",
    "PickAndPlaceCycle",
    "Payload",
    "Plant",
    "Rest",
    "RunFileError",
    "RunResult",
    "SCENARIOS",
    "Scenario",
    "SimplifiedPlant",
    "SimulationDivergedError",
    "SingularityError",
    "TrajectoryError",
    "UnreachablePoseError",
    "ViewerError",
    "WorkspaceViolationError",
    "__version__",
    "check_workspace",
    "compare_models",
    "compute_metrics",
    "default_cycle",
    "export_html",
    "kinematics",
    "load_cycle",
    "make_plant",
    "metrics",
    "model_dir",
    "model_files",
    "reproduce",
    "run_closed_loop",
    "save_cycle",
    "simulate",
    "study",
    "trajectory",
)

#: Every public name of the first release (0.1.0); each must still import.
RELEASED_CONTROLLERS = (
    "BSNN",
    "CONTROLLER_NAMES",
    "CT_BANDWIDTH_DEFAULT",
    "ComputedTorque",
    "Controller",
    "DynamicsModel",
    "GAMMA_PAPER",
    "INPUT_SCALE_DEFAULT",
    "INTEGRAL_LIMIT_DEFAULT",
    "KD_PAPER",
    "KI_DEFAULT",
    "KNOTS_PAPER",
    "KP_PAPER",
    "MODEL_BASED",
    "N_JOINTS",
    "ORDER_DEFAULT",
    "PD",
    "PDBSNN",
    "PDGravity",
    "PID",
    "TRAINING_RULES",
    "bspline_basis",
    "clamped_knot_vector",
    "make_controller",
)


def test_public_api_is_complete() -> None:
    import controllers

    for name in RELEASED_DELTA_PIN:
        assert name in delta_pin.__all__ and hasattr(delta_pin, name), name
    for name in RELEASED_CONTROLLERS:
        assert name in controllers.__all__ and hasattr(controllers, name), name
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
    for path in (ROOT / "delta_pin").rglob("*.py"):
        for name in _module_level_imports(path):
            assert not name.startswith("controllers"), (path.name, name)


def _module_name(path: Path) -> str:
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _imported_modules(path: Path, known: set[str]) -> set[str]:
    """The package's modules that ``path`` imports anywhere in it (functions included)."""
    own = _module_name(path)
    package = own if path.name == "__init__.py" else own.rpartition(".")[0]
    found: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")[: len(package.split(".")) - node.level + 1]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module or ""
            for alias in node.names:
                for candidate in (f"{target}.{alias.name}", target):
                    if candidate in known:
                        found.add(candidate)
                        break
        elif isinstance(node, ast.Import):
            found.update(a.name for a in node.names if a.name in known)
    found.discard(own)
    return found


def test_no_import_cycle_inside_delta_pin() -> None:
    """Not even through imports inside functions: each module sits on one layer. A package's
    ``__init__`` re-exporting its modules is not a cycle, so packages' own inits are left out
    as importers of their children."""
    paths = {_module_name(p): p for p in (ROOT / "delta_pin").rglob("*.py")}
    known = set(paths)
    graph = {}
    for name, path in paths.items():
        deps = _imported_modules(path, known)
        if path.name == "__init__.py":
            deps = {d for d in deps if not d.startswith(name + ".")}
        graph[name] = deps
    state: dict[str, int] = {}

    def visit(node: str, stack: list[str]) -> None:
        state[node] = 1
        for dep in sorted(graph[node]):
            if state.get(dep) == 1:
                raise AssertionError(" -> ".join(stack[stack.index(dep) :] + [dep]))
            if dep not in state:
                visit(dep, stack + [dep])
        state[node] = 2

    for name in sorted(graph):
        if name not in state:
            visit(name, [name])


def test_python_dash_m_runs_the_command_line() -> None:
    out = subprocess.run(
        [sys.executable, "-m", "delta_pin", "--version"],
        capture_output=True,
        text=True,
        check=True,
        cwd=ROOT,
    )
    assert out.stdout.strip() == f"delta-pin {delta_pin.__version__}"


def test_nothing_inside_the_package_imports_the_package_root() -> None:
    for path in (ROOT / "delta_pin").rglob("*.py"):
        if path == ROOT / "delta_pin" / "__init__.py":
            continue
        depth = len(path.relative_to(ROOT / "delta_pin").parts) - 1
        tree = ast.parse(path.read_text())
        for node in ast.walk(tree):
            if isinstance(node, ast.ImportFrom):
                root_relative = node.level == depth + 1 and node.module is None
                absolute = node.level == 0 and node.module == "delta_pin"
                assert not (root_relative or absolute), (str(path), ast.unparse(node))
