"""Benchmarks of the node graph for ``make bench`` (section ``graph`` of package://rw_studies/config/bench.yaml).

Two entries, each on its own (rw_studies.bench): ``graph_lockstep`` and ``graph_realtime``.

- ``graph_lockstep_realtime_factor``: plant seconds per wall second of a lock-step run of the
  four-process graph (1 kHz physics, 500 Hz control; goal >= 2), measured by the simulator
  from its first published state to its last (start-up excluded).
- ``realtime_jitter_p50_ms``, ``realtime_jitter_p99_ms``, ``deadline_misses``: a realtime run
  (goal: p99 <= 1 ms, no misses); jitter is the simulator's wake-up time minus the
  scheduled start of each control period; the misses are split by the phase that took
  longest (rw_sim_node.sim_node.REALTIME_PHASES) and by their cause (what the loop thread
  went through: rw_common.period_clock.MISS_CAUSES).
- ``rider_commands_per_grid_point``: rider commands recorded in the realtime run per point of
  the rider's grid (the rider follows the best-effort states, so a descheduled rider skips points).
- ``realtime_floor_deadline_misses``: the same pacing without ROS (rw_studies.timing_floor),
  doing the simulator's median work per period of the realtime run as a busy loop: the
  host's own floor for ``deadline_misses``. A host so busy that the median work was not below
  the period cannot run the realtime graph at all; that is the measured result then
  (``host_too_busy``, value null), not a crash: the floor loop needs work below the period.

Each run is a real graph in separate processes (rw_studies.graph); needs scripts/isolated.sh.
"""

from __future__ import annotations

import dataclasses
import json
import os
import pathlib
import subprocess
import sys
import tempfile


from rw_bag.reader import open_bag
from rw_common.config import Section
from rw_common.node_support import default_parameters
from rw_common.period_clock import MISS_CAUSES
from rw_sim_node.sim_node import REALTIME_PHASES
from rw_studies import graph
from rw_studies.bringup import loop_cpus

SIM_PARAMS = "package://rw_sim_node/config/sim_node.yaml"
RIDER_PARAMS = "package://rw_rider_node/config/rider_node.yaml"


def _run(opt: graph.GraphOptions, record: bool, timeout_s: float) -> dict:
    """Run the graph once (bag and logs in a temporary directory); the simulator's statistics.

    With ``record``, also the messages per topic in the bag (``recorded``).
    """
    with tempfile.TemporaryDirectory() as tmp:
        stats = pathlib.Path(tmp) / "stats.json"
        opt = dataclasses.replace(opt, stats_path=str(stats), bag_dir=tmp, message_key_file=graph.KEY_NEW,
                                  bag_name=f"bench_{opt.clock_mode}" if record else "")
        result = graph.run(opt, pathlib.Path(tmp) / "logs", timeout_s)
        if not result.ok:
            raise ValueError(f"graph run failed: {result.exit_codes} forced {result.forced}")
        out = json.loads(stats.read_text())
        if record:
            topics = open_bag(pathlib.Path(tmp) / opt.bag_name).info.topics
            out["recorded"] = {name: t.count for name, t in topics.items()}
        return out


@dataclasses.dataclass(frozen=True)
class GraphBench:
    """The ``graph`` section of the bench configuration: what both graph entries run."""

    vehicle: str
    mode: str
    scenario: str
    record: bool
    lockstep_duration_s: float
    realtime_duration_s: float
    timeout_s: float

    @staticmethod
    def from_config(sec: Section) -> GraphBench:
        """Read and finish the section (every key, whichever entry runs)."""
        bench = GraphBench(vehicle=sec.choice("vehicle", ("pendulum", "motorcycle")), mode=sec.text("mode"),
                           scenario=sec.text("scenario"), record=sec.flag("record"),
                           lockstep_duration_s=sec.number("lockstep_duration_s", 0.0, 3600.0, open_lo=True),
                           realtime_duration_s=sec.number("realtime_duration_s", 0.0, 3600.0, open_lo=True),
                           timeout_s=sec.number("timeout_s", 1.0, 7200.0))
        sec.finish()
        return bench

    def options(self, clock_mode: str, duration_s: float) -> graph.GraphOptions:
        """The graph run of this bench in ``clock_mode``."""
        return graph.GraphOptions(vehicle=self.vehicle, mode=self.mode, scenario=self.scenario,
                                  clock_mode=clock_mode, duration_s=duration_s)

    def setup(self, load: float) -> dict:
        """The details every graph key carries."""
        return {"vehicle": self.vehicle, "mode": self.mode, "scenario": self.scenario,
                "recorder": self.record, "physics_rate_hz": 1000.0, "control_rate_hz": 500.0,
                "executor": "single_threaded", "load_average_1min_at_start": load}


