"""The sensors of one ship stepped together: what each measures at a plant step, and what is delivered then.

ROS-free, so the node (sensor_node) and the tests run the same code: step(k, x) takes the
plant's state at step k and returns the measurements delivered at step k, in stream order,
each with the step it was taken at.  Measurements are in the frames the messages carry:
  fix (position NED m: the node turns it into latitude, longitude, height), vel (NED m/s),
  imu (q_enu_flu, angular rate FLU rad/s, specific force FLU m/s^2), heading (REP-103 yaw rad).
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass

import numpy as np

from .compass import CompassModel
from .frames import rotation
from .gnss import GnssGrade, GnssModel
from .imu import ImuGrade, ImuModel, specific_force_frd
from .schedule import Schedule
from .streams import sensor_generators

STREAMS = ("fix", "vel", "imu", "heading")


@dataclass(frozen=True)
class Timing:
    period: int  # steps between measurements
    latency: int = 0  # steps
    jitter: int = 0  # steps, up to


class SensorSuite:
    def __init__(
        self,
        dt: float,
        seed: int,
        gnss: tuple[GnssGrade, Timing] | None,
        imu: tuple[ImuGrade, Timing] | None,
        compass: tuple[float, Timing] | None,
    ) -> None:
        self.dt = dt
        self.schedules: dict[str, Schedule] = {}
        self.gnss = self.imu = self.compass = None
        if gnss is not None:
            noise, timing = sensor_generators(seed, "gnss")
            self.schedules["gnss"] = self._schedule(gnss[1], timing)
            self.gnss = GnssModel(gnss[0], gnss[1].period * dt, noise)
        if imu is not None:
            noise, timing = sensor_generators(seed, "imu")
            self.schedules["imu"] = self._schedule(imu[1], timing)
            self.imu = ImuModel(imu[0], imu[1].period * dt, noise)
        if compass is not None:
            noise, timing = sensor_generators(seed, "compass")
            self.schedules["compass"] = self._schedule(compass[1], timing)
            self.compass = CompassModel(compass[0], noise)
        self.queues: dict[str, deque] = {s: deque() for s in STREAMS}
        self.previous_nu: np.ndarray | None = None

    @staticmethod
    def _schedule(t: Timing, rng) -> Schedule:
        return Schedule(t.period, t.latency, t.jitter, 0, rng)

    def step(self, k: int, x: np.ndarray | None) -> list[tuple[str, int, object]]:
        """Measure the state x of step k (None: refused, nothing measured) and return what is due at k."""
        if x is None:
            self.previous_nu = None
        else:
            self._measure(k, x)
        out = []
        for stream, queue in self.queues.items():
            while queue and queue[0][0] <= k:
                _, taken, value = queue.popleft()
                out.append((stream, taken, value))
        return out

    def _measure(self, k: int, x: np.ndarray) -> None:
        q, nu = x[3:7], x[7:]
        s = self.schedules
        if self.gnss is not None and s["gnss"].measures(k):
            position, velocity = self.gnss.measure(x[:3], rotation(q) @ nu[:3])
            at = s["gnss"].delivery(k)
            self.queues["fix"].append((at, k, position))
            self.queues["vel"].append((at, k, velocity))
        if self.imu is not None:
            f = specific_force_frd(q, nu, self.previous_nu, self.dt)
            if s["imu"].measures(k):
                self.queues["imu"].append((s["imu"].delivery(k), k, self.imu.measure(q, nu, f)))
        self.previous_nu = nu.copy()
        if self.compass is not None and s["compass"].measures(k):
            self.queues["heading"].append((s["compass"].delivery(k), k, self.compass.measure(q)))
