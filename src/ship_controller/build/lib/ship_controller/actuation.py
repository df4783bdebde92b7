"""From the control law's force to actuator commands, step by step (ROS-free).

The control law (control_law.ConstrainedMotionController) gives the paper's ideal 6-DOF
force Q^c + Q^u.  A real ship has the actuators of an ActuatorSet (ship_plant.actuators),
each bounded and slow.  `Actuation` turns each step's demand into one command per channel:

* mode `generalised`: the demand Q^c + Q^u itself is allocated (allocation.allocate):
  min |W^1/2 (B f - tau)|, W = the nominal M^-1's diagonal, so each component's shortfall
  weighs as the acceleration it leaves undone (Gauss's metric, as Q^c is least in it);
* mode `constraints`: the fundamental equation for an underactuated ship
  (allocation.allocate_constraints): A M^-1 B f = A M^-1 (Q^c + Q^u) in least squares, which
  is b - A a plus what Q^u asks of the constraints, wherever the fundamental equation is
  solved exactly; directions the constraints leave free are left to the least effort, and
  what the actuators cannot do is a residual per constraint row, reported.

Rate limits.  The controller runs the same actuator model as the plant on its own commands
(ActuatorSet.respond), so it knows what each channel will have delivered.  Each step it
allocates what the channels can reach by the end of the step (the first-order lag and the
rate limit from the delivered value: `reachable`) and commands the value whose lagged
response is the allocated one (`lag_inverse`): on the nominal actuators what is allocated is
what is delivered.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from ship_plant.actuators import ActuatorSet
from ship_plant.kinematics import Array

from .allocation import AllocationResult, allocate, allocate_constraints

ACTUATION_MODES = ("generalised", "constraints")


@dataclass(frozen=True)
class ActuationStep:
    """One step's allocation: the commands to publish and what they are expected to do."""

    commands: Array  # (n_channels,) one per ActuatorSet.channels
    allocation: AllocationResult  # f, residual (6 or per constraint row), saturation
    demanded: Array  # (6,) Q^c + Q^u
    expected: Array  # (6,) what the modelled actuators deliver of the commands at nu (= B f)


def _lag_fraction(actuators: ActuatorSet, dt: float) -> Array:
    """1 - exp(-dt / tau) per channel: the part of a held command's gap closed over dt."""
    with np.errstate(divide="ignore"):
        return np.where(actuators.time_constants > 0, -np.expm1(-dt / actuators.time_constants), 1.0)


def reachable(actuators: ActuatorSet, delivered: Array, dt: float) -> tuple[Array, Array]:
    """Per channel, the delivered values reachable after dt from `delivered` with some command
    in the bounds: the lag from the bound, no further than max_rate dt."""
    closed = _lag_fraction(actuators, dt)
    d = np.asarray(delivered, dtype=float)
    step = actuators.max_rates * dt
    low = d + np.maximum((actuators.lower - d) * closed, -step)
    high = d + np.minimum((actuators.upper - d) * closed, step)
    return np.clip(low, actuators.lower, actuators.upper), np.clip(high, actuators.lower, actuators.upper)


def lag_inverse(actuators: ActuatorSet, delivered: Array, target: Array, dt: float) -> Array:
    """The commands whose response over dt (ActuatorSet.respond) from `delivered` is `target`
    (where it is reachable), clipped to the bounds."""
    d = np.asarray(delivered, dtype=float)
    command = d + (np.asarray(target, dtype=float) - d) / _lag_fraction(actuators, dt)
    return np.clip(command, actuators.lower, actuators.upper)


