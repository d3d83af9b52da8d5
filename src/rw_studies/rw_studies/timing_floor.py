"""The host's own floor for a wall-clock loop: the simulator's pacing without ROS or physics.

``realtime_floor_deadline_misses`` in ``make bench`` puts the graph's ``deadline_misses`` in
context: the same period, the same busy-wait, the same scheduling request as the simulator
node (rw_common.scheduling), and a busy loop of ``work_s`` standing in for a period's work,
counted with the simulator's rule (a period whose work ends after the next period's start
is a miss, and the schedule is re-anchored). Misses here are the machine's (hypervisor,
kernel); misses beyond these in the graph are the stack's.

    python -m rw_studies.timing_floor --duration 30 --work 0.0005 --priority 50 --cpu 0
"""

from __future__ import annotations

import argparse
import json
import sys
import time

import numpy as np

from rw_common.config import ConfigError
from rw_common.scheduling import Scheduling, apply, release


def run_floor(period_s: float, work_s: float, busy_wait_s: float, duration_s: float,
              request: Scheduling) -> dict:
    """Pace ``duration_s`` of periods of ``period_s`` (s) doing ``work_s`` each; the statistics."""
    report = apply(request)
    try:
        periods = round(duration_s / period_s)
        jitter, misses, start = [], 0, time.monotonic()
        for k in range(1, periods + 1):
            deadline = start + k * period_s
            while (remaining := deadline - time.monotonic()) > busy_wait_s:
                time.sleep(remaining - busy_wait_s)
            while (now := time.monotonic()) < deadline:
                pass
            jitter.append(now - deadline)
            while time.monotonic() - now < work_s:
                pass
            end = time.monotonic()
            if end > deadline + period_s:
                misses += 1
                start = end - k * period_s
    finally:
        release(report)
    return {"deadline_misses": misses, "periods": periods,
            "jitter_p99_ms": float(np.percentile(jitter, 99)) * 1e3,
            "jitter_max_ms": max(jitter) * 1e3, **report.as_stats()}


def main(argv: list[str] | None = None) -> int:
    """Command line: run the floor loop once and print its statistics as JSON."""
    parser = argparse.ArgumentParser(prog="python -m rw_studies.timing_floor", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--period", type=float, default=0.002, help="period, s (the control period)")
    parser.add_argument("--work", type=float, default=0.0005, help="busy work per period, s")
    parser.add_argument("--busy-wait", type=float, default=0.0002,
                        help="spin this long before each period, s")
    parser.add_argument("--duration", type=float, default=30.0, help="wall time, s")
    parser.add_argument("--priority", type=int, default=0, help="SCHED_FIFO priority (0: default scheduler)")
    parser.add_argument("--cpu", default="", help="CPUs, e.g. '0' ('': all)")
    args = parser.parse_args(argv)
    if not 0.0 < args.work < args.period:
        parser.error(f"--work {args.work} must be in (0, --period {args.period}) s")
    try:
        request = Scheduling.from_parameters(args.priority, args.cpu, "timing_floor (--priority, --cpu)")
    except ConfigError as exc:
        parser.error(str(exc))
    print(json.dumps(run_floor(args.period, args.work, args.busy_wait, args.duration, request)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
