"""Run a sweep on Dask distributed, streaming its rows to Parquet; resume one; replay one sample over DDS.

The output folder::

    DIR/sweep.yaml            the sweep file as given (a resumed sweep must be the same file)
    DIR/base.yaml             the base scenario as it was (every sample is it with values replaced)
    DIR/design.json           every sample: index, draw, seed, parameters (the plan, fixed at the start)
    DIR/results/part-*.parquet  the rows, one file per flush (written to a temporary name, then renamed)
    DIR/summary.json, DIR/figures/   from report.py, once every sample has its row
    DIR/.sweep.lock           flock'ed by the one process writing DIR (a run or a resume; Claim)

Tasks: `chunk` samples per Dask task (default: two tasks per worker thread, at most MAX_CHUNK
samples), stepped together along a batch axis (engine.simulate_batch, the default) or,
without `batch`, run one after another.  The client gathers
results as they complete and flushes them at least every `flush_s` seconds (default 2 s)
as a new part file; a part is complete or absent (os.replace), so a kill -9 of the sweep
loses at most the rows of the last `flush_s` and of the tasks in flight.  `--resume` reads
design.json and every part, and submits only the samples without a row.  Rows are keyed by
the sample's index: a sample's first row is its row (read_rows), and none is written twice.

A new sweep writes DIR only once everything is checked (the file, its size against
--max-rows, the design, the pass metric, --flush-s) and its cluster or --scheduler is
connected: a refusal leaves --out as it was.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import shutil
import sys
import threading
import time
from pathlib import Path
from typing import TYPE_CHECKING

from .design import MAX_ROWS, SIMULATED_NODES, Sweep, SweepError, design, load_sweep, sample_overrides

if TYPE_CHECKING:  # distributed is imported where it is used: `ship-sim` starts without it
    from distributed import Client


class SchedulerLostError(RuntimeError):
    """The Dask scheduler went away mid-sweep (killed, its host gone): the rows so far are written."""


RESULTS = "results"
CLAIM = ".sweep.lock"  # held (flock) by the one process writing DIR: a run or a resume
PROBE_STEPS = 5  # plant steps of each probe sample that names the metric columns (check_pass_metric)
MAX_PROBES = 16


def _watch_parent(parent_pid: int) -> None:
    """In a LocalCluster worker: exit when the sweep process that started it is gone (even by kill -9)."""
    if getattr(_watch_parent, "started", False) or os.getppid() != parent_pid:
        return
    _watch_parent.started = True

    def watch() -> None:
        while os.getppid() == parent_pid:
            time.sleep(0.5)
        os._exit(1)

    threading.Thread(target=watch, daemon=True, name="sweep-parent-watch").start()


def run_tasks(tasks: list[dict], parent_pid: int | None = None, batch: bool = False) -> list[dict]:
    """The Dask task: a chunk of samples, one after another or (batch) stepped together."""
    from .engine import run_chunk

    if parent_pid is not None:
        _watch_parent(parent_pid)
    return run_chunk(tasks, batch)


def tasks_of(
    sweep_text: str, base_text: str, base_nodes: list[str], samples: list[dict], duration
) -> list[dict]:
    """What a worker needs for each sample: the base scenario's text (workers may be elsewhere), overrides."""

    class _Nodes:
        nodes = base_nodes

    out = []
    for s in samples:
        overrides = sample_overrides(_Nodes, s, duration)
        overrides = {n: o for n, o in overrides.items() if n in SIMULATED_NODES}
        out.append({**s, "scenario_text": base_text, "overrides": overrides})
    return out


# ---- the results folder ----------------------------------------------------------------


