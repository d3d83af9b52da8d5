"""Simulator node: runs a Plant (rw_contract.readout) and speaks the topic contract.

Publishes /clock, /vehicle/state and /vehicle/ground_truth at the control rate and applies
the latest /actuator/command between publications (docs/interfaces.md); the viewer topics
(/robot_description, /joint_states, /tf, /tf_static) at their own rates through
rw_sim_node.visual_publisher. Clock modes:

- ``lockstep``: publish state N, wait (wall clock, up to ``lockstep_timeout_s``) for the
  ActuatorCommand with state_sequence == N, then advance physics_rate / control_rate
  physics steps. A timeout is counted and logged. Deterministic, and as fast as the graph
  answers.
- ``realtime``: paced by the wall clock, using whatever command arrived last, as hardware
  runs; wake-up jitter and deadline misses are measured.

With ``message_key_file`` set (rw_common.signed_topics) the states are signed and a command
without a valid, fresh signature is refused before it is decoded or owns anything.
Commands (rw_common.command_gate): the plant takes them from one owner, the first publisher
whose command passed (identified by its GID, rw_common.message_source); every other source is
refused, counted and logged once. A hand-over to another publisher happens only once the
owner's publisher has left the graph (its liveliness lost), and is logged. From the owner a
command must come within ``command_rate_limit_hz`` (burst ``command_burst``), carry a sequence
number within ``command_window`` of the last one taken (``command_resync_after`` consecutive
ones outside it resynchronise, logged), answer a state already published, be stamped within
``command_stamp_tolerance_s`` ahead of plant time and ``command_timeout_s`` behind it, and be
plausible: a non-finite field or one beyond its ``limit_*`` is a fault, zero torque on every
axis (the safe state), never the limit. The command is held by
rw_common.command_hold.CommandHold on plant time: once no newer command arrived for
``command_timeout_s`` of plant time (a dead or silent controller), zero torque is applied,
every such control period counted (``stale_command_periods``), and the trip and the recovery
each logged. In lock-step the simulator gives up (exit 3, rw_common.node_support.PeerLost)
when no command of its owner arrived for ``peer_timeout_s`` of wall time.

Stops after ``duration_s`` of plant time (0: runs until SIGINT) and exits 0; a bad
parameter or plant configuration exits 2 with the reason.
"""

from __future__ import annotations

import json
import pathlib
import sys
import time

import numpy as np
import rclpy
from rclpy.node import Node
from rosgraph_msgs.msg import Clock
from rw_interfaces.msg import ActuatorCommand, GroundTruth, VehicleState

from rw_common import cdr, messages
from rw_common.command_gate import APPLY, REFUSED, CommandGate, GateConfig
from rw_common.command_guard import TorqueLimits
from rw_common.command_hold import CommandHold
from rw_common.command_intake import command_to_judge
from rw_common.config import ConfigError
from rw_common.message_source import Taken, publisher_gid
from rw_common.owner_watch import OwnerWatch
from rw_common.signed_topics import SignedTopics
from rw_contract.topics import CLOCK, COMMAND, GROUND_TRUTH, STATE
from rw_contract.windows import StampWindow
from rw_common.node_support import (EXECUTOR_PARAM, MESSAGE_KEY_PARAM, SCHEDULING_PARAMS, Param, PeerLost,
                                    apply_scheduling, declare_parameters, node_help, publisher_qos, qos,
                                    release_scheduling, run_node)
from rw_common.period_clock import MISS_CAUSES, PeriodClock
from rw_common.subscription_wait import ServicePacer, SubscriptionWait, WaitSetOnly
from rw_sim_node.plants import PLANTS, make_plant
from rw_sim_node.visual_publisher import VisualPublisher

