"""`ship-sim benchmark` (issue 22): a tiny benchmark end to end over the CLI, its refusals,
one scoring of a run whether it ran in-process or over DDS, a mixed batch.  The longer runs:
test_benchmark_dds.py and test_benchmark_engine.py (split so that the test workers share them)."""

from __future__ import annotations

import argparse
import math
import subprocess

import numpy as np
import pyarrow.parquet as pq
import pytest
from benchmark_cli import ENV, TINY, UNCERTAIN, VENV_BIN, cli

from ship_sweep import benchmark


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
