"""Morison wave loads (paper eq. 19) summed over strips of both demi-hulls.

Per strip j and body axis i:
    F_i = rho (1 + C_a,i) V_j a_w,i + 1/2 rho C_d,i A_i,j (u_r,i |u_r,i| + v_h,i |v_h,i|)
a_w and u_w are the water's acceleration and velocity (Airy) at the strip centroid, in the
body frame; v_h the strip's own velocity; u_r = u_w - v_h the velocity relative to the hull.
The paper writes (C_M + 1) with C_M the added-mass coefficient.  The drag term subtracts the
calm-water drag -1/2 rho C_d A v_h |v_h|, which the plant's damping D(nu) already applies:
what remains is the wave-induced part.  The hull's own added mass is in the plant's M_A.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ship_plant.kinematics import Array, quaternion_to_rotation

from .waves import WaveField


@dataclass(frozen=True)
class HullStrips:
    positions: Array  # (n, 3) strip centroids in the body frame (FRD, from CO), m
    areas: Array  # (n, 3) projected areas normal to body x, y, z, m^2
    volumes: Array  # (n,) displaced volume of each strip, m^3
    added_mass_coefficients: Array  # (3,) C_a per body axis
    drag_coefficients: Array  # (3,) C_d per body axis
    rho: float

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
    R = quaternion_to_rotation(x[3:7])
    nu = x[7:]
    points = x[:3] + strips.positions @ R.T  # strip centroids in NED
    velocity_ned, acceleration_ned = waves.kinematics(points, t)
    water_v, water_a = velocity_ned @ R, acceleration_ned @ R  # into the body frame
    hull_v = nu[:3] + np.cross(nu[3:], strips.positions)
    relative = water_v - hull_v
    inertia = strips.rho * (1.0 + strips.added_mass_coefficients) * strips.volumes[:, None] * water_a
    drag = (
        0.5
        * strips.rho
        * strips.drag_coefficients
        * strips.areas
        * (relative * np.abs(relative) + hull_v * np.abs(hull_v))
    )
    return tuple(
        np.concatenate([f.sum(axis=0), np.cross(strips.positions, f).sum(axis=0)]) for f in (inertia, drag)
    )


def morison_load(strips: HullStrips, waves: WaveField, x: Array, t: float) -> Array:
    """Body-frame wave wrench [X Y Z K M N] (N, N m) on the ship in 13-state x at time t."""
    inertia, drag = morison_components(strips, waves, x, t)
    return inertia + drag
