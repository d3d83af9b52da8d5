"""Controller node: /vehicle/state + /rider/command in, /actuator/command + /controller/status out.

Wiring only: rw_controller_node.control_protocol.ControlProtocol decides which state is answered,
when and with what (lock-step rider coverage, realtime ticks, the state watchdog's safe ramp, plant
restarts, refused inputs); it runs the roll controller of ``controller_backend``: RollController
(the default, the reference) or its compiled twin (rw_controller_node.compiled_controller, the
in-process studies' default), the same outputs to rounding. This
node takes the states and rider commands raw with their publishers' GIDs (rw_common.message_source:
the protocol takes each stream from one owner; rw_common.owner_watch notices an owner that left
the graph; with ``message_key_file`` set, rw_common.signed_topics first refuses any without a
valid, fresh signature and signs the commands), decodes them through rw_common.cdr, hands them
to the protocol with the host's steady time, publishes its answers and logs its events (one
line per kind a second; ownership events each once). One loop waits on those two inputs alone
(rw_common.subscription_wait) and keeps the node's times on the steady clock between waits:
lock-step checks the rider timeout; realtime answers at ``control_rate_hz`` (the newest state,
or the watchdog's ramp to zero once it is stale: a dead plant). The executor serves the rest
(parameters, services) in the loop's slack. After SIGINT nothing is published and the node
exits 0.
"""

from __future__ import annotations

import sys
import time

from rclpy.impl.implementation_singleton import rclpy_implementation
from rclpy.node import Node
from rw_interfaces.msg import ActuatorCommand, ControllerStatus, RiderCommand, VehicleState

from rw_common import cdr, messages
from rw_common.config import ConfigError, load_yaml
from rw_common.message_source import Taken, publisher_gid
from rw_common.owner_watch import OwnerWatch
from rw_common.signed_topics import SignedTopics
from rw_common.period_clock import Ticks
from rw_contract.topics import COMMAND, RIDER, STATE, STATUS
from rw_common.node_support import (EXECUTOR_PARAM, MESSAGE_KEY_PARAM, SCHEDULING_PARAMS, Param, PeerLost,
                                    apply_scheduling, clock_mode_mismatch, declare_parameters, publisher_qos,
                                    qos, release_scheduling, run_node, node_help, wait_matched)
from rw_contract.windows import StampWindow
from rw_common.subscription_wait import WaitSetOnly, spin_on_inputs
from rw_controller_node.control_protocol import Answer, ControlProtocol, ProtocolTiming
from rw_controller_node.compiled_controller import BACKENDS, roll_controller
from rw_controller_node.controller import MODES, ControllerConfig
from rw_controller_node.rider_guard import RiderLimits
from rw_controller_node.watchdog import WatchdogLimits

