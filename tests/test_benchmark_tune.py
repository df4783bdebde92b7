"""The benchmark's automatic tune (issue 22, "Fairness, written down"): a grid on training seeds
that are never scored, its tuned rows beside the rule's, its refusals, --resume, and its
feasibility rule (the actuators' reach).  Real runs of the engine, short: a circle of 4 s, three
grid points, two training seeds."""

from __future__ import annotations

import argparse
import math

import numpy as np
import pyarrow.parquet as pq
import pytest
import yaml
from benchmark_cli import UNCERTAIN, cli

from ship_sweep import benchmark, tuning
from ship_sweep.execution import read_rows

TUNED = (
    "duration: 4.0\nseeds: 2\nseed: 7\ncorridor: 5.0\ncontrollers: [los_pid]\n"
    "tasks:\n  circle: {scenario: circle_nominal}\nconditions:\n  nominal: {}\n" + UNCERTAIN + "tune:\n"
    "  bandwidth: [1.0, 2.0, 16.0]\n  damping: [1.0]\n  seeds: [3, 4]\n"
)


def test_tune_end_to_end_and_resume(tmp_path):
    file = tmp_path / "tuned.yaml"
    file.write_text(TUNED)
    out = tmp_path / "out"
    done = cli(str(file), "--out", str(out), "--workers", "1")
    assert done.returncode == 0, done.stderr[-3000:]
    rows = pq.read_table(out / "rows.parquet").to_pylist()
    # the training seeds are the tune's only, never scored
    assert {r["seed"] for r in rows} == {0, 7, 8}
    training = read_rows(out / benchmark.TUNE)
    assert sorted({r["seed"] for r in training}) == [3, 4]
    assert {(r["param.bandwidth"], r["param.damping"]) for r in training} == {
        (1.0, 1.0),
        (2.0, 1.0),
        (16.0, 1.0),
    }
    assert all(r["condition"] == "uncertain" and r["status"] == "ok" for r in training)
    # bandwidth 16 sails (not failed) with the smallest late cross-track of the grid, but its ideal
    # wrench is beyond the actuators' reach (at any step: the default): infeasible, so not chosen
    # (measured: beyond reach 48 % and 77 % of the steps, peak 3.1 and 6.9 x the reach; 1 and 2
    # within it throughout, peak 0.07 and 0.25)
    at = {b: [r for r in training if r["param.bandwidth"] == b] for b in (1.0, 2.0, 16.0)}
    assert not any(r["score.failed"] for r in training)
    plain = {
        b: tuning.objective(rs, "cross_track_late_rms", 1000.0, max_beyond_reach=1.0) for b, rs in at.items()
    }
    assert plain[16.0] < plain[2.0] < plain[1.0], plain  # without the reach, 16 would win
    assert all(r["score.beyond_reach"] > 0.05 and r["score.beyond_reach_peak"] > 1.0 for r in at[16.0])
    assert all(
        r["score.beyond_reach"] == 0.0 and r["score.beyond_reach_peak"] <= 1.0 for r in at[1.0] + at[2.0]
    )
    assert all(tuning.infeasible(r, 0.0) for r in at[16.0])
    runs = sorted((r["controller"], r["condition"], r["seed"]) for r in rows)
    assert runs == sorted(
        (c, k, s)
        for c in ("los_pid", "los_pid (tuned)")
        for k, s in (("nominal", 0), ("uncertain", 7), ("uncertain", 8))
    )
    # the rule is a point of the grid: the tuned objective on the training seeds is never above it
    doc = yaml.safe_load((out / benchmark.TUNED_GAINS).read_text())
    result = doc["tuned"]["los_pid"]["circle"]
    assert result["tuned_objective"] <= result["rule_objective"]
    at_rule = [r for r in training if r["param.bandwidth"] == 1.0]
    assert result["rule_objective"] == tuning.objective(at_rule, "cross_track_late_rms", 1000.0)
    assert result["rule_pairs"] == {
        "path.alpha": 1.0,
        "path.beta": 2.0,
        "path.heading_alpha": 1.0,
        "path.heading_beta": 2.0,
    }
    b = result["bandwidth"]
    # the reach chose: 2, inside the grid [1, 2, 16], the next bandwidth up being infeasible
    assert b == 2.0 and result["damping"] == 1.0
    assert result["at_edge"] == [] and "tune: at an edge of the grid" not in done.stderr, done.stderr
    assert result["at_reach"] == "bandwidth 16 is beyond the actuators' reach (2 infeasible training runs)"
    grid = {g["bandwidth"]: g for g in result["grid"]}
    assert grid[16.0]["infeasible"] == 2 and grid[16.0]["objective"] == 1000.0
    assert grid[2.0]["infeasible"] == 0 and grid[2.0]["beyond_reach_max"] == 0.0 and result["feasible"]
    assert doc["reach"]["circle"] == tuning.attainable_wrench(1.0)  # circle_nominal sails at 1 m/s
    assert result["tuned_pairs"]["path.alpha"] == b * b * 1.0
    # the tuned rows ran at the chosen point, the rule rows at the rule (no parameters)
    for r in rows:
        if r["controller"] == "los_pid (tuned)":
            assert (r["param.bandwidth"], r["param.damping"]) == (b, result["damping"])
        else:
            assert r.get("param.bandwidth") is None
    table = (out / "table.md").read_text()
    lines = [line for line in table.splitlines() if "| los_pid (tuned) |" in line]
    assert len(lines) == 2 and {line.split(" | ")[1] for line in lines} == {"nominal", "uncertain"}, table
    # --resume after a kill: one training part and one scored part gone; the rest is kept, the
    # tune's choice comes back the same (the engine is deterministic) and so does the table
    gains = (out / benchmark.TUNED_GAINS).read_text()
    for folder in (out / benchmark.TUNE / "results", out / "results"):
        sorted(folder.glob("part-*.parquet"))[-1].unlink()
    (out / benchmark.TUNED_GAINS).unlink()
    again = cli(str(out), "--resume", "--workers", "1")
    assert again.returncode == 0, again.stderr[-3000:]
    assert "kept" in again.stderr
    assert (out / benchmark.TUNED_GAINS).read_text() == gains
    assert (out / "table.md").read_text() == table


