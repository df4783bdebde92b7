"""The recorder node: every topic of the run into a crash-safe rosbag2 bag (MCAP or sqlite3).

Messages are taken raw (rclpy's CDR bytes) and written as they came; each is decoded
once (rosbags, a few µs) to check it and read its stamp.  The bag time of a message is
its own stamp (header.stamp, or the Clock; data[0] of a Float64MultiArray whose first
label is `stamp_s`): simulated time, so a lockstep bag is the same whatever the wall
clock did.  A message without a stamp takes the latest good stamp seen.

Nothing a publisher sends stops the recorder: a message that does not decode (truncated
or odd CDR) is not written; a stamp with sec < 0, sec = 2^31-1 (the Time maximum) or
nanosec >= 1e9 is written at the latest good stamp; odometry or /clock while another
node publishes there too is refused (`sole_publisher`); each is counted and logged, at
most one line per topic and reason per wall second.  Any other exception while writing
is caught, counted and logged.  An I/O error on the bag (a full disk) is logged once,
naming the bag and the cause, and ends the node with EXIT_BAG_ERROR; what is on disk
stays recoverable (`ship-sim recover`).

QoS: like `ros2 bag record`, each topic is subscribed once it has a publisher, with a
profile adapted to what its publishers offer: reliable only if all are, transient local
only if all are (then it also gets what was published before it matched), keep-all.
The offered profiles are stored per topic in the bag.

Start-up: the topics of the other clients are subscribed first; the plant's only once
those are matched with their publishers, odom last, because the plant starts stepping
as soon as the recorder hears odom.  SIGINT or SIGTERM closes the bag cleanly.
"""

from __future__ import annotations

import heapq
import importlib
import json
import math
import signal
import sqlite3
import time
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path

from rclpy.event_handler import SubscriptionEventCallbacks
from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.subscription import Subscription
from rclpy.type_support import check_is_valid_msg_type
from rosbags.interfaces import Qos, QosDurability, QosHistory, QosLiveliness, QosReliability, QosTime
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import Stores, get_typestore

from ship_graph.lifecycle import SHUTDOWN, SPIN_POLL_S, run_node
from ship_graph.parameters import declare
from ship_graph.topics import DEFAULT_NAMESPACE, LOST_MESSAGES_KEY, sole_publisher

from .bag_recovery import BagError, ChunkedMcapBag
from .frames import BagFrames
from .run_topics import COMMAND_TYPE, INPUT_TOPICS, PLANT_ONLY, PUBLISHED_BY, actuator_topics

STORAGES = ("mcap", "sqlite3")
NS_PER_S = 1_000_000_000
TIME_MAX_SEC = 2**31 - 1
EXIT_BAG_ERROR = 3  # the bag could not be written (a full disk, an I/O error)
LOG_PERIOD_S = 1.0  # at most one log line per topic and reason per wall second


def message_class(msgtype: str) -> type:
    """The rclpy class of 'pkg/msg/Name'."""
    package, _, name = msgtype.split("/")
    return getattr(importlib.import_module(f"{package}.msg"), name)


