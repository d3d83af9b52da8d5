"""Rider node: publishes /rider/command at ``rate_hz`` from a scenario of package://rw_rider_node/config/scenarios.yaml.

``source: scenario`` publishes the scenario's demand (rw_rider_node.scenarios);
``source: external`` passes the newest steer angle of /rider/steer_demand (std_msgs/Float64,
rad, positive left) through, with the scenario's speed demand. That topic has one owner too
(below): the first publisher whose message decodes; another's demands are refused, counted and
named once. std_msgs/Float64 has no field for a signature, so the first publisher is trusted.

Timing (``clock_source``, rw_rider_node.schedule): ``state`` (the default) takes its clock
from the stamps of the plant's /vehicle/state, ``sim`` from /clock; either publishes on the 1 /
rate_hz grid of that plant time. ``wall`` publishes every 1 / rate_hz of the steady clock,
stamped with the node clock (sim time if use_sim_time is set, as rclpy's time source last saw
/clock). At clock reading t the rider sends the demand for t + ``lead_s``, stamped so (and
first the demand for t itself, so that t = 0 is covered). With lead_s = 1 / rate_hz the
command a lock-step state needs was published one rider period earlier: the controller (which
uses the command in force at the state's stamp, rw_controller_node.rider_buffer) then answers
without waiting for the rider to react to this period's reading. ``source: external`` refuses
lead_s > 0: a live demand cannot be published ahead of the moment it is given. On the plant's
clock (``state`` or ``sim``) the rider gives up (exit 3) once no reading came from its owner for
``peer_timeout_s`` (before the first one, ``startup_timeout_s`` more).

That clock's topic has one owner (rw_common.source_owner, by publisher GID): the publisher of
the first reading; another's readings are refused, counted and named once. A hand-over comes
once the owner's publisher left the graph, or to a new publisher that began at a run's start
(its first reading within ``clock_window_s`` of 0) once the owner has been silent for
``clock_restart_silence_s``: a plant restarted in a new process, whose clock the schedule then
follows from where it is. With ``message_key_file`` set (rw_common.signed_topics) the rider
commands are signed, and with ``clock_source: state`` so is its clock: a state without its
plant's signature is refused before it can own anything. /clock (rosgraph_msgs/Clock) has no
field for a signature, so ``clock_source: sim`` trusts whoever publishes it first.
"""

from __future__ import annotations

import dataclasses
import sys
import time
from collections.abc import Callable
from typing import Any

from rclpy.node import Node
from rosgraph_msgs.msg import Clock
from rw_interfaces.msg import RiderCommand, VehicleState
from std_msgs.msg import Float64, Header

from rw_common import cdr, messages
from rw_common.config import ConfigError
from rw_common.message_source import Taken, publisher_gid
from rw_common.owner_watch import OwnerWatch
from rw_common.period_clock import Ticks
from rw_common.signed_topics import SignedTopics
from rw_common.source_owner import MAX_SOURCES, SourceOwner
from rw_contract.topics import CLOCK, EXTERNAL_STEER, RIDER, STATE, Topic
from rw_common.node_support import EXECUTOR_PARAM, MESSAGE_KEY_PARAM, Param, node_help, publisher_qos, qos
from rw_common.node_support import (PeerLost, clock_mode_mismatch, declare_parameters, run_node,
                                    wait_matched)
from rw_common.subscription_wait import WaitSetOnly, spin_on_inputs
from rw_rider_node.scenarios import load_scenario
from rw_rider_node.schedule import RiderSchedule

