"""A client's odometry input: the lockstep answerer every controller-like node uses."""

from __future__ import annotations

import math
from collections.abc import Callable

from nav_msgs.msg import Odometry
from rclpy.qos import HistoryPolicy

from .cdr import OdometrySample, parse_odometry
from .lifecycle import SHUTDOWN
from .messages import NS_PER_S, pose_twist_reader
from .topics import LATEST_READER_QOS, ODOM_TOPIC, STATE_TOPICS, publishers_on_graph, sole_publisher

# The largest forward jump of the odometry stamp a client accepts (simulated time): the plant
# steps by dt <= 1 s (its parameter range), and a slow client may miss a few steps in real time.
MAX_ODOMETRY_STEP_NS = 5 * NS_PER_S


class OdometryAnswerer:
    """A client's odometry input: answer(sample) runs for each odometry the plant publishes.

    The sample (ship_graph.cdr.OdometrySample) is the message's stamp and the 13-state in the
    plant's frames, read from its serialized bytes in place (6 us, where rclpy's Odometry
    object cost 136 us to deserialize), converted from REP-103 frames for odometry/filtered.

    Two rules of the graph live here, so every client keeps them:
    - Only the plant's odometry is answered: a message is refused while more than one
      publisher is matched on the topic (sole_publisher), with a throttled error naming them.
    - Stamps only move forward, by at most MAX_ODOMETRY_STEP_NS: a spoofer's odometry that
      arrives before DDS reports its writer matched is refused by its stamp.
    - The first answer waits until reply_publisher (the wrench the plant waits for) is
      matched with every subscriber the graph lists on its topic: a reply published
      before that is lost to the plant (DDS matches both ends independently).  The
      odometry that came too early is kept and answered once matched.
    Non-finite odometry is ignored with a warning; after SIGINT/SIGTERM/SIGHUP nothing
    more is answered, but by an observer (observer=True): its answers are not the lockstep's
    but the run's record (the sensors' measurements), and one that lags the plant answers the
    odometry still in its reader when the runner stops it (run_node's drain), or the record
    ends short (the last GNSS fixes of a run were lost so under load).
    """

    def __init__(
        self,
        node,
        answer: Callable[[OdometrySample], None],
        reply_publisher,
        poll_s: float = 0.005,
        topic: str = ODOM_TOPIC,
        qos=LATEST_READER_QOS,
        finite_only: bool = True,
        also_ready: Callable[[], bool] | None = None,
        observer: bool = False,
    ):
        """topic: the state topic (odom, or a controller's state_topic); qos: the reader's (keep-all
        for a node that must see every step); finite_only False hands non-finite odometry to
        answer (which refuses it itself); also_ready: a further condition of the first answer;
        observer: answer after a stop signal too (the class doc)."""
        self.node, self.answer, self.reply_publisher = node, answer, reply_publisher
        self.observer = observer
        self.finite_only, self.also_ready = finite_only, also_ready
        self.ready = False
        self.pending: OdometrySample | None = None
        self._held: list[OdometrySample] = []  # keep_all: the odometry before pending, not yet answered
        self.keep_all = qos.history == HistoryPolicy.KEEP_ALL
        self.refused = 0
        self.last_stamp_ns: int | None = None
        self._state = pose_twist_reader(topic)
        self.subscription = node.create_subscription(Odometry, topic, self._on_odom, qos, raw=True)
        self._topic = self.subscription.topic_name  # resolved: the graph is asked by this name
        self._timer = node.create_timer(poll_s, self._answer_pending)

    def _matched(self) -> bool:
        matched = self.reply_publisher.get_subscription_count()
        listed = len(self.node.get_subscriptions_info_by_topic(self.reply_publisher.topic_name))
        # the plant creates its wrench readers before its odometry writer, so once its
        # odometry arrives here the graph lists them
        return matched >= listed and (self.also_ready is None or self.also_ready())

    def _answer_pending(self) -> None:
        if self.pending is None or self._stopped() or not self._matched():
            return
        self.ready = True
        self._timer.cancel()
        msg, self.pending = self.pending, None
        for earlier in self._held:  # a keep-all reader's odometry before the first answer, in order
            self.answer(earlier)
        self._held = []
        self.answer(msg)

    def _stopped(self) -> bool:
        return SHUTDOWN.is_set() and not self.observer

    def _on_odom(self, data: bytes) -> None:
        if self._stopped():
            return
        # both views: the matched count and the graph (discovery), whichever learns first
        if not sole_publisher(self.subscription) or publishers_on_graph(self.node, self._topic) > 1:
            self.refused += 1
            names = sorted(
                f"{i.node_namespace.rstrip('/')}/{i.node_name}"
                for i in self.node.get_publishers_info_by_topic(self._topic)
            )
            self.node.get_logger().error(
                f"odometry refused: {len(names)} publishers on {self._topic} ({', '.join(names)}); "
                "only the plant may publish it",
                throttle_duration_sec=1.0,
            )
            return
        stamp, pose, twist = parse_odometry(data)
        sample = OdometrySample(stamp, self._state(pose, twist))
        if self.finite_only and not all(math.isfinite(v) for v in sample.state):
            self.node.get_logger().warning(
                f"odometry stamped {stamp} ns is not finite: ignored",
                throttle_duration_sec=1.0,
            )
            return
        if self.last_stamp_ns is not None and not (
            self.last_stamp_ns < stamp <= self.last_stamp_ns + MAX_ODOMETRY_STEP_NS
        ):
            # DDS reports a new writer's match some 50-100 ms after its first data can
            # arrive (measured): the plant's stamps only move forward, by steps, so a
            # stranger's in that window is refused here.
            self.refused += 1
            self.node.get_logger().error(
                f"odometry refused: stamp {stamp * 1e-9:.3f} s after {self.last_stamp_ns * 1e-9:.3f} s is "
                "not the plant's next step",
                throttle_duration_sec=1.0,
            )
            return
        self.last_stamp_ns = stamp
        if self.ready:
            self.answer(sample)
        else:
            if self.keep_all and self.pending is not None:
                self._held.append(self.pending)
            self.pending = sample
            self._answer_pending()


def declare_state_input(d) -> tuple[str, int]:
    """A controller's state_topic and control_period parameters (d: the node's declare); (topic, period ns).

    state_topic odom: the plant's exact state (the paper's assumption, the default);
    odometry/filtered: the estimator's (ship_sensors), in REP-103 frames (ship_graph.messages.state_reader).
    control_period: answer only the states stamped at its multiples (the plant holds the command
    between, its own control_period); 0: every state.
    """
    topic = d(
        "state_topic",
        ODOM_TOPIC,
        "the state the law reads: odom (the plant's, exact) or odometry/filtered (the estimator's)",
        choices=STATE_TOPICS,
    )
    period = d(
        "control_period",
        0.0,
        "s between control updates, a multiple of the plant's dt (the plant's control_period); 0: every step",
        0.0,
        100.0,
    )
    return topic, round(period * NS_PER_S)
