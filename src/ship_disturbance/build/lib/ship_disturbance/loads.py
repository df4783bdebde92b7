"""The environment's total body wrench on the ship: wind plus Morison wave loads.

The current is not here: it acts through the plant's damping (nu_r = nu - nu_c) and is a
plant parameter, its one source of truth.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ship_plant.integration import state_to_eta
from ship_plant.kinematics import Array

from .morison import HullStrips, morison_load
from .waves import WaveField
from .wind import GustProcess, Windage, wind_load

WAVE_MODES = ("none", "regular", "jonswap")


@dataclass(frozen=True)
class EnvironmentConditions:
    wind_enabled: bool = True
    wind_speed: float = 0.0  # m/s, mean, at the deckhouse
    wind_direction: float = 90.0  # deg, the wind comes FROM (0 north, 90 east)
    gust_std: float = 0.0  # m/s
    gust_correlation_time: float = 10.0  # s
    wave_mode: str = "none"
    wave_height: float = 0.0  # m: H of the regular wave, Hs of the JONSWAP sea
    wave_period: float = 4.0  # s: T of the regular wave, Tp of the JONSWAP sea
    wave_gamma: float = 3.3  # JONSWAP peak enhancement
    wave_direction: float = 90.0  # deg, the way the waves travel (NED, from north)
    wave_components: int = 100
    water_depth: float = 10.0  # m
    seed: int = 0

    def __post_init__(self) -> None:
        if self.wave_mode not in WAVE_MODES:
            raise ValueError(f"wave_mode must be one of {WAVE_MODES}, got '{self.wave_mode}'")


_warm = False


class EnvironmentLoads:
    """wrench(x, t): wind + waves, reproducible from conditions.seed.

    The first EnvironmentLoads of a process compiles or loads the kernels (warm_up).
    """

    def __init__(self, vessel, conditions: EnvironmentConditions) -> None:
        c = conditions
        self.conditions = c
        self.windage = Windage.from_vessel(vessel)
        self.strips = HullStrips.from_vessel(vessel)
        gravity = vessel["gravity"]
        # independent streams for the sea and the gusts, both from the one seed
        sea_seed, gust_seed = np.random.SeedSequence(c.seed).spawn(2)
        if c.wave_mode == "regular":
            self.waves = WaveField.regular(
                c.wave_height, c.wave_period, c.wave_direction, c.water_depth, gravity
            )
        elif c.wave_mode == "jonswap":
            self.waves = WaveField.jonswap_sea(
                c.wave_height,
                c.wave_period,
                c.wave_gamma,
                c.wave_direction,
                c.water_depth,
                c.wave_components,
                int(sea_seed.generate_state(1)[0]),
                gravity,
            )
        else:
            self.waves = WaveField.none()
        self.gusts = GustProcess(c.gust_std, c.gust_correlation_time, int(gust_seed.generate_state(1)[0]))
        self._last_t: float | None = None
        warm_up(self)

    def wind(self, x: Array, t: float) -> Array:
        if not self.conditions.wind_enabled:
            return np.zeros(6)
        dt = 0.0 if self._last_t is None else max(0.0, t - self._last_t)
        speed = self.conditions.wind_speed + self.gusts.step(dt)
        return wind_load(x[7:], state_to_eta(x)[5], speed, self.conditions.wind_direction, self.windage)

    def wave(self, x: Array, t: float) -> Array:
        return morison_load(self.strips, self.waves, x, t) if self.waves.amplitude.size else np.zeros(6)

    def wrench(self, x: Array, t: float) -> tuple[Array, Array]:
        """(wind, wave) body wrenches at state x and time t; call once per step, in order."""
        wind = self.wind(x, t)
        self._last_t = t
        return wind, self.wave(x, t)


def warm_up(loads: EnvironmentLoads) -> None:
    """Compile (the first process ever) or load (every later one) the wind and wave kernels.

    Once per process: so the disturbance node pays it while it starts, not at its first step.
    """
    global _warm
    if _warm:
        return
    _warm = True
    x = np.zeros(13)
    x[3] = 1.0
    wind_load(x[7:], 0.0, 1.0, 0.0, loads.windage)
    morison_load(loads.strips, WaveField.regular(0.1, 3.0, 0.0, 10.0), x, 0.0)
    state_to_eta(x)
