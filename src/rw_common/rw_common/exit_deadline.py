"""A deadline that ends the process with a chosen exit code, even while its main thread is stuck in C.

A Python timer (``threading.Timer``) needs the GIL to run, and a call into the middleware
that blocks may hold it: rclpy's ``destroy_node`` (rcl_node_fini under Fast DDS) once blocked
a rider node for 40 s, and a 5 s ``threading.Timer`` beside it never fired. Measured with a
libc ``sleep`` called through ``ctypes.PyDLL`` (which keeps the GIL): a 1 s threading.Timer
fired only when the 6 s call returned; a POSIX timer set for 1 s ended the process at 1.19 s
with its code (tests/test_stop_signals.py holds this deadline to that). Here nothing needs the GIL:

- faulthandler's watchdog (a C thread) writes every thread's Python stack to stderr at the
  deadline, headed ``Timeout (h:mm:ss)!``, so the exit says where the process was stuck;
- a POSIX timer (``timer_create`` with SIGEV_THREAD, glibc) calls ``_exit(code)`` on a thread
  of libc's own DUMP_MARGIN_S later: the thread's function gets the timer's ``sigval``, which
  carries the code (an int in the first argument register, as ``_exit`` takes it).

Linux with glibc only, as the rest of the stack.
"""

from __future__ import annotations

import ctypes
import faulthandler
import math
from collections.abc import Iterator
from contextlib import contextmanager

CLOCK_MONOTONIC = 1     # <time.h>
SIGEV_THREAD = 2        # <signal.h>: run sigev_notify_function(sigev_value) on a new thread
DUMP_MARGIN_S = 0.5     # the stacks are written this long before the exit, s

_libc = ctypes.CDLL(None, use_errno=True)


class _SigevThread(ctypes.Structure):
    _fields_ = [("function", ctypes.c_void_p), ("attribute", ctypes.c_void_p)]


class _SigevDetail(ctypes.Union):
    _fields_ = [("pad", ctypes.c_int * 12), ("thread", _SigevThread)]


class _Sigevent(ctypes.Structure):
    """struct sigevent of glibc (64 bytes on 64-bit Linux)."""

    _fields_ = [("value", ctypes.c_void_p), ("signo", ctypes.c_int), ("notify", ctypes.c_int),
                ("detail", _SigevDetail)]


class _Timespec(ctypes.Structure):
    _fields_ = [("sec", ctypes.c_long), ("nsec", ctypes.c_long)]


class _Itimerspec(ctypes.Structure):
    _fields_ = [("interval", _Timespec), ("value", _Timespec)]


def _check(ret: int, call: str) -> None:
    if ret != 0:
        raise OSError(ctypes.get_errno(), f"{call} failed")


@contextmanager
def exit_deadline(timeout_s: float, code: int) -> Iterator[None]:
    """Within the block: after ``timeout_s`` (s, monotonic) dump every thread's stack, then ``_exit(code)``.

    Leaving the block in time cancels both (and any earlier faulthandler.dump_traceback_later).
    """
    event = _Sigevent(value=code, notify=SIGEV_THREAD)
    event.detail.thread.function = ctypes.cast(_libc._exit, ctypes.c_void_p).value
    timer = ctypes.c_void_p()
    _check(_libc.timer_create(CLOCK_MONOTONIC, ctypes.byref(event), ctypes.byref(timer)), "timer_create")
    exit_s = timeout_s + DUMP_MARGIN_S
    fraction, whole = math.modf(exit_s)
    due = _Itimerspec(value=_Timespec(int(whole), round(fraction * 1e9)))
    try:
        _check(_libc.timer_settime(timer, 0, ctypes.byref(due), None), "timer_settime")
        faulthandler.dump_traceback_later(timeout_s, exit=False)
        yield
    finally:
        faulthandler.cancel_dump_traceback_later()
        _libc.timer_delete(timer)
