"""Guidance on an implicit curve f(x, y) = 0 for the baseline controllers: LOS and a reference model.

The curve is the controller's `path.curve` (ship_controller.path: parsed by the same
constraint language, its tangent the same unit_tangent d (f_y, -f_x) / |grad f|, its
nearest point the same closest_points).  At the nearest point q of the ship's position p
(Fossen 2021 ch. 12.4, MSS `ALOSpsiHermite`: the LOS law at the closest point of a curve):

- pi_h = atan2(t_y, t_x), the path-tangential angle;
- kappa = d pi_h / ds, the signed curvature along the direction of travel (> 0: the path
  turns to starboard, r > 0), of the implicit curve:
  kappa = -d (f_y^2 f_xx - 2 f_x f_y f_xy + f_x^2 f_yy) / |grad f|^3;
- y_e = -(p_x - q_x) sin pi_h + (p_y - q_y) cos pi_h, the signed cross-track error,
  > 0 to starboard of the direction of travel (Fossen 2021 eq. 12.55).

Adaptive LOS (MSS `ALOSpsi`, Fossen 2023, IEEE TCST 31(6) 2887-2894):
psi_ref = pi_h - beta_hat - atan(y_e / Delta), beta_hat <- beta_hat + h gamma Delta y_e /
sqrt(Delta^2 + y_e^2): a ship to starboard (y_e > 0) is steered to port.

Third-order reference model (Fossen 2021 eq. 12.10; MSS `refModel`, PVS `refModel3`, with
MSS's ssa): j_d = w^3 ssa(psi_ref - psi_d) - (2 zeta + 1) w^2 r_d - (2 zeta + 1) w a_d.

Everything is batch-first: arrays of N ships' positions.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ship_plant.kinematics import Array

from .path import closest_points, curve_expression, unit_tangent


def ssa(angle):
    """The smallest signed angle, in [-pi, pi) (MSS `ssa`)."""
    return (np.asarray(angle, dtype=float) + np.pi) % (2.0 * np.pi) - np.pi


# path.closest_points' iterations from the ship's own position: the baselines stay within
# centimetres of curves of 20 m radius or more, where 4 give the nearest point to rounding
# (measured against 8: the same cross-track to 1e-15 m on the circle and the sine river).
NEAREST_ITERATIONS = 4


def _shaped(value, shape) -> Array:
    """value (a lambdified expression, possibly a constant) as a float array of shape."""
    a = np.asarray(value, dtype=float)
    return a if a.shape == shape else np.full(shape, a)


@dataclass(frozen=True)
class PathPoint:
    """The nearest points of the curve to N positions: each field (N,)."""

    x: Array  # q_x, m
    y: Array  # q_y, m
    angle: Array  # pi_h, rad
    curvature: Array  # kappa, 1/m, > 0 turning to starboard
    cross_track: Array  # y_e, m, > 0 to starboard of the direction of travel
    curvature_rate: Array  # d kappa / ds, 1/m^2 (a central difference along the curve)


class Curve:
    """f(x, y) of a `path.curve` text with its gradient and Hessian (sympy, once), numpy after."""

    def __init__(self, curve: str, direction: int = 1) -> None:
        import sympy as sp

        from .constraints import ETA

        if direction not in (1, -1):
            raise ValueError(f"direction must be +1 or -1, got {direction}")
        x, y = ETA[0], ETA[1]
        f = curve_expression(curve)
        fx, fy = sp.diff(f, x), sp.diff(f, y)
        self.text, self.direction = curve, direction
        self._f = sp.lambdify((x, y), f, modules="numpy")
        self._grad = sp.lambdify((x, y), [fx, fy], modules="numpy")
        self._hess = sp.lambdify((x, y), [sp.diff(fx, x), sp.diff(fx, y), sp.diff(fy, y)], modules="numpy")

    def value(self, xs, ys) -> Array:
        return _shaped(self._f(xs, ys), np.shape(xs))

    def gradient(self, xs, ys) -> tuple[Array, Array]:
        gx, gy = self._grad(xs, ys)
        return _shaped(gx, np.shape(xs)), _shaped(gy, np.shape(xs))

    def tangent(self, xs, ys) -> tuple[Array, Array]:
        """The unit tangent in the direction of travel (path.unit_tangent)."""
        gx, gy = self.gradient(xs, ys)
        return unit_tangent(gx, gy, self.direction)

    def curvature(self, xs, ys) -> Array:
        """Signed curvature d pi_h / ds of the level curve through (xs, ys)."""
        gx, gy = self.gradient(xs, ys)
        fxx, fxy, fyy = (_shaped(h, np.shape(xs)) for h in self._hess(xs, ys))
        norm = np.hypot(gx, gy)
        return -self.direction * (gy * gy * fxx - 2.0 * gx * gy * fxy + gx * gx * fyy) / norm**3

    def nearest(self, xs, ys, iterations: int = NEAREST_ITERATIONS, ds: float = 1e-3) -> PathPoint:
        """pi_h, kappa, y_e (and d kappa / ds) at the curve's points nearest to (xs, ys)."""
        px, py = np.atleast_1d(np.asarray(xs, float)), np.atleast_1d(np.asarray(ys, float))
        qx, qy = closest_points(self.value, self.gradient, px, py, iterations)
        tx, ty = self.tangent(qx, qy)
        angle = np.arctan2(ty, tx)
        cross = -(px - qx) * np.sin(angle) + (py - qy) * np.cos(angle)
        kappa = self.curvature(qx, qy)
        rate = (self.curvature(qx + ds * tx, qy + ds * ty) - self.curvature(qx - ds * tx, qy - ds * ty)) / (
            2 * ds
        )
        return PathPoint(qx, qy, angle, kappa, cross, rate)


