"""The host's own floor for a wall-clock loop: the simulator's pacing without ROS or physics.

``realtime_floor_deadline_misses`` in ``make bench`` puts the graph's ``deadline_misses`` in
context: the same period, the same busy-wait, the same scheduling request as the simulator
node (rw_common.scheduling), and a busy loop of ``work_s`` standing in for a period's work
(make bench gives it the simulator's median work per period), counted by the simulator's
own rule (rw_common.period_clock, which also gives each miss its cause). Misses here are the
machine's (hypervisor, kernel); misses beyond these in the graph are the stack's.

    python -m rw_studies.timing_floor --duration 30 --work 0.0005 --priority 50 --cpu 0

SIGINT or SIGTERM ends the loop early; the statistics of the periods done are printed.
"""

from __future__ import annotations

import argparse
import json
import signal
import sys
import time
from collections.abc import Callable

import numpy as np

from rw_common.config import ConfigError
from rw_common.period_clock import PeriodClock
from rw_common.scheduling import Scheduling, apply, release


def run_floor(period_s: float, work_s: float, busy_wait_s: float, duration_s: float,
              request: Scheduling, should_stop: Callable[[], bool] = lambda: False,
              on_start: Callable[[], None] = lambda: None) -> dict:
    """Pace ``duration_s`` of periods of ``period_s`` (s) doing ``work_s`` each; the statistics.

    ``should_stop`` ends the loop early (the periods done are counted); ``on_start`` is called
    as the paced loop begins, at ``started_unix_s`` (wall clock), so a caller can tell which of
    its own events the loop's ``jitter_max_ms`` (the host's worst stall) covered.
    """
    report = apply(request)
    done = 0
    try:
        clock = PeriodClock(period_s, busy_wait_s)
        started_unix_s = time.time()
        clock.start()
        on_start()
        while done < round(duration_s / period_s) and not should_stop():
            _, wake = clock.wait()
            while (end := time.monotonic()) - wake < work_s:
                pass
            clock.finish(end)
            done += 1
    finally:
        release(report)
    return {**clock.counts(), "periods": done, "started_unix_s": started_unix_s,
            "jitter_p99_ms": float(np.percentile(clock.jitter_s, 99)) * 1e3,
            "jitter_max_ms": max(clock.jitter_s) * 1e3, **report.as_stats()}


def main(argv: list[str] | None = None) -> int:
    """Command line: run the floor loop once and print its statistics as JSON."""
    parser = argparse.ArgumentParser(prog="python -m rw_studies.timing_floor", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--period", type=float, default=0.002,
                        help="period, s (default 0.002, the control period)")
    parser.add_argument("--work", type=float, default=0.0005, help="busy work per period, s (default 0.0005)")
    parser.add_argument("--busy-wait", type=float, default=0.0002,
                        help="spin this long before each period, s (default 0.0002)")
    parser.add_argument("--duration", type=float, default=30.0, help="wall time, s (default 30)")
    parser.add_argument("--priority", type=int, default=0,
                        help="SCHED_FIFO priority (default 0: the default scheduler)")
    parser.add_argument("--cpu", default="", help="CPUs, e.g. '0' (default '': all)")
    args = parser.parse_args(argv)
    if not 0.0 < args.work < args.period:
        parser.error(f"--work {args.work} must be in (0, --period {args.period}) s")
    if not 0.0 <= args.busy_wait < args.period:
        parser.error(f"--busy-wait {args.busy_wait} must be in [0, --period {args.period}) s")
    if not 0.0 < args.duration <= 86400.0:
        parser.error(f"--duration {args.duration} must be in (0, 86400] s")
    try:
        request = Scheduling.from_parameters(args.priority, args.cpu, "timing_floor (--priority, --cpu)")
    except ConfigError as exc:
        parser.error(str(exc))
    stop = []
    for sig in (signal.SIGINT, signal.SIGTERM):         # end early, still report
        signal.signal(sig, lambda *_: stop.append(True))
    def started() -> None:
        print(f"timing_floor: pacing {args.duration:g} s of {args.period * 1e3:g} ms periods "
              "(SIGINT ends it early)", file=sys.stderr, flush=True)

    print(json.dumps(run_floor(args.period, args.work, args.busy_wait, args.duration, request,
                               should_stop=lambda: bool(stop), on_start=started)), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
