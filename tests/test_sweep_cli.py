"""`ship-sim sweep` refusals over the CLI (a subprocess): each is one line, exit 2, before the first
sample, and --out is left as it was (issue 21); a --resume while the sweep still runs is refused."""

from __future__ import annotations

import json
import os
import shutil
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest

from ship_sweep.execution import read_rows

VENV_BIN = Path(sys.executable).parent
# a refused connection to a Dask scheduler is retried until this (the default: 30 s)
ENV = {
    **os.environ,
    "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST",
    "DASK_DISTRIBUTED__COMM__TIMEOUTS__CONNECT": "2s",
}
BASE = "base: paper_uncertain_compensated\n"
GOOD = BASE + "samples: 4\nduration: 1.0\nparameters:\n  plant.mass_uncertainty: {uniform: [0.0, 0.5]}\n"


def sweep_cli(*args: str, timeout: float = 120.0) -> subprocess.CompletedProcess:
    return subprocess.run(
        [str(VENV_BIN / "ship-sim"), "sweep", *args],
        capture_output=True,
        text=True,
        timeout=timeout,
        env=ENV,
        stdin=subprocess.DEVNULL,
    )


def one_line(done: subprocess.CompletedProcess) -> str:
    lines = done.stderr.strip().splitlines()
    assert done.returncode == 2 and len(lines) == 1, (done.returncode, done.stdout, done.stderr)
    assert "Traceback" not in done.stderr
    return lines[0]


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.mark.parametrize(
    ("text", "options", "fault"),
    [
        # item 4: a mistyped pass metric, refused listing the valid ones
        (
            GOOD + "pass: {metric: no_such.metric, max: 1.0e-3}\n",
            [],
            ["pass: metric 'no_such.metric'", "path_error.late_max_abs", "roll_error.rms"],
        ),
        # item 7: sizes beyond the limit, refused before they are allocated
        (GOOD.replace("samples: 4", "samples: 5000000"), [], ["5000000 rows", "--max-rows"]),
        (
            GOOD.replace("samples: 4", "samples: 1000000")
            + "  plant.current_speed: {grid: ["
            + ", ".join(str(i / 1000) for i in range(1000))
            + "]}\n",
            [],
            ["1000000 samples x 1000 grid points", "--max-rows"],
        ),
        # item 8: --flush-s
        (GOOD, ["--flush-s", "nan"], ["--flush-s nan"]),
        (GOOD, ["--flush-s", "inf"], ["--flush-s inf"]),
        (GOOD, ["--flush-s", "-1"], ["--flush-s -1"]),
        # item 10: a normal with no mass in its bounds; a seed beyond its range
        (
            GOOD.replace("{uniform: [0.0, 0.5]}", "{normal: {mean: 40.0, std: 1.0, low: 0.0, high: 0.5}}"),
            [],
            ["parameter 'plant.mass_uncertainty': normal", "mass"],
        ),
        (GOOD + f"seed: {2**64}\n", [], [f"seed: {2**64} is not in 0-{2**63 - 1}"]),
        (GOOD + "seed: -1\n", [], [f"seed: -1 is not in 0-{2**63 - 1}"]),
        # item 6: a scheduler that is not there, or not an address
        (GOOD, ["--scheduler", "tcp://127.0.0.1:PORT"], ["--scheduler tcp://127.0.0.1:"]),
        (GOOD, ["--scheduler", "nonsense://x:1"], ["--scheduler nonsense://x:1"]),
        (GOOD, ["--scheduler", "tcp://[::1"], ["--scheduler tcp://[::1"]),
    ],
    ids=[
        "pass-metric",
        "samples",
        "grid",
        "flush-nan",
        "flush-inf",
        "flush-negative",
        "normal-outside",
        "seed-2**64",
        "seed-negative",
        "scheduler-absent",
        "scheduler-scheme",
        "scheduler-malformed",
    ],
)
def test_a_refused_sweep_is_one_line_and_leaves_out_as_it_was(tmp_path, text, options, fault):
    # a new --out is not created; an empty one given to a bad --scheduler stays empty (a retry is accepted)
    out_exists = options[:1] == ["--scheduler"]
    path = tmp_path / "s.yaml"
    path.write_text(text)
    out = tmp_path / "out"
    if out_exists:
        out.mkdir()
    options = [o.replace("PORT", str(_free_port())) for o in options]
    started = time.monotonic()
    line = one_line(sweep_cli(str(path), "--out", str(out), "--workers", "1", *options))
    for part in fault:
        assert part in line, line
    assert (not out.exists()) if not out_exists else list(out.iterdir()) == []
    assert time.monotonic() - started < 60  # before the first sample, not after every sample


