"""The watchdog of a node process's teardown, and the process's exit without the interpreter's."""

from __future__ import annotations

import contextlib
import faulthandler
import os
import sys
import threading
import time

# The grace of a teardown step beyond its own bound (drain_limit_s, ACK_TIMEOUT_S,
# executor.shutdown's 1 s); a step without a bound of its own gets it alone.  Measured (a
# disturbance node, 2 cores at load 8): executor.shutdown 0.2 ms, destroy_node 3-5 ms,
# rclpy.try_shutdown 0.2 ms.
TEARDOWN_GRACE_S = 2.0
# For tests (tests/test_teardown.py): SHIP_SIM_TEARDOWN_STALL=STEP makes that teardown step of
# run_node block for an hour before it runs; STEP:gil blocks in C holding the GIL, as a
# native hang does (EventsExecutor spins at 100 % CPU holding it).
TEARDOWN_STALL_ENV = "SHIP_SIM_TEARDOWN_STALL"


class Teardown:
    """The watchdog of a node process's teardown: each step has a limit; one that overruns ends it.

    A step overrunning its limit (its own bound limit_s + TEARDOWN_GRACE_S) is logged
    (`teardown step 'NAME' overran ...`) and the process exits with the code given for the
    step, without waiting for the step to return.  Three watchers, so that a step hung in C
    while holding the GIL still ends in bounded time:
    - a Python thread, at the deadline: logs the step by name, flushes, os._exit(code);
    - faulthandler (a C thread), 0.5 s later: dumps every thread's Python stack to stderr,
      which names the step (its line in run_node) and where it hangs;
    - a POSIX timer (timer_create, SIGEV_THREAD: glibc calls _exit(code) in a thread of its
      own), 1 s after the deadline: the exit, with the code, without the GIL.
    """

    def __init__(self, name: str) -> None:
        self.name = name
        self._changed = threading.Condition()
        self._step: tuple[str, float, float, int] | None = None  # (name, limit, deadline, code)
        self._stall = os.environ.get(TEARDOWN_STALL_ENV, "")
        self._thread: threading.Thread | None = None

    @contextlib.contextmanager
    def step(self, step: str, limit_s: float, code: int):
        limit = limit_s + TEARDOWN_GRACE_S
        if self._thread is None:
            self._thread = threading.Thread(target=self._watch, name="teardown-watchdog", daemon=True)
            self._thread.start()
        with self._changed:
            self._step = (step, limit, time.monotonic() + limit, code)
            self._changed.notify()
        faulthandler.dump_traceback_later(limit + 0.5, exit=False)
        native = _NativeExitTimer.start(code, limit + 1.0)
        try:
            if self._stall.split(":")[0] == step:
                _stall(hold_gil=self._stall.endswith(":gil"))
            yield
        finally:
            if native is not None:
                native.cancel()
            faulthandler.cancel_dump_traceback_later()
            with self._changed:
                self._step = None
                self._changed.notify()

    def _watch(self) -> None:
        with self._changed:
            while True:
                if self._step is None:
                    self._changed.wait()
                    continue
                step, limit, deadline, code = self._step
                remaining = deadline - time.monotonic()
                if remaining <= 0:
                    break
                self._changed.wait(remaining)
        _write_stderr(
            f"[FATAL] [{time.time():.9f}] [{self.name}]: teardown step '{step}' overran its limit of "
            f"{limit:g} s: exiting with code {code} without it\n"
        )
        _flush_streams(timeout_s=0.5)
        os._exit(code)


def _write_stderr(text: str) -> None:
    with contextlib.suppress(OSError):
        os.write(2, text.encode(errors="replace"))


def _flush_streams(timeout_s: float) -> None:
    """Flush stdout and stderr in a thread of their own, waited for at most timeout_s (a stream's
    lock may be held by the hung thread)."""

    def flush() -> None:
        for stream in (sys.stdout, sys.stderr):
            with contextlib.suppress(Exception):
                stream.flush()

    flusher = threading.Thread(target=flush, daemon=True)
    flusher.start()
    flusher.join(timeout_s)


def _stall(hold_gil: bool) -> None:
    """The test hook of TEARDOWN_STALL_ENV: block for an hour, in C with the GIL held if hold_gil."""
    if hold_gil:
        import ctypes

        ctypes.PyDLL(None).sleep(3600)  # PyDLL: the GIL stays held during the call
    else:
        time.sleep(3600)


class _NativeExitTimer:
    """A POSIX timer that calls _exit(code) in a thread glibc starts (SIGEV_THREAD): no GIL needed.

    Linux with glibc only; start() returns None elsewhere (the Python and faulthandler
    watchers remain).
    """

    SIGEV_THREAD = 2
    CLOCK_MONOTONIC = 1

    def __init__(self, libc, timer_id) -> None:
        self._libc, self._timer_id = libc, timer_id

    @classmethod
    def start(cls, code: int, after_s: float) -> _NativeExitTimer | None:
        """_exit(code) after_s from now, unless cancelled."""
        import ctypes

        class SigEvent(ctypes.Structure):  # struct sigevent of glibc (64 bytes)
            _fields_ = [
                ("sigev_value", ctypes.c_void_p),  # union sigval: the argument of the function
                ("sigev_signo", ctypes.c_int),
                ("sigev_notify", ctypes.c_int),
                ("sigev_notify_function", ctypes.c_void_p),
                ("sigev_notify_attributes", ctypes.c_void_p),
                ("_pad", ctypes.c_int * 8),
            ]

        class Timespec(ctypes.Structure):
            _fields_ = [("tv_sec", ctypes.c_long), ("tv_nsec", ctypes.c_long)]

        class Itimerspec(ctypes.Structure):
            _fields_ = [("it_interval", Timespec), ("it_value", Timespec)]

        if not sys.platform.startswith("linux") or ctypes.sizeof(SigEvent) != 64:
            return None
        try:
            libc = ctypes.CDLL(None, use_errno=True)
            event = SigEvent(
                sigev_value=code or None,
                sigev_notify=cls.SIGEV_THREAD,
                sigev_notify_function=ctypes.cast(libc._exit, ctypes.c_void_p).value,
            )
            timer_id = ctypes.c_void_p()
            if libc.timer_create(cls.CLOCK_MONOTONIC, ctypes.byref(event), ctypes.byref(timer_id)) != 0:
                return None
            sec, frac = divmod(max(after_s, 1e-3), 1.0)
            spec = Itimerspec(it_value=Timespec(int(sec), int(frac * 1e9)))
            if libc.timer_settime(timer_id, 0, ctypes.byref(spec), None) != 0:
                libc.timer_delete(timer_id)
                return None
        except (AttributeError, OSError):
            return None
        return cls(libc, timer_id)

    def cancel(self) -> None:
        self._libc.timer_delete(self._timer_id)


def exit_now(code: int) -> None:
    """End the process once a node shut down in order: flushed, without the interpreter's teardown.

    Measured: tearing down the modules of a node process (sympy's caches, numba's and
    LLVM's finalisers) takes 0.3-1.7 s after everything the node owns is closed; nothing of
    the run is left to it (the bag is closed, every publisher acknowledged, rclpy shut down).
    """
    import logging

    logging.shutdown()
    for stream in (sys.stdout, sys.stderr):
        with contextlib.suppress(Exception):
            stream.flush()
    os._exit(code)
