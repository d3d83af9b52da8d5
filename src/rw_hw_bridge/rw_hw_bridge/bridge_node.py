"""ROS 2 bridge to a HIL device over UDP frames: a drop-in replacement of the simulator node.

Publishes /vehicle/state (rw_interfaces/VehicleState) for every sensor frame of the device
and forwards /actuator/command (rw_interfaces/ActuatorCommand) as torque-command frames,
with the topic names, types and QoS of rw_common.node_support (the simulator's contract).
As the simulator, with ``message_key_file`` set (rw_common.signed_topics) it signs the states
and refuses a command without a valid, fresh signature before it is decoded or owns anything.
Commands pass rw_common.command_gate as in the simulator: one owner by publisher GID (others
refused, named once; a hand-over once the owner's publisher left the graph), numbers within
``sequence_window``, a per-source rate limit, an answered state this bridge published at most
``command_timeout_s`` ago (a backlog queued while it stalled, or a controller fallen behind,
never reaches the device), or one whose device time still stands (a device frozen until armed
has not left it), and
plausibility (beyond it: a fault, zero torque is forwarded instead); of the commands one take
of the reader finds queued only the newest is forwarded (the others counted as superseded);
when no command arrived for ``command_timeout_s`` it sends zero-torque commands (safe hold),
and while the device is silent (no sensor frame for ``sensor_timeout_s``) it sends zero torque
in place of the controller's commands, which answer states that stopped coming.
Counters go to /diagnostics (diagnostic_msgs/DiagnosticArray). Sensor frames are taken from
the device's address and port only, signed with the link key where one is set or required
(rw_common.udp_link.link_security, ``link_auth``, ``link_key_file``), and numbered within
``sequence_window`` of the last one (a rebooted device counting from 1 again is followed after
``sequence_resync_after`` consecutive frames, or at once after it was silent); command
frames go out signed.

Stamps: with ``publish_clock`` the device time (frame timestamp) as is, and /clock is
published from it before each state, exactly as the simulator does, so a graph running on
sim time runs unchanged. Without it, device time shifted by a constant offset so that the
first frame carries the node clock's time of its arrival (the offset is taken again when
the device restarts, i.e. its sequence goes back). UDP receive runs on its own thread; the main
thread waits on /actuator/command alone (rw_common.subscription_wait, taken with the GIDs) and
runs the watchdog and diagnostics when they are due.

    ros2 run rw_hw_bridge bridge_node [--ros-args -p device_host:=... ...]
"""

from __future__ import annotations

import json
import math
import pathlib
import select
import socket
import sys
import threading
import time

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rclpy._rclpy_pybind11 import RCLError
from rclpy.node import Node
from rosgraph_msgs.msg import Clock
from rw_interfaces.msg import ActuatorCommand, VehicleState

from rw_common import cdr, messages
from rw_contract.topics import CLOCK, COMMAND, STATE
from rw_common.node_support import (SCHEDULING_PARAMS, EXECUTOR_PARAM, MESSAGE_KEY_PARAM, Param,
                                    apply_scheduling, declare_parameters, node_help, qos, release_scheduling,
                                    run_node)
from rw_contract.signals import ActuatorTorques
from rw_contract import link_frames
from rw_contract.link_auth import LINK_ID_BRIDGE, LINK_ID_DEVICE
from rw_contract.windows import AHEAD, OLD, RESYNCED, SequenceWindow
from rw_common.command_gate import APPLY, REFUSED, CommandGate, GateConfig
from rw_common.command_guard import TorqueLimits
from rw_common.command_hold import CommandHold
from rw_common.command_intake import command_to_judge
from rw_common.config import ConfigError
from rw_common.message_source import Taken, publisher_gid
from rw_common.owner_watch import OwnerWatch
from rw_common.signed_topics import SignedTopics
from rw_common.subscription_wait import WaitSetOnly, spin_on_inputs
from rw_common.udp_link import LINK_AUTH, Impairment, UdpEndpoint, ipv4_address, link_security

