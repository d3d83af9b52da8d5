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
import threading
from dataclasses import dataclass, field

from rw_common.config import ConfigError

MAX_PRIORITY = 98          # 99 is left to the kernel's own threads (watchdogs, migration)


@dataclass(frozen=True)
class Scheduling:
    """What a node asks for: loop thread priority and CPUs, other threads' priority.

    Priorities are SCHED_FIFO ones, 0 meaning the default scheduler; no CPUs means all.
    """

    realtime_priority: int = 0
    cpu_affinity: tuple[int, ...] = ()
    middleware_priority: int = 0

    @staticmethod
    def from_parameters(priority: int, cpus: str, where: str, middleware_priority: int = 0) -> Scheduling:
        """From the parameters realtime_priority, cpu_affinity ('0,1' or '') and middleware_priority.

        middleware_priority must be below realtime_priority, so the loop is never preempted
        by its own middleware threads. ``where`` names the node and its parameter file in the
        ConfigError of a bad value.
        """
        for name, value in (("realtime_priority", priority), ("middleware_priority", middleware_priority)):
            if not 0 <= value <= MAX_PRIORITY:
                raise ConfigError(f"{where}: {name} = {value} is not in [0, {MAX_PRIORITY}] "
                                  "(0: default scheduler)")
        if middleware_priority and not middleware_priority < priority:
            raise ConfigError(f"{where}: middleware_priority = {middleware_priority} must be below "
                              f"realtime_priority = {priority} (or 0)")
        return Scheduling(priority, parse_cpus(cpus, where), middleware_priority)


@dataclass
class SchedulingReport:
    """What the process got: policy name, priority, CPUs, and why a request was refused."""

    policy: str
    priority: int
    cpus: tuple[int, ...]
    refused: list[str] = field(default_factory=list)
    default_cpus: tuple[int, ...] = ()      # the thread's CPUs before apply(), for release()
    middleware_priority: int = 0            # FIFO priority given to the other threads (0: none)

    def as_stats(self) -> dict:
        """Flat entries for a node's run statistics."""
        return {"scheduler": self.policy, "realtime_priority": self.priority,
                "middleware_priority": self.middleware_priority,
                "cpus": ",".join(map(str, self.cpus)), "scheduling_refused": "; ".join(self.refused)}

    def summary(self) -> str:
        """One log line."""
        text = (f"scheduler {self.policy} priority {self.priority} on CPUs {','.join(map(str, self.cpus))}, "
                f"middleware threads at {self.middleware_priority or 'the default'}")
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
    """Schedule the calling thread (the node's loop) and the process's other threads; report.

    The calling thread gets the CPUs, then the policy; the others get middleware_priority.

    Scheduling is per thread on Linux: threads this one starts later inherit it. The
    middleware's threads, started before (DDS receive and event threads), get
    ``middleware_priority`` (below the loop's) and keep every CPU, so that a loop spinning at
    its priority on its CPU can never keep them from running, while time-shared processes
    (a recorder, a rider) no longer delay the messages they hand to the loop. Measured:
    docs/interfaces.md, Scheduling.
    """
    refused: set[str] = set()
    default_cpus = tuple(sorted(os.sched_getaffinity(0)))
    if request.cpu_affinity:
        _try(lambda: os.sched_setaffinity(0, request.cpu_affinity),
             f"cpu_affinity {list(request.cpu_affinity)}", refused)
    if request.realtime_priority > 0:
        _try(lambda: os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(request.realtime_priority)),
             f"SCHED_FIFO priority {request.realtime_priority}", refused)
    if request.middleware_priority > 0:
        _set_other_threads(os.SCHED_FIFO, request.middleware_priority, refused)
    report = current(sorted(refused))
    report.default_cpus = default_cpus
    report.middleware_priority = 0 if any("middleware" in r for r in refused) else request.middleware_priority
    return report


def release(report: SchedulingReport) -> None:
    """Give every thread the default scheduler back, and the calling thread its former CPUs.

    A node calls it before it tears rclpy down: destroying the node and shutting the context
    down while the loop thread still ran at FIFO priority crashed about one stop in five
    (SIGSEGV after SIGINT; docs/interfaces.md, Scheduling).
    """
    if os.sched_getscheduler(0) != os.SCHED_OTHER:
        os.sched_setscheduler(0, os.SCHED_OTHER, os.sched_param(0))
    if report.middleware_priority:
        _set_other_threads(os.SCHED_OTHER, 0, set())
    if report.default_cpus:
        os.sched_setaffinity(0, report.default_cpus)


def _set_other_threads(policy: int, priority: int, refused: set[str]) -> None:
    """Give every thread of this process but the calling one ``policy`` at ``priority``."""
    own = threading.get_native_id()
    for tid in (int(t) for t in os.listdir("/proc/self/task")):
        if tid != own:
            _try(lambda t=tid: os.sched_setscheduler(t, policy, os.sched_param(priority)),
                 f"middleware threads SCHED_FIFO priority {priority}", refused)


def _try(call, what: str, refused: set[str]) -> None:
    """Run ``call``; a refusal is added to ``refused``."""
    try:
        call()
    except ProcessLookupError:      # a thread that ended meanwhile
        pass
    except OSError as exc:
        hint = " (needs CAP_SYS_NICE or an rtprio limit)" if exc.errno == errno.EPERM else ""
        refused.add(f"{what}: {exc.strerror}{hint}")


def current(refused: list[str] | None = None) -> SchedulingReport:
    """The scheduling the calling thread has now."""
    policy = os.sched_getscheduler(0)
    names = {os.SCHED_OTHER: "SCHED_OTHER", os.SCHED_FIFO: "SCHED_FIFO", os.SCHED_RR: "SCHED_RR"}
    return SchedulingReport(names.get(policy, str(policy)), os.sched_getparam(0).sched_priority,
                            tuple(sorted(os.sched_getaffinity(0))), list(refused or []))
