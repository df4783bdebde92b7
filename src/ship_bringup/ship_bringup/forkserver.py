"""Start node processes by forking one that has already imported them (the runner's fork server).

A node process spends about 0.7 s of CPU before it builds its node: Python, numpy, numba
(0.37 s alone), rclpy, scipy.linalg (numba's BLAS check), the kernels loaded from their
cache.  Four of them on two cores put the first /clock 2.5 s after `ship-sim run`.  The
fork server pays the imports once, while the runner checks the scenario, and then forks
each node process from itself: the child starts with every module imported, numba's target
and the messages' type support ready (preload), loads its own kernels from their cache and
builds its node (docs/performance.md, "The graph's speed").

The server is a process of its own, started clean (no rclpy context, no DDS participant,
no Python thread: forking is safe; numpy's and scipy's OpenBLAS start idle worker threads,
which a fork leaves behind, as multiprocessing's fork does).  Each node process is forked
twice (server -> intermediate -> node) so that it becomes a child of the runner, which
declared itself a child subreaper: the runner waits for it, reads its exit code and
signals it as it would a process it started itself (`ForkedProcess` has the part of
subprocess.Popen the runner uses).  In its own session, with its log file as stdout and
stderr, the node then sets PR_SET_PDEATHSIG to SIGTERM, as the runner's other children do
(processes._die_with_parent).

  python -m ship_bringup.forkserver RUNNER_PID     (started by ForkServer)
Requests on stdin, one JSON line each: {"name": ..., "module": ..., "args": [...], "log": path};
answers on stdout: {"pid": N} or {"error": text}.  EOF on stdin ends the server.
"""

from __future__ import annotations

import contextlib
import ctypes
import json
import os
import select
import signal
import subprocess
import sys
import time
from pathlib import Path

from .processes import CONTAINER_MODULE, NODE_MODULES, PR_SET_PDEATHSIG, SIGTERM, prctl

# What the server imports before it forks: every packaged node, and the container.
PRELOADED = (*NODE_MODULES.values(), CONTAINER_MODULE)
PR_SET_CHILD_SUBREAPER = 36  # Linux prctl(2)
PR_SET_NAME = 15
READY = "ready"
READY_TIMEOUT_S = 120.0  # the preload: imports only, about 1 s here; generous for a loaded machine
SPAWN_TIMEOUT_S = 10.0
REPARENT_TIMEOUT_S = 5.0


class ForkServerError(RuntimeError):
    """The fork server did not start, or did not fork a node."""


class ForkedProcess:
    """A node process forked by the server and reparented to this process: Popen's poll, wait,
    send_signal, kill, pid and returncode (what NodeProcess and the tests call)."""

    def __init__(self, pid: int, args: list[str]) -> None:
        self.pid = pid
        self.args = args
        self.returncode: int | None = None
        self._pidfd = os.pidfd_open(pid)

    def poll(self) -> int | None:
        if self.returncode is None:
            try:
                pid, status = os.waitpid(self.pid, os.WNOHANG)
            except ChildProcessError:  # reaped elsewhere: its code is lost
                pid, status = self.pid, 255 << 8
            if pid:
                self.returncode = os.waitstatus_to_exitcode(status)
                os.close(self._pidfd)
        return self.returncode

    def wait(self, timeout: float | None = None) -> int:
        deadline = None if timeout is None else time.monotonic() + timeout
        while self.poll() is None:
            left = None if deadline is None else deadline - time.monotonic()
            if left is not None and left <= 0:
                raise subprocess.TimeoutExpired(self.args, timeout)
            # the pidfd is readable once the process has exited (pidfd_open(2))
            select.select([self._pidfd], [], [], 1.0 if left is None else min(left, 1.0))
        return self.returncode

    def send_signal(self, sig: int) -> None:
        if self.poll() is None:
            os.kill(self.pid, sig)

    def kill(self) -> None:
        self.send_signal(signal.SIGKILL)


