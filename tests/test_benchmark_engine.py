"""`ship-sim benchmark` on the engine: --resume, a Dask scheduler and worker as processes, every
baseline in the uncertain river."""

from __future__ import annotations

import os
import subprocess

import pyarrow.parquet as pq
from benchmark_cli import ENV, REPO, TINY, VENV_BIN, cli
from child_processes import stop

from ship_sweep import benchmark


def test_resume_keeps_the_rows_done_and_runs_the_rest(tmp_path):
    """A benchmark cut short (one batch's part lost, as a kill leaves it): DIR --resume runs that batch
    alone, keeps the other's part untouched, and writes the same table; refused while another process
    holds DIR's claim, or once the benchmark file has changed."""
    import fcntl

    file = tmp_path / "tiny.yaml"
    file.write_text(TINY)
    out = tmp_path / "out"
    done = cli(str(file), "--out", str(out), "--workers", "1")
    assert done.returncode == 0, done.stderr[-3000:]
    parts = sorted((out / "results").glob("part-*.parquet"))
    assert len(parts) == 2  # one per controller x task batch, as it completed
    table = (out / "table.md").read_text()
    kept, kept_bytes = parts[0], parts[0].read_bytes()
    lost = {r["index"] for r in pq.read_table(parts[1]).to_pylist()}
    parts[1].unlink()
    (out / "table.md").unlink()
    again = cli(str(out), "--resume", "--workers", "1")
    assert again.returncode == 0, again.stderr[-3000:]
    assert "3 of 6 runs in-process" in again.stderr and "3 rows kept" in again.stderr, again.stderr
    assert kept.read_bytes() == kept_bytes
    new = [p for p in sorted((out / "results").glob("part-*.parquet")) if p != kept]
    assert len(new) == 1 and {r["index"] for r in pq.read_table(new[0]).to_pylist()} == lost
    assert (out / "table.md").read_text() == table
    assert len(pq.read_table(out / "rows.parquet")) == 6
    fd = os.open(out / ".sweep.lock", os.O_RDWR)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)  # as a running benchmark holds it
        refused = cli(str(out), "--resume")
        lines = refused.stderr.strip().splitlines()
        assert refused.returncode == 2 and len(lines) == 1 and "still writing" in lines[0], refused.stderr
    finally:
        os.close(fd)
    file.write_text(TINY.replace("seeds: 2", "seeds: 3"))
    changed = cli(str(out), "--resume")
    lines = changed.stderr.strip().splitlines()
    assert changed.returncode == 2 and len(lines) == 1 and "changed since" in lines[0], changed.stderr
    assert (out / "table.md").read_text() == table


def test_scheduler_a_dask_scheduler_and_a_worker_as_processes_give_the_in_process_table(tmp_path):
    """--scheduler against `dask scheduler` and `dask worker` started from the venv as processes on
    localhost: the table of the same runs stepped here, in this process, byte for byte."""
    import socket

    from distributed import Client

    from ship_sweep.engine import run_batch

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    address = f"tcp://127.0.0.1:{port}"
    common = dict(stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, stdin=subprocess.DEVNULL, env=ENV)
    dask = str(VENV_BIN / "dask")
    processes = [
        subprocess.Popen(
            [dask, "scheduler", "--host", "127.0.0.1", "--port", str(port), "--no-dashboard"], **common
        )
    ]
    try:
        processes.append(
            subprocess.Popen(
                [dask, "worker", address, "--nthreads", "1", "--nworkers", "1", "--no-dashboard"]
                + ["--host", "127.0.0.1", "--memory-limit", "0"],
                **common,
            )
        )
        with Client(address, timeout=30) as client:
            client.wait_for_workers(1, timeout=60)
        file = tmp_path / "tiny.yaml"
        file.write_text(TINY)
        out = tmp_path / "out"
        done = cli(str(file), "--out", str(out), "--scheduler", address)
        assert done.returncode == 0, done.stderr[-3000:]
        assert "LocalCluster" not in done.stderr
        bench = benchmark.load_benchmark(file)
        here = [row for chunk in benchmark.plan(bench) for row in run_batch(chunk)]
        assert (out / "table.md").read_text() == benchmark.table(here)
    finally:
        stop(processes)


def test_each_baseline_sails_the_uncertain_river_without_failure(tmp_path):
    """Each baseline on its tasks (the circle and the sine river; dp_pid: station keeping) in the
    benchmark's uncertain condition (dM 20 %, dQ 30 %, wind, waves, current; unknown to them), 60 s
    as benchmarks/controllers.yaml runs them: no run diverges or leaves the 5 m corridor."""
    from ship_sweep.engine import run_batch

    text = (REPO / "benchmarks" / "controllers.yaml").read_text()
    conditions = "conditions:\n  uncertain:" + text.split("  uncertain:", 1)[1]
    file = tmp_path / "uncertain.yaml"
    bench_text = (
        "duration: 60.0\nseeds: 1\nseed: 1\ncorridor: 5.0\n"
        "controllers: [los_pid, los_ismc, backstepping, dp_pid]\ntasks:\n"
        "  circle: {scenario: circle_nominal}\n  river_bend: {scenario: river_bend_nominal}\n"
        "  station: {scenario: station_keeping}\n" + conditions
    )
    file.write_text(bench_text)
    bench = benchmark.load_benchmark(file)
    tasks = [t for chunk in benchmark.plan(bench) for t in chunk]
    rows = run_batch(tasks)  # every law's ships stacked: one batch
    assert sorted((r["controller"], r["task"]) for r in rows) == sorted(
        [(c, t) for c in ("los_pid", "los_ismc", "backstepping") for t in ("circle", "river_bend")]
        + [("dp_pid", "station")]
    )
    for r in rows:
        assert r["status"] == "ok" and r["steps"] == 6001, (r["controller"], r["task"], r.get("reason"))
        assert not r["score.failed"], (r["controller"], r["task"], r["score.failure"])
        assert r["score.cross_track_max"] < 1.0 and r["score.roll_max"] > 0  # the river did roll it