def read_rows(out: Path) -> list[dict]:
    """Every row written so far, sorted by index (parts with different columns are merged)."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    parts = sorted((out / RESULTS).glob("part-*.parquet"))
    if not parts:
        return []
    table = pa.concat_tables([pq.read_table(p) for p in parts], promote_options="default")
    rows = list({r["index"]: r for r in reversed(table.to_pylist())}.values())  # the first row of a sample
    rows.sort(key=lambda r: r["index"])
    return rows


def read_table(out: Path):
    import pyarrow as pa
    import pyarrow.parquet as pq

    parts = sorted((out / RESULTS).glob("part-*.parquet"))
    if not parts:
        return None
    import numpy as np

    table = pa.concat_tables([pq.read_table(p) for p in parts], promote_options="default")
    _, first = np.unique(table.column("index").to_numpy(), return_index=True)  # a sample's first row
    return table.take(np.sort(first)).sort_by("index")


def write_part(out: Path, rows: list[dict]) -> Path:
    """A new part file with these rows, complete or absent."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    folder = out / RESULTS
    folder.mkdir(parents=True, exist_ok=True)
    columns: dict[str, None] = {}
    for row in rows:
        columns |= dict.fromkeys(row)
    table = pa.Table.from_pylist([{c: r.get(c) for c in columns} for r in rows])
    number = 1 + max((int(p.stem.split("-")[1]) for p in folder.glob("part-*.parquet")), default=-1)
    path = folder / f"part-{number:06d}.parquet"
    tmp = folder / f".part-{number:06d}.parquet.tmp"
    pq.write_table(table, tmp)
    with open(tmp, "rb") as f:
        os.fsync(f.fileno())
    os.replace(tmp, path)
    return path


def plan_sweep(
    sweep_file: Path | None, out: Path, samples: int | None, resume: bool, max_rows: int | None = MAX_ROWS
) -> tuple[Sweep, list[dict]]:
    """(the sweep, its design), nothing written; SweepError before anything runs.

    A new sweep: its file checked, its design drawn, its pass metric checked, --out new or
    empty.  A resumed one (call it holding the claim on out): what DIR holds."""
    if resume:
        saved = _saved_design(out, "--resume")
        if sweep_file is not None and Path(sweep_file).read_text(encoding="utf-8") != (
            out / "sweep.yaml"
        ).read_text(encoding="utf-8"):
            raise SweepError(f"--resume: {sweep_file} is not the sweep file {out} was started with")
        if samples is not None and samples != saved["samples"]:
            raise SweepError(f"--resume: {out} was started with --samples {saved['samples']}, not {samples}")
        # its size was accepted when it started (perhaps with --max-rows): no limit now
        sweep = load_sweep(out / "sweep.yaml", saved["samples"], check=False, max_rows=None)
        sweep.base = _saved_base(out, sweep)
        return sweep, saved["design"]
    if sweep_file is None:
        raise SweepError("give a sweep file")
    sweep = load_sweep(sweep_file, samples, max_rows=max_rows)
    plan = design(sweep)
    check_pass_metric(sweep, plan)
    if out.exists() and (not out.is_dir() or any(out.iterdir())):
        raise SweepError(
            f"--out {out} exists and is not empty (a sweep never touches an earlier one; --resume?)"
        )
    return sweep, plan


def _saved_design(out: Path, option: str) -> dict:
    """DIR/design.json; SweepError (one line) for a folder that holds no sweep."""
    if not (out / "sweep.yaml").is_file() or not (out / "design.json").is_file():
        raise SweepError(f"{option}: {out} holds no sweep (no sweep.yaml and design.json)")
    try:
        saved = json.loads((out / "design.json").read_text())
    except (OSError, UnicodeDecodeError, ValueError) as exc:
        raise SweepError(f"{option}: {out / 'design.json'} is not a sweep's design ({exc})") from None
    if not isinstance(saved, dict) or not {"design", "samples", "duration"} <= set(saved):
        raise SweepError(f"{option}: {out / 'design.json'} is not a sweep's design (no design, samples)")
    return saved


def write_plan(out: Path, sweep: Sweep, plan: list[dict]) -> None:
    """DIR/sweep.yaml, base.yaml and design.json of a new sweep (call it holding the claim on out)."""
    (out / "sweep.yaml").write_text(sweep.text, encoding="utf-8")
    shutil.copyfile(sweep.base.path, out / "base.yaml")
    record = {
        "sweep": str(sweep.path),
        "base": str(sweep.base.path),
        "samples": sweep.samples,
        "duration": sweep.duration,
        "nodes": sweep.base.nodes,
        "design": plan,
    }
    tmp = out / ".design.json.tmp"
    tmp.write_text(json.dumps(record) + "\n")
    os.replace(tmp, out / "design.json")