@dataclass
class AdaptiveLOS:
    """MSS `ALOSpsi` for N ships: psi_ref = pi_h - beta_hat - atan(y_e / Delta).

    The crab-angle estimate beta_hat (N,) is integrated by forward Euler with the step h the
    caller gives (the controller's sample time)."""

    lookahead: float  # Delta, m (a number, or (N,): each ship its own)
    adaptation: float  # gamma, 1/(m s)
    ships: int = 1
    beta_hat: Array = field(init=False)

    def __post_init__(self) -> None:
        if not np.all(np.asarray(self.lookahead) > 0) or not np.all(np.asarray(self.adaptation) >= 0):
            raise ValueError(
                f"ALOS: lookahead > 0 and adaptation >= 0, got {self.lookahead}, {self.adaptation}"
            )
        self.beta_hat = np.zeros(self.ships)

    def heading(self, point: PathPoint) -> Array:
        """psi_ref (N,) at the current beta_hat."""
        return point.angle - self.beta_hat - np.arctan(point.cross_track / self.lookahead)

    def adaptation_rate(self, point: PathPoint) -> Array:
        """d beta_hat / dt = gamma Delta y_e / sqrt(Delta^2 + y_e^2)."""
        d = self.lookahead
        return self.adaptation * d * point.cross_track / np.hypot(d, point.cross_track)

    def heading_rate(self, point: PathPoint, x_dot, y_dot) -> Array:
        """d psi_ref / dt along the motion (x_dot, y_dot) (NED, m/s), at the current beta_hat:
        kappa s_dot - d beta_hat / dt - Delta y_e_dot / (Delta^2 + y_e^2), with the closest
        point's speed s_dot = (p_dot . t) / (1 - kappa y_e) and y_e_dot = p_dot . n."""
        c, s = np.cos(point.angle), np.sin(point.angle)
        along = x_dot * c + y_dot * s
        cross = -x_dot * s + y_dot * c
        s_dot = along / (1.0 - point.curvature * point.cross_track)
        d = self.lookahead
        return (
            point.curvature * s_dot - self.adaptation_rate(point) - d * cross / (d * d + point.cross_track**2)
        )

    def update(self, point: PathPoint, h: float) -> None:
        """beta_hat <- beta_hat + h gamma Delta y_e / sqrt(Delta^2 + y_e^2) (forward Euler)."""
        self.beta_hat = self.beta_hat + h * self.adaptation_rate(point)


@dataclass
class ReferenceModel3:
    """Fossen 2021 eq. 12.10 (MSS `refModel`): psi_d, r_d, a_d of N ships following psi_ref.

    reset(psi, r) starts it at the ship's heading and yaw rate with a_d = 0; step(psi_ref, h)
    advances it by forward Euler (MSS's discretisation), r_d saturated at +-rate_limit."""

    natural_frequency: float  # omega_d, rad/s
    damping: float = 1.0  # zeta_d
    rate_limit: float = np.inf  # rad/s
    ships: int = 1
    psi: Array = field(init=False)
    r: Array = field(init=False)
    a: Array = field(init=False)
    started: bool = field(init=False, default=False)

    def __post_init__(self) -> None:
        self.psi, self.r, self.a = np.zeros(self.ships), np.zeros(self.ships), np.zeros(self.ships)

    def reset(self, psi, r) -> None:
        self.psi = np.array(psi, dtype=float).reshape(self.ships)
        self.r = np.array(r, dtype=float).reshape(self.ships)
        self.a = np.zeros(self.ships)
        self.started = True

    def step(self, psi_ref, h: float, r_ref=0.0) -> None:
        """One step towards psi_ref; r_ref (the reference's own rate, if known) is fed forward:
        j_d = w^3 ssa(psi_ref - psi_d) + (2 zeta + 1) w^2 (r_ref - r_d) - (2 zeta + 1) w a_d,
        the same filter in error coordinates, which follows a ramp of psi_ref without lag
        (r_ref = 0: MSS's form, which lags a ramp by (2 zeta + 1) / w times its rate)."""
        w, z = self.natural_frequency, self.damping
        k = 2 * z + 1
        jerk = (
            w**3 * ssa(np.asarray(psi_ref, float) - self.psi) + k * w**2 * (r_ref - self.r) - k * w * self.a
        )
        self.psi = self.psi + h * self.r
        self.r = np.clip(self.r + h * self.a, -self.rate_limit, self.rate_limit)
        self.a = self.a + h * jerk
