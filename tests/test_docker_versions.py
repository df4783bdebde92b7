"""The Docker image's default run works with the library versions the image gets.

No Docker engine runs here, so a venv stands in for the image: the versions Ubuntu noble's
apt packages give (the Dockerfile's `noble-versions:` line), the Dockerfile's pip pins, and
the ROS wheels standing in for the image's ROS.  In it, the image's own command
(`python3 -m ship_bringup.cli run paper_uncertain_compensated`, what docker/entrypoint.sh
execs) runs on the sources (PYTHONPATH, as the workspace's install puts them on the path),
and its numbers are compared with the same run in this project's venv.  Slow (a venv of
about 40 wheels, kept in ~/.cache/ship_sil/ per set of pins, and a numba compile: 3-4 min
the first time, about 2 min after), so it is one test.
"""

from __future__ import annotations

import hashlib
import json
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
DOCKERFILE = (ROOT / "docker" / "Dockerfile").read_text()
PIN = re.compile(r"[A-Za-z0-9_.-]+==[A-Za-z0-9_.+-]+")


def noble_versions() -> list[str]:
    (line,) = re.findall(r"^# noble-versions: (.*)$", DOCKERFILE, re.MULTILINE)
    return PIN.findall(line)


def pip_pins() -> list[str]:
    """The pins of the Dockerfile's `pip3 install` (with its continuation lines)."""
    (command,) = re.findall(r"pip3 install ((?:.*\\\n)*.*)", DOCKERFILE)
    return PIN.findall(command)


def ros_wheels() -> list[str]:
    lines = (ROOT / "requirements.txt").read_text().splitlines()
    return [line for line in lines if line.startswith("ros-jazzy-")]


def test_the_dockerfile_names_every_library_the_image_installs_from_apt():
    pinned = {pin.split("==")[0].lower() for pin in noble_versions()}
    (command,) = re.findall(r"apt-get install (.*?)&& rm", DOCKERFILE, re.DOTALL)
    apt = set(re.findall(r"python3-([a-z0-9]+)", command)) - {"pip", "pytest", "hypothesis"}
    assert apt == {"numpy", "numba", "scipy", "sympy", "matplotlib", "yaml", "setproctitle", "pymap3d"}
    assert pinned == (apt - {"yaml"}) | {"pyyaml"}
    assert {"rosbags", "dask", "distributed", "pyarrow", "foxglove-sdk"} <= {
        p.split("==")[0] for p in pip_pins()
    }


def _run(python: str, out: Path, env: dict[str, str]) -> dict:
    """ship-sim's run on a free domain of its own (ROS_DOMAIN_ID unset), as the image's default."""
    result = subprocess.run(
        [python, "-m", "ship_bringup.cli", "run", "paper_uncertain_compensated", "--duration", "1.0"]
        + ["--out", str(out)],
        env={k: v for k, v in env.items() if k != "ROS_DOMAIN_ID"},
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert result.returncode == 0, result.stdout[-2000:] + result.stderr[-2000:]
    return json.loads((out / "metrics.json").read_text())


def noble_venv() -> Path:
    """A venv of noble's versions, the Dockerfile's pip pins and the ROS wheels: built once per set
    of pins into ~/.cache/ship_sil/ (about 2 min; built aside and renamed, so a build that was
    stopped is never reused)."""
    pins = noble_versions() + pip_pins() + ros_wheels()
    key = hashlib.sha256(" ".join(pins).encode()).hexdigest()[:16]
    venv = Path.home() / ".cache" / "ship_sil" / f"noble-venv-{key}"
    if (venv / "bin" / "python").exists():
        return venv
    building = venv.with_name(venv.name + f".building-{os.getpid()}")
    shutil.rmtree(building, ignore_errors=True)
    subprocess.run([sys.executable, "-m", "venv", str(building)], check=True, timeout=120)
    install = subprocess.run(
        [str(building / "bin" / "python"), "-m", "pip", "install", "--quiet", "--disable-pip-version-check"]
        + pins,
        capture_output=True,
        text=True,
        timeout=900,
    )
    assert install.returncode == 0, install.stderr[-3000:]
    building.rename(venv)  # its scripts keep the old folder's name: only `python -m` is used
    return venv


def test_the_images_default_run_works_with_noble_versions_and_gives_the_same_numbers(tmp_path):
    python = str(noble_venv() / "bin" / "python")
    got = subprocess.run(
        [python, "-c", "import importlib.metadata as m, sys; print(*(m.version(n) for n in sys.argv[1:]))"]
        + [pin.split("==")[0] for pin in noble_versions()],
        capture_output=True,
        text=True,
        check=True,
    ).stdout.split()
    assert got == [pin.split("==")[1] for pin in noble_versions()]  # pip kept noble's versions

    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(str(p) for p in sorted((ROOT / "src").glob("ship_*")))
    # numba 0.59's kernels beside that venv, not in the source tree's cache of this venv's numba
    # (kept between runs; a clean clone's sources are new to it and compile again, in the check)
    env["NUMBA_CACHE_DIR"] = str(Path(python).parent.parent / "numba-cache")
    # the image compiles its kernels when it is built (docker/Dockerfile): so here
    compiled = subprocess.run(
        [python, str(ROOT / "scripts" / "compile_kernels.py")],
        env=env,
        capture_output=True,
        text=True,
        timeout=900,
    )
    assert compiled.returncode == 0, compiled.stderr[-3000:]
    noble = _run(python, tmp_path / "noble-run", env)
    ours = _run(sys.executable, tmp_path / "our-run", dict(os.environ))
    assert noble["messages"] == ours["messages"]
    for metric in ("roll_error", "path_error", "control/wrench_norm"):
        for key, value in ours[metric].items():
            if isinstance(value, float):
                assert noble[metric][key] == pytest.approx(value, rel=1e-6, abs=1e-12), (metric, key)
