"""Fault injector: forged messages on the contract's topics, from a publisher of its own.

    python -m helpers.injector REPORT.json [--at-state N] [--early-publishers] ATTACK...

waits until its writers matched the readers of the simulator, the controller and every other
reader of their topics, then until /vehicle/state reaches sequence N (reliable or best-effort:
both are subscribed), then runs each ATTACK in order, and stays (as an intruder would) until
SIGINT or SIGTERM, when it writes REPORT.json ({"sent": {attack: count}, "first_state": N seen}). With
``--early-publishers`` it offers a reliable /clock and a reliable /vehicle/state from the start
(before the plant's). ATTACKs:

  command:SEQ:STATE_SEQ:TORQUE[:COUNT]   ActuatorCommand(s) numbered SEQ.. answering STATE_SEQ
                                          (``next``: the newest state seen + 1), reaction-wheel TORQUE N m
  flood:HZ:SECONDS                       ActuatorCommands at HZ for SECONDS, numbered from 2^63,
                                          each answering the newest state seen, 1e6 N m
  rider:STAMP_S[:COUNT]                  RiderCommand(s) stamped STAMP_S with a 0.3 rad steer demand
                                          (+STAMP_S: that long after the newest state seen)
  clock:SECONDS                          one /clock reading of SECONDS (lock-step QoS; +SECONDS: that far
                                          ahead of the newest state), once its publisher matched the /clock
                                          subscribers
  short:TOPIC                            8 bytes (a CDR header and 4 zero bytes) on command, rider,
                                          state or clock: not a message of its type
  state:SEQ                              the newest VehicleState seen, renumbered SEQ and stamped
                                          FORGED_STATE_LEAD_S later (lock-step QoS), once its
                                          publisher matched the state subscribers; state:same: that
                                          state unchanged (signature included), relayed
"""

import json
import signal
import sys
import time

import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.signals import SignalHandlerOptions
from rosgraph_msgs.msg import Clock
from rw_interfaces.msg import ActuatorCommand, RiderCommand, VehicleState

from rw_common import messages
from rw_common.node_support import end_ros, publisher_qos, qos
from rw_contract.signals import RiderDemand
from rw_contract.topics import CLOCK, COMMAND, RIDER, STATE


SHORT_MESSAGE = b"\x00\x01\x00\x00" + bytes(4)   # little-endian CDR header, then too few bytes for any type
FORGED_STATE_LEAD_S = 0.05     # a forged state is stamped this much after the newest real one, s
VICTIMS = ("sim_node", "controller_node")   # the readers of /actuator/command and /rider/command attacked
MATCH_TIMEOUT_S = 10.0         # wall time for a lazily created publisher to match its readers
STOP: list[bool] = []    # set by SIGINT / SIGTERM: every loop here ends (no rclpy signal handlers, as the
                          # nodes and helpers.state_probe: rclpy's would shut the context down under a spin)


