"""`ship-sim benchmark` (issue 22): a tiny benchmark end to end over the CLI, its refusals, a --node
controller scored over DDS, and one scoring of a run whether it ran in-process or over DDS."""

from __future__ import annotations

import argparse
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq
import pytest

from ship_sweep import benchmark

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


def test_tiny_benchmark_end_to_end(tmp_path):
    """2 controllers x 1 task x 2 conditions (nominal: one run; uncertain: 2 seeds): rows, table, figures."""
    file = tmp_path / "tiny.yaml"
    file.write_text(TINY)
    out = tmp_path / "out"
    done = cli(str(file), "--out", str(out), "--workers", "2")
    assert done.returncode == 0, done.stderr[-3000:]
    rows = pq.read_table(out / "rows.parquet").to_pylist()
    runs = sorted((r["controller"], r["condition"], r["seed"]) for r in rows)
    assert runs == [
        ("los_pid", "nominal", 0),
        ("los_pid", "uncertain", 7),
        ("los_pid", "uncertain", 8),
        ("udwadia_kalaba", "nominal", 0),
        ("udwadia_kalaba", "uncertain", 7),
        ("udwadia_kalaba", "uncertain", 8),
    ]
    for r in rows:
        assert r["via"] == "in-process" and r["status"] == "ok", r.get("reason")
        assert r["steps"] == 401 and not r["score.failed"]
        for key in (
            "cross_track_rms",
            "cross_track_late_iae",
            "heading_rms",
            "roll_max",
            "speed_rms",
            "energy",
            "total_variation",
        ):
            assert math.isfinite(r[f"score.{key}"]), key
        assert r["score.energy"] > 0 and r["score.total_variation"] > 0
    by = {(r["controller"], r["condition"], r["seed"]): r for r in rows}
    assert by[("udwadia_kalaba", "nominal", 0)]["label"] == "udwadia_kalaba (Q^c + Q^u)"
    # the seeds are the disturbance's: two seeds, two seas; the nominal runs hold the circle closer
    assert (
        by[("udwadia_kalaba", "uncertain", 7)]["score.cross_track_rms"]
        != by[("udwadia_kalaba", "uncertain", 8)]["score.cross_track_rms"]
    )
    for c in ("udwadia_kalaba", "los_pid"):
        assert by[(c, "nominal", 0)]["score.roll_rms"] < by[(c, "uncertain", 7)]["score.roll_rms"]
    # the baseline ran as BaselineControllerNode's law: no Q^c recorded; Udwadia-Kalaba's Q^u was on
    assert "metric.control/uncertainty_wrench_norm.peak" in by[("udwadia_kalaba", "uncertain", 7)]
    assert by[("udwadia_kalaba", "uncertain", 7)]["metric.control/uncertainty_wrench_norm.peak"] > 0
    assert by[("los_pid", "uncertain", 7)].get("metric.control/constraint_wrench_norm.peak") is None
    text = (out / "table.md").read_text()
    lines = [line for line in text.splitlines() if line.startswith("| circle")]
    assert len(lines) == 4, text
    assert all("±" in line for line in lines) and "**" in text
    assert sum("udwadia_kalaba" in line for line in lines) == 2
    assert len(by[("los_pid", "uncertain", 7)]["track.cross_track"]) == 41  # every 10th step of 401
    for name in ("tracks-circle.png", "errors-circle.png", "bars-circle.png"):
        assert (out / "figures" / name).stat().st_size > 10_000


