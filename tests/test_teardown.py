"""The teardown watchdog of run_node (ship_graph.teardown.Teardown), over real DDS: a node process whose
teardown step hangs still exits, in bounded time, with its own exit code, naming the step.

The hang is forced through the documented hook SHIP_SIM_TEARDOWN_STALL=STEP (the step blocks
for an hour; STEP:gil blocks in C with the GIL held, as the EventsExecutor's native hang does,
so no Python thread can run)."""

from __future__ import annotations

import signal
import time

import pytest

from ship_graph.teardown import TEARDOWN_GRACE_S, TEARDOWN_STALL_ENV

READY_S = 60.0  # a node process's start, on a loaded 2-core machine
# the Python watcher ends the process at the step's limit, the native timer 1 s after it
NATIVE_EXIT_AFTER_S = 1.0
SLACK_S = 3.0  # the process's own exit and the poll, loaded


def start_disturbance(start_node):
    process = start_node("disturbance", {})
    deadline = time.monotonic() + READY_S
    while "environment:" not in process.log_path.read_text(errors="replace"):
        assert process.poll() is None, process.log_path.read_text(errors="replace")
        assert time.monotonic() < deadline, "the disturbance node did not start"
        time.sleep(0.05)
    return process


def stop_and_time(process) -> tuple[int | None, float]:
    """SIGINT once (no more signals: a blocked sleep must not be woken), then wait; (code, seconds)."""
    sent = time.monotonic()
    process.popen.send_signal(signal.SIGINT)
    code = process.wait(30.0)
    return code, time.monotonic() - sent


@pytest.mark.parametrize(
    ("stall", "limit_s"),
    [
        ("destroy_node", TEARDOWN_GRACE_S),  # blocks with the GIL released: the Python watcher
        ("destroy_node:gil", TEARDOWN_GRACE_S + NATIVE_EXIT_AFTER_S),  # GIL held: the native timer
        ("executor.shutdown:gil", 1.0 + TEARDOWN_GRACE_S + NATIVE_EXIT_AFTER_S),
        ("rclpy.try_shutdown", TEARDOWN_GRACE_S),
    ],
)
def test_a_hung_teardown_step_ends_the_node_with_its_exit_code(monkeypatch, start_node, stall, limit_s):
    monkeypatch.setenv(TEARDOWN_STALL_ENV, stall)
    process = start_disturbance(start_node)
    code, took = stop_and_time(process)
    log = process.log_path.read_text(errors="replace")
    assert code == 0, log  # a client stopped by SIGINT exits 0, stalled or not
    assert took < limit_s + SLACK_S, (took, log)
    step = stall.split(":")[0]
    if stall.endswith(":gil"):  # no Python thread ran: faulthandler's dump names the step's frames
        assert "Timeout (" in log and "_stall" in log and "run_node" in log, log
    else:
        assert f"teardown step '{step}' overran its limit" in log, log
    print(f"{stall}: exited {took:.2f} s after SIGINT (limit {limit_s:g} s)")


def test_a_teardown_without_a_hang_is_not_cut_short(monkeypatch, start_node):
    monkeypatch.delenv(TEARDOWN_STALL_ENV, raising=False)
    process = start_disturbance(start_node)
    code, took = stop_and_time(process)
    log = process.log_path.read_text(errors="replace")
    assert code == 0, log
    assert "overran" not in log and "Timeout (" not in log, log
    assert took < TEARDOWN_GRACE_S + SLACK_S, (took, log)