PARAMS_FILE = "package://rw_controller_node/config/controller_node.yaml"
SAY_PERIOD_S = 1.0         # a protocol event of one kind is logged at most this often, s
PARAMS = (
    Param("controller_config", str, "YAML file of the roll controller (package://rw_controller_node/config/controller.yaml)"),
    Param("mode", str, "controller mode", choices=MODES),
    Param("actuator_profile", str, "actuator profile of controller_config; empty: the file's choice"),
    Param("controller_backend", str, "compiled: the generated step (one C call); python: RollController",
          choices=BACKENDS),
    Param("clock_mode", str, "lockstep: answer every state; realtime: timer at control_rate_hz",
          choices=("lockstep", "realtime")),
    Param("control_rate_hz", float, "controller rate in realtime mode, Hz", 1.0, 10000.0),
    Param("rider_period_s", float, "period of /rider/command (lock-step rider matching), s",
          1.0e-4, 10.0),
    Param("rider_timeout_s", float, "lock-step: wall time to wait for the rider command, s",
          1.0e-3, 60.0),
    Param("rider_buffer_depth", int, "rider commands held by stamp (more than the rider's "
          "lead_s / rider_period_s + 2)", 2, 1000),
    Param("rider_stamp_future_s", float, "a rider command stamped further ahead of the newest state is "
          "refused, s (more than the rider's lead_s)", 0.0, 60.0),
    Param("rider_stamp_max_age_s", float, "a rider command stamped longer before the newest state is "
          "refused, s", 0.0, 3600.0),
    Param("peer_timeout_s", float, "lock-step: wall time without a state after which the controller "
          "gives up (exit 3), s; before the first state startup_timeout_s more", 0.1, 3600.0),
    Param("watchdog_config", str, "YAML of the sensor-state watchdog (package://rw_controller_node/config/state_watchdog.yaml)"),
    Param("rider_max_steer_angle_rad", float, "largest accepted |rider steer angle demand|, rad "
          "(beyond: clamped and flagged)", 1.0e-3, 3.2),
    Param("rider_max_speed_m_s", float, "largest accepted rider speed demand, m/s", 0.0, 1000.0),
    Param("rider_max_steer_torque_n_m", float, "largest accepted |rider steer torque demand|, N m",
          0.0, 1.0e4),
    Param("await_subscribers", int, "matched /actuator/command subscriptions to wait for before the "
          "first command", 0, 16),
    Param("startup_timeout_s", float, "wall time to wait for them, s (then publish anyway, warned)",
          0.0, 600.0),
    EXECUTOR_PARAM,
    MESSAGE_KEY_PARAM,
    *SCHEDULING_PARAMS,
)


def stamp_ns(msg) -> int:
    """A message's header stamp in integer nanoseconds."""
    return msg.header.stamp.sec * messages.NS_PER_S + msg.header.stamp.nanosec


