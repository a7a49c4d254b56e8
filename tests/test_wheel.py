"""The wheel a user installs: it ships the model files and declares every dependency it imports.

Offline and self-contained: the wheel is built without build isolation (hatchling comes with
the test extra), installed without dependencies into a fresh virtual environment that has no
system site packages, and the dependencies are taken from the environment running the tests.
"""

from __future__ import annotations

import json
import os
import re
import site
import subprocess
import sys
import sysconfig
import tarfile
import textwrap
import venv
import zipfile
from dataclasses import dataclass
from importlib import metadata
from pathlib import Path
from subprocess import CompletedProcess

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


@dataclass(frozen=True)
class Installed:
    """The wheel installed into a fresh venv outside the checkout."""

    python: Path
    purelib: Path
    script: Path  # the delta-pin console script
    env: dict[str, str]

    def run(self, args: list[str], cwd: Path, timeout: float = 300) -> CompletedProcess[str]:
        return subprocess.run(
            [str(self.python), *args],
            capture_output=True,
            text=True,
            cwd=cwd,
            env=self.env,
            timeout=timeout,
        )


@pytest.fixture(scope="module")
def installed(wheel: Path, tmp_path_factory: pytest.TempPathFactory) -> Installed:
    """Install the wheel in a fresh venv (no system site packages), once per module."""
    env_dir = tmp_path_factory.mktemp("installed") / "venv"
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
    # editable install of this checkout there lands behind the wheel, and the scripts check
    # that the wheel's copy is the one imported).
    here = dict.fromkeys([*site.getsitepackages(), sysconfig.get_paths()["platlib"]])
    lines = [f"import site; site.addsitedir({d!r})" for d in here]
    (Path(purelib) / "zz_test_dependencies.pth").write_text("\n".join(lines) + "\n")
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "PYTHONHOME")}
    env["MPLBACKEND"] = "Agg"
    return Installed(py, Path(purelib), Path(purelib) / "bin" / "delta-pin", env)


@pytest.mark.slow
def test_wheel_ships_the_model_files(installed: Installed, tmp_path: Path) -> None:
    """Load the model from the installed wheel, its files the package's copies."""
    purelib = str(installed.purelib)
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
    out = installed.run(["-c", script], tmp_path)
    assert out.returncode == 0, out.stderr[-2000:]
    assert float(out.stdout.strip()) < 1e-12


def test_wheel_ships_the_mujoco_model_folder(wheel: Path) -> None:
    """The MuJoCo folder as MuJoCo Menagerie lays it out: robot, scene, README, changelog."""
    with zipfile.ZipFile(wheel) as zf:
        names = set(zf.namelist())
    for name in ("delta.xml", "scene.xml", "README.md", "CHANGELOG.md"):
        assert f"delta_pin/urdf/{name}" in names, name


@pytest.mark.slow
def test_what_sweep_help_names_runs_from_the_wheel(installed: Installed, tmp_path: Path) -> None:
    """``delta-pin sweep --help`` names the shipped specs and their folder (inside the
    installed package); each plans there, and ``--example small`` runs (its first random
    draw of each grid point: 8 cases), outside the checkout."""
    helped = installed.run([str(installed.script), "sweep", "--help"], tmp_path)
    assert helped.returncode == 0, helped.stderr
    text = " ".join(helped.stdout.split())
    assert "delta-pin sweep --example small --out" in text
    names = re.search(r"instead of SPEC\.toml: ([a-z0-9, -]+?) \(", text)
    assert names is not None, text
    examples = [n.strip() for n in names.group(1).split(",")]
    assert {"small", "speed", "robustness", "scenario2", "border"} <= set(examples)
    assert str(installed.purelib / "delta_pin" / "specs") in text.replace("- ", "-")
    plans = installed.run(
        ["-c", "import sys; from delta_pin.sweep import example_spec, load_spec, plan_cases\n"
         "for n in sys.argv[1:]: print(n, plan_cases(load_spec(example_spec(n))).n_cases)",
         *examples],
        tmp_path,
    )  # fmt: skip
    assert plans.returncode == 0, plans.stderr[-2000:]
    counts = dict(line.split() for line in plans.stdout.splitlines())
    assert set(counts) == set(examples) and counts["small"] == "16"
    out = tmp_path / "sweep-small"
    # --no-batch: in a fresh install the batch engine first compiles for half a minute (its own
    # tests cover it); the single-case path runs the same cases
    args = ["sweep", "--example", "small", "--samples", "1", "--out", str(out), "--no-progress"]
    args.append("--no-batch")
    ran = installed.run([str(installed.script), *args], tmp_path, timeout=900)
    assert ran.returncode == 0, ran.stderr[-2000:]
    assert ran.stdout.startswith("8 cases: 8 ok")
    manifest = json.loads((out / "manifest.json").read_text(encoding="utf-8"))
    assert manifest["status"] == "complete"
    assert manifest["spec_file"].startswith(str(installed.purelib))
    assert len((out / "rows.jsonl").read_text(encoding="utf-8").splitlines()) == 8


def test_the_sdist_ships_what_its_tests_run(tmp_path: Path) -> None:
    """The sdist holds the tests, so it holds the examples and the study report they run."""
    subprocess.run(
        [sys.executable, "-m", "hatchling", "build", "-t", "sdist", "-d", str(tmp_path)],
        cwd=ROOT,
        check=True,
        capture_output=True,
        timeout=300,
    )
    (sdist,) = tmp_path.glob("delta_pin-*.tar.gz")
    with tarfile.open(sdist) as tf:
        names = {n.split("/", 1)[1] for n in tf.getnames() if "/" in n}
    assert "tests/test_examples.py" in names and "tests/test_studies.py" in names
    for path in sorted((ROOT / "examples").glob("*.py")):
        assert f"examples/{path.name}" in names, path.name
    assert "studies/report.py" in names
    assert {f"delta_pin/specs/{p.name}" for p in (ROOT / "delta_pin" / "specs").glob("*")} <= names
