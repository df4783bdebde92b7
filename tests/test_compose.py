"""`ship-sim run --compose`: the nodes in one process on one executor, the same graph from outside;
drains bounded by what is queued; a run's shut-down."""

from __future__ import annotations

import time

import pytest
import rclpy
from geometry_msgs.msg import WrenchStamped
from lockstep_client import when_clock_passes
from rclpy.executors import SingleThreadedExecutor
from test_faults import _messages

from ship_bringup.container import culprit
from ship_bringup.runner import run
from ship_bringup.scenario import ScenarioError, load_scenario
from ship_graph.lifecycle import drain, spin_until
from ship_graph.messages import make_wrench, ns_to_stamp
from ship_graph.topics import ALL_READER_QOS, WRITER_QOS

SCENARIO = load_scenario("paper_uncertain_compensated")
NODES = ("plant", "controller", "disturbance", "recorder")
RUNNER_LISTENER = "ship_sim_progress"  # runner.ProgressMonitor's node


def _graph_probe(seen: dict):
    """An on_started hook: once the run's /clock passes 1 s, the node names and topics listed over DDS."""

    def hook(processes, domain_id):
        def probe(node, executor) -> None:
            def snapshot():
                topics = sorted((name, tuple(types)) for name, types in node.get_topic_names_and_types())
                return {
                    "nodes": sorted(node.get_node_names_and_namespaces()),
                    "topics": topics,
                    "publishers": {
                        topic: sorted(
                            f"{i.node_namespace}/{i.node_name}"
                            for i in node.get_publishers_info_by_topic(topic)
                        )
                        for topic, _ in topics
                    },
                    "subscribers": {
                        topic: sorted(
                            f"{i.node_namespace.rstrip('/')}/{i.node_name}"
                            for i in node.get_subscriptions_info_by_topic(topic)
                        )
                        for topic, _ in topics
                    },
                }

            def settled():  # every node listed, and the listing the same twice 0.2 s apart
                first = snapshot()
                # the runner's /clock listener too: older than the nodes, it may be past Fast DDS's
                # initial announcements (0.5 s apart then) and heard last (a CI run under load)
                if not {(n, "/ship") for n in NODES} | {(RUNNER_LISTENER, "/")} <= set(first["nodes"]):
                    return False
                spin_until(executor, lambda: False, 0.2)
                if snapshot() != first:
                    return False
                seen.update(first)
                return True

            spin_until(executor, settled, 20.0)

        when_clock_passes(domain_id, 1.0, probe, timeout=120.0)

    return hook


def test_composed_graph_looks_the_same_and_records_the_same_bag(tmp_path):
    graphs: dict[str, dict] = {"processes": {}, "composed": {}, "lockstep": {}}
    results = {}
    for name, compose in (("processes", False), ("composed", "all"), ("lockstep", True)):
        results[name] = run(
            # 30 s simulated: 3-10 s of wall time for the probe to see the graph settled (at 10 s, under
            # load, the run could end within a second of the probe's start)
            SCENARIO,
            tmp_path / name,
            duration=30.0,
            compose=compose,
            on_started=_graph_probe(graphs[name]),
        )
        assert results[name].ok, results[name].failures
    for name in ("composed", "lockstep"):
        assert set(results[name].exit_codes) == {"plant", "controller", "disturbance", "recorder"}
        assert all(code == 0 for code in results[name].exit_codes.values()), results[name].exit_codes
    assert (tmp_path / "composed" / "logs" / "container.log").exists()
    assert (tmp_path / "lockstep" / "logs" / "recorder.log").exists()  # the recorder: its own process
    assert not (tmp_path / "lockstep" / "logs" / "plant.log").exists()
    processes = graphs["processes"]
    # /clock's readers: the recorder (its readers listed as its own, though no executor takes
    # them) and this test's probe; not the runner's progress bar, which reads /diagnostics
    clock_readers = processes["subscribers"]["/clock"]
    assert "/ship/recorder" in clock_readers and f"/{RUNNER_LISTENER}" not in clock_readers, clock_readers
    assert f"/{RUNNER_LISTENER}" in processes["subscribers"]["/diagnostics"]
    for topic in ("/ship/odom", "/ship/control/wrench", "/ship/disturbance/analysis"):
        assert "/ship/recorder" in processes["subscribers"][topic], topic
    # the simulation, message for message; /diagnostics is status (matched-publisher counts,
    # when a node's first report reached the recorder), not simulation output, as in
    # test_faults and test_forkserver: under load (6 on 2 cores) it once differed at 1 s
    reference = [m for m in _messages(tmp_path / "processes" / "bag") if m[0] != "/diagnostics"]
    assert sum(1 for topic, _, _ in reference if topic == "/ship/odom") == 3001
    for name in ("composed", "lockstep"):
        composed = graphs[name]
        assert processes and composed, (name, graphs)
        for node in ("plant", "controller", "disturbance", "recorder"):
            assert (node, "/ship") in composed["nodes"], composed["nodes"]
        assert composed["nodes"] == processes["nodes"], name
        assert composed["topics"] == processes["topics"], name
        assert composed["publishers"] == processes["publishers"], name
        messages = _messages(tmp_path / name / "bag")
        assert [m for m in messages if m[0] != "/diagnostics"] == reference, name
        assert any(m[0] == "/diagnostics" for m in messages), name


