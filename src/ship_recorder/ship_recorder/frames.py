"""What a bag must carry so that REP-103 viewers (Foxglove, RViz) show the ship upright.

ROS-free: rosbags' typestore and numpy only (sympy and contourpy for the path marker).

The plant works in Fossen's frames: odometry pose in `world_ned` (x north, y east,
z down), orientation body -> NED, body `base_link_frd` (x forward, y starboard, z down).
REP-103 viewers assume ENU worlds and FLU bodies, so every bag gets

- `/tf`: `world_ned` -> `base_link_frd` for every odometry message, same stamp,
  translation = odometry position, rotation = odometry orientation
  (`tf_from_odometry`, raw CDR in, raw CDR out);
- `/tf_static`, once at the start: `world` -> `world_ned` (x_enu = y_ned, y_enu = x_ned,
  z_enu = -z_ned) and `base_link_frd` -> `base_link` (FLU), the names PX4 and MAVROS
  use (map/map_ned, base_link/base_link_frd); world -> base_link is then the ship's
  pose in ENU/FLU;
- markers, once at the start: `<ns>/visualization/path`, the zero contour of the path
  constraint f(x, y) = 0 in `world_ned`, and `<ns>/visualization/hull`, the two
  demi-hulls in `base_link_frd` (frame locked: it moves with the ship).

A tf transform parent -> child with translation t and rotation q maps a point of the
child frame into the parent: p_parent = R(q) p_child + t.
"""

from __future__ import annotations

import functools
import struct
import threading
from collections.abc import Sequence
from importlib import resources
from pathlib import Path

import numpy as np
from rosbags.interfaces import Qos, QosDurability, QosHistory, QosLiveliness, QosReliability, QosTime
from rosbags.typesys import Stores, get_typestore

from ship_plant.kinematics import Array, Rzyx, quaternion_to_euler, quaternion_to_rotation

from .run_topics import resolve

TF_MSGTYPE = "tf2_msgs/msg/TFMessage"
MARKER_MSGTYPE = "visualization_msgs/msg/Marker"
TF_TOPIC = "/tf"
TF_STATIC_TOPIC = "/tf_static"
PATH_MARKER_TOPIC = "visualization/path"  # relative to the ship's namespace
HULL_MARKER_TOPIC = "visualization/hull"
# topic (relative to the namespace unless it starts with '/') -> message type
FRAME_TOPICS = {
    TF_TOPIC: TF_MSGTYPE,
    TF_STATIC_TOPIC: TF_MSGTYPE,
    PATH_MARKER_TOPIC: MARKER_MSGTYPE,
    HULL_MARKER_TOPIC: MARKER_MSGTYPE,
}


def _qos(depth: int, latched: bool) -> Qos:
    zero = QosTime(0, 0)  # rmw's "default" (no deadline, no lifespan)
    return Qos(
        QosHistory.KEEP_LAST,
        depth,
        QosReliability.RELIABLE,
        QosDurability.TRANSIENT_LOCAL if latched else QosDurability.VOLATILE,
        zero,
        zero,
        QosLiveliness.AUTOMATIC,
        zero,
        False,
    )


# The QoS a bag stores as offered for each frame topic (what `ros2 bag play` offers): /tf as
# tf2's broadcaster (keep last 100, volatile), the once-only messages latched, as tf2's
# static broadcaster does (keep last 1, transient local).
FRAME_QOS = {
    TF_TOPIC: _qos(100, latched=False),
    TF_STATIC_TOPIC: _qos(1, latched=True),
    PATH_MARKER_TOPIC: _qos(1, latched=True),
    HULL_MARKER_TOPIC: _qos(1, latched=True),
}


# The fixed rotations, as quaternions [w, x, y, z] (the order of ship_plant.kinematics).
# NED in ENU: 180 deg about (x + y)/sqrt(2), matrix [[0, 1, 0], [1, 0, 0], [0, 0, -1]].
Q_ENU_FROM_NED = np.array([0.0, np.sqrt(0.5), np.sqrt(0.5), 0.0])
# FLU in FRD: 180 deg about x, matrix diag(1, -1, -1).
Q_FRD_FROM_FLU = np.array([0.0, 1.0, 0.0, 0.0])

LINE_STRIP, LINE_LIST = 4, 5  # visualization_msgs/Marker types
ADD = 0