PARAMS_FILE = "package://rw_hw_bridge/config/bridge_node.yaml"
PARAMS = (
    Param("device_host", str, "IPv4 address of the device, or a name resolved once at start (sensor "
          "frames come from, commands go to it)"),
    Param("device_port", int, "UDP port of the device", 1, 65535),
    Param("bridge_host", str, "IPv4 address this bridge binds to, or a name resolved once at start"),
    Param("bridge_port", int, "UDP port this bridge binds to (0: any)", 0, 65535),
    Param("publish_clock", bool, "publish /clock from device time and stamp states with it"),
    Param("command_timeout_s", float, "no /actuator/command for this long (s): send zero torque",
          0.001, 10.0),
    Param("sensor_timeout_s", float, "no sensor frame for this long (s): the device is reported silent",
          0.001, 10.0),
    Param("watchdog_period_s", float, "period of the stale-command check and zero-torque resend, s",
          0.001, 1.0),
    Param("diagnostics_period_s", float, "period of the /diagnostics counters, s", 0.05, 60.0),
    Param("limit_reaction_wheel_n_m", float, "largest plausible |reaction-wheel torque|, N m "
          "(beyond: a fault, zero torque)", 0.001, 1.0e5),
    Param("limit_steer_n_m", float, "largest plausible |steer torque|, N m", 0.001, 1.0e5),
    Param("limit_drive_n_m", float, "largest plausible |drive torque|, N m", 0.001, 1.0e5),
    Param("sequence_window", int, "command and sensor frame numbers accepted after the last one", 1, 10000),
    Param("sequence_resync_after", int, "consecutive numbers outside the window that resynchronise it",
          2, 1000),
    Param("command_rate_limit_hz", float, "most /actuator/command per second from one publisher", 1.0, 1.0e6),
    Param("command_burst", float, "commands one publisher may send at once above that rate", 1.0, 1.0e5),
    Param("link_auth", str, "auto: sign the frames when a key is set, require one off loopback; "
          "required; unsigned", choices=LINK_AUTH),
    Param("link_key_file", str, "key of the HIL link shared with the device (python -m "
          "rw_contract.link_auth new FILE); '': none"),
    EXECUTOR_PARAM,
    MESSAGE_KEY_PARAM,
    Param("report_path", str, "JSON file the counters are written to at exit; empty: none"),
    Param("inject_delay_s", float, "fault injection: extra delay of command datagrams, s", 0.0, 10.0),
    Param("inject_jitter_s", float, "fault injection: uniform extra delay in [0, jitter], s", 0.0, 10.0),
    Param("inject_drop_fraction", float, "fault injection: fraction of command datagrams dropped", 0.0, 1.0),
    Param("inject_seed", int, "fault injection: seed of the drop/jitter draws", 0, 2 ** 31 - 1),
    *SCHEDULING_PARAMS,
)
DIAGNOSTICS_TOPIC = "/diagnostics"
WAKE_BYTES = 64
LATENCY_RING = 4096          # states remembered for the state -> command latency
# Logged once: the first command forwarded (the loop is closed), and the first held at zero in
# each silence of the device (rw_studies.hil_run waits for these lines).
FORWARDED_LOG = "first controller command forwarded to the device"
HELD_LOG = "device silent"


