"""ship-sim: run scenarios over DDS, analyse and compare their bags.

  ship-sim run SCENARIO [--duration S] [--out DIR] [--realtime] [--domain-id N] [--no-analyze]
                        [--compose [NODES]] [--node NODE=FILE.py | --node NODE=-m MODULE ...]
                        [--remote ROLE ...] [--discovery localhost|subnet|peers:HOST[,HOST...]]
  ship-sim node ROLE SCENARIO [--domain-id N] [--discovery ...] [--out DIR]   (one role, for a run elsewhere)
  ship-sim analyze BAG [--out DIR]
  ship-sim compare BAG [BAG ...] --out DIR [--labels A B ...]
  ship-sim recover BAG [--keep-original]
  ship-sim list
  ship-sim sweep SWEEP.yaml --out DIR [--samples N] [--scheduler ADDRESS] [--workers K]
                 [--chunk C] [--no-batch] [--all-figures] [--flush-s S] [--max-rows N]
  ship-sim sweep DIR --resume | --replay K
SCENARIO is a params file or the name of a packaged one (ship-sim list).

Exit codes of run: 0 the plant reached its duration; 1 a node failed, the plant stopped
early or the analysis failed; 2 a bad option or scenario (nothing started, nothing
written); 128 + N stopped by signal N (SIGINT 130, SIGTERM 143, SIGHUP 129).
"""

from __future__ import annotations

import argparse
import atexit
import os
import signal
import sys
import threading
from pathlib import Path

from .plan import default_out_dir
from .scenario import ScenarioError, load_scenario, packaged_scenarios


class _Stopped(BaseException):
    """SIGTERM or SIGHUP outside a run's own handling (the runner stops its nodes itself)."""

    def __init__(self, signum: int) -> None:
        super().__init__(signal.Signals(signum).name)
        self.signum = signum


def _raise_stopped(signum, _frame) -> None:
    raise _Stopped(signum)


# What a stop now would leave undone, for its one line (set around the analysis).
_SKIPPING: list[str] = []


def main(argv: list[str] | None = None) -> int:
    """ship-sim's entry point; a signal outside a run's own handling (imports, analysis) is one
    line saying what it skipped, and exit 128 + N."""
    previous = {signum: signal.signal(signum, _raise_stopped) for signum in (signal.SIGTERM, signal.SIGHUP)}
    try:
        return _main(argv)
    except (KeyboardInterrupt, _Stopped) as exc:
        signum = exc.signum if isinstance(exc, _Stopped) else signal.SIGINT
        skipped = f": {_SKIPPING[-1]}" if _SKIPPING else ""
        print(
            f"ship-sim: interrupted ({signal.Signals(signum).name}) outside a run's nodes{skipped}; "
            "a bag, if any, is closed",
            file=sys.stderr,
        )
        return 128 + signum
    finally:  # main() called in a process of the caller's (a test): its handlers as they were
        for signum, handler in previous.items():
            signal.signal(signum, handler)


def console_main() -> None:
    """The ship-sim command (setup.py's entry point): main()'s exit code, without the
    interpreter's own teardown (ship_graph.teardown.exit_now, as every node ends): after a
    run it took 0.3-0.7 s here (numba's, LLVM's and Fast DDS's finalisers), with every node
    already ended and the bag closed.  What a normal exit would still do is done first:
    threads that are not daemons are joined, atexit's handlers run (a sweep's Dask cluster
    closes in one)."""
    from ship_graph.teardown import exit_now

    code = main()
    for thread in threading.enumerate():
        if thread is not threading.current_thread() and not thread.daemon:
            thread.join()
    atexit._run_exitfuncs()
    exit_now(code)


class _VersionAction(argparse.Action):
    """--version: the versions are looked up when asked for (importlib.metadata: 0.03-0.06 s of
    every start otherwise)."""

    def __init__(self, option_strings, dest=argparse.SUPPRESS, default=argparse.SUPPRESS, help=None):
        super().__init__(option_strings, dest=dest, default=default, nargs=0, help=help)

    def __call__(self, parser, namespace, values, option_string=None) -> None:
        print(f"ship-sim {_version()}")  # on stdout, as argparse's own "version" action
        parser.exit()


