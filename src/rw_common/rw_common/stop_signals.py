"""SIGINT and SIGTERM as an orderly stop of a node's main thread, instead of rclpy's handlers.

rclpy's own handlers (``rclpy.init`` with the default ``SignalHandlerOptions.ALL``) shut the
context down from their own thread the moment a signal arrives, while the main thread may be
in the middle of a publish, a take or a wait on that context. With the loop thread at FIFO
priority (rw_common.scheduling) that race crashed about one stop in five (SIGSEGV, or a hang in
``Node.destroy_node``); under time sharing it was rare. Here nothing touches rclpy
asynchronously:

- the Python handler (main thread, between bytecodes) records the signal and raises
  KeyboardInterrupt, so the loop unwinds and the node is torn down by the main thread itself;
- a watcher thread wakes the main thread out of a blocking wait: Python writes each signal's
  number to a wake-up pipe (``signal.set_wakeup_fd``), and the watcher triggers the guard
  conditions and wakes the executors registered here (both thread-safe in rcl).
- a process still alive STUCK_STOP_DUMP_S after the first stop signal writes every thread's
  Python stack to stderr (:func:`dump_stacks_if_stuck`, faulthandler's C watchdog, which works
  while the main thread is blocked in C), before its supervisor escalates (rw_studies.graph
  STOP_TIMEOUT_S): a stop that hangs says where.

:func:`install` needs ``rclpy.init(..., signal_handler_options=SignalHandlerOptions.NO)``. With
``unwind=False`` (the recorder, which drains and finalises its bag in its own loop) the
signal is only recorded: the loop polls :func:`requested`.
"""

from __future__ import annotations

import faulthandler
import os
import signal
import threading
from collections.abc import Callable
from typing import Any

STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM)
STUCK_STOP_DUMP_S = 15.0    # still running this long after a stop signal: dump the stacks; well after a
                            # node's wait for acknowledgements (node_support.STOP_ACK_TIMEOUT_S, 2 s),
                            # before the supervisor's SIGTERM (rw_studies.graph.STOP_TIMEOUT_S, 20 s)

_received: list[int] = []             # signal numbers, as the handler saw them
_unwind = [True]                      # the first signal raises KeyboardInterrupt (install)
_arrived = threading.Event()          # set by the watcher, possibly before the handler ran
_lock = threading.Lock()
_wakers: list[Callable[[], None]] = []    # GuardCondition.trigger, Executor.wake, ...


def install(unwind: bool = True) -> None:
    """Take over SIGINT and SIGTERM for this process (call from the main thread, once).

    ``unwind``: the first signal raises KeyboardInterrupt in the main thread; else it is only
    recorded (:func:`requested`, :func:`first_signal_name`).
    """
    _unwind[0] = unwind
    read_fd, write_fd = os.pipe()
    os.set_blocking(write_fd, False)
    signal.set_wakeup_fd(write_fd, warn_on_full_buffer=False)
    for sig in STOP_SIGNALS:
        signal.signal(sig, _on_signal)
    threading.Thread(target=_watch, args=(read_fd,), name="rw_stop_signals", daemon=True).start()


def _on_signal(signum: int, _frame: Any) -> None:
    """Record the stop; the first one unwinds the main thread, later ones let teardown finish.

    (A second SIGINT once arrived while the simulator wrote its statistics and lost them;
    a process that will not stop still gets SIGTERM, then SIGKILL, from its supervisor.)
    """
    _received.append(signum)
    if len(_received) == 1:
        dump_stacks_if_stuck()
        if _unwind[0]:
            raise KeyboardInterrupt


def dump_stacks_if_stuck() -> None:
    """Write every thread's stack to stderr if this process is still running STUCK_STOP_DUMP_S from now."""
    faulthandler.dump_traceback_later(STUCK_STOP_DUMP_S, exit=False)


def _watch(read_fd: int) -> None:
    """Wake every registered wait on each signal byte Python writes to the pipe."""
    while os.read(read_fd, 64):
        _arrived.set()
        with _lock:
            wakers = list(_wakers)
        for wake in wakers:
            try:
                wake()
            except Exception:       # destroyed meanwhile (rclpy InvalidHandle): nothing to wake
                pass


def requested() -> bool:
    """True once SIGINT or SIGTERM reached this process."""
    return bool(_received) or _arrived.is_set()


def first_signal_name() -> str | None:
    """Name of the first stop signal the handler saw ('SIGINT', 'SIGTERM'), None before one."""
    return signal.Signals(_received[0]).name if _received else None


def register(wake: Callable[[], None]) -> None:
    """Call ``wake`` (e.g. an rclpy GuardCondition's ``trigger``, an executor's ``wake``) on a stop."""
    with _lock:
        _wakers.append(wake)


def unregister(wake: Callable[[], None]) -> None:
    """Stop calling ``wake`` (before destroying what it wakes)."""
    with _lock:
        if wake in _wakers:
            _wakers.remove(wake)
