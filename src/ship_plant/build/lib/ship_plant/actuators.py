"""Real actuators: what propellers, rudders, tunnel thrusters and fins can push, and how fast.

The paper applies its control force on all six degrees of freedom; a ship has a few
actuators, each bounded, slow and (rudders, fins) only effective with flow.  An actuator set
(config/catamaran_actuators.yaml) names them; this module is its ROS-free model:

* `ActuatorSet.respond`: each command channel's dynamics (bounds, first-order lag, rate limit);
* `ActuatorSet.generalised_force`: the body wrench of what the actuators deliver at a velocity;
* `ActuatorSet.force_matrix` / `commands_from_forces`: the linear allocation model tau = B f
  over force variables f (thrust, rudder lift, fin lift, azimuth Fx/Fy) and its inverse.

Frames: body FRD about CO (midships, centreline, waterline), as the plant.  Sign
conventions: thrust along +x (forward) or +y (starboard, tunnel); a positive rudder angle
gives lift along +y; a positive fin angle gives lift along the fin's `lift_direction`.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path

import numpy as np

from .parameter_file import check_value, read_yaml

Array = np.ndarray

KINDS = ("propeller", "propeller_rudder", "azimuth", "tunnel", "fin")
QUANTITIES = ("thrust", "angle")
# Which command channels each kind has (thrust before angle, the channel order).
_KIND_CHANNELS: dict[str, tuple[str, ...]] = {
    "propeller": ("thrust",),
    "propeller_rudder": ("thrust", "angle"),
    "azimuth": ("thrust", "angle"),
    "tunnel": ("thrust",),
    "fin": ("angle",),
}
# Fields besides name, kind, position and the channels: (vector length or 0, bound, required).
_KIND_FIELDS: dict[str, dict[str, tuple[int, str, bool]]] = {
    "propeller": {},
    "propeller_rudder": {
        "propeller_diameter": (0, ">0", True),
        "rudder_position": (3, "any", True),
        "rudder_area": (0, ">0", True),
        "lift_slope": (0, ">0", True),
        "stall_angle": (0, ">0", True),
    },
    "azimuth": {},
    "tunnel": {"speed_loss_half_speed": (0, ">0", False)},
    "fin": {
        "lift_direction": (3, "any", True),
        "fin_area": (0, ">0", True),
        "lift_slope": (0, ">0", True),
        "stall_angle": (0, ">0", True),
    },
}
_CHANNEL_FIELDS = ("min", "max", "time_constant", "max_rate")
_NAME = re.compile(r"^[A-Za-z][A-Za-z0-9_]*$")  # a ROS topic name token


class ActuatorSetError(ValueError):
    """An actuator file is missing a field or holds a bad value (the field is named)."""


@dataclass(frozen=True)
class Channel:
    """One command input of one actuator: its bounds and dynamics."""

    actuator: str  # actuator name, e.g. "port"
    quantity: str  # "thrust" (N) or "angle" (rad)
    minimum: float
    maximum: float
    time_constant: float  # s, first-order lag
    max_rate: float  # unit/s

    @property
    def topic(self) -> str:
        """The command topic relative to the ship namespace, VRX 2.x's: thrusters/<name>/thrust or /pos."""
        return f"thrusters/{self.actuator}/{'thrust' if self.quantity == 'thrust' else 'pos'}"

    @property
    def name(self) -> str:
        """The channel's name, <actuator>.<quantity>, for logs and diagnostics."""
        return f"{self.actuator}.{self.quantity}"


@dataclass(frozen=True)
class Actuator:
    """One actuator; the kind decides which optional fields are set (None otherwise)."""

    name: str
    kind: str
    position: tuple[float, float, float]  # m, body FRD about CO: the propeller / thruster / fin
    channels: tuple[Channel, ...]
    propeller_diameter: float | None = None  # m, propeller_rudder: sets the slipstream
    rudder_position: tuple[float, float, float] | None = None  # m, the rudder's centre of effort
    rudder_area: float | None = None  # m^2
    fin_area: float | None = None  # m^2
    lift_slope: float | None = None  # 1/rad, dC_L/d(angle) of the rudder or fin
    stall_angle: float | None = None  # rad, lift held at its value beyond it
    lift_direction: tuple[float, float, float] | None = None  # fin: unit lift direction at positive angle
    speed_loss_half_speed: float | None = None  # m/s, tunnel: speed where the force has halved

    @property
    def force_names(self) -> tuple[str, ...]:
        """The allocation's force variables of this actuator."""
        return tuple(f"{self.name}.{n}" for n in _FORCE_VARIABLES[self.kind])


