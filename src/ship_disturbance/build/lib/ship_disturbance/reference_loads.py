"""A markdown table of the loads on the paper's catamaran at reference conditions.

python -m ship_disturbance.reference_loads   (docs/environment.md's table comes from this)
"""

from __future__ import annotations

import numpy as np

from ship_plant.dynamics import ShipModel, make_state
from ship_plant.kinematics import quaternion_to_rotation
from ship_plant.vessel import load_vessel

from .loads import EnvironmentConditions, EnvironmentLoads


def rows() -> list[tuple[str, np.ndarray]]:
    vessel = load_vessel()
    at_rest = make_state(np.zeros(6), np.zeros(6))  # heading north, at rest
    out = []
    wind = EnvironmentLoads(vessel, EnvironmentConditions(wind_speed=10.0, wind_direction=90.0))
    out.append(("wind 10 m/s abeam (from starboard), no gusts", wind.wrench(at_rest, 0.0)[0]))
    for title, conditions in (
        ("regular wave H 0.5 m, T 3 s, abeam", dict(wave_mode="regular", wave_height=0.5, wave_period=3.0)),
        (
            "JONSWAP Hs 0.5 m, Tp 3 s, abeam, seed 0",
            dict(wave_mode="jonswap", wave_height=0.5, wave_period=3.0),
        ),
    ):
        loads = EnvironmentLoads(vessel, EnvironmentConditions(wind_enabled=False, **conditions))
        series = np.array([loads.wrench(at_rest, 0.05 * k)[1] for k in range(12000)])  # 600 s
        out.append((f"{title}: peak absolute load over 600 s", np.abs(series).max(axis=0)))
    current = ShipModel(vessel, current_ned=np.array([0.0, 0.5, 0.0]))  # flowing east
    Q = current.model_forces(at_rest[:3], quaternion_to_rotation(at_rest[3:7]), at_rest[7:])
    out.append(("current 0.5 m/s abeam (flowing to starboard): damping on nu_r", Q))
    return out


def main() -> None:
    print("| condition | X (kN) | Y (kN) | Z (kN) | K (kN m) | M (kN m) | N (kN m) |")
    print("| --- | ---: | ---: | ---: | ---: | ---: | ---: |")
    for title, tau in rows():
        print(f"| {title} | " + " | ".join(f"{v / 1e3:.2f}" for v in tau) + " |")


if __name__ == "__main__":
    main()