def offered_qos(profile) -> Qos:
    """An rclpy QoSProfile (as get_publishers_info_by_topic reports it) as a rosbags Qos."""

    def t(duration) -> QosTime:
        ns = duration.nanoseconds
        return QosTime(ns // NS_PER_S, ns % NS_PER_S)

    return Qos(
        QosHistory(int(profile.history)),
        int(profile.depth),
        QosReliability(int(profile.reliability)),
        QosDurability(int(profile.durability)),
        t(profile.deadline),
        t(profile.lifespan),
        QosLiveliness(int(profile.liveliness)),
        t(profile.liveliness_lease_duration),
        bool(profile.avoid_ros_namespace_conventions),
    )


def adapted_qos(endpoints) -> QoSProfile:
    """What `ros2 bag record` requests: reliable / transient local only if every publisher offers it."""
    profiles = [e.qos_profile for e in endpoints]
    reliable = bool(profiles) and all(p.reliability == ReliabilityPolicy.RELIABLE for p in profiles)
    latched = bool(profiles) and all(p.durability == DurabilityPolicy.TRANSIENT_LOCAL for p in profiles)
    return QoSProfile(
        history=HistoryPolicy.KEEP_ALL,
        reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
        durability=DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE,
    )


def stamp_ns(sec: int, nanosec: int) -> int | None:
    """A stamp in ns, or None if it is not a time a bag can carry."""
    if not 0 <= sec < TIME_MAX_SEC or not 0 <= nanosec < NS_PER_S:
        return None
    return sec * NS_PER_S + nanosec


def message_stamp(msg, msgtype: str) -> tuple[bool, int | None]:
    """(has a stamp, the stamp in ns or None if it is bad) of a decoded rosbags message."""
    if msgtype == "rosgraph_msgs/msg/Clock":
        return True, stamp_ns(msg.clock.sec, msg.clock.nanosec)
    header = getattr(msg, "header", None)
    if header is not None and hasattr(header, "stamp"):
        return True, stamp_ns(header.stamp.sec, header.stamp.nanosec)
    if msgtype == "std_msgs/msg/Float64MultiArray":
        if msg.layout.dim and msg.layout.dim[0].label.startswith("stamp_s"):
            if not len(msg.data):
                return True, None
            value = float(msg.data[0])
            if not math.isfinite(value) or not 0.0 <= value < TIME_MAX_SEC:
                return True, None
            return True, round(value * NS_PER_S)
    if msgtype == "std_msgs/msg/UInt64MultiArray":  # ship_sensors' sensors/delivered: [t_ns, counts]
        if msg.layout.dim and msg.layout.dim[0].label.startswith("t_ns") and len(msg.data):
            return True, stamp_ns(*divmod(int(msg.data[0]), NS_PER_S))
    return False, None


class _Sqlite3Bag:
    """rosbags' sqlite3 writer, committed every commit_period_s: kill -9 keeps what was committed."""

    def __init__(self, bag_dir: Path, typestore, commit_period_s: float = 1.0) -> None:
        self.path = bag_dir
        self.typestore = typestore
        self.writer = Writer(bag_dir, version=9, storage_plugin=StoragePlugin.SQLITE3)
        self.writer.open()
        self.commit_period_s = commit_period_s
        self.last_commit = time.monotonic()
        self.failed: BaseException | None = None
        self.custom_data: dict[str, str] = {}  # metadata.yaml's custom_data, written at close

    def add_connection(self, topic: str, msgtype: str, offered_qos_profiles=()):
        return self.writer.add_connection(
            topic, msgtype, typestore=self.typestore, offered_qos_profiles=list(offered_qos_profiles)
        )

    def _guard(self, action):
        if self.failed is not None:
            raise BagError(f"bag {self.path}: not writable after an earlier error ({self.failed})")
        try:
            return action()
        except (OSError, sqlite3.Error) as exc:
            self.failed = exc
            raise BagError(f"bag {self.path}: cannot write: {exc}") from exc

    def write(self, connection, stamp: int, raw: bytes) -> None:
        self._guard(lambda: self.writer.write(connection, stamp, raw))
        if time.monotonic() - self.last_commit >= self.commit_period_s:
            self.tick()

    def tick(self) -> None:
        if time.monotonic() - self.last_commit >= self.commit_period_s:
            self._guard(self.writer.storage.conn.commit)
            self.last_commit = time.monotonic()

    def close(self) -> None:
        if self.writer.storage is None:
            return
        if self.failed is not None:
            self.writer.abort()
            return
        for key, value in self.custom_data.items():
            self.writer.set_custom_data(key, value)
        self._guard(self.writer.close)


@dataclass
class _Topic:
    """One recorded topic: its bag connection, subscription and counts."""

    name: str
    msgtype: str
    sole: bool  # only the plant may publish here
    connection: object = None
    subscription: object = None
    offered: list = field(default_factory=list)
    written: int = 0
    unmatched_checks: int = 0  # consecutive checks with a publisher listed but not matched
    shared: bool = False  # a sole topic once seen with more than one publisher


PARAMETER_EVENTS = "/parameter_events"
PARAMETER_EVENT_TYPE = "rcl_interfaces/msg/ParameterEvent"


def _untaken(_raw: bytes) -> None:
    """The callback of a reader no executor services (RecorderNode._reader): never called."""


class RecorderNode(Node):
    def __init__(self, **node_options) -> None:
        super().__init__("recorder", namespace=DEFAULT_NAMESPACE, **node_options)
        self._readers: list[Subscription] = []  # the recorded topics' subscriptions (_reader)
        d = lambda *a, **k: declare(self, *a, **k)  # noqa: E731
        output = d("output_dir", "", "folder of the bag to write (must not exist)")
        storage = d("storage", "mcap", "rosbag2 storage: mcap (Jazzy's default) or sqlite3", choices=STORAGES)
        clients = d(
            "clients", ["controller", "disturbance"], "nodes besides the plant whose topics are recorded"
        )
        self.startup_timeout = d(
            "startup_timeout", 30.0, "wall s to wait for each client's input topic's publisher", 0.0, 3600.0
        )
        self.optional_topics_wait = d(
            "optional_topics_wait",
            0.5,
            "wall s to wait, once every client's input topic has a publisher, for its other topics "
            "(analysis), which a client of yours may not publish",
            0.0,
            3600.0,
        )
        chunk_bytes = d("chunk_bytes", 1 << 20, "mcap: close a chunk at this size (bytes)", 4096, 1 << 30)
        chunk_span = d(
            "chunk_span", 1.0, "mcap: close a chunk spanning this much bag time (s)", 0.001, 3600.0
        )
        chunk_wall = d(
            "chunk_wall_period", 1.0, "close a chunk / commit after this wall time (s)", 0.01, 3600.0
        )
        fsync = d("fsync", False, "mcap: fsync each chunk (survives an OS crash, not only a killed recorder)")
        path_expression = d(
            "path_expression", "", "f(x, y) = 0 of the path marker (the controller's path); empty: none"
        )
        vessel_file = d("vessel_file", "", "vessel file of the hull marker; empty: the packaged catamaran")
        actuated = d(
            "record_actuators",
            False,
            "also record the actuator topics (the plant's control_input 'actuators'): the commands, "
            "actuators/delivered, actuators/wrench, control/actuation",
        )
        actuator_file = d("actuator_file", "", "record_actuators: the actuator set; empty: the catamaran's")
        live_port = d(
            "live_port",
            0,
            "serve what is recorded live to Foxglove on this TCP port (its WebSocket protocol, "
            "ship_recorder.live_view); 0: no live view",
            0,
            65535,
        )
        live_host = d("live_host", "127.0.0.1", "the live view's address (127.0.0.1: this machine only)")
        if not output:
            raise ValueError("parameter 'output_dir': must name the bag folder to write")
        unknown = set(clients) - set(PUBLISHED_BY) - {"plant"}
        if unknown:
            raise ValueError(f"parameter 'clients': unknown node(s) {sorted(unknown)}")
        # /tf, /tf_static and the markers for REP-103 viewers (ship_recorder.frames); checked before the bag
        self.frames = BagFrames(self.get_namespace(), path_expression, vessel_file, "sensors" in clients)
        self.path = Path(output)
        if self.path.exists():
            raise ValueError(f"parameter 'output_dir': {self.path} exists; a bag is never overwritten")
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self.typestore = get_typestore(Stores.ROS2_JAZZY)
        self.live = None
        if live_port:
            from .live_parameters import LiveParameters
            from .live_view import LiveView, LiveViewError

            try:
                parameters = LiveParameters(self, [c for c in clients if c != "plant"])
                self.live = LiveView(self.typestore, live_port, live_host, parameters=parameters)
            except LiveViewError as exc:
                raise ValueError(f"parameter 'live_port': {exc}") from None
            self.get_logger().info(f"live view on {self.live.url} (Foxglove: Open connection)")
        if storage == "mcap":
            self.bag = ChunkedMcapBag(
                self.path, self.typestore, chunk_bytes, round(chunk_span * NS_PER_S), chunk_wall, fsync
            )
        else:
            self.bag = _Sqlite3Bag(self.path, self.typestore, chunk_wall)
        self.exit_code = 0
        self.topics: dict[str, _Topic] = {}
        self.rejected: dict[tuple[str, str], int] = {}  # (topic, reason) -> messages not written as sent
        self._last_log: dict[tuple[str, str], float] = {}
        self.lost: dict[str, int] = {}  # topic -> messages DDS reported lost to the recorder (_on_lost)
        self.latest_stamp_ns = 0
        published_by = {node: dict(topics) for node, topics in PUBLISHED_BY.items()}
        inputs = {client: [topic] for client, topic in INPUT_TOPICS.items()}
        if actuated:
            for node, topics in actuator_topics(actuator_file).items():
                published_by[node] |= topics  # reversed below: the plant's odom stays last
            inputs["controller"] = [t for t, m in published_by["controller"].items() if m == COMMAND_TYPE]
        self.topic_types = {t: m for topics in published_by.values() for t, m in topics.items()}
        self.client_topics = [t for c in clients for t in published_by[c]]
        # what the plant waits for from each client: awaited up to startup_timeout, the rest less
        self.input_topics = [t for c in clients for t in inputs[c]]
        self.inputs_matched_at: float | None = None
        self.plant_topics = list(reversed(list(published_by["plant"])))  # odom last: it starts the plant
        self.plant_subscribed = False
        self.started = self._last_check = time.monotonic()
        self.timer = self.create_timer(0.02, self._advance)
        self.frame_entries = {
            t: self.add_extra_topic(t, m, self.frames.qos[t]) for t, m in self.frames.topics.items()
        }
        self.odom_name = self.resolve_topic_name("odom")
        # Live parameter changes into the bag (ship-sim's live sets, `ros2 param set`): every
        # node publishes them on /parameter_events; only changes are written (the declarations
        # at start are in the scenario file, and their stamps would make two runs' bags differ).
        self.record(PARAMETER_EVENTS, PARAMETER_EVENT_TYPE, wait=False)

    # --- subscribing -------------------------------------------------------------------

    def record(self, topic: str, msgtype: str, wait: bool = True) -> bool:
        """Subscribe topic (relative names in the namespace) with a QoS adapted to its publishers.

        With wait, nothing happens while the topic has no publisher (False is returned);
        call it again later.  Without, a topic without publishers gets the default request.
        """
        name = self.resolve_topic_name(topic)
        if name in self.topics and self.topics[name].subscription is not None:
            return True
        endpoints = self.get_publishers_info_by_topic(name)
        if not endpoints and wait:
            return False
        entry = _Topic(name, msgtype, topic in PLANT_ONLY)
        entry.offered = [offered_qos(e.qos_profile) for e in endpoints]
        qos = adapted_qos(endpoints) if endpoints else QoSProfile(history=HistoryPolicy.KEEP_ALL)
        entry.connection = self.bag.add_connection(name, msgtype, entry.offered)
        if self.live is not None:
            self.live.add_channel(name, msgtype)
        self.topics[name] = entry
        entry.subscription = self._reader(message_class(msgtype), name, qos)
        return True

    def _reader(self, msg_class: type, name: str, qos: QoSProfile) -> Subscription:
        """A subscription of this node that no executor services: its messages wait in the reader
        until take_queued takes them, every 0.1 s and at the end.

        Taken one by one by the executor, each message woke the recorder (DDS's listener thread,
        then the executor): on two cores those wake-ups took the lockstep's core, at every one
        of the 6-8 messages of a step (docs/performance.md).  Built as Node.create_subscription
        builds one, but not added to the node's list, which is what executors service (so it is
        destroyed here, in destroy_node); the graph lists it as the recorder's, as before.
        """
        check_is_valid_msg_type(msg_class)  # imports the type support, as create_subscription does
        with self.handle:
            handle = _rclpy.Subscription(self.handle, msg_class, name, qos.get_c_qos_profile())
        reader = Subscription(
            handle,
            msg_class,
            name,
            _untaken,
            self.default_callback_group,
            qos,
            True,
            SubscriptionEventCallbacks(message_lost=lambda info: self._on_lost(name, info)),
        )
        for handler in reader.event_handlers:  # the events are the executor's, as for any subscription
            self.add_waitable(handler)
        self._readers.append(reader)
        return reader

    def _on_lost(self, name: str, info) -> None:
        """DDS reports messages of name that never reached this reader: a keep-last publisher
        let them go from its history before they were delivered (ROS's default depth, 10,
        under load: 17 wrenches of a stranger's controller in 1 run of 20, measured).  The
        bag keeps the count (metadata.yaml custom_data LOST_MESSAGES_KEY), the analysis says
        so; the run goes on."""
        self.lost[name] = info.total_count
        self.bag.custom_data[LOST_MESSAGES_KEY] = json.dumps(dict(sorted(self.lost.items())))
        now = time.monotonic()
        if now - self._last_log.get((name, "lost"), -math.inf) >= LOG_PERIOD_S:
            self._last_log[(name, "lost")] = now
            self.get_logger().warning(
                f"{name}: {info.total_count} message(s) lost before they reached the recorder: "
                "the bag has a gap there (a keep-last publisher of small depth under load?)"
            )

    def add_extra_topic(self, topic: str, msgtype: str, offered_qos_profiles=()) -> _Topic:
        """A connection for messages the recorder writes itself (frames, markers: ship_recorder.frames).

        Write to it with write_extra; it is counted and closed with the rest of the bag.
        """
        name = self.resolve_topic_name(topic)
        entry = _Topic(name, msgtype, False, offered=list(offered_qos_profiles))
        entry.connection = self.bag.add_connection(name, msgtype, entry.offered)
        if self.live is not None:
            self.live.add_channel(name, msgtype)
        self.topics[name] = entry
        return entry

    def write_extra(self, entry: _Topic, stamp: int, raw: bytes) -> bool:
        """Write one raw CDR message on an extra connection at bag time stamp (ns); False if not written."""
        return self._write(entry, stamp, raw)

    def _advance(self) -> None:
        """Start-up (clients' topics, then the plant's, odom last) and the bag's wall-time bound."""
        try:
            self.bag.tick()
        except BagError as exc:
            self._bag_failed(exc)
            return
        if self.plant_subscribed:
            self.take_queued()
            if time.monotonic() - self._last_check >= 1.0:
                self._last_check = time.monotonic()
                self._check_publishers()
            return
        now = time.monotonic()
        waited = now - self.started
        late = waited >= self.startup_timeout
        for topic in self.client_topics:
            self.record(topic, self.topic_types[topic], wait=not late)
        unmatched = [t for t in self.client_topics if not self._matched(t)]
        if self.inputs_matched_at is None and all(self._matched(t) for t in self.input_topics):
            self.inputs_matched_at = now
        optional_over = (
            self.inputs_matched_at is not None and now - self.inputs_matched_at >= self.optional_topics_wait
        )
        if unmatched and not late and not optional_over:
            return
        for topic in unmatched:  # the default request: a publisher that comes later is still recorded
            self.record(topic, self.topic_types[topic], wait=False)
        for topic in self.plant_topics:  # in order, each once it has a publisher
            if not self.record(topic, self.topic_types[topic], wait=not late):
                return
        if unmatched:
            topics = ", ".join(self.resolve_topic_name(t) for t in unmatched)
            self.get_logger().warning(f"no publisher after {waited:.1f} s on {topics}: recording anyway")
        self.plant_subscribed = True
        self.timer.cancel()
        self.timer = self.create_timer(0.1, self._advance)  # the wall-time bound of the open chunk
        self.get_logger().info(f"recording {len(self.topics)} topics into {self.path}")

    def _matched(self, topic: str) -> bool:
        """topic (relative) subscribed, with a publisher matched."""
        entry = self.topics.get(self.resolve_topic_name(topic))
        return (
            entry is not None
            and entry.subscription is not None
            and entry.subscription.get_publisher_count() > 0
        )

    def take_queued(self) -> int:
        """Take what is queued in every subscription (no executor takes them: _reader) and write
        it in the order of the messages' stamps (each topic in its own order, ties in the order
        of the topics): a bag written a tenth of a second at a time is written as in time, so its
        chunks hold consecutive stretches of the run as when each message came alone.  The
        count taken."""
        queued = []
        for order, entry in enumerate(list(self.topics.values())):
            sub = entry.subscription
            if sub is None:
                continue
            ready = []
            while (got := sub.handle.take_message(sub.msg_type, sub.raw)) is not None:
                if (decoded := self._decoded(entry, got[0])) is not None:
                    ready.append((decoded[0], order, len(ready), entry, got[0], decoded[1]))
            queued.append(ready)
        taken = 0
        for stamp, _, _, entry, raw, msg in heapq.merge(*queued, key=lambda m: m[:3]):
            self._store(entry, stamp, raw, msg)
            taken += 1
        return taken

    def _check_publishers(self) -> None:
        """Warn about publishers that came later with a QoS the subscription cannot match.

        The request is fixed when a topic is subscribed (as in `ros2 bag record`): a later
        volatile publisher on a transient-local subscription, or a best-effort one on a
        reliable subscription, is never matched and what it sends is not recorded.
        """
        for entry in self.topics.values():
            if entry.subscription is None:
                continue
            listed = self.get_publishers_info_by_topic(entry.name)
            if len(listed) <= entry.subscription.get_publisher_count():
                entry.unmatched_checks = 0
                continue
            entry.unmatched_checks += 1
            if entry.unmatched_checks == 2:  # not a publisher in the middle of matching
                qos = entry.subscription.qos_profile
                offers = ", ".join(
                    f"{e.node_namespace.rstrip('/')}/{e.node_name} "
                    f"({e.qos_profile.reliability.name.lower()}, {e.qos_profile.durability.name.lower()})"
                    for e in listed
                )
                self.get_logger().warning(
                    f"{entry.name}: {len(listed) - entry.subscription.get_publisher_count()} publisher(s) "
                    f"not matched: their QoS is incompatible with the recorder's request "
                    f"({qos.reliability.name.lower()}, {qos.durability.name.lower()}, fixed when the topic "
                    f"was subscribed); what they send is not recorded. Publishers: {offers}"
                )

    # --- writing -----------------------------------------------------------------------

    def _reject(self, entry: _Topic, reason: str, detail: str) -> None:
        key = (entry.name, reason)
        self.rejected[key] = self.rejected.get(key, 0) + 1
        now = time.monotonic()
        if now - self._last_log.get(key, -math.inf) >= LOG_PERIOD_S:
            self._last_log[key] = now
            self.get_logger().warning(f"{entry.name}: {detail} ({self.rejected[key]} so far: {reason})")

    def _decoded(self, entry: _Topic, raw: bytes) -> tuple[int, object] | None:
        """(bag stamp, message) of a message taken on entry's topic, or None if it is not written
        (refused, malformed or not a parameter change: counted and logged in _reject)."""
        try:
            if entry.sole and not self._sole_source(entry):
                others = ", ".join(
                    f"{e.node_namespace.rstrip('/')}/{e.node_name}"
                    for e in self.get_publishers_info_by_topic(entry.name)
                )
                self._reject(
                    entry, "refused", f"not written: only the plant may publish here; publishers: {others}"
                )
                return None
            try:
                msg = self.typestore.deserialize_cdr(raw, entry.msgtype)
            except Exception as exc:
                self._reject(entry, "malformed", f"not written: does not decode as {entry.msgtype}: {exc}")
                return None
            if entry.name == PARAMETER_EVENTS and not (msg.changed_parameters or msg.deleted_parameters):
                return None  # a node declaring its parameters at start: not a change
            stamped, stamp = message_stamp(msg, entry.msgtype)
            if stamp is None:
                if stamped:
                    self._reject(entry, "bad stamp", "stamp out of range: written at the latest good stamp")
                stamp = self.latest_stamp_ns
            else:
                self.latest_stamp_ns = max(self.latest_stamp_ns, stamp)
            return stamp, msg
        except Exception as exc:  # nothing a publisher sends may stop the recorder
            self._reject(entry, "error", f"not decoded: {type(exc).__name__}: {exc}")
            return None

    def _store(self, entry: _Topic, stamp: int, raw: bytes, msg) -> None:
        """Write a decoded message at its bag stamp (and the odometry's /tf with it)."""
        try:
            if self._write(entry, stamp, raw) and entry.name == self.odom_name:
                for topic, frame_raw in self.frames.on_odometry(raw, msg):
                    self._write(self.frame_entries[topic], stamp, frame_raw)
        except Exception as exc:  # nothing a publisher sends may stop the recorder
            self._reject(entry, "error", f"not written: {type(exc).__name__}: {exc}")

    def _sole_source(self, entry: _Topic) -> bool:
        """Whether a message of a plant-only topic came from its one publisher: one is matched now,
        or none is left (the plant exited; what the reader still holds is taken after it, at the
        drain) and more than one was never seen on the topic."""
        if sole_publisher(entry.subscription):
            return True
        if entry.subscription.get_publisher_count() > 1:
            entry.shared = True
            return False
        return not entry.shared

    def _write(self, entry: _Topic, stamp: int, raw: bytes) -> bool:
        if self.exit_code:
            self.rejected[(entry.name, "lost")] = self.rejected.get((entry.name, "lost"), 0) + 1
            return False
        try:
            self.bag.write(entry.connection, stamp, raw)
        except BagError as exc:
            self._bag_failed(exc)
            self.rejected[(entry.name, "lost")] = self.rejected.get((entry.name, "lost"), 0) + 1
            return False
        entry.written += 1
        if self.live is not None:
            self.live.log(entry.name, stamp, raw)
        return True

    def _bag_failed(self, exc: BagError) -> None:
        if self.exit_code:
            return
        self.exit_code = EXIT_BAG_ERROR
        self.get_logger().error(
            f"{exc}; recording stopped, what is on disk is recoverable: ship-sim recover {self.path}"
        )
        SHUTDOWN.set()

    def close_bag(self) -> None:
        if self.live is not None:  # the live view ends with the recording
            self.live.close()
            self.live = None
        try:
            self.bag.close()
        except BagError as exc:
            self._bag_failed(exc)

    def destroy_node(self) -> None:
        self.close_bag()
        for reader in self._readers:
            for handler in reader.event_handlers:
                self.remove_waitable(handler)
            reader.destroy()
        self._readers.clear()
        total = sum(t.written for t in self.topics.values())
        per_topic = ", ".join(f"{t.name} {t.written}" for t in self.topics.values())
        rejected = ", ".join(f"{topic} {n} {reason}" for (topic, reason), n in self.rejected.items())
        # printed, not logged: at shutdown the context (and so /rosout) is already gone
        if self.plant_subscribed or self.exit_code:  # not for the start-up check of a scenario
            state = "closed" if not self.exit_code else "left unfinished (recoverable)"
            print(f"recorder: {state} {self.path}: {total} messages ({per_topic})", flush=True)
            if rejected:
                print(f"recorder: not written as sent: {rejected}", flush=True)
            if self.lost:
                lost = ", ".join(f"{topic} {n}" for topic, n in sorted(self.lost.items()))
                print(f"recorder: lost before they reached it (gaps in the bag): {lost}", flush=True)
        super().destroy_node()


DRAIN_LIMIT_S = 10.0  # at most, to take the backlog at shutdown
PUBLISHERS_GONE_S = 2.0  # at most, at shutdown, for the recorded publishers to leave


def finish(node: RecorderNode, executor=None, publishers_gone_s: float = PUBLISHERS_GONE_S) -> None:
    """At shutdown: take what is queued in every reader (bounded by what is there), close the bag.

    The runner stops the recorder only after every node it records has exited, and each
    of those waited until the recorder acknowledged what it sent: what is outstanding is
    in the readers, so a pass that finds them all empty ends it (no quiet period to wait
    for: the recorder's own 0.1 s timer would break any).  While a recorded publisher is
    still matched (every node signalled at once, as when the runner is killed), more may
    come: the recorder keeps taking until they are gone, at most publishers_gone_s.
    """
    if not node.exit_code:
        deadline = time.monotonic() + DRAIN_LIMIT_S
        gone_by = time.monotonic() + publishers_gone_s
        while time.monotonic() < deadline:
            if node.take_queued():
                continue
            if time.monotonic() >= gone_by or not _publishers_matched(node):
                node.take_queued()
                break
            if executor is not None:
                executor.spin_once(timeout_sec=0.01)
            else:
                time.sleep(0.01)
    node.close_bag()


def _publishers_matched(node: RecorderNode) -> bool:
    """A recorded topic of the run still has a publisher, other than the recorder itself,
    matched with the recorder's reader.

    /parameter_events is not waited for: every ROS node publishes it, so the recorder's own
    writer there, and any other node on the domain (a user's listener, a viewer), kept the
    recorder waiting the whole publishers_gone_s, 2 s, at the end of every run before it
    closed the bag.  (Asked of the graph by node name instead, the departed nodes stayed
    listed 0.1-0.4 s after they exited.)"""
    own = Counter(p.topic_name for p in node.publishers)
    return any(
        t.subscription is not None
        and t.name != PARAMETER_EVENTS
        and t.subscription.get_publisher_count() > own[t.name]
        for t in node.topics.values()
    )


def _spin(node: RecorderNode, executor) -> int:
    while not SHUTDOWN.is_set():
        executor.spin_once(timeout_sec=SPIN_POLL_S)
    finish(node, executor)
    return node.exit_code


def main() -> None:
    # a file-size limit must end in a clear error (EFBIG), not in death by SIGXFSZ
    signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
    run_node(RecorderNode, "recorder", body=_spin)


if __name__ == "__main__":
    main()
