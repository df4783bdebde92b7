"""One control step: Q^c from the nominal model at the measured state, plus Q^u.

Compiled, batch-first: `_control_prepare` (R, the nominal model forces Q, eta from the
13-state) and `_control_finish` (the singular-pitch check, Q^c, Q^u) are the per-ship
halves around the constraint rows; the generated module of the constraint set
(constraints.py) fuses them into `batch_control_step`, one kernel call for N ships.
ConstrainedMotionController is the wrapper: step for one ship (the node), step_batch for N.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ship_plant.dynamics import STATE_SIZE, ShipModel, _model_forces, make_state
from ship_plant.kinematics import Array, _quaternion_to_euler, _rotation

from .constraints import R_B, CompiledConstraints, ConstraintEvaluation
from .fundamental_equation import DEFAULT_TOLERANCE, MASS_INV, ConstraintForce, _constraint_force
from .jit import kernel
from .uncertainty_control import STATE_SIZE as COMPENSATOR_STATE_SIZE
from .uncertainty_control import CompensationGains, UncertaintyCompensator, _compensate, pack_gains

# Layout of one ship's row of batch_control_step's outputs (N, OUTPUT_SIZE).
O_QC = 0  # (6,) Q^c
O_QU = 6  # (6,) Q^u
O_S = 12  # (6,) s
O_CONDITIONING, O_RESIDUAL, O_SINGULAR, O_DAMPED = 18, 19, 20, 21
OUTPUT_SIZE = 22
# `settings` (float64): tolerance, min |cos(theta)|, dt; `flags` (int64): compensate, switching code, implicit
SETTINGS_SIZE, FLAGS_SIZE = 3, 3


@dataclass
class ControlOutput:
    """One ship (step): (6,) forces and scalars; N ships (step_batch): (N, 6) and (N,) arrays."""

    constraint_force: Array  # Q^c
    uncertainty_force: Array  # Q^u (zeros when compensation is off)
    constraints: ConstraintEvaluation  # A, b, h, h_dot at the measured state
    sliding_variable: Array  # s (zeros when compensation is off)
    singular: bool | Array = False  # True: the attitude is too near theta = +-90 deg for Q^c
    conditioning: float | Array = 1.0  # sigma_min / sigma_max of the equilibrated A M^-1/2 (0: none solved)
    residual: float | Array = 0.0  # |A nu_dot - b| of the nominal model after Q^c
    damped: bool | Array = False  # near-conflicting constraints: some direction damped (fundamental_equation)

    @property
    def total(self) -> Array:
        return self.constraint_force + self.uncertainty_force


# ---- per-ship halves (compiled) ---------------------------------------------------------


@kernel
def _control_prepare(p, x, eta, Q, work):
    """eta (6,) and the nominal model forces Q (6,) at the 13-state x of one ship (p: its params row)."""
    R = work[:9].reshape((3, 3))
    _rotation(x[3:7], R)
    _model_forces(p, x[:3], R, x[7:], Q, work)
    for j in range(3):
        eta[j] = x[j]
    _quaternion_to_euler(x[3:7], eta[3:])


@kernel
def _control_finish(mass, compensator_mass, g, settings, flags, nu, eta, Q, rows, state, out):
    """Q^c (unless singular) and Q^u of one ship into out (OUTPUT_SIZE,); rows (m, 9) its constraints."""
    tolerance, min_cos_theta, dt = settings[0], settings[1], settings[2]
    m = rows.shape[0]
    singular = abs(math.cos(eta[4])) < min_cos_theta
    for i in range(m):
        for j in range(R_B + 1):  # A and b
            singular = singular or not math.isfinite(rows[i, j])
    Qc = out[O_QC : O_QC + 6]
    if singular:
        Qc[:] = 0.0
        conditioning, residual, damped = 0.0, 0.0, False
    else:
        conditioning, residual = _constraint_force(mass, rows[:, :6], rows[:, R_B], Q, tolerance, Qc)
        damped = conditioning < tolerance
    Qu, s = out[O_QU : O_QU + 6], out[O_S : O_S + 6]
    if flags[0]:
        f = np.empty(6)
        acceleration = np.empty(6)
        for j in range(6):
            f[j] = Q[j] + Qc[j]
        M_inv = mass[MASS_INV]
        for r in range(6):
            acc = 0.0
            for c in range(6):
                acc += M_inv[r, c] * f[c]
            acceleration[r] = acc
        _compensate(compensator_mass, g, flags[1], flags[2] != 0, nu, dt, acceleration, state, Qu, s)
    else:
        Qu[:] = 0.0
        s[:] = 0.0
    out[O_CONDITIONING] = conditioning
    out[O_RESIDUAL] = residual
    out[O_SINGULAR] = 1.0 if singular else 0.0
    out[O_DAMPED] = 1.0 if damped else 0.0


# ---- the wrapper ------------------------------------------------------------------------------


class ConstrainedMotionController:
    """Q^c + Q^u for the nominal model, at a measured 13-state [position, quaternion, nu].

    Near theta = +-90 deg the Euler-angle rates, and with them the constraint Jacobians,
    are singular: where |cos(theta)| < sin(singular_pitch_margin) the controller applies
    no Q^c (Q^u goes on) and says so in ControlOutput.singular.

    step(x (13,), t) is one ship's step (the node's); step_batch(x (N, 13), t) steps N ships
    at the same time t in one kernel call, each with its own compensator state (the
    compensator's `ships` must be N; without a compensator any N).  The first
    ConstrainedMotionController of a constraint set compiles or loads its kernel.
    """

    def __init__(
        self,
        nominal: ShipModel,
        constraints: CompiledConstraints,
        compensator: UncertaintyCompensator | None = None,
        singular_pitch_margin: float = 0.01,
        conflict_tolerance: float = DEFAULT_TOLERANCE,
    ) -> None:
        self.nominal = nominal
        self.min_cos_theta = float(np.sin(singular_pitch_margin))
        self.constraints = constraints
        self.constraint_force = ConstraintForce(nominal.M, conflict_tolerance)
        self.compensator = compensator
        self._last_t: float | None = None
        self._flags = np.zeros(FLAGS_SIZE, dtype=np.int64)
        if compensator is not None:
            self._flags[:] = (1, compensator.code, int(compensator.implicit))
        self._settings = np.array([self.constraint_force.tolerance, self.min_cos_theta, 0.0])
        self._no_gains = pack_gains(CompensationGains())[None]
        self._no_mass = np.ascontiguousarray(nominal.M.reshape(1, 6, 6))
        # compile (the first process) or load (every later one) the kernel now, not at the first step
        x = make_state(np.zeros(6), np.zeros(6))[None]
        self._kernel(x, 0.0, 0.0, np.zeros((1, COMPENSATOR_STATE_SIZE)))

    def _kernel(self, x: Array, t: float, dt: float, state: Array) -> tuple[Array, Array]:
        c = self.compensator
        settings = self._settings
        settings[2] = dt
        return self.constraints.kernels.batch_control_step(
            self.nominal.params,
            self.constraint_force.mass,
            c.mass if c is not None else self._no_mass,
            c.gain_rows if c is not None else self._no_gains,
            settings,
            self._flags,
            x,
            float(t),
            self.constraints.constants,
            state,
        )

    def step_rows(self, x: Array, t: float) -> tuple[Array, Array]:
        """N ships' raw outputs: x (N, 13) -> (N, OUTPUT_SIZE) [Q^c, Q^u, s, conditioning, residual,
        singular, damped] (layout O_*) and (N, m, 9) constraint rows [A, b, value, rate]."""
        x = np.ascontiguousarray(x, dtype=np.float64)
        if x.ndim != 2 or x.shape[1] != STATE_SIZE:
            raise ValueError(f"x: expected shape (N, {STATE_SIZE}), got {x.shape}")
        dt = 0.0 if self._last_t is None else t - self._last_t
        if self.compensator is not None:
            if x.shape[0] != self.compensator.ships:
                raise ValueError(f"{x.shape[0]} ships for a compensator of {self.compensator.ships}")
            state = self.compensator.state
        else:
            state = np.zeros((x.shape[0], COMPENSATOR_STATE_SIZE))
        out, rows = self._kernel(x, t, dt, state)
        self._last_t = t
        return out, rows

    def step_batch(self, x: Array, t: float) -> ControlOutput:
        """N ships at time t: x (N, 13) -> ControlOutput of (N, 6) forces, (N,) flags and figures."""
        out, rows = self.step_rows(x, t)
        return ControlOutput(
            out[:, O_QC : O_QC + 6],
            out[:, O_QU : O_QU + 6],
            ConstraintEvaluation.from_rows(rows),
            out[:, O_S : O_S + 6],
            out[:, O_SINGULAR] != 0.0,
            out[:, O_CONDITIONING],
            out[:, O_RESIDUAL],
            out[:, O_DAMPED] != 0.0,
        )

    def step(self, x: Array, t: float) -> ControlOutput:
        """One ship: x (13,) -> ControlOutput of (6,) forces and scalars."""
        out, rows = self.step_rows(np.asarray(x).reshape(1, STATE_SIZE), t)
        o = out[0]
        return ControlOutput(
            o[O_QC : O_QC + 6],
            o[O_QU : O_QU + 6],
            ConstraintEvaluation.from_rows(rows[0]),
            o[O_S : O_S + 6],
            bool(o[O_SINGULAR]),
            float(o[O_CONDITIONING]),
            float(o[O_RESIDUAL]),
            bool(o[O_DAMPED]),
        )
