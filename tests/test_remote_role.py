"""One role of a run in a process of its own (`ship-sim node`), the rest with `ship-sim run --remote`,
on one host (LOCALHOST): the bag equals the one-process run's; --discovery reaches every node; a role
that never comes is named with the domain and the discovery; bad options are one line."""

from __future__ import annotations

import os
import re
import select
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml
from test_faults import _messages

from ship_bringup.discovery import DiscoveryError, parse_discovery
from ship_bringup.runner import run
from ship_bringup.scenario import load_scenario

VENV_BIN = Path(sys.executable).parent
SHIP_SIM = str(VENV_BIN / "ship-sim")
PACKAGED = load_scenario("paper_uncertain_compensated").path
DURATION = 2.0  # simulated s: 201 steps


def short_scenario(folder: Path, **plant: object) -> Path:
    """The compensated paper scenario with plant parameters replaced (a file both sides read)."""
    document = yaml.safe_load(PACKAGED.read_text())
    document["/**/plant"]["ros__parameters"].update({"duration": DURATION, **plant})
    path = folder / "scenario.yaml"
    path.write_text(yaml.safe_dump(document))
    return path


def read_until(process: subprocess.Popen, pattern: str, timeout: float) -> re.Match:
    """Read process's stdout line by line until pattern matches (or fail after timeout)."""
    deadline = time.monotonic() + timeout
    seen = []
    while time.monotonic() < deadline:
        ready, _, _ = select.select([process.stdout], [], [], max(0.0, deadline - time.monotonic()))
        if not ready:
            break
        line = process.stdout.readline()
        if not line:
            break
        seen.append(line)
        if match := re.search(pattern, line):
            return match
    raise AssertionError(f"no {pattern!r} within {timeout} s in: {''.join(seen)!r}")


def start_run(argv: list[str], popen=subprocess.Popen, **kwargs) -> tuple[subprocess.Popen, int]:
    """`ship-sim run ...` started, and the domain it announced."""
    process = popen(
        [SHIP_SIM, "run", *argv], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, **kwargs
    )
    domain = int(read_until(process, r"on ROS_DOMAIN_ID (\d+)", 120.0).group(1))
    return process, domain


def simulation(bag: Path) -> list:
    """The bag's messages but /diagnostics (status, not simulation output: see test_faults)."""
    return [m for m in _messages(bag) if m[0] != "/diagnostics"]


@pytest.fixture(scope="module")
def scenario_file(tmp_path_factory) -> Path:
    """The short scenario, one file for the module: its scenario checks are cached after the first."""
    return short_scenario(tmp_path_factory.mktemp("scenario"))


@pytest.fixture(scope="module")
def one_host_bag(scenario_file, tmp_path_factory) -> Path:
    folder = tmp_path_factory.mktemp("one_host")
    result = run(load_scenario(str(scenario_file)), folder / "run")
    assert result.ok, result.failures
    return folder / "run" / "bag"


def test_a_remote_controller_in_its_own_process_gives_the_one_host_bag(tmp_path, scenario_file, one_host_bag):
    scenario = scenario_file
    runner, domain = start_run(
        [
            str(scenario),
            "--remote",
            "controller",
            "--out",
            str(tmp_path / "run"),
            "--no-analyze",
            "--discovery",
            "localhost",
        ]
    )
    node = subprocess.run(
        [
            SHIP_SIM,
            "node",
            "controller",
            str(scenario),
            "--domain-id",
            str(domain),
            "--out",
            str(tmp_path / "node"),
        ],
        capture_output=True,
        text=True,
        timeout=120,
    )
    out, err = runner.communicate(timeout=120)
    assert runner.returncode == 0, err
    assert node.returncode == 0, node.stderr
    assert "the run's plant ended: exit code 0: reached its duration" in node.stdout
    reference = simulation(one_host_bag)
    assert sum(1 for m in reference if m[0] == "/ship/control/wrench") == 201
    assert simulation(tmp_path / "run" / "bag") == reference


