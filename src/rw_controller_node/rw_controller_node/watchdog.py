"""Sensor-state watchdog of the controller: stale (deadline) and implausible state detection.

While the newest plausible state is older than ``deadline_s``, or the newest state was
refused as implausible, the commanded torques are ramped linearly from their value at the
fault onset to zero over ``ramp_time_s``, and the fault bits (faults.STALE_STATE,
faults.IMPLAUSIBLE_STATE, faults.NONFINITE_INPUT) and a reason string say why. Ages are
measured on the caller's clock, which should be a steady (wall) clock: with sim time a
dead simulator also stops /clock, so a sim-time deadline would never expire.

Used by rw_controller_node.control_protocol (rclpy-free here): ``on_state`` for each state in
order, ``filter`` on each answer (torques, fault bits, reason, mode "safe" if ``safe``); the
realtime control tick keeps filtering the last torques while the state is stale, so a dead
plant still gets the ramp to zero.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from rw_common.config import Section
from rw_contract.signals import ActuatorTorques
from rw_contract import faults
from rw_contract.readout import SensorReadout


@dataclass(frozen=True)
class WatchdogLimits:
    """Deadline and ramp in s; plausibility bounds of a VehicleState in SI units."""

    deadline_s: float
    ramp_time_s: float
    quaternion_norm_tolerance: float
    max_body_rate_rad_s: float
    max_specific_force_m_s2: float
    max_joint_speed_rad_s: float
    max_forward_speed_m_s: float
    sequence_window: int            # a state is taken when numbered within this many after the last
    resync_after: int               # consecutive states outside it that move the window there
    restart_silence_s: float        # a state 1 starts a new run only this long after the last state, s
    stamp_span_s: float             # a state is taken only stamped this long after the last taken at most, s

    @staticmethod
    def from_config(section: Section) -> WatchdogLimits:
        """Read every limit from ``section`` (rw_controller_node/config/state_watchdog.yaml) and finish it."""
        limits = WatchdogLimits(
            deadline_s=section.number("deadline_s", 0.0, 10.0, open_lo=True),
            ramp_time_s=section.number("ramp_time_s", 0.0, 10.0, open_lo=True),
            quaternion_norm_tolerance=section.number("quaternion_norm_tolerance", 0.0, 1.0, open_lo=True),
            max_body_rate_rad_s=section.number("max_body_rate_rad_s", 0.0, None, open_lo=True),
            max_specific_force_m_s2=section.number("max_specific_force_m_s2", 0.0, None, open_lo=True),
            max_joint_speed_rad_s=section.number("max_joint_speed_rad_s", 0.0, None, open_lo=True),
            max_forward_speed_m_s=section.number("max_forward_speed_m_s", 0.0, None, open_lo=True),
            sequence_window=section.integer("sequence_window", 1, 100000),
            resync_after=section.integer("resync_after", 2, 1000),
            restart_silence_s=section.number("restart_silence_s", 0.0, 600.0),
            stamp_span_s=section.number("stamp_span_s", 0.0, 600.0, open_lo=True),
        )
        section.finish()
        return limits


@dataclass(frozen=True)
class WatchdogOutput:
    """Torques to send, the watchdog's fault bits and why (empty when healthy)."""

    torques: ActuatorTorques
    faults: int
    reason: str

    @property
    def safe(self) -> bool:
        """True when the watchdog has taken over (torques ramping or at zero)."""
        return self.faults != 0


def plausibility(readout: SensorReadout, limits: WatchdogLimits) -> tuple[int, str]:
    """Fault bits and reason for a sensor state that cannot be real; (0, '') when plausible."""
    values = (*readout.orientation_xyzw, *readout.angular_velocity_rad_s,
              *readout.linear_acceleration_m_s2, *readout.joint_positions,
              *readout.joint_velocities, readout.forward_speed_m_s, readout.time_s)
    if not all(math.isfinite(v) for v in values):
        return faults.NONFINITE_INPUT | faults.IMPLAUSIBLE_STATE, "non-finite value in vehicle state"
    checks = (
        (abs(math.sqrt(sum(q * q for q in readout.orientation_xyzw)) - 1.0),
         limits.quaternion_norm_tolerance, "attitude quaternion norm off 1 by"),
        (_norm(readout.angular_velocity_rad_s), limits.max_body_rate_rad_s, "body rate rad/s"),
        (_norm(readout.linear_acceleration_m_s2), limits.max_specific_force_m_s2, "specific force m/s^2"),
        (max(map(abs, readout.joint_velocities), default=0.0), limits.max_joint_speed_rad_s,
         "joint speed"),
        (abs(readout.forward_speed_m_s), limits.max_forward_speed_m_s, "forward speed m/s"),
    )
    for value, bound, what in checks:
        if value > bound:
            return faults.IMPLAUSIBLE_STATE, f"implausible state: {what} {value:.4g} > {bound:.4g}"
    return 0, ""


class StateWatchdog:
    """Tracks state freshness and plausibility and ramps torques to zero on a fault."""

    def __init__(self, limits: WatchdogLimits) -> None:
        """Watch with ``limits``; no state received yet counts as stale."""
        self.limits = limits
        self.rejected_messages = 0
        self._last_good_s: float | None = None
        self._state_faults = 0
        self._state_reason = ""
        self._onset: tuple[float, ActuatorTorques] | None = None
        self._last_sent = ActuatorTorques()

    def on_state(self, readout: SensorReadout, now_s: float) -> int:
        """Judge a state received at ``now_s``: 0 when usable, else fault bits (do not use it).

        An implausible state is counted and latches its fault until a good one; the order of
        states (numbers, stamps) is the protocol's (rw_controller_node.control_protocol).
        """
        bits, reason = plausibility(readout, self.limits)
        self._state_faults, self._state_reason = bits, reason
        if bits:
            self.rejected_messages += 1
            return bits
        self._last_good_s = now_s
        return 0

    @property
    def reason(self) -> str:
        """Why the newest state was refused; '' when it was taken."""
        return self._state_reason

    def stale(self, now_s: float) -> bool:
        """True when no plausible state arrived within the deadline."""
        return self._last_good_s is None or now_s - self._last_good_s > self.limits.deadline_s

    def filter(self, now_s: float, torques: ActuatorTorques) -> WatchdogOutput:
        """Pass ``torques`` when healthy, else the ramp to zero, with fault bits and reason."""
        bits, reasons = self._state_faults, [self._state_reason] if self._state_reason else []
        if self.stale(now_s):
            bits |= faults.STALE_STATE
            age = "none received" if self._last_good_s is None else \
                f"newest is {now_s - self._last_good_s:.3f} s old"
            reasons.append(f"stale state: {age} (deadline {self.limits.deadline_s:.3f} s)")
        if not bits:
            self._onset = None
            self._last_sent = torques
            return WatchdogOutput(torques, 0, "")
        if self._onset is None:
            self._onset = (now_s, self._last_sent)
        start_s, start = self._onset
        scale = max(0.0, 1.0 - (now_s - start_s) / self.limits.ramp_time_s)
        out = ActuatorTorques(start.reaction_wheel_n_m * scale, start.steer_n_m * scale,
                              start.drive_n_m * scale)
        self._last_sent = out
        ramp = "torque ramping to zero" if scale > 0.0 else "torque held at zero"
        return WatchdogOutput(out, bits, "; ".join(reasons) + f"; {ramp}")


def _norm(v: tuple[float, ...]) -> float:
    return math.sqrt(sum(x * x for x in v))