def _main(argv: list[str] | None) -> int:
    parser = argparse.ArgumentParser(prog="ship-sim", description="ship SIL simulation over ROS 2")
    parser.add_argument("--version", action=_VersionAction, help="show the versions and exit")
    sub = parser.add_subparsers(dest="command", required=True)
    run_p = sub.add_parser("run", help="run a scenario (a file, or a packaged scenario's name)")
    run_p.add_argument("scenario")
    run_p.add_argument("--duration", type=float, help="simulated seconds (default: the scenario's)")
    run_p.add_argument(
        "--out", type=Path, help="output folder, new or empty (default: runs/<scenario>-<time>)"
    )
    run_p.add_argument("--realtime", action="store_true", help="step on the wall clock instead of lockstep")
    run_p.add_argument(
        "--domain-id",
        type=int,
        help="ROS_DOMAIN_ID, 0-232 (default: the shell's ROS_DOMAIN_ID if set, else a free one in 1-101; "
        "above 101 warns)",
    )
    run_p.add_argument("--wall-timeout", type=float, default=600.0, help="abort after this many wall seconds")
    run_p.add_argument("--no-analyze", action="store_true", help="skip figures and metrics")
    run_p.add_argument(
        "--node",
        action="append",
        default=[],
        metavar="NODE=PROGRAM",
        help="run a Python file (NODE=path.py) or module (NODE=-m module) of yours as one of the "
        "scenario's nodes but the plant, e.g. controller=my_controller.py; repeatable. It gets the same "
        "namespace (--ros-args -r __ns:=/ship), domain and the scenario file as --params-file; its "
        "section is not checked (the other nodes' are). Its rclpy node, named as the section (e.g. "
        "'controller'), gets that section's parameters",
    )
    run_p.add_argument(
        "--live",
        nargs="?",
        type=int,
        const=LIVE_PORT,
        metavar="PORT",
        help=f"watch the run live in Foxglove: the recorder serves what it records (/tf, markers, odometry, "
        f"wrenches, analysis) over Foxglove's WebSocket protocol on 127.0.0.1:PORT (default {LIVE_PORT})",
    )
    run_p.add_argument(
        "--compose",
        nargs="?",
        const="lockstep",
        metavar="NODES",
        help="run the plant, controller and disturbance node in one process on one executor, as a ROS "
        "component container does (each stays a node: same names, parameters and topics; the recorder "
        "is a process of its own); 'all' composes the recorder too, or name them: plant,controller",
    )
    run_p.add_argument(
        "--remote",
        action="append",
        default=[],
        metavar="ROLE",
        help="do not start ROLE (controller or disturbance) here: it runs on another machine "
        "(ship-sim node ROLE SCENARIO --domain-id N there); the plant waits for it startup_timeout; "
        "repeatable",
    )
    run_p.add_argument(
        "--discovery",
        metavar="localhost|subnet|peers:HOST[,HOST...]",
        help="how far the run's nodes look for each other (ROS_AUTOMATIC_DISCOVERY_RANGE, ROS_STATIC_PEERS): "
        "localhost (default: this machine), subnet (multicast on the local network), peers:HOST,... "
        "(those hosts only, by unicast, no multicast); docs/running.md, 'Several machines'",
    )
    from .remote import add_parser as add_node_parser

    add_node_parser(sub)
    analyze_p = sub.add_parser("analyze", help="figures and metrics.json of one bag")
    analyze_p.add_argument("bag", type=Path)
    analyze_p.add_argument("--out", type=Path, help="default: the bag's parent folder")
    compare_p = sub.add_parser("compare", help="overlay several runs in one set of figures")
    compare_p.add_argument("bags", type=Path, nargs="+")
    compare_p.add_argument("--out", type=Path, required=True)
    compare_p.add_argument("--labels", nargs="+", help="one label per bag (default: the run folder names)")
    sub.add_parser("list", help="the packaged scenarios")
    recover_p = sub.add_parser("recover", help="rebuild a bag left unfinished (killed, disk full)")
    recover_p.add_argument("bag", type=Path)
    recover_p.add_argument("--keep-original", action="store_true", help="keep the torn file as *.unfinished")
    words = sys.argv[1:] if argv is None else argv
    # a verb of this package's: the others' modules are not imported (0.19 s of every run's start)
    verbs = {} if words and words[0] in sub.choices else _plugin_verbs()
    for verb in verbs.values():
        verb.add_parser(sub)
    args = parser.parse_args(argv)

    if args.command == "list":
        for name, path in sorted(packaged_scenarios().items()):
            print(f"{name:32s} {path}")
        return 0
    if args.command == "run":
        return _run(args)
    if args.command == "node":
        from .remote import main as node_main

        return node_main(args)
    if args.command in verbs:
        return verbs[args.command].main(args)
    if args.command == "recover":
        return _recover(args.bag, args.keep_original)
    if args.command == "analyze":
        return _analyze(args.bag, args.out or args.bag.parent)
    labels = args.labels or [None] * len(args.bags)
    if len(labels) != len(args.bags):
        print("ship-sim compare: give one label per bag", file=sys.stderr)
        return 2
    from ship_analysis.analysis import plot_runs

    runs = []
    for bag, label in zip(args.bags, labels, strict=True):
        run = _read("compare", bag, label)
        if run is None:
            return 2
        runs.append(run)
    try:
        figures = plot_runs(runs, args.out)
    except OSError as exc:
        print(f"ship-sim compare: cannot write the figures into {args.out}: {_why(exc)}", file=sys.stderr)
        return 1
    for path in figures:
        print(path)
    return 0


