"""LOS + PID heading autopilot with feed-forward, surge-speed PI and roll PD: a baseline.

The marine engineer's autopilot (Fossen 2021 ch. 15.3, MSS `SIMotter.m` and `PIDpolePlacement`
of PythonVehicleSimulator), on the same catamaran and the same task as the Udwadia-Kalaba
controller: steer a `path.curve` at `path.speed` and hold roll at zero.  Underactuated as a
ship is: a surge force X, a roll moment K and a yaw moment N; no sway force.

Gain rule (pole placement on the vessel's own nominal matrices, catamaran.yaml via
ship_plant.vessel: M = M_RB + M_A, the linear damping D and the roll restoring G44):

- each loop's bandwidth and damping are those of the Udwadia-Kalaba constraint it replaces,
  h'' + beta h' + alpha h = 0 read as omega_n = sqrt(alpha), zeta = beta / (2 sqrt(alpha)):
  heading from `path.heading_alpha`, `path.heading_beta`; roll from the roll constraint's
  alpha, beta; surge speed from `path.speed_beta` (omega_n = speed_beta, zeta = 1);
  the cross-track loop from `path.alpha`, `path.beta`.
- heading (Nomoto T r' + r = K tau_N, T = M66 / D66, K = T / M66, Fossen 2021 eq. 15.89):
  K_p = M66 omega_n^2, K_d = M66 (2 zeta omega_n - 1/T), T_d = K_d / K_p, T_i = 10 / omega_n;
  tau_N = M66 a_d + D66 r_d - K_p (ssa(psi - psi_d) + T_d (r - r_d) + z / T_i).
- surge (M11 u' + (X_u + 2 X_|u|u U) u = X linearised at U): K_p = 2 zeta omega M11 - d_u,
  K_i = omega^2 M11, plus the resistance at U as feed-forward, X_u U + X_|u|u U |U|.
- roll (M44 p' + D44 p + G44 phi = K): K_p = M44 omega^2 - G44, K_d = 2 zeta omega M44 - D44.
  For the catamaran G44 > 4 M44 (its roll period is 2.7 s): K_p < 0, the PD softens the
  hull's own stiffness to the asked omega.
- guidance (adaptive LOS, guidance.py): with the heading tracked, y_e' = U (beta - beta_hat -
  y_e / Delta) and beta_hat' = gamma y_e, so y_e'' + (U / Delta) y_e' + U gamma y_e = 0
  (for a constant crab angle beta): Delta = U / (2 zeta_g omega_g), gamma = omega_g^2 / U,
  omega_g = omega_path / GUIDANCE_SEPARATION, zeta_g = zeta_path (the outer loop slower than
  the heading loop, by a stated factor).
- reference model (guidance.ReferenceModel3): omega_d = omega_n of the heading, zeta_d = 1.

The gains of the catamaran at the default path group are in docs/controller.md.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

import numpy as np

from ship_plant.kinematics import Array, quaternion_to_euler, quaternion_to_rotation
from ship_plant.vessel import VesselParameters

from .guidance import AdaptiveLOS, Curve, ReferenceModel3, ssa
from .path import PathSpec

GUIDANCE_SEPARATION = 2.0  # omega_g = omega_path / this: the LOS loop slower than the heading loop
INTEGRAL_RATIO = 10.0  # T_i = INTEGRAL_RATIO / omega_n (Fossen 2021 eq. 15.93, MSS SIMotter.m)


def bandwidth(alpha: float, beta: float) -> tuple[float, float]:
    """omega_n, zeta of h'' + beta h' + alpha h = 0 (a Baumgarte pair, eq. 22 of the paper)."""
    if not alpha > 0 or not beta >= 0:
        raise ValueError(f"a Baumgarte pair needs alpha > 0, beta >= 0, got {alpha}, {beta}")
    omega = math.sqrt(alpha)
    return omega, beta / (2.0 * omega)


@dataclass(frozen=True)
class HullTerms:
    """The diagonal terms of the nominal model the baselines are tuned from (catamaran.yaml)."""

    m11: float  # M11 = m + A11, kg
    m22: float  # M22 = m + A22, kg
    m44: float  # M44 = I_x + A44 (about CO), kg m^2
    m66: float  # M66 = I_z + A66, kg m^2
    d11: float  # X_u, kg/s
    q11: float  # X_|u|u, kg/m
    d22: float  # Y_v, kg/s
    q22: float  # Y_|v|v, kg/m
    d44: float  # K_p, kg m^2/s
    d66: float  # N_r, kg m^2/s
    q66: float  # N_|r|r, kg m^2
    g44: float  # rho g nabla GM_T, N m/rad

    @classmethod
    def from_vessel(cls, vessel: VesselParameters) -> HullTerms:
        M, d, q = vessel.mass_matrix, vessel.linear_damping, vessel.quadratic_damping
        return cls(
            *(float(M[i, i]) for i in (0, 1, 3, 5)),
            float(d[0]),
            float(q[0]),
            float(d[1]),
            float(q[1]),
            float(d[3]),
            float(d[5]),
            float(q[5]),
            float(vessel.restoring_stiffness[1]),
        )

    @property
    def yaw_time_constant(self) -> float:
        """Nomoto T = M66 / N_r."""
        return self.m66 / self.d66