class Claim:
    """The claim of one process on a sweep's folder: an flock on DIR/.sweep.lock, which the
    kernel drops when the process ends, even by kill -9.  A run creates the file (O_EXCL:
    of two runs started at once with the same --out, one gets it); a resume opens it.  So a
    --resume while the sweep (or another resume) still runs is refused, and no two
    processes append rows to one folder."""

    def __init__(self, out: Path, new: bool) -> None:
        import fcntl

        self.path = out / CLAIM
        try:
            if new:
                out.mkdir(parents=True, exist_ok=True)
                self.fd = os.open(self.path, os.O_CREAT | os.O_EXCL | os.O_RDWR, 0o644)
            else:  # a sweep started before the claim existed has no file yet
                self.fd = os.open(self.path, os.O_CREAT | os.O_RDWR, 0o644)
        except FileExistsError:
            raise SweepError(f"--out {out}: another sweep started writing it; choose a new folder") from None
        except OSError as exc:
            raise SweepError(f"--out {out}: cannot claim it: {exc.strerror}") from None
        try:
            fcntl.flock(self.fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            holder = os.read(self.fd, 64).decode(errors="replace").strip() or "?"
            os.close(self.fd)
            option = "--out" if new else "--resume"
            raise SweepError(
                f"{option}: another sweep (pid {holder}) is still writing {out}; "
                "resume it once that one has ended"
            ) from None
        os.ftruncate(self.fd, 0)
        os.write(self.fd, f"{os.getpid()}\n".encode())

    def release(self) -> None:
        if self.fd is not None:
            os.close(self.fd)  # the flock goes with it; the file stays for the next resume
            self.fd = None


def connect(scheduler: str) -> Client:
    """A Client of a running Dask scheduler; SweepError (one line) when it is not there or no address.

    The wait is distributed.comm.timeouts.connect (30 s unless configured, e.g. by
    DASK_DISTRIBUTED__COMM__TIMEOUTS__CONNECT)."""
    from distributed import Client

    try:
        return Client(scheduler)
    except (OSError, ValueError, TypeError) as exc:  # a refused or timed-out connection, a bad address
        raise SweepError(f"--scheduler {scheduler}: cannot connect: {' '.join(str(exc).split())}") from None


def check_pass_metric(sweep: Sweep, plan: list[dict]) -> None:
    """SweepError listing the valid ones when the pass criterion names no metric of the rows.

    The metric columns depend on the base scenario (its constraints, a path, the wrenches):
    they are taken from a few samples of the design (one per combination of choice and grid
    values, at most MAX_PROBES) run PROBE_STEPS plant steps in-process (about 0.15 s each)."""
    if sweep.pass_metric is None:
        return
    from .engine import run_sample

    discrete = [d.parameter for d in sweep.parameters if d.kind in ("choice", "grid")]
    probes: dict[tuple, dict] = {}
    for s in plan:
        probes.setdefault(tuple(repr(s["parameters"][p]) for p in discrete), s)
        if len(probes) >= MAX_PROBES:
            break
    dt = float(sweep.base.parameters["plant"].get("dt", 0.01))
    base_text = sweep.base.path.read_text(encoding="utf-8")
    tasks = tasks_of(sweep.text, base_text, sweep.base.nodes, list(probes.values()), PROBE_STEPS * dt)
    names: set[str] = set()
    for task in tasks:
        names |= {k[len("metric.") :] for k in run_sample(task) if k.startswith("metric.")}
    metric = sweep.pass_metric.removeprefix("metric.")
    if names and metric not in names:  # no names: the probes failed, and so will the samples' rows say
        raise SweepError(
            f"sweep {sweep.path}: pass: metric '{sweep.pass_metric}' is not a metric of this sweep's rows "
            f"(one of: {', '.join(sorted(names))})"
        )


def check_flush_s(flush_s: float) -> None:
    # NaN and inf would hold every row until the end (a kill -9 then loses them all)
    if not (math.isfinite(flush_s) and flush_s >= 0):
        raise SweepError(f"--flush-s {flush_s:g}: must be a finite number of seconds >= 0")


def _saved_base(out: Path, sweep: Sweep | None = None):
    """DIR/base.yaml, named as the base scenario the sweep was started from."""
    from dataclasses import replace

    from ship_bringup.scenario import load_scenario

    base = load_scenario(str(out / "base.yaml"))
    saved = json.loads((out / "design.json").read_text())
    return replace(base, name=Path(saved["base"]).stem)


class Progress:
    """samples done, rate, ETA on stderr: a line that rewrites itself on a terminal, else every 10 s."""

    def __init__(self, total: int, already: int, stream=sys.stderr) -> None:
        self.total, self.done, self.already = total, already, already
        self.stream, self.start = stream, time.monotonic()
        self.tty = stream.isatty()
        self.last = 0.0
        self.diverged = 0

    def update(self, n: int, diverged: int = 0, force: bool = False) -> None:
        self.done += n
        self.diverged += diverged
        now = time.monotonic()
        if not force and now - self.last < (0.5 if self.tty else 10.0):
            return
        self.last = now
        elapsed = now - self.start
        rate = (self.done - self.already) / elapsed if elapsed > 0 else 0.0
        left = self.total - self.done
        eta = f"{left / rate:.0f} s" if rate > 0 else "?"
        line = (
            f"sweep: {self.done}/{self.total} samples, {rate:.2f}/s, ETA {eta}, "
            f"{self.diverged} diverged, {elapsed:.0f} s"
        )
        self.stream.write(("\r" + line) if self.tty else line + "\n")
        self.stream.flush()

    def close(self) -> None:
        self.update(0, force=True)
        if self.tty:
            self.stream.write("\n")


MAX_CHUNK = 100  # ships per batch: the batch step gains little beyond (bench_sweep: N = 100 against 1,000)


def auto_chunk(samples: int, workers: int) -> int:
    """Samples per task when --chunk is not given: two tasks per worker (a late one evens out
    the ends), at most MAX_CHUNK ships."""
    return max(1, min(MAX_CHUNK, math.ceil(samples / (2 * max(1, workers)))))


def run_sweep(
    sweep_file: Path | None,
    out: Path,
    samples: int | None = None,
    scheduler: str | None = None,
    workers: int = 2,
    resume: bool = False,
    chunk: int | None = None,
    flush_s: float = 2.0,
    progress: bool = True,
    batch: bool = True,
    all_figures: bool = False,
    max_rows: int | None = MAX_ROWS,
) -> dict:
    """Run (or resume) a sweep into out; returns summary.json's content.

    chunk None: auto_chunk of the samples to run over the cluster's worker threads; all_figures:
    also a figure of every metric against the parameters (report.plot's every_metric);
    max_rows: the largest design a new sweep may have (samples x grid points), None: any.
    Every refusal (SweepError) comes before --out is written: a new sweep writes its folder
    only once its design is checked and its cluster (or --scheduler) is connected.
    """
    from .report import write_report

    check_flush_s(flush_s)
    claim = None
    try:
        if resume:
            _saved_design(out, "--resume")  # a folder that holds no sweep gets no claim file
            claim = Claim(out, new=False)  # before its rows are read: no one else adds any
            sweep, plan = plan_sweep(sweep_file, out, samples, resume=True)
        else:
            sweep, plan = plan_sweep(sweep_file, out, samples, resume=False, max_rows=max_rows)
        done = {r["index"] for r in read_rows(out)} if resume else set()
        todo = [s for s in plan if s["index"] not in done]
        client, cluster = _client(scheduler, workers) if todo else (None, None)
        try:
            if not resume:
                claim = Claim(out, new=True)
                write_plan(out, sweep, plan)
            # parts a kill -9 left as temporaries are not results
            for tmp in (out / RESULTS).glob(".part-*.tmp") if (out / RESULTS).exists() else []:
                tmp.unlink()
            base_text = (out / "base.yaml").read_text(encoding="utf-8")
            tasks = tasks_of(sweep.text, base_text, sweep.base.nodes, todo, sweep.duration)
            meter = Progress(len(plan), len(done)) if progress else None
            start = time.monotonic()
            if tasks:
                parent = None if scheduler else os.getpid()
                _run_tasks(client, parent, tasks, out, done, chunk, workers, batch, flush_s, meter)
        finally:
            if client is not None:
                client.close()
            if cluster is not None:
                cluster.close()
        if meter is not None:
            meter.close()
        rows = read_rows(out)
        return write_report(sweep, out, plan, rows, wall_s=time.monotonic() - start, every_metric=all_figures)
    finally:
        if claim is not None:
            claim.release()


def _client(scheduler: str | None, workers: int):
    """(client, the LocalCluster or None): a running scheduler's, else an embedded LocalCluster.

    The Dask dashboard's address is printed on stderr (a free port for the embedded
    cluster): the tasks, workers and memory live, in a browser, where bokeh is installed."""
    if scheduler:
        client, cluster = connect(scheduler), None
        _quiet_reconnects()
    else:
        from distributed import Client, LocalCluster

        cluster = LocalCluster(
            n_workers=workers,
            threads_per_worker=1,
            processes=True,
            dashboard_address=":0",
            silence_logs=40,
            memory_limit=0,
        )
        client = Client(cluster)
    import importlib.util

    # distributed serves the dashboard's pages only with bokeh, which is not pinned here
    needs = "" if importlib.util.find_spec("bokeh") else " (its pages need bokeh: pip install bokeh)"
    print(f"ship-sim sweep: Dask dashboard {client.dashboard_link}{needs}", file=sys.stderr, flush=True)
    return client, cluster


class _ConnectionTracebacks:
    """A logging filter: the Dask client's tracebacks of failed connections to a scheduler that is
    gone (it retries for distributed.comm.timeouts.connect); the sweep says it in one line instead."""

    def filter(self, record) -> bool:
        import distributed.comm.core

        error = record.exc_info[1] if record.exc_info else None
        while error is not None:  # the connection error is often the context of what is raised
            if isinstance(error, (OSError, distributed.comm.core.CommClosedError)):
                return False
            error = error.__cause__ or error.__context__
        return "Failed to reconnect to scheduler" not in record.getMessage()


def _quiet_reconnects() -> None:
    import logging

    client_log = logging.getLogger("distributed.client")
    if not any(isinstance(f, _ConnectionTracebacks) for f in client_log.filters):
        client_log.addFilter(_ConnectionTracebacks())


def _run_tasks(client, parent, tasks, out, done, chunk, workers, batch, flush_s, meter) -> None:
    """Submit the tasks in chunks, write their rows as they come: at least every flush_s, one row
    per sample (a chunk Dask ran twice, after a lost worker, gives its rows once)."""
    from distributed import as_completed

    if chunk is None:
        chunk = auto_chunk(len(tasks), sum(client.nthreads().values()) or workers)
    chunks = [tasks[i : i + chunk] for i in range(0, len(tasks), chunk)]
    import logging

    from distributed.client import FutureCancelledError
    from distributed.comm.core import CommClosedError

    futures = [client.submit(run_tasks, c, parent, batch, pure=False) for c in chunks]
    written = set(done)
    buffer: list[dict] = []
    last_flush = time.monotonic()
    try:
        for future in as_completed(futures):
            rows = future.result()
            future.release()
            rows = [r for r in rows if r["index"] not in written]
            written |= {r["index"] for r in rows}
            buffer += rows
            if meter is not None:
                meter.update(len(rows), sum(bool(r["diverged"]) for r in rows))
            if time.monotonic() - last_flush >= flush_s:
                if buffer:
                    write_part(out, buffer)
                buffer, last_flush = [], time.monotonic()
    except (FutureCancelledError, CommClosedError) as exc:
        # a lost scheduler cancels every future ("scheduler-connection-lost"), or breaks the gather
        # of one's result; a lost worker does neither (Dask runs its tasks elsewhere)
        if buffer:
            write_part(out, buffer)  # nothing gathered is lost
        # the client's own reconnect and close log tracebacks (OSError, CancelledError) until it
        # gives up: the one line below says what happened and what to do
        logging.getLogger("distributed.client").setLevel(logging.CRITICAL)
        raise SchedulerLostError(
            f"lost the Dask scheduler with {len(written)} of {len(done) + len(tasks)} samples done"
            f" ({type(exc).__name__}); the rows so far are in {out / RESULTS}: start a "
            f"scheduler and workers again, then: ship-sim sweep {out} --resume --scheduler ADDRESS"
        ) from None
    if buffer:
        write_part(out, buffer)


# ---- replay: one sample over DDS ----------------------------------------------------------


def replay(out: Path, index: int, tolerance: float = 1e-9, wall_timeout: float = 1200.0) -> dict:
    """Sample `index` as a scenario file, run over the DDS graph with a bag; its metrics against its row."""
    import math

    from ship_analysis.analysis import metrics, read_bag
    from ship_bringup.runner import run
    from ship_bringup.scenario import load_scenario

    from .design import write_sample_scenario
    from .engine import flat_metrics

    saved = _saved_design(out, f"--replay {index}")
    plan = {s["index"]: s for s in saved["design"]}
    if index not in plan:
        raise SweepError(f"--replay {index}: no such sample in {out} (0-{len(plan) - 1})")
    rows = {r["index"]: r for r in read_rows(out)}
    if index not in rows:
        raise SweepError(
            f"--replay {index}: sample {index} has no row yet in {out}/{RESULTS} (--resume first)"
        )
    row = rows[index]
    base = _saved_base(out)
    folder = out / "replay" / f"sample-{index}"
    if folder.exists():
        shutil.rmtree(folder)
    scenario_path = write_sample_scenario(base, plan[index], saved["duration"], folder / "scenario.yaml")
    scenario = load_scenario(str(scenario_path))
    result = run(scenario, folder / "run", wall_timeout=wall_timeout)
    if not result.ok and row["status"] == "ok":
        raise SweepError(f"--replay {index}: the run failed: {'; '.join(result.failures.values())}")
    graph = flat_metrics(metrics(read_bag(folder / "run" / "bag")))
    compared = {}
    worst = 0.0
    for key, value in row.items():
        if not key.startswith("metric."):
            continue
        name = key[len("metric.") :]
        other = graph.get(name)
        if value is None or (isinstance(value, float) and math.isnan(value)):
            same = other is None or math.isnan(other)
            diff = 0.0 if same else math.inf
        elif other is None:
            diff = math.inf
        else:
            diff = abs(other - value)
        compared[name] = {"sweep": value, "graph": other, "abs_diff": diff}
        worst = max(worst, diff)
    missing = sorted(set(graph) - {k[len("metric.") :] for k in row if k.startswith("metric.")})
    report = {
        "sample": index,
        "scenario": str(scenario_path),
        "bag": str(folder / "run" / "bag"),
        "run_ok": result.ok,
        "wall_s": result.wall_time,
        "max_abs_diff": worst,
        "tolerance": tolerance,
        "match": worst <= tolerance and not missing,
        "metrics_only_in_graph": missing,
        "metrics": compared,
    }
    (folder / "comparison.json").write_text(json.dumps(report, indent=2) + "\n")
    return report


# ---- ship-sim sweep ------------------------------------------------------------------------


def add_parser(sub) -> None:
    """The `sweep` subcommand of ship-sim."""
    p = sub.add_parser(
        "sweep",
        help="run a sweep file's samples in-process on Dask (or --replay one over DDS)",
        description="ship-sim sweep SWEEP.yaml --out DIR [--samples N] [--scheduler ADDRESS] [--workers K]; "
        "ship-sim sweep DIR --resume; ship-sim sweep DIR --replay K",
    )
    p.add_argument("target", type=Path, help="a sweep file, or the output folder of one (--resume, --replay)")
    p.add_argument("--out", type=Path, help="output folder, new or empty (with --resume: the sweep's)")
    p.add_argument("--samples", type=int, help="draws of the random parameters (default: the file's)")
    p.add_argument(
        "--scheduler", help="a running Dask scheduler, e.g. tcp://host:8786 (default: a LocalCluster)"
    )
    p.add_argument("--workers", type=int, default=os.cpu_count() or 1, help="LocalCluster worker processes")
    p.add_argument(
        "--chunk",
        type=int,
        help=f"samples per Dask task (default: two tasks per worker, at most {MAX_CHUNK} samples)",
    )
    p.add_argument(
        "--batch",
        action=argparse.BooleanOptionalAction,
        default=True,
        help="step the samples of a chunk together, N ships on a batch axis, each bit for bit its "
        "single run (default); --no-batch: one after another",
    )
    p.add_argument("--resume", action="store_true", help="compute only the samples without a row in DIR")
    p.add_argument(
        "--all-figures",
        action="store_true",
        help="also figures/metric-NAME.png, every metric against every parameter (about 8 s more)",
    )
    p.add_argument(
        "--flush-s", type=float, default=2.0, help="write finished rows at least this often, s (default 2)"
    )
    p.add_argument(
        "--max-rows",
        type=int,
        default=MAX_ROWS,
        help=f"refuse a sweep of more rows (samples x grid points) than this (default {MAX_ROWS:,}): its "
        "design is held in memory and written to design.json before the first sample",
    )
    p.add_argument("--replay", type=int, metavar="K", help="run sample K over the DDS graph and compare")
    p.add_argument("--no-progress", action="store_true", help="no progress lines on stderr")


def main(args) -> int:
    """Exit 0 done (replay: metrics match), 1 a replay that does not match or a failed run, 2 a bad sweep."""
    try:
        if args.replay is not None:
            out = args.out or args.target
            report = replay(out, args.replay)
            print(
                f"ship-sim sweep: replay of sample {args.replay} over DDS: max |metric difference| "
                f"{report['max_abs_diff']:.3g} over {len(report['metrics'])} metrics "
                f"({'match' if report['match'] else 'MISMATCH'} within {report['tolerance']:g}); "
                f"{report['bag']}, {Path(report['bag']).parent.parent / 'comparison.json'}"
            )
            return 0 if report["match"] else 1
        if args.target.is_dir():
            if not args.resume:
                raise SweepError(f"{args.target} is a folder: give a sweep file, or --resume or --replay K")
            sweep_file, out = None, args.out or args.target
        else:
            if args.out is None:
                raise SweepError("--out DIR is needed")
            sweep_file, out = args.target, args.out
        if args.workers < 1 or (args.chunk is not None and args.chunk < 1):
            raise SweepError("--workers and --chunk must be >= 1")
        summary = run_sweep(
            sweep_file,
            out,
            args.samples,
            args.scheduler,
            args.workers,
            args.resume,
            args.chunk,
            flush_s=args.flush_s,
            progress=not args.no_progress,
            batch=args.batch,
            all_figures=args.all_figures,
            max_rows=args.max_rows,
        )
    except SweepError as exc:
        print(f"ship-sim sweep: {exc}", file=sys.stderr)
        return 2
    except SchedulerLostError as exc:
        print(f"ship-sim sweep: --scheduler {args.scheduler}: {exc}", file=sys.stderr)
        return 1
    fraction = summary["pass_fraction"]
    print(
        f"ship-sim sweep: {summary['rows']}/{summary['samples']} samples in {out}: {summary['ok']} ok, "
        f"{summary['diverged']} diverged, {summary['error']} failed; "
        f"pass {fraction:.1%}"
        + (
            f" ({summary['pass']['metric']} <= {summary['pass']['max']:g})"
            if summary["pass"]["metric"]
            else ""
        )
        + f"; {summary['wall_s']:.1f} s wall"
    )
    print(f"ship-sim sweep: {out / 'summary.json'}, figures in {out / 'figures'}")
    return 0 if summary["complete"] else 1
