"""A sweep on three hosts (network namespaces, tests/netns.py): the Dask scheduler and `ship-sim sweep`
on A, a `dask worker` on B and on C.  The rows equal a LocalCluster run's; B's worker killed mid-sweep
costs only its tasks; the scheduler killed mid-sweep ends the sweep in one line with its rows kept, and
`--resume` on a new scheduler completes it with the same rows."""

from __future__ import annotations

import contextlib
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import netns
import pytest
from test_machines import network
from test_sweep import same_rows

from ship_sweep.execution import read_rows, run_sweep

__all__ = ["network"]  # the fixture, from test_machines
BIN = Path(sys.executable).parent
PORT = 8786  # Dask's default: each host is a namespace of its own, so it is free there
SWEEP = """\
base: paper_uncertain_compensated
samples: 16
seed: 3
duration: 2.0
parameters:
  plant.mass_uncertainty: {uniform: [0.0, 0.5]}
  disturbance.wind.speed: {uniform: [0.0, 15.0]}
  disturbance.waves.height: {uniform: [0.0, 0.5]}
"""


@pytest.fixture(scope="module")
def sweep_file(tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("sweep") / "hosts_sweep.yaml"
    path.write_text(SWEEP)
    return path


@pytest.fixture(scope="module")
def local_rows(sweep_file, tmp_path_factory) -> list[dict]:
    out = tmp_path_factory.mktemp("local") / "out"
    summary = run_sweep(sweep_file, out, workers=2, chunk=1, progress=False)
    assert summary["complete"] and summary["rows"] == 16
    return read_rows(out)


def start_cluster(
    network: netns.Network, tmp_path: Path, tag: str
) -> tuple[str, dict[str, subprocess.Popen]]:
    """A scheduler on A, one worker (one thread) on B and on C, both connected; the address."""
    a = network["A"]
    address = f"tcp://{a.address}:{PORT}"

    def log(name: str):
        return open(tmp_path / f"{tag}-{name}.log", "w")  # noqa: SIM115 (the process holds it)

    processes = {
        "scheduler": a.popen(
            [str(BIN / "dask"), "scheduler", "--host", a.address, "--port", str(PORT), "--no-dashboard"],
            stdout=log("scheduler"),
            stderr=subprocess.STDOUT,
        )
    }
    for name in ("B", "C"):
        processes[name] = network[name].popen(
            [str(BIN / "dask"), "worker", address, "--nthreads", "1", "--nworkers", "1", "--no-dashboard"]
            + ["--memory-limit", "0"],
            stdout=log(f"worker-{name}"),
            stderr=subprocess.STDOUT,
        )
    wait = (
        "from distributed import Client\n"
        f"with Client('{address}', timeout=60) as c:\n"
        "    c.wait_for_workers(2, timeout=90)\n"
        "    print(sorted(c.nthreads()))\n"
    )
    done = a.run([sys.executable, "-c", wait], timeout=150)
    assert done.returncode == 0, done.stderr
    for name in ("B", "C"):  # each worker on its own host's address
        assert network[name].address in done.stdout, done.stdout
    return address, processes


def sweep(network, sweep_file: Path | None, out: Path, address: str, *extra: str) -> subprocess.Popen:
    target = [str(sweep_file), "--out", str(out)] if sweep_file is not None else [str(out), "--resume"]
    argv = [str(BIN / "ship-sim"), "sweep", *target, "--scheduler", address, "--chunk", "1"]
    return network["A"].popen(
        argv + ["--flush-s", "0", "--no-progress", *extra],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )


def wait_for_rows(out: Path, process: subprocess.Popen, timeout: float = 120.0) -> None:
    """Until the sweep wrote its first rows (a part file): it is under way."""
    deadline = time.monotonic() + timeout
    while not list((out / "results").glob("part-*.parquet")):
        assert process.poll() is None and time.monotonic() < deadline, process.communicate()
        time.sleep(0.05)


def kill_host(host: netns.Host) -> None:
    """kill -9 of every process on the host (its worker and the worker's nanny)."""
    for pid in host.pids():
        with contextlib.suppress(ProcessLookupError):
            os.kill(pid, signal.SIGKILL)


def test_workers_on_two_hosts_give_the_local_rows_even_when_one_is_killed(
    network, sweep_file, local_rows, tmp_path
):
    address, processes = start_cluster(network, tmp_path, "cluster")
    out = tmp_path / "out"
    process = sweep(network, sweep_file, out, address)
    wait_for_rows(out, process)
    done_before = len(read_rows(out))
    kill_host(network["B"])  # B's worker and its nanny, kill -9: its tasks in flight are lost
    stdout, stderr = process.communicate(timeout=180)
    assert process.returncode == 0, stderr
    assert done_before < 16, "the sweep ended before B's worker was killed: the test proved nothing"
    assert "16/16 samples" in stdout, stdout
    assert same_rows(read_rows(out), local_rows)
    scheduler_log = (tmp_path / "cluster-scheduler.log").read_text()
    assert f"Remove worker addr: tcp://{network['B'].address}:" in scheduler_log  # it saw B go
    processes["scheduler"].send_signal(signal.SIGTERM)
    processes["C"].send_signal(signal.SIGTERM)


def test_a_scheduler_killed_mid_sweep_is_one_line_and_resume_completes_it(
    network, sweep_file, local_rows, tmp_path
):
    address, processes = start_cluster(network, tmp_path, "first")
    out = tmp_path / "out"
    process = sweep(network, sweep_file, out, address)
    wait_for_rows(out, process)
    processes["scheduler"].kill()
    stdout, stderr = process.communicate(timeout=120)
    assert process.returncode == 1, stderr
    lines = [line for line in stderr.splitlines() if "ship-sim sweep: --scheduler" in line]
    assert len(lines) == 1 and "lost the Dask scheduler with" in lines[0], stderr
    assert "Traceback" not in stderr, stderr
    kept = read_rows(out)
    assert 0 < len(kept) < 16, len(kept)
    for host in ("B", "C"):  # the workers of the dead scheduler: gone with it (or after their retries)
        kill_host(network[host])
    address, processes = start_cluster(network, tmp_path, "second")
    resumed = sweep(network, None, out, address)
    stdout, stderr = resumed.communicate(timeout=180)
    assert resumed.returncode == 0, stderr
    assert same_rows(read_rows(out), local_rows)
    assert [r["index"] for r in read_rows(out)] == list(range(16))