PARAMS_FILE = "package://rw_sim_node/config/sim_node.yaml"
PARAMS = (
    Param("plant", str, "plant to simulate", choices=tuple(PLANTS)),
    Param("plant_config", str, "YAML file of the plant: package://<pkg>/<path>, absolute, or relative to "
          "the current directory; '': the plant's own (package://rw_sim_node/config/pendulum.yaml, "
          "motorcycle_plant.yaml)"),
    Param("clock_mode", str, "lockstep: wait for each command; realtime: wall-clock paced",
          choices=("lockstep", "realtime")),
    Param("physics_rate_hz", float, "physics integration rate, Hz (a multiple of control_rate_hz)",
          10.0, 100000.0),
    Param("control_rate_hz", float, "state publication (= control) rate, Hz", 1.0, 10000.0),
    Param("duration_s", float, "plant time to run, s; 0 runs until SIGINT", 0.0, 1.0e6),
    Param("lockstep_timeout_s", float, "wall time to wait for the answering command, s",
          1.0e-3, 60.0),
    Param("command_timeout_s", float, "plant time after the newest command before zero torque, s",
          1.0e-4, 60.0),
    Param("limit_reaction_wheel_n_m", float, "largest plausible |reaction-wheel torque|, N m "
          "(beyond: a fault, zero torque)", 1.0e-3, 1.0e6),
    Param("limit_steer_n_m", float, "largest plausible |steer torque|, N m", 1.0e-3, 1.0e6),
    Param("limit_drive_n_m", float, "largest plausible |drive torque|, N m", 1.0e-3, 1.0e6),
    Param("command_window", int, "sequence numbers after the last one taken that are accepted", 1, 10000),
    Param("command_resync_after", int, "consecutive commands outside the window that resynchronise it",
          2, 1000),
    Param("command_rate_limit_hz", float, "most commands per second of plant time taken from one "
          "source (beyond: dropped undecoded)", 1.0, 1.0e6),
    Param("command_burst", float, "commands one source may send at once above that rate", 1.0, 1.0e5),
    Param("command_stamp_tolerance_s", float, "how far a command's stamp may be ahead of plant time, s",
          0.0, 10.0),
    Param("peer_timeout_s", float, "lock-step: wall time without a command of the owner after which "
          "the simulator gives up (exit 3), s", 0.1, 3600.0),
    Param("startup_timeout_s", float, "wall time to wait for the graph's subscribers, s", 0.0, 600.0),
    Param("startup_settle_s", float, "wall time to let discovery settle after matching, s",
          0.0, 10.0),
    Param("await_subscribers", str, "subscriptions to wait for at start, 'topic=count,...' "
          "(matched for this node's topics, else seen in the graph)"),
    Param("busy_wait_s", float, "realtime: spin (not sleep) this long before each period, s",
          0.0, 0.01),
    EXECUTOR_PARAM,
    MESSAGE_KEY_PARAM,
    Param("progress_period_s", float, "plant time between progress log lines, s; 0: none",
          0.0, 1.0e6),
    Param("stats_path", str, "JSON file for the run statistics; empty: none"),
    Param("tf_rate_hz", float, "/tf rate (odom -> base_link and the joints' transforms), Hz of plant "
          "time; 0: off; at most control_rate_hz", 0.0, 10000.0),
    Param("joint_states_rate_hz", float, "/joint_states rate, Hz of plant time; 0: off; at most "
          "control_rate_hz", 0.0, 10000.0),
    *SCHEDULING_PARAMS,
)



def percentile_ms(samples_s: list[float], q: float) -> float:
    """The q-th percentile of wall-time samples (s), in ms; 0 when there are none."""
    return float(np.percentile(samples_s, q)) * 1e3 if samples_s else 0.0