class ControllerNode(Node):
    """The contract topics around a ControlProtocol: decode, hand over with the steady time, publish."""

    def __init__(self) -> None:
        super().__init__("controller_node")
        self.cfg = cfg = declare_parameters(self, PARAMS, PARAMS_FILE)
        self.scheduling = apply_scheduling(self, cfg, PARAMS_FILE)
        self.lockstep = cfg["clock_mode"] == "lockstep"
        self.owner_watches = {topic: OwnerWatch(self, topic) for topic in (STATE.name, RIDER.name)}
        self.signed = SignedTopics(cfg["message_key_file"], "controller_node", PARAMS_FILE,
                                   lambda kind, text: self.owner_watches[STATE.name].say(kind, text, 0.0))
        try:
            self.protocol = ControlProtocol(
                self._new_controller, WatchdogLimits.from_config(load_yaml(cfg["watchdog_config"])),
                RiderLimits(cfg["rider_max_steer_angle_rad"], cfg["rider_max_speed_m_s"],
                            cfg["rider_max_steer_torque_n_m"]),
                ProtocolTiming(self.lockstep, cfg["rider_period_s"], cfg["rider_timeout_s"],
                               cfg["rider_buffer_depth"],
                               StampWindow(cfg["rider_stamp_future_s"], cfg["rider_stamp_max_age_s"])),
                say=self._say, name=lambda topic, source: self.owner_watches[topic].source_name(source))
        except (ConfigError, ValueError) as exc:
            raise ConfigError(f"node controller_node: {exc}") from None
        self.command_pub = self.create_publisher(ActuatorCommand, COMMAND.name, publisher_qos(COMMAND))
        self.status_pub = self.create_publisher(ControllerStatus, STATUS.name, publisher_qos(STATUS))
        self.state_codec, self.rider_codec = cdr.codec(VehicleState), cdr.codec(RiderCommand)
        self.encode_command, self.encode_status = (cdr.codec(c).encode for c in (ActuatorCommand,
                                                                                 ControllerStatus))
        self.sign_command = self.signed.signer(COMMAND.name, lambda: publisher_gid(self.command_pub))
        self.command_msg = messages.new_command(ActuatorCommand, plain=True)   # refilled every answer
        self.status_msg = messages.new_command(ControllerStatus, plain=True)
        mismatch = clock_mode_mismatch(self, STATE.name, PARAMS_FILE)
        realtime = not self.lockstep                  # a realtime plant offers its state best-effort
        group = WaitSetOnly()                         # the input wait's alone, taken with the GIDs
        self.inputs = [self.create_subscription(VehicleState, STATE.name, self._on_state,
                                                qos(STATE, realtime), raw=True, event_callbacks=mismatch,
                                                callback_group=group),
                       self.create_subscription(RiderCommand, RIDER.name, self._on_rider, qos(RIDER),
                                                raw=True, callback_group=group)]
        self.sourced_inputs = tuple(self.inputs)
        self.rider_check_period_s = cfg["rider_timeout_s"] / 4   # steady checks per timeout
        self.sequence = 0
        self.started_s = time.monotonic()
        self.last_state_s: float | None = None     # wall time of the newest state (lock-step peer timeout)
        self.ticks = Ticks(1.0 / cfg["control_rate_hz"], time.monotonic())   # realtime: steady s

    def destroy_node(self) -> None:
        """Leave the loop thread's real-time scheduling first (rw_common.scheduling.release)."""
        release_scheduling(self)
        super().destroy_node()

    def _new_controller(self):
        """The roll controller of the parameter files on ``controller_backend``, in its initial state."""
        config = ControllerConfig.from_config(self.cfg["controller_config"], mode=self.cfg["mode"],
                                              actuator_profile=self.cfg["actuator_profile"] or None)
        return roll_controller(config, self.cfg["controller_backend"])

    def _say(self, kind: str, text: str) -> None:
        """A protocol event as one warning, at most one a second per kind (every trip and recovery)."""
        self.owner_watches[STATE.name].say(kind, text, 0.0 if kind == "trip" else SAY_PERIOD_S)

    def _take(self, topic: str, taken: Taken, codec):
        """The message ``taken`` on ``topic``; None when its signature or bytes are refused (counted)."""
        watch = self.owner_watches[topic]
        return self.signed.take(topic, taken.data, taken.gid, codec, lambda: watch.source_name(taken.gid))

    def rejected_messages(self) -> int:
        """Inputs refused so far: by the protocol, and for their signatures or bytes."""
        return self.protocol.rejected_messages() + self.signed.refused()

    def _on_state(self, taken: Taken) -> None:
        msg, now = self._take(STATE.name, taken, self.state_codec), time.monotonic()
        if msg is None:
            return
        self.owner_watches[STATE.name].check_source(self.protocol.state_owner, taken.gid, now)
        self._send(self.protocol.on_state(taken.gid, msg.sequence, stamp_ns(msg),
                                          messages.sensor_readout(msg), now))
        if taken.gid == self.protocol.state_owner.owner:
            self.last_state_s = now                # the plant's (another publisher's keep nothing alive)

    def _on_rider(self, taken: Taken) -> None:
        msg = self._take(RIDER.name, taken, self.rider_codec)
        if msg is None:
            return
        self.owner_watches[RIDER.name].check_source(self.protocol.rider_owner, taken.gid, time.monotonic())
        self._send(self.protocol.on_rider(taken.gid, stamp_ns(msg), messages.rider_demand(msg)))

    def _check_rider_timeout(self) -> None:
        self._send(self.protocol.on_rider_check(time.monotonic()))

    def check_peer(self) -> None:
        """Lock-step: give up (PeerLost) once no state came for peer_timeout_s.

        Before the first state, startup_timeout_s more.
        """
        now, limit = time.monotonic(), self.cfg["peer_timeout_s"]
        since = self.last_state_s if self.last_state_s is not None else self.started_s
        if self.last_state_s is None:
            limit += self.cfg["startup_timeout_s"]
        if now - since > limit:
            since_what = "since the last one" if self.last_state_s else "since start"
            raise PeerLost(f"no {STATE.name} for {now - since:.1f} s ({since_what}; peer_timeout_s "
                           f"{self.cfg['peer_timeout_s']:g}): the plant is gone")

    def _lockstep_tick(self) -> None:
        self._check_rider_timeout()
        self.check_peer()

    def realtime_due_in(self) -> float:
        """Realtime: steady s until the next control tick."""
        return self.ticks.due_in(time.monotonic())

    def realtime_tick(self) -> None:
        """Realtime, after every wait: the control tick when due (at control_rate_hz; missed ones skipped)."""
        now = time.monotonic()
        if self.ticks.due(now):
            self._send(self.protocol.on_control_tick(now))

    def _send(self, answer: Answer | None) -> None:
        """Publish an answer as command and status; nothing once the context is shut down (SIGINT)."""
        if answer is None or not self.context.ok():
            return
        if self.sequence == 0 and not wait_matched(self.command_pub, self.cfg["await_subscribers"],
                                                   self.cfg["startup_timeout_s"]):
            self.get_logger().warning(f"{self.command_pub.get_subscription_count()} of "
                                      f"{self.cfg['await_subscribers']} command subscribers matched")
        self.sequence += 1
        out = answer.output
        try:
            self.command_pub.publish(self.sign_command(self.encode_command(messages.fill_actuator_command(
                self.command_msg, out.torques, self.sequence, answer.state_sequence, answer.t_s))))
            self.status_pub.publish(self.encode_status(messages.fill_controller_status(
                self.status_msg, out, answer.state_sequence, answer.t_s, self.rejected_messages())))
        except rclpy_implementation.RCLError:
            if self.context.ok():
                raise                                # a real failure, not the shutdown race