def euler_and_nu(X: Array) -> tuple[Array, Array]:
    """[phi, theta, psi] (N, 3) and nu (N, 6) of N 13-states [position, quaternion wxyz, nu] (N, 13)."""
    X = np.asarray(X, dtype=float)
    return quaternion_to_euler(X[:, 3:7]), X[:, 7:13]


def ned_velocity(X: Array) -> tuple[Array, Array]:
    """x_dot, y_dot (N,) in NED of N 13-states: the first two rows of R(q) [u, v, w]."""
    R = quaternion_to_rotation(np.asarray(X, dtype=float)[:, 3:7])
    u, v, w = X[:, 7], X[:, 8], X[:, 9]
    return (
        R[:, 0, 0] * u + R[:, 0, 1] * v + R[:, 0, 2] * w,
        R[:, 1, 0] * u + R[:, 1, 1] * v + R[:, 1, 2] * w,
    )


def stack(values: list):
    """N gains (dataclasses of numbers and arrays) as one: a field equal for all is kept, else stacked
    along a leading ship axis ((N,) for a number, (N, 3) for a (3,) array).  The laws broadcast every
    gain against their (N,) states, so ship i of the stack computes what its own law computes."""
    first = values[0]
    if dataclasses.is_dataclass(first):
        return type(first)(
            **{f.name: stack([getattr(v, f.name) for v in values]) for f in dataclasses.fields(first)}
        )
    arrays = [np.asarray(v, dtype=float) for v in values]
    if all(a.shape == arrays[0].shape and np.array_equal(a, arrays[0]) for a in arrays):
        return first
    return np.stack(arrays)


def column(a) -> Array:
    """A gain of N ships (N,) (or one, a number) as (N, 1) (or (1,)), against (N, 3) rows."""
    return np.asarray(a, dtype=float)[..., None]


# ---- the loops shared by the path baselines: N ships, each state (N,) --------------------------


@dataclass(frozen=True)
class RollPDGains:
    kp: float  # N m / rad
    kd: float  # N m s / rad

    @classmethod
    def from_vessel(cls, hull: HullTerms, alpha: float = 4.0, beta: float = 4.0) -> RollPDGains:
        """K_p = M44 w^2 - G44, K_d = 2 zeta w M44 - D44 at w, zeta of the roll constraint."""
        w, z = bandwidth(alpha, beta)
        return cls(hull.m44 * w * w - hull.g44, 2.0 * z * w * hull.m44 - hull.d44)

    def moment(self, phi, p):
        return -self.kp * phi - self.kd * p


@dataclass(frozen=True)
class SurgePIGains:
    speed: float  # U, m/s
    kp: float  # N s/m
    ki: float  # N/m
    feed_forward: float  # N, the resistance at U

    @classmethod
    def from_vessel(cls, hull: HullTerms, speed: float, speed_beta: float = 1.0) -> SurgePIGains:
        """Poles of M11 s^2 + (d_u + K_p) s + K_i at omega = speed_beta, zeta = 1."""
        w = float(speed_beta)
        d_u = hull.d11 + 2.0 * hull.q11 * abs(speed)
        ff = hull.d11 * speed + hull.q11 * speed * abs(speed)
        return cls(float(speed), 2.0 * w * hull.m11 - d_u, w * w * hull.m11, ff)


@dataclass
class SurgePI:
    gains: SurgePIGains
    ships: int = 1
    integral: Array = field(init=False)  # z_u = int (u - U) dt, m, (N,)

    def __post_init__(self) -> None:
        self.integral = np.zeros(self.ships)

    def force(self, u, h: float):
        g = self.gains
        e = u - g.speed
        force = g.feed_forward - g.kp * e - g.ki * self.integral
        self.integral = self.integral + h * e
        return force


@dataclass(frozen=True)
class HeadingPIDGains:
    kp: float  # N m / rad
    kd: float  # N m s / rad
    ti: float  # s
    m66: float  # feed-forward: M66 a_d + D66 r_d (T/K and 1/K of Nomoto's model)
    d66: float

    @classmethod
    def from_vessel(cls, hull: HullTerms, alpha: float = 1.0, beta: float = 2.0) -> HeadingPIDGains:
        w, z = bandwidth(alpha, beta)
        kp = hull.m66 * w * w
        kd = hull.m66 * (2.0 * z * w - 1.0 / hull.yaw_time_constant)
        return cls(kp, kd, INTEGRAL_RATIO / w, hull.m66, hull.d66)