class Injector:
    """One node publishing forged commands and rider demands, watching the states."""

    def __init__(self) -> None:
        self.node = rclpy.create_node("intruder")
        self.executor = SingleThreadedExecutor()
        self.executor.add_node(self.node)
        self.command_pub = self.node.create_publisher(ActuatorCommand, COMMAND.name, publisher_qos(COMMAND))
        self.rider_pub = self.node.create_publisher(RiderCommand, RIDER.name, qos(RIDER))
        self.newest_state = 0
        self.newest_state_msg = None
        self.lazy_pubs: dict[str, object] = {}   # topic -> publisher, created by the first attack on it
        for realtime in (False, True):
            self.node.create_subscription(VehicleState, STATE.name, self._on_state, qos(STATE, realtime))
        self.sent: dict[str, int] = {}

    def _on_state(self, msg) -> None:
        if msg.sequence > self.newest_state:
            self.newest_state, self.newest_state_msg = msg.sequence, msg

    def victims_matched(self) -> bool:
        """The command writer matched the plant's reader, the rider writer the controller's.

        And each matched every other reader of its topic that the graph shows.
        """
        for pub, topic, victim in zip((self.command_pub, self.rider_pub), (COMMAND, RIDER), VICTIMS):
            readers = self.node.get_subscriptions_info_by_topic(topic.name)
            if victim not in {r.node_name for r in readers} or pub.get_subscription_count() < len(readers):
                return False
        return True

    def spin_for(self, seconds: float) -> None:
        end = time.monotonic() + seconds
        while time.monotonic() < end and not STOP:
            self.executor.spin_once(timeout_sec=max(0.0, min(0.01, end - time.monotonic())))

    def command(self, sequence: int, state_sequence: int, torque_n_m: float) -> None:
        msg = ActuatorCommand(sequence=sequence, state_sequence=state_sequence,
                              reaction_wheel_torque_n_m=torque_n_m)
        self.command_pub.publish(msg)

    def forge_state(self, sequence: int | None) -> int:
        """Publish the newest state seen as state ``sequence``, stamped FORGED_STATE_LEAD_S later.

        None: publish it unchanged (a relay).
        """
        msg = self.newest_state_msg
        if sequence is None:
            self.lazy_publisher(VehicleState, STATE).publish(msg)
            return 1
        msg.sequence = sequence
        stamp_ns = msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec + round(FORGED_STATE_LEAD_S * 1e9)
        msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(stamp_ns, 10**9)
        self.lazy_publisher(VehicleState, STATE).publish(msg)
        return 1

    def lazy_publisher(self, msg_type, topic):
        """A publisher of ``topic`` (lock-step QoS), created on first use and matched to its readers."""
        if topic.name not in self.lazy_pubs:
            pub = self.node.create_publisher(msg_type, topic.name, qos(topic, False))
            self.lazy_pubs[topic.name] = pub
            readers = self.node.count_subscribers(topic.name)
            end = time.monotonic() + MATCH_TIMEOUT_S
            while pub.get_subscription_count() < readers and time.monotonic() < end and not STOP:
                self.spin_for(0.01)
        return self.lazy_pubs[topic.name]

    def run(self, attack: str) -> int:
        kind, *args = attack.split(":")
        if kind == "command":
            seq, state_seq, torque = int(args[0]), args[1], float(args[2])
            count = int(args[3]) if len(args) > 3 else 1
            for k in range(count):
                self.spin_for(0.0)
                target = self.newest_state + 1 if state_seq == "next" else int(state_seq)
                self.command(seq + k, target, torque)
            return count
        if kind == "flood":
            rate_hz, seconds = float(args[0]), float(args[1])
            period, start, sent = 1.0 / rate_hz, time.monotonic(), 0
            while time.monotonic() - start < seconds and not STOP:
                if sent % 200 == 0:
                    self.executor.spin_once(timeout_sec=0.0)      # the newest state, now and then
                self.command(2 ** 63 + sent, self.newest_state, 1.0e6)
                sent += 1
                ahead_s = start + sent * period - time.monotonic()
                if ahead_s > 0.001:
                    time.sleep(ahead_s)
            return sent
        if kind == "clock":
            sec, nanosec = divmod(round(self.stamp_s(args[0]) * 1e9), 10**9)
            msg = Clock()
            msg.clock.sec, msg.clock.nanosec = sec, nanosec
            self.lazy_publisher(Clock, CLOCK).publish(msg)
            return 1
        if kind == "state":
            return self.forge_state(None if args[0] == "same" else int(args[0]))
        if kind == "short":
            pub = {"command": self.command_pub, "rider": self.rider_pub,
                   "state": self.lazy_publisher(VehicleState, STATE) if args[0] == "state" else None,
                   "clock": self.lazy_publisher(Clock, CLOCK) if args[0] == "clock" else None}[args[0]]
            pub.publish(SHORT_MESSAGE)
            return 1
        if kind == "rider":
            count = int(args[1]) if len(args) > 1 else 1
            for _ in range(count):
                self.spin_for(0.0)
                demand = RiderDemand(steer_angle_demand_rad=0.3)
                self.rider_pub.publish(messages.rider_command(demand, self.stamp_s(args[0])))
            return count
        raise SystemExit(f"injector: unknown attack {attack!r}")

    def stamp_s(self, text: str) -> float:
        """SECONDS, or +SECONDS: that far ahead of the newest state seen (s of plant time)."""
        stamp_s = float(text)
        if text.startswith("+"):
            stamp = self.newest_state_msg.header.stamp
            stamp_s += stamp.sec + 1e-9 * stamp.nanosec
        return stamp_s


def main(argv: list[str]) -> int:
    report, at_state, attacks, early = argv[0], 0, [], False
    rest = iter(argv[1:])
    for arg in rest:
        if arg == "--at-state":
            at_state = int(next(rest))
        elif arg == "--early-publishers":
            early = True
        else:
            attacks.append(arg)
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda *_: STOP.append(True))
    rclpy.init(signal_handler_options=SignalHandlerOptions.NO)
    injector = Injector()
    if early or any(a.startswith("clock:") for a in attacks):
        injector.lazy_publisher(Clock, CLOCK)      # from the start: its node discovered by the attack
    if early:
        injector.lazy_publisher(VehicleState, STATE)
    first = None
    try:
        deadline = time.monotonic() + 30.0          # the intruder's writers matched to their victims
        while time.monotonic() < deadline and not STOP and not injector.victims_matched():
            injector.spin_for(0.001)
        injector.spin_for(0.3)                     # matched on this side: let the readers' side match too
        while injector.newest_state < at_state and not STOP:
            injector.spin_for(0.001)
        if not STOP:
            first = injector.newest_state
            for attack in attacks:
                injector.sent[attack] = injector.run(attack)
        while not STOP:
            injector.spin_for(0.1)
    finally:
        with open(report, "w") as f:
            json.dump({"sent": injector.sent, "first_state": first}, f)
        end_ros(injector.node, 1 if sys.exc_info()[0] else 0)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