class SimNode(Node):
    """Publishes the plant's state, applies the commands that answer it."""

    def __init__(self) -> None:
        super().__init__("sim_node")
        self.cfg = declare_parameters(self, PARAMS, PARAMS_FILE)
        self.scheduling = apply_scheduling(self, self.cfg, PARAMS_FILE)
        ratio = self.cfg["physics_rate_hz"] / self.cfg["control_rate_hz"]
        if ratio < 1.0 or abs(ratio - round(ratio)) > 1e-9:
            raise ConfigError(f"node sim_node: physics_rate_hz = {self.cfg['physics_rate_hz']} must be "
                              f"an integer multiple of control_rate_hz = {self.cfg['control_rate_hz']}"
                              f" (set them in {PARAMS_FILE})")
        self.await_subscribers = parse_await(self.cfg["await_subscribers"])
        self.substeps = round(ratio)
        self.dt_s = 1.0 / self.cfg["physics_rate_hz"]
        try:
            self.plant = make_plant(self.cfg["plant"], self.cfg["plant_config"])
        except ConfigError as exc:
            raise ConfigError(f"node sim_node: {exc}") from None
        limits = TorqueLimits(self.cfg["limit_reaction_wheel_n_m"], self.cfg["limit_steer_n_m"],
                              self.cfg["limit_drive_n_m"])
        self.owners = OwnerWatch(self, COMMAND.name)
        self.signed = SignedTopics(self.cfg["message_key_file"], "sim_node", PARAMS_FILE,
                                   lambda kind, text: self.owners.say(kind, text, 0.0))
        gate = GateConfig(self.cfg["command_window"], self.cfg["command_resync_after"],
                          self.cfg["command_rate_limit_hz"], self.cfg["command_burst"])
        self.gate = CommandGate(limits, gate,
                                say=self.owners.say, name=self.owners.source_name)
        self.stamps = StampWindow(self.cfg["command_stamp_tolerance_s"], self.cfg["command_timeout_s"])
        self.hold = CommandHold(self.cfg["command_timeout_s"],
                                say=lambda text: self.owners.say("hold", text, 0.0))
        self.last_owned_s = time.monotonic()     # wall time of the owner's newest command (peer timeout)
        realtime = self.cfg["clock_mode"] == "realtime"      # sensor topics best-effort then
        self.clock_pub = self.create_publisher(Clock, CLOCK.name, publisher_qos(CLOCK, realtime))
        self.state_pub = self.create_publisher(VehicleState, STATE.name, publisher_qos(STATE, realtime))
        self.truth_pub = self.create_publisher(GroundTruth, GROUND_TRUTH.name,
                                               publisher_qos(GROUND_TRUTH, realtime))
        self.command_sub = self.create_subscription(ActuatorCommand, COMMAND.name, self._on_command,
                                                    qos(COMMAND), raw=True, callback_group=WaitSetOnly())
        self.command_codec = cdr.codec(ActuatorCommand)
        cfg = self.cfg
        self.visuals = VisualPublisher(self, self.plant, cfg["tf_rate_hz"], cfg["joint_states_rate_hz"],
                                       cfg["control_rate_hz"], PARAMS_FILE)
        # per-cycle, not spin_once; each command taken with its publisher's GID
        self.commands = SubscriptionWait(self, [self.command_sub], sourced=(self.command_sub,))
        # reused every cycle, published as the bytes of rw_common.cdr's compiled encoders
        self.clock_msg = messages.blank(Clock, plain=True)
        self.state_msg = messages.new_vehicle_state(plain=True)
        self.truth_msg = messages.new_ground_truth(plain=True)
        self.encode_clock, self.encode_state, self.encode_truth = (
            cdr.codec(c).encode for c in (Clock, VehicleState, GroundTruth))
        self.sign_state = self.signed.signer(STATE.name, lambda: publisher_gid(self.state_pub))
        self.sequence = 0
        self.answered = 0              # state_sequence of the newest command received
        self.stats = {"plant": self.plant.name, "clock_mode": self.cfg["clock_mode"],
                      "states_published": 0, "commands_received": 0, "lockstep_timeouts": 0,
                      "late_commands": 0, "implausible_commands": 0, "deadline_misses": 0,
                      **{f"deadline_misses_{phase}": 0 for phase in REALTIME_PHASES},
                      **{f"miss_cause_{cause}": 0 for cause in MISS_CAUSES},
                      "stale_command_periods": 0, "stale_command_events": 0}
        self.jitter_s: list[float] = []          # realtime: wake-up latency per period
        self.work_s: list[float] = []            # realtime: wake-up to end of publishing per period
        self.answer_wait_s: list[float] = []     # lock-step: state published -> its command in
        self.start_wall_s = time.monotonic()
        self.run_began = False         # set once the graph is ready and the first state goes out

    def destroy_node(self) -> None:
        """Leave the loop thread's real-time scheduling first (rw_common.scheduling.release)."""
        release_scheduling(self)
        self.commands.destroy()
        super().destroy_node()

    def _on_command(self, taken: Taken) -> None:
        """Take (rw_common.command_intake), judge (rw_common.command_gate) and hold one command.

        Every refusal is counted. ``taken``: the serialised ActuatorCommand with its publisher's GID
        (rw_common.message_source).
        """
        self.stats["commands_received"] += 1
        now_wall = time.monotonic()
        msg = command_to_judge(self.gate, self.signed, self.command_codec, taken.data, taken.gid,
                               self.plant.time_s, lambda: self.owners.source_name(taken.gid),
                               lambda: self.owners.check_source(self.gate.owners, taken.gid, now_wall))
        if msg is None:
            return
        verdict = self.gate.judge(taken.gid, msg.sequence, messages.torques(msg), self._objection(msg))
        if verdict.kind == REFUSED:
            return
        self.last_owned_s = now_wall
        if verdict.kind == APPLY:
            if msg.state_sequence < self.answered:
                self.stats["late_commands"] += 1
                return
            self.hold.accept(verdict.torques, self.plant.time_s)
        else:
            self.stats["implausible_commands"] += 1
            self.hold.safe_stop(self.plant.time_s, verdict.reason)
        self.answered = max(self.answered, msg.state_sequence)

    def _objection(self, msg) -> str:
        """Why a command cannot answer this plant ('' when it can): a state not yet published, a stamp off."""
        if msg.state_sequence > self.sequence:
            return f"answers state {msg.state_sequence}, newest published {self.sequence}"
        return self.stamps.judge(messages.stamp_ns(msg.header.stamp), round(self.plant.time_s * 1e9))

    def publish_state(self) -> None:
        """Publish the state, then /clock and ground truth, with the next sequence number.

        The state goes first: it is what the controller waits for (the rider, which follows
        the states' stamps, publishes a period ahead), so its answer starts one publication
        earlier.
        """
        self.sequence += 1
        self.state_pub.publish(self.sign_state(self.encode_state(
            messages.fill_vehicle_state(self.state_msg, self.plant.sensors(), self.sequence))))
        messages.set_stamp(self.clock_msg.clock, self.plant.time_s)
        self.clock_pub.publish(self.encode_clock(self.clock_msg))
        truth = self.plant.ground_truth()
        self.truth_pub.publish(self.encode_truth(
            messages.fill_ground_truth(self.truth_msg, truth, self.sequence)))
        self.stats["states_published"] += 1
        self.visuals.publish(truth)

    def advance(self) -> None:
        """Physics steps of one control period with the held torques (zero once stale)."""
        torques = self.hold.torques(self.plant.time_s)
        if self.hold.stale(self.plant.time_s):
            self.stats["stale_command_periods"] += 1
        self.stats["stale_command_events"] = self.hold.stale_events
        if self.hold.trip.active:
            self.owners.check_owner(self.gate.owners, time.monotonic())
        for _ in range(self.substeps):
            self.plant.step(self.dt_s, torques)

    def finished(self) -> bool:
        """True once the plant has run duration_s (never when duration_s is 0)."""
        duration = self.cfg["duration_s"]
        return duration > 0.0 and self.plant.time_s >= duration - 0.5 * self.dt_s

    def progress(self, next_s: float) -> float:
        """Log progress when plant time reaches next_s; return the next time to log."""
        period = self.cfg["progress_period_s"]
        if period > 0.0 and self.plant.time_s >= next_s - 0.5 * self.dt_s:
            self.get_logger().info(f"t = {self.plant.time_s:.2f} s of {self.cfg['duration_s']:g} s "
                                   f"(timeouts {self.stats['lockstep_timeouts']})")
            return next_s + period
        return next_s


