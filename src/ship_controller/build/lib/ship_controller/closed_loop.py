"""The closed loop without ROS: plant model + controller, in the same arithmetic as the graph.

The plant node steps t_k = k dt_ns (integer nanoseconds), holds control + disturbance
over each step and integrates with rk4_step; this loop does exactly the same, so a run
over DDS in lockstep can be compared with it bit for bit.

simulate_batch runs N ships at once on the same kernels (ConstrainedMotionController.step_batch,
batch_rk4_step): ship i of a batch is, bit for bit, `simulate` of ship i alone (tested), so
a robustness sweep can run a thousand variants in one loop.

simulate_law runs any law `step(x (13,), t) -> tau (6,)` (the baseline controllers) the same way.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from ship_plant.dynamics import ShipModel
from ship_plant.integration import batch_rk4_step, rk4_step
from ship_plant.kinematics import Array

from .control_law import ConstrainedMotionController

NS_PER_S = 1_000_000_000
Disturbance = Callable[[Array, float], Array]  # (x (13,), t) -> (6,); in simulate_batch (N, 13) -> (N, 6)


@dataclass
class ClosedLoopRun:
    """One ship (simulate): the shapes below; N ships (simulate_batch): an axis of N after the first."""

    t: Array  # (n,) s
    states: Array  # (n, 13)
    constraint_force: Array  # (n, 6)
    uncertainty_force: Array  # (n, 6)
    value: Array  # (n, m) h of each constraint
    rate: Array  # (n, m) h_dot
    conditioning: Array  # (n,) sigma_min / sigma_max of the equilibrated constraint rows
    residual: Array  # (n,) |A nu_dot - b| of the nominal model after Q^c

    def late(self, fraction: float = 0.25) -> slice:
        """The last `fraction` of the run: after the transient."""
        return slice(int(len(self.t) * (1.0 - fraction)), None)


def simulate(
    plant: ShipModel,
    controller: ConstrainedMotionController,
    x0: Array,
    dt: float,
    duration: float,
    substeps: int = 1,
    disturbance: Disturbance | None = None,
) -> ClosedLoopRun:
    dt_ns = round(dt * NS_PER_S)
    steps = round(duration * NS_PER_S) // dt_ns
    x = np.array(x0, dtype=float)
    rows = []
    for k in range(steps + 1):
        t = k * dt_ns / NS_PER_S
        out = controller.step(x, t)
        rows.append(
            (
                t,
                x,
                out.constraint_force,
                out.uncertainty_force,
                out.constraints.value,
                out.constraints.rate,
                out.conditioning,
                out.residual,
            )
        )
        if k == steps:
            break
        tau_disturbance = disturbance(x, t) if disturbance is not None else np.zeros(6)
        x = rk4_step(plant.state_derivative, x, out.total + tau_disturbance, dt_ns / NS_PER_S, substeps)
    columns = [np.array(c) for c in zip(*rows, strict=True)]
    return ClosedLoopRun(*columns)


def simulate_batch(
    plant: ShipModel | Sequence[ShipModel],
    controller: ConstrainedMotionController,
    x0: Array,
    dt: float,
    duration: float,
    substeps: int = 1,
    disturbance: Disturbance | None = None,
) -> ClosedLoopRun:
    """N ships in lockstep: x0 (N, 13); the plant one ShipModel for all or one per ship.

    The controller's compensator (if any) must be for N ships (UncertaintyCompensator(...,
    ships=N)); disturbance maps (N, 13) states and t to (N, 6) wrenches.  The run's arrays
    are (steps + 1, N, ...): states (n, N, 13), constraint_force (n, N, 6), value (n, N, m),
    conditioning (n, N).  A diverging ship (non-finite state) goes on as NaN; the others are
    not affected.
    """
    x = np.array(x0, dtype=float)
    if x.ndim != 2 or x.shape[1] != 13:
        raise ValueError(f"x0: expected shape (N, 13), got {x.shape}")
    n = x.shape[0]
    plants = [plant] if isinstance(plant, ShipModel) else list(plant)
    if len(plants) not in (1, n):
        raise ValueError(f"plant: one ShipModel or {n}, got {len(plants)}")
    params = np.ascontiguousarray(np.vstack([p.params for p in plants]))
    dt_ns = round(dt * NS_PER_S)
    steps = round(duration * NS_PER_S) // dt_ns
    rows = []
    zeros = np.zeros((n, 6))
    for k in range(steps + 1):
        t = k * dt_ns / NS_PER_S
        with np.errstate(all="ignore"):
            out = controller.step_batch(x, t)
        rows.append(
            (
                t,
                x,
                out.constraint_force,
                out.uncertainty_force,
                out.constraints.value,
                out.constraints.rate,
                out.conditioning,
                out.residual,
            )
        )
        if k == steps:
            break
        tau = out.total + (np.asarray(disturbance(x, t), dtype=float) if disturbance is not None else zeros)
        x = batch_rk4_step(params, x, np.ascontiguousarray(tau), dt_ns / NS_PER_S, int(substeps))
    columns = [np.array(c) for c in zip(*rows, strict=True)]
    return ClosedLoopRun(*columns)


@dataclass
class WrenchRun:
    """A law's run (simulate_law): its states and the wrench it applied at each step."""

    t: Array  # (n,) s
    states: Array  # (n, 13)
    wrench: Array  # (n, 6) the law's tau, body frame

    def late(self, fraction: float = 0.25) -> slice:
        return slice(int(len(self.t) * (1.0 - fraction)), None)


Law = Callable[[Array, float], Array]  # (x (13,), t) -> tau (6,)


def simulate_law(
    plant: ShipModel,
    law: Law,
    x0: Array,
    dt: float,
    duration: float,
    substeps: int = 1,
    disturbance: Disturbance | None = None,
) -> WrenchRun:
    """`simulate` for a law that answers a state with a wrench: the plant node's arithmetic."""
    dt_ns = round(dt * NS_PER_S)
    steps = round(duration * NS_PER_S) // dt_ns
    x = np.array(x0, dtype=float)
    ts, xs, taus = [], [], []
    for k in range(steps + 1):
        t = k * dt_ns / NS_PER_S
        tau = np.asarray(law(x, t), dtype=float)
        ts.append(t)
        xs.append(x)
        taus.append(tau)
        if k == steps or not np.all(np.isfinite(x)):
            break
        tau_disturbance = disturbance(x, t) if disturbance is not None else np.zeros(6)
        x = rk4_step(plant.state_derivative, x, tau + tau_disturbance, dt_ns / NS_PER_S, substeps)
    return WrenchRun(np.array(ts), np.array(xs), np.array(taus))