_FORCE_VARIABLES: dict[str, tuple[str, ...]] = {
    "propeller": ("thrust",),
    "propeller_rudder": ("thrust", "rudder_lift"),
    "azimuth": ("force_x", "force_y"),
    "tunnel": ("force_y",),
    "fin": ("lift",),
}


def _column(direction: Array, position: Array) -> Array:
    """The wrench [d; r x d] of a unit force along direction at position (np.cross is slow)."""
    dx, dy, dz = direction[0], direction[1], direction[2]
    rx, ry, rz = position[0], position[1], position[2]
    return np.array([dx, dy, dz, ry * dz - rz * dy, rz * dx - rx * dz, rx * dy - ry * dx])


_EX = np.array([1.0, 0.0, 0.0])
_EY = np.array([0.0, 1.0, 0.0])


def _axial_inflow(nu: Array, position: Array) -> float:
    """u of the water past a point of the hull: (nu_1 + omega x r)_x = u + q z - r y."""
    return float(nu[0] + nu[4] * position[2] - nu[5] * position[1])


@dataclass(frozen=True)
class ActuatorSet:
    """A validated actuator set and its models (see the module docstring)."""

    source: str
    actuators: tuple[Actuator, ...]
    channels: tuple[Channel, ...]  # actuator order, thrust before angle
    lower: Array = field(init=False, repr=False, compare=False)  # (n_channels,) channel minima
    upper: Array = field(init=False, repr=False, compare=False)
    time_constants: Array = field(init=False, repr=False, compare=False)
    max_rates: Array = field(init=False, repr=False, compare=False)
    # per actuator: index of its thrust / angle channel (-1 if none) and of its first force variable
    _thrust_index: tuple[int, ...] = field(init=False, repr=False, compare=False)
    _angle_index: tuple[int, ...] = field(init=False, repr=False, compare=False)
    _force_index: tuple[int, ...] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        def put(name: str, value: object) -> None:
            object.__setattr__(self, name, value)

        put("lower", np.array([c.minimum for c in self.channels], dtype=float))
        put("upper", np.array([c.maximum for c in self.channels], dtype=float))
        put("time_constants", np.array([c.time_constant for c in self.channels], dtype=float))
        put("max_rates", np.array([c.max_rate for c in self.channels], dtype=float))
        where = {(c.actuator, c.quantity): i for i, c in enumerate(self.channels)}
        put("_thrust_index", tuple(where.get((a.name, "thrust"), -1) for a in self.actuators))
        put("_angle_index", tuple(where.get((a.name, "angle"), -1) for a in self.actuators))
        starts, k = [], 0
        for a in self.actuators:
            starts.append(k)
            k += len(_FORCE_VARIABLES[a.kind])
        put("_force_index", tuple(starts))

    # -- sizes and names ---------------------------------------------------------------------
    @property
    def n_channels(self) -> int:
        return len(self.channels)

    @property
    def force_names(self) -> tuple[str, ...]:
        """The allocation's force variables f, in the order of force_matrix's columns."""
        return tuple(n for a in self.actuators for n in a.force_names)

    @property
    def n_forces(self) -> int:
        return len(self.force_names)

    def channel_index(self, actuator: str, quantity: str) -> int:
        """Index of a channel in the channel vectors (KeyError if the set has none)."""
        for i, c in enumerate(self.channels):
            if c.actuator == actuator and c.quantity == quantity:
                return i
        raise KeyError(f"{actuator}.{quantity}")

    # -- channel dynamics --------------------------------------------------------------------
    def initial(self) -> Array:
        """Delivered values at rest: 0, clipped into each channel's bounds."""
        return np.clip(np.zeros(self.n_channels), self.lower, self.upper)

    def respond(self, delivered: Array, command: Array, dt: float) -> Array:
        """Next delivered values after dt: the command clipped to the bounds, followed by the
        exact first-order lag over dt (a held command), the change limited to max_rate dt."""
        x = np.asarray(delivered, dtype=float)
        target = np.clip(np.asarray(command, dtype=float), self.lower, self.upper)
        with np.errstate(divide="ignore"):
            decay = np.where(self.time_constants > 0, np.exp(-dt / self.time_constants), 0.0)
        lagged = target + (x - target) * decay
        step = np.clip(lagged - x, -self.max_rates * dt, self.max_rates * dt)
        return np.clip(x + step, self.lower, self.upper)

    # -- force model -------------------------------------------------------------------------
    def _dynamic_pressure_factor(self, a: Actuator, nu: Array, thrust: float, rho: float) -> float:
        """k q of a lifting surface: lift = k q * angle, q = V|V| with sign (negative: flow from astern).

        Rudder: V_R^2 = u_R^2 + 8 T / (rho pi D^2), the far-slipstream speed of momentum theory
        (Fossen 2021 ch. 9; Molland & Turnock 2007), thrust T >= 0 only.  Fin: V = u at the fin."""
        if a.kind == "propeller_rudder":
            u = _axial_inflow(nu, np.asarray(a.rudder_position))
            assert a.propeller_diameter is not None and a.rudder_area is not None
            slip = 8.0 * max(thrust, 0.0) / (rho * math.pi * a.propeller_diameter**2)
            q = u * abs(u) + slip
            area = a.rudder_area
        else:
            u = _axial_inflow(nu, np.asarray(a.position))
            q = u * abs(u)
            assert a.fin_area is not None
            area = a.fin_area
        assert a.lift_slope is not None
        return 0.5 * rho * area * a.lift_slope * q

    def _tunnel_factor(self, a: Actuator, nu: Array) -> float:
        """Fraction of the bollard side force left at forward speed: 1 / (1 + (u/u_half)^2)."""
        if a.speed_loss_half_speed is None:
            return 1.0
        u = _axial_inflow(nu, np.asarray(a.position))
        return 1.0 / (1.0 + (u / a.speed_loss_half_speed) ** 2)

    def _lift_direction(self, a: Actuator) -> Array:
        return _EY if a.kind == "propeller_rudder" else np.asarray(a.lift_direction, dtype=float)

    def _effective_angle_range(self, a: Actuator, i_angle: int) -> tuple[float, float]:
        """Angles that produce lift: the channel bounds within +-stall_angle."""
        assert a.stall_angle is not None
        return max(self.lower[i_angle], -a.stall_angle), min(self.upper[i_angle], a.stall_angle)

    def generalised_force(self, delivered: Array, nu: Array, rho: float) -> Array:
        """The body wrench [X Y Z K M N] about CO of the delivered channel values at velocity nu."""
        d = np.asarray(delivered, dtype=float)
        nu = np.asarray(nu, dtype=float)
        tau = np.zeros(6)
        for a, it, ia in zip(self.actuators, self._thrust_index, self._angle_index, strict=True):
            r = np.asarray(a.position, dtype=float)
            if a.kind == "propeller":
                tau += d[it] * _column(_EX, r)
            elif a.kind == "tunnel":
                tau += self._tunnel_factor(a, nu) * d[it] * _column(_EY, r)
            elif a.kind == "azimuth":
                alpha = d[ia]
                tau += d[it] * _column(np.array([math.cos(alpha), math.sin(alpha), 0.0]), r)
            else:
                thrust = d[it] if a.kind == "propeller_rudder" else 0.0
                if a.kind == "propeller_rudder":
                    tau += thrust * _column(_EX, r)
                    r = np.asarray(a.rudder_position, dtype=float)
                assert a.stall_angle is not None
                angle = min(max(d[ia], -a.stall_angle), a.stall_angle)
                lift = self._dynamic_pressure_factor(a, nu, thrust, rho) * angle
                tau += lift * _column(self._lift_direction(a), r)
        return tau

    def force_matrix(
        self,
        nu: Array,
        rho: float,
        delivered: Array | None = None,
        lower: Array | None = None,
        upper: Array | None = None,
    ) -> tuple[Array, Array, Array]:
        """The allocation model tau = B f at velocity nu: (B (6, n_f), f_min, f_max).

        Columns are linear in f for every kind.  Bounds: thrust, the channel's; tunnel force,
        the channel's times the speed-loss factor; azimuth Fx, Fy within +-T_max/sqrt(2) (the
        square inscribed in the thrust disc, so any f inside is deliverable at some angle);
        fin lift, k u|u| times the angle range within stall (so it grows with u^2); rudder
        lift, k q times the angle range within stall, with q from the slipstream of the
        delivered thrust when `delivered` is given (what the propeller gives now: the lift
        stays deliverable if the thrust does not drop), else of the maximum thrust (the most
        the rudder can give: optimistic when the allocated thrust is smaller).
        lower, upper (n_channels,): channel bounds to use instead of the set's (what the
        channels can reach within a step, ship_controller.actuation.reachable)."""
        lower = self.lower if lower is None else np.asarray(lower, dtype=float)
        upper = self.upper if upper is None else np.asarray(upper, dtype=float)
        nu = np.asarray(nu, dtype=float)
        B = np.zeros((6, self.n_forces))
        lo = np.zeros(self.n_forces)
        hi = np.zeros(self.n_forces)
        for a, it, ia, k in zip(
            self.actuators, self._thrust_index, self._angle_index, self._force_index, strict=True
        ):
            r = np.asarray(a.position, dtype=float)
            if a.kind in ("propeller", "propeller_rudder"):
                B[:, k] = _column(_EX, r)
                lo[k], hi[k] = lower[it], upper[it]
            if a.kind == "tunnel":
                e = self._tunnel_factor(a, nu)
                B[:, k] = _column(_EY, r)
                lo[k], hi[k] = e * lower[it], e * upper[it]
            elif a.kind == "azimuth":
                t_max = max(abs(lower[it]), abs(upper[it])) / math.sqrt(2.0)
                B[:, k] = _column(_EX, r)
                B[:, k + 1] = _column(_EY, r)
                lo[k : k + 2], hi[k : k + 2] = -t_max, t_max
            elif a.kind in ("propeller_rudder", "fin"):
                j = k + 1 if a.kind == "propeller_rudder" else k
                thrust = 0.0
                if a.kind == "propeller_rudder":
                    thrust = upper[it] if delivered is None else float(np.asarray(delivered)[it])
                    r = np.asarray(a.rudder_position, dtype=float)
                kq = self._dynamic_pressure_factor(a, nu, thrust, rho)
                # the lift of angles beyond stall is the stall's: clip each end (never an empty range)
                amin = min(max(lower[ia], -a.stall_angle), a.stall_angle)
                amax = min(max(upper[ia], -a.stall_angle), a.stall_angle)
                B[:, j] = _column(self._lift_direction(a), r)
                ends = (kq * amin, kq * amax)
                lo[j], hi[j] = min(ends) + 0.0, max(ends) + 0.0  # + 0.0: no -0.0 above a +0.0
        return B, lo, hi

    def commands_from_forces(self, f: Array, nu: Array, rho: float, delivered: Array | None = None) -> Array:
        """Channel commands that deliver the force variables f at nu (force_matrix's inverse).

        Thrusts are clipped to their bounds; an angle is lift / (k q) with q from the commanded
        thrust (rudder) or the inflow (fin), clipped to the channel and stall; where k q = 0
        the angle command is 0.  Azimuth: T = |F|, alpha = atan2(Fy, Fx) (reversed thrust at
        alpha - pi when the angle bound requires it and the thrust may be negative); at F = 0
        the delivered angle is held if `delivered` is given, else 0."""
        f = np.asarray(f, dtype=float)
        nu = np.asarray(nu, dtype=float)
        cmd = np.zeros(self.n_channels)
        for a, it, ia, k in zip(
            self.actuators, self._thrust_index, self._angle_index, self._force_index, strict=True
        ):
            if a.kind in ("propeller", "propeller_rudder"):
                cmd[it] = f[k]
            elif a.kind == "tunnel":
                cmd[it] = f[k] / self._tunnel_factor(a, nu)
            elif a.kind == "azimuth":
                fx, fy = f[k], f[k + 1]
                thrust = math.hypot(fx, fy)
                if thrust == 0.0:
                    alpha = 0.0 if delivered is None else float(np.asarray(delivered)[ia])
                else:
                    alpha = math.atan2(fy, fx)
                    if not self.lower[ia] <= alpha <= self.upper[ia] and self.lower[it] < 0.0:
                        flipped = alpha - math.copysign(math.pi, alpha)
                        if self.lower[ia] <= flipped <= self.upper[ia]:
                            alpha, thrust = flipped, -thrust
                cmd[it], cmd[ia] = thrust, alpha
            if a.kind in ("propeller_rudder", "fin"):
                j = k + 1 if a.kind == "propeller_rudder" else k
                thrust = 0.0
                if a.kind == "propeller_rudder":
                    cmd[it] = min(max(cmd[it], self.lower[it]), self.upper[it])
                    thrust = cmd[it]
                kq = self._dynamic_pressure_factor(a, nu, thrust, rho)
                amin, amax = self._effective_angle_range(a, ia)
                cmd[ia] = 0.0 if kq == 0.0 else min(max(f[j] / kq, amin), amax)
        return np.clip(cmd, self.lower, self.upper)


