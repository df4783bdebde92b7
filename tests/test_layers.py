"""The layer contracts of `make lint` (import-linter, pyproject.toml) hold, and each one fails when broken.

ROS-free: lint-imports reads the sources (nothing is imported).  Each violation is made in a
copy of the packages' sources, which shadows the installed ones on PYTHONPATH.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
CONFIG = ROOT / "pyproject.toml"
LINT_IMPORTS = Path(sys.executable).with_name("lint-imports")
CORE_PACKAGES = ("ship_plant", "ship_controller", "ship_disturbance", "ship_sensors")


def lint(sources: Path | None = None) -> subprocess.CompletedProcess:
    env = dict(os.environ, COLUMNS="300")  # one line per contract in the summary
    if sources is not None:
        env["PYTHONPATH"] = f"{sources}{os.pathsep}{env.get('PYTHONPATH', '')}"
    return subprocess.run(
        [str(LINT_IMPORTS), "--config", str(CONFIG), "--no-cache"],
        capture_output=True,
        text=True,
        env=env,
        timeout=120,
        cwd=ROOT,
    )


def contracts() -> list[dict]:
    return tomllib.loads(CONFIG.read_text())["tool"]["importlinter"]["contracts"]


@pytest.fixture
def sources(tmp_path: Path) -> Path:
    """A copy of every package's Python sources (ship_*/ship_*), importable from tmp_path."""
    for package in (ROOT / "src").glob("ship_*/ship_*"):
        if package.is_dir() and (package / "__init__.py").exists():
            shutil.copytree(package, tmp_path / package.name, ignore=shutil.ignore_patterns("__pycache__"))
    return tmp_path


def test_the_tree_keeps_every_contract():
    result = lint()
    assert result.returncode == 0, result.stdout + result.stderr
    assert f"Contracts: {len(contracts())} kept, 0 broken." in result.stdout


def test_every_core_module_is_under_the_ros_free_contract():
    # A new module of the plant, controller or disturbance package is ROS-free unless it is a node.
    (ros_free,) = [c for c in contracts() if c["name"].startswith("The ROS-free core")]
    modules = {
        f"{package}.{path.stem}"
        for package in CORE_PACKAGES
        for path in (ROOT / "src" / package / package).glob("*.py")
        if path.stem != "__init__" and not path.stem.endswith("_node")
    }
    assert set(ros_free["source_modules"]) == modules


VIOLATIONS = {
    # file to append to, the import, the contract that must break
    "a core module imports rclpy": (
        "ship_plant/dynamics.py",
        "import rclpy",
        "The ROS-free core imports no rclpy",
    ),
    "the controller imports the disturbance": (
        "ship_controller/control_law.py",
        "import ship_disturbance.waves",
        "Packages import only the layers below them",
    ),
    "a node imports the bringup": (
        "ship_plant/plant_node.py",
        "import ship_bringup.runner",
        "Packages import only the layers below them",
    ),
    "the plumbing imports a node's package": (
        "ship_graph/messages.py",
        "import ship_plant.kinematics",
        "Packages import only the layers below them",
    ),
    "the analysis imports the plant node": (
        "ship_analysis/analysis.py",
        "import ship_plant.plant_node",
        "No package imports another's node",
    ),
    "the sweep engine imports the runner": (
        "ship_sweep/engine.py",
        "import ship_bringup.runner",
        "The sweep's design, engine and report run no graph",
    ),
    "two modules import each other": (
        "ship_controller/constraints.py",
        "import ship_controller.path",
        "No two modules of a package import each other",
    ),
}


@pytest.mark.parametrize("violation", sorted(VIOLATIONS))
def test_a_broken_contract_fails_the_lint(sources, violation):
    path, statement, contract = VIOLATIONS[violation]
    with (sources / path).open("a") as f:
        f.write(f"\n{statement}  # a deliberate violation\n")
    result = lint(sources)
    assert result.returncode == 1, result.stdout + result.stderr
    broken = [line for line in result.stdout.splitlines() if line.endswith(" BROKEN")]
    assert len(broken) == 1 and broken[0].startswith(contract), result.stdout
    assert f"Contracts: {len(contracts()) - 1} kept, 1 broken." in result.stdout
