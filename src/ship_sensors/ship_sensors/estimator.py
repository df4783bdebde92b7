"""The estimator: an extended Kalman filter over GNSS, IMU and heading, with delayed measurements.

State (18), in the plant's frames (NED world, FRD body):
    p (3) position NED m, v (3) velocity NED m/s, Theta (3) roll pitch yaw (ZYX) rad,
    b_g (3) gyro bias FRD rad/s, b_a (3) accelerometer bias FRD m/s^2, b_n (3) GNSS position bias NED m.

Propagation by each IMU sample (strapdown, the sample held over the interval it closes):
    a = R(Theta) (f - b_a) + g,  p += v dt + a dt^2 / 2,  v += a dt,  Theta += T(Theta) (omega - b_g) dt,
    biases: first-order Gauss-Markov (exact discretisation, ship_sensors.gauss_markov).
Updates (linear in the state): GNSS position p + b_n, GNSS velocity v, the IMU's orientation Theta,
the compass's yaw; angle innovations wrapped to (-pi, pi].  Joseph-form covariance updates.

Delayed measurements: every event (IMU sample or measurement) is kept, by its stamp (the
time of measurement), in a window with the filter's state after it; an event older than the
newest is inserted at its stamp, the filter goes back to the state before it and replays
every later event (the "state and measurement buffer" of robot_localization's smoothing
with history, exact for a filter whose events arrive late).  Output at any time later than
the newest event: the state predicted with the last IMU sample held.
"""

from __future__ import annotations

import bisect
import math
from dataclasses import dataclass, field

import numpy as np

from .frames import GRAVITY, euler_zyx, quaternion_zyx, rotation, wrap
from .gauss_markov import transition

N = 18
P_, V_, TH, BG, BA, BN = (slice(i, i + 3) for i in range(0, 18, 3))
G_NED = np.array([0.0, 0.0, GRAVITY])
# Events at one stamp: the IMU sample first (it propagates to the stamp), then the measurements.
ORDER = {"imu": 0, "fix": 1, "vel": 2, "orientation": 3, "heading": 4}


def rzyx(theta: np.ndarray) -> np.ndarray:
    return rotation(quaternion_zyx(*theta))


def tzyx(theta: np.ndarray) -> np.ndarray:
    phi, th = theta[0], theta[1]
    c, s, t, ct = math.cos(phi), math.sin(phi), math.tan(th), math.cos(th)
    return np.array([[1.0, s * t, c * t], [0.0, c, -s], [0.0, s / ct, c / ct]])


@dataclass(frozen=True)
class NoiseModel:
    """What the filter assumes of its sensors (one sigma), the sensor node's parameters by default."""

    gyro_sigma: float = 0.009
    accel_sigma: float = 0.021
    gyro_bias_sigma: float = 0.0005
    gyro_bias_tau: float = 400.0
    accel_bias_sigma: float = 0.005
    accel_bias_tau: float = 300.0
    gnss_white_sigma: tuple = (0.0038, 0.0038, 0.0076)
    gnss_bias_sigma: tuple = (0.0038, 0.0038, 0.0076)
    gnss_bias_tau: float = 60.0
    gnss_velocity_sigma: float = 0.05
    roll_pitch_sigma: float = 0.0035
    yaw_sigma: float = 0.0175
    compass_sigma: float = 0.0087
    imu_period: float = 0.01  # s, for the process noise of a sample's interval
    accel_process: float = 0.0  # m/s^2 per sample: extra process noise (model error), 0 by default


@dataclass
class FilterState:
    x: np.ndarray
    P: np.ndarray
    t_ns: int
    imu: tuple | None = None  # the last sample (omega FRD, f FRD), held by prediction


@dataclass(order=True)
class Event:
    t_ns: int
    order: int
    seq: int
    kind: str = field(compare=False)
    z: np.ndarray = field(compare=False)


def initial_state(
    pose: np.ndarray, velocity_ned: np.ndarray, sigmas: np.ndarray, noise: NoiseModel, t_ns: int = 0
):
    """The filter at t_ns: pose [x y z phi theta psi] NED, velocity NED;
    sigmas (position, velocity, angle)."""
    x = np.zeros(N)
    x[P_], x[V_], x[TH] = pose[:3], velocity_ned, pose[3:]
    sp, sv, sa = sigmas
    diag = np.concatenate(
        [
            np.full(3, sp**2),
            np.full(3, sv**2),
            np.full(3, sa**2),
            np.full(3, noise.gyro_bias_sigma**2),
            np.full(3, noise.accel_bias_sigma**2),
            np.asarray(noise.gnss_bias_sigma) ** 2,
        ]
    )
    return FilterState(x, np.diag(diag), t_ns)


