"""The life of `ship-sim run` over real DDS: signals to the runner, the runner killed, the plant
stopped early, bad input refused before any node starts, a node program of the user's."""

from __future__ import annotations

import contextlib
import hashlib
import json
import os
import re
import resource
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml
from lockstep_client import when_clock_passes
from rosbags.rosbag2 import Reader

from ship_bringup.processes import DomainLock
from ship_bringup.runner import run
from ship_bringup.scenario import load_scenario

SCENARIO = "paper_uncertain_compensated"
CLI = [sys.executable, "-m", "ship_bringup.cli"]
NODES = {"plant", "controller", "disturbance", "recorder"}
GONE_WITHIN_S = 30.0  # measured 3-20 s here (docs/running.md): the recorder drains up to 10 s, acks wait 5 s


def node_pids(out: Path) -> dict[int, str]:
    """pid -> node name of every process whose stdout is a log file of this run."""
    logs = str(out / "logs") + os.sep
    found = {}
    for fd in Path("/proc").glob("[0-9]*/fd/1"):
        with contextlib.suppress(OSError):
            target = os.readlink(fd)
            if target.startswith(logs):
                found[int(fd.parts[2])] = Path(target).stem
    return found


def alive(pid: int) -> bool:
    """Running (a zombie, dead but not reaped by whoever adopted it, is not)."""
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except (OSError, IndexError):
        return False
    return state != "Z"


def wait_for(condition, timeout: float, poll: float = 0.1) -> bool:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if condition():
            return True
        time.sleep(poll)
    return condition()


def start_cli_run(out: Path, *extra: str) -> subprocess.Popen:
    return subprocess.Popen(
        [*CLI, "run", SCENARIO, "--duration", "600", "--out", str(out), "--no-analyze", *extra],
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
    )


def wait_until_recording(runner: subprocess.Popen, out: Path) -> None:
    """Until every node runs and the recorder records; then a little longer (the plant steps)."""
    log = out / "logs" / "recorder.log"
    assert (
        wait_for(lambda: log.exists() and "recording" in log.read_text(), 60.0) or runner.poll() is not None
    )
    assert runner.poll() is None, runner.communicate(timeout=10)[0]
    assert set(node_pids(out).values()) == NODES
    time.sleep(2.0)


def check_bag(out: Path) -> dict[str, int]:
    bag = out / "bag"
    metadata = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    with Reader(bag) as reader:
        counts = {c.topic: c.msgcount for c in reader.connections}
        assert sum(1 for _ in reader.messages()) == sum(counts.values())
    assert metadata["message_count"] == sum(counts.values())
    assert counts["/ship/odom"] > 10
    return counts


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGHUP])
def test_signal_to_the_runner_stops_every_node_and_closes_the_bag(tmp_path, sig):
    out = tmp_path / "run"
    runner = start_cli_run(out)
    try:
        wait_until_recording(runner, out)
        pids = node_pids(out)
        sent = time.monotonic()
        runner.send_signal(sig)
        output, _ = runner.communicate(timeout=60)
        stopped_in = time.monotonic() - sent
    finally:
        if runner.poll() is None:
            runner.kill()
    assert runner.returncode == 128 + sig, output
    assert f"interrupted ({sig.name})" in output and "the bag closed" in output, output
    assert "Traceback" not in output
    assert not node_pids(out) and not [pid for pid in pids if alive(pid)], (pids, output)
    print(f"{sig.name}: runner and every node gone {stopped_in:.1f} s after the signal")
    assert stopped_in < GONE_WITHIN_S, stopped_in
    counts = check_bag(out)
    assert abs(counts["/ship/control/wrench"] - counts["/ship/odom"]) <= 1  # the plant stopped first
    # the simulated time said is the plant's at its stop (its last /diagnostics), not up to a
    # simulated second before it
    said = float(re.search(r"at simulated t = ([0-9.]+) s", output).group(1))
    stopped = float(
        re.search(r"stopped at t = ([0-9.]+) s", (out / "logs" / "plant.log").read_text()).group(1)
    )
    assert said == pytest.approx(stopped, abs=0.006), (output, stopped)


