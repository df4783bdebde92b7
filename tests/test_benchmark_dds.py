"""`ship-sim benchmark` over DDS: a --node controller in the table, the Fig. 2 task and its
yaw figure, an actuated condition through the real actuators."""

from __future__ import annotations

import math
from pathlib import Path

import pyarrow.parquet as pq
import pytest
from benchmark_cli import REPO, UNCERTAIN, cli

from ship_sweep import benchmark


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