def initial_position_error(seed: int, sigma: float) -> np.ndarray:
    """An unknown start: the error (north, east, down) m of the filter's first position, each
    horizontal axis normal with sigma, drawn from SeedSequence(seed) itself (the sensors' streams
    are its children: ship_sensors.streams); zero, drawing nothing, when sigma is 0."""
    if sigma == 0.0:
        return np.zeros(3)
    rng = np.random.Generator(np.random.PCG64(np.random.SeedSequence(seed)))
    return np.array([*rng.normal(0.0, sigma, 2), 0.0])


class Ekf:
    """The filter's equations on a FilterState (no buffering): predict and the updates.

    compiled: the numba kernels of ship_sensors.ekf_kernel (the default), else the numpy
    formulas here (the reference the kernels are tested against)."""

    def __init__(self, noise: NoiseModel, compiled: bool = True) -> None:
        self.noise = noise
        n = noise
        self._bias_sigma = (n.gyro_bias_sigma, n.accel_bias_sigma, np.asarray(n.gnss_bias_sigma))
        self._bias_tau = (n.gyro_bias_tau, n.accel_bias_tau, n.gnss_bias_tau)
        self._bias_var = np.concatenate(
            [np.broadcast_to(np.asarray(v, float), 3) ** 2 for v in self._bias_sigma]
        )
        self._taus = np.repeat(np.array(self._bias_tau, dtype=float), 3)
        self.compiled = compiled
        self._measurement_noise = {
            "fix": np.diag(np.asarray(n.gnss_white_sigma, float) ** 2),
            "vel": np.eye(3) * n.gnss_velocity_sigma**2,
            "orientation": np.diag([n.roll_pitch_sigma**2, n.roll_pitch_sigma**2, n.yaw_sigma**2]),
            "heading": np.array([[n.compass_sigma**2]]),
        }
        self._H = {kind: np.zeros((len(R), N)) for kind, R in self._measurement_noise.items()}
        self._H["fix"][:, P_] = np.eye(3)
        self._H["fix"][:, BN] = np.eye(3)
        self._H["vel"][:, V_] = np.eye(3)
        self._H["orientation"][:, TH] = np.eye(3)
        self._H["heading"][0, TH.start + 2] = 1.0

    def predict(self, s: FilterState, t_ns: int, imu: tuple | None = None) -> None:
        """Propagate s to t_ns with imu (omega, f FRD), or the last sample held (none: constant velocity)."""
        if imu is not None:
            sample = imu
        else:
            sample = s.imu
        dt = (t_ns - s.t_ns) * 1e-9
        if dt < 0:
            raise ValueError(f"predict backwards: {s.t_ns} -> {t_ns} ns")
        if imu is not None:
            s.imu = imu
        if dt == 0:
            return
        if self.compiled:
            from .ekf_kernel import predict

            n = self.noise
            zero = np.zeros(3)
            omega, f = (
                (np.asarray(sample[0], float), np.asarray(sample[1], float)) if sample else (zero, zero)
            )
            qa = (n.accel_sigma**2 + n.accel_process**2) * n.imu_period * dt
            qg = n.gyro_sigma**2 * n.imu_period * dt
            phi = np.exp(-dt / self._taus)
            predict(s.x, s.P, omega, f, sample is not None, dt, qa, qg, phi, self._bias_var, GRAVITY)
            s.t_ns = t_ns
            return
        x, P = s.x, s.P
        theta = x[TH]
        R, T = rzyx(theta), tzyx(theta)
        F = np.eye(N)
        if sample is not None:
            omega = sample[0] - x[BG]
            f = sample[1] - x[BA]
        else:
            omega, f = np.zeros(3), -R.T @ G_NED
        a = R @ f + G_NED
        # Jacobians of a = R(Theta) f and of T(Theta) omega in Theta, by central differences
        Ja, Jt = np.zeros((3, 3)), np.zeros((3, 3))
        h = 1e-6
        for i in range(3):
            e = np.zeros(3)
            e[i] = h
            Ja[:, i] = (rzyx(theta + e) @ f - rzyx(theta - e) @ f) / (2 * h)
            Jt[:, i] = (tzyx(theta + e) @ omega - tzyx(theta - e) @ omega) / (2 * h)
        F[P_, V_] = np.eye(3) * dt
        F[P_, TH] = 0.5 * dt * dt * Ja
        F[V_, TH] = dt * Ja
        F[TH, TH] += dt * Jt
        if sample is not None:
            F[P_, BA] = -0.5 * dt * dt * R
            F[V_, BA] = -dt * R
            F[TH, BG] = -dt * T
        x[P_] += x[V_] * dt + 0.5 * a * dt * dt
        x[V_] += a * dt
        x[TH] += T @ omega * dt
        x[TH.start + 2] = wrap(x[TH.start + 2])
        Q = np.zeros((N, N))
        n = self.noise
        # white accelerometer and gyro noise, per sample sigma over the IMU's period: as densities
        qa = (n.accel_sigma**2 + n.accel_process**2) * n.imu_period * dt
        qg = n.gyro_sigma**2 * n.imu_period * dt
        G = np.zeros((N, 6))
        G[P_, :3] = 0.5 * dt * R
        G[V_, :3] = R
        G[TH, 3:] = T
        Q += G @ np.diag([qa] * 3 + [qg] * 3) @ G.T
        for block, sigma, tau in zip((BG, BA, BN), self._bias_sigma, self._bias_tau, strict=True):
            phi = transition(dt, tau)
            F[block, block] = np.eye(3) * phi
            x[block] *= phi
            Q[block, block] += np.diag(np.broadcast_to(sigma, 3) ** 2 * (1 - phi * phi))
        s.P = F @ P @ F.T + Q
        s.t_ns = t_ns

    def update(self, s: FilterState, kind: str, z: np.ndarray) -> float:
        """Fuse one measurement at s's time; its NIS (normalised innovation squared)."""
        if self.compiled:
            from .ekf_kernel import update

            x = s.x
            if kind == "fix":
                y = z - x[P_] - x[BN]
            elif kind == "vel":
                y = z - x[V_]
            elif kind == "orientation":
                y = np.array([wrap(a - b) for a, b in zip(z, x[TH], strict=True)])
            elif kind == "heading":
                y = np.array([wrap(z[0] - x[TH.start + 2])])
            else:
                raise ValueError(f"unknown measurement {kind}")
            return float(update(s.x, s.P, self._H[kind], self._measurement_noise[kind], np.asarray(y, float)))
        n = self.noise
        if kind == "fix":
            H = np.zeros((3, N))
            H[:, P_] = np.eye(3)
            H[:, BN] = np.eye(3)
            R = np.diag(np.asarray(n.gnss_white_sigma) ** 2)
            y = z - s.x[P_] - s.x[BN]
        elif kind == "vel":
            H = np.zeros((3, N))
            H[:, V_] = np.eye(3)
            R = np.eye(3) * n.gnss_velocity_sigma**2
            y = z - s.x[V_]
        elif kind == "orientation":
            H = np.zeros((3, N))
            H[:, TH] = np.eye(3)
            R = np.diag([n.roll_pitch_sigma**2, n.roll_pitch_sigma**2, n.yaw_sigma**2])
            y = np.array([wrap(a - b) for a, b in zip(z, s.x[TH], strict=True)])
        elif kind == "heading":
            H = np.zeros((1, N))
            H[0, TH.start + 2] = 1.0
            R = np.array([[n.compass_sigma**2]])
            y = np.array([wrap(z[0] - s.x[TH.start + 2])])
        else:
            raise ValueError(f"unknown measurement {kind}")
        PHt = s.P @ H.T
        S = H @ PHt + R
        K = np.linalg.solve(S, PHt.T).T
        s.x += K @ y
        s.x[TH.start + 2] = wrap(s.x[TH.start + 2])
        IKH = np.eye(N) - K @ H
        s.P = IKH @ s.P @ IKH.T + K @ R @ K.T
        return float(y @ np.linalg.solve(S, y))


