"""The sweep engine with sensors, an estimator and a controller at its own control_period (issue 23).

The in-process sample against the same scenario over the real DDS graph (the runner's node
processes), state for state; the sample's seed in its sensors; multi-rate holds; sensed and
plain samples in one batch; the estimator following the sensors' presets.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from ship_bringup.scenario import load_scenario
from ship_sweep.design import sample_overrides, write_sample_scenario
from ship_sweep.engine import build_task, flat_metrics, run_batch, run_data, run_sample, simulate
from ship_sweep.execution import tasks_of

RTK = "paper_path_sailing_compensated_rtk"  # Q^c + Q^u on odometry/filtered at 20 Hz
LOS_PID = str(Path(__file__).resolve().parents[1] / "sweeps" / "bases" / "river_bend_los_pid_rtk.yaml")


def same(a: dict, b: dict) -> bool:
    """Equal dicts, NaN equal to NaN (a metric that does not apply)."""

    def key(v):
        return "nan" if isinstance(v, float) and np.isnan(v) else v

    return a.keys() == b.keys() and all(key(a[k]) == key(b[k]) for k in a)


def task(base: str, parameters: dict, duration: float, seed: int = 5, index: int = 0) -> dict:
    scenario = load_scenario(base)
    sample = {"index": index, "draw": index, "seed": seed, "parameters": parameters}
    return tasks_of("", scenario.path.read_text(), scenario.nodes, [sample], duration)[0]


@pytest.mark.parametrize(
    "base,parameters,duration",
    [  # GNSS jittered too, so the delivery schedule's own stream is in it
        (RTK, {"sensors.gnss.jitter": 3, "sensors.gnss.preset": "sbas"}, 2.0),
        (LOS_PID, {"controller.control_period": 0.1, "sensors.imu.preset": "tactical"}, 1.0),
    ],
    ids=["compensated-sbas", "los-pid-10Hz"],
)
def test_a_sensed_sample_in_the_engine_is_the_dds_graphs_run_state_for_state(
    tmp_path, base, parameters, duration
):
    from ship_analysis.analysis import metrics, read_bag
    from ship_bringup.runner import run

    t = task(base, parameters, duration)
    objects = build_task(t)
    ours = simulate(objects)
    assert ours.diverged_at_s is None and len(ours.t) == round(duration * 100) + 1
    sample = {"index": 0, "draw": 0, "seed": t["seed"], "parameters": parameters}
    path = write_sample_scenario(load_scenario(base), sample, duration, tmp_path / "scenario.yaml")
    result = run(load_scenario(str(path)), tmp_path / "run")
    assert result.ok, result.failures
    graph = read_bag(tmp_path / "run" / "bag")
    assert graph.odom.values.shape == ours.states.shape
    assert np.array_equal(graph.odom.t, ours.t)
    assert np.array_equal(graph.odom.values, ours.states)  # bit for bit
    # the controller published at its instants only, as the engine's rows say
    every = objects.control_every
    assert every == round(parameters.get("controller.control_period", 0.05) * 100)
    assert np.array_equal(graph.wrenches["control/wrench"].t, ours.t[::every])
    mine = flat_metrics(metrics(run_data(ours, "x", objects.path, objects.max_abs_wrench)))
    assert same(mine, flat_metrics(metrics(graph)))


def test_the_sample_seed_is_the_sensors_seed_and_decides_the_run():
    a = simulate(build_task(task(RTK, {}, 0.5, seed=5)))
    b = simulate(build_task(task(RTK, {}, 0.5, seed=5)))
    c = simulate(build_task(task(RTK, {}, 0.5, seed=6)))
    same_sea = simulate(build_task(task(RTK, {"disturbance.seed": 5, "sensors.seed": 6}, 0.5, seed=5)))
    assert np.array_equal(a.states, b.states)
    assert not np.array_equal(a.states, c.states)
    assert not np.array_equal(a.states, same_sea.states)  # only the sensors' seed differs from a's


def test_the_estimator_models_the_sensors_presets_unless_the_sample_sets_its_own():
    class Base:
        nodes = ["plant", "controller", "sensors", "estimator"]

    sample = {"seed": 9, "parameters": {"sensors.gnss.preset": "sbas", "sensors.imu.preset": "tactical"}}
    o = sample_overrides(Base, sample, None)
    assert o["estimator"] == {"seed": 9, "gnss.preset": "sbas", "imu.preset": "tactical"}
    assert o["sensors"]["seed"] == 9  # the estimator's seed draws its start's error, if it has one
    sample["parameters"]["estimator.gnss.preset"] = "rtk"
    o = sample_overrides(Base, sample, None)
    assert o["estimator"]["gnss.preset"] == "rtk"


def test_an_unknown_start_is_drawn_from_the_sample_seed_and_changes_the_run():
    known = simulate(build_task(task(RTK, {}, 0.3, seed=5)))
    error = {"estimator.initial_error.position": 1.0}
    a, b = (simulate(build_task(task(RTK, error, 0.3, seed=5))) for _ in range(2))
    c = simulate(build_task(task(RTK, error | {"estimator.seed": 6}, 0.3, seed=5)))  # its start alone
    assert np.array_equal(a.states, b.states)
    assert not np.array_equal(a.states, known.states) and not np.array_equal(a.states, c.states)


def test_a_multi_rate_control_is_held_between_instants_and_changes_the_run():
    held = simulate(build_task(task(RTK, {"controller.state_topic": "odom"}, 0.5)))
    fast = simulate(
        build_task(task(RTK, {"controller.state_topic": "odom", "controller.control_period": 0.0}, 0.5))
    )
    w = held.wrenches["control/wrench"]
    assert np.all(np.isfinite(w[::5])) and np.all(np.isnan(np.delete(w, np.s_[::5], axis=0)))
    assert np.all(np.isfinite(fast.wrenches["control/wrench"]))
    assert not np.array_equal(held.states, fast.states)


def test_sensed_and_plain_samples_in_one_batch_give_what_each_gives_alone():
    tasks = [
        task(RTK, {"controller.state_topic": "odom", "controller.control_period": 0.0}, 0.3, index=0),
        task(RTK, {}, 0.3, index=1),
        task(RTK, {"controller.state_topic": "odom", "controller.control_period": 0.0}, 0.3, seed=8, index=2),
    ]
    batched = run_batch(tasks)
    alone = [run_sample(t) for t in tasks]
    for a, b in zip(batched, alone, strict=True):
        assert a["status"] == b["status"] == "ok", (a["reason"], b["reason"])
        assert same(
            {k: v for k, v in a.items() if k != "wall_s"}, {k: v for k, v in b.items() if k != "wall_s"}
        )


def test_a_controller_on_the_estimate_without_an_estimator_is_refused(tmp_path):
    text = Path(load_scenario(RTK).path).read_text()
    text = text[: text.index("/**/sensors:")]  # the scenario without its sensors and estimator
    scenario = load_scenario(str(_write(tmp_path / "bare.yaml", text)))
    sample = {"index": 0, "draw": 0, "seed": 1, "parameters": {}}
    t = tasks_of("", text, scenario.nodes, [sample], 0.2)[0]
    row = run_sample(t)
    assert row["status"] == "error" and "needs the sensors and the estimator" in row["reason"]


def _write(path: Path, text: str) -> Path:
    path.write_text(text)
    return path


def test_a_sweep_of_a_baseline_controller_checks_its_parameters_on_its_own_node_class(tmp_path):
    from ship_sweep.design import design, load_sweep

    base = Path(__file__).resolve().parents[1] / "sweeps" / "bases" / "river_bend_los_pid_rtk.yaml"
    path = tmp_path / "sweep.yaml"  # LOS + PID: BaselineControllerNode declares control_period
    path.write_text(
        f"base: {base}\nsamples: 1\nparameters:\n  controller.control_period: {{grid: [0.05, 0.1]}}\n"
    )
    sweep = load_sweep(path)
    assert sweep.declared["controller.control_period"]["type"] == "double"
    assert len(design(sweep)) == 2
