"""docker/ and .dockerignore, checked without a Docker engine (none on the project's machines).

The files are parsed (compose as YAML, the Dockerfile's instructions as text), and the
entrypoint is run with bash against stand-in setup files and a stand-in `python3` that
reports its PID and arguments: a PID equal to the script's proves the `exec`.
"""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest
import yaml

ROOT = Path(__file__).resolve().parents[3]
DOCKER = ROOT / "docker"
ENTRYPOINT = DOCKER / "entrypoint.sh"
NODES = {
    "plant_node": "ship_plant.plant_node",
    "controller_node": "ship_controller.controller_node",
    "disturbance_node": "ship_disturbance.disturbance_node",
    "recorder_node": "ship_recorder.recorder_node",
}
WORKDIR = "/opt/ship_sil"


def dockerfile() -> dict[str, list[str]]:
    """{instruction: [its arguments, one entry per occurrence]}, continuation lines joined."""
    text = re.sub(r"\\\n", " ", (DOCKER / "Dockerfile").read_text())
    found: dict[str, list[str]] = {}
    for line in text.splitlines():
        if line.strip() and not line.lstrip().startswith("#"):
            instruction, _, rest = line.strip().partition(" ")
            found.setdefault(instruction.upper(), []).append(rest.strip())
    return found


def compose_services() -> dict[str, dict]:
    # safe_load resolves the `<<: *node` merge keys: what each service really gets
    return yaml.safe_load((DOCKER / "compose.yaml").read_text())["services"]


def test_dockerignore_keeps_local_state_out_of_the_build_context():
    lines = {line.strip().rstrip("/") for line in (ROOT / ".dockerignore").read_text().splitlines()}
    assert {".venv", "runs", "ros2_ws/build", "ros2_ws/install", "ros2_ws/log", ".git"} <= lines


def test_every_compose_service_runs_under_init_and_through_the_entrypoint():
    services = compose_services()
    assert set(services) == {"recorder", "disturbance", "controller", "plant"}
    for name, service in services.items():
        assert service.get("init") is True, f"service {name}: init must be true"
        assert service["command"][0] == f"{name}_node", f"service {name}: {service['command']}"
        assert "ros2" not in service["command"], f"service {name}: ros2 run does not forward signals"
        assert f"../runs:{WORKDIR}/runs" in service["volumes"], f"service {name}: runs volume"


def test_the_compose_recorder_gets_a_new_folder_from_the_entrypoint():
    command = compose_services()["recorder"]["command"]
    assert not any(arg.startswith("output_dir:=") for arg in command), command


def test_the_dockerfile_runs_ship_sim_into_a_new_folder_of_the_volume():
    instructions = dockerfile()
    assert json.loads(instructions["ENTRYPOINT"][-1]) == ["/entrypoint.sh"]
    cmd = json.loads(instructions["CMD"][-1])  # exec form: no shell between docker and the entrypoint
    assert cmd[:2] == ["ship-sim", "run"] and "--out" not in cmd, cmd
    # ship-sim run without --out writes runs/<scenario>-<time> under the working directory
    assert instructions["WORKDIR"][-1] == WORKDIR
    assert instructions["VOLUME"] == [f"{WORKDIR}/runs"]
    assert not any("ros2 run" in line for lines in instructions.values() for line in lines)


def test_the_image_compiles_the_kernels_of_the_installed_workspace():
    runs = dockerfile()["RUN"]
    build = next(i for i, line in enumerate(runs) if "scripts/build_workspace.sh" in line)
    compile_step = next(i for i, line in enumerate(runs) if "scripts/compile_kernels.py" in line)
    assert compile_step > build and "ros2_ws/install/setup.bash" in runs[compile_step], runs


def _pinned_requirements() -> dict[str, str]:
    pins = {}
    for line in (ROOT / "requirements.txt").read_text().splitlines():
        match = re.match(r"^([A-Za-z0-9_.-]+)==([^\s;]+)", line)
        if match:
            pins[match[1].lower()] = match[2]
    return pins