_TYPESTORE = get_typestore(Stores.ROS2_JAZZY)
_T = _TYPESTORE.types


def enu_frame_id(ned_frame_id: str) -> str:
    """The ENU parent of a NED world frame: `world_ned` -> `world`, anything else + `_enu`."""
    return ned_frame_id[: -len("_ned")] if ned_frame_id.endswith("_ned") else f"{ned_frame_id}_enu"


def flu_frame_id(frd_frame_id: str) -> str:
    """The FLU child of an FRD body frame: `base_link_frd` -> `base_link`, anything else + `_flu`."""
    return frd_frame_id[: -len("_frd")] if frd_frame_id.endswith("_frd") else f"{frd_frame_id}_flu"


def frame_topics(namespace: str = "/ship") -> dict[str, str]:
    """FRAME_TOPICS with the names resolved in namespace."""
    return {resolve(topic, namespace): msgtype for topic, msgtype in FRAME_TOPICS.items()}


# --- /tf per odometry message ------------------------------------------------------------


def _pad(offset: int, align: int) -> int:
    """Padding bytes before a field of `align` bytes at `offset` (CDR counts after the 4-byte header)."""
    return -(offset - 4) % align


def tf_from_odometry(odom_cdr: bytes) -> bytes:
    """The TFMessage (CDR) of one nav_msgs/Odometry (CDR): header.frame_id -> child_frame_id.

    Same stamp; translation = pose.position and rotation = pose.orientation (body -> world,
    which is exactly tf's child -> parent).  Odometry's pose and Transform's (translation,
    rotation) are the same seven float64 in the same order, so the bytes are copied, not
    decoded.  Little-endian CDR (what rclpy writes) on the fast path, any other through
    the typestore.
    """
    if odom_cdr[1] != 1:
        return _tf_from_odometry_decoded(odom_cdr)
    if not isinstance(odom_cdr, bytes):  # rclpy gives bytes; rosbags a memoryview or an array
        odom_cdr = bytes(odom_cdr)
    n_frame = struct.unpack_from("<I", odom_cdr, 12)[0]
    at = 16 + n_frame
    at += _pad(at, 4)
    n_child = struct.unpack_from("<I", odom_cdr, at)[0]
    child = odom_cdr[at : at + 4 + n_child]  # length and characters (NUL included)
    at += 4 + n_child
    at += _pad(at, 8)
    pose = odom_cdr[at : at + 56]
    # TFMessage: encapsulation, sequence length 1, stamp, frame_id, child_frame_id, transform
    out = odom_cdr[:4] + b"\x01\x00\x00\x00" + odom_cdr[4 : 16 + n_frame]
    out += b"\x00" * _pad(len(out), 4) + child
    return out + b"\x00" * _pad(len(out), 8) + pose


def _tf_from_odometry_decoded(odom_cdr: bytes) -> bytes:
    odom = _TYPESTORE.deserialize_cdr(odom_cdr, "nav_msgs/msg/Odometry")
    p, q = odom.pose.pose.position, odom.pose.pose.orientation
    transform = _transform_stamped(
        odom.header.stamp.sec * 1_000_000_000 + odom.header.stamp.nanosec,
        odom.header.frame_id,
        odom.child_frame_id,
        (p.x, p.y, p.z),
        (q.w, q.x, q.y, q.z),
    )
    return bytes(_TYPESTORE.serialize_cdr(_T[TF_MSGTYPE](transforms=[transform]), TF_MSGTYPE))


# --- messages ------------------------------------------------------------------------------