@pytest.mark.parametrize(
    "edit,message",
    [
        (("    dt: 0.01", "    dtt: 0.01"), "node 'plant': unknown parameter(s) dtt"),
        (("    dt: 0.01", "    dt: 5.0"), "Parameter dt out of range"),
        (('"x**2 - y"', '"x**2 - yy"'), "node 'controller': constraint 'path': unknown symbol(s) yy"),
        (("mode: jonswap", "mode: tsunami"), "parameter 'waves.mode': 'tsunami' is not one of"),
    ],
)
def test_composed_bad_parameter_is_named_before_any_node_steps_and_leaves_no_out(tmp_path, edit, message):
    text = SCENARIO.path.read_text()
    path = tmp_path / "bad.yaml"
    path.write_text(text.replace(edit[0], edit[1], 1))
    with pytest.raises(ScenarioError) as composed:
        run(load_scenario(str(path)), tmp_path / "run", duration=1.0, compose="all")
    assert str(path) in str(composed.value) and message in str(composed.value)
    assert not (tmp_path / "run").exists()
    with pytest.raises(ScenarioError) as processes:
        run(load_scenario(str(path)), tmp_path / "run", duration=1.0)
    assert str(composed.value) == str(processes.value)  # the same line, either way


def test_culprit_names_the_node_whose_code_raised():
    class Node:
        def callback(self):
            raise ZeroDivisionError("in a callback")

    class Answerer:
        def __init__(self, node):
            self.node = node

        def on_odom(self):
            raise ValueError("in the answerer")

    plant, controller = Node(), Node()

    def spin(call):  # the plant's loop spinning another node's callback
        def run_simulation(self=plant):
            call()

        run_simulation()

    nodes = {"plant": plant, "controller": controller}
    for call, name in ((controller.callback, "controller"), (Answerer(controller).on_odom, "controller")):
        with pytest.raises(Exception) as raised:
            spin(call)
        assert culprit(raised.value, nodes) == name
    with pytest.raises(ZeroDivisionError) as raised:
        plant.callback()
    assert culprit(raised.value, nodes) == "plant"


def test_drain_is_bounded_by_what_is_queued_not_by_a_quiet_period(ros_context):
    node = rclpy.create_node("drained", namespace="/ship", context=ros_context)
    executor = SingleThreadedExecutor(context=ros_context)
    executor.add_node(node)
    node.create_timer(0.05, lambda: None)  # breaks every quiet period (the recorder's is 0.1 s)
    got = []
    node.create_subscription(WrenchStamped, "drain_test", got.append, ALL_READER_QOS)
    pub = node.create_publisher(WrenchStamped, "drain_test", WRITER_QOS)
    assert spin_until(executor, lambda: pub.get_subscription_count() == 1, 10.0)
    for k in range(50):
        pub.publish(make_wrench([0.0] * 6, ns_to_stamp(k)))
    assert spin_until(executor, lambda: False, 0.0) is False
    start = time.monotonic()
    assert pub.wait_for_all_acked(rclpy.duration.Duration(seconds=5))
    taken = drain(executor, limit_s=10.0)
    took = time.monotonic() - start
    assert taken == 50 and len(got) == 50
    assert took < 1.0, took
    start = time.monotonic()
    assert drain(executor, limit_s=10.0) == 0  # nothing queued: back at once
    assert time.monotonic() - start < 0.05
    executor.shutdown(timeout_sec=1.0)
    node.destroy_node()


def test_composed_with_the_sensors_and_the_estimator_the_run_is_the_process_graphs(tmp_path):
    """Their nodes in the container too (through the fork server, the default): the states bit for
    bit the in-process engine's, which are the process graph's (tests/test_sweep_sensing.py)."""
    import numpy as np

    from ship_analysis.analysis import read_bag
    from ship_sweep.engine import build_task, simulate
    from ship_sweep.execution import tasks_of

    base = load_scenario("paper_path_sailing_compensated_rtk")
    result = run(base, tmp_path / "run", duration=2.0, compose=True)
    assert result.ok, result.failures
    assert set(result.exit_codes) == {
        "plant",
        "controller",
        "disturbance",
        "sensors",
        "estimator",
        "recorder",
    }
    assert not (tmp_path / "run" / "logs" / "sensors.log").exists()  # in the container
    sample = {"index": 0, "draw": 0, "seed": 1, "parameters": {"sensors.seed": 1, "disturbance.seed": 1}}
    task = tasks_of("", base.path.read_text(), base.nodes, [sample], 2.0)[0]
    engine = simulate(build_task(task))
    assert np.array_equal(read_bag(tmp_path / "run" / "bag").odom.values, engine.states)
