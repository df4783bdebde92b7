"""Stopping the processes a test started (a Dask scheduler, its workers): SIGTERM, as a shell's
`kill` or systemd ends them, then SIGKILL for one that does not go within 10 s."""

from __future__ import annotations

import signal
import subprocess


def stop(processes: list[subprocess.Popen]) -> None:
    for p in processes:
        if p.poll() is None:
            p.send_signal(signal.SIGTERM)
    for p in processes:
        try:
            p.wait(10)
        except subprocess.TimeoutExpired:
            p.kill()
            p.wait(5)
