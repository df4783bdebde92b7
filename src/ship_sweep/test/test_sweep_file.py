"""Sweep files without ROS: parsing and its refusals, the design (LHS, normal, grid, seeds), the scenario."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import yaml

from ship_bringup.scenario import load_scenario
from ship_sweep.design import SweepError, design, parse_sweep, sample_overrides, scenario_text

BASE = "base: paper_uncertain_compensated\n"


def sweep_of(tmp_path: Path, text: str, samples: int | None = None):
    path = tmp_path / "s.yaml"
    path.write_text(text)
    return parse_sweep(path, text, yaml.safe_load(text), samples, check=False)


@pytest.mark.parametrize(
    ("text", "fault"),
    [
        ("parameters: {plant.mass_uncertainty: {uniform: [0, 1]}}\n", "needs 'base'"),
        (BASE + "samples: 10\n", "needs 'parameters'"),
        (BASE + "sample: 10\nparameters: {plant.x: {uniform: [0, 1]}}\n", "unknown key(s) sample"),
        (BASE + "samples: 0\nparameters: {plant.x: {uniform: [0, 1]}}\n", "samples: 0"),
        (BASE + "sampling: sobol\nparameters: {plant.x: {uniform: [0, 1]}}\n", "'sobol' is not one of"),
        (BASE + "parameters: {plant.x: {uniform: [1, 1]}}\n", "parameter 'plant.x': uniform: low 1.0"),
        (BASE + "parameters: {plant.x: {uniform: [0]}}\n", "parameter 'plant.x': uniform: needs [low, high]"),
        (BASE + "parameters: {plant.x: {uniform: [0, .nan]}}\n", "not finite"),
        (BASE + "parameters: {plant.x: {integers: [0, 2.5]}}\n", "2.5 is not an integer"),
        (BASE + "parameters: {plant.x: {normal: {mean: 0, std: 0, low: -1, high: 1}}}\n", "std 0.0"),
        (BASE + "parameters: {plant.x: {normal: {mean: 0, std: 1}}}\n", "bounds are required"),
        (BASE + "parameters: {plant.x: {choice: []}}\n", "non-empty list"),
        (BASE + "parameters: {plant.x: {choice: [1, a]}}\n", "mix types"),
        (BASE + "parameters: {plant.x: {choice: {values: [1, 2], weights: [1]}}}\n", "weights must be"),
        (BASE + "parameters: {plant.x: {poisson: [1]}}\n", "unknown distribution 'poisson'"),
        (BASE + "parameters: {plant.x: {uniform: [0, 1], grid: [1]}}\n", "needs one distribution"),
        (BASE + "parameters: {ship.x: {uniform: [0, 1]}}\n", "parameter 'ship.x': name it NODE.PARAMETER"),
        (BASE + "parameters: {mass_uncertainty: {uniform: [0, 1]}}\n", "parameter 'mass_uncertainty'"),
        ("base: no_such_scenario\nparameters: {plant.x: {uniform: [0, 1]}}\n", "base: no scenario file"),
        (BASE + "pass: {metric: x}\nparameters: {plant.x: {uniform: [0, 1]}}\n", "pass: needs"),
        (
            "base: plant_only\nparameters: {controller.compensation.k: {uniform: [1, 2]}}\n",
            "has no controller",
        ),
        # issue 21: no mass inside the bounds would put every sample at a bound
        (
            BASE + "parameters: {plant.x: {normal: {mean: 40, std: 1, low: 0, high: 0.5}}}\n",
            "parameter 'plant.x': normal: [low, high] = [0.0, 0.5] holds 0 of the normal's mass",
        ),
        (BASE + f"seed: {2**64}\nparameters: {{plant.x: {{uniform: [0, 1]}}}}\n", f"is not in 0-{2**63 - 1}"),
        # issue 21: sizes beyond MAX_ROWS, refused before the design is drawn
        (
            BASE + "samples: 100001\nparameters: {plant.x: {uniform: [0, 1]}}\n",
            "100001 rows is beyond the limit of 100000 rows",
        ),
        (
            BASE + "samples: 50001\nparameters: {plant.x: {uniform: [0, 1]}, plant.y: {grid: [1, 2]}}\n",
            "50001 samples x 2 grid points = 100002 rows is beyond the limit of 100000 rows",
        ),
    ],
)
def test_bad_sweep_files_are_refused_naming_the_fault(tmp_path, text, fault):
    with pytest.raises(SweepError) as caught:
        sweep_of(tmp_path, text)
    assert fault in str(caught.value), str(caught.value)
    assert str(tmp_path / "s.yaml") in str(caught.value)


def test_the_design_is_the_same_for_the_same_file_and_latin_hypercube_strata(tmp_path):
    text = BASE + (
        "samples: 50\nseed: 5\nparameters:\n"
        "  plant.mass_uncertainty: {uniform: [0.0, 0.5]}\n"
        "  controller.compensation.k: {normal: {mean: 10.0, std: 3.0, low: 5.0, high: 12.0}}\n"
        "  disturbance.seed: {integers: [0, 9]}\n"
        "  disturbance.waves.mode: {choice: {values: [none, jonswap], weights: [1, 3]}}\n"
    )
    first, again = design(sweep_of(tmp_path, text)), design(sweep_of(tmp_path, text))
    assert first == again
    assert design(sweep_of(tmp_path, text.replace("seed: 5", "seed: 6"))) != first
    dm = np.array([s["parameters"]["plant.mass_uncertainty"] for s in first])
    # Latin hypercube: one sample in each of the 50 equal strata of [0, 0.5]
    assert sorted(np.floor(dm / 0.5 * 50).astype(int).tolist()) == list(range(50))
    k = np.array([s["parameters"]["controller.compensation.k"] for s in first])
    assert k.min() >= 5.0 and k.max() <= 12.0 and 8.0 < np.median(k) < 11.0
    seeds = [s["parameters"]["disturbance.seed"] for s in first]
    assert set(seeds) <= set(range(10)) and [s["seed"] for s in first] == seeds  # a swept seed is the seed
    modes = [s["parameters"]["disturbance.waves.mode"] for s in first]
    assert set(modes) == {"none", "jonswap"} and modes.count("jonswap") > modes.count("none")
    assert [s["index"] for s in first] == list(range(50))


def test_random_sampling_and_a_grid_run_every_draw_at_every_grid_point(tmp_path):
    text = BASE + (
        "samples: 4\nsampling: random\nparameters:\n"
        "  plant.mass_uncertainty: {uniform: [0.0, 0.5]}\n"
        "  controller.compensation.enabled: {grid: [true, false]}\n"
        "  plant.current_speed: {grid: [0.0, 0.5, 1.0]}\n"
    )
    samples = design(sweep_of(tmp_path, text))
    assert len(samples) == 4 * 2 * 3
    for draw in range(4):
        cell = [s for s in samples if s["draw"] == draw]
        assert len({s["parameters"]["plant.mass_uncertainty"] for s in cell}) == 1
        assert len({s["seed"] for s in cell}) == 1
        points = {
            (s["parameters"]["controller.compensation.enabled"], s["parameters"]["plant.current_speed"])
            for s in cell
        }
        assert len(points) == 6
    assert len({s["seed"] for s in samples}) == 4


def test_a_sample_is_the_base_scenario_with_its_values_written_in(tmp_path):
    sweep = sweep_of(
        tmp_path,
        BASE + "samples: 3\nduration: 7.0\nparameters:\n  plant.mass_uncertainty: {uniform: [0.0, 0.5]}\n"
        "  disturbance.wind.direction: {uniform: [0.0, 360.0]}\n"
        "  controller.compensation.k: {uniform: [5, 15]}\n",
    )
    sample = design(sweep)[1]
    overrides = sample_overrides(sweep.base, sample, sweep.duration)
    assert overrides["plant"] == {
        "mass_uncertainty": sample["parameters"]["plant.mass_uncertainty"],
        "duration": 7.0,
    }
    assert overrides["disturbance"]["seed"] == sample["seed"]  # the sample's sea and gusts
    path = tmp_path / "sample.yaml"
    path.write_text(scenario_text(sweep.base, overrides))
    scenario = load_scenario(str(path))
    p = scenario.parameters
    assert p["plant"]["mass_uncertainty"] == sample["parameters"]["plant.mass_uncertainty"]
    assert p["plant"]["duration"] == 7.0 and p["plant"]["dt"] == 0.01
    assert p["disturbance"]["wind"]["direction"] == sample["parameters"]["disturbance.wind.direction"]
    assert p["disturbance"]["wind"]["speed"] == 8.0  # untouched
    assert p["controller"]["compensation"]["k"] == sample["parameters"]["controller.compensation.k"]
    assert p["disturbance"]["seed"] == sample["seed"]
    assert set(scenario.nodes) == set(sweep.base.nodes)


def test_max_rows_lifts_the_size_limit_and_a_normal_with_some_mass_is_drawn(tmp_path):
    text = BASE + "samples: 100001\nparameters: {plant.x: {normal: {mean: 4, std: 1, low: 0, high: 0.5}}}\n"
    path = tmp_path / "s.yaml"
    path.write_text(text)
    sweep = parse_sweep(path, text, yaml.safe_load(text), None, check=False, max_rows=100001)
    assert sweep.samples == 100001  # 3.5 std below the mean: 2e-4 of the mass, a fine truncated normal
    values = np.array([s["parameters"]["plant.x"] for s in design(sweep)[:1000]])
    assert values.min() >= 0.0 and values.max() <= 0.5 and len(np.unique(values)) == 1000