def parse_await(text: str) -> dict[str, int]:
    """``'topic=count,...'`` as {topic: count}; ConfigError naming the bad entry."""
    wanted = {}
    for entry in filter(None, (e.strip() for e in text.split(","))):
        topic, _, count = entry.partition("=")
        if not topic.startswith("/") or not count.isdigit():
            raise ConfigError(f"node sim_node: parameter await_subscribers entry {entry!r} is not "
                              f"'/topic=count' (set it in {PARAMS_FILE})")
        wanted[topic] = int(count)
    return wanted


def subscriber_counts(node: SimNode, topics) -> dict[str, int]:
    """Matched subscriptions of this node's publishers, graph-wide counts for other topics."""
    own = {CLOCK.name: node.clock_pub, STATE.name: node.state_pub, GROUND_TRUTH.name: node.truth_pub}
    return {t: own[t].get_subscription_count() if t in own else node.count_subscribers(t)
            for t in topics}


def wait_for_graph(node: SimNode, executor) -> bool:
    """Spin until await_subscribers are there (and, in lock-step, a command publisher)."""
    cfg = node.cfg
    wanted = node.await_subscribers
    deadline = time.monotonic() + cfg["startup_timeout_s"]
    while rclpy.ok():
        counts = subscriber_counts(node, wanted)
        commander = cfg["clock_mode"] == "realtime" or node.command_sub.get_publisher_count() >= 1
        if commander and all(counts[t] >= n for t, n in wanted.items()):
            settle_end = time.monotonic() + cfg["startup_settle_s"]
            while time.monotonic() < settle_end:
                executor.spin_once(timeout_sec=settle_end - time.monotonic())
            return True
        if time.monotonic() > deadline:
            have = ", ".join(f"{t} {counts[t]} of {n}" for t, n in wanted.items())
            node.get_logger().error(
                f"graph not ready after {cfg['startup_timeout_s']} s: subscribers {have}; "
                f"/actuator/command publishers {node.command_sub.get_publisher_count()}")
            return False
        executor.spin_once(timeout_sec=0.05)
    return False