def test_max_rows_lifts_the_limit_it_names(tmp_path):
    path = tmp_path / "s.yaml"
    path.write_text(GOOD.replace("samples: 4", "samples: 150000"))
    out = tmp_path / "out"
    line = one_line(sweep_cli(str(path), "--out", str(out), "--max-rows", "100", "--workers", "1"))
    assert "150000 rows" in line and "--max-rows 150000" in line, line
    # with the limit it names, the design passes; the run then stops at the scheduler, which is not there
    options = ["--max-rows", "150000", "--scheduler", "nonsense://x:1"]
    line = one_line(sweep_cli(str(path), "--out", str(out), *options))
    assert "--scheduler nonsense://x:1" in line and not out.exists(), line


def test_replay_of_a_folder_that_is_no_sweep_is_one_line(tmp_path):
    (tmp_path / "not_a_sweep").mkdir()
    line = one_line(sweep_cli(str(tmp_path / "not_a_sweep"), "--replay", "3"))
    assert "--replay 3" in line and "no sweep" in line, line
    line = one_line(sweep_cli(str(tmp_path / "missing"), "--replay", "3"))
    assert "--replay 3" in line, line


RUNNING = BASE + (
    "samples: 12\nseed: 2\nduration: 60.0\nparameters:\n"
    "  plant.mass_uncertainty: {uniform: [0.0, 0.5]}\n  disturbance.wind.speed: {uniform: [0.0, 15.0]}\n"
)


def test_resume_while_the_sweep_runs_is_refused_and_no_row_is_written_twice(tmp_path):
    path = tmp_path / "s.yaml"
    path.write_text(RUNNING)
    out = tmp_path / "out"
    first = subprocess.Popen(
        [str(VENV_BIN / "ship-sim"), "sweep", str(path), "--out", str(out), "--workers", "1"]
        + ["--chunk", "1", "--no-batch", "--flush-s", "0", "--no-progress"],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        stdin=subprocess.DEVNULL,
        env=ENV,
        text=True,
    )
    try:
        deadline = time.monotonic() + 60
        while not (out / "design.json").exists() and time.monotonic() < deadline:
            assert first.poll() is None, first.stderr.read()
            time.sleep(0.05)
        assert (out / "design.json").exists(), "no design.json within 60 s"
        line = one_line(sweep_cli(str(out), "--resume", "--workers", "1"))
        assert first.poll() is None, "the sweep ended before the resume was refused: make it longer"
        assert "--resume" in line and "another sweep" in line and str(out) in line, line
        assert first.wait(180) == 0, first.stderr.read()
    finally:
        if first.poll() is None:
            first.send_signal(signal.SIGKILL)
            first.wait(10)
    rows = read_rows(out)
    assert sorted(r["index"] for r in rows) == list(range(12))
    # a part written twice (by hand) counts once: the rows are keyed by sample
    part = sorted((out / "results").glob("part-*.parquet"))[0]
    shutil.copyfile(part, out / "results" / "part-999999.parquet")
    assert sorted(r["index"] for r in read_rows(out)) == list(range(12))
    again = sweep_cli(str(out), "--resume", "--workers", "1")
    assert again.returncode == 0, again.stderr
    assert "12/12 samples" in again.stdout, again.stdout
    assert json.loads((out / "summary.json").read_text())["rows"] == 12


def test_the_dask_dashboard_address_is_printed(tmp_path):
    import importlib.util
    import re

    path = tmp_path / "tiny.yaml"
    path.write_text(
        "base: paper_uncertain_compensated\nsamples: 2\nduration: 0.2\nseed: 3\n"
        "parameters:\n  plant.mass_uncertainty: {uniform: [0.0, 0.2]}\n"
    )
    done = subprocess.run(
        [sys.executable, "-m", "ship_bringup.cli", "sweep", str(path), "--out", str(tmp_path / "out")]
        + ["--workers", "1", "--no-progress"],
        capture_output=True,
        text=True,
        timeout=180,
    )
    assert done.returncode == 0, done.stderr[-2000:]
    (line,) = [line for line in done.stderr.splitlines() if "Dask dashboard" in line]
    assert re.fullmatch(
        r"ship-sim sweep: Dask dashboard http://[\w.:-]+:\d+/status( \(.*bokeh.*\))?", line
    ), line
    assert line.endswith("/status") == bool(importlib.util.find_spec("bokeh")), line
