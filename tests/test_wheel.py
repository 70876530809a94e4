"""The package stands alone: its wheel, installed into a fresh virtual environment and run
from an empty directory, flies the shipped student and redraws a paper run, reading nothing
of the source checkout (no ``results/``, ``docs/``, ``tests/`` or ``lab/`` beside it)."""

from __future__ import annotations

import os
import shutil
import site
import subprocess
import sys
import venv
import zipfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def installed(tmp_path_factory):
    """(venv python, an empty working directory, the wheel): the wheel installed without
    its dependencies into a fresh venv that finds them in this interpreter's site-packages
    (so nothing is downloaded), the checkout's own ``src`` hidden from it."""
    tmp = tmp_path_factory.mktemp("wheel")
    source = tmp / "source"  # a copy: setuptools' build/ there, never stale files of ours
    source.mkdir()
    for name in ("pyproject.toml", "README.md"):
        shutil.copy(ROOT / name, source / name)
    shutil.copytree(ROOT / "src", source / "src",
                    ignore=shutil.ignore_patterns("__pycache__", "*.egg-info"))
    subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation",
                    "-q", "-w", str(tmp / "dist"), str(source)], check=True)
    wheel = next((tmp / "dist").glob("pilot_uav-*.whl"))
    venv.EnvBuilder(with_pip=False).create(tmp / "venv")
    python = tmp / "venv" / "bin" / "python"
    # the dependencies: this interpreter's site-packages, as plain path entries (so their
    # .pth files, among them an editable install of this checkout, are not run)
    purelib = subprocess.run([str(python), "-c", "import sysconfig; print(sysconfig."
                              "get_paths()['purelib'])"], capture_output=True, text=True,
                             check=True).stdout.strip()
    (Path(purelib) / "dependencies.pth").write_text("\n".join(site.getsitepackages()) + "\n")
    subprocess.run([sys.executable, "-m", "pip", "--python", str(python), "install", "-q",
                    "--no-deps", "--no-index", str(wheel)], check=True)
    work = tmp / "empty"
    work.mkdir()
    return python, work, wheel


def _run(installed, *args: str, timeout: float = 600) -> subprocess.CompletedProcess:
    python, work, _ = installed
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    return subprocess.run([str(python), *args], cwd=work, env=env, capture_output=True,
                          text=True, timeout=timeout)


def test_the_wheel_holds_the_package_and_nothing_of_the_checkout(installed):
    names = zipfile.ZipFile(installed[2]).namelist()
    assert any(n.startswith("pilot/models/") and n.endswith(".onnx") for n in names)
    assert "pilot/configs/models/pilot.yaml" in names  # the recipes are package data
    assert not [n for n in names if n.split("/")[0] in ("lab", "tools", "tests", "results",
                                                         "docs", "benchmarks")]
    found = _run(installed, "-c", "import pilot; print(pilot.__file__)")
    assert found.returncode == 0, found.stderr
    assert str(installed[0].parents[1]) in found.stdout and str(ROOT) not in found.stdout


def test_demo_and_evaluate_run_from_an_empty_directory(installed):
    python, work, _ = installed
    pilot = [str(python), "-m", "pilot.cli"]
    demo = _run(installed, *pilot[1:], "demo", "--trials", "1", "--out", "demo",
                "--no-progress")
    assert demo.returncode == 0, demo.stderr
    assert (work / "demo" / "demo.png").stat().st_size > 0
    run = _run(installed, *pilot[1:], "evaluate", "--planner", "pilot", "--arena", "sparse",
               "--trials", "1", "--out", "ev", "--no-progress")
    assert run.returncode == 0, run.stderr
    assert (work / "ev" / "summary.json").is_file()


def test_paper_from_redraws_a_run_from_an_empty_directory(installed):
    _, work, _ = installed
    shutil.copytree(ROOT / "results" / "paper", work / "paper-run")
    redraw = _run(installed, "-m", "pilot.cli", "paper", "--from", "paper-run", "--out",
                  "redrawn", "--no-progress")
    assert redraw.returncode == 0, redraw.stderr
    assert (work / "redrawn" / "report.md").is_file()
    assert sorted(p.name for p in (work / "redrawn" / "tables").iterdir())


def test_a_packaged_recipe_is_a_training_config_from_an_empty_directory(installed):
    """``pilot train --config pilot`` finds the recipe in the installed package; here it
    stops at its first input, the demonstrations the recipe's collections would make."""
    run = _run(installed, "-m", "pilot.cli", "train", "--config", "pilot")
    assert run.returncode == 2, run.stderr
    assert "data/quadrotor-varied.zarr: no such dataset" in run.stderr, run.stderr