BAD = [
    (
        "controllers: [udwadia_kalaba]\ntasks: {c: {scenario: circle_nominal}}\n"
        "conditions: {n: {}}\nsamples: 3\n",
        "unknown field(s) samples",
    ),
    ("tasks: {c: {scenario: circle_nominal}}\nconditions: {n: {}}\n", "controllers: missing"),
    (
        "controllers: [udwadia_kalaba, pid]\ntasks: {c: {scenario: circle_nominal}}\nconditions: {n: {}}\n",
        "controllers[1]: 'pid'",
    ),
    (
        "seeds: 0\ncontrollers: [los_pid]\ntasks: {c: {scenario: circle_nominal}}\nconditions: {n: {}}\n",
        "seeds: must be >= 1",
    ),
    (
        "duration: -1\ncontrollers: [los_pid]\ntasks: {c: {scenario: circle_nominal}}\nconditions: {n: {}}\n",
        "duration: must be >= 0.01",
    ),
    (
        "controllers: [los_pid]\ntasks: {c: {scenario: no_such_scenario}}\nconditions: {n: {}}\n",
        "tasks.c.scenario",
    ),
    (
        "controllers: [los_pid]\ntasks: {c: {scenario: circle_los_pid}}\nconditions: {n: {}}\n",
        "tasks.c.scenario",
    ),
    (
        "controllers: [los_pid]\ntasks: {c: {scenario: circle_nominal}}\nconditions: {n: {wind: {}}}\n",
        "conditions.n: unknown field(s) wind",
    ),
    (
        "controllers: [los_pid]\ntasks: {c: {scenario: circle_nominal}}\n"
        "conditions: {n: {disturbance: {seed: 3}}}\n",
        "conditions.n.disturbance.seed",
    ),
    (
        "controllers: [dp_pid]\ntasks: {c: {scenario: circle_nominal}}\nconditions: {n: {}}\n",
        "none of them does any of the tasks",
    ),
    # caught by the nodes' own declarations, built in-process before anything runs
    (
        "controllers: [los_pid]\ntasks: {c: {scenario: circle_nominal}}\n"
        "conditions: {u: {plant: {mass_uncertainty: -3.0}}}\n",
        "conditions.u with tasks.c and los_pid",
    ),
    (
        "controllers: [udwadia_kalaba]\ntasks: {c: {scenario: circle_nominal}}\n"
        "conditions: {u: {disturbance: {wind: {speed: fast}}}}\n",
        "conditions.u with tasks.c and udwadia_kalaba",
    ),
    (
        "controllers: udwadia_kalaba\ntasks: {c: {scenario: circle_nominal}}\nconditions: {n: {}}\n",
        "controllers: a non-empty list",
    ),
    ("[1, 2]\n", "must be a mapping"),
    (
        "controllers: [los_pid]\ntasks: {c: {scenario: circle_nominal}}\nconditions: {n: {actuators: 3}}\n",
        "conditions.n.actuators: true or false",
    ),
]


@pytest.mark.parametrize(("text", "fault"), BAD, ids=[f"bad{i}" for i in range(len(BAD))])
def test_bad_benchmark_files_are_refused_in_one_line(tmp_path, capsys, text, fault):
    file = tmp_path / "bad.yaml"
    file.write_text(text)
    out = tmp_path / "out"
    args = argparse.Namespace(file=file, out=out, seeds=None, scheduler=None, workers=1, node=[])
    assert benchmark.main(args) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("ship-sim benchmark: "), err
    assert fault in err[0], err[0]
    assert not out.exists()


def test_bad_options_are_refused_over_the_cli(tmp_path):
    file = tmp_path / "tiny.yaml"
    file.write_text(TINY)
    for options, fault in (
        (["--seeds", "0"], "--seeds: must be >= 1"),
        (["--node", "plant=examples/byo_controller.py"], "only the controller"),
        (["--node", "controller=examples/no_such_controller.py"], "cannot read it"),
    ):
        done = cli(str(file), "--out", str(tmp_path / "out"), *options)
        lines = done.stderr.strip().splitlines()
        assert done.returncode == 2 and len(lines) == 1 and fault in lines[0], done.stderr
        assert not (tmp_path / "out").exists()


