"""When a sensor measures and when its measurement is delivered, in plant steps.

A sensor measures every `period` steps (its rate: period = 1 / (rate dt), an integer, or the
rate is refused), at steps k = offset, offset + period, ...; the measurement stamped t_k
is delivered at step k + latency + j_k, where the jitter j_k is drawn uniformly from
{0, ..., jitter} by the sensor's own generator.  Deliveries keep the order of the
measurements (a receiver's serial line does): a measurement is never delivered before the
one taken before it.  Everything is in whole steps, so it is deterministic and exact in the bag.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


def period_steps(rate_hz: float, dt: float, name: str) -> int:
    """The whole number of plant steps between measurements at rate_hz; ValueError naming name."""
    if not rate_hz > 0:
        raise ValueError(f"parameter '{name}': rate {rate_hz} Hz must be above 0")
    steps = 1.0 / (rate_hz * dt)
    period = round(steps)
    if period < 1 or abs(steps - period) > 1e-9 * steps:
        raise ValueError(
            f"parameter '{name}': {rate_hz:g} Hz is not the plant's {1 / dt:g} Hz divided by a whole number"
        )
    return period


@dataclass
class Schedule:
    period: int
    latency: int = 0
    jitter: int = 0
    offset: int = 0
    rng: np.random.Generator | None = None
    _last_delivery: int = -1

    def __post_init__(self) -> None:
        if self.period < 1 or self.latency < 0 or self.jitter < 0 or not 0 <= self.offset < self.period:
            raise ValueError(
                f"schedule: period {self.period} >= 1, latency {self.latency} >= 0, "
                f"jitter {self.jitter} >= 0 "
                f"and 0 <= offset {self.offset} < period needed"
            )
        if self.jitter and self.rng is None:
            raise ValueError("schedule: jitter needs a generator")

    def measures(self, step: int) -> bool:
        return step >= self.offset and (step - self.offset) % self.period == 0

    def delivery(self, step: int) -> int:
        """The delivery step of the measurement taken at step (call once per measurement, in order)."""
        extra = int(self.rng.integers(0, self.jitter + 1)) if self.jitter else 0
        at = max(step + self.latency + extra, self._last_delivery)
        self._last_delivery = at
        return at