class DelayedFusion:
    """The filter over events that may arrive late: kept by stamp in a window of window_ns, replayed."""

    def __init__(self, ekf: Ekf, start: FilterState, window_ns: int = 5_000_000_000) -> None:
        self.ekf, self.window_ns = ekf, window_ns
        self.base = start  # the state before the first kept event
        self.events: list[Event] = []
        self.states: list[FilterState] = []  # the state after each kept event
        self.seq = 0
        self.replayed = 0  # events applied again because an earlier one came late

    def add(self, kind: str, t_ns: int, z) -> None:
        """One event: 'imu' z = (omega FRD, f FRD, Theta); or 'fix', 'vel', 'orientation', 'heading'."""
        if t_ns < self.base.t_ns:
            return  # older than the window: dropped (counted by the caller if it cares)
        event = Event(t_ns, ORDER[kind], self.seq, kind, z)
        self.seq += 1
        i = bisect.bisect(self.events, event)
        self.events.insert(i, event)
        del self.states[i:]
        state = self._copy(self.states[i - 1] if i else self.base)
        for j in range(i, len(self.events)):
            self._apply(state, self.events[j])
            self.states.append(self._copy(state))
        self.replayed += len(self.events) - i - 1
        self._prune()

    def _apply(self, s: FilterState, e: Event) -> None:
        if e.kind == "imu":
            omega, f, theta = e.z
            self.ekf.predict(s, e.t_ns, (omega, f))
            self.ekf.update(s, "orientation", theta)
        else:
            self.ekf.predict(s, e.t_ns)
            self.ekf.update(s, e.kind, np.atleast_1d(e.z))

    def _prune(self) -> None:
        newest = self.events[-1].t_ns
        k = 0
        while k < len(self.events) - 1 and self.events[k].t_ns < newest - self.window_ns:
            k += 1
        if k:
            self.base = self.states[k - 1]
            del self.events[:k]
            del self.states[:k]

    @staticmethod
    def _copy(s: FilterState) -> FilterState:
        return FilterState(s.x.copy(), s.P.copy(), s.t_ns, s.imu)

    def estimate(self, t_ns: int) -> FilterState:
        """The state at t_ns (not before the newest event): predicted with the last sample held."""
        s = self._copy(self.states[-1] if self.states else self.base)
        if t_ns > s.t_ns:
            self.ekf.predict(s, t_ns)
        return s