PARAMS_FILE = "package://rw_rider_node/config/rider_node.yaml"
PARAMS = (
    Param("scenario", str, "scenario name in scenarios_path"),
    Param("scenarios_path", str, "YAML file of the scenarios (package://rw_rider_node/config/scenarios.yaml)"),
    Param("source", str, "scenario: the scenario's steer; external: /rider/steer_demand passed through",
          choices=("scenario", "external")),
    Param("rate_hz", float, "publication rate of /rider/command, Hz", 1.0, 1000.0),
    Param("lead_s", float, "publish at clock t the demand for t + lead_s, stamped so, s "
          "(0 with source external)", 0.0, 10.0),
    Param("clock_source", str, "state: publish on the grid of /vehicle/state's stamps (signed with "
          "message_key_file); sim: of /clock; wall: every 1 / rate_hz of the steady clock (not with "
          "use_sim_time)", choices=("state", "sim", "wall")),
    Param("await_subscribers", int, "matched /rider/command subscriptions to wait for before the "
          "first publication", 0, 16),
    Param("startup_timeout_s", float, "wall time to wait for them, s (then go on anyway, warned); "
          "clock_source state or sim: also added to peer_timeout_s before the first reading", 0.0, 600.0),
    Param("clock_mode", str, "clock_source state or sim: the plant's clock mode, whose QoS for that "
          "topic the rider subscribes with (lockstep: reliable; realtime: best-effort)",
          choices=("lockstep", "realtime")),
    Param("clock_window_s", float, "clock_source state or sim: a reading is taken only this far (s of "
          "plant time) after the last one taken (one forged far ahead silences nothing)", 0.001, 3600.0),
    Param("clock_resync_after", int, "clock_source state or sim: consecutive rider periods outside that "
          "window that move it (a restarted plant)", 2, 1000),
    Param("clock_restart_silence_s", float, "clock_source state or sim: after this long (wall s) without "
          "the owner's readings, a new publisher whose first reading was within clock_window_s of 0 "
          "(a run's start) takes the clock over (a plant restarted in a new process)", 0.01, 3600.0),
    Param("peer_timeout_s", float, "clock_source state or sim: wall time without the owner's readings "
          "after which the rider gives up (exit 3), s", 0.1, 3600.0),
    EXECUTOR_PARAM,
    MESSAGE_KEY_PARAM,
)


@dataclasses.dataclass(frozen=True)
class PlantClock:
    """Where a ``clock_source`` reads plant time: its topic and type, and the time in a message.

    ``read_as``: the leading part of the message that is decoded (its first field's type), whose
    ``time_of`` is the builtin_interfaces/Time. Of a state only the header is decoded (after the
    whole message's signature check): 2.5 us against 29 us for the motorcycle's whole state, so
    that a rider on a busy host keeps up with a best-effort plant (measured with timeit).
    """

    topic: Topic
    msg_class: type
    read_as: type
    reading: str                      # what one message is called in the log
    time_of: Callable[[Any], Any]


PLANT_CLOCKS = {"state": PlantClock(STATE, VehicleState, Header, "state", lambda m: m.stamp),
                "sim": PlantClock(CLOCK, Clock, Clock, "clock reading", lambda m: m.clock)}


