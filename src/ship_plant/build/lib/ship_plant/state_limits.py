"""The plant's physical bounds on the state (parameters state_limits.<name>), ROS-free.

Beyond them the 6-DOF model of an 18 m displacement catamaran means nothing, and a run
there is a diverging controller or a bad input: the plant node ends it (exit code 6) and
the sweep engine freezes the ship, both by beyond_limits.
"""

from __future__ import annotations

import math

import numpy as np

STATE_LIMITS = {
    # 25 m/s = 49 kn: Froude number U / sqrt(g L) = 25 / sqrt(9.81 * 18) = 1.9, far into
    # planing, where the hull's linear + quadratic damping model does not hold.
    "speed": (25.0, "|[u v w]|", "m/s"),
    # 3 rad/s = 172 deg/s: a 30 deg roll at a 2 s period peaks at 0.94 rad/s.
    "angular_rate": (3.0, "|[p q r]|", "rad/s"),
    # 10 m from the equilibrium draught (1.33 m): the ship has left the water or sunk.
    "heave": (10.0, "|z| from the equilibrium draught", "m"),
    # 1,000 km from the origin of world_ned: numerically still fine, no longer one river.
    "distance": (1.0e6, "horizontal distance from the origin", "m"),
}


def beyond_limits(x: np.ndarray, limits: dict[str, float]) -> tuple[str, float] | None:
    """The first bound the 13-state x breaks, as (name, value), ("finite", nan) for a
    non-finite state, or None within every limit (limits: name -> bound, STATE_LIMITS' names)."""
    v = x.tolist()  # Python floats: a dozen math calls cost less than one numpy reduction
    if not all(map(math.isfinite, v)):
        return "finite", math.nan
    measures = {
        "speed": math.sqrt(v[7] * v[7] + v[8] * v[8] + v[9] * v[9]),
        "angular_rate": math.sqrt(v[10] * v[10] + v[11] * v[11] + v[12] * v[12]),
        "heave": abs(v[2]),
        "distance": math.hypot(v[0], v[1]),
    }
    for name, value in measures.items():
        if value > limits[name]:
            return name, value
    return None
