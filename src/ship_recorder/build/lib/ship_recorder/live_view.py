"""A run served live over Foxglove's WebSocket protocol: what the recorder writes, as it writes it.

The recorder has every message of the run as CDR bytes, and derives /tf, /tf_static and the
markers (ship_recorder.frames) for the bag; the live view logs the same bytes on a Foxglove
SDK channel per topic (schema: the ROS 2 message definition, encoding cdr), so Foxglove
(Open connection, Foxglove WebSocket, ws://127.0.0.1:PORT) shows the ship while it sails,
with the shipped layout (ship_bringup/foxglove/ship_sil_layout.json).  The simulated time is
broadcast (the Time capability), so Foxglove's clock is the run's.

Nothing is sent while no client subscribes a channel (Channel.has_sinks); the server listens
on 127.0.0.1 only by default.  The Foxglove SDK is the server: no tf2_msgs needed in the
ROS graph (the PyPI wheels have none), and no extra DDS reader on the loop's topics.
"""

from __future__ import annotations

TIME_PERIOD_NS = 100_000_000  # broadcast the simulated time at most every 0.1 s of it


class LiveViewError(RuntimeError):
    """The server could not start (the port is taken, say)."""


class LiveView:
    """A Foxglove WebSocket server with one channel per recorded topic."""

    def __init__(self, typestore, port: int, host: str = "127.0.0.1", name: str = "ship SIL") -> None:
        import foxglove

        self._foxglove = foxglove
        self.typestore = typestore
        self.context = foxglove.Context()
        try:
            self.server = foxglove.start_server(
                name=name,
                host=host,
                port=port,
                capabilities=[foxglove.Capability.Time],
                supported_encodings=["cdr"],
                context=self.context,
            )
        except Exception as exc:  # the SDK raises its own error types; the reason is in the text
            raise LiveViewError(f"cannot serve the live view on {host}:{port}: {exc}") from None
        self.host, self.port = host, self.server.port
        self.channels: dict[str, object] = {}
        self._last_time_ns = -TIME_PERIOD_NS

    @property
    def url(self) -> str:
        return f"ws://{self.host}:{self.port}"

    def add_channel(self, topic: str, msgtype: str) -> None:
        """Advertise topic with its ROS 2 message definition (as the bag's schema)."""
        if topic in self.channels:
            return
        msgdef, _ = self.typestore.generate_msgdef(msgtype, ros_version=2)
        schema = self._foxglove.Schema(name=msgtype, encoding="ros2msg", data=msgdef.encode())
        self.channels[topic] = self._foxglove.Channel(
            topic, schema=schema, message_encoding="cdr", context=self.context
        )

    def log(self, topic: str, stamp_ns: int, raw: bytes) -> None:
        """Send a message to the clients subscribed to topic (none: nothing is done)."""
        channel = self.channels.get(topic)
        if channel is not None and channel.has_sinks():
            channel.log(bytes(raw), log_time=stamp_ns)
        if stamp_ns - self._last_time_ns >= TIME_PERIOD_NS:
            self._last_time_ns = stamp_ns
            self.server.broadcast_time(stamp_ns)

    def close(self) -> None:
        self.server.stop()
