"""A component container: several nodes of a run in one process, on one executor (`ship-sim run --compose`).

As rclcpp's component containers do: each node stays a node, with its own name, namespace,
parameters (its section of the scenario file and the run's overrides, as node-local
arguments) and topics, so the graph looks the same from outside; the nodes share the
process's DDS participant and one executor.  The plant's lockstep loop spins that executor
itself (`plant_node.run_simulation`), so while it waits for the wrenches of step k it also
runs the controller's and the disturbance node's answers and the recorder's writes.

Building the nodes is the scenario check (`validate.build_node`): a bad parameter raises
while building, before any node spins, and is printed as one line `[container] scenario
error: ...` (the runner raises it as ScenarioError and removes --out); then
`[container] ready`.  At the end, the same order as the runner's for processes: the plant
first (its last odometry answered, its publishers acknowledged), then the clients (their
publishers acknowledged), the recorder last (it takes what is queued and closes the bag).
Each node's result is printed as `[container] exit NAME CODE`.  An exception out of a node's
callback ends the run naming that node (`[container] node 'NAME' failed: ...`).

  python -m ship_bringup.container SPEC   (SPEC: a file holding the JSON, or the JSON itself)
JSON: {"scenario": path, "namespace": "/ship", "nodes": {name: {parameter: value}}}
The runner passes a file: rcl names a process's log file after its arguments, and the JSON of
five nodes' overrides made that name too long for the file system ("File name too long").
"""

from __future__ import annotations

import json
import sys
import traceback

import rclpy
from rclpy.signals import SignalHandlerOptions

from ship_graph.lifecycle import (
    SHUTDOWN,
    SPIN_POLL_S,
    drain,
    install_stop_signals,
    make_executor,
    spin_until,
    wait_for_acks,
)
from ship_graph.teardown import Teardown, exit_now

from .scenario import ScenarioError, load_scenario
from .validate import build_node, check_finite, node_arguments

# Built and stopped in this order: the plant first, then its clients; the recorder last,
# so a bad parameter of any other node leaves no bag folder.
ORDER = ("plant", "controller", "disturbance", "sensors", "estimator", "recorder")
CLIENTS = ("controller", "disturbance", "sensors", "estimator")
LAST_ANSWERS_S = 1.0  # at most, for the clients to answer the plant's last odometry
NODE_FAILED = 1  # the exit code of a node whose callback raised


def culprit(exc: BaseException, nodes: dict[str, object]) -> str | None:
    """The node whose code raised exc: the innermost frame run by one of nodes (or by an object
    of one, such as its OdometryAnswerer)."""
    names = {id(node): name for name, node in nodes.items()}
    frames = [frame for frame, _ in traceback.walk_tb(exc.__traceback__)]
    for frame in reversed(frames):
        owner = frame.f_locals.get("self")
        for candidate in (owner, getattr(owner, "node", None)):
            if candidate is not None and id(candidate) in names:
                return names[id(candidate)]
    return None


def say(text: str) -> None:
    print(f"[container] {text}", flush=True)


def _spec(argument: str) -> dict:
    """The container's spec: the JSON itself, or the file holding it."""
    if argument.lstrip().startswith("{"):
        return json.loads(argument)
    with open(argument, encoding="utf-8") as file:
        return json.load(file)