def test_discovery_reaches_every_node_process_of_the_run(tmp_path, monkeypatch):
    # started afresh: a process forked by the fork server rewrites its argv area (setproctitle),
    # which takes the space of its initial environment, and /proc/PID/environ is then unreadable
    monkeypatch.setenv("SHIP_SIM_FORKSERVER", "0")
    environments = {}

    def read_environments(processes, _domain):
        for name, process in processes.items():
            text = Path(f"/proc/{process.popen.pid}/environ").read_bytes().split(b"\0")
            environments[name] = dict(e.decode().split("=", 1) for e in text if b"=" in e)

    before = {k: os.environ.get(k) for k in ("ROS_AUTOMATIC_DISCOVERY_RANGE", "ROS_STATIC_PEERS")}
    result = run(
        load_scenario(str(short_scenario(tmp_path, duration=0.5))),
        tmp_path / "run",
        on_started=read_environments,
        discovery=parse_discovery("peers:127.0.0.1"),
    )
    assert result.ok, result.failures
    assert set(environments) == {"plant", "controller", "disturbance", "recorder"}
    for name, env in environments.items():
        assert env["ROS_AUTOMATIC_DISCOVERY_RANGE"] == "LOCALHOST", name
        assert env["ROS_STATIC_PEERS"] == "127.0.0.1", name
    assert {k: os.environ.get(k) for k in before} == before  # the runner's own environment restored


def test_a_remote_role_that_never_comes_is_named_with_domain_and_discovery(tmp_path):
    scenario = short_scenario(tmp_path, startup_timeout=2.0)
    runner, domain = start_run(
        [
            str(scenario),
            "--remote",
            "disturbance",
            "--out",
            str(tmp_path / "run"),
            "--no-analyze",
            "--discovery",
            "subnet",
        ]
    )
    out, err = runner.communicate(timeout=120)
    assert runner.returncode == 1
    assert (
        f"--remote disturbance: the remote disturbance did not appear on ROS_DOMAIN_ID {domain} within "
        "startup_timeout = 2 s (--discovery subnet: ROS_AUTOMATIC_DISCOVERY_RANGE=SUBNET); start it on its "
        f"host with: ship-sim node disturbance {scenario} --domain-id {domain} --discovery subnet" in err
    ), err
    failures = [line for line in err.splitlines() if "failed" in line]
    assert len(failures) == 1, err  # one line: the plant's, naming the role (the controller came)
    assert (tmp_path / "run" / "bag" / "metadata.yaml").exists()  # the recorder closed its bag


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (
            ["run", "S", "--discovery", "multicast"],
            "--discovery multicast: expected localhost, subnet or peers:",
        ),
        (["run", "S", "--discovery", "peers:"], "--discovery peers:: peers: needs hosts"),
        (["run", "S", "--discovery", "peers:10.0.0.300"], "'10.0.0.300' is no host name or IP address"),
        (["run", "S", "--remote", "plant"], "--remote plant: runs elsewhere only as a client of the plant"),
        (
            ["run", "S", "--remote", "controller", "--remote", "controller"],
            "--remote controller: given twice",
        ),
        (
            ["run", "S", "--remote", "controller", "--node", "controller=examples/byo_controller.py"],
            "--remote controller: 'controller' is also a program of yours (--node)",
        ),
        (
            ["node", "plant", "S", "--domain-id", "5"],
            "node plant: only a client of the plant runs apart from it",
        ),
        (["node", "controller", "S"], "--domain-id: give the run's ROS_DOMAIN_ID"),
        (["node", "controller", "S", "--domain-id", "5", "--discovery", "lan"], "--discovery lan: expected"),
    ],
)
def test_bad_options_are_one_line_naming_the_option_and_nothing_is_written(tmp_path, argv, message):
    argv = [str(PACKAGED) if a == "S" else a for a in argv]
    out = tmp_path / "out"
    done = subprocess.run(
        [SHIP_SIM, *argv, "--out", str(out)],
        capture_output=True,
        text=True,
        timeout=120,
        cwd=Path(__file__).resolve().parents[1],
        env={k: v for k, v in os.environ.items() if k != "ROS_DOMAIN_ID"},
    )
    assert done.returncode == 2, done.stderr
    assert done.stderr.count("\n") == 1 and message in done.stderr, done.stderr
    assert not out.exists()


def test_parse_discovery_maps_onto_jazzys_variables():
    assert parse_discovery("localhost").environment() == {
        "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST",
        "ROS_STATIC_PEERS": None,
    }
    assert parse_discovery("Subnet").environment()["ROS_AUTOMATIC_DISCOVERY_RANGE"] == "SUBNET"
    peers = parse_discovery("peers:10.1.2.3,ship-pc.local,fe80::1")
    assert peers.environment() == {
        "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST",
        "ROS_STATIC_PEERS": "10.1.2.3;ship-pc.local;fe80::1",
    }
    assert peers.option == "peers:10.1.2.3,ship-pc.local,fe80::1"
    for bad in ("", "off", "peers", "peers:a b", "subnet:x", "peers:-x"):
        with pytest.raises(DiscoveryError, match="--discovery"):
            parse_discovery(bad)