def run_lockstep(node: SimNode, executor) -> None:
    """Publish, wait for the answer (or time out), step; until finished."""
    timeout_s = node.cfg["lockstep_timeout_s"]
    next_log = node.cfg["progress_period_s"]
    serve = ServicePacer(executor)          # parameters and services answered while the run goes
    while rclpy.ok() and not node.finished():
        node.publish_state()
        waiting = time.monotonic()
        deadline = waiting + timeout_s
        while node.answered < node.sequence:
            remaining = deadline - time.monotonic()
            if remaining <= 0.0:
                node.stats["lockstep_timeouts"] += 1
                silent_s = time.monotonic() - node.last_owned_s
                if silent_s > node.cfg["peer_timeout_s"]:
                    raise PeerLost(f"no command of the actuators' owner for {silent_s:.1f} s (peer_timeout_s "
                                   f"{node.cfg['peer_timeout_s']:g}) at t = {node.plant.time_s:.3f} s: its "
                                   "controller is gone")
                node.get_logger().warning(
                    f"lock-step timeout: no command for state {node.sequence} within {timeout_s} s "
                    f"(t = {node.plant.time_s:.3f} s); zero torque once the newest command is "
                    f"{node.cfg['command_timeout_s']} s old")
                break
            node.commands.wait(remaining)
        node.answer_wait_s.append(time.monotonic() - waiting)
        node.advance()
        next_log = node.progress(next_log)
        serve()




