"""Real-time scheduling of a node's loop thread: SCHED_FIFO priority and CPU affinity (no rclpy).

A loop node (simulator, controller, HIL bridge) shares the CPUs with every other process;
under the default time-sharing scheduler a publish that wakes a reader, or any other busy
process, can take the CPU from the loop for a whole time slice. As ros2_control's
controller_manager does (``thread_priority``, ``cpu_affinity``), a node may ask for
SCHED_FIFO at a given priority, which time-shared processes cannot preempt, and for a set of
CPUs. Both need the privilege to change scheduling (CAP_SYS_NICE, or a ``rtprio`` limit in
/etc/security/limits.conf); without it the node keeps running on the default scheduler and
says so (:class:`SchedulingReport`), since a loop that runs late is still a correct loop.
The kernel's RT throttling (/proc/sys/kernel/sched_rt_runtime_us, 95 % by default) keeps a
runaway FIFO process from starving the machine.
"""

from __future__ import annotations

import errno
import os
from dataclasses import dataclass, field

from rw_common.config import ConfigError

MAX_PRIORITY = 98          # 99 is left to the kernel's own threads (watchdogs, migration)


@dataclass(frozen=True)
class Scheduling:
    """What a node asks for: FIFO priority (0: the default scheduler) and CPUs (empty: all)."""

    realtime_priority: int = 0
    cpu_affinity: tuple[int, ...] = ()

    @staticmethod
    def from_parameters(priority: int, cpus: str, where: str) -> Scheduling:
        """From the node parameters ``realtime_priority`` and ``cpu_affinity`` ('0,1' or '').

        ``where`` names the node and its parameter file in the ConfigError of a bad value.
        """
        if not 0 <= priority <= MAX_PRIORITY:
            raise ConfigError(f"{where}: realtime_priority = {priority} is not in [0, {MAX_PRIORITY}] "
                              "(0: default scheduler)")
        return Scheduling(priority, parse_cpus(cpus, where))


@dataclass
class SchedulingReport:
    """What the process got: policy name, priority, CPUs, and why a request was refused."""

    policy: str
    priority: int
    cpus: tuple[int, ...]
    refused: list[str] = field(default_factory=list)
    default_cpus: tuple[int, ...] = ()      # the thread's CPUs before apply(), for release()

    def as_stats(self) -> dict:
        """Flat entries for a node's run statistics."""
        return {"scheduler": self.policy, "realtime_priority": self.priority,
                "cpus": ",".join(map(str, self.cpus)), "scheduling_refused": "; ".join(self.refused)}

    def summary(self) -> str:
        """One log line."""
        text = f"scheduler {self.policy} priority {self.priority} on CPUs {','.join(map(str, self.cpus))}"
        return text + (f" (refused: {'; '.join(self.refused)})" if self.refused else "")


def parse_cpus(text: str, where: str) -> tuple[int, ...]:
    """'0,2' as (0, 2); '' as (); ConfigError for a malformed entry or a CPU this process lacks."""
    entries = [e.strip() for e in text.split(",") if e.strip()]
    if not all(e.isdigit() for e in entries):
        raise ConfigError(f"{where}: cpu_affinity = {text!r} is not a comma-separated list of CPU "
                          "numbers ('' for all)")
    cpus = tuple(sorted({int(e) for e in entries}))
    available = sorted(os.sched_getaffinity(0))
    missing = [c for c in cpus if c not in available]
    if missing:
        raise ConfigError(f"{where}: cpu_affinity = {text!r} names CPU(s) {missing} this process "
                          f"cannot use (available: {available})")
    return cpus


def apply(request: Scheduling) -> SchedulingReport:
    """Set the CPUs, then the policy, of the calling thread (the node's loop); report the result.

    Scheduling is per thread on Linux: threads this one starts later inherit it; the
    middleware's threads, started before (DDS receive and event threads), keep the default
    scheduler and every CPU, so that a loop spinning at FIFO priority on its CPU can never
    keep them (and the signal handling they may carry) from running. Measured: the loop
    thread alone is as fast as every thread (docs/interfaces.md).
    """
    refused: set[str] = set()
    default_cpus = tuple(sorted(os.sched_getaffinity(0)))
    if request.cpu_affinity:
        _try(lambda: os.sched_setaffinity(0, request.cpu_affinity),
             f"cpu_affinity {list(request.cpu_affinity)}", refused)
    if request.realtime_priority > 0:
        _try(lambda: os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(request.realtime_priority)),
             f"SCHED_FIFO priority {request.realtime_priority}", refused)
    report = current(sorted(refused))
    report.default_cpus = default_cpus
    return report


def release(report: SchedulingReport) -> None:
    """Give the calling thread back the default scheduler and the CPUs it had before apply().

    A node calls it before it tears rclpy down: destroying the node and shutting the context
    down while the loop thread still ran at FIFO priority crashed about one stop in five
    (SIGSEGV after SIGINT; docs/interfaces.md, Scheduling).
    """
    if os.sched_getscheduler(0) != os.SCHED_OTHER:
        os.sched_setscheduler(0, os.SCHED_OTHER, os.sched_param(0))
    if report.default_cpus:
        os.sched_setaffinity(0, report.default_cpus)


def _try(call, what: str, refused: set[str]) -> None:
    """Run ``call``; a refusal is added to ``refused``."""
    try:
        call()
    except OSError as exc:
        hint = " (needs CAP_SYS_NICE or an rtprio limit)" if exc.errno == errno.EPERM else ""
        refused.add(f"{what}: {exc.strerror}{hint}")


def current(refused: list[str] | None = None) -> SchedulingReport:
    """The scheduling the calling thread has now."""
    policy = os.sched_getscheduler(0)
    names = {os.SCHED_OTHER: "SCHED_OTHER", os.SCHED_FIFO: "SCHED_FIFO", os.SCHED_RR: "SCHED_RR"}
    return SchedulingReport(names.get(policy, str(policy)), os.sched_getparam(0).sched_priority,
                            tuple(sorted(os.sched_getaffinity(0))), list(refused or []))