def test_node_controller_scored_over_dds(tmp_path):
    """examples/byo_controller.py (holds its first pose) on the station task, beside dp_pid in-process."""
    file = tmp_path / "station.yaml"
    file.write_text(
        "duration: 5.0\nseeds: 1\ncontrollers: [dp_pid]\ntasks:\n  station: {scenario: station_keeping}\n"
        "conditions:\n  nominal: {}\n"
    )
    out = tmp_path / "out"
    done = cli(
        str(file), "--out", str(out), "--workers", "1", "--node", "controller=examples/byo_controller.py"
    )
    assert done.returncode == 0, done.stderr[-3000:]
    rows = {r["controller"]: r for r in pq.read_table(out / "rows.parquet").to_pylist()}
    assert set(rows) == {"dp_pid", "node:byo_controller"}
    node = rows["node:byo_controller"]
    assert node["via"] == "dds" and node["status"] == "ok", node.get("reason")
    assert Path(node["bag"]).is_dir() and not node["score.failed"]
    assert math.isfinite(node["score.cross_track_rms"]) and node["score.energy"] > 0
    assert 4.9 <= node["score.duration_s"] <= 5.0
    # the kick (0.5, 0.3 m/s) carries it off the start before the PD brings it back
    assert 0.05 < node["score.cross_track_max"] < 5.0
    line = next(x for x in (out / "table.md").read_text().splitlines() if "node:byo_controller" in x)
    assert "| dds |" in line


def test_one_scoring_in_process_and_from_the_bag(tmp_path):
    """A baseline run over DDS (ship-sim run) scored from its bag gives the in-process row's metrics."""
    from ship_analysis.analysis import read_bag
    from ship_analysis.scoring import bag_arrays, score
    from ship_sweep.engine import run_sample

    bench_file = tmp_path / "b.yaml"
    bench_file.write_text(
        "duration: 3.0\ncontrollers: [los_ismc]\ntasks:\n  river: {scenario: river_bend_nominal}\n"
        "conditions:\n  nominal: {}\n"
    )
    bench = benchmark.load_benchmark(bench_file)
    [[task]] = benchmark.plan(bench)
    row = run_sample(task)
    assert row["status"] == "ok", row.get("reason")
    scenario = tmp_path / "run.yaml"
    scenario.write_text(task["scenario_text"])
    done = subprocess.run(
        [str(VENV_BIN / "ship-sim"), "run", str(scenario), "--out", str(tmp_path / "run")],
        capture_output=True,
        text=True,
        timeout=120,
        env=ENV,
        stdin=subprocess.DEVNULL,
    )
    assert done.returncode == 0, done.stderr[-2000:]
    data = read_bag(tmp_path / "run" / "bag")
    w = data.wrenches["control/wrench"]
    scores = score(data.odom.t, data.odom.values, bag_arrays(data.odom.t, w.t, w.values), task["score"])
    for key, value in scores.items():
        if isinstance(value, float) and math.isfinite(value):
            assert np.isclose(value, row[f"score.{key}"], rtol=1e-9, atol=1e-12), key
    assert scores["cross_track_rms"] > 0


def test_a_batch_of_baselines_and_udwadia_kalaba_gives_each_run_alone(tmp_path):
    """The engine's batch (mixed laws: each baseline law's ships stacked into one law of N, the
    Udwadia-Kalaba ships their own) gives each run's single loop bit for bit."""
    from ship_sweep.engine import run_batch, run_sample

    file = tmp_path / "b.yaml"
    file.write_text(
        "duration: 2.0\nseeds: 2\ncontrollers: [udwadia_kalaba, los_pid, los_ismc, backstepping, dp_pid]\n"
        "tasks:\n  circle: {scenario: circle_nominal}\n  station: {scenario: station_keeping}\n"
        "conditions:\n  nominal: {}\n" + UNCERTAIN
    )
    chunks = benchmark.plan(benchmark.load_benchmark(file))
    assert len(chunks) == 6 and all(len(c) == 3 for c in chunks)  # per controller x task: 1 + 2 seeds
    tasks = [t for chunk in chunks for t in chunk]
    assert {t["labels"]["controller"] for t in tasks} == set(benchmark.CONTROLLERS)
    batch = run_batch(tasks)
    for task, row in zip(tasks, batch, strict=True):
        alone = run_sample(task)
        assert row["status"] == alone["status"] == "ok", (row.get("reason"), alone.get("reason"))
        for key, value in alone.items():
            if key.startswith(("score.", "metric.")) and isinstance(value, float):
                assert value == row[key] or (math.isnan(value) and math.isnan(row[key])), key