def _version() -> str:
    """The installed ship_bringup's version, and the ROS distribution it runs on."""
    from importlib.metadata import PackageNotFoundError, version

    try:
        own = version("ship_bringup")
    except PackageNotFoundError:  # run from a source tree without installing
        own = "unknown (not installed)"
    return f"{own} (ROS 2 {os.environ.get('ROS_DISTRO', 'jazzy')}, rclpy {_rclpy_version()})"


def _rclpy_version() -> str:
    from importlib.metadata import PackageNotFoundError, version

    for dist in ("ros-jazzy-rclpy", "ros-rclpy", "rclpy"):
        try:
            return version(dist)
        except PackageNotFoundError:
            continue
    return "unknown"


LIVE_PORT = 8765  # Foxglove's default WebSocket port


def _live_option(port: int | None, scenario) -> dict[str, dict[str, object]]:
    """The recorder's live_port for --live PORT; RunError naming --live when it cannot be."""
    if port is None:
        return {}
    import socket

    from .runner import RunError

    if not 1 <= port <= 65535:
        raise RunError(f"--live {port}: a TCP port is 1-65535")
    if "recorder" not in scenario.nodes:
        raise RunError(f"--live: scenario {scenario.path} has no recorder, which serves the live view")
    with socket.socket() as probe:
        try:
            probe.bind(("127.0.0.1", port))
        except OSError as exc:
            raise RunError(
                f"--live {port}: 127.0.0.1:{port} cannot be served ({exc.strerror}); give another port"
            ) from None
    return {"recorder": {"live_port": port}}


VERBS_GROUP = "ship_sim.verbs"  # entry points: name = module with add_parser(subparsers) and main(args)


def _plugin_verbs() -> dict:
    """The verbs other packages add to ship-sim (ship_sweep's `sweep`), as ros2cli's are added:
    an entry point in the group names a module; this package imports none of them by name, so
    packages above it (ship_sweep needs the runner) add verbs without an import cycle."""
    from importlib.metadata import entry_points

    return {ep.name: ep.load() for ep in sorted(entry_points(group=VERBS_GROUP), key=lambda e: e.name)}