class ForkServer:
    """The runner's side: start the server (it preloads while the runner goes on), fork nodes, close."""

    def __init__(self, domain_id: int) -> None:
        """The server of a run on domain_id: its nodes' environment is processes.ros_environment's."""
        import tempfile

        from .processes import _die_with_parent, ros_environment

        self.domain_id = domain_id

        if prctl(PR_SET_CHILD_SUBREAPER, 1) != 0:
            raise ForkServerError("prctl(PR_SET_CHILD_SUBREAPER) failed: the runner cannot adopt its nodes")
        # its output (only a preload's traceback, if that fails): quoted in ForkServerError
        handle, name = tempfile.mkstemp(prefix="ship_sim_forkserver-", suffix=".log")
        os.close(handle)
        self.log_path = Path(name)
        with open(self.log_path, "w") as log:
            self._popen = subprocess.Popen(
                [sys.executable, "-m", __name__, str(os.getpid())],
                stdin=subprocess.PIPE,
                stdout=subprocess.PIPE,
                stderr=log,
                env=ros_environment(domain_id),
                start_new_session=True,
                preexec_fn=_die_with_parent(os.getpid()),
            )
        self._ready = False

    def _answer(self, timeout: float) -> str:
        """One line from the server, within timeout; ForkServerError if it exited or said nothing."""
        stdout = self._popen.stdout
        ready, _, _ = select.select([stdout], [], [], timeout)
        line = stdout.readline().decode() if ready else ""
        if not line:
            log = self.log_path.read_text(errors="replace")[-2000:] if self.log_path.exists() else ""
            state = f"exited with code {self._popen.poll()}" if self._popen.poll() is not None else "silent"
            raise ForkServerError(f"the fork server {state} after {timeout:g} s:\n{log}")
        return line.strip()

    @staticmethod
    def preloaded(module: str) -> bool:
        return module in PRELOADED

    def spawn(self, name: str, module: str, args: list[str], log_path: Path) -> ForkedProcess:
        """Fork a process named name that runs module's main() with sys.argv [module, *args],
        output to log_path."""
        if self._popen.stdout.closed:
            raise ForkServerError("the fork server is closed")
        if not self._ready:
            if (line := self._answer(READY_TIMEOUT_S)) != READY:
                raise ForkServerError(f"the fork server said {line!r} instead of {READY!r}")
            self._ready = True
        request = {"name": name, "module": module, "args": args, "log": str(log_path)}
        self._popen.stdin.write((json.dumps(request) + "\n").encode())
        self._popen.stdin.flush()
        answer = json.loads(self._answer(SPAWN_TIMEOUT_S))
        if "error" in answer:
            raise ForkServerError(f"the fork server could not start {module}: {answer['error']}")
        return ForkedProcess(answer["pid"], [module, *args])

    def close(self, timeout: float = 5.0) -> None:
        """End the server: EOF on its stdin once it is ready (SIGKILL if it does not go within
        timeout); SIGKILL at once while it is still preloading (nothing of it to keep)."""
        if self._popen.stdout.closed:
            return
        if not self._ready:
            self._popen.kill()
        with contextlib.suppress(OSError):
            self._popen.stdin.close()
        try:
            self._popen.wait(timeout)
        except subprocess.TimeoutExpired:
            self._popen.kill()
            self._popen.wait(timeout)
        self._popen.stdout.close()
        self.log_path.unlink(missing_ok=True)

    def __enter__(self) -> ForkServer:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def fork_server_wanted() -> bool:
    """SHIP_SIM_FORKSERVER=0 starts every node process afresh (python -m ...), as before."""
    return os.environ.get("SHIP_SIM_FORKSERVER", "1") != "0"


def preload() -> None:
    """Import every node; then do once what each node process would do before its first
    kernel and its first publisher.

    - numba fills its CPU target's registries before a process's first kernel
      (ship_plant.jit.prepare_numba): 0.25-0.35 s of CPU in each of the plant, controller
      and disturbance node, 0.13-0.20 s once here.
    - rclpy loads a message type's C type support on its first publisher or subscription
      (rosidl_generator_py, lark, one shared library per package): 0.03-0.05 s a node.
    The kernels themselves each node loads from their cache after the fork, only its own and
    in parallel with the others (measured: loading all of them here, 0.35 s, made the start
    slower by 0.1-0.5 s).
    """
    import importlib

    for module in PRELOADED:
        importlib.import_module(module)
    from ship_plant.jit import prepare_numba

    prepare_numba()  # imports numba.np.arraymath and with it scipy.linalg (numba's LAPACK)
    for name, module in list(sys.modules.items()):
        if name.endswith(".msg") or name.endswith(".srv"):  # the interfaces the nodes imported
            for value in vars(module).values():
                if isinstance(value, type) and hasattr(value, "__import_type_support__"):
                    value.__import_type_support__()