@dataclass
class HeadingPID:
    gains: HeadingPIDGains
    ships: int = 1
    integral: Array = field(init=False)  # z_psi = int ssa(psi - psi_d) dt, (N,)

    def __post_init__(self) -> None:
        self.integral = np.zeros(self.ships)

    def moment(self, psi, r, psi_d, r_d, a_d, h: float):
        g = self.gains
        e = ssa(psi - psi_d)
        tau = g.m66 * a_d + g.d66 * r_d - (g.kp * e + g.kd * (r - r_d) + g.kp * self.integral / g.ti)
        self.integral = self.integral + h * e
        return tau


@dataclass(frozen=True)
class LOSGains:
    lookahead: float  # Delta, m
    adaptation: float  # gamma, 1/(m s)
    reference_frequency: float  # omega_d of the reference model, rad/s
    reference_damping: float = 1.0

    @classmethod
    def from_path(cls, path: PathSpec, separation: float = GUIDANCE_SEPARATION) -> LOSGains:
        """Delta = U / (2 zeta_g omega_g), gamma = omega_g^2 / U, omega_g = omega_path / separation."""
        w, z = bandwidth(path.alpha, path.beta)
        wg = w / separation
        speed = max(abs(path.speed), 1e-3)
        w_heading, _ = bandwidth(path.heading_alpha, path.heading_beta)
        return cls(speed / (2.0 * max(z, 1e-3) * wg), wg * wg / speed, w_heading)


@dataclass
class LOSHeading:
    """The path-tangential guidance: ALOS psi_ref, then the reference model's psi_d, r_d, a_d."""

    curve: Curve
    gains: LOSGains
    ships: int = 1
    los: AdaptiveLOS = field(init=False)
    reference: ReferenceModel3 = field(init=False)

    def __post_init__(self) -> None:
        self.los = AdaptiveLOS(self.gains.lookahead, self.gains.adaptation, self.ships)
        self.reference = ReferenceModel3(
            self.gains.reference_frequency, self.gains.reference_damping, ships=self.ships
        )

    def step(self, X: Array, h: float):
        """(psi_d, r_d, a_d, the PathPoint), each (N,), for the ships at X (N, 13); then advance by h."""
        point = self.curve.nearest(X[:, 0], X[:, 1])
        x_dot, y_dot = ned_velocity(X)
        psi_ref = self.los.heading(point)
        r_ref = self.los.heading_rate(point, x_dot, y_dot)
        if not self.reference.started:
            self.reference.reset(psi_ref, r_ref)
        out = self.reference.psi, self.reference.r, self.reference.a
        self.reference.step(psi_ref, h, r_ref)
        self.los.update(point, h)
        return (*out, point)


# ---- the law -----------------------------------------------------------------------------------


@dataclass(frozen=True)
class LosPidGains:
    los: LOSGains
    heading: HeadingPIDGains
    surge: SurgePIGains
    roll: RollPDGains

    @classmethod
    def from_vessel(
        cls,
        vessel: VesselParameters,
        path: PathSpec,
        roll_alpha: float = 4.0,
        roll_beta: float = 4.0,
        separation: float = GUIDANCE_SEPARATION,
    ) -> LosPidGains:
        hull = HullTerms.from_vessel(vessel)
        return cls(
            LOSGains.from_path(path, separation),
            HeadingPIDGains.from_vessel(hull, path.heading_alpha, path.heading_beta),
            SurgePIGains.from_vessel(hull, path.speed, path.speed_beta),
            RollPDGains.from_vessel(hull, roll_alpha, roll_beta),
        )


class LosAutopilot:
    """LOS guidance, a heading autopilot (heading_law, built from gains.heading), the surge PI
    and the roll PD for N ships: step_batch(X (N, 13), t) -> tau (N, 6) = [X, 0, 0, K, 0, N] in
    the body frame (FRD); step(x13, t) is a batch of one.

    The LOS baselines differ only in heading_law (LosPidAutopilot, sliding_mode.LosIsmcAutopilot)."""

    heading_law: type = HeadingPID

    def __init__(self, gains, path: PathSpec, ships: int = 1) -> None:
        self.gains, self.ships = gains, ships
        self.guidance = LOSHeading(Curve(path.curve, path.direction), gains.los, ships)
        self.heading = self.heading_law(gains.heading, ships)
        self.surge = SurgePI(gains.surge, ships)
        self._last_t: float | None = None
        self.last_point = None

    def step_batch(self, X: Array, t: float) -> Array:
        h = 0.0 if self._last_t is None else t - self._last_t
        self._last_t = t
        angles, nu = euler_and_nu(X)
        psi_d, r_d, a_d, self.last_point = self.guidance.step(X, h)
        tau = np.zeros((len(X), 6))
        tau[:, 0] = self.surge.force(nu[:, 0], h)
        tau[:, 3] = self.gains.roll.moment(angles[:, 0], nu[:, 3])
        tau[:, 5] = self.heading.moment(angles[:, 2], nu[:, 5], psi_d, r_d, a_d, h)
        return tau

    def step(self, x13: Array, t: float) -> Array:
        return self.step_batch(np.asarray(x13, dtype=float)[None], t)[0]


class LosPidAutopilot(LosAutopilot):
    """LOS + the PID heading autopilot with feed-forward."""

    heading_law = HeadingPID
