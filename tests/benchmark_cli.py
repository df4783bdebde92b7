"""What the benchmark tests share: the CLI, small benchmark files."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

VENV_BIN = Path(sys.executable).parent
REPO = Path(__file__).resolve().parents[1]
ENV = {**os.environ, "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST"}
UNCERTAIN = """\
  uncertain:
    plant: {mass_uncertainty: 0.2, force_uncertainty: 0.3, current_speed: 0.3, current_direction: 90.0}
    disturbance:
      wind: {enabled: true, speed: 8.0, direction: 45.0, gust_std: 1.0, gust_correlation_time: 10.0}
      waves: {mode: jonswap, height: 0.2, period: 2.5, gamma: 3.3, direction: 90.0, components: 20}
"""
TINY = (
    "duration: 4.0\nseeds: 2\nseed: 7\ncorridor: 5.0\ncontrollers: [udwadia_kalaba, los_pid]\n"
    "tasks:\n  circle: {scenario: circle_nominal}\nconditions:\n  nominal: {}\n" + UNCERTAIN
)


def cli(*args: str, timeout: float = 240.0) -> subprocess.CompletedProcess:
    return subprocess.run(
        [str(VENV_BIN / "ship-sim"), "benchmark", *args],
        capture_output=True,
        text=True,
        timeout=timeout,
        env=ENV,
        stdin=subprocess.DEVNULL,
        cwd=REPO,
    )