def test_runner_killed_takes_every_node_with_it_and_the_bag_is_closed(tmp_path):
    out = tmp_path / "run"
    runner = start_cli_run(out)
    try:
        wait_until_recording(runner, out)
        pids = node_pids(out)
        killed = time.monotonic()
        runner.kill()  # SIGKILL: no handler, no clean-up of its own
        runner.wait(10)
        assert wait_for(lambda: not node_pids(out), GONE_WITHIN_S), node_pids(out)
        gone_in = time.monotonic() - killed
    finally:
        for pid in node_pids(out):
            with contextlib.suppress(OSError):
                os.kill(pid, signal.SIGKILL)
    assert not [pid for pid in pids if alive(pid)], pids
    print(f"SIGKILL of the runner: every node gone after {gone_in:.1f} s")
    assert gone_in < GONE_WITHIN_S
    check_bag(out)  # the recorder got SIGTERM (PR_SET_PDEATHSIG) and closed the bag
    assert "recorder: closed" in (out / "logs" / "recorder.log").read_text()


def _signal_plant_at(sim_time: float, sig=signal.SIGTERM):
    """An on_started hook: send sig to the plant once the run's /clock passes sim_time."""

    def hook(processes, domain_id):
        when_clock_passes(
            domain_id, sim_time, lambda _node, _executor: processes["plant"].popen.send_signal(sig)
        )

    return hook


def test_plant_stopped_early_fails_the_run_with_its_reason_and_time(tmp_path):
    result = run(load_scenario(SCENARIO), tmp_path / "run", duration=40.0, on_started=_signal_plant_at(3.5))
    assert not result.ok
    assert result.exit_codes["plant"] == 5, result.failures  # ship_graph.lifecycle.PLANT_EXIT_REASONS
    why = result.failures["plant"]
    assert "interrupted" in why and "of 40 s" in why, why
    t = float(re.search(r"simulated t = ([0-9.]+) s", why).group(1))
    # the time the plant stopped at, from its last /diagnostics (not the one a simulated second before)
    plant_log = (tmp_path / "run" / "logs" / "plant.log").read_text()
    stopped = float(re.search(r"stopped at t = ([0-9.]+) s", plant_log).group(1))
    assert 3.5 <= stopped < 4.0 and t == pytest.approx(stopped, abs=0.006), (why, stopped)
    assert set(result.failures) == {"plant"}  # the others were stopped cleanly
    check_bag(tmp_path / "run")


def test_cli_exits_non_zero_when_the_plant_stops_early_and_still_writes_metrics(tmp_path):
    out = tmp_path / "run"
    runner = subprocess.Popen(
        [*CLI, "run", SCENARIO, "--duration", "600", "--out", str(out)],
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
    )
    try:
        wait_until_recording(runner, out)
        plant = next(pid for pid, name in node_pids(out).items() if name == "plant")
        os.kill(plant, signal.SIGTERM)
        output, _ = runner.communicate(timeout=120)
    finally:
        if runner.poll() is None:
            runner.kill()
    assert runner.returncode == 1, output
    assert "node 'plant' failed: stopped at simulated t = " in output and "interrupted" in output, output
    assert "Traceback" not in output
    assert json.loads((out / "metrics.json").read_text())  # analysed all the same
    assert (out / "figures" / "path.png").stat().st_size > 0


# --- bad input: one line, exit 2, nothing started, nothing of an earlier run touched -------------


def snapshot(folder: Path) -> dict[str, str]:
    return {
        str(p.relative_to(folder)): hashlib.sha256(p.read_bytes()).hexdigest()
        for p in sorted(folder.rglob("*"))
        if p.is_file()
    }


@pytest.fixture(scope="module")
def earlier_run(tmp_path_factory):
    """A finished run's folder (a short one), and the hashes of all its files."""
    out = tmp_path_factory.mktemp("earlier") / "run"
    done = subprocess.run(
        [*CLI, "run", SCENARIO, "--duration", "1", "--out", str(out)], capture_output=True, timeout=180
    )
    assert done.returncode == 0, done.stderr
    return out, snapshot(out)


def cli(*args: str, timeout: float = 120, **kwargs) -> subprocess.CompletedProcess:
    return subprocess.run([*CLI, *args], capture_output=True, text=True, timeout=timeout, **kwargs)


def assert_refused(done: subprocess.CompletedProcess, message: str, code: int = 2) -> None:
    assert done.returncode == code, (done.stdout, done.stderr)
    assert "Traceback" not in done.stdout + done.stderr
    errors = [line for line in done.stderr.splitlines() if line]
    assert len(errors) == 1 and message in errors[0], done.stderr


