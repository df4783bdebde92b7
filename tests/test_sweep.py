"""ship-sim sweep end to end: LocalCluster against a real dask scheduler + workers, resume after kill -9,
replay over DDS, the in-process sample against closed_loop.simulate, divergence, bad sweep files."""

from __future__ import annotations

import json
import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from child_processes import stop

from ship_sweep.design import SweepError, design, load_sweep
from ship_sweep.execution import read_rows, run_sweep

VENV_BIN = Path(sys.executable).parent
SAMPLES = 20
SWEEP = """\
base: paper_uncertain_compensated
samples: 20
seed: 3
duration: 3.0
pass: {metric: roll_error.late_max_abs, max: 1.0e-3}
parameters:
  plant.mass_uncertainty: {uniform: [0.0, 0.5]}
  plant.force_uncertainty: {uniform: [0.0, 0.6]}
  disturbance.wind.speed: {uniform: [0.0, 15.0]}
  disturbance.wind.direction: {uniform: [0.0, 360.0]}
  disturbance.waves.height: {uniform: [0.0, 0.5]}
  plant.current_speed: {uniform: [0.0, 1.0]}
  controller.compensation.k: {normal: {mean: 10.0, std: 2.0, low: 5.0, high: 15.0}}
  disturbance.waves.mode: {choice: [regular, jonswap]}
"""


def comparable(rows: list[dict]) -> list[dict]:
    """Every column but the sample's wall time."""
    return [{k: v for k, v in r.items() if k != "wall_s"} for r in rows]


def same_rows(a: list[dict], b: list[dict]) -> bool:
    a, b = comparable(a), comparable(b)
    if len(a) != len(b):
        return False
    for x, y in zip(a, b, strict=True):
        if x.keys() != y.keys():
            return False
        for key in x:
            u, v = x[key], y[key]
            if isinstance(u, float) and isinstance(v, float) and np.isnan(u) and np.isnan(v):
                continue
            if u != v:
                return False
    return True