def test_the_paper_s_fig2_task_and_its_yaw_figure(tmp_path):
    """benchmarks/paper_fig2.yaml (yaw held at zero from the paper's start, sailing the line y = 9 m):
    the 6-DOF run stays planar (the 3-DOF case), and the benchmark draws Udwadia-Kalaba's yaw error
    against the backstepping stand-in's, nominal and uncertain."""
    from ship_sweep.engine import run_batch

    file = tmp_path / "fig2.yaml"
    file.write_text(
        f"duration: 4.0\nseeds: 1\ncontrollers: [udwadia_kalaba, backstepping]\n"
        f"tasks:\n  fig2: {{scenario: {REPO / 'benchmarks' / 'paper_fig2.yaml'}}}\n"
        "conditions:\n  nominal: {}\n" + UNCERTAIN
    )
    bench = benchmark.load_benchmark(file)
    rows = [row for chunk in benchmark.plan(bench) for row in run_batch(chunk)]
    by = {(r["controller"], r["condition"]): r for r in rows}
    assert len(by) == 4 and all(r["status"] == "ok" and not r["score.failed"] for r in rows)
    for c in ("udwadia_kalaba", "backstepping"):
        nominal = by[(c, "nominal")]
        # from rest at the paper's pose, north along y = 9: roll held, heave and pitch small, on the line
        assert nominal["score.roll_max"] < 1e-9 and nominal["score.heave_max"] < 1e-3
        assert nominal["score.pitch_max"] < 2e-3 and nominal["score.cross_track_max"] < 1e-9
        assert nominal["track.t"][-1] == pytest.approx(4.0)
        assert by[(c, "uncertain")]["score.heading_rms"] > 0  # the river turns the ship
    assert len(by[("backstepping", "uncertain")]["track.heading_error"]) == 41
    written = benchmark.figures(rows, bench, tmp_path)
    assert tmp_path / "figures" / "yaw-fig2.png" in written
    assert (tmp_path / "figures" / "yaw-fig2.png").stat().st_size > 10_000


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
    import signal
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
        for p in processes:
            if p.poll() is None:
                p.send_signal(signal.SIGTERM)
        for p in processes:
            try:
                p.wait(10)
            except subprocess.TimeoutExpired:
                p.kill()
                p.wait(5)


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


def test_an_actuated_condition_runs_over_dds_through_the_actuators(tmp_path):
    """conditions.X.actuators: true: the plant's control_input actuators, Udwadia-Kalaba allocating
    by its constraints and a baseline by the generalised force, each run over the DDS graph and
    scored from its bag with the time in saturation; its rows beside the ideal-wrench ones."""
    file = tmp_path / "actuated.yaml"
    file.write_text(
        "duration: 2.0\nseeds: 1\ncontrollers: [udwadia_kalaba, backstepping]\n"
        "tasks:\n  river: {scenario: river_bend_nominal}\n"
        "conditions:\n  nominal: {}\n  real: {actuators: true}\n"
    )
    bench = benchmark.load_benchmark(file)
    assert bench.actuated == {"real"} and sum(len(c) for c in benchmark.plan(bench)) == 2
    out = tmp_path / "out"
    done = cli(str(file), "--out", str(out), "--workers", "1", timeout=400)
    assert done.returncode == 0, done.stderr[-3000:]
    rows = {(r["controller"], r["condition"]): r for r in pq.read_table(out / "rows.parquet").to_pylist()}
    assert set(rows) == {
        (c, k) for c in ("udwadia_kalaba", "backstepping") for k in ("nominal", "real (actuated)")
    }
    for c in ("udwadia_kalaba", "backstepping"):
        r = rows[(c, "real (actuated)")]
        assert r["via"] == "dds" and r["status"] == "ok", r.get("reason")
        assert 1.9 <= r["score.duration_s"] <= 2.0 and r["score.energy"] > 0
        assert 0.0 <= r["score.saturation_s"] <= r["score.duration_s"] + 1e-9  # the steps with a bound hit
        assert r["score.saturated_mean"] >= 0.0
        scenario = (out / "dds" / f"{c}-river-real-s0.yaml").read_text()
        assert (
            "actuators" in scenario
            and ("constraints" if c == "udwadia_kalaba" else "generalised") in scenario
        )
        assert rows[(c, "nominal")]["via"] == "in-process"
    assert "real (actuated)" in (out / "table.md").read_text()