def _header(stamp_ns: int, frame_id: str):
    stamp = _T["builtin_interfaces/msg/Time"](sec=stamp_ns // 1_000_000_000, nanosec=stamp_ns % 1_000_000_000)
    return _T["std_msgs/msg/Header"](stamp=stamp, frame_id=frame_id)


def _transform_stamped(stamp_ns: int, parent: str, child: str, translation, quaternion_wxyz):
    w, x, y, z = (float(v) for v in quaternion_wxyz)
    return _T["geometry_msgs/msg/TransformStamped"](
        header=_header(stamp_ns, parent),
        child_frame_id=child,
        transform=_T["geometry_msgs/msg/Transform"](
            translation=_T["geometry_msgs/msg/Vector3"](*(float(v) for v in translation)),
            rotation=_T["geometry_msgs/msg/Quaternion"](x=x, y=y, z=z, w=w),
        ),
    )


# The sensors' frames (ship_sensors.sensor_node): FLU, at the body origin, children of the FRD body;
# the estimator's REP-105 `odom` (ENU) coincides with the ENU world.
SENSOR_FRAMES = ("imu_link", "gnss_link", "compass_link")
ESTIMATE_WORLD_FRAME = "odom"


def tf_static_message(
    world_frame_id: str = "world_ned",
    body_frame_id: str = "base_link_frd",
    stamp_ns: int = 0,
    sensor_frames: bool = False,
) -> bytes:
    """The TFMessage (CDR) of world -> world_ned (NED in ENU) and base_link_frd -> base_link (FLU);
    with sensor_frames also base_link_frd -> each of SENSOR_FRAMES (FLU) and world -> odom (identity)."""
    transforms = [
        _transform_stamped(stamp_ns, enu_frame_id(world_frame_id), world_frame_id, (0, 0, 0), Q_ENU_FROM_NED),
        _transform_stamped(stamp_ns, body_frame_id, flu_frame_id(body_frame_id), (0, 0, 0), Q_FRD_FROM_FLU),
    ]
    if sensor_frames:
        transforms += [
            _transform_stamped(stamp_ns, body_frame_id, frame, (0, 0, 0), Q_FRD_FROM_FLU)
            for frame in SENSOR_FRAMES
        ]
        world = enu_frame_id(world_frame_id)
        transforms.append(
            _transform_stamped(
                stamp_ns, world, ESTIMATE_WORLD_FRAME, (0, 0, 0), np.array([1.0, 0.0, 0.0, 0.0])
            )
        )
    return bytes(_TYPESTORE.serialize_cdr(_T[TF_MSGTYPE](transforms=transforms), TF_MSGTYPE))


def _marker(
    ns: str,
    marker_type: int,
    frame_id: str,
    stamp_ns: int,
    points: Array,
    width_m: float,
    rgba,
    frame_locked: bool,
):
    Point = _T["geometry_msgs/msg/Point"]
    return _T[MARKER_MSGTYPE](
        header=_header(stamp_ns, frame_id),
        ns=ns,
        id=0,
        type=marker_type,
        action=ADD,
        pose=_T["geometry_msgs/msg/Pose"](
            position=Point(0.0, 0.0, 0.0), orientation=_T["geometry_msgs/msg/Quaternion"](0.0, 0.0, 0.0, 1.0)
        ),
        scale=_T["geometry_msgs/msg/Vector3"](float(width_m), 0.0, 0.0),  # line width (m)
        color=_T["std_msgs/msg/ColorRGBA"](*(float(c) for c in rgba)),
        lifetime=_T["builtin_interfaces/msg/Duration"](sec=0, nanosec=0),  # forever
        frame_locked=frame_locked,
        points=[Point(float(x), float(y), float(z)) for x, y, z in np.asarray(points, dtype=float)],
        colors=[],
        texture_resource="",
        texture=_T["sensor_msgs/msg/CompressedImage"](
            header=_header(0, ""), format="", data=np.zeros(0, np.uint8)
        ),
        uv_coordinates=[],
        text="",
        mesh_resource="",
        mesh_file=_T["visualization_msgs/msg/MeshFile"](filename="", data=np.zeros(0, np.uint8)),
        mesh_use_embedded_materials=False,
    )


def checked_path_file(expression: str) -> Path:
    """The file that says `expression` was checked as a path (path_function) before: named by a
    digest of the expression and of the parser's source (ship_controller's expressions.py,
    constraints.py), in $XDG_CACHE_HOME (~/.cache)/ship_sil/paths."""
    import hashlib
    import importlib.util
    import os

    digest = hashlib.sha256(expression.encode() + b"\0")
    folder = Path(importlib.util.find_spec("ship_controller").origin).parent
    for name in ("expressions.py", "constraints.py"):
        digest.update((folder / name).read_bytes())
    base = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache")
    return base / "ship_sil" / "paths" / digest.hexdigest()


def check_path_expression(expression: str) -> None:
    """Raise ValueError unless `expression` is a path (path_function); a pass is remembered
    (checked_path_file), so a recorder drawing a path checked before imports no sympy at its
    start (0.5 s): the marker is drawn, and sympy imported, at the first odometry."""
    import contextlib

    marker = None
    with contextlib.suppress(OSError):
        marker = checked_path_file(expression)
        if marker.exists():
            return
    path_function(expression)
    if marker is not None:
        with contextlib.suppress(OSError):
            marker.parent.mkdir(parents=True, exist_ok=True)
            marker.write_text(expression)


@functools.lru_cache(maxsize=16)
def path_function(expression: str):
    """f(x, y) of the controller's constraint expression, vectorised (numpy), and its gradient.

    Parsed by the controller's own parser; every other variable (z, the attitude, t) is
    taken as 0: the path as drawn at t = 0 and zero attitude.  Velocity-level
    expressions (u..r) are not paths and raise ValueError.
    """
    import sympy as sp

    from ship_controller.constraints import ETA, NU, Constraint, parse_constraint

    expr = parse_constraint(Constraint("path", expression))
    if expr.free_symbols & set(NU):
        raise ValueError(f"path '{expression}': a velocity-level constraint is not a curve in x, y")
    x, y = ETA[0], ETA[1]
    expr = expr.subs({s: 0 for s in expr.free_symbols - {x, y}})
    f = sp.lambdify((x, y), expr, modules="numpy")
    grad = sp.lambdify((x, y), [sp.diff(expr, x), sp.diff(expr, y)], modules="numpy")

    def values(xs, ys):
        return np.broadcast_to(np.asarray(f(xs, ys), dtype=float), np.broadcast(xs, ys).shape)

    def gradient(xs, ys):
        gx, gy = grad(xs, ys)
        shape = np.broadcast(xs, ys).shape
        return np.broadcast_to(np.asarray(gx, float), shape), np.broadcast_to(np.asarray(gy, float), shape)

    return values, gradient


def path_points(
    expression: str, center_xy: Sequence[float], half_width_m: float = 40.0, spacing_m: float = 0.2
) -> list[Array]:
    """The zero contour of f(x, y) on a square grid around center_xy (NED, m): (n, 2) pieces.

    contourpy traces the contour on the grid (linear interpolation between nodes); each
    point is then moved onto f = 0 by two Newton steps along the gradient, so |f| at the
    points is at rounding level wherever the gradient does not vanish.
    """
    import contourpy

    f, gradient = path_function(expression)
    n = int(round(2 * half_width_m / spacing_m)) + 1
    xs = np.linspace(center_xy[0] - half_width_m, center_xy[0] + half_width_m, n)
    ys = np.linspace(center_xy[1] - half_width_m, center_xy[1] + half_width_m, n)
    grid_x, grid_y = np.meshgrid(xs, ys)  # z[j, i] = f(xs[i], ys[j])
    lines = contourpy.contour_generator(xs, ys, f(grid_x, grid_y), line_type="Separate").lines(0.0)
    pieces = []
    for line in lines:
        p = np.array(line, dtype=float)
        for _ in range(2):
            value = f(p[:, 0], p[:, 1])
            gx, gy = gradient(p[:, 0], p[:, 1])
            norm2 = gx * gx + gy * gy
            step = np.where(norm2 > 0, value / np.where(norm2 > 0, norm2, 1.0), 0.0)
            p = p - np.column_stack([step * gx, step * gy])
        keep = np.r_[True, np.any(np.abs(np.diff(p, axis=0)) > 1e-12, axis=1)]  # contourpy repeats nodes
        if keep.sum() >= 2:
            pieces.append(p[keep])
    return pieces


def path_marker(
    expression: str,
    center_xy: Sequence[float],
    world_frame_id: str = "world_ned",
    stamp_ns: int = 0,
    half_width_m: float = 40.0,
    spacing_m: float = 0.2,
) -> bytes:
    """The Marker (CDR) of the path in world_frame_id at z = 0: a LINE_STRIP, or a LINE_LIST
    of consecutive segments when the contour has several pieces in the grid."""
    pieces = path_points(expression, center_xy, half_width_m, spacing_m)
    if len(pieces) == 1:
        marker_type, xy = LINE_STRIP, pieces[0]
    else:
        marker_type = LINE_LIST
        xy = np.concatenate([np.repeat(p, 2, axis=0)[1:-1] for p in pieces]) if pieces else np.zeros((0, 2))
    points = np.column_stack([xy, np.zeros(len(xy))])
    msg = _marker("path", marker_type, world_frame_id, stamp_ns, points, 0.15, (0.1, 0.8, 0.2, 1.0), False)
    return bytes(_TYPESTORE.serialize_cdr(msg, MARKER_MSGTYPE))


def hull_segments(vessel) -> Array:
    """The two demi-hulls as line segments (2k, 3) in the body frame (FRD, m), CO at midships.

    Each demi-hull: length L, beam B_h, centreline at y = +-s/2 (s = hull_spacing), a
    waterline outline (z = 0) and a keel outline (z = T, the draught) joined at the
    stern corners and the bow; the bow is drawn as a point over the forward 15 % of L
    (a drawing choice, not the model's hull form).
    """
    L, B_h, s, T = (float(vessel[k]) for k in ("length", "demihull_beam", "hull_spacing", "draught"))
    segments = []
    for y_c in (-s / 2, s / 2):
        outline = [
            (-L / 2, y_c - B_h / 2),
            (0.35 * L, y_c - B_h / 2),
            (L / 2, y_c),
            (0.35 * L, y_c + B_h / 2),
            (-L / 2, y_c + B_h / 2),
        ]
        ring = outline + outline[:1]
        for z in (0.0, T):
            for (x0, y0), (x1, y1) in zip(ring[:-1], ring[1:], strict=True):
                segments += [(x0, y0, z), (x1, y1, z)]
        for x0, y0 in (outline[0], outline[2], outline[4]):
            segments += [(x0, y0, 0.0), (x0, y0, T)]
    return np.array(segments, dtype=float)


def hull_marker(vessel, body_frame_id: str = "base_link_frd", stamp_ns: int = 0) -> bytes:
    """The Marker (CDR) of the hull outline, a LINE_LIST in body_frame_id, frame locked."""
    msg = _marker(
        "hull", LINE_LIST, body_frame_id, stamp_ns, hull_segments(vessel), 0.05, (1.0, 0.6, 0.1, 1.0), True
    )
    return bytes(_TYPESTORE.serialize_cdr(msg, MARKER_MSGTYPE))


def static_messages(
    namespace: str = "/ship",
    path_expression: str = "",
    vessel=None,
    world_frame_id: str = "world_ned",
    body_frame_id: str = "base_link_frd",
    start_xy: Sequence[float] = (0.0, 0.0),
    stamp_ns: int = 0,
    sensor_frames: bool = False,
) -> list[tuple[str, str, bytes]]:
    """(topic, msgtype, CDR) of what a bag carries once, at its start: /tf_static, the hull
    marker, and the path marker when path_expression is given (grid around start_xy, NED m).

    vessel: a ship_plant.vessel.VesselParameters (None: the packaged catamaran).
    Raises ValueError (ship_controller's ConstraintError) for a bad expression.
    """
    if vessel is None:
        from ship_plant.vessel import load_vessel

        vessel = load_vessel()
    out = [
        (
            TF_STATIC_TOPIC,
            TF_MSGTYPE,
            tf_static_message(world_frame_id, body_frame_id, stamp_ns, sensor_frames),
        ),
        (resolve(HULL_MARKER_TOPIC, namespace), MARKER_MSGTYPE, hull_marker(vessel, body_frame_id, stamp_ns)),
    ]
    if path_expression:
        marker = path_marker(path_expression, start_xy, world_frame_id, stamp_ns)
        out.append((resolve(PATH_MARKER_TOPIC, namespace), MARKER_MSGTYPE, marker))
    return out


# --- reading transforms back (tests, tools) -----------------------------------------------


def transform_matrix(transform) -> Array:
    """4 x 4 homogeneous matrix of a (decoded) geometry_msgs/Transform: parent <- child."""
    t, q = transform.translation, transform.rotation
    out = np.eye(4)
    out[:3, :3] = quaternion_to_rotation([q.w, q.x, q.y, q.z])
    out[:3, 3] = [t.x, t.y, t.z]
    return out


def enu_flu_pose(position_ned: Sequence[float], quaternion_wxyz: Sequence[float]) -> Array:
    """The odometry pose (NED position, body FRD -> NED quaternion) as a 4 x 4 ENU <- FLU matrix.

    Converted angle by angle, independently of the transforms: ENU position (y, x, -z);
    roll phi, pitch -theta, yaw pi/2 - psi (ZYX Euler angles, ship_plant.kinematics).
    """
    phi, theta, psi = quaternion_to_euler(quaternion_wxyz)
    out = np.eye(4)
    out[:3, :3] = Rzyx(phi, -theta, np.pi / 2 - psi)
    out[:3, 3] = [position_ned[1], position_ned[0], -position_ned[2]]
    return out


def chain(transforms: dict[str, tuple[str, Array]], parent: str, child: str) -> Array:
    """parent <- child as a 4 x 4 matrix from {child frame: (its parent, matrix)} (tf's tree)."""
    out = np.eye(4)
    frame = child
    while frame != parent:
        if frame not in transforms:
            raise KeyError(f"no transform from '{parent}' to '{child}' (stuck at '{frame}')")
        frame, matrix = transforms[frame]
        out = matrix @ out
    return out


# --- the Foxglove layout ---------------------------------------------------------------------


def foxglove_layout_path() -> Path:
    """The packaged Foxglove layout (3D view of /tf and the markers, roll, path error, wrench)."""
    return Path(str(resources.files("ship_bringup") / "foxglove" / "ship_sil_layout.json"))


def layout_topics(layout: dict) -> set[str]:
    """Every topic a Foxglove layout names: 3D panel topics and the topics of plot paths."""
    topics: set[str] = set()
    for config in layout["configById"].values():
        topics |= set(config.get("topics", {}))
        for path in config.get("paths", []):
            topics.add(path["value"].split(".", 1)[0])  # ROS topic names hold no '.'
    return topics


# --- what a recorder calls -----------------------------------------------------------------


def _quietly(function, *args) -> None:
    """function(*args) in a thread, its exception dropped (the caller's own call raises it again)."""
    try:
        function(*args)
    except Exception:  # noqa: BLE001 (raised again where it is used)
        pass


class BagFrames:
    """The frame messages of one recording: /tf_static and the markers at the first odometry,
    a /tf per odometry.

        frames = BagFrames("/ship", path_expression, vessel_file)   # at start: checks both
        for topic in frames.topics: add a bag connection (msgtype frames.topics[topic],
                                    offered QoS frames.qos[topic])
        on each odometry written:   for topic, raw in frames.on_odometry(odom_cdr, odom):
                                        write raw on topic at the odometry's bag time

    odom is the decoded odometry (rosbags): its frame ids and the start position of the
    path grid.  A bad expression or vessel file raises ValueError here, at start.
    """

    def __init__(
        self,
        namespace: str = "/ship",
        path_expression: str = "",
        vessel_file: str = "",
        sensor_frames: bool = False,
    ) -> None:
        from ship_plant.vessel import load_vessel

        self.namespace = namespace
        self.sensor_frames = sensor_frames
        self.path_expression = path_expression
        self.vessel = load_vessel(vessel_file or None)
        self._path_ready: threading.Thread | None = None
        if path_expression:
            check_path_expression(path_expression)  # fails now, naming the expression, not at the first step
            # sympy and the path's functions while the recorder waits for the graph, not in the
            # first odometry's callback (a callback that long made the recorder trail the run)
            self._path_ready = threading.Thread(
                target=_quietly, args=(path_function, path_expression), name="path_function", daemon=True
            )
            self._path_ready.start()
        self.topics = frame_topics(namespace)
        if not path_expression:
            del self.topics[resolve(PATH_MARKER_TOPIC, namespace)]
        self.qos = {
            resolve(t, namespace): [q] for t, q in FRAME_QOS.items() if resolve(t, namespace) in self.topics
        }
        self.started = False

    def on_odometry(self, odom_cdr: bytes, odom) -> list[tuple[str, bytes]]:
        out = []
        if not self.started:
            self.started = True
            if self._path_ready is not None:
                self._path_ready.join()
            p = odom.pose.pose.position
            static = static_messages(
                self.namespace,
                self.path_expression,
                self.vessel,
                odom.header.frame_id,
                odom.child_frame_id,
                (p.x, p.y),
                odom.header.stamp.sec * 1_000_000_000 + odom.header.stamp.nanosec,
                self.sensor_frames,
            )
            out += [(topic, raw) for topic, _, raw in static]
        out.append((TF_TOPIC, tf_from_odometry(odom_cdr)))
        return out
