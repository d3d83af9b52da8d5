r"""The node graph as separate processes: the plant (simulator or HIL bridge), controller, rider, recorder.

Which nodes run, with which ``-p`` overrides of their installed defaults, comes from the graph
description (rw_studies/config/graph.yaml, read by rw_studies.bringup): ``--plant sim|hil``
is the one value that swaps the simulator for hardware, and the controller follows it. Each
node starts from its installed executable as ``ros2 run`` would (launch/demo.launch.py is the
``ros2 launch`` twin). A simulator waits until the graph's subscriptions are matched, runs
``duration_s`` of plant time and exits; the others are then stopped with SIGINT, the recorder
last, and every exit code is reported. A plant or control node that dies ends the run; a
recorder that dies is reported and the run goes on (``stop_on_recorder_loss``). Runs only
inside the isolated network namespace of scripts/isolated.sh.

    scripts/isolated.sh python -m rw_studies.graph --vehicle pendulum --scenario pendulum_hold \
        --mode zero_ref --duration 3 --bag pendulum_run
"""

from __future__ import annotations

import argparse
import ctypes
import dataclasses
import os
import pathlib
import signal
import subprocess
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass, field

from rw_common.config import ConfigError
from rw_studies.bringup import (KEY_NEW, KEY_NONE, SCHEDULING, GraphDescription, GraphOptions, NodeSpec,
                                message_key, with_await)

STOP_TIMEOUT_S = 20.0      # wall time a node gets to exit after SIGINT (then SIGTERM, SIGKILL)
POLL_S = 0.1               # how often the supervisor looks at the processes, s
PR_SET_PDEATHSIG = 1               # linux/prctl.h


class NotIsolated(RuntimeError):
    """The graph was asked to start outside the private network namespace."""


@dataclass
class GraphResult:
    """Exit codes per node, the log directory, the nodes forced down and the recorders lost."""

    exit_codes: dict[str, int]
    log_dir: pathlib.Path
    forced: list[str]
    wall_time_s: float
    interrupted: bool = False
    lost: list[str] = field(default_factory=list)     # recording nodes that died during the run

    @property
    def ok(self) -> bool:
        """True when every node exited 0 by itself (after SIGINT for all but the plant)."""
        return not self.forced and not self.lost and all(code == 0 for code in self.exit_codes.values())


class NodeDied(RuntimeError):
    """A plant or control node exited before the plant finished: the run is over."""


def require_isolation() -> None:
    """Refuse unless inside scripts/isolated.sh (RW_ISOLATED=1)."""
    if os.environ.get("RW_ISOLATED") != "1":
        raise NotIsolated(
            "the node graph starts ROS 2 processes, which must run in the private network namespace "
            "(loopback only) so that DDS discovery cannot reach a real network. Run it through "
            "scripts/isolated.sh, e.g. `scripts/isolated.sh python -m rw_studies.graph ...`, or "
            "`make demo`.")


def run_graph(specs: list[NodeSpec], log_dir: pathlib.Path, timeout_s: float,
              progress: Callable[[str], None] | None = None, finished: Callable[[], bool] | None = None,
              stop_on_recorder_loss: bool = False) -> GraphResult:
    """Start every node, supervise them until the run is over, then SIGINT them, recorders last.

    The run is over when the plant (specs[0]) exits, ``finished()`` turns true (a HIL run:
    the device reported), or ``timeout_s`` of wall time passed (TimeoutError). A plant or
    control node that dies first ends it (NodeDied); a recording node that dies is reported in
    ``lost`` and the run goes on, unless ``stop_on_recorder_loss``. ``progress`` receives the
    plant's progress lines.
    """
    require_isolation()
    # SIGINT stops the graph cleanly even when this process inherited it ignored (a shell starts
    # background jobs so): Python then installs no handler, and the graph ran on after Ctrl-C.
    signal.signal(signal.SIGINT, signal.default_int_handler)
    specs = with_await(specs)
    log_dir.mkdir(parents=True, exist_ok=True)
    start = time.monotonic()
    procs: dict[str, subprocess.Popen] = {}
    roles = {s.name: s.role for s in specs}
    logs, lost = {}, []
    try:
        for spec in specs[1:] + specs[:1]:          # the plant last: the others are listening
            logs[spec.name] = open(log_dir / f"{spec.name}.log", "w")
            procs[spec.name] = subprocess.Popen(spec.command(), stdout=logs[spec.name],
                                                stderr=subprocess.STDOUT, preexec_fn=_stop_with_parent)
        plant = specs[0].name
        _supervise(procs, roles, log_dir / f"{plant}.log", start + timeout_s, progress, finished,
                   stop_on_recorder_loss, lost)
        interrupted = False
    except KeyboardInterrupt:          # SIGINT to the supervisor: stop the graph cleanly
        interrupted = True
    finally:
        forced = _stop(procs, roles)
        for f in logs.values():
            f.close()
    codes = {name: p.returncode for name, p in procs.items()}
    return GraphResult(exit_codes=codes, log_dir=log_dir, forced=forced,
                       wall_time_s=time.monotonic() - start, interrupted=interrupted, lost=lost)