BAD_TUNES = [
    ("  seeds: [8]\n", "tune.seeds: 8 also scored"),
    ("  seeds: [3]\n  grid: 4\n", "tune: unknown field(s) grid"),
    ("  controllers: [udwadia_kalaba]\n", "tune.controllers[0]: 'udwadia_kalaba'"),
    ("  conditions: [nominal]\n", "tune.conditions[0]: 'nominal' has no disturbance"),
    ("  bandwidth: [0.5, -1]\n", "tune.bandwidth[1]: must be a positive number"),
    ("  objective: energy\n", "tune.objective: 'energy'"),
    ("  duration: 0\n", "tune.duration: must be >= 0.01"),
    ("  max_beyond_reach: 1.5\n", "tune.max_beyond_reach: a fraction of the run in [0, 1]"),
]


@pytest.mark.parametrize(("text", "fault"), BAD_TUNES, ids=[f"bad{i}" for i in range(len(BAD_TUNES))])
def test_bad_tune_fields_are_refused_in_one_line(tmp_path, capsys, text, fault):
    file = tmp_path / "bad.yaml"
    file.write_text(TUNED.split("tune:\n")[0] + "tune:\n" + text)
    out = tmp_path / "out"
    args = argparse.Namespace(file=file, out=out, seeds=None, scheduler=None, workers=1, node=[])
    assert benchmark.main(args) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("ship-sim benchmark: "), err
    assert fault in err[0], err[0]
    assert not out.exists()


def test_seeds_option_overlapping_the_training_seeds_is_refused(tmp_path, capsys):
    """--seeds 20 scores 7 .. 26: the training seed 9 would be scored."""
    file = tmp_path / "b.yaml"
    file.write_text(TUNED.replace("seeds: [3, 4]", "seeds: [9]"))
    args = argparse.Namespace(file=file, out=tmp_path / "out", seeds=20, scheduler=None, workers=1, node=[])
    assert benchmark.main(args) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "tune.seeds: 9 also scored" in err[0], err


def test_the_grid_keeps_the_rule_first_and_on_ties():
    tune = tuning.parse_tune(
        {"bandwidth": [2.0, 0.5], "damping": [1.4]},
        "b",
        ["los_pid"],
        {"u": {"disturbance": {}}},
        frozenset(),
        range(1, 3),
        10.0,
    )
    assert tune.points()[0] == (1.0, 1.0) and len(tune.points()) == 3 * 2
    assert tuning.best({(1.0, 1.0): 0.5, (2.0, 1.0): 0.5, (0.5, 1.0): float("nan")}) == (1.0, 1.0)
    assert tuning.best({(1.0, 1.0): 0.5, (2.0, 1.0): 0.25}) == (2.0, 1.0)
    # a failed training run counts the penalty, whatever its score
    ok = {"status": "ok", "score.failed": False, "score.cross_track_late_rms": 0.5}
    off = {"status": "ok", "score.failed": True, "score.cross_track_late_rms": 0.1}
    assert tuning.objective([ok, off], "cross_track_late_rms", 10.0) == 5.25
    # at the rule the node gets no override: the rule's own run, bit for bit
    assert tuning.pairs_at("los_pid", {"path": {"alpha": 1.0}}, 1.0, 1.0) == {}
    assert tuning.pairs_at("dp_pid", {"baseline": {"dp": {"alpha": 1.0, "beta": 2.0}}}, 2.0, 0.5) == {
        "baseline.dp.alpha": 4.0,
        "baseline.dp.beta": 2.0,
    }


