"""The recorder node: every topic of the run into a rosbag2 bag (MCAP or sqlite3), via rosbags.

Messages are taken raw (rclpy's CDR bytes, never deserialised) and written as they are.
The bag time of a message is its own stamp, read from the CDR (header.stamp, or the Clock):
simulated time, so a lockstep bag is the same whatever the wall clock did.  A
Float64MultiArray whose first label is `stamp_s` (the controller's constraint errors)
carries its stamp in data[0]; any other message without a stamp takes the latest seen.

Start-up: the topics of the other clients are subscribed first; odom and the plant's
topics only once those are matched with their publishers, because the plant starts
stepping as soon as the recorder hears odom.  SIGINT or SIGTERM closes the bag cleanly.
"""

from __future__ import annotations

import importlib
import struct
import time
from pathlib import Path

from rclpy.node import Node
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import Stores, get_typestore

from ship_plant.interface import ALL_READER_QOS, DEFAULT_NAMESPACE, declare, run_node

from .topics import PUBLISHED_BY, TOPIC_TYPES

STORAGE = {"mcap": StoragePlugin.MCAP, "sqlite3": StoragePlugin.SQLITE3}
NS_PER_S = 1_000_000_000
# The messages that start with a stamp: std_msgs/Header or builtin_interfaces/Time first.
_STAMPED = {
    "nav_msgs/msg/Odometry",
    "geometry_msgs/msg/WrenchStamped",
    "rosgraph_msgs/msg/Clock",
    "diagnostic_msgs/msg/DiagnosticArray",
}


def message_class(msgtype: str) -> type:
    """The rclpy class of 'pkg/msg/Name'."""
    package, _, name = msgtype.split("/")
    return getattr(importlib.import_module(f"{package}.msg"), name)


def cdr_stamp_ns(raw: bytes) -> int:
    """The stamp at the start of a CDR message (after the 4-byte encapsulation header)."""
    little = raw[1] == 1  # CDR_LE
    sec, nanosec = struct.unpack_from("<iI" if little else ">iI", raw, 4)
    return sec * NS_PER_S + nanosec


class RecorderNode(Node):
    def __init__(self, **node_options) -> None:
        super().__init__("recorder", namespace=DEFAULT_NAMESPACE, **node_options)
        d = lambda *a, **k: declare(self, *a, **k)  # noqa: E731
        output = d("output_dir", "", "folder of the bag to write (must not exist)")
        storage = d(
            "storage", "mcap", "rosbag2 storage: mcap (Jazzy's default) or sqlite3", choices=tuple(STORAGE)
        )
        clients = d(
            "clients", ["controller", "disturbance"], "nodes besides the plant whose topics are recorded"
        )
        self.startup_timeout = d(
            "startup_timeout", 30.0, "wall s to wait for the clients' publishers", 0.0, 3600.0
        )
        if not output:
            raise ValueError("parameter 'output_dir': must name the bag folder to write")
        unknown = set(clients) - set(PUBLISHED_BY) - {"plant"}
        if unknown:
            raise ValueError(f"parameter 'clients': unknown node(s) {sorted(unknown)}")
        self.path = Path(output)
        if self.path.exists():
            raise ValueError(f"parameter 'output_dir': {self.path} exists; a bag is never overwritten")
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self.typestore = get_typestore(Stores.ROS2_JAZZY)
        self.writer = Writer(self.path, version=9, storage_plugin=STORAGE[storage])
        self.writer.open()
        self.counts: dict[str, int] = {}
        self.latest_stamp_ns = 0
        self.client_subscriptions = [self._record(t) for c in clients for t in PUBLISHED_BY[c]]
        self.plant_subscribed = False
        self.started = time.monotonic()
        self.timer = self.create_timer(0.01, self._subscribe_plant_when_ready)

    def _record(self, topic: str):
        msgtype = TOPIC_TYPES[topic]
        name = self.resolve_topic_name(topic)
        connection = self.writer.add_connection(name, msgtype, typestore=self.typestore)
        stamped = msgtype in _STAMPED
        self.counts[name] = 0

        def stamp_of(raw: bytes) -> int:
            if stamped:
                return cdr_stamp_ns(raw)
            if msgtype == "std_msgs/msg/Float64MultiArray":
                msg = self.typestore.deserialize_cdr(raw, msgtype)
                if msg.layout.dim and msg.layout.dim[0].label.startswith("stamp_s") and len(msg.data):
                    return round(float(msg.data[0]) * NS_PER_S)
            return self.latest_stamp_ns

        def write(raw: bytes) -> None:
            stamp = stamp_of(raw)
            self.latest_stamp_ns = max(self.latest_stamp_ns, stamp)
            self.writer.write(connection, stamp, raw)
            self.counts[name] += 1

        # every message, those published before the match too; /clock reliable as well
        return self.create_subscription(message_class(msgtype), name, write, ALL_READER_QOS, raw=True)

    def _subscribe_plant_when_ready(self) -> None:
        unmatched = [s.topic_name for s in self.client_subscriptions if s.get_publisher_count() == 0]
        waited = time.monotonic() - self.started
        if unmatched and waited < self.startup_timeout:
            return
        if unmatched:
            topics = ", ".join(unmatched)
            self.get_logger().warning(f"no publisher after {waited:.1f} s on {topics}: recording anyway")
        self.timer.cancel()
        self.plant_subscribed = True
        for topic in reversed(list(PUBLISHED_BY["plant"])):  # odom last: it starts the plant
            self._record(topic)
        self.get_logger().info(f"recording {len(self.counts)} topics into {self.path}")

    def destroy_node(self) -> None:
        self.writer.close()
        total = sum(self.counts.values())
        per_topic = ", ".join(f"{t} {n}" for t, n in self.counts.items())
        # printed, not logged: at shutdown the context (and so /rosout) is already gone
        if self.plant_subscribed:  # not for the start-up check of a scenario
            print(f"recorder: closed {self.path}: {total} messages ({per_topic})", flush=True)
        super().destroy_node()


def main() -> None:
    run_node(RecorderNode, "recorder")


if __name__ == "__main__":
    main()