def _read(command: str, bag: Path, label: str | None = None):
    """The bag's RunData, or None after one line on stderr saying why it cannot be read."""
    from ship_analysis.analysis import read_bag

    if not bag.exists():
        print(f"ship-sim {command}: no bag {bag}", file=sys.stderr)
        return None
    try:
        return read_bag(bag, label)
    except Exception as exc:  # rosbags' own errors, OSError, a bag without odometry: one line each
        print(f"ship-sim {command}: cannot read bag {bag}: {_why(exc)}", file=sys.stderr)
        return None


def _why(exc: BaseException) -> str:
    text = exc.strerror if isinstance(exc, OSError) and exc.strerror else str(exc) or type(exc).__name__
    if isinstance(exc, OSError) and exc.filename:
        text = f"{exc.filename}: {text}"
    return " ".join(text.split())


def _run(args) -> int:
    from .discovery import DiscoveryError, parse_discovery
    from .processes import MAX_DOMAIN, MAX_SAFE_DOMAIN
    from .runner import RunError, node_program, run, scenario_argument

    try:
        try:
            discovery = parse_discovery(args.discovery) if args.discovery is not None else None
        except DiscoveryError as exc:
            raise RunError(str(exc)) from None
        scenario = load_scenario(args.scenario)
        programs: dict[str, list[str]] = {}
        for spec in args.node:
            name, program = node_program(spec)
            if name in programs:
                raise RunError(f"--node {spec}: node '{name}' given twice")
            programs[name] = program
        out = args.out or default_out_dir(scenario)
        domain_id, source = _domain_option(args.domain_id)
        live = _live_option(args.live, scenario)
        if domain_id is not None and MAX_SAFE_DOMAIN < domain_id <= MAX_DOMAIN:
            named = f"--domain-id {domain_id}" if source == "--domain-id" else f"ROS_DOMAIN_ID={domain_id}"
            print(
                f"ship-sim: warning: {named} is above {MAX_SAFE_DOMAIN}: its DDS ports "
                "may collide with Linux's ephemeral ports",
                file=sys.stderr,
            )

        def announce(held: int) -> None:
            how = {"--domain-id": "from --domain-id", "ROS_DOMAIN_ID": "the shell's ROS_DOMAIN_ID"}
            why = how.get(source, "a free one: ROS_DOMAIN_ID is not set")
            print(f"ship-sim: {scenario.name} on ROS_DOMAIN_ID {held} ({why})", flush=True)
            for role in args.remote:
                named = f" --discovery {discovery.option}" if discovery is not None else ""
                print(
                    f"ship-sim: waiting for the remote {role}: on its host run: ship-sim node {role} "
                    f"{scenario_argument(scenario)} --domain-id {held}{named}",
                    flush=True,
                )
            if live:
                layout = Path(__file__).parent / "foxglove" / "ship_sil_layout.json"
                print(
                    f"ship-sim: live view on ws://127.0.0.1:{args.live}: in Foxglove, Open connection, "
                    f"Foxglove WebSocket; layout {layout}",
                    flush=True,
                )

        result = run(
            scenario,
            out,
            args.duration,
            domain_id,
            args.realtime,
            args.wall_timeout,
            progress=sys.stderr.isatty(),
            programs=programs,
            compose=_compose_option(args.compose),
            extra_overrides=live,
            domain_source=source or "--domain-id",
            announce=announce,
            remote=tuple(args.remote),
            discovery=discovery,
        )
    except (ScenarioError, RunError) as exc:  # found before any node started, nothing written
        print(f"ship-sim: {exc}", file=sys.stderr)
        return 2
    print(f"ship-sim: {scenario.name} on ROS_DOMAIN_ID {result.domain_id}, {result.wall_time:.1f} s wall")
    if result.real_time_factor is not None:
        print(f"ship-sim: real-time factor {result.real_time_factor:.1f}")
    for name, why in result.failures.items():
        print(f"ship-sim: node '{name}' failed: {why}", file=sys.stderr)
    bag = out / "bag"
    analysis = 0
    if result.interrupted:
        if bag.exists():
            print(f"ship-sim: not analysed (interrupted): ship-sim analyze {bag}", file=sys.stderr)
    elif bag.exists() and not args.no_analyze:
        _SKIPPING.append(f"the analysis skipped (metrics.json and figures): ship-sim analyze {bag}")
        analysis = _analyze(bag, out)
        _SKIPPING.pop()
    print(f"ship-sim: logs in {out / 'logs'}")
    if result.interrupted:
        return 128 + signal.Signals[result.interrupted].value
    return 0 if result.ok and analysis == 0 else 1


