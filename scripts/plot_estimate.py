"""The estimate against the truth, from a run's bag: north and east errors with the filter's 2-sigma band.

    .venv/bin/python scripts/plot_estimate.py BAG OUT.png [--title TEXT]

Reads /ship/odom (the plant's exact state), /ship/odometry/filtered (the estimate, ENU) and
/ship/sensors/gnss/fix (the receiver, turned back into NED about the default datum).
"""

from __future__ import annotations

import argparse
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from rosbags.highlevel import AnyReader  # noqa: E402

from ship_sensors.geodesy import Datum  # noqa: E402

DATUM = Datum(13.7563, 100.4932, 0.0)  # the sensor node's default


def stamp(msg) -> float:
    return msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("bag", type=Path)
    parser.add_argument("out", type=Path)
    parser.add_argument("--title", default="")
    args = parser.parse_args()
    truth, est, sd, fixes = {}, {}, {}, []
    with AnyReader([args.bag]) as reader:
        wanted = {"/ship/odom", "/ship/odometry/filtered", "/ship/sensors/gnss/fix"}
        for connection, _, raw in reader.messages([c for c in reader.connections if c.topic in wanted]):
            m = reader.deserialize(raw, connection.msgtype)
            if connection.topic == "/ship/odom":
                p = m.pose.pose.position
                truth[stamp(m)] = (p.x, p.y)
            elif connection.topic == "/ship/odometry/filtered":
                p = m.pose.pose.position
                est[stamp(m)] = (p.y, p.x)  # ENU -> north, east
                c = np.array(m.pose.covariance).reshape(6, 6)
                sd[stamp(m)] = (np.sqrt(c[1, 1]), np.sqrt(c[0, 0]))
            else:
                fixes.append((stamp(m), *DATUM.to_ned(m.latitude, m.longitude, m.altitude)[:2]))
    t = np.array(sorted(set(truth) & set(est)))
    err = np.array([np.subtract(est[k], truth[k]) for k in t])
    band = np.array([sd[k] for k in t])
    f = np.array([(k, n - truth[k][0], e - truth[k][1]) for k, n, e in fixes if k in truth])
    fig, axes = plt.subplots(2, 1, figsize=(8, 5), sharex=True)
    for i, (ax, name) in enumerate(zip(axes, ("north", "east"), strict=True)):
        if len(f):
            ax.plot(f[:, 0], f[:, 1 + i], ".", ms=2, color="0.6", label="GNSS fix - truth")
        ax.plot(t, err[:, i], lw=1.2, label="estimate - truth")
        ax.fill_between(t, -2 * band[:, i], 2 * band[:, i], alpha=0.2, label="filter's 2 sigma")
        ax.set_ylabel(f"{name} error, m")
        ax.grid(alpha=0.3)
    axes[0].legend(loc="upper right", fontsize=8)
    axes[1].set_xlabel("t, s")
    rms = np.sqrt(np.mean(err**2, axis=0))
    axes[0].set_title(f"{args.title} horizontal RMS error: north {rms[0]:.3g} m, east {rms[1]:.3g} m".strip())
    fig.tight_layout()
    args.out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(args.out, dpi=110)
    print(f"{args.out}: RMS north {rms[0]:.4g} m, east {rms[1]:.4g} m over {len(t)} estimates")


if __name__ == "__main__":
    main()