# -- the file ----------------------------------------------------------------------------------
def default_actuator_file() -> Path:
    """The actuator set of the paper's catamaran, shipped with the package."""
    return Path(str(resources.files("ship_plant") / "config" / "catamaran_actuators.yaml"))


def load_actuator_set(path: str | Path | None = None) -> ActuatorSet:
    """Read and validate an actuator file (the packaged catamaran set when path is None or "")."""
    path = Path(path) if path else default_actuator_file()
    return actuator_set_from_dict(read_yaml(path, "actuator", ActuatorSetError), source=str(path))


def actuator_set_from_dict(data: object, source: str = "<dict>") -> ActuatorSet:
    """Validate a parsed actuator file: every field known, present and in range, else the field named."""

    def error(where: str, why: str) -> ActuatorSetError:
        return ActuatorSetError(f"actuator file {source}: {where}: {why}")

    if not isinstance(data, dict):
        raise error("top level", "must be a mapping with the key 'actuators'")
    unknown = sorted(set(data) - {"actuators"})
    if unknown:
        raise error(str(unknown[0]), "unknown field (expected only 'actuators')")
    items = data.get("actuators")
    if not isinstance(items, list) or not items:
        raise error("actuators", "missing" if items is None else "must be a non-empty list of actuators")
    actuators: list[Actuator] = []
    for n, item in enumerate(items):
        where = f"actuators[{n}]"
        if not isinstance(item, dict):
            raise error(where, "must be a mapping")
        name = item.get("name")
        if not isinstance(name, str) or not _NAME.match(name):
            raise error(f"{where}.name", f"must be letters, digits and _ (a topic token), got {name!r}")
        if name in {a.name for a in actuators}:
            raise error(f"{where}.name", f"duplicate actuator name {name!r}")
        where = f"actuators.{name}"
        kind = item.get("kind")
        if kind not in KINDS:
            raise error(f"{where}.kind", f"must be one of {list(KINDS)}, got {kind!r}")
        fields = _KIND_FIELDS[kind]
        allowed = {"name", "kind", "position", *_KIND_CHANNELS[kind], *fields}
        unknown = sorted(set(item) - allowed)
        if unknown:
            raise error(f"{where}.{unknown[0]}", f"unknown field for kind {kind}")
        values: dict[str, object] = {}
        for key, (length, bound, required) in {"position": (3, "any", True), **fields}.items():
            if key not in item:
                if required:
                    raise error(f"{where}.{key}", "missing field")
                continue
            why = check_value(item[key], length, bound)
            if why:
                raise error(f"{where}.{key}", why)
            raw = item[key]
            values[key] = float(raw) if length == 0 else tuple(float(x) for x in raw)
        channels = tuple(
            _channel(item, name, quantity, f"{where}.{quantity}", error) for quantity in _KIND_CHANNELS[kind]
        )
        if "stall_angle" in values and not float(values["stall_angle"]) <= math.pi / 2:  # type: ignore[arg-type]
            raise error(f"{where}.stall_angle", f"must be <= pi/2, got {values['stall_angle']!r}")
        if kind == "fin":
            d = np.array(values["lift_direction"])
            if abs(np.linalg.norm(d) - 1.0) > 1e-6:
                raise error(f"{where}.lift_direction", f"must be a unit vector, norm {np.linalg.norm(d)!r}")
            if abs(d[0]) > 1e-6:
                raise error(f"{where}.lift_direction", "must be perpendicular to the inflow (x component 0)")
        actuators.append(Actuator(name=name, kind=kind, channels=channels, **values))  # type: ignore[arg-type]
    return ActuatorSet(
        source=source,
        actuators=tuple(actuators),
        channels=tuple(c for a in actuators for c in a.channels),
    )


