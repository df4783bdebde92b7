"""The baseline controllers by name: one constructor for the node, the tests and the benchmark.

BASELINE_LAWS names them; build_law(name, vessel, path, ...) derives the gains by each law's
`from_vessel` rule and returns a BaselineLaw: step(x13, t) -> tau (6,), the gains, a label,
and figures() = [cross_track, beta_hat] of the last step (NaN where the law has none).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ship_plant.kinematics import Array
from ship_plant.vessel import VesselParameters

from .backstepping import LABEL as BACKSTEPPING_LABEL
from .backstepping import AdaptiveBackstepping, BacksteppingGains
from .dp_pid import DPPID, DPPIDGains
from .path import PathSpec
from .pid_autopilot import GUIDANCE_SEPARATION, LosPidAutopilot, LosPidGains
from .sliding_mode import MAX_TURN_RATE, LosIsmcAutopilot, LosIsmcGains

BASELINE_LAWS = ("los_pid", "los_ismc", "backstepping", "dp_pid")
LABELS = {
    "los_pid": "adaptive LOS + PID heading autopilot, surge PI, roll PD",
    "los_ismc": "adaptive LOS + integral SMC heading autopilot (Fossen 2021 eq. 16.479), surge PI, roll PD",
    "backstepping": f"adaptive backstepping, 3-DOF fully actuated, {BACKSTEPPING_LABEL}",
    "dp_pid": "nonlinear MIMO PID (Fossen 2021 eq. 15.82), station keeping",
}


@dataclass
class BaselineLaw:
    name: str
    law: object  # one of the laws: step(x13, t) -> tau (6,)
    gains: object

    @property
    def label(self) -> str:
        return LABELS[self.name]

    def step(self, x13: Array, t: float) -> Array:
        return self.law.step(x13, t)

    def figures(self) -> list[float]:
        """[cross_track, beta_hat] of the last step."""
        point = getattr(self.law, "last_point", None)
        cross = float(point.cross_track[0]) if point is not None else float("nan")
        guidance = getattr(self.law, "guidance", None)
        beta = float(guidance.los.beta_hat[0]) if guidance is not None else float("nan")
        return [cross, beta]


def build_law(
    name: str,
    vessel: VesselParameters,
    path: PathSpec | None,
    roll_alpha: float = 4.0,
    roll_beta: float = 4.0,
    separation: float = GUIDANCE_SEPARATION,
    max_turn_rate: float = MAX_TURN_RATE,
    setpoint=(0.0, 0.0, 0.0),
    dp_alpha: float = 1.0,
    dp_beta: float = 2.0,
) -> BaselineLaw:
    """The law `name` with its gains from the vessel's nominal matrices (each module's rule)."""
    if name not in BASELINE_LAWS:
        raise ValueError(f"baseline.law '{name}': one of {', '.join(BASELINE_LAWS)}")
    if name == "dp_pid":
        setpoint = np.asarray(setpoint, dtype=float)
        if setpoint.shape != (3,):
            raise ValueError(f"baseline.dp.setpoint: [x, y, psi], got {setpoint.tolist()}")
        gains = DPPIDGains.from_vessel(vessel, setpoint, dp_alpha, dp_beta, roll_alpha, roll_beta)
        return BaselineLaw(name, DPPID(gains), gains)
    if path is None:
        raise ValueError(f"baseline.law {name} follows a path: set path.curve")
    if name == "los_pid":
        gains = LosPidGains.from_vessel(vessel, path, roll_alpha, roll_beta, separation)
        return BaselineLaw(name, LosPidAutopilot(gains, path), gains)
    if name == "los_ismc":
        gains = LosIsmcGains.from_vessel(vessel, path, roll_alpha, roll_beta, separation, max_turn_rate)
        return BaselineLaw(name, LosIsmcAutopilot(gains, path), gains)
    gains = BacksteppingGains.from_vessel(vessel, path, roll_alpha, roll_beta)
    return BaselineLaw(name, AdaptiveBackstepping(gains, path), gains)
