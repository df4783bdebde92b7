"""Every import of every package (code and test/) has its rosdep key in that package's package.xml.

ROS-free: the manifests are parsed as XML and the Python files with `ast` (imports at the
top, inside functions and under `if`/`try` alike), nothing is imported or run.
"""

from __future__ import annotations

import ast
import re
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[2]
PACKAGES = sorted(p.parent.name for p in SRC.glob("ship_*/package.xml"))

# Top-level module -> rosdep key, checked against rosdistro's rosdep/python.yaml (commit
# 8468e88ccd, 2026; python3-rosbags-pip is there, not in the older copy 000730dc that this
# table was first made from).  None: no key exists there, the package.xml must say so in a
# comment naming the module (they come from pip, see docker/Dockerfile).
THIRD_PARTY = {
    "numpy": "python3-numpy",
    "numba": "python3-numba",  # Ubuntu entries only for bionic and focal there: see ship_plant's package.xml
    "scipy": "python3-scipy",
    "sympy": "python3-sympy",
    "mpmath": "python3-sympy",  # sympy requires it; no key of its own looked up
    "yaml": "python3-yaml",
    "matplotlib": "python3-matplotlib",
    "contourpy": "python3-matplotlib",  # no key of its own; a dependency of matplotlib >= 3.6
    "pytest": "python3-pytest",
    "hypothesis": "python3-hypothesis",
    "rosbags": "python3-rosbags-pip",
    "setproctitle": "python3-setproctitle",
    "pymap3d": "python3-pymap3d",  # the sensors' geodesy (ship_sensors.geodesy)
    "mcap": None,
    # the sweep (ship_sweep.execution): no key in that copy of python.yaml for any of them
    # (no python3-dask, python3-distributed nor python3-pyarrow, nor a -pip key)
    "dask": None,
    "distributed": None,
    "pyarrow": None,
    # the allocation's QP solvers (ship_controller.allocation): daqp pinned, quadprog and osqp
    # used if installed; none has a key in that copy of python.yaml
    "daqp": None,
    # the live view (ship_recorder.live_view): no key for the Foxglove SDK
    "foxglove": None,
    "quadprog": None,
    "osqp": None,
}
# ROS packages are their own keys.
ROS = {"rclpy", "builtin_interfaces", "rcl_interfaces", "launch", "launch_ros"}
RUN_TAGS = {"depend", "exec_depend"}
TEST_TAGS = RUN_TAGS | {"test_depend"}


def manifest(package: str) -> tuple[dict[str, set[str]], str]:
    """({key: tags it is declared with}, the raw text, for the comments)."""
    path = SRC / package / "package.xml"
    root = ET.parse(path).getroot()
    assert root.get("format") == "3", f"{path}: package format must be 3"
    assert root.findtext("name") == package, f"{path}: <name> is not {package}"
    tags: dict[str, set[str]] = {}
    for element in root:
        if element.tag.endswith("depend"):
            tags.setdefault(element.text.strip(), set()).add(element.tag)
    return tags, path.read_text()


def imported_modules(files: list[Path]) -> dict[str, set[str]]:
    """{top-level module: files importing it}, absolute imports only (relative ones stay inside)."""
    found: dict[str, set[str]] = {}
    for path in files:
        for node in ast.walk(ast.parse(path.read_text(), str(path))):
            if isinstance(node, ast.Import):
                names = [alias.name for alias in node.names]
            elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                names = [node.module]
            else:
                continue
            for name in names:
                where = path.relative_to(SRC) if path.is_relative_to(SRC) else path
                found.setdefault(name.split(".")[0], set()).add(str(where))
    return found


def required_key(module: str, package: str) -> str | None:
    """The key an import needs, "" for none (stdlib, the package itself); KeyError if unmapped."""
    if module in sys.stdlib_module_names or module == package or module == "__future__":
        return ""
    if module in PACKAGES or module in ROS or module.endswith("_msgs"):
        return module
    return THIRD_PARTY[module]


def python_files(package: str, part: str) -> list[Path]:
    return sorted((SRC / package / part).rglob("*.py"))


def check(package: str, files: list[Path], allowed_tags: set[str]) -> list[str]:
    tags, text = manifest(package)
    problems = []
    for module, where in sorted(imported_modules(files).items()):
        try:
            key = required_key(module, package)
        except KeyError:
            problems.append(f"{module} (in {sorted(where)}) has no rosdep key in this test's table")
            continue
        if key is None:
            if not re.search(rf"<!--[^>]*\b{module}\b[^>]*-->", text):
                problems.append(f"{module} has no rosdep key: package.xml must say so in a comment")
        elif key and not tags.get(key, set()) & allowed_tags:
            problems.append(f"{module} (in {sorted(where)}) needs <{'|'.join(sorted(allowed_tags))}>{key}")
    return problems


def test_every_package_is_checked():
    assert PACKAGES == sorted(
        ["ship_graph", "ship_plant", "ship_controller", "ship_disturbance", "ship_recorder"]
        + ["ship_sensors", "ship_analysis", "ship_sweep", "ship_bringup"]
    )


@pytest.mark.parametrize("package", PACKAGES)
def test_every_import_of_the_package_code_is_a_run_dependency(package):
    files = python_files(package, package)
    assert files, f"no Python files in {package}/{package}"
    assert check(package, files, RUN_TAGS) == []


def test_every_import_of_the_launch_files_is_a_run_dependency():
    files = python_files("ship_bringup", "launch")
    assert files, "no launch files in ship_bringup/launch"
    assert check("ship_bringup", files, RUN_TAGS) == []


@pytest.mark.parametrize("package", PACKAGES)
def test_every_import_of_the_tests_is_a_dependency(package):
    files = python_files(package, "test")
    assert files, f"no tests in {package}/test"
    assert check(package, files, TEST_TAGS) == []


def test_the_recorders_message_packages_are_run_dependencies():
    # recorder_node imports message modules by name (importlib) from the topic table, which
    # the import scan cannot see.
    from ship_recorder.run_topics import TOPIC_TYPES

    tags, _ = manifest("ship_recorder")
    missing = {t.split("/")[0] for t in TOPIC_TYPES.values()} - {k for k, v in tags.items() if v & RUN_TAGS}
    assert missing == set()


def test_the_check_finds_a_missing_dependency(tmp_path):
    # The test above could pass by finding nothing: an import of a mapped module the
    # manifest lacks must be reported.
    probe = tmp_path / "probe.py"
    probe.write_text("def f():\n    import hypothesis.strategies\n    from nav_msgs.msg import Odometry\n")
    problems = check("ship_disturbance", [probe], RUN_TAGS)
    assert any(p.startswith("hypothesis ") and "python3-hypothesis" in p for p in problems)
    assert not any(p.startswith("nav_msgs ") for p in problems)  # declared there
    probe.write_text("import not_a_known_module\n")
    assert "no rosdep key in this test's table" in check("ship_plant", [probe], RUN_TAGS)[0]
