"""ROS-free pieces of ship_bringup: parameter flattening, bag stamps, settling time, scenarios."""

import numpy as np
import pytest

from ship_analysis.analysis import settling_time
from ship_bringup.processes import ros_arg
from ship_bringup.scenario import ScenarioError, load_scenario, packaged_scenarios
from ship_bringup.validate import flatten
from ship_recorder.recorder_node import stamp_ns


def test_flatten_names_nested_parameters_as_ros_does():
    assert flatten({"a": {"b": 1, "c": {"d": [1.0]}}, "e": "x"}) == {"a.b": 1, "a.c.d": [1.0], "e": "x"}


def test_bag_stamps_refuse_what_a_bag_cannot_carry():
    assert stamp_ns(12, 345) == 12_000_000_345
    assert stamp_ns(-1, 0) is None  # before the epoch
    assert stamp_ns(2**31 - 1, 0) is None  # the Time maximum
    assert stamp_ns(0, 1_000_000_000) is None  # nanosec out of range


def test_settling_time():
    t = np.linspace(0, 10, 1001)
    e = np.exp(-t)
    assert settling_time(t, e, 0.02) == pytest.approx(-np.log(0.02), abs=0.011)
    assert settling_time(t, np.ones_like(t), 0.02) is None  # a constant error never settles
    spike = np.where(np.abs(t - 5.0) < 0.05, 1.0, 0.0)
    assert settling_time(t, spike, 0.02) == pytest.approx(5.05, abs=0.011)


def test_ros_arg_formats_values_for_the_command_line():
    assert ros_arg(True) == "true" and ros_arg([1.0, 2.5]) == "[1.0,2.5]" and ros_arg(0.1) == "0.1"


def test_scenarios_are_packaged_and_bad_ones_named(tmp_path):
    assert {"paper_nominal", "paper_uncertain_compensated"} <= set(packaged_scenarios())
    bad = tmp_path / "bad.yaml"
    bad.write_text("/**/autopilot:\n  ros__parameters: {}\n")
    with pytest.raises(ScenarioError, match="section '/\\*\\*/autopilot': unknown node"):
        load_scenario(str(bad))
    bad.write_text("/**/controller:\n  ros__parameters: {}\n")
    with pytest.raises(ScenarioError, match="has no plant section"):
        load_scenario(str(bad))


def test_ros_arg_quotes_strings_that_yaml_would_read_as_other_types():
    import yaml

    for text in ("1.0", "true", "[1]", "x: 1", "x**2 - y", "phi", "it's 1"):
        # what rcl reads back from `-p name:=<arg>` (YAML) is the string itself
        assert yaml.safe_load(ros_arg(text)) == text, text


def test_ship_sim_version_names_the_package_and_rclpy(capsys):
    from importlib.metadata import version

    from ship_bringup.cli import main

    with pytest.raises(SystemExit) as exit_:
        main(["--version"])
    assert exit_.value.code == 0
    out = capsys.readouterr().out
    assert out.startswith(f"ship-sim {version('ship_bringup')} (ROS 2 ") and "rclpy 7." in out


def test_the_built_package_installs_scenarios_and_layout_under_share(tmp_path):
    # what colcon and pip install: a wheel of the package, built by setuptools from setup.py
    import shutil
    import subprocess
    import sys
    import zipfile
    from pathlib import Path

    source = Path(__file__).resolve().parents[1]
    package = tmp_path / "ship_bringup"  # a copy: setuptools builds in place (build/, *.egg-info)
    shutil.copytree(source, package, ignore=shutil.ignore_patterns("build", "*.egg-info", "__pycache__"))
    subprocess.run(
        [
            sys.executable,
            "-m",
            "pip",
            "wheel",
            "--no-deps",
            "--no-build-isolation",
            "-q",
            "-w",
            str(tmp_path / "w"),
        ]
        + [str(package)],
        check=True,
        timeout=300,
        capture_output=True,
    )
    (wheel,) = (tmp_path / "w").glob("ship_bringup-*.whl")
    names = set(zipfile.ZipFile(wheel).namelist())
    share = {n.split("/data/share/ship_bringup/", 1)[1] for n in names if "/data/share/ship_bringup/" in n}
    scenarios = {f"scenarios/{name}.yaml" for name in packaged_scenarios()}
    assert scenarios and scenarios <= share
    assert {"foxglove/ship_sil_layout.json", "package.xml", "README.md"} <= share


def _cli_in_a_fresh_python(argv: list[str]) -> tuple[str, bool]:
    """ship-sim's main(argv) in a new interpreter: (its stdout, whether ship_sweep was imported)."""
    import subprocess
    import sys

    code = (
        "import contextlib, io, sys\n"
        "from ship_bringup.cli import main\n"
        "out = io.StringIO()\n"
        "with contextlib.redirect_stdout(out), contextlib.suppress(SystemExit):\n"
        f"    main({argv!r})\n"
        "print(out.getvalue()); print('ship_sweep' in sys.modules)\n"
    )
    lines = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, timeout=60, check=True
    ).stdout.splitlines()
    return "\n".join(lines[:-1]), lines[-1] == "True"


def test_a_verb_of_the_bringup_does_not_import_the_plugin_verbs_and_help_lists_them():
    out, imported = _cli_in_a_fresh_python(["list"])
    assert "paper_nominal" in out
    assert not imported  # the sweep and benchmark verbs cost 0.19 s of every run's start
    out, imported = _cli_in_a_fresh_python(["--help"])
    assert "benchmark" in out and "sweep" in out
    assert imported
