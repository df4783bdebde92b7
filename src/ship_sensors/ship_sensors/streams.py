"""One random stream per sensor, from the run's seed (numpy.random.SeedSequence), never a global one.

The sensors' streams are children of SeedSequence(seed) by their names' fixed order, so a
sensor's noise does not change when another sensor is switched off or retuned; within a
sensor, its noise and its delivery jitter are two further children.
"""

from __future__ import annotations

import numpy as np

SENSORS = ("gnss", "imu", "compass")  # the order of the children: never reorder, only append


def sensor_generators(seed: int, name: str) -> tuple[np.random.Generator, np.random.Generator]:
    """(noise, timing) generators of sensor name for the run's seed."""
    child = np.random.SeedSequence(seed).spawn(len(SENSORS))[SENSORS.index(name)]
    noise, timing = child.spawn(2)
    return np.random.Generator(np.random.PCG64(noise)), np.random.Generator(np.random.PCG64(timing))