@contextlib.contextmanager
def immutable(folder: Path):
    """A folder nobody may write into, root included (chattr +i): a read-only folder as root."""
    folder.mkdir(parents=True, exist_ok=True)
    if subprocess.run(["chattr", "+i", str(folder)], capture_output=True).returncode != 0:
        pytest.skip("chattr +i is not available here")
    try:
        yield folder
    finally:
        subprocess.run(["chattr", "-i", str(folder)], check=True)


def scenario_file(tmp_path: Path, old: str, new: str, name: str = "edited.yaml") -> Path:
    text = load_scenario(SCENARIO).path.read_text()
    assert old in text
    path = tmp_path / name
    path.write_text(text.replace(old, new, 1))
    return path


def test_reused_out_is_refused_and_the_earlier_run_untouched(earlier_run):
    out, before = earlier_run
    done = cli("run", SCENARIO, "--duration", "1", "--out", str(out))
    assert_refused(done, f"--out {out}: exists and is not empty")
    assert snapshot(out) == before


def test_two_runs_started_at_once_with_the_same_out_one_runs_the_other_is_refused(tmp_path):
    out = tmp_path / "same"
    cmd = [*CLI, "run", SCENARIO, "--duration", "2", "--no-analyze", "--out", str(out)]
    runs = [
        subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True) for _ in range(2)
    ]
    outputs = [run.communicate(timeout=180) for run in runs]
    codes = [run.returncode for run in runs]
    assert sorted(codes) == [0, 2], (codes, outputs)
    refused = outputs[codes.index(2)][1]
    # refused either by the claim (both passed the emptiness check) or by the check itself
    assert f"--out {out}: " in refused, refused
    assert "another run started writing it" in refused or "exists and is not empty" in refused, refused
    with Reader(out / "bag") as reader:  # the run that ran kept its bag whole
        odometry = [c for c in reader.connections if c.topic == "/ship/odom"]
        assert sum(c.msgcount for c in odometry) == 201


@pytest.mark.parametrize(
    "make,message",
    [
        (lambda tmp: ["run", str(tmp / "bad.yaml")], "not UTF-8 text (byte 0xff"),
        (
            lambda tmp: ["run", str(scenario_file(tmp, "    dt: 0.01", "    dtt: 0.01"))],
            "unknown parameter(s) dtt",
        ),
        (
            lambda tmp: ["run", str(scenario_file(tmp, "[3.095, 9.0, 0.0,", "[3.095, .nan, 0.0,"))],
            "node 'plant': parameter 'initial_pose': [3.095, nan",
        ),
        (
            lambda tmp: [
                "run",
                str(
                    scenario_file(
                        tmp,
                        "    dt: 0.01",
                        "    dt: 0.01\n    initial_velocity: [.inf, 0.0, 0.0, 0.0, 0.0, 0.0]",
                    )
                ),
            ],
            "parameter 'initial_velocity': [inf,",
        ),
        (lambda tmp: ["run", SCENARIO, "--domain-id", "233"], "--domain-id 233: outside 0-232"),
        (lambda tmp: ["run", SCENARIO, "--domain-id", "-1"], "--domain-id -1: outside 0-232"),
        (lambda tmp: ["run", SCENARIO, "--duration", "nan"], "--duration nan: needs a finite number"),
        (
            lambda tmp: ["run", SCENARIO, "--node", "autopilot=x.py"],
            "has no node 'autopilot' (its nodes: plant, controller, disturbance, recorder)",
        ),
        (lambda tmp: ["run", SCENARIO, "--node", f"controller={tmp / 'none.py'}"], "cannot read it"),
        (lambda tmp: ["run", SCENARIO, "--node", "controller=-m no_such_module"], "no module no_such_module"),
        (lambda tmp: ["run", SCENARIO, "--compose", ""], "--compose '': name the nodes"),
    ],
    ids=[
        "non-utf8",
        "unknown-parameter",
        "nan-pose",
        "inf-velocity",
        "domain-233",
        "domain-neg",
        "duration-nan",
        "node-unknown",
        "node-missing-file",
        "node-missing-module",
        "compose-empty",
    ],
)
def test_bad_run_input_is_one_line_before_anything_starts(tmp_path, earlier_run, make, message):
    (tmp_path / "bad.yaml").write_bytes(b"/**/plant:\n  ros__parameters:\n    dt: 0.01 \xff\n")
    out = tmp_path / "out"
    done = cli(*make(tmp_path), "--out", str(out))
    assert_refused(done, message)
    assert not out.exists()  # not even an empty folder
    assert snapshot(earlier_run[0]) == earlier_run[1]