def _become_node(request: dict, runner_pid: int) -> None:
    """In the forked node process: detach, wait to be the runner's child, run the node's main()."""
    os.setsid()  # a terminal's Ctrl-C reaches the runner only, as for its other children
    deadline = time.monotonic() + REPARENT_TIMEOUT_S
    while os.getppid() != runner_pid:  # the intermediate exits at once; the kernel reparents us
        if time.monotonic() > deadline:
            os._exit(70)
        time.sleep(0.0005)
    prctl(PR_SET_PDEATHSIG, SIGTERM)
    if os.getppid() != runner_pid:  # the runner died between the check and the prctl
        os._exit(70)
    # What ps, htop and pgrep -f show: the command line the node would have had started
    # afresh (python -m MODULE --ros-args ...), not the server's; people find and kill nodes
    # by it.  setproctitle rewrites the argv area (and sets comm, so comm is set after it):
    # top and ps -o comm show the node's name.
    import setproctitle

    setproctitle.setproctitle(" ".join([sys.executable, "-m", request["module"], *request["args"]]))
    name = ctypes.create_string_buffer(request["name"].encode()[:15])
    prctl(PR_SET_NAME, ctypes.addressof(name))
    log = os.open(request["log"], os.O_WRONLY | os.O_CREAT | os.O_APPEND, 0o644)
    null = os.open(os.devnull, os.O_RDONLY)
    os.dup2(null, 0)
    os.dup2(log, 1)
    os.dup2(log, 2)
    os.close(log)
    os.close(null)
    for signum in (signal.SIGINT, signal.SIGTERM, signal.SIGHUP, signal.SIGPIPE, signal.SIGCHLD):
        signal.signal(signum, signal.SIG_DFL)
    import importlib

    sys.argv = [request["module"], *request["args"]]
    code = 0
    try:
        importlib.import_module(request["module"]).main()
    except SystemExit as exc:
        code = exc.code if isinstance(exc.code, int) else (0 if exc.code is None else 1)
    except BaseException:
        import traceback

        traceback.print_exc()
        code = 1
    with contextlib.suppress(Exception):
        sys.stdout.flush()
        sys.stderr.flush()
    os._exit(code)


def _fork_node(request: dict, runner_pid: int) -> int:
    """Fork the node through an intermediate that exits at once (the node is orphaned, so
    reparented to the runner, the subreaper); the node's pid."""
    read_end, write_end = os.pipe()
    intermediate = os.fork()
    if intermediate == 0:
        try:
            os.close(read_end)
            node = os.fork()
            if node == 0:
                os.close(write_end)
                _become_node(request, runner_pid)
            os.write(write_end, str(node).encode())
        finally:
            os._exit(0)
    os.close(write_end)
    os.waitpid(intermediate, 0)
    with os.fdopen(read_end, "rb") as pipe:
        text = pipe.read().decode()
    if not text:
        raise OSError("the intermediate process did not fork the node")
    return int(text)


def main() -> None:
    runner_pid = int(sys.argv[1])
    out = sys.stdout
    try:
        preload()
    except BaseException as exc:
        import traceback

        traceback.print_exc()
        print(json.dumps({"error": f"{type(exc).__name__}: {exc}"}), file=out, flush=True)
        os._exit(1)
    print(READY, file=out, flush=True)
    for line in sys.stdin:
        request = json.loads(line)
        try:
            answer = {"pid": _fork_node(request, runner_pid)}
        except OSError as exc:
            answer = {"error": f"{type(exc).__name__}: {exc}"}
        print(json.dumps(answer), file=out, flush=True)
    os._exit(0)


if __name__ == "__main__":
    main()