def test_the_image_installs_every_rosdep_key_and_pip_package_the_manifests_name():
    run = " ".join(dockerfile()["RUN"])
    apt = set(re.findall(r"\bpython3-[a-z0-9.-]+", run.split("pip3 install")[0]))
    keys = set()
    for manifest in ROOT.glob("src/ship_*/package.xml"):
        keys |= {e.text.strip() for e in ET.parse(manifest).getroot() if e.tag.endswith("depend")}
    pip = dict(re.findall(r"\b([a-z0-9_-]+)==([^\s]+)", run.split("pip3 install")[1]))
    pip_keys = {k for k in keys if k.startswith("python3-") and k.endswith("-pip")}
    assert {k for k in keys if k.startswith("python3-")} - pip_keys <= apt
    # a -pip key (python3-rosbags-pip) is a pip package; mcap, daqp and the sweep's libraries
    # have no rosdep key (see the package.xml comments): pip, at the pinned version
    assert {k[len("python3-") : -len("-pip")] for k in pip_keys} <= set(pip)
    pins = _pinned_requirements()
    assert {"rosbags", "mcap", "daqp", "dask", "distributed", "pyarrow"} <= set(pip)
    assert {name: pins.get(name) for name in pip} == pip


@pytest.fixture
def entrypoint(tmp_path):
    """Run docker/entrypoint.sh with stand-ins; returns (script PID, what python3 was given)."""
    (tmp_path / "setup.bash").write_text("export SETUP_SOURCED=1\n")
    bin_dir = tmp_path / "bin"
    bin_dir.mkdir()
    report = tmp_path / "report.json"
    stand_in = bin_dir / "python3"
    stand_in.write_text(
        f"#!{sys.executable}\n"
        "import json, os, sys\n"
        f"json.dump({{'pid': os.getpid(), 'argv': sys.argv[1:], 'sourced': os.environ.get('SETUP_SOURCED')}},"
        f" open({str(report)!r}, 'w'))\n"
    )
    stand_in.chmod(0o755)

    def run(*args: str, **env: str) -> tuple[int, dict]:
        inherited = {k: v for k, v in os.environ.items() if k != "SHIP_RUN_NAME"}
        environment = {
            **inherited,
            "PATH": f"{bin_dir}:{os.environ['PATH']}",
            "SHIP_ROS_SETUP": str(tmp_path / "setup.bash"),
            "SHIP_WORKSPACE_SETUP": str(tmp_path / "setup.bash"),
            **env,
        }
        process = subprocess.Popen(["bash", str(ENTRYPOINT), *args], env=environment)
        assert process.wait(timeout=30) == 0
        return process.pid, json.loads(report.read_text())

    return run


@pytest.mark.parametrize("node,module", NODES.items())
def test_the_entrypoint_execs_each_node_as_python_m(entrypoint, node, module):
    pid, seen = entrypoint(node, "--ros-args", "-p", "output_dir:=/x/bag")
    assert seen["pid"] == pid, "the node must replace the script (exec), or SIGTERM stops at bash"
    assert seen["argv"] == ["-m", module, "--ros-args", "-p", "output_dir:=/x/bag"]
    assert seen["sourced"] == "1"


def test_the_entrypoint_execs_ship_sim_with_its_arguments(entrypoint):
    pid, seen = entrypoint("ship-sim", "run", "paper_nominal")
    assert seen["pid"] == pid
    assert seen["argv"] == ["-m", "ship_bringup.cli", "run", "paper_nominal"]


def test_the_recorder_without_output_dir_gets_a_new_folder_per_start(entrypoint):
    _, seen = entrypoint("recorder_node", "--ros-args", "-r", "__ns:=/ship")
    assert seen["argv"][:5] == ["-m", "ship_recorder.recorder_node", "--ros-args", "-r", "__ns:=/ship"]
    assert seen["argv"][5:7] == ["--ros-args", "-p"]
    assert re.fullmatch(rf"output_dir:={WORKDIR}/runs/compose-\d{{8}}-\d{{6}}/bag", seen["argv"][7])
    _, named = entrypoint("recorder_node", SHIP_RUN_NAME="trial-3")
    assert named["argv"][-1] == f"output_dir:={WORKDIR}/runs/trial-3/bag"


def test_the_entrypoint_without_a_command_says_so(tmp_path):
    setup = tmp_path / "setup.bash"
    setup.write_text("")
    env = {**os.environ, "SHIP_ROS_SETUP": str(setup), "SHIP_WORKSPACE_SETUP": str(setup)}
    result = subprocess.run(["bash", str(ENTRYPOINT)], env=env, capture_output=True, text=True, timeout=30)
    assert result.returncode == 2 and "no command" in result.stderr
