"""The baseline controllers by name: one constructor for the node, the tests and the benchmark.

BASELINE_LAWS names them; build_law(name, vessel, path, ...) derives the gains by each law's
`from_vessel` rule and returns a BaselineLaw: step(x13, t) -> tau (6,), the gains, a label,
and figures() = [cross_track, beta_hat] of the last step (NaN where the law has none).

Every law is batch-first: step_batch(X (N, 13), t) -> tau (N, 6) is the formula, and step is a
batch of one (the node's).  stack_laws(laws) makes one law of N ships from N unstepped laws of
the same kind and curve (their gains stacked, pid_autopilot.stack): ship i of it computes what
laws[i] computes, bit for bit (tested), which is how the sweep engine batches them.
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
from .pid_autopilot import GUIDANCE_SEPARATION, LosPidAutopilot, LosPidGains, stack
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
    law: object  # one of the laws: step_batch(X (N, 13), t) -> tau (N, 6), step(x13, t) -> tau (6,)
    gains: object
    path: PathSpec | None = None
    ships: int = 1

    @property
    def label(self) -> str:
        return LABELS[self.name]

    def step(self, x13: Array, t: float) -> Array:
        return self.law.step(x13, t)

    def step_batch(self, X: Array, t: float) -> Array:
        return self.law.step_batch(X, t)

    @property
    def batch_key(self) -> tuple:
        """Laws with the same key can be stacked: the same law on the same curve."""
        return (self.name,) + ((self.path.curve, self.path.direction) if self.path is not None else ())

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
        return _law(name, gains, None)
    if path is None:
        raise ValueError(f"baseline.law {name} follows a path: set path.curve")
    if name == "los_pid":
        gains = LosPidGains.from_vessel(vessel, path, roll_alpha, roll_beta, separation)
    elif name == "los_ismc":
        gains = LosIsmcGains.from_vessel(vessel, path, roll_alpha, roll_beta, separation, max_turn_rate)
    else:
        gains = BacksteppingGains.from_vessel(vessel, path, roll_alpha, roll_beta)
    return _law(name, gains, path)


_CLASSES = {
    "los_pid": LosPidAutopilot,
    "los_ismc": LosIsmcAutopilot,
    "backstepping": AdaptiveBackstepping,
    "dp_pid": DPPID,
}


def _law(name: str, gains, path: PathSpec | None, ships: int = 1) -> BaselineLaw:
    cls = _CLASSES[name]
    law = cls(gains, ships) if path is None else cls(gains, path, ships)
    return BaselineLaw(name, law, gains, path, ships)


def stack_laws(laws: list[BaselineLaw]) -> BaselineLaw:
    """One law of N ships from N unstepped laws with the same batch_key (ValueError otherwise)."""
    first = laws[0]
    if any(law.batch_key != first.batch_key for law in laws):
        raise ValueError(f"stack_laws: different laws or curves: {sorted({law.batch_key for law in laws})}")
    if any(law.ships != 1 or getattr(law.law, "_last_t", None) is not None for law in laws):
        raise ValueError("stack_laws: laws of one ship that have not stepped yet")
    return _law(first.name, stack([law.gains for law in laws]), first.path, len(laws))