class RiderNode(Node):
    """Publishes the rider's demand."""

    def __init__(self) -> None:
        super().__init__("rider_node")
        self.cfg = declare_parameters(self, PARAMS, PARAMS_FILE)
        try:
            self.scenario = load_scenario(self.cfg["scenario"], self.cfg["scenarios_path"])
        except ConfigError as exc:
            raise ConfigError(f"node rider_node: parameter scenario: {exc}") from None
        if self.cfg["source"] == "external" and self.cfg["lead_s"] > 0.0:
            raise ConfigError(f"node rider_node: parameter lead_s: {self.cfg['lead_s']!r} is not allowed "
                              "with source external (a live demand cannot be published ahead of the "
                              "moment it is given); set lead_s:=0.0 (package://rw_rider_node/config/rider_node.yaml)")
        self.clock = PLANT_CLOCKS.get(self.cfg["clock_source"])     # None: clock_source wall
        if self.clock is None and self.get_parameter("use_sim_time").value:
            raise ConfigError("node rider_node: parameter clock_source: 'wall' is not allowed with "
                              "use_sim_time true (its steady ticks would stamp with rclpy's last /clock "
                              "reading); use clock_source:=state (the plant's states) or clock_source:=sim "
                              "(/clock) (package://rw_rider_node/config/rider_node.yaml)")
        topic = self.clock.topic.name if self.clock else "wall clock"
        self.schedule = RiderSchedule(self.cfg["rate_hz"], self.cfg["lead_s"],
                                      max(1, round(self.cfg["clock_window_s"] * self.cfg["rate_hz"])),
                                      self.cfg["clock_resync_after"],
                                      lambda text: self.get_logger().warning(f"{topic} {text}",
                                                                             throttle_duration_sec=1.0))
        self.pub = self.create_publisher(RiderCommand, RIDER.name, publisher_qos(RIDER))
        self.signed = SignedTopics(self.cfg["message_key_file"], "rider_node", PARAMS_FILE,
                                   lambda kind, text: self.get_logger().warning(text))
        self.encode = cdr.codec(RiderCommand).encode
        self.sign = self.signed.signer(RIDER.name, lambda: publisher_gid(self.pub))
        self.external_steer_rad = 0.0
        self.inputs = []                          # the subscriptions (serve's loop waits on them)
        self.sourced_inputs = ()                  # taken with their publishers' GIDs
        if self.cfg["source"] == "external":
            self.steer_watch = OwnerWatch(self, EXTERNAL_STEER.name)
            self.steer_owner = SourceOwner("steer demand", EXTERNAL_STEER.name, self.steer_watch.say,
                                           self.steer_watch.source_name)
            self.steer_codec = cdr.codec(Float64)
            self.sourced_inputs = (self.create_subscription(Float64, EXTERNAL_STEER.name, self._on_external,
                                                            qos(EXTERNAL_STEER), raw=True,
                                                            callback_group=WaitSetOnly()),)
            self.inputs.extend(self.sourced_inputs)
        self.started_s, self.last_clock_s = time.monotonic(), None
        self.published = 0
        self.clock_starts: dict[bytes, bool] = {}   # other publishers: first reading a run's start?
        if self.clock is not None:
            self.clock_watch = OwnerWatch(self, topic)
            self.clock_owner = SourceOwner(self.clock.reading, topic, self.clock_watch.say,
                                           self.clock_watch.source_name)
            clock_qos = qos(self.clock.topic, self.cfg["clock_mode"] == "realtime")   # realtime: best-effort
            self.clock_codec = cdr.codec(self.clock.read_as)
            clock_sub = self.create_subscription(
                self.clock.msg_class, topic, self._on_clock, clock_qos, raw=True,
                callback_group=WaitSetOnly(), event_callbacks=clock_mode_mismatch(self, topic, PARAMS_FILE))
            self.sourced_inputs += (clock_sub,)
            self.inputs.append(clock_sub)
        else:
            self.ticks = Ticks(1.0 / self.cfg["rate_hz"], time.monotonic())   # steady-clock ticks

    def _on_external(self, taken: Taken) -> None:
        """A steer demand of publisher ``taken.gid``: the owner's is passed on, another's refused."""
        msg = self.signed.take(EXTERNAL_STEER.name, taken.data, taken.gid, self.steer_codec,
                               lambda: self.steer_watch.source_name(taken.gid))
        if msg is None:
            return
        self.steer_watch.check_source(self.steer_owner, taken.gid, time.monotonic())   # owner gone?
        if not self.steer_owner.admits(taken.gid):
            return
        self.steer_owner.claim(taken.gid)
        self.external_steer_rad = msg.data

    def _on_clock(self, taken: Taken) -> None:
        """A reading of the plant's clock from publisher ``taken.gid``.

        The owner's goes on the schedule, another's is refused; checked for its signature when it
        is a state and ``message_key_file`` is set.
        """
        now_s, owners, time_of = time.monotonic(), self.clock_owner, self.clock.time_of
        # a reading whose time lead_s on is no valid stamp is refused: the command would not encode
        msg = self.signed.take(self.clock.topic.name, taken.data, taken.gid, self.clock_codec,
                               lambda: self.clock_watch.source_name(taken.gid),
                               lambda m: messages.stamp_fits(time_of(m), self.cfg["lead_s"]))
        if msg is None:
            return
        now_ns = messages.stamp_ns(time_of(msg))
        if owners.owner is not None and taken.gid != owners.owner:
            self.clock_watch.check_source(owners, taken.gid, now_s)
            self._take_over_if_restarted(taken.gid, now_ns, now_s)
        if not owners.admits(taken.gid):
            return
        if owners.vacant and owners.owner not in (None, taken.gid):
            self.schedule.restart()              # a hand-over: a new plant, its clock from where it is
        owners.claim(taken.gid)
        self.last_clock_s = now_s
        self.publish(self.schedule.on_plant_clock(now_ns))

    def _take_over_if_restarted(self, gid: bytes, now_ns: int, now_s: float) -> None:
        """The owner lost when ``gid`` began at a run's start and the owner is silent (a restarted plant)."""
        if gid not in self.clock_starts and len(self.clock_starts) < MAX_SOURCES:
            self.clock_starts[gid] = now_ns <= self.cfg["clock_window_s"] * messages.NS_PER_S
        silent_s = now_s - self.last_clock_s
        if self.clock_starts.get(gid) and silent_s >= self.cfg["clock_restart_silence_s"]:
            self.clock_owner.lost(f"no {self.clock.topic.name} for {silent_s:.3g} s, and "
                                  f"{self.clock_watch.source_name(gid)} began at a run's start")

    def wall_tick(self) -> None:
        """``clock_source: wall``, after every wait: publish when a tick of 1 / rate_hz is due."""
        if self.ticks.due(time.monotonic()):
            self.publish(self.schedule.on_timer(self.get_clock().now().nanoseconds))

    def publish(self, due: list[tuple[int, int]]) -> None:
        """Send the (scenario time, stamp) pairs the schedule gave; the first waits for the subscribers."""
        if due and self.published == 0:
            self._await_subscribers()
        for scenario_ns, stamp_ns in due:
            self._send(scenario_ns, stamp_ns)

    def _await_subscribers(self) -> None:
        if not wait_matched(self.pub, self.cfg["await_subscribers"], self.cfg["startup_timeout_s"]):
            self.get_logger().warning(f"{self.pub.get_subscription_count()} of "
                                      f"{self.cfg['await_subscribers']} subscribers matched; publishing")

    def _send(self, scenario_ns: int, stamp_ns: int) -> None:
        """Publish the demand at scenario time scenario_ns, stamped stamp_ns (ns)."""
        demand = self.scenario.demand(scenario_ns / messages.NS_PER_S)
        if self.cfg["source"] == "external":
            demand = dataclasses.replace(demand, steer_angle_demand_rad=self.external_steer_rad)
        self.pub.publish(self.sign(self.encode(messages.rider_command(demand, stamp_ns / messages.NS_PER_S))))
        self.published += 1