@pytest.fixture(scope="module")
def sweep_file(tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("sweep") / "ci_sweep.yaml"
    path.write_text(SWEEP)
    return path


@pytest.fixture(scope="module")
def local_run(sweep_file, tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("local") / "out"
    summary = run_sweep(sweep_file, out, workers=2, progress=False)
    assert summary["complete"] and summary["rows"] == SAMPLES
    return out


def test_local_cluster_sweep_writes_every_row_summary_and_figures(local_run):
    rows = read_rows(local_run)
    assert [r["index"] for r in rows] == list(range(SAMPLES))
    assert all(r["status"] == "ok" for r in rows), [r["reason"] for r in rows]
    assert {"param.plant.mass_uncertainty", "seed", "metric.path_error.late_max_abs"} <= rows[0].keys()
    assert {"metric.roll_error.rms", "metric.control/uncertainty_wrench_norm.peak", "eq40_margin"} <= rows[
        0
    ].keys()
    summary = json.loads((local_run / "summary.json").read_text())
    assert summary["rows"] == SAMPLES and summary["pass"]["metric"] == "roll_error.late_max_abs"
    assert 0.0 <= summary["pass_fraction"] <= 1.0 and summary["worst"]
    assert (local_run / "figures" / "cdf.png").stat().st_size > 0
    assert (local_run / "figures" / "metrics_vs_parameters.png").exists()
    # the design follows from the file: the rows' parameters are the design's
    plan = json.loads((local_run / "design.json").read_text())["design"]
    assert [r["param.plant.mass_uncertainty"] for r in rows] == [
        s["parameters"]["plant.mass_uncertainty"] for s in plan
    ]


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_a_dask_scheduler_and_two_workers_give_the_same_rows(sweep_file, local_run, tmp_path):
    from distributed import Client

    port = _free_port()
    address = f"tcp://127.0.0.1:{port}"
    common = dict(
        stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, stdin=subprocess.DEVNULL, env=os.environ
    )
    processes = [
        subprocess.Popen(
            [
                str(VENV_BIN / "dask"),
                "scheduler",
                "--host",
                "127.0.0.1",
                "--port",
                str(port),
                "--no-dashboard",
            ],
            **common,
        )
    ]
    try:
        for _ in range(2):
            processes.append(
                subprocess.Popen(
                    [str(VENV_BIN / "dask"), "worker", address, "--nthreads", "1", "--nworkers", "1"]
                    + ["--no-dashboard", "--host", "127.0.0.1", "--memory-limit", "0"],
                    **common,
                )
            )
        with Client(address, timeout=30) as client:
            client.wait_for_workers(2, timeout=60)
        out = tmp_path / "distributed"
        summary = run_sweep(sweep_file, out, scheduler=address, progress=False)
        assert summary["complete"]
        assert same_rows(read_rows(out), read_rows(local_run))
    finally:
        stop(processes)


def test_resume_after_kill_9_finishes_with_the_same_rows(sweep_file, local_run, tmp_path):
    out = tmp_path / "killed"
    cmd = [str(VENV_BIN / "ship-sim"), "sweep", str(sweep_file), "--out", str(out), "--workers", "2"]
    sweep = subprocess.Popen(
        cmd + ["--flush-s", "0", "--no-progress"],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        stdin=subprocess.DEVNULL,
    )
    try:
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline and len(list((out / "results").glob("part-*.parquet"))) < 2:
            assert sweep.poll() is None, "the sweep ended before it could be killed"
            time.sleep(0.02)
        assert len(list((out / "results").glob("part-*.parquet"))) >= 2, "no rows within 60 s"
    finally:
        sweep.send_signal(signal.SIGKILL)
        sweep.wait(10)
    before = read_rows(out)
    assert 1 <= len(before) < SAMPLES, f"{len(before)} rows before the resume: the kill came too late"
    assert not (out / "summary.json").exists()
    summary = run_sweep(None, out, resume=True, workers=2, progress=False)
    assert summary["complete"] and summary["rows"] == SAMPLES
    after = read_rows(out)
    assert same_rows(after, read_rows(local_run))
    # the rows written before the kill are kept, not computed again
    assert same_rows([r for r in after if r["index"] in {b["index"] for b in before}], before)
    assert all(
        a["wall_s"] == b["wall_s"]
        for a, b in zip([r for r in after if r["index"] in {b["index"] for b in before}], before, strict=True)
    )


def test_replay_of_a_sample_over_dds_matches_its_row(local_run):
    from ship_sweep.execution import replay

    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    report = replay(local_run, 7)
    assert report["run_ok"], report
    assert report["match"], {k: v for k, v in report["metrics"].items() if v["abs_diff"] > 1e-9}
    assert report["max_abs_diff"] <= 1e-9 and len(report["metrics"]) >= 20
    scenario = Path(report["scenario"]).read_text()
    assert "mass_uncertainty" in scenario and "/**/plant" in scenario


def test_the_sample_loop_is_closed_loop_simulate_with_the_disturbance_nodes_loads(tmp_path, sweep_file):
    from ship_controller import closed_loop
    from ship_sweep.engine import build, simulate
    from ship_sweep.execution import tasks_of

    sweep = load_sweep(sweep_file)
    sample = design(sweep)[5]
    base = sweep.base.path.read_text()
    task = tasks_of(sweep.text, base, sweep.base.nodes, [sample], sweep.duration)[0]
    scenario = tmp_path / "base.yaml"
    scenario.write_text(base)
    ours = simulate(build(scenario, task["overrides"]))
    o = build(scenario, task["overrides"])

    def disturbance(x, t):
        wind, wave = o.loads.wrench(x, t)
        return wind + wave

    reference = closed_loop.simulate(
        o.model, o.controller, o.x0, o.dt_ns / 1e9, o.duration_ns / 1e9, o.substeps, disturbance
    )
    assert np.array_equal(ours.states, reference.states)
    assert np.array_equal(ours.wrenches["control/constraint_wrench"], reference.constraint_force)


def test_a_diverging_sample_is_frozen_and_reported_and_poisons_no_other(tmp_path):
    from ship_sweep.engine import run_chunk
    from ship_sweep.execution import tasks_of

    path = tmp_path / "limits.yaml"
    path.write_text(
        "base: paper_uncertain_compensated\nsamples: 1\nduration: 2.0\n"
        "parameters:\n  plant.state_limits.angular_rate: {grid: [0.0001, 3.0]}\n"
    )
    sweep = load_sweep(path)
    samples = design(sweep)
    tasks = tasks_of(sweep.text, sweep.base.path.read_text(), sweep.base.nodes, samples, sweep.duration)
    rows = run_chunk(tasks)
    frozen, fine = rows
    assert frozen["status"] == "diverged" and frozen["diverged"]
    assert "state_limits.angular_rate" in frozen["reason"] and 0 <= frozen["diverged_at_s"] < 2.0
    assert frozen["steps"] < 201 and np.isfinite(frozen["metric.path_error.rms"])
    assert fine["status"] == "ok" and fine["steps"] == 201
    alone = run_chunk(tasks[1:])[0]
    assert same_rows([fine], [alone])


@pytest.mark.parametrize(
    ("parameters", "fault"),
    [
        (
            "  plant.no_such_thing: {uniform: [0.0, 1.0]}\n",
            "parameter 'plant.no_such_thing': node 'plant' declares",
        ),
        ("  plant.mass_uncertainty: {uniform: [0.0, 20.0]}\n", "parameter 'plant.mass_uncertainty'"),
        ("  disturbance.waves.mode: {choice: [jonswap, storm]}\n", "'storm' is not one of"),
        (
            "  disturbance.wind.speed: {choice: [fast, slow]}\n",
            "parameter 'disturbance.wind.speed': value 'fast'",
        ),
        ("  plant.mass_uncertainty: {gamma: [0.0, 1.0]}\n", "unknown distribution 'gamma'"),
        ("  plant.mass_uncertainty: {normal: {mean: 0.1, std: 0.1}}\n", "bounds are required"),
        ("  recorder.clients: {choice: [a]}\n", "NODE one of plant, controller, disturbance"),
        ("  controller.compensation.n: {integers: [1, 9]}\n", "parameter 'controller.compensation.n'"),
    ],
)
def test_bad_sweep_files_are_refused_naming_the_fault(tmp_path, parameters, fault):
    path = tmp_path / "bad.yaml"
    path.write_text(f"base: paper_uncertain_compensated\nsamples: 5\nparameters:\n{parameters}")
    with pytest.raises(SweepError, match=None) as caught:
        design(load_sweep(path))
    assert fault in str(caught.value), str(caught.value)
    assert str(path) in str(caught.value)


def test_the_cli_refuses_a_bad_sweep_before_writing_anything(tmp_path):
    path = tmp_path / "bad.yaml"
    path.write_text("base: paper_uncertain_compensated\nparameters:\n  plant.mass: {uniform: [0.0, 1.0]}\n")
    out = tmp_path / "out"
    done = subprocess.run(
        [str(VENV_BIN / "ship-sim"), "sweep", str(path), "--out", str(out)],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert done.returncode == 2 and "plant.mass" in done.stderr, done.stderr
    assert not out.exists()


def test_a_batch_of_ships_gives_what_each_gives_alone_bit_for_bit(tmp_path):
    from ship_sweep.engine import run_chunk
    from ship_sweep.execution import tasks_of

    path = tmp_path / "batch.yaml"
    path.write_text(
        "base: paper_uncertain_compensated\nsamples: 3\nduration: 2.0\nseed: 9\nparameters:\n"
        "  plant.mass_uncertainty: {uniform: [0.0, 0.5]}\n  plant.current_speed: {uniform: [0.0, 1.0]}\n"
        "  disturbance.wind.speed: {uniform: [0.0, 15.0]}\n"
        "  controller.compensation.k: {uniform: [5.0, 15.0]}\n"
        "  disturbance.waves.mode: {grid: [none, regular, jonswap]}\n"
        "  plant.state_limits.angular_rate: {grid: [0.0001, 3.0]}\n"
    )
    sweep = load_sweep(path)
    samples = design(sweep)  # 3 draws x 3 seas x 2 limits: some diverge, three wave groups
    tasks = tasks_of(sweep.text, sweep.base.path.read_text(), sweep.base.nodes, samples, sweep.duration)
    from ship_sweep.engine import batch_controller, build_task

    assert batch_controller([build_task(t) for t in tasks]) is not None  # one step_batch for the 18
    batch = run_chunk(tasks, batch=True)
    alone = run_chunk(tasks)
    assert len(batch) == len(alone) == 18
    assert {r["status"] for r in batch} == {"ok", "diverged"}
    assert same_rows(batch, alone)