def main(argv: list[str] | None = None) -> int:
    spec = _spec((argv if argv is not None else sys.argv[1:])[0])
    scenario = load_scenario(spec["scenario"])
    namespace = spec.get("namespace", "/ship")
    wanted = [name for name in ORDER if name in spec["nodes"]]
    rclpy.init(args=[], signal_handler_options=SignalHandlerOptions.NO)
    install_stop_signals()
    executor = make_executor(name="container")
    nodes: dict[str, object] = {}
    codes: dict[str, int] = {}
    try:
        try:
            check_finite(scenario, skip=tuple(n for n in scenario.nodes if n not in wanted))
            for name in wanted:
                args = node_arguments(scenario.path, spec["nodes"][name], namespace)
                nodes[name] = build_node(scenario, name, None, cli_args=args)
        except ScenarioError as exc:
            say(f"scenario error: {' '.join(str(exc).splitlines())}")
            for node in nodes.values():
                node.destroy_node()
            nodes.clear()
            return 2
        for node in nodes.values():
            executor.add_node(node)
        say(f"ready: {', '.join(nodes)} on one {type(executor).__name__}")
        codes = _run(nodes, executor)
    finally:
        _stop(nodes, codes)  # everything sent is acknowledged, the bag closed
        for name in nodes:
            say(f"exit {name} {codes.get(name, 0)}")
        # the rest releases only what the process's exit releases: under the nodes' watchdog
        teardown, code = Teardown("container"), _exit_code(codes)
        with teardown.step("executor.shutdown", 1.0, code):
            executor.shutdown(timeout_sec=1.0)
        with teardown.step("destroy_node", 0.0, code):
            for name in reversed(list(nodes)):
                nodes[name].destroy_node()  # the recorder first: it prints what it wrote
        with teardown.step("rclpy.try_shutdown", 0.0, code):
            rclpy.try_shutdown()
    return _exit_code(codes)


def _exit_code(codes: dict[str, int]) -> int:
    """The container's: the plant's, else the first failed node's, else 0."""
    plant = codes.get("plant", 0)
    failed = [code for name, code in codes.items() if code and name != "plant"]
    return plant or (failed[0] if failed else 0)


def _run(nodes: dict[str, object], executor) -> dict[str, int]:
    """Run until the plant ends (or, without a plant, until SIGINT/SIGTERM/SIGHUP); the exit codes."""
    codes: dict[str, int] = {}
    try:
        if "plant" in nodes:
            from ship_plant.plant_node import run_simulation

            plant = nodes["plant"]
            codes["plant"] = run_simulation(plant, executor)
            if codes["plant"] == 0 and not SHUTDOWN.is_set():  # the answers to the last odometry
                spin_until(executor, plant._all_inputs_arrived, LAST_ANSWERS_S, poll_s=0.01)
        else:
            while not SHUTDOWN.is_set():
                executor.spin_once(timeout_sec=SPIN_POLL_S)
    except Exception as exc:
        name = culprit(exc, nodes) or "plant"
        codes[name] = NODE_FAILED
        logger = nodes[name].get_logger()
        logger.fatal(f"node '{name}' failed: {type(exc).__name__}: {exc}")
        say(f"node '{name}' failed: {type(exc).__name__}: {exc}")
        traceback.print_exc()
        if name == "plant":
            codes["plant"] = NODE_FAILED
    recorder = nodes.get("recorder")
    if recorder is not None and recorder.exit_code:
        codes["recorder"] = recorder.exit_code
    return codes


def _stop(nodes: dict[str, object], codes: dict[str, int]) -> None:
    """Plant, clients, recorder: each group once the one before is acknowledged by its subscribers."""
    SHUTDOWN.set()  # clients answer nothing more
    try:
        for group in (("plant",), CLIENTS):
            members = [nodes[n] for n in group if n in nodes]
            if group is CLIENTS:  # what is queued for them, handled (not answered) as in a process
                drain(None, limit_s=1.0, nodes=members)
            unacked = wait_for_acks(members)
            if unacked:
                members[0].get_logger().warning(f"unacknowledged messages on {', '.join(unacked)}")
        recorder = nodes.get("recorder")
        if recorder is not None:
            from ship_recorder.recorder_node import finish

            finish(recorder, publishers_gone_s=0.0)  # the others are in this process, acknowledged
            codes["recorder"] = codes.get("recorder") or recorder.exit_code
    except Exception as exc:  # a failure while stopping still lets the others close
        say(f"error while stopping: {type(exc).__name__}: {exc}")


if __name__ == "__main__":
    exit_now(main())