def _stop_with_parent() -> None:
    """In a node's process before exec: SIGINT it when the supervisor dies, even by SIGKILL.

    Linux prctl(PR_SET_PDEATHSIG); without it a killed supervisor left its nodes running
    (a 600 s lock-step simulator went on for minutes after its test had been killed).
    """
    if sys.platform.startswith("linux"):
        ctypes.CDLL(None, use_errno=True).prctl(PR_SET_PDEATHSIG, signal.SIGINT)


def _supervise(procs, roles: dict[str, str], plant_log: pathlib.Path, deadline: float,
               progress: Callable[[str], None] | None, finished: Callable[[], bool] | None,
               stop_on_recorder_loss: bool, lost: list[str]) -> None:
    """Until the plant exits or ``finished()``: forward its progress, judge every death by role."""
    plant = next(name for name, role in roles.items() if role == "plant")
    seen = 0
    while time.monotonic() < deadline:
        if progress is not None:
            lines = plant_log.read_text(errors="replace").splitlines()
            for line in lines[seen:]:
                if f"[{plant}]" in line:
                    progress(line.split("]: ", 1)[-1])
            seen = len(lines)
        if procs[plant].poll() is not None or (finished is not None and finished()):
            return
        for name, p in procs.items():
            if name == plant or name in lost or p.poll() is None:
                continue
            if roles[name] == "recording" and not stop_on_recorder_loss:
                lost.append(name)
                print(f"graph: {name} exited (code {p.returncode}) during the run: nothing more is "
                      f"recorded; control goes on (see {plant_log.parent / (name + '.log')})",
                      file=sys.stderr, flush=True)
                continue
            raise NodeDied(f"{roles[name]} node {name} exited early (code {p.returncode}); "
                           f"see {plant_log.parent / (name + '.log')}")
        time.sleep(POLL_S)
    raise TimeoutError(f"the run did not finish within the wall-time limit; logs in {plant_log.parent}")


def _stop(procs: dict[str, subprocess.Popen], roles: dict[str, str]) -> list[str]:
    """Stop every running node, the recorders last; return the ones that had to be forced.

    Recorders are stopped once the others have exited, so that they take what those
    published last before they finalise the bag.
    """
    first = {name: p for name, p in procs.items() if roles.get(name) != "recording"}
    last = {name: p for name, p in procs.items() if roles.get(name) == "recording"}
    forced: list[str] = []
    for group in (first, last):
        forced += _interrupt(group)
    return sorted(forced)


def _interrupt(procs: dict[str, subprocess.Popen]) -> list[str]:
    """SIGINT the running ``procs``, escalate to SIGTERM then SIGKILL; return the forced ones."""
    forced = []
    for p in procs.values():
        if p.poll() is None:
            p.send_signal(signal.SIGINT)
    for name, p in procs.items():
        for sig in (None, signal.SIGTERM, signal.SIGKILL):
            if sig is not None and p.poll() is None:
                forced.append(name)
                print(f"graph: {name} did not exit within {STOP_TIMEOUT_S:g} s: {sig.name}", file=sys.stderr,
                      flush=True)
                p.send_signal(sig)
            try:
                p.wait(timeout=STOP_TIMEOUT_S)
                break
            except subprocess.TimeoutExpired:
                continue
    return sorted(set(forced))


def scenario_duration_s(scenario: str) -> float:
    """Length of a rider scenario, s."""
    from rw_rider_node.scenarios import load_scenario
    return load_scenario(scenario).duration_s


def graph_specs(opt: GraphOptions, description: GraphDescription | None = None) -> list[NodeSpec]:
    """The processes of ``opt`` from the graph description.

    A simulator runs the scenario's length when ``opt.duration_s`` is 0.
    """
    desc = description or GraphDescription.load()
    if not opt.duration_s and opt.scenario and desc.plant_entry(opt.plant).awaits_graph:
        opt = dataclasses.replace(opt, duration_s=scenario_duration_s(opt.scenario))
    return desc.specs(opt)


def run(opt: GraphOptions, log_dir: pathlib.Path, timeout_s: float,
        progress: Callable[[str], None] | None = None,
        finished: Callable[[], bool] | None = None) -> GraphResult:
    """Build the processes of ``opt`` from the graph description and run them (run_graph).

    A simulator ends the run after ``opt.duration_s`` of plant time; a plant that does not take
    duration_s (the HIL bridge) runs that long in wall time instead, or with 0 until Ctrl-C.
    ``opt.message_key_file`` is a key file, '' (unsigned), or KEY_NEW: a new key in ``log_dir``.
    """
    opt = dataclasses.replace(opt, message_key_file=message_key(opt.message_key_file or KEY_NONE, log_dir))
    desc = GraphDescription.load()
    if finished is None and opt.duration_s > 0 and "duration_s" not in desc.plant_entry(opt.plant).parameters:
        end_s = time.monotonic() + opt.duration_s

        def finished() -> bool:
            return time.monotonic() >= end_s
    return run_graph(graph_specs(opt, desc), log_dir, timeout_s, progress, finished,
                     desc.stop_on_recorder_loss)