def test_the_shipped_tuned_benchmark_is_controllers_yaml_with_a_tune():
    """benchmarks/controllers_tuned.yaml: every field but tune is controllers.yaml's, and it loads."""
    from benchmark_cli import REPO

    shipped = yaml.safe_load((REPO / "benchmarks" / "controllers.yaml").read_text())
    tuned = yaml.safe_load((REPO / "benchmarks" / "controllers_tuned.yaml").read_text())
    assert "tune" not in shipped and tuned.pop("tune") and tuned == shipped
    bench = benchmark.load_benchmark(REPO / "benchmarks" / "controllers_tuned.yaml")
    assert set(bench.tune.seeds).isdisjoint(range(bench.seed, bench.seed + bench.seeds))


def test_the_reach_is_the_actuator_files_by_hand():
    """The attainable wrench of catamaran_actuators.yaml, recomputed from the file's numbers: at rest
    the rudders lift only in the slipstream of full thrust, V^2 = 8 T / (rho pi D^2) (rho 1000 kg/m^3,
    catamaran.yaml's river water), lift = 1/2 rho A C_Ld V^2 x stall angle = 11.99 kN each."""
    from ship_plant.actuators import default_actuator_file

    acts = {a["name"]: a for a in yaml.safe_load(default_actuator_file().read_text())["actuators"]}
    port, bow = acts["port"], acts["bow"]
    rho, thrust, astern = 1000.0, port["thrust"]["max"], -port["thrust"]["min"]  # 20 kN, 12 kN
    v2 = 8.0 * thrust / (rho * math.pi * port["propeller_diameter"] ** 2)
    lift = 0.5 * rho * port["rudder_area"] * port["lift_slope"] * v2 * port["stall_angle"]
    assert lift == pytest.approx(11991.0, abs=1.0)
    y_arm, x_rudder, x_bow, tunnel = (
        port["position"][1],
        port["rudder_position"][0],
        bow["position"][0],
        4500.0,
    )
    reach = tuning.attainable_wrench(0.0)
    assert reach["surge"] == [-2 * astern, 2 * thrust] == [-24000.0, 40000.0]
    assert reach["sway"] == pytest.approx([-(2 * lift + tunnel), 2 * lift + tunnel], rel=1e-12)  # 28.48 kN
    # yaw: differential thrust (20 ahead, 12 astern) on arms of 2.24 m, rudders at -8.55 m, bow at 7 m
    yaw = abs(y_arm) * (thrust + astern) + 2 * abs(x_rudder) * lift + x_bow * tunnel
    assert reach["yaw"] == pytest.approx([-yaw, yaw], rel=1e-12) and yaw == pytest.approx(308.23e3, abs=10.0)
    # under way the tunnel loses force (1 / (1 + (u / 2.058)^2)) and the rudders gain a little
    at_1 = tuning.attainable_wrench(1.0)
    assert at_1["surge"] == [-24000.0, 40000.0] and at_1["sway"][1] < reach["sway"][1]


def test_a_wrench_beyond_the_reach_is_counted_and_makes_a_run_infeasible():
    from ship_analysis.scoring import beyond_reach

    limit = {"surge": [-24000.0, 40000.0], "sway": [-28000.0, 28000.0], "yaw": [-3e5, 3e5]}
    tau = np.zeros((20, 6))
    tau[3, 0] = 48000.0  # 1.2 x ahead
    tau[4, 0] = -36000.0  # 1.5 x astern: the astern bound is the smaller one
    tau[5, 2] = 1e9  # heave: not an axis of the reach (no actuator is tuned for it)
    out = beyond_reach(tau, limit)
    assert out == {"beyond_reach": 0.1, "beyond_reach_peak": 1.5}
    row = {
        "status": "ok",
        "score.failed": False,
        "score.cross_track_late_rms": 0.01,
        "score.beyond_reach": 0.1,
    }
    assert (
        tuning.infeasible(row, 0.05) and not tuning.infeasible(row, 0.1) and not tuning.infeasible(row, 1.0)
    )
    assert tuning.objective([row], "cross_track_late_rms", 1000.0, 0.05) == 1000.0
    assert tuning.objective([row], "cross_track_late_rms", 1000.0) == 0.01  # no limit: the error alone