def _channel(item: dict, actuator: str, quantity: str, where: str, error) -> Channel:  # type: ignore[no-untyped-def]
    """One validated command channel {min, max, time_constant, max_rate}."""
    body = item.get(quantity)
    if not isinstance(body, dict):
        why = "must be a mapping of min, max, time_constant, max_rate"
        raise error(where, "missing field" if body is None else why)
    unknown = sorted(set(body) - set(_CHANNEL_FIELDS))
    if unknown:
        raise error(f"{where}.{unknown[0]}", "unknown field")
    for key in _CHANNEL_FIELDS:
        if key not in body:
            raise error(f"{where}.{key}", "missing field")
        bound = {"time_constant": ">=0", "max_rate": ">0"}.get(key, "any")
        why = check_value(body[key], 0, bound)
        if why:
            raise error(f"{where}.{key}", why)
    lo, hi = float(body["min"]), float(body["max"])
    if lo > hi:
        raise error(f"{where}.min", f"must be <= max ({hi!r}), got {lo!r}")
    if quantity == "angle":
        for key, value in (("min", lo), ("max", hi)):
            if abs(value) > math.pi:
                raise error(f"{where}.{key}", f"an angle must be within [-pi, pi], got {value!r}")
    return Channel(
        actuator=actuator,
        quantity=quantity,
        minimum=lo,
        maximum=hi,
        time_constant=float(body["time_constant"]),
        max_rate=float(body["max_rate"]),
    )