def _domain_option(option: int | None) -> tuple[int | None, str | None]:
    """(the domain asked for, where from): --domain-id, else the shell's ROS_DOMAIN_ID (as
    every ROS tool honours it), else (None, None): a free one is chosen."""
    if option is not None:
        return option, "--domain-id"
    text = os.environ.get("ROS_DOMAIN_ID", "").strip()
    if not text:
        return None, None
    try:
        return int(text), "ROS_DOMAIN_ID"
    except ValueError:
        from .runner import RunError

        raise RunError(
            f"ROS_DOMAIN_ID={text!r} (the shell's): not an integer 0-232; unset it for a free domain"
        ) from None


def _compose_option(value: str | None) -> bool | str | tuple[str, ...]:
    if value is None:
        return False
    if value == "lockstep":
        return True
    if value == "all":
        return "all"
    names = tuple(n.strip() for n in value.split(",") if n.strip())
    if not names:
        from .runner import RunError

        raise RunError(f"--compose {value!r}: name the nodes (plant,controller,...), or 'all', or nothing")
    return names


def _recover(bag: Path, keep_original: bool) -> int:
    from ship_recorder.bag_recovery import BagError, recover_bag

    try:
        report = recover_bag(bag, keep_original=keep_original)
    except BagError as exc:
        print(f"ship-sim recover: {exc}", file=sys.stderr)
        return 2
    print(report.summary())
    return 0


def _analyze(bag: Path, out: Path) -> int:
    from ship_analysis.actuator_analysis import add_actuator_analysis
    from ship_analysis.analysis import metrics, plot_runs, write_metrics

    run = _read("analyze", bag)
    if run is None:
        return 2
    try:
        path = write_metrics(run, out)
        figures = plot_runs([run], out / "figures")
        figures += add_actuator_analysis(bag, path, out / "figures")  # actuated runs only
    except OSError as exc:  # a full disk, a read-only folder: the bag is only ever read
        print(
            f"ship-sim analyze: cannot write the metrics and figures into {out}: {_why(exc)}", file=sys.stderr
        )
        return 1
    if run.lost:
        gaps = ", ".join(f"{n} on {topic}" for topic, n in sorted(run.lost.items()))
        print(
            f"ship-sim analyze: warning: the bag has gaps, messages that never reached the recorder "
            f"({gaps}): the metrics and figures are computed without them",
            file=sys.stderr,
        )
    summary = metrics(run)
    for key, value in summary.items():
        if key.endswith("_error"):
            print(
                f"  {key:24s} final {value['final']:+.3e}  RMS {value['rms']:.3e}  "
                f"late max {value['late_max_abs']:.3e}  settling {value['settling_time_s']} s"
            )
        elif key.endswith("_norm"):
            name = f"|{key[: -len('_norm')]}|"
            print(f"  {name:30s} peak {value['peak']:.4g}  RMS {value['rms']:.4g}")
    print(f"ship-sim: bag {bag}")
    print(f"ship-sim: metrics {path}; {len(figures)} figures in {out / 'figures'}")
    return 0


if __name__ == "__main__":
    console_main()