REALTIME_PHASES = ("wake", "commands", "physics", "publish")


def run_realtime(node: SimNode, executor) -> None:
    """Wall-clock paced (rw_common.period_clock): at each control period drain commands, step, publish.

    Each deadline miss is counted with its cause (``miss_cause_<cause>``, period_clock's
    MISS_CAUSES) and put down to the longest of its phases (REALTIME_PHASES: wake-up latency,
    taking the commands, the physics steps, publishing), ``deadline_misses_<phase>``.
    """
    clock = PeriodClock(1.0 / node.cfg["control_rate_hz"], node.cfg["busy_wait_s"], node.commands.wait)
    node.jitter_s, node.work_s = clock.jitter_s, clock.work_s
    next_log = node.cfg["progress_period_s"]
    serve = ServicePacer(executor)          # after the period's work, in its slack
    node.publish_state()
    clock.start()
    while rclpy.ok() and not node.finished():
        marks = list(clock.wait())
        node.commands.wait(0.0)
        marks.append(time.monotonic())
        node.advance()
        marks.append(time.monotonic())
        node.publish_state()
        marks.append(end := time.monotonic())
        if clock.finish(end) is not None:
            spans = [b - a for a, b in zip(marks, marks[1:])]
            node.stats.update(clock.counts())
            node.stats[f"deadline_misses_{REALTIME_PHASES[spans.index(max(spans))]}"] += 1
        next_log = node.progress(next_log)
        serve()


def final_stats(node: SimNode) -> str:
    """The run statistics as a log line, written to stats_path when set; nothing before the run."""
    if not node.run_began:
        return "stopped before the run began"
    wall_s = time.monotonic() - node.start_wall_s
    stats = dict(node.stats, **node.gate.summary(), **node.signed.summary(),
                 **node.scheduling.as_stats(), **node.visuals.stats(),
                 sim_time_s=node.plant.time_s, wall_time_s=wall_s,
                 realtime_factor=node.plant.time_s / wall_s if wall_s > 0 else 0.0,
                 jitter_p50_ms=percentile_ms(node.jitter_s, 50),
                 jitter_p99_ms=percentile_ms(node.jitter_s, 99),
                 jitter_max_ms=percentile_ms(node.jitter_s, 100),
                 work_p50_ms=percentile_ms(node.work_s, 50),
                 work_p99_ms=percentile_ms(node.work_s, 99),
                 answer_wait_p50_ms=percentile_ms(node.answer_wait_s, 50),
                 answer_wait_p99_ms=percentile_ms(node.answer_wait_s, 99),
                 answer_wait_total_s=float(sum(node.answer_wait_s)))
    if node.cfg["stats_path"]:
        path = pathlib.Path(node.cfg["stats_path"])
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(json.dumps(stats, indent=1))
    return "run finished: " + ", ".join(
        f"{k}={v:.4g}" if isinstance(v, float) else f"{k}={v}" for k, v in stats.items())


def run(node: SimNode, executor) -> int:
    """Wait for the graph (exit code 1 if it never gets ready), then run the clock mode's loop."""
    if not wait_for_graph(node, executor):
        return 1
    node.get_logger().info(f"running {node.plant.name} in {node.cfg['clock_mode']} mode, "
                           f"{node.cfg['physics_rate_hz']:g} Hz physics, "
                           f"{node.cfg['control_rate_hz']:g} Hz state")
    node.start_wall_s = node.last_owned_s = time.monotonic()
    node.run_began = True
    (run_lockstep if node.cfg["clock_mode"] == "lockstep" else run_realtime)(node, executor)
    return 0


def main(args: list[str] | None = None) -> int:
    """Entry point: ``ros2 run rw_sim_node sim_node [--ros-args ...]``."""
    return run_node("sim_node", SimNode, run, final_stats, args,
                    lambda: node_help("rw_sim_node", "sim_node", __doc__, PARAMS, PARAMS_FILE))


if __name__ == "__main__":
    sys.exit(main())
