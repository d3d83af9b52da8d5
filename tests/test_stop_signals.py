"""rw_common.stop_signals in a real process: a stop that hangs writes where each thread is."""

import signal
import subprocess
import sys
import time

STUCK = """
import os, signal, threading, time
from rw_common import stop_signals
stop_signals.STUCK_STOP_DUMP_S = {after_s}
stop_signals.install()
try:
    print("ready", flush=True)
    time.sleep(30)
except KeyboardInterrupt:
    pass
def teardown_that_hangs():
    threading.Event().wait({hang_s})      # blocked in C, as a hung DDS teardown is
teardown_that_hangs()
"""


def _stop(after_s: float, hang_s: float) -> str:
    proc = subprocess.Popen([sys.executable, "-c", STUCK.format(after_s=after_s, hang_s=hang_s)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    assert proc.stdout.readline().strip() == "ready"
    start = time.monotonic()
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=30)
    assert proc.returncode == 0 and time.monotonic() - start >= hang_s, err
    return err


def test_a_process_stuck_after_a_stop_signal_writes_its_stacks():
    err = _stop(after_s=0.3, hang_s=1.5)
    assert "most recent call first" in err and "teardown_that_hangs" in err, err


def test_a_process_that_stops_in_time_writes_nothing():
    assert _stop(after_s=3.0, hang_s=0.5) == ""


def test_a_teardown_stuck_in_the_middleware_ends_the_process_with_its_exit_code():
    """The teardown deadline (run_node's, the recorder's) ends a block stuck in C holding the GIL.

    libc's sleep through ctypes.PyDLL keeps the GIL, as rclpy's destroy_node did when it hung:
    a Python timer thread could not run until it returned.
    """
    script = ("import ctypes, time\nfrom rw_common import node_support\n"
              "node_support.TEARDOWN_TIMEOUT_S = 0.5\n"
              "def destroy_node_that_hangs():\n    ctypes.PyDLL(None).sleep(30)\n"
              "with node_support.teardown_deadline(3):\n    {block}\n")
    start = time.monotonic()
    proc = subprocess.run([sys.executable, "-c", script.format(block="destroy_node_that_hangs()")],
                          capture_output=True, text=True, timeout=60)
    assert proc.returncode == 3, proc.stderr
    assert time.monotonic() - start < 20
    assert "Timeout (0:00:00.500000)!" in proc.stderr, proc.stderr         # faulthandler's dump
    assert "destroy_node_that_hangs" in proc.stderr, proc.stderr
    quick_script = script.format(block="pass") + "time.sleep(1.5)\nprint('after')\n"   # past both deadlines
    quick = subprocess.run([sys.executable, "-c", quick_script], capture_output=True, text=True, timeout=60)
    assert quick.returncode == 0 and quick.stdout == "after\n" and not quick.stderr, quick.stderr