def alias_bomb(levels: int = 9, width: int = 9) -> str:
    """A plant parameter of `levels` levels of `width` aliases each ("billion laughs"): a few
    hundred bytes that expand to width**levels values (9**9: 387 million)."""
    lines = ["/**/plant:", "  ros__parameters:", "    l0: &l0 [" + ", ".join(["0.0"] * width) + "]"]
    lines += [f"    l{i}: &l{i} [" + ", ".join([f"*l{i - 1}"] * width) + "]" for i in range(1, levels)]
    return "\n".join([*lines, f"    initial_pose: *l{levels - 1}", ""])


REFUSED_WITHIN_S = 5.0  # the CLI refuses a missing file in 0.4-0.5 s here, quiet; 2 s was missed at load 10


@pytest.mark.parametrize(
    "text,message",
    [
        (alias_bomb(), "parameter(s) 'l5', 'l6', 'l7', 'l8', 'initial_pose': each expands to more than"),
        (
            "/**/plant:\n  ros__parameters:\n    initial_pose: &p [1.0, *p]\n",
            "parameter 'initial_pose': contains itself",
        ),
        (
            "/**/plant:\n  ros__parameters:\n    wind: &w {speed: 1.0, again: *w}\n",
            "parameter 'wind.again': contains itself",
        ),
    ],
    ids=["billion-laughs", "list-in-itself", "map-in-itself"],
)
def test_a_yaml_alias_bomb_is_refused_at_once_naming_the_parameter(tmp_path, text, message):
    bomb = tmp_path / "bomb.yaml"
    bomb.write_text(text)
    out = tmp_path / "out"
    started = time.monotonic()
    try:  # on timeout subprocess.run kills the runner (SIGKILL: a run notes SIGTERM and goes on)
        done = cli("run", str(bomb), "--out", str(out), timeout=REFUSED_WITHIN_S)
    except subprocess.TimeoutExpired:
        pytest.fail(f"ship-sim run {bomb.name} still running after {REFUSED_WITHIN_S} s")
    print(f"refused in {time.monotonic() - started:.2f} s")
    assert_refused(done, f"scenario {bomb}: node 'plant': {message}")
    assert not out.exists()


def test_out_that_cannot_be_written_is_refused(tmp_path):
    (tmp_path / "a_file").write_text("mine")
    assert_refused(cli("run", SCENARIO, "--out", str(tmp_path / "a_file")), "is a file, not a folder")
    assert (tmp_path / "a_file").read_text() == "mine"
    assert_refused(
        cli("run", SCENARIO, "--out", "/proc/ship_sim_run"), "--out /proc/ship_sim_run: under /proc"
    )
    with immutable(tmp_path / "locked") as locked:
        for out in (locked, locked / "run"):  # the folder itself (empty), and one to create in it
            assert_refused(
                cli("run", SCENARIO, "--out", str(out)), f"--out {out}: cannot write into {locked}"
            )
        assert not any(locked.iterdir())


def test_domain_of_a_running_run_is_refused(tmp_path):
    with DomainLock() as lock:  # what a running run holds
        done = cli("run", SCENARIO, "--domain-id", str(lock.domain_id), "--out", str(tmp_path / "out"))
    assert_refused(
        done, f"--domain-id {lock.domain_id}: ROS_DOMAIN_ID {lock.domain_id} is in use by another run"
    )
    assert not (tmp_path / "out").exists()


def test_domain_above_101_warns_but_is_accepted(tmp_path):
    # a bad scenario stops it right after the domain is taken: the warning came first, no refusal of the id
    bad = scenario_file(tmp_path, "    dt: 0.01", "    dtt: 0.01")
    done = cli("run", str(bad), "--domain-id", "150", "--out", str(tmp_path / "out"))
    assert done.returncode == 2 and "Traceback" not in done.stderr
    lines = done.stderr.splitlines()
    assert "warning: --domain-id 150 is above 101" in lines[0] and "unknown parameter(s) dtt" in lines[1]