def run_lockstep(node: ControllerNode, executor) -> None:
    """Lock-step loop: wait on state and rider alone; when idle, let the executor serve the rest.

    The same callbacks as under ``executor.spin()``, without its per-message rebuild of the
    node's whole wait set (rw_common.subscription_wait); the rider timeout is checked after
    every wait, at least every quarter of ``rider_timeout_s``.
    """
    spin_on_inputs(node, executor, node.rider_check_period_s, node._lockstep_tick)


def run_realtime(node: ControllerNode, executor) -> None:
    """Realtime loop: wait on state and rider until the next tick is due (steady clock), then tick."""
    spin_on_inputs(node, executor, node.protocol.watchdog.limits.deadline_s, node.realtime_tick,
                   due_in=node.realtime_due_in)


def serve(node: ControllerNode, executor) -> None:
    """Answer states: the input-wait loop of the clock mode."""
    node.get_logger().info(f"mode {node.cfg['mode']}, {node.cfg['clock_mode']} trigger, "
                           f"{type(node.protocol.controller).__name__}")
    (run_lockstep if node.lockstep else run_realtime)(node, executor)


def last_words(node: ControllerNode) -> str:
    """The node's final log line: what it published and what its protocol refused or replaced."""
    c = node.protocol.counters
    return (f"stopping: {node.sequence} commands, {node.rejected_messages()} rejected messages "
            f"({node.signed.text()}), "
            f"{c.rider_waits} states waited for their rider command, {c.stale_rider_answers} stale-rider "
            f"answers, {c.safe_commands} safe (watchdog) commands, {c.plant_restarts} plant restarts, "
            f"{c.state_resyncs} state resyncs, "
            f"{c.rejected_rider_stamp} rider commands refused for their stamps, "
            f"{node.protocol.stale_state.trips} stale-state trips")


def main(args: list[str] | None = None) -> int:
    """Entry point: ``ros2 run rw_controller_node controller_node [--ros-args ...]``."""
    return run_node("controller_node", ControllerNode, serve, last_words, args,
                    lambda: node_help("rw_controller_node", "controller_node", __doc__, PARAMS, PARAMS_FILE))


if __name__ == "__main__":
    sys.exit(main())
