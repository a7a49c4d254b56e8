"""The wheel a user installs: it ships the model files and declares every dependency it imports.

Offline and self-contained: the wheel is built without build isolation (hatchling comes with
the test extra), installed without dependencies into a fresh virtual environment that has no
system site packages, and the dependencies are taken from the environment running the tests.
"""

from __future__ import annotations

import os
import site
import subprocess
import sys
import sysconfig
import textwrap
import venv
import zipfile
from importlib import metadata
from pathlib import Path

import pytest
from packaging.requirements import Requirement

ROOT = Path(__file__).resolve().parent.parent


@pytest.fixture(scope="module")
def wheel(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("wheel")
    subprocess.run(
        [sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation", "--no-index"]
        + ["--wheel-dir", str(out), str(ROOT)],
        check=True,
        capture_output=True,
        timeout=600,
    )
    (path,) = out.glob("delta_pin-*.whl")
    return path


def _requirements(wheel: Path) -> list[Requirement]:
    with zipfile.ZipFile(wheel) as zf:
        (name,) = [n for n in zf.namelist() if n.endswith(".dist-info/METADATA")]
        text = zf.read(name).decode()
    lines = [
        ln.split(":", 1)[1].strip() for ln in text.splitlines() if ln.startswith("Requires-Dist:")
    ]
    return [Requirement(line) for line in lines]


def test_wheel_declares_what_its_tests_environment_satisfies(wheel: Path) -> None:
    """Every runtime requirement of the wheel is installed here at a version it accepts."""
    runtime = [r for r in _requirements(wheel) if r.marker is None or r.marker.evaluate()]
    assert runtime, "the wheel declares no dependency"
    for req in runtime:
        installed = metadata.version(req.name)
        assert req.specifier.contains(installed, prereleases=True), (str(req), installed)


@pytest.mark.slow
def test_wheel_ships_the_model_files(wheel: Path, tmp_path: Path) -> None:
    """Install the wheel in a fresh venv (no system site packages) and load the model there."""
    env_dir = tmp_path / "venv"
    venv.EnvBuilder(system_site_packages=False, with_pip=False).create(env_dir)
    py = env_dir / "bin" / "python"
    purelib = subprocess.run(
        [str(py), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
        check=True,
        capture_output=True,
        text=True,
    ).stdout.strip()
    subprocess.run(
        [sys.executable, "-m", "pip", "install", "--no-deps", "--no-index", "--target", purelib]
        + [str(wheel)],
        check=True,
        capture_output=True,
        timeout=600,
    )
    # The dependencies come from the environment running the tests, added after the wheel's
    # own site-packages (pin's wheels need that environment's .pth files processed; an
    # editable install of this checkout there lands behind the wheel, and the script checks
    # that the wheel's copy is the one imported).
    here = dict.fromkeys([*site.getsitepackages(), sysconfig.get_paths()["platlib"]])
    lines = [f"import site; site.addsitedir({d!r})" for d in here]
    (Path(purelib) / "zz_test_dependencies.pth").write_text("\n".join(lines) + "\n")
    script = textwrap.dedent(
        f"""
        import numpy as np
        import delta_pin
        from delta_pin.robot.files import model_dir
        from delta_pin.robot.model import DeltaModel
        assert delta_pin.__file__.startswith({purelib!r}), delta_pin.__file__
        d = model_dir()
        assert str(d).startswith({purelib!r}), d
        m = DeltaModel.load()
        assert sorted(e.key() for e in m.model.referenceConfigurations) == [
            "home", "pick", "place"
        ]
        q = m.assemble_from_position([0.0, 0.0, -0.6])
        print(float(np.abs(m.closure_residual(q)).max()))
        """
    )
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "PYTHONHOME")}
    out = subprocess.run(
        [str(py), "-c", script],
        capture_output=True,
        text=True,
        cwd=tmp_path,
        env=env,
        timeout=300,
    )
    assert out.returncode == 0, out.stderr[-2000:]
    assert float(out.stdout.strip()) < 1e-12


def test_wheel_ships_the_mujoco_model_folder(wheel: Path) -> None:
    """The MuJoCo folder as MuJoCo Menagerie lays it out: robot, scene, README, changelog."""
    with zipfile.ZipFile(wheel) as zf:
        names = set(zf.namelist())
    for name in ("delta.xml", "scene.xml", "README.md", "CHANGELOG.md"):
        assert f"delta_pin/urdf/{name}" in names, name
