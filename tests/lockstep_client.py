"""A test client of the plant's lockstep, in the test process: answers each odom with wrenches.

It uses ROS's default QoS (reliable, volatile, keep-last), as a stranger's node would, and
none of the project's QoS constants: the graph must work with it.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable

import numpy as np
import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import WrenchStamped
from nav_msgs.msg import Odometry
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock

from ship_graph.lifecycle import spin_until
from ship_graph.messages import make_wrench, stamp_to_ns, state_from_odometry
from ship_graph.topics import CONTROL_WRENCH_TOPIC, DISTURBANCE_WRENCH_TOPIC, ODOM_TOPIC

Answer = Callable[[Odometry], list[WrenchStamped] | None]


def constant(tau) -> Answer:
    tau = np.asarray(tau, dtype=float)
    return lambda odom: [make_wrench(tau, odom.header.stamp)]


class LockstepClient:
    """Answers the plant on control and disturbance; records odom, /clock and /diagnostics."""

    def __init__(
        self,
        context,
        control: Answer | None,
        disturbance: Answer | None = None,
        namespace="/ship",
        depth: int = 10,
    ):
        """control, disturbance: how to answer each odom on that input; None: do not answer it.

        depth: history of the wrench publishers (ROS's default 10; deeper for bursts).
        """
        self.node = Node("test_client", namespace=namespace, context=context)
        self.executor = SingleThreadedExecutor(context=context)
        self.executor.add_node(self.node)
        self.answers = {"control": control, "disturbance": disturbance}
        topics = {"control": CONTROL_WRENCH_TOPIC, "disturbance": DISTURBANCE_WRENCH_TOPIC}
        self.pubs = {
            name: self.node.create_publisher(WrenchStamped, topics[name], depth)
            for name, answer in self.answers.items()
            if answer is not None
        }
        self.odom: list[Odometry] = []
        self.clock_ns: list[int] = []
        self.diagnostics: list[DiagnosticArray] = []
        self.answering = True
        self.answer_until_ns: int | None = None  # answer only odom stamped before this
        self.node.create_subscription(Odometry, ODOM_TOPIC, self._on_odom, 1000)
        best_effort = QoSProfile(depth=100, reliability=ReliabilityPolicy.BEST_EFFORT)
        self.node.create_subscription(
            Clock, "/clock", lambda m: self.clock_ns.append(stamp_to_ns(m.clock)), best_effort
        )
        self.node.create_subscription(
            DiagnosticArray, "/diagnostics", lambda m: self.diagnostics.append(m), 10
        )
        self.heard: dict[str, list[WrenchStamped]] = {}
        self.listeners: dict[str, object] = {}

    def listen(self, topic: str) -> list[WrenchStamped]:
        """Record every WrenchStamped on topic (relative to the namespace)."""
        heard = self.heard.setdefault(topic, [])
        self.listeners[topic] = self.node.create_subscription(
            WrenchStamped, topic, lambda m: heard.append(m), 10_000
        )
        return heard

    def wait_for_talkers(self, timeout: float = 20.0) -> bool:
        """Spin until every listened topic is matched with a publisher (none of it lost then)."""
        return self.spin_until(
            lambda: all(s.get_publisher_count() > 0 for s in self.listeners.values()), timeout
        )

    def _on_odom(self, msg: Odometry) -> None:
        self.odom.append(msg)
        if not self.answering:
            return
        if self.answer_until_ns is not None and stamp_to_ns(msg.header.stamp) >= self.answer_until_ns:
            return
        for name, answer in self.answers.items():
            for wrench in (answer(msg) if answer else None) or []:
                self.pubs[name].publish(wrench)

    def spin_until(self, done: Callable[[], bool], timeout: float) -> bool:
        return spin_until(self.executor, done, timeout)

    def spin_until_odometry(self, count: int, timeout: float = 10.0) -> bool:
        """Handle what is in the reader until count odometry messages are in: after the plant
        exited, every one it sent is here (acknowledged before it exited), but handling them
        takes longer than a fixed spin under load (351 of 501 in 0.2 s, a CI run)."""
        return self.spin_until(lambda: len(self.odom) >= count, timeout)

    def spin_for(self, seconds: float) -> None:
        end = time.monotonic() + seconds
        spin_until(self.executor, lambda: time.monotonic() >= end, seconds + 1.0)

    def states(self) -> np.ndarray:
        return np.array([state_from_odometry(m) for m in self.odom])

    def stamps_ns(self) -> list[int]:
        return [stamp_to_ns(m.header.stamp) for m in self.odom]

    def last_diagnostics(self) -> dict[str, str]:
        status = self.diagnostics[-1].status[0]
        return {kv.key: kv.value for kv in status.values}

    def close(self) -> None:
        if self.node is None:
            return
        self.executor.shutdown(timeout_sec=1.0)
        self.node.destroy_node()
        self.node = None


def when_clock_passes(
    domain_id: int, sim_time: float, action: Callable[[Node, object], None], timeout: float = 60.0
) -> threading.Thread:
    """A thread: watch the run's /clock on domain_id, call action(node, executor) once it
    passes sim_time (not at all after timeout s of wall time), then clean up.

    The one way the integration tests act on a running graph at a simulated moment.
    """

    def watch() -> None:
        context = rclpy.Context()
        rclpy.init(context=context, domain_id=domain_id)
        node = rclpy.create_node("clock_watcher", context=context)
        executor = SingleThreadedExecutor(context=context)
        executor.add_node(node)
        clock = [0.0]
        qos = QoSProfile(depth=10, reliability=ReliabilityPolicy.BEST_EFFORT)
        node.create_subscription(
            Clock, "/clock", lambda m: clock.__setitem__(0, m.clock.sec + m.clock.nanosec * 1e-9), qos
        )
        if spin_until(executor, lambda: clock[0] >= sim_time, timeout):
            action(node, executor)
        executor.shutdown(timeout_sec=1.0)
        node.destroy_node()
        context.try_shutdown()

    thread = threading.Thread(target=watch, daemon=True)
    thread.start()
    return thread