class Actuation:
    """The controller's side of an actuator set: demand -> commands, one step at a time.

    rho: water density (kg/m^3) for the lift of rudders and fins; M_inv: the nominal model's
    M^-1 (the weights, and A M^-1 B in mode `constraints`); dt: the plant's step (s), over
    which each command is held."""

    def __init__(
        self,
        actuators: ActuatorSet,
        mode: str,
        M_inv: Array,
        rho: float,
        dt: float,
        solver: str = "auto",
        constraint_weights: Array | None = None,
    ) -> None:
        if mode not in ACTUATION_MODES:
            raise ValueError(f"actuation mode must be one of {ACTUATION_MODES}, got {mode!r}")
        self.actuators, self.mode, self.rho, self.dt, self.solver = actuators, mode, rho, dt, solver
        self.M_inv = np.asarray(M_inv, dtype=float)
        self.weights = np.diag(self.M_inv).copy()
        # mode constraints: each row's priority (1 each by default), applied to rows
        # equilibrated as the fundamental equation's are (|A_i M^-1/2| = 1), so a weight is
        # unit-free: 1e-3 on roll asks the path rows first where both cannot be met
        self.constraint_weights = (
            None if constraint_weights is None else np.asarray(constraint_weights, float)
        )
        eigenvalues, vectors = np.linalg.eigh(0.5 * (self.M_inv + self.M_inv.T))
        self._M_inv_half = (vectors * np.sqrt(eigenvalues)) @ vectors.T
        self.delivered = actuators.initial()  # the plant's actuators, as modelled here
        # each propeller_rudder's thrust: its channel and its force variable (the same value)
        rudders = [a for a in actuators.actuators if a.kind == "propeller_rudder"]
        self._rudder_thrusts = np.array(
            [actuators.channel_index(a.name, "thrust") for a in rudders], dtype=int
        )
        names = actuators.force_names
        self._rudder_thrust_forces = np.array([names.index(f"{a.name}.thrust") for a in rudders], dtype=int)

    def _allocate(self, tau: Array, nu: Array, A: Array | None, low: Array, high: Array) -> AllocationResult:
        """The allocation within the channel values [low, high] reachable by the step's end."""
        # low as `delivered`: a rudder's lift bound from the least thrust its propeller can have
        B, f_min, f_max = self.actuators.force_matrix(nu, self.rho, low, lower=low, upper=high)
        if self.mode == "generalised":
            return allocate(B, tau, f_min, f_max, weights=self.weights, solver=self.solver)
        if A is None:
            raise ValueError("actuation mode 'constraints' needs the constraint rows A")
        A = np.asarray(A, dtype=float)
        norms = np.linalg.norm(A @ self._M_inv_half, axis=1)
        row_weights = 1.0 / np.where(norms > 0, norms, 1.0) ** 2
        if self.constraint_weights is not None:
            row_weights = row_weights * self.constraint_weights
        return allocate_constraints(
            A, self.M_inv, B, A @ (self.M_inv @ tau), f_min, f_max, weights=row_weights, solver=self.solver
        )

    def step(self, tau: Array, nu: Array, A: Array | None = None) -> ActuationStep:
        """Commands for a demand tau (6,) at body velocity nu (6,); A (m, 6): the constraint
        rows at this state (mode `constraints`)."""
        tau = np.asarray(tau, dtype=float)
        low, high = reachable(self.actuators, self.delivered, self.dt)
        result = self._allocate(tau, nu, A, low, high)
        if self._rudder_thrusts.size:
            # A rudder's lift is (u|u| + slipstream(thrust)) x angle: bilinear.  The first
            # solve bounds the lift at the least reachable thrust; the second holds each
            # rudder's propeller at the thrust the first chose, so the lift bounds are exact
            # and what is allocated is what the actuators deliver.
            held_low, held_high = low.copy(), high.copy()
            chosen = result.f[self._rudder_thrust_forces]
            held_low[self._rudder_thrusts] = held_high[self._rudder_thrusts] = chosen
            held = self._allocate(tau, nu, A, held_low, held_high)
            saturated = held.saturated.copy()  # a held thrust is at its reach only if it was in the first
            saturated[self._rudder_thrust_forces] = result.saturated[self._rudder_thrust_forces]
            result = replace(held, saturated=saturated)
        target = self.actuators.commands_from_forces(result.f, nu, self.rho, self.delivered)
        commands = lag_inverse(self.actuators, self.delivered, target, self.dt)
        self.delivered = self.actuators.respond(self.delivered, commands, self.dt)
        expected = self.actuators.generalised_force(self.delivered, nu, self.rho)
        return ActuationStep(commands, result, tau, expected)