def check_clock(node: RiderNode) -> None:
    """PeerLost when the owner's readings stayed away peer_timeout_s (startup_timeout_s more before any)."""
    limit = node.cfg["peer_timeout_s"] + (node.cfg["startup_timeout_s"] if node.last_clock_s is None else 0.0)
    since = node.last_clock_s if node.last_clock_s is not None else node.started_s
    if time.monotonic() - since > limit:
        raise PeerLost(f"no {node.clock.topic.name} from its owner for {time.monotonic() - since:.1f} s "
                       f"(peer_timeout_s {node.cfg['peer_timeout_s']:g}): the plant is gone")


def run_on_clock(node: RiderNode, executor) -> None:
    """``clock_source`` state or sim: wait on the subscriptions alone (rw_common.subscription_wait).

    The same callbacks as ``executor.spin()`` without its per-message rebuild of the node's
    whole wait set; a wait of one rider period with nothing lets the executor serve the rest.
    On a stop the readings already received are still answered (``drain``): the graph stops
    the rider as soon as the simulator ends, which could otherwise come between the last
    reading and its rider command.
    """
    spin_on_inputs(node, executor, 1.0 / node.cfg["rate_hz"], lambda: check_clock(node), drain=True)


def serve(node: RiderNode, executor) -> None:
    """Publish the scenario from the input-wait loop: on plant time, or on steady-clock ticks (wall)."""
    node.get_logger().info(f"scenario {node.scenario.name} ({node.cfg['source']}), "
                           f"{node.cfg['rate_hz']:g} Hz")
    if node.clock is not None:
        run_on_clock(node, executor)
    else:
        spin_on_inputs(node, executor, node.ticks.period_s, node.wall_tick,
                       due_in=lambda: node.ticks.due_in(time.monotonic()))


def last_words(node: RiderNode) -> str:
    """The node's final log line: what it published and what it refused."""
    clock = (f"{node.schedule.refused_readings} {node.clock.topic.name} readings refused, "
             f"{node.clock_owner.refused()} of other publishers, " if node.clock else "")
    steer = (f"{node.steer_owner.refused()} steer demands of other publishers, "
             if node.cfg["source"] == "external" else "")
    return f"stopping after {node.published} rider commands, {clock}{steer}{node.signed.text()}"


def main(args: list[str] | None = None) -> int:
    """Entry point: ``ros2 run rw_rider_node rider_node [--ros-args ...]``."""
    return run_node("rider_node", RiderNode, serve, last_words, args,
                    lambda: node_help("rw_rider_node", "rider_node", __doc__, PARAMS, PARAMS_FILE))


if __name__ == "__main__":
    sys.exit(main())
