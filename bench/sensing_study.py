"""A small sensing study over DDS: a controller on estimated state, by GNSS grade and control period.

    .venv/bin/python bench/sensing_study.py [--scenario NAME] [--grades rtk sbas] [--periods 0.05 0.1]
                                            [--duration 60] [--out DIR]

Each cell is one real run (ship_bringup.runner): the base scenario with the sensor node
(GNSS 10 Hz 50 ms late, IMU 100 Hz 10 ms late, compass 10 Hz 20 ms late, as the
paper_path_sailing_compensated_rtk scenario) and the estimator added, the controller on
odometry/filtered at the period.  Printed: late cross-track (max over the last quarter),
its RMS, the estimate's horizontal RMS error, the run's wall time.  The estimator starts at
the plant's initial pose within 0.05 m (a known berth).
"""

from __future__ import annotations

import argparse
import json
import math
import tempfile
import time
from pathlib import Path

import numpy as np
import yaml
from rosbags.highlevel import AnyReader

from ship_analysis.analysis import metrics, read_bag
from ship_bringup.runner import run
from ship_bringup.scenario import load_scenario, resolve_scenario


def sensing_file(base: str, grade: str, period: float, folder: Path) -> Path:
    data = yaml.safe_load(resolve_scenario(base).read_text())
    sections = {key.rsplit("/", 1)[-1]: key for key in data}
    plant = data[sections["plant"]]["ros__parameters"]
    controller = data[sections["controller"]]["ros__parameters"]
    controller["state_topic"] = "odometry/filtered"
    controller["control_period"] = period
    data["/**/sensors"] = {
        "ros__parameters": {
            "seed": 1,
            "gnss": {"preset": grade, "rate": 10.0, "latency": 5},
            "imu": {"preset": "vrx", "rate": 100.0, "latency": 1},
            "compass": {"rate": 10.0, "latency": 2},
        }
    }
    data["/**/estimator"] = {
        "ros__parameters": {
            "gnss": {"preset": grade},
            "initial_pose": [float(v) for v in plant.get("initial_pose", [3.095, 9.0, 0, 0, 0, 0])],
            "initial_velocity": [float(v) for v in plant.get("initial_velocity", [0.0] * 6)],
            "initial_sigma": {"position": 0.05, "velocity": 0.05, "angle": 0.02},
        }
    }
    path = folder / f"{Path(base).stem}_{grade}_{period:g}.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


def estimate_error(bag: Path) -> float:
    truth, est = {}, {}
    with AnyReader([bag]) as reader:
        wanted = [c for c in reader.connections if c.topic in ("/ship/odom", "/ship/odometry/filtered")]
        for connection, _, raw in reader.messages(wanted):
            m = reader.deserialize(raw, connection.msgtype)
            k = (m.header.stamp.sec, m.header.stamp.nanosec)
            p = m.pose.pose.position
            if connection.topic == "/ship/odom":
                truth[k] = (p.x, p.y)
            else:
                est[k] = (p.y, p.x)
    e = np.array([np.subtract(est[k], truth[k]) for k in sorted(set(est) & set(truth))])
    return float(np.sqrt(np.mean(e**2)))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenario", default="paper_path_sailing_compensated")
    parser.add_argument("--grades", nargs="+", default=["rtk", "sbas"])
    parser.add_argument("--periods", nargs="+", type=float, default=[0.05, 0.1, 0.2])
    parser.add_argument("--duration", type=float, default=60.0)
    parser.add_argument("--out", type=Path, default=None)
    args = parser.parse_args()
    out = args.out or Path(tempfile.mkdtemp(prefix="sensing-"))
    out.mkdir(parents=True, exist_ok=True)
    rows = []
    print(f"{args.scenario}, {args.duration:g} s, controller on odometry/filtered ({out})")
    head = ("GNSS", "period s", "late cross-track m", "RMS m", "estimate RMS m", "wall s")
    print(f"{head[0]:6s} {head[1]:>8s} {head[2]:>18s} {head[3]:>9s} {head[4]:>14s} {head[5]:>7s}")
    for grade in args.grades:
        for period in args.periods:
            path = sensing_file(args.scenario, grade, period, out)
            start = time.monotonic()
            result = run(load_scenario(str(path)), out / path.stem, duration=args.duration)
            wall = time.monotonic() - start
            if not result.ok:
                row = {"grade": grade, "period": period, "failed": "; ".join(result.failures)[:200]}
                print(f"{grade:6s} {period:8g} failed: {row['failed']}")
                rows.append(row)
                continue
            cross = metrics(read_bag(out / path.stem / "bag"))["cross_track_error"]
            error = estimate_error(out / path.stem / "bag")
            row = {
                "grade": grade,
                "period": period,
                "late_max": cross["late_max_abs"],
                "rms": cross["rms"],
                "estimate_rms": error,
                "wall_s": wall,
            }
            rows.append(row)
            late = row["late_max"] if row["late_max"] is not None else math.nan
            print(f"{grade:6s} {period:8g} {late:18.4g} {row['rms']:9.3g} {error:14.3g} {wall:7.1f}")
    (out / "study.json").write_text(json.dumps(rows, indent=1))


if __name__ == "__main__":
    main()
