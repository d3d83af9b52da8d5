"""rw_common.period_clock: pacing, misses and their causes, on the real clock (no ROS)."""

from __future__ import annotations

import threading
import time

import pytest

from rw_common.period_clock import MISS_CAUSES, PeriodClock, Ticks, miss_cause, thread_switches

PERIOD_S = 0.002


def test_miss_causes_follow_the_context_switch_counts():
    assert miss_cause((5, 2), (6, 2)) == "blocked"
    assert miss_cause((5, 2), (6, 3)) == "blocked"          # it waited: the waiting is the cause
    assert miss_cause((5, 2), (5, 3)) == "preempted"
    assert miss_cause((5, 2), (5, 2)) == "on_cpu"


def test_a_wait_on_a_lock_is_a_voluntary_switch_of_the_waiting_thread():
    lock = threading.Lock()
    lock.acquire()
    threading.Timer(0.01, lock.release).start()
    before = thread_switches()
    lock.acquire()                                          # blocks until the timer thread releases it
    assert miss_cause(before, thread_switches()) == "blocked"


def test_periods_in_time_count_no_miss_and_an_overrun_one_is_counted_and_re_anchored():
    period_s = 0.05                                         # long enough for a loaded test machine
    clock = PeriodClock(period_s, busy_wait_s=0.0002)
    clock.start()
    starts = []
    for _ in range(3):
        starts.append(clock.wait()[0])
        assert clock.finish(time.monotonic()) is None       # no work: in time
    assert [round((b - a) / period_s, 9) for a, b in zip(starts, starts[1:])] == [1.0, 1.0]
    clock.wait()
    threading.Event().wait(3 * period_s)                    # the work waits 3 periods: a miss, blocked
    end = time.monotonic()
    assert clock.finish(end) == "blocked"
    assert clock.counts() == {"deadline_misses": 1,
                              **{f"miss_cause_{c}": int(c == "blocked") for c in MISS_CAUSES}}
    start, _ = clock.wait()
    assert abs(start - (end + period_s)) < 1e-9             # the next period starts a period after the end
    assert len(clock.jitter_s) == 5 and all(j >= 0.0 for j in clock.jitter_s)
    assert len(clock.work_s) == 4 and clock.work_s[-1] >= 3 * period_s


def test_a_period_of_spinning_past_its_deadline_is_a_miss_while_on_the_cpu_or_preempted():
    clock = PeriodClock(PERIOD_S, busy_wait_s=0.0)
    clock.start()
    _, wake = clock.wait()
    while (end := time.monotonic()) - wake < 3 * PERIOD_S:   # no sleep, no lock
        pass
    assert clock.finish(end) in ("on_cpu", "preempted")      # the scheduler may take the CPU meanwhile


def test_ticks_come_on_their_grid_and_a_stall_skips_the_missed_ones_without_a_burst():
    ticks = Ticks(PERIOD_S, start_s=10.0)
    assert ticks.due_in(9.999) == pytest.approx(0.001) and not ticks.due(9.999)
    assert ticks.due(10.0) and not ticks.due(10.0)                 # once per tick
    assert ticks.due_in(10.0005) == pytest.approx(PERIOD_S - 0.0005)
    assert ticks.due(10.0021)                                     # late within the period: the grid holds
    assert ticks.next_s == pytest.approx(10.0 + 2 * PERIOD_S)
    assert ticks.due(10.0 + 5.5 * PERIOD_S)                       # a stall of 3.5 periods: one tick
    assert not ticks.due(10.0 + 5.9 * PERIOD_S)                   # no burst of the missed ones
    assert ticks.due_in(10.0 + 5.9 * PERIOD_S) == pytest.approx(0.6 * PERIOD_S)
    assert ticks.due(10.0 + 6.5 * PERIOD_S)