def report(result: GraphResult) -> str:
    """One line per node: name, exit code (and 'forced' when it had to be killed, 'lost' when it died)."""
    lines = [f"  {name:16s} exit {code}" + ("  (forced)" if name in result.forced else "")
             + ("  (died during the run)" if name in result.lost else "")
             for name, code in result.exit_codes.items()]
    if result.interrupted:
        lines.insert(0, "  interrupted (SIGINT): every node was stopped with SIGINT")
    return "\n".join(lines + [f"  logs: {result.log_dir}  wall time {result.wall_time_s:.1f} s"])


def parse_overrides(items: list[str]) -> dict[str, dict[str, str]]:
    """``NODE:NAME=VALUE`` items (--param) as GraphOptions.extra: node name -> {parameter: value}."""
    extra: dict[str, dict[str, str]] = {}
    for item in items:
        node, sep, assignment = item.partition(":")
        name, eq, value = assignment.partition("=")
        if not (sep and eq and node and name):
            raise ValueError(f"--param {item!r}: expected NODE:NAME=VALUE, e.g. rider_node:lead_s=0.0")
        extra.setdefault(node, {})[name] = value
    return extra


def add_run_arguments(parser: argparse.ArgumentParser, vehicle: str, mode: str, scenario: str) -> None:
    """The options of a graph run (shared by this command and rw_studies.demo), with these defaults."""
    parser.add_argument("--plant", default="", metavar="sim|hil",
                        help="the plant process: sim (the simulator) or hil (the HIL bridge to a device); "
                             "default: the graph description's (rw_studies/config/graph.yaml)")
    parser.add_argument("--vehicle", default=vehicle, help=f"pendulum or motorcycle (default {vehicle})")
    parser.add_argument("--mode", default=mode, help=f"controller mode (default {mode})")
    parser.add_argument("--scenario", default=scenario,
                        help=f"rider scenario (default {scenario}; '': no rider)")
    parser.add_argument("--clock-mode", default="", metavar="lockstep|realtime",
                        help="the plant's clock mode (default: its first: sim lockstep, hil realtime); "
                             "the controller follows it")
    parser.add_argument("--message-key-file", default=KEY_NEW, metavar="FILE|new|none",
                        help="the key signing states and commands, shared by the nodes (docs/interfaces.md, "
                             "'Signed messages'): a key file (python -m rw_contract.link_auth new FILE), "
                             "new (default: a new key in the log directory) or none (unsigned)")


def main(argv: list[str] | None = None) -> int:
    """Command line: run the graph once and report the exit codes."""
    parser = argparse.ArgumentParser(prog="python -m rw_studies.graph", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    add_run_arguments(parser, "pendulum", "zero_ref", "pendulum_hold")
    parser.add_argument("--duration", type=float, default=0.0, help="plant time, s (0: the scenario's)")
    parser.add_argument("--bag", default="", help="bag name under bags/ (default: no recorder)")
    parser.add_argument("--scheduling", choices=SCHEDULING, default="pinned",
                        help="loop nodes: pinned (SCHED_FIFO, plant and controller on CPUs of their "
                             "own), fifo (SCHED_FIFO only) or none (default scheduler)")
    parser.add_argument("--stats", default="", help="JSON file for the simulator's run statistics")
    parser.add_argument("--timeout", type=float, default=600.0, help="wall-time limit, s (default 600)")
    parser.add_argument("--log-dir", default="", help="node logs (default: build/graph_logs/<time>)")
    parser.add_argument("--param", action="append", default=[], metavar="NODE:NAME=VALUE",
                        help="one more parameter override of a node, e.g. rider_node:lead_s=0.0 (repeatable)")
    args = parser.parse_args(argv)
    try:
        extra = parse_overrides(args.param)
    except ValueError as exc:
        parser.error(str(exc))
    try:
        require_isolation()
    except NotIsolated as exc:
        print(f"graph: refused: {exc}", file=sys.stderr)
        return 2
    opt = GraphOptions(plant=args.plant, vehicle=args.vehicle, mode=args.mode, scenario=args.scenario,
                       clock_mode=args.clock_mode, duration_s=args.duration, bag_name=args.bag,
                       stats_path=args.stats, scheduling=args.scheduling,
                       message_key_file=args.message_key_file, extra=extra)
    log_dir = pathlib.Path(args.log_dir or pathlib.Path("build") / "graph_logs" /
                           time.strftime("%Y%m%d-%H%M%S"))
    try:
        result = run(opt, log_dir, args.timeout, progress=lambda line: print(f"  plant: {line}", flush=True))
    except ConfigError as exc:
        print(f"graph: refused: {exc}", file=sys.stderr)
        return 2
    except (NodeDied, TimeoutError) as exc:
        print(f"graph: failed: {exc}", file=sys.stderr)
        return 1
    print(report(result))
    return 0 if result.ok else 1


if __name__ == "__main__":
    sys.exit(main())
