"""A run on three hosts: plant and recorder on A, the controller on B, the disturbance on C, each host a
Linux network namespace of its own (tests/netns.py) joined by a bridge: real DDS over real network
stacks.  The bag equals the one-host bag, with multicast discovery and with static peers and no
multicast; B's link taken down mid-run ends the run with the plant naming the controller, the bag
kept, nothing left running on any host."""

from __future__ import annotations

import re
import subprocess
import time
from pathlib import Path

import netns
import pytest
from test_remote_role import SHIP_SIM, one_host_bag, read_until, scenario_file, short_scenario, simulation

from ship_analysis.analysis import read_bag

__all__ = ["one_host_bag", "scenario_file"]  # the module fixtures, shared with test_remote_role


@pytest.fixture
def network():
    try:
        with netns.hosts() as hosts:
            yield hosts
    except netns.NetnsUnavailableError as exc:
        pytest.skip(f"no network namespaces here: {exc}")


def start_run(host: netns.Host, argv: list[str]) -> tuple[subprocess.Popen, int]:
    process = host.popen([SHIP_SIM, "run", *argv], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    return process, int(read_until(process, r"on ROS_DOMAIN_ID (\d+)", 120.0).group(1))


def start_node(host: netns.Host, role: str, scenario: Path, domain: int, discovery: str, out: Path):
    argv = [SHIP_SIM, "node", role, str(scenario), "--domain-id", str(domain), "--discovery", discovery]
    return host.popen(argv + ["--out", str(out)], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def finish(process: subprocess.Popen, timeout: float = 120.0) -> tuple[int, str, str]:
    try:
        out, err = process.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        process.kill()
        out, err = process.communicate(timeout=10)
        raise AssertionError(f"still running after {timeout} s: {out}\n{err}") from None
    return process.returncode, out, err


def nothing_left(network: netns.Network) -> dict[str, list[int]]:
    """The processes still in each host, after at most 5 s (a node's own teardown)."""
    deadline = time.monotonic() + 5.0
    while True:
        left = {name: host.pids() for name, host in network.hosts.items()}
        if not any(left.values()) or time.monotonic() > deadline:
            return {name: pids for name, pids in left.items() if pids}
        time.sleep(0.1)


def real_time_factor(stdout: str) -> float:
    return float(re.search(r"real-time factor ([\d.]+)", stdout).group(1))


def three_host_run(
    network, scenario: Path, tmp_path, discovery_a: str, discovery_bc: str
) -> tuple[str, Path]:
    """plant + recorder on A, controller on B, disturbance on C; A's stdout and the bag."""
    a, b, c = network["A"], network["B"], network["C"]
    runner, domain = start_run(
        a,
        [str(scenario), "--remote", "controller", "--remote", "disturbance", "--discovery", discovery_a]
        + ["--out", str(tmp_path / "run"), "--no-analyze"],
    )
    controller = start_node(b, "controller", scenario, domain, discovery_bc, tmp_path / "b")
    disturbance = start_node(c, "disturbance", scenario, domain, discovery_bc, tmp_path / "c")
    code, out, err = finish(runner)
    assert code == 0, err
    for name, node in (("controller", controller), ("disturbance", disturbance)):
        node_code, node_out, node_err = finish(node)
        assert node_code == 0, (name, node_out, node_err)
        assert "the run's plant ended: exit code 0: reached its duration" in node_out, node_out
    assert not nothing_left(network)
    return out, tmp_path / "run" / "bag"


def test_three_hosts_on_multicast_discovery_give_the_one_host_bag(
    network, tmp_path, scenario_file, one_host_bag
):
    out, bag = three_host_run(network, scenario_file, tmp_path, "subnet", "subnet")
    assert simulation(bag) == simulation(one_host_bag)
    print(f"three hosts, subnet: real-time factor {real_time_factor(out)}")


def test_three_hosts_on_static_peers_without_multicast_give_the_one_host_bag(
    network, tmp_path, scenario_file, one_host_bag
):
    for host in network.hosts.values():
        host.multicast_off()  # no host can join a multicast group: SPDP multicast reaches none
    a, b, c = network["A"], network["B"], network["C"]
    out, bag = three_host_run(
        network, scenario_file, tmp_path, f"peers:{b.address},{c.address}", f"peers:{a.address}"
    )
    assert simulation(bag) == simulation(one_host_bag)
    print(f"three hosts, peers: real-time factor {real_time_factor(out)}")


def test_without_multicast_subnet_discovery_finds_no_remote_host(network, tmp_path):
    """The check the test above needs: with multicast off, subnet discovery alone connects nothing."""
    for host in network.hosts.values():
        host.multicast_off()
    scenario = short_scenario(tmp_path, startup_timeout=3.0)
    runner, domain = start_run(
        network["A"],
        [str(scenario), "--remote", "controller", "--discovery", "subnet", "--out", str(tmp_path / "run")]
        + ["--no-analyze"],
    )
    node = start_node(network["B"], "controller", scenario, domain, "subnet", tmp_path / "b")
    code, _, err = finish(runner)
    assert code == 1 and "the remote controller did not appear on ROS_DOMAIN_ID" in err, err
    node.terminate()  # it waits --startup-timeout for a plant it cannot see
    node_code, _, node_err = finish(node)
    assert node_code == 143, node_err
    assert not nothing_left(network)


def test_a_host_whose_link_goes_down_mid_run_ends_it_naming_the_controller(network, tmp_path):
    scenario = short_scenario(tmp_path, duration=30.0, input_timeout=0.5, max_missing_steps=3)
    a, b, c = network["A"], network["B"], network["C"]
    runner, domain = start_run(
        a,
        [str(scenario), "--remote", "controller", "--remote", "disturbance", "--discovery", "subnet"]
        + ["--out", str(tmp_path / "run"), "--no-analyze"],
    )
    controller = start_node(b, "controller", scenario, domain, "subnet", tmp_path / "b")
    disturbance = start_node(c, "disturbance", scenario, domain, "subnet", tmp_path / "c")
    read_until(controller, r"the run is stepping", 120.0)
    time.sleep(1.5)  # a few simulated seconds of lockstep across the hosts
    b.link(up=False)
    code, _, err = finish(runner)
    assert code == 1, err
    plant_line = next(line for line in err.splitlines() if "node 'plant' failed" in line)
    assert "consecutive steps without an accepted wrench on /ship/control/wrench" in plant_line, err
    assert "that input comes from the remote controller (--remote controller" in plant_line, err
    assert "node 'recorder' failed" not in err, err
    data = read_bag(tmp_path / "run" / "bag")  # closed by the recorder and readable
    assert 1.0 < data.odom.t[-1] < 30.0, data.odom.t[-1]
    node_code, _, node_err = finish(controller)
    assert node_code == 1 and "the run's /clock has been silent for" in node_err, node_err
    node_code, node_out, node_err = finish(disturbance)  # it saw the plant end
    assert node_code == 0 and "the run's plant ended: exit code 7" in node_out, (node_out, node_err)
    assert not nothing_left(network)
