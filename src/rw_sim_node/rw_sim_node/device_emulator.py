"""Emulated HIL device: a plant behind the UDP frame protocol, in real time, without ROS.

As a test bench would, it sends a sensor frame (link_frames.TYPE_SENSOR) at ``sensor_rate_hz``,
applies the newest torque command (link_frames.TYPE_COMMAND) that rw_common.command_gate accepts
(from the configured bridge address and port only, signed with the link key where one is set
or required: rw_common.udp_link.link_security; numbered within the window; plausible, else zero
torque), holds zero torque once commands are older than ``command_timeout_s``, and counts every
refused datagram by reason. Run it in its own network namespace (rw_studies/scripts/hil_netns.sh):

    python -m rw_sim_node.device_emulator [--config FILE] [--set key=value ...]

On SIGINT/SIGTERM (or after ``duration_s``) it prints one JSON line of counters to stdout.
"""

from __future__ import annotations

import argparse
import json
import signal
import sys
import time

from rw_common.command_gate import REFUSED, SAFE, CommandGate, GateConfig
from rw_common.command_guard import TorqueLimits
from rw_common.command_hold import CommandHold
from rw_common.config import ConfigError, Section, load_with_overrides
from rw_common.udp_link import LINK_AUTH, UdpEndpoint, endpoint, impairment, link_security
from rw_contract import link_frames
from rw_contract.link_auth import LINK_ID_BRIDGE, LINK_ID_DEVICE, Signer, Verifier
from rw_contract.readout import Plant, SensorReadout
from rw_contract.signals import ActuatorTorques, euler_zyx
from rw_sim_node.plants import PLANTS, make_plant

DEFAULT_CONFIG = "package://rw_sim_node/config/device_emulator.yaml"
DEFAULT_GATE = GateConfig(16, 3, 2000.0, 50.0)      # DEFAULT_CONFIG's command_gate, for code


class DeviceEmulator:
    """One plant, its command hold and guard, and the UDP link to the bridge."""

    def __init__(self, plant: Plant, link: UdpEndpoint, limits: TorqueLimits,
                 command_timeout_s: float, substeps: int = 1, start_on_first_command: bool = False,
                 gate: GateConfig | None = None,
                 security: tuple[Signer | None, Verifier | None] = (None, None)) -> None:
        """Serve ``plant`` over ``link`` (``substeps`` plant steps per period).

        Commands are judged by ``gate`` (DEFAULT_GATE when None) and ``limits``; frames signed and
        verified by ``security`` (signer, verifier).

        With ``start_on_first_command`` the plant stays frozen at its initial state (frames
        still go out) until the first valid command arrives, as a bench armed by the controller.
        """
        self.plant, self.link, self.substeps = plant, link, substeps
        self.signer, self.verifier = security
        self.log: list[str] = []                  # lines worth a log, printed by the caller
        self.gate = CommandGate(limits, gate or DEFAULT_GATE, say=lambda kind, text: self.log.append(text),
                                name=lambda peer: f"the bridge {peer}")
        self.armed = not start_on_first_command
        self.max_abs_roll_rad = 0.0
        self.final_roll_rad = 0.0
        self.final_wheel_speed_rad_s = 0.0
        self.max_abs_torque_n_m = 0.0         # reaction-wheel torque applied
        self.max_abs_power_w = 0.0            # applied torque x wheel speed relative to the body
        self.hold = CommandHold(command_timeout_s, say=self.log.append)
        self.rejected = link_frames.RejectCounter(say=self.log.append)
        self.sensor_sequence = 0
        self.commands_accepted = 0
        self.overruns = 0

    def take_commands(self, now_s: float) -> None:
        """Decode, judge (rw_common.command_gate) and hold every waiting datagram of the bridge.

        The rate budget is charged after the frame's checks (CRC, signature): unsigned frames
        spoofed from the bridge's address once spent it, and the bridge's signed commands were
        dropped unread (tests/test_hil_bridge.py, unsigned datagrams beside signed ones).
        """
        for data in self.link.receive():
            frame = self.rejected.decode(data, self.verifier)
            if frame is None or not self.gate.admit(self.link.peer, now_s):
                continue
            if not isinstance(frame, link_frames.CommandFrame):
                self.rejected.count("direction")        # a sensor frame sent to the device
                continue
            verdict = self.gate.judge(self.link.peer, frame.sequence, frame.torques)
            if verdict.kind == REFUSED:
                continue
            if verdict.kind == SAFE:
                self.hold.safe_stop(now_s, verdict.reason)
                continue
            self.hold.accept(verdict.torques, now_s)
            self.commands_accepted += 1
            self.armed = True

    def tick(self, period_s: float, now_s: float) -> None:
        """Take commands, advance the plant one period with the held torque, send a sensor frame."""
        self.take_commands(now_s)
        torques = self.hold.torques(now_s)
        if self.armed:
            for _ in range(self.substeps):
                self.plant.step(period_s / self.substeps, torques)
        readout = self.plant.sensors()
        self._track(readout, torques)
        self.sensor_sequence += 1
        self.link.send(link_frames.encode_sensor(self.sensor_sequence, readout, self.signer))

    def _track(self, readout: SensorReadout, torques: ActuatorTorques) -> None:
        """Peaks of |roll|, |torque| and |power| for the run report."""
        self.final_roll_rad = euler_zyx(readout.orientation_xyzw)[0]
        joints = dict(zip(readout.joint_names, readout.joint_velocities))
        self.final_wheel_speed_rad_s = joints.get("reaction_wheel", 0.0)
        tau = torques.reaction_wheel_n_m
        self.max_abs_roll_rad = max(self.max_abs_roll_rad, abs(self.final_roll_rad))
        self.max_abs_torque_n_m = max(self.max_abs_torque_n_m, abs(tau))
        self.max_abs_power_w = max(self.max_abs_power_w, abs(tau * self.final_wheel_speed_rad_s))

    def report(self) -> dict:
        """Counters of the run so far."""
        c = self.link.counters
        return {"plant": self.plant.name, "plant_time_s": round(self.plant.time_s, 6),
                "sensor_frames": self.sensor_sequence, "commands_accepted": self.commands_accepted,
                "rejected_total": self.rejected.total, "rejected": dict(self.rejected.counts),
                "gate": self.gate.summary(), "stale_events": self.hold.stale_events,
                "refused_address": c.refused_address,
                "refused_senders": {f"{h}:{p}": n for (h, p), n in self.link.refused_senders.items()},
                "signed": self.signer is not None,
                "overruns": self.overruns, "link_dropped": c.dropped, "link_send_errors": c.send_errors,
                "armed": self.armed, "final_roll_rad": self.final_roll_rad,
                "final_wheel_speed_rad_s": self.final_wheel_speed_rad_s,
                "max_abs_roll_rad": self.max_abs_roll_rad, "max_abs_torque_n_m": self.max_abs_torque_n_m,
                "max_abs_power_w": self.max_abs_power_w}


