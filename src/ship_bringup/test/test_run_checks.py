"""ROS-free checks of `ship-sim run`: options refused before anything starts, messages, domains."""

import os
import signal
from pathlib import Path

import pytest

from ship_bringup.processes import MAX_SAFE_DOMAIN, _candidate_domains, _die_with_parent
from ship_bringup.runner import RunError, RunResult, _exit_text, _sim_time_text, check_out_dir, node_program
from ship_bringup.validate import non_finite


def test_automatic_domains_are_clear_of_the_ephemeral_ports():
    for _ in range(20):
        candidates = _candidate_domains()
        assert sorted(candidates) == list(range(1, MAX_SAFE_DOMAIN + 1))


def test_node_program_takes_a_file_or_a_module(tmp_path):
    script = tmp_path / "mine.py"
    script.write_text("")
    assert node_program(f"controller={script}") == ("controller", [str(script)])
    assert node_program("controller=-m my_pkg.ctrl") == ("controller", ["-m", "my_pkg.ctrl"])
    assert node_program("controller=my_pkg.ctrl") == ("controller", ["-m", "my_pkg.ctrl"])
    assert node_program("controller=rel/none.py")[1] == [str(Path("rel/none.py").absolute())]
    for bad in ("controller", "=x.py", "controller=", "controller=-m 1abc", "controller=a b"):
        with pytest.raises(RunError, match=f"--node {bad}: expected NODE=FILE.py or NODE=-m MODULE"):
            node_program(bad)


def test_out_dir_must_be_new_or_empty_and_writable(tmp_path):
    check_out_dir(tmp_path / "new" / "deeper")  # created later, by the run
    check_out_dir(tmp_path)  # exists, empty
    assert not (tmp_path / "new").exists() and not any(tmp_path.iterdir())  # the check writes nothing
    (tmp_path / "old").mkdir()
    (tmp_path / "old" / "metrics.json").write_text("{}")
    with pytest.raises(RunError, match="old: exists and is not empty"):
        check_out_dir(tmp_path / "old")
    with pytest.raises(RunError, match="metrics.json: is a file, not a folder"):
        check_out_dir(tmp_path / "old" / "metrics.json")
    with pytest.raises(RunError, match="metrics.json is a file, not a folder"):
        check_out_dir(tmp_path / "old" / "metrics.json" / "run")
    for kernel in ("/proc/run", "/sys/x/y", "/proc/self/../run"):
        with pytest.raises(RunError, match="a kernel filesystem"):
            check_out_dir(Path(kernel))


def test_non_finite_parameters_are_named():
    params = {"initial_pose": [0.0, float("nan")], "dt": 0.01, "wind": {"speed": float("inf")}, "n": 3}
    assert non_finite(params) == ["initial_pose", "wind.speed"]


def test_exit_texts():
    assert _exit_text(-9) == "killed by SIGKILL" and _exit_text(3) == "exited with code 3"
    assert _exit_text(None) == "still running"
    result = RunResult(out_dir=Path("x"), domain_id=1, sim_time=3.014, duration=40.0)
    assert _sim_time_text(result) == "simulated t = 3.01 s of 40 s"
    result.duration = 0.0
    assert _sim_time_text(result) == "simulated t = 3.01 s"


def test_pdeathsig_preexec_ends_a_child_whose_parent_is_already_gone():
    pid = os.fork()
    if pid == 0:  # the child: pretend the runner that forked it has a pid it no longer has
        try:
            _die_with_parent(os.getppid() + 1_000_000)()
            signal.pause()
        finally:
            os._exit(0)
    _, status = os.waitpid(pid, 0)
    assert os.WIFSIGNALED(status) and os.WTERMSIG(status) == signal.SIGTERM


@pytest.mark.parametrize(
    ("plant", "controller", "message"),
    [
        ({"control_input": "actuators"}, {}, "actuation.mode is 'none'"),
        ({}, {"actuation": {"mode": "constraints"}}, "control_input is 'wrench'"),
        (
            {"control_input": "actuators", "actuator_file": "a.yaml"},
            {"actuation": {"mode": "generalised", "actuator_file": "b.yaml"}},
            "differ",
        ),
    ],
)
def test_plant_and_controller_must_agree_on_the_actuators(plant, controller, message):
    from ship_bringup.scenario import Scenario
    from ship_bringup.validate import ScenarioError, check_actuation

    scenario = Scenario(Path("s.yaml"), "s", {"plant": plant, "controller": controller})
    with pytest.raises(ScenarioError, match=message):
        check_actuation(scenario)
    check_actuation(scenario, skip=("controller",))  # a program of the user's: theirs to agree


def test_an_actuated_plant_and_controller_that_agree_pass():
    from ship_bringup.scenario import Scenario
    from ship_bringup.validate import check_actuation

    plant = {"control_input": "actuators"}
    controller = {"actuation": {"mode": "constraints", "actuator_file": ""}}
    check_actuation(Scenario(Path("s.yaml"), "s", {"plant": plant, "controller": controller}))