def test_analyze_and_compare_of_a_missing_or_unreadable_bag(tmp_path, earlier_run):
    garbage = tmp_path / "garbage"
    garbage.mkdir()
    (garbage / "metadata.yaml").write_text("rosbag2_bagfile_information: [1, 2\n")
    assert_refused(cli("analyze", str(tmp_path / "nope")), f"ship-sim analyze: no bag {tmp_path / 'nope'}")
    assert_refused(cli("analyze", str(garbage)), f"ship-sim analyze: cannot read bag {garbage}")
    done = cli("compare", str(earlier_run[0] / "bag"), str(tmp_path / "nope"), "--out", str(tmp_path / "cmp"))
    assert_refused(done, "ship-sim compare: no bag")
    assert_refused(cli("compare", str(garbage), "--out", str(tmp_path / "cmp")), "cannot read bag")
    assert not (tmp_path / "cmp").exists()
    assert snapshot(earlier_run[0]) == earlier_run[1]


def _small_file_limit():  # a full disk, as the analysis sees it: writes beyond 2 kB fail with EFBIG
    signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
    resource.setrlimit(resource.RLIMIT_FSIZE, (2048, 2048))


def test_figures_that_cannot_be_written_fail_the_analysis_and_leave_the_bag(tmp_path, earlier_run):
    bag = earlier_run[0] / "bag"
    bag_before = snapshot(bag)
    with immutable(tmp_path / "locked") as locked:
        assert_refused(
            cli("analyze", str(bag), "--out", str(locked)),
            f"cannot write the metrics and figures into {locked}",
            code=1,
        )
    full = cli("analyze", str(bag), "--out", str(tmp_path / "full"), preexec_fn=_small_file_limit)
    assert_refused(full, "File too large", code=1)
    assert snapshot(bag) == bag_before


# --- a node program of the user's ---------------------------------------------------------------

STAND_IN = '''"""A stand-in controller: zero wrenches for every odometry, default QoS, standard messages."""
import rclpy
from geometry_msgs.msg import WrenchStamped
from nav_msgs.msg import Odometry
from rclpy.executors import ExternalShutdownException

rclpy.init()
node = rclpy.create_node("controller")
pub = node.create_publisher(WrenchStamped, "control/wrench", 10)


def answer(odom):
    msg = WrenchStamped()
    msg.header.stamp = odom.header.stamp
    msg.header.frame_id = "base_link_frd"
    pub.publish(msg)


node.create_subscription(Odometry, "odom", answer, 10)
print("stand-in controller up in", node.get_namespace(), flush=True)
try:
    rclpy.spin(node)
except (KeyboardInterrupt, ExternalShutdownException):
    pass
'''


def test_node_option_refuses_the_plant_naming_the_nodes_it_takes(tmp_path):
    """The plant steps the run and its exit code decides it: a program of yours cannot be it."""
    script = tmp_path / "my_plant.py"
    script.write_text("import time\ntime.sleep(3600)\n")
    out = tmp_path / "run"
    try:  # before the check a run started and waited for the program (nothing printed for 100 s)
        done = cli("run", SCENARIO, "--node", f"plant={script}", "--out", str(out), timeout=30)
    except subprocess.TimeoutExpired:
        pytest.fail("ship-sim run --node plant=... still running after 30 s")
    assert_refused(done, f"--node plant={script}: the plant cannot be a program of yours")
    assert "--node takes controller, disturbance, recorder" in done.stderr
    assert not out.exists()


def test_node_option_runs_a_program_of_the_users_as_the_controller(tmp_path):
    script = tmp_path / "zero_controller.py"
    script.write_text(STAND_IN)
    # a parameter the packaged controller does not know: the user's node may want it
    scenario = scenario_file(tmp_path, "    compensation:", "    my_gain: 2.0\n    compensation:")
    refused = cli("run", str(scenario), "--out", str(tmp_path / "refused"))
    assert_refused(refused, "node 'controller': unknown parameter(s) my_gain")
    out = tmp_path / "run"
    started = time.monotonic()
    done = cli("run", str(scenario), "--duration", "2", "--out", str(out), "--node", f"controller={script}")
    took = time.monotonic() - started
    assert done.returncode == 0, (done.stdout, done.stderr)
    assert "stand-in controller up in /ship" in (out / "logs" / "controller.log").read_text()
    with Reader(out / "bag") as reader:
        counts = {c.topic: c.msgcount for c in reader.connections}
    assert counts["/ship/odom"] == 201 and counts["/ship/control/wrench"] == 201, counts
    assert counts.get("/ship/control/analysis", 0) == 0  # the stand-in publishes none
    assert took < 90
    assert json.loads((out / "metrics.json").read_text())["control/wrench_norm"]["peak"] == 0.0
    # the analysis draws no legend where nothing is labelled (force_norms.png: no Q^c, Q^u here)
    assert "No artists with labels found" not in done.stderr, done.stderr