def odometry_state(s: FilterState, noise: NoiseModel) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(13-state NED/FRD, pose covariance 6x6 [p NED, roll pitch yaw], twist covariance 6x6
    [v FRD, omega FRD])."""
    x, P = s.x, s.P
    theta = x[TH]
    R = rzyx(theta)
    q = quaternion_zyx(*theta)
    v_body = R.T @ x[V_]
    omega = (s.imu[0] - x[BG]) if s.imu is not None else np.zeros(3)
    state = np.concatenate([x[P_], q, v_body, omega])
    pose = np.zeros((6, 6))
    pose[:3, :3] = P[P_, P_]
    pose[:3, 3:] = P[P_, TH]
    pose[3:, :3] = P[TH, P_]
    pose[3:, 3:] = P[TH, TH]
    twist = np.zeros((6, 6))
    twist[:3, :3] = R.T @ P[V_, V_] @ R
    twist[3:, 3:] = P[BG, BG] + np.eye(3) * noise.gyro_sigma**2
    return state, pose, twist


def imu_event(q_enu_flu: np.ndarray, rate_flu: np.ndarray, force_flu: np.ndarray) -> tuple:
    """An IMU message's content (REP-103/145 frames) as the filter's event: (omega, f FRD, Theta NED/FRD)."""
    from .frames import FRD_TO_FLU, q_ned_frd

    return FRD_TO_FLU @ rate_flu, FRD_TO_FLU @ force_flu, euler_zyx(q_ned_frd(q_enu_flu))


def heading_event(yaw_enu: float) -> np.ndarray:
    """REP-103 yaw (from east, counter-clockwise) as the filter's yaw (from north, clockwise)."""
    return np.array([wrap(math.pi / 2 - yaw_enu)])


def noise_model(gnss, imu, compass_sigma: float, imu_period: float) -> NoiseModel:
    """The filter's model of the sensors of a GnssGrade, an ImuGrade and a compass sigma."""
    return NoiseModel(
        gyro_sigma=imu.gyro_sigma,
        accel_sigma=imu.accel_sigma,
        gyro_bias_sigma=imu.gyro_bias_sigma,
        gyro_bias_tau=imu.gyro_bias_tau,
        accel_bias_sigma=imu.accel_bias_sigma,
        accel_bias_tau=imu.accel_bias_tau,
        gnss_white_sigma=tuple(gnss.white_sigma),
        gnss_bias_sigma=tuple(gnss.bias_sigma),
        gnss_bias_tau=gnss.bias_tau,
        gnss_velocity_sigma=gnss.velocity_sigma,
        roll_pitch_sigma=imu.roll_pitch_sigma,
        yaw_sigma=imu.yaw_sigma,
        compass_sigma=compass_sigma,
        imu_period=imu_period,
    )
