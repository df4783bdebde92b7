"""Morison wave loads (paper eq. 19) summed over strips of both demi-hulls.

Per strip j and body axis i:
    F_i = rho (1 + C_a,i) V_j a_w,i + 1/2 rho C_d,i A_i,j (u_r,i |u_r,i| + v_h,i |v_h,i|)
a_w and u_w are the water's acceleration and velocity (Airy) at the strip centroid, in the
body frame; v_h the strip's own velocity; u_r = u_w - v_h the velocity relative to the hull.
The paper writes (C_M + 1) with C_M the added-mass coefficient.  The drag term subtracts the
calm-water drag -1/2 rho C_d A v_h |v_h|, which the plant's damping D(nu) already applies:
what remains is the wave-induced part.  The hull's own added mass is in the plant's M_A.

batch_morison_components is the compiled, batch-first kernel (N ships, one sea for all or
one each); morison_components and morison_load are its one-ship wrappers.  The strips are
grouped in runs of equally spaced centroids (a demi-hull each, HullStrips.runs), along
which the wave kinematics advance by recurrence (waves._runs_kinematics).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ship_plant.dynamics import STATE_SIZE, _cross
from ship_plant.jit import kernel
from ship_plant.kinematics import Array, _rotation

from .waves import SEA_COLUMNS, WaveField, _runs_kinematics

# Columns of HullStrips.packed, one row per strip; HullStrips.coefficients.
STRIP_X, STRIP_Y, STRIP_Z, STRIP_AREA_X, STRIP_AREA_Y, STRIP_AREA_Z, STRIP_VOLUME = range(7)
STRIP_COLUMNS = 7
COEFFICIENT_CA, COEFFICIENT_CD, COEFFICIENT_RHO = 0, 3, 6  # C_a (3), C_d (3), rho


def equally_spaced_runs(positions: Array, rtol: float = 1e-9) -> Array:
    """(H, 2) [start, count]: maximal runs of consecutive points with one spacing."""
    runs, start = [], 0
    scale = max(1.0, float(np.abs(positions).max(initial=0.0)))
    for j in range(1, len(positions) + 1):
        count = j - start
        if j < len(positions) and (
            count == 1
            or np.abs((positions[j] - positions[j - 1]) - (positions[start + 1] - positions[start])).max()
            <= rtol * scale
        ):
            continue
        runs.append((start, count))
        start = j
    return np.array(runs, dtype=np.int64).reshape(-1, 2)


@kernel
def _morison(strips, runs, coefficients, sea, x, t, out, work):
    """out (2, 6) = (inertia, drag) body wrenches of one ship in 13-state x; work (2 n + 2 + 2 H, 3)."""
    n = strips.shape[0]
    R = np.empty((3, 3))
    _rotation(x[3:7], R)
    nu = x[7:]
    water_v_ned, water_a_ned = work[:n], work[n : 2 * n]
    water_v_ned[:] = 0.0
    water_a_ned[:] = 0.0
    no_elevation = work[:0, 0]  # the loads need no elevation (length 0: not computed)
    f = work[2 * n : 2 * n + 2]  # the strip's inertia and drag forces
    n_runs = runs.shape[0]
    p0, dp = work[2 * n + 2 : 2 * n + 2 + n_runs], work[2 * n + 2 + n_runs : 2 * n + 2 + 2 * n_runs]
    for h in range(n_runs):
        start, count = runs[h, 0], runs[h, 1]
        last = start + count - 1
        for r in range(3):  # the run's first centroid and its spacing, in NED
            p0[h, r] = (
                x[r] + R[r, 0] * strips[start, 0] + R[r, 1] * strips[start, 1] + R[r, 2] * strips[start, 2]
            )
            dp[h, r] = 0.0
            if count > 1:
                for c in range(3):
                    dp[h, r] += R[r, c] * (strips[last, c] - strips[start, c])
                dp[h, r] /= count - 1
    _runs_kinematics(sea, p0, dp, runs[:, 0], runs[:, 1], t, water_v_ned, water_a_ned, no_elevation)
    rho = coefficients[COEFFICIENT_RHO]
    out[:] = 0.0
    for j in range(n):
        position = (strips[j, STRIP_X], strips[j, STRIP_Y], strips[j, STRIP_Z])
        w_x_r = _cross((nu[3], nu[4], nu[5]), position)
        for r in range(3):
            water_v = R[0, r] * water_v_ned[j, 0] + R[1, r] * water_v_ned[j, 1] + R[2, r] * water_v_ned[j, 2]
            water_a = R[0, r] * water_a_ned[j, 0] + R[1, r] * water_a_ned[j, 1] + R[2, r] * water_a_ned[j, 2]
            hull_v = nu[r] + w_x_r[r]
            relative = water_v - hull_v
            f[0, r] = rho * (1.0 + coefficients[COEFFICIENT_CA + r]) * strips[j, STRIP_VOLUME] * water_a
            f[1, r] = (
                0.5
                * rho
                * coefficients[COEFFICIENT_CD + r]
                * strips[j, STRIP_AREA_X + r]
                * (relative * abs(relative) + hull_v * abs(hull_v))
            )
        for part in range(2):
            moment = _cross(position, f[part])
            for r in range(3):
                out[part, r] += f[part, r]
                out[part, 3 + r] += moment[r]


@kernel
def batch_morison_components(strips, runs, coefficients, sea, x, t):
    """(inertia, drag) body wrenches (N, 2, 6) of the waves on N ships at time t.

    strips (n, STRIP_COLUMNS), runs (H, 2), coefficients (7,): HullStrips.packed, .runs,
    .coefficients; sea (M, C, SEA_COLUMNS) with M = 1 (one sea) or N (WaveField.packed
    stacked by waves.stack_seas); x (N, 13).
    """
    n_ships = x.shape[0]
    out = np.empty((n_ships, 2, 6))
    work = np.empty((2 * strips.shape[0] + 2 + 2 * runs.shape[0], 3))
    for i in range(n_ships):
        _morison(strips, runs, coefficients, sea[i if sea.shape[0] > 1 else 0], x[i], t, out[i], work)
    return out


@kernel
def batch_morison_load(strips, runs, coefficients, sea, x, t):
    """Body-frame wave wrenches (N, 6) = inertia + drag of batch_morison_components."""
    parts = batch_morison_components(strips, runs, coefficients, sea, x, t)
    return parts[:, 0] + parts[:, 1]


@dataclass(frozen=True)
class HullStrips:
    positions: Array  # (n, 3) strip centroids in the body frame (FRD, from CO), m
    areas: Array  # (n, 3) projected areas normal to body x, y, z, m^2
    volumes: Array  # (n,) displaced volume of each strip, m^3
    added_mass_coefficients: Array  # (3,) C_a per body axis
    drag_coefficients: Array  # (3,) C_d per body axis
    rho: float
    packed: Array = field(init=False, repr=False, compare=False)  # (n, STRIP_COLUMNS)
    runs: Array = field(init=False, repr=False, compare=False)  # (H, 2) equally spaced runs
    coefficients: Array = field(init=False, repr=False, compare=False)  # (7,) C_a, C_d, rho

    def __post_init__(self) -> None:
        positions = np.asarray(self.positions, dtype=float).reshape(-1, 3)
        packed = np.column_stack([positions, np.asarray(self.areas, float).reshape(-1, 3), self.volumes])
        coefficients = np.concatenate([self.added_mass_coefficients, self.drag_coefficients, [self.rho]])
        object.__setattr__(self, "packed", np.ascontiguousarray(packed, dtype=float))
        object.__setattr__(self, "runs", equally_spaced_runs(positions))
        object.__setattr__(self, "coefficients", np.asarray(coefficients, dtype=float))

    @classmethod
    def from_vessel(cls, vessel) -> HullStrips:
        """Both demi-hulls at y = +-s/2, strips of length L/N at depth T/2.

        Areas per strip: the frontal area B_h T shared among the strips of a hull (x), the
        side T L/N (y) and the bottom B_h L/N (z); volumes nabla / (2N).
        """
        n = int(vessel["strips_per_hull"])
        L, T, B_h = vessel["length"], vessel["draught"], vessel["demihull_beam"]
        half_spacing = vessel["hull_spacing"] / 2
        dx = L / n
        x = -L / 2 + dx * (np.arange(n) + 0.5)
        positions = np.vstack(
            [np.column_stack([x, np.full(n, side * half_spacing), np.full(n, T / 2)]) for side in (-1.0, 1.0)]
        )
        areas = np.tile([B_h * T / n, T * dx, B_h * dx], (2 * n, 1))
        volumes = np.full(2 * n, vessel["displacement"] / (2 * n))
        return cls(
            positions,
            areas,
            volumes,
            np.array(vessel["added_mass_coefficients"]),
            np.array(vessel["drag_coefficients"]),
            vessel["rho_water"],
        )


def morison_components(strips: HullStrips, waves: WaveField, x: Array, t: float) -> tuple[Array, Array]:
    """(inertia, drag) body-frame wrenches [X Y Z K M N] of the waves on the ship in 13-state x."""
    parts = batch_morison_components(
        strips.packed,
        strips.runs,
        strips.coefficients,
        waves.packed.reshape(1, -1, SEA_COLUMNS),
        np.ascontiguousarray(x, dtype=np.float64).reshape(1, STATE_SIZE),
        float(t),
    )
    return parts[0, 0], parts[0, 1]


def morison_load(strips: HullStrips, waves: WaveField, x: Array, t: float) -> Array:
    """Body-frame wave wrench [X Y Z K M N] (N, N m) on the ship in 13-state x at time t."""
    return batch_morison_load(
        strips.packed,
        strips.runs,
        strips.coefficients,
        waves.packed.reshape(1, -1, SEA_COLUMNS),
        np.ascontiguousarray(x, dtype=np.float64).reshape(1, STATE_SIZE),
        float(t),
    )[0]