def floor(duration_s: float, work_s: float) -> dict:
    """rw_studies.timing_floor in a child process, paced and scheduled as the simulator node is.

    When ``work_s`` is not below the period, the host could not do the simulator's work in
    time: no floor loop is run, and the result says so (``host_too_busy``).
    """
    params = default_parameters(SIM_PARAMS, "sim_node")
    period_s = 1.0 / params["control_rate_hz"]
    if work_s >= period_s:
        return {"host_too_busy": True, "period_s": period_s,
                "note": f"the simulator's median work per period, {work_s * 1e3:.3f} ms, was not below the "
                        f"period of {period_s * 1e3:g} ms: this host was too busy to run the realtime graph, "
                        "so every period would miss; no floor loop was run"}
    cpus = loop_cpus(2)                    # the simulator's CPU when the graph pins its loop nodes
    cpu = str(cpus[0]) if cpus else ""
    argv = [sys.executable, "-m", "rw_studies.timing_floor", "--duration", repr(duration_s),
            "--work", repr(work_s), "--period", repr(period_s),
            "--busy-wait", repr(params["busy_wait_s"]), "--priority", str(params["realtime_priority"]),
            "--cpu", cpu]
    done = subprocess.run(argv, capture_output=True, text=True, check=True, timeout=duration_s * 3 + 60)
    return {"host_too_busy": False, "period_s": period_s, **json.loads(done.stdout)}


def lockstep_entries(bench: GraphBench) -> dict[str, dict]:
    """graph_lockstep_realtime_factor from one lock-step run."""
    load = os.getloadavg()[0]
    lock = _run(bench.options("lockstep", bench.lockstep_duration_s), bench.record, bench.timeout_s)
    return {"graph_lockstep_realtime_factor": {
        "value": lock["realtime_factor"], "unit": "plant s per wall s (goal >= 2)",
        "sim_time_s": lock["sim_time_s"], "wall_time_s": lock["wall_time_s"],
        "lockstep_timeouts": lock["lockstep_timeouts"],
        "answer_wait_p50_ms": lock["answer_wait_p50_ms"],
        "answer_wait_p99_ms": lock["answer_wait_p99_ms"],
        "answer_wait_share": lock["answer_wait_total_s"] / lock["wall_time_s"], **bench.setup(load)}}


def realtime_entries(bench: GraphBench) -> dict[str, dict]:
    """Jitter and deadline misses of one realtime run, and the host's floor beside them."""
    load = os.getloadavg()[0]
    real_s = bench.realtime_duration_s
    real = _run(bench.options("realtime", real_s), bench.record, bench.timeout_s)
    setup = bench.setup(load)
    floor_work_s = real["work_p50_ms"] * 1e-3
    host = floor(real_s, floor_work_s)
    phases = {f"by_phase_{p}": real[f"deadline_misses_{p}"] for p in REALTIME_PHASES}
    causes = {f"by_cause_{c}": real[f"miss_cause_{c}"] for c in MISS_CAUSES}
    return {
        "realtime_floor_deadline_misses": {
            "value": None if host["host_too_busy"] else host["deadline_misses"],
            "unit": "periods of a ROS-free loop with the simulator's pacing and scheduling "
            "(rw_studies.timing_floor)", "work_s": floor_work_s,
            "work_from": "the realtime run's work_p50_ms", "duration_s": real_s, **host},
        "rider_commands_per_grid_point": _rider_share(real, real_s, setup),
        "realtime_jitter_p50_ms": {"value": real["jitter_p50_ms"], "unit": "ms",
                                   "duration_s": real_s, **setup},
        "realtime_jitter_p99_ms": {"value": real["jitter_p99_ms"], "unit": "ms (goal <= 1)",
                                   "max_ms": real["jitter_max_ms"], "duration_s": real_s,
                                   "wall_time_s": real["wall_time_s"], **setup},
        "deadline_misses": {"value": real["deadline_misses"], "unit": "control periods (goal 0)",
                            "periods": real["states_published"],
                            "commands_received": real["commands_received"], **phases, **causes,
                            "work_p50_ms": real["work_p50_ms"], "work_p99_ms": real["work_p99_ms"],
                            "host_too_busy": host["host_too_busy"],
                            "scheduler": real["scheduler"], "scheduling_refused": real["scheduling_refused"],
                            **setup},
    }


def _rider_share(real: dict, duration_s: float, setup: dict) -> dict:
    """Rider commands recorded per point of its grid in the realtime run (None without the recorder).

    The rider follows the best-effort states in realtime: while it is descheduled for longer
    than its state queue, grid points pass unserved. How many depends on the host; this is
    the figure the realtime graph test leaves to the bench.
    """
    rate_hz = default_parameters(RIDER_PARAMS, "rider_node")["rate_hz"]
    count = real.get("recorded", {}).get("/rider/command")
    return {"value": None if count is None else count / (duration_s * rate_hz),
            "unit": "recorded /rider/command per rider grid point (1 = every point served)",
            "rider_commands": count, "grid_points": duration_s * rate_hz,
            "states_recorded": real.get("recorded", {}).get("/vehicle/state"),
            "states_published": real["states_published"], "duration_s": duration_s, **setup}