class BridgeNode(Node):
    """UDP frames <-> the plant topic contract, with a stale-command watchdog and counters."""

    def __init__(self) -> None:
        """Declare the parameters, bind the UDP link and start the receive thread."""
        super().__init__("bridge_node")
        p = declare_parameters(self, PARAMS, PARAMS_FILE)
        self.scheduling = apply_scheduling(self, p, PARAMS_FILE)
        limits = TorqueLimits(p["limit_reaction_wheel_n_m"], p["limit_steer_n_m"], p["limit_drive_n_m"])
        where = "node bridge_node: parameter"
        here = (ipv4_address(p["bridge_host"], f"{where} bridge_host"), p["bridge_port"])
        device = (ipv4_address(p["device_host"], f"{where} device_host"), p["device_port"])
        try:
            self.signer, self.verifier = link_security(p["link_auth"], p["link_key_file"], here, device,
                                                       LINK_ID_BRIDGE, LINK_ID_DEVICE,
                                                       f"node bridge_node (set it in {PARAMS_FILE})")
        except ConfigError as exc:
            raise ConfigError(str(exc)) from None
        self.link = UdpEndpoint(here, device, Impairment(p["inject_delay_s"], p["inject_jitter_s"],
                                                         p["inject_drop_fraction"], p["inject_seed"]))
        self.owners = OwnerWatch(self, COMMAND.name)
        self.signed = SignedTopics(p["message_key_file"], "bridge_node", PARAMS_FILE,
                                   lambda kind, text: self.owners.say(kind, text, 0.0))
        self.gate = CommandGate(limits, GateConfig(p["sequence_window"], p["sequence_resync_after"],
                                                   p["command_rate_limit_hz"], p["command_burst"]),
                                say=self.owners.say, name=self.owners.source_name)
        self.frames = SequenceWindow(p["sequence_window"], p["sequence_resync_after"])
        self.hold = CommandHold(p["command_timeout_s"], say=lambda text: self.owners.say("hold", text, 0.0),
                                what="stale-command hold")
        self.rejected_frames = link_frames.RejectCounter(say=lambda text: self.owners.say("frame", text, 0.0))
        self.implausible_commands = 0
        self.states_published = 0
        self.commands_forwarded = 0
        self.commands_superseded = 0            # admitted, then replaced by a newer one of the same take
        self._pending: tuple | None = None      # the take's newest admitted command (forward_newest)
        self.commands_held_device_silent = 0    # controller commands replaced by zero: device silent
        self.safe_commands_sent = 0
        self._device_sequence = 0
        # ring: state sequence -> (sequence, publish time (monotonic s), device time (s), stream)
        self._published_at: dict[int, tuple[int, float, float, int]] = {}
        self._stream = 0                        # device streams seen (a restart or a silence starts one)
        self._newest = (0, 0.0, 0.0, 0)         # the newest state published, as in the ring
        self._latency_s: list[float] = []                       # state published -> its command back
        self.sensor_timeout_s = p["sensor_timeout_s"]
        self._last_frame_s: float | None = None
        self.device_silent = False
        self.device_silent_events = 0
        self._held_logged_event = 0            # the silence whose first held command was logged
        self._command_sequence = 0
        self._offset_ns: int | None = None
        self._lock = threading.Lock()          # the link's send queue: executor and receive thread
        self._wake_r, self._wake_w = socket.socketpair()
        self._wake_r.setblocking(False)
        self._running = True
        self.report_path = p["report_path"]
        self.cfg = p                            # run_node reads cfg["executor"]
        self.publish_clock = p["publish_clock"]
        # a realtime plant: its sensor topics best-effort, as the simulator's in realtime mode
        self.clock_pub = (self.create_publisher(Clock, CLOCK.name, qos(CLOCK, realtime=True))
                          if self.publish_clock else None)
        self.state_pub = self.create_publisher(VehicleState, STATE.name, qos(STATE, realtime=True))
        self.diag_pub = self.create_publisher(DiagnosticArray, DIAGNOSTICS_TOPIC, 10)
        self.command_sub = self.create_subscription(ActuatorCommand, COMMAND.name, self.on_command,
                                                    qos(COMMAND), raw=True, callback_group=WaitSetOnly())
        self.command_codec = cdr.codec(ActuatorCommand)
        self.encode_state = cdr.codec(VehicleState).encode
        self.sign_state = self.signed.signer(STATE.name, lambda: publisher_gid(self.state_pub))
        self.inputs = [self.command_sub]                 # waited on by spin_on_inputs, with GIDs
        self.sourced_inputs = (self.command_sub,)
        self.watchdog_period_s, self.diagnostics_period_s = p["watchdog_period_s"], p["diagnostics_period_s"]
        self._watchdog_due_s = self._diagnostics_due_s = time.monotonic()
        self._thread = threading.Thread(target=self._receive_loop, name="udp_rx", daemon=True)
        self._thread.start()
        self.get_logger().info(f"bridging {self.link.address} <-> device {self.link.peer} "
                               f"({'signed' if self.signer else 'unsigned'} frames)")

    def after_wait(self) -> None:
        """After every wait on the commands: the watchdog and the diagnostics when due."""
        now = time.monotonic()
        if now >= self._watchdog_due_s:
            self._watchdog_due_s = now + self.watchdog_period_s
            self.on_watchdog()
        if now >= self._diagnostics_due_s:
            self._diagnostics_due_s = now + self.diagnostics_period_s
            self.publish_diagnostics()

    # ------------------------------------------------------------------ device -> ROS
    def _receive_loop(self) -> None:
        while self._running:
            with self._lock:
                due = self.link.next_due_s()
            timeout = 0.1 if due is None else max(0.0, due - time.monotonic())
            ready, _, _ = select.select([self.link.fileno(), self._wake_r], [], [], timeout)
            if self._wake_r in ready:
                self._drain_wake()
            with self._lock:
                self.link.service()
            if self.link.fileno() in ready:
                try:
                    for data in self.link.receive():
                        self._on_datagram(data)
                except RCLError:
                    if self.context.ok():
                        raise
                    return                                  # shutting down: the context is gone

    def _drain_wake(self) -> None:
        try:
            while self._wake_r.recv(WAKE_BYTES):
                pass
        except (BlockingIOError, OSError):
            pass

    def _on_datagram(self, data: bytes) -> None:
        frame = self.rejected_frames.decode(data, self.verifier)
        if frame is None:
            return
        if not isinstance(frame, link_frames.SensorFrame):
            self.rejected_frames.count("direction")     # a command frame sent to the bridge
            return
        r = frame.readout
        values = (*r.orientation_xyzw, *r.angular_velocity_rad_s, *r.linear_acceleration_m_s2,
                  *r.joint_positions, *r.joint_velocities, r.forward_speed_m_s)
        if not all(math.isfinite(v) for v in values):
            self.rejected_frames.count("nonfinite")       # never republished: the controller goes stale
            return
        stamp_ns = round(frame.stamp_s * link_frames.NS_PER_S)
        if self.device_silent:
            # the old stream is gone: a rebooted device starts anew
            self.frames.reset()
        previous = self.frames.last
        verdict = self.frames.check(frame.sequence)
        if verdict in (OLD, AHEAD):
            self.rejected_frames.count(f"sequence_{verdict}")
            return
        if verdict == RESYNCED or (previous is not None and frame.sequence <= previous):
            self.get_logger().warning(f"sensor frames resynchronised to {frame.sequence} (after {previous}): "
                                      "the device restarted")
            self._offset_ns = None                       # device restarted
        elif previous is None and self._device_sequence > 0:
            self._offset_ns = None                       # back after silence: a new stream
        if self._offset_ns is None:
            self._offset_ns = 0 if self.publish_clock else self.get_clock().now().nanoseconds - stamp_ns
            self._stream += 1
        self._device_sequence = frame.sequence
        self._last_frame_s = time.monotonic()
        self.states_published += 1
        self._newest = (self.states_published, time.monotonic(), frame.stamp_s, self._stream)
        self._published_at[self.states_published % LATENCY_RING] = self._newest
        readout = frame.readout
        t_s = (stamp_ns + self._offset_ns) / link_frames.NS_PER_S
        msg = messages.vehicle_state(readout, self.states_published)
        msg.header.stamp = msg.imu.header.stamp = msg.joints.header.stamp = messages.stamp(t_s)
        if self.clock_pub is not None:
            self.clock_pub.publish(Clock(clock=msg.header.stamp))
        self.state_pub.publish(self.sign_state(self.encode_state(msg)))

    # ------------------------------------------------------------------ ROS -> device
    def on_command(self, taken: Taken) -> None:
        """Judge one command (rw_common.command_gate), hold it and forward it (zero torque for a fault)."""
        now = time.monotonic()
        msg = command_to_judge(self.gate, self.signed, self.command_codec, taken.data, taken.gid, now,
                               lambda: self.owners.source_name(taken.gid),
                               lambda: self.owners.check_source(self.gate.owners, taken.gid, now))
        if msg is None:
            return
        sent = self._published(msg.state_sequence)
        verdict = self.gate.judge(taken.gid, msg.sequence, messages.torques(msg),
                                  self._objection(msg.state_sequence, sent, now))
        if sent is not None:
            self._latency_s.append(now - sent[1])   # refused late answers too: a stall shows in the maximum
        if verdict.kind == REFUSED:
            return
        if verdict.kind == APPLY:
            self.hold.accept(verdict.torques, now)
        else:
            self.implausible_commands += 1
            self.hold.safe_stop(now, verdict.reason)
        held = self.device_silent     # answers to states that stopped coming: hold safe instead
        if held:
            self.commands_held_device_silent += 1
            if self._held_logged_event != self.device_silent_events:
                self._held_logged_event = self.device_silent_events
                self.get_logger().warn(f"{HELD_LOG}: controller commands held at zero torque")
        if self._pending is not None:
            self.commands_superseded += 1
        self._pending = (ActuatorTorques() if held else verdict.torques, held, msg.state_sequence,
                         messages.seconds(msg.header.stamp), msg.sequence)

    def forward_newest(self) -> None:
        """After a take of commands: send its newest admitted one (zero torque while the device is silent).

        A take holds several commands only when they queued (a stall of this process, a burst);
        the older ones would reach the device microseconds before the newest replaced them, so
        they are counted (``commands_superseded``) and not sent.
        """
        if self._pending is None:
            return
        torques, held, state_sequence, stamp_s, sequence = self._pending
        self._pending = None
        self._command_sequence += 1
        self._send(torques, state_sequence, stamp_s)
        if held:
            return
        if self.commands_forwarded == 0:
            self.get_logger().info(f"{FORWARDED_LOG} (command {sequence})")
        self.commands_forwarded += 1

    def _published(self, state_sequence: int) -> tuple[int, float, float, int] | None:
        """The ring's entry of state ``state_sequence`` (see _published_at); None when not known."""
        sent = self._published_at.get(state_sequence % LATENCY_RING)
        return sent if sent is not None and sent[0] == state_sequence else None

    def _objection(self, state_sequence: int, sent: tuple | None, now: float) -> str:
        """Why a command answering ``state_sequence`` (ring entry ``sent``) is refused; '' when it is not.

        A state not yet published, one of the device's previous stream, or one published more
        than ``command_timeout_s`` ago (a backlog after a stall of this process, or a controller
        that fell behind): forwarding it would apply torque computed for a state the device has
        long left. Except when the device has not left it: its newest state, published at most
        ``command_timeout_s`` ago, carries the same device time (a device holding its plant frozen
        until armed, ``start_on_first_command``, however late the first answer comes). Unless
        the device is silent: then every command is held at zero anyway
        (``commands_held_device_silent``).
        """
        if state_sequence > self.states_published:
            return f"answers state {state_sequence}, newest published {self.states_published}"
        if self.device_silent:
            return ""
        if sent is None:
            return f"answers state {state_sequence}, published before the newest {LATENCY_RING} states"
        newest, timeout_s = self._newest, self.hold.timeout_s
        if sent[3] != newest[3]:
            return f"answers state {state_sequence} of the device's previous stream (it restarted since)"
        age_s = now - sent[1]
        frozen = newest[2] == sent[2] and now - newest[1] <= timeout_s
        if age_s > timeout_s and not frozen:
            return (f"answers state {state_sequence} published {1e3 * age_s:.1f} ms ago, more than "
                    f"command_timeout_s {timeout_s} s")
        return ""

    def on_watchdog(self) -> None:
        """While commands are stale, send zero torque so the device holds safe.

        Only once a controller command has been forwarded: before that the device holds zero
        anyway, and a zero command would arm a device waiting for its controller.
        """
        now = time.monotonic()
        torques = self.hold.torques(now)
        if self.hold.trip.active:
            self.owners.check_owner(self.gate.owners, now)
        silent = self._last_frame_s is not None and now - self._last_frame_s > self.sensor_timeout_s
        if silent and not self.device_silent:
            self.device_silent_events += 1
            self.get_logger().error(f"no sensor frame from the device for {self.sensor_timeout_s} s; "
                                    "no /vehicle/state until it is back (commands held at zero)")
        if self.device_silent and not silent:
            self.get_logger().warning(f"the device is back after {self.device_silent_events} silence(s)")
        self.device_silent = silent
        if self.hold.stale(now) and self._device_sequence > 0 and self.commands_forwarded > 0:
            self._command_sequence += 1
            self._send(torques, 0, self.get_clock().now().nanoseconds / link_frames.NS_PER_S)
            self.safe_commands_sent += 1

    def _send(self, torques: ActuatorTorques, state_sequence: int, stamp_s: float) -> None:
        data = link_frames.encode_command(self._command_sequence, stamp_s, state_sequence, torques,
                                          self.signer)
        with self._lock:
            self.link.send(data)
        self._wake_w.send(b"\0")

    # ------------------------------------------------------------------ reporting
    def destroy_node(self) -> None:
        """Stop the link, leave real-time scheduling (rw_common.scheduling.release), destroy."""
        self.close()
        release_scheduling(self)
        super().destroy_node()

    def counters(self) -> dict[str, float]:
        """Every counter by name, and the controller's answer latency (state out -> its command in)."""
        c = self.link.counters
        out = {"states_published": self.states_published, "commands_forwarded": self.commands_forwarded,
               "safe_commands_sent": self.safe_commands_sent,
               "commands_held_device_silent": self.commands_held_device_silent,
               "commands_superseded": self.commands_superseded,
               "stale_command_events": self.hold.stale_events,
               "implausible_commands": self.implausible_commands, **self.gate.summary(),
               **self.signed.summary(),
               "rejected_frames": self.rejected_frames.total, "refused_address": c.refused_address,
               "device_silent_events": self.device_silent_events, "link_dropped_injected": c.dropped,
               "link_sent": c.sent, "link_send_errors": c.send_errors}
        out.update({f"rejected_frames_{k}": v for k, v in self.rejected_frames.counts.items()})
        if self._latency_s:
            lat = sorted(self._latency_s)
            for name, q in (("p50", 0.5), ("p99", 0.99), ("max", 1.0)):
                index = min(len(lat) - 1, int(q * len(lat)))
                out[f"controller_latency_{name}_ms"] = round(1e3 * lat[index], 3)
        return out

    def publish_diagnostics(self) -> None:
        """Counters and the command-link state as one DiagnosticStatus on /diagnostics."""
        now = time.monotonic()
        stale = self.hold.stale(now)
        status = DiagnosticStatus(name="rw_hw_bridge: device link", hardware_id=f"{self.link.peer}")
        if self.device_silent:
            status.level, status.message = DiagnosticStatus.ERROR, "device silent: no sensor frames"
        elif stale:
            status.level, status.message = DiagnosticStatus.WARN, "commands stale: holding zero torque"
        else:
            status.level = DiagnosticStatus.WARN if self.rejected_frames.total else DiagnosticStatus.OK
            status.message = "commands fresh"
        status.values = [KeyValue(key=k, value=str(v)) for k, v in self.counters().items()]
        array = DiagnosticArray(status=[status])
        array.header.stamp = self.get_clock().now().to_msg()
        self.diag_pub.publish(array)

    def close(self) -> None:
        """Stop the receive thread and close the socket."""
        self._running = False
        self._wake_w.send(b"\0")
        self._thread.join(timeout=1.0)
        self.link.close()


def final_report(node: BridgeNode) -> str:
    """The counters as a log line, written to report_path when set."""
    if node.report_path:
        pathlib.Path(node.report_path).write_text(json.dumps(node.counters()))
    return f"counters: {node.counters()}"


def main(argv: list[str] | None = None) -> int:
    """Executable ``bridge_node``."""
    return run_node("bridge_node", BridgeNode, serve, final_report, argv,
                    lambda: node_help("rw_hw_bridge", "bridge_node", __doc__, PARAMS, PARAMS_FILE))


def serve(node: BridgeNode, executor) -> None:
    """Wait on the commands (with their GIDs): a take's newest forwarded; watchdog, diagnostics."""
    spin_on_inputs(node, executor, node.watchdog_period_s, node.after_wait,
                   after_take=node.forward_newest)


if __name__ == "__main__":
    sys.exit(main())