def run(device: DeviceEmulator, rate_hz: float, duration_s: float, report_period_s: float,
        resync_periods: float, should_stop=lambda: False) -> dict:
    """Real-time loop at ``rate_hz`` for ``duration_s`` of armed time (0: until ``should_stop``)."""
    period = 1.0 / rate_hz
    start = next_tick = time.monotonic()
    next_report = start + report_period_s
    while not should_stop() and (duration_s <= 0.0 or device.plant.time_s < duration_s - 0.5 * period):
        now = time.monotonic()
        if now < next_tick:
            due = device.link.next_due_s()
            wait = min(next_tick, due) if due is not None else next_tick
            if device.link.wait_readable(max(0.0, wait - now)):
                device.take_commands(time.monotonic())
            device.link.service()
            continue
        device.tick(period, now)
        for line in device.log:
            print(f"device_emulator: {line}", file=sys.stderr, flush=True)
        device.log.clear()
        next_tick += period
        if now - next_tick > resync_periods * period:
            device.overruns += 1
            next_tick = now + period
        if report_period_s > 0.0 and now >= next_report:
            print(json.dumps(device.report()), file=sys.stderr, flush=True)
            next_report += report_period_s
    return device.report()


def build(section: Section) -> tuple[DeviceEmulator, float, float, float, float]:
    """Device, rate (Hz), duration (s), report period (s), resync periods from a config section.

    Every value is checked before the plant is built or a socket is bound.
    """
    rate = section.number("sensor_rate_hz", 1.0, 10000.0)
    physics = section.number("physics_rate_hz", 1.0, 100000.0)
    if physics < rate or abs(physics / rate - round(physics / rate)) > 1e-9:
        raise ConfigError(f"device_emulator: physics_rate_hz = {physics:g} must be an integer "
                          f"multiple of sensor_rate_hz = {rate:g}")
    kind, plant_config = section.choice("plant", tuple(PLANTS)), section.text("plant_config")
    timeout = section.number("command_timeout_s", 0.0, 10.0, open_lo=True)
    limits = TorqueLimits.from_config(section.section("torque_limits"))
    injected = impairment(section.section("impairment"))
    gate = GateConfig.from_config(section.section("command_gate"))
    here, peer = endpoint(section, "device"), endpoint(section, "bridge")
    security = link_security(section.choice("link_auth", LINK_AUTH), section.text("link_key_file"),
                             here, peer,
                             LINK_ID_DEVICE, LINK_ID_BRIDGE, f"device_emulator ({section.source})")
    armed_by_command = section.flag("start_on_first_command")
    duration = section.number("duration_s", 0.0, 86400.0)
    report = section.number("report_period_s", 0.0, 3600.0)
    resync = section.number("overrun_resync_periods", 1.0, 1000.0)
    section.finish()
    device = DeviceEmulator(make_plant(kind, plant_config), UdpEndpoint(here, peer, injected), limits,
                            timeout, round(physics / rate), armed_by_command, gate, security)
    return device, rate, duration, report, resync


def main(argv: list[str] | None = None) -> int:
    """Command-line entry point (executable ``device_emulator``)."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--config", default=DEFAULT_CONFIG, help="YAML parameter file")
    parser.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                        help="override a parameter (dotted key for sections), value parsed as YAML")
    args = parser.parse_args(argv)
    try:
        device, rate, duration, report_period, resync = build(load_with_overrides(args.config, args.set))
    except (ConfigError, OSError) as exc:
        print(f"device_emulator: {exc}", file=sys.stderr)
        return 2
    stop = []
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda *_: stop.append(True))
    print(f"device_emulator: {device.plant.name} at {rate:g} Hz on {device.link.address}, "
          f"sending to {device.link.peer}", file=sys.stderr, flush=True)
    result = run(device, rate, duration, report_period, resync, should_stop=lambda: bool(stop))
    print(json.dumps(result), flush=True)
    device.link.close()
    return 0


if __name__ == "__main__":
    sys.exit(main())
