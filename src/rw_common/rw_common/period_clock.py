"""Wall-clock pacing of a periodic loop, its wake-up jitter and its deadline misses (no rclpy).

(:class:`Ticks` is the grid alone, for a loop that waits on its inputs between ticks.)

One rule serves the simulator's realtime mode (rw_sim_node.sim_node.run_realtime) and the
host's ROS-free floor (rw_studies.timing_floor), so that their counts compare:

- period k starts at start + k period_s; the loop sleeps until ``busy_wait_s`` before that,
  then spins; its jitter is the wake-up time minus the period's start;
- a period whose work ends after the next period's start is a deadline miss, and the
  schedule is re-anchored to that end (no burst of catch-up periods), so jitter stays the
  wake-up latency of each period rather than an accumulated lag.

Each miss is put down to what the loop thread went through from the end of its sleep to the
end of its work, read from its own context-switch counts (getrusage RUSAGE_THREAD), MISS_CAUSES:

- ``blocked``: it switched out voluntarily, i.e. waited inside its work (a lock held by
  another thread, I/O): the loop's software stack;
- ``preempted``: the kernel switched it out for another thread (a higher-priority one, or
  one of the kernel's own);
- ``on_cpu``: neither; the thread kept its CPU while the time went, so interrupts, the
  hypervisor (a stalled virtual CPU) or the work itself running slow took it. A wake-up
  from the sleep that comes late lands here too.
"""

from __future__ import annotations

import resource
import time
from collections.abc import Callable

MISS_CAUSES = ("blocked", "preempted", "on_cpu")


def thread_switches() -> tuple[int, int]:
    """(voluntary, involuntary) context switches of the calling thread so far."""
    usage = resource.getrusage(resource.RUSAGE_THREAD)
    return usage.ru_nvcsw, usage.ru_nivcsw


def miss_cause(before: tuple[int, int], after: tuple[int, int]) -> str:
    """The MISS_CAUSES entry for thread_switches() readings taken before and after a period's work."""
    if after[0] > before[0]:
        return "blocked"
    if after[1] > before[1]:
        return "preempted"
    return "on_cpu"


class PeriodClock:
    """Periods of ``period_s`` (s) on the monotonic clock, from the last start()."""

    def __init__(self, period_s: float, busy_wait_s: float,
                 sleep: Callable[[float], object] = time.sleep) -> None:
        """``sleep(s)`` waits up to s seconds (it may return early, e.g. on an input)."""
        self.period_s, self.busy_wait_s, self.sleep = period_s, busy_wait_s, sleep
        self.jitter_s: list[float] = []
        self.work_s: list[float] = []      # wake-up to end of the work, per period
        self.misses = 0
        self.causes = dict.fromkeys(MISS_CAUSES, 0)
        self._start, self._k, self._deadline, self._wake = time.monotonic(), 0, 0.0, 0.0
        self._switches = (0, 0)

    def start(self) -> None:
        """Period 1 starts one period from now."""
        self._start, self._k = time.monotonic(), 0

    def wait(self) -> tuple[float, float]:
        """Sleep, then spin, to the next period's start; (that start, the wake-up time), monotonic s."""
        self._k += 1
        deadline = self._start + self._k * self.period_s
        while (remaining := deadline - time.monotonic()) > self.busy_wait_s:
            self.sleep(remaining - self.busy_wait_s)
        self._switches = thread_switches()
        while (now := time.monotonic()) < deadline:
            pass
        self._deadline, self._wake = deadline, now
        self.jitter_s.append(now - deadline)
        return deadline, now

    def finish(self, end: float) -> str | None:
        """Close the period whose work ended at ``end`` (monotonic s): None if in time.

        Else the miss is counted, its cause returned, and the schedule re-anchored to ``end``.
        """
        self.work_s.append(end - self._wake)
        if end <= self._deadline + self.period_s:
            return None
        cause = miss_cause(self._switches, thread_switches())
        self.misses += 1
        self.causes[cause] += 1
        self._start = end - self._k * self.period_s
        return cause

    def counts(self) -> dict[str, int]:
        """``deadline_misses`` and ``miss_cause_<cause>`` for a run's statistics."""
        return {"deadline_misses": self.misses, **{f"miss_cause_{c}": n for c, n in self.causes.items()}}


class Ticks:
    """A tick every ``period_s`` on the monotonic clock, from ``start_s``, for a loop that waits on inputs.

    The loop waits at most :meth:`due_in` and asks :meth:`due` after every wait (the controller
    node's realtime control tick). A tick found late by a period or more is not made up: the next
    is due one period after it (no burst of ticks after a stall).
    """

    def __init__(self, period_s: float, start_s: float) -> None:
        self.period_s, self.next_s = period_s, start_s

    def due_in(self, now_s: float) -> float:
        """Seconds from ``now_s`` until the next tick (0: due)."""
        return max(0.0, self.next_s - now_s)

    def due(self, now_s: float) -> bool:
        """True once per tick, at or after its time; the next tick scheduled."""
        if now_s < self.next_s:
            return False
        self.next_s += self.period_s
        if self.next_s <= now_s:
            self.next_s = now_s + self.period_s
        return True
