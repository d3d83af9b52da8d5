"""Versioned binary frame layout of the hardware-in-the-loop UDP protocol (docs/hil.md).

Every frame is little-endian: a 28-byte header (magic, version, message type, flags,
sequence, timestamp, payload length, reserved), the payload of that message type, with flag
``FLAG_SIGNED`` a signature block (rw_contract.link_auth: link id, timestamp, HMAC), and a
CRC32 (zlib / IEEE 802.3) of all bytes before it. Sensor frames carry everything in
rw_interfaces/VehicleState, torque-command frames the fields of ActuatorCommand. REP-103
axes (base_link x forward, y left, z up), SI units, exactly as in the messages.

:func:`decode` refuses a datagram for one named reason (see ``REASONS``) by raising
:class:`FrameError`; :class:`RejectCounter` counts refusals per reason.
"""

from __future__ import annotations

import struct
import zlib
from collections import Counter
from collections.abc import Callable
from dataclasses import dataclass

from rw_contract.link_auth import SIGNATURE, Signer, Verifier
from rw_contract.signals import ActuatorTorques
from rw_contract.readout import SensorReadout

MAGIC = b"RWHL"
VERSION = 2                               # 2: the signature block (flag FLAG_SIGNED)
FLAG_SIGNED = 0x0001
TYPE_SENSOR = 1
TYPE_COMMAND = 2

HEADER = struct.Struct("<4sBBHQqHH")      # magic, version, type, flags, sequence, stamp_ns, length, reserved
CRC = struct.Struct("<I")
# orientation xyzw, angular velocity xyz, specific force xyz, forward speed, joint mask, pad,
# joint positions[6], joint velocities[6]
SENSOR_PAYLOAD = struct.Struct("<4d3d3ddHH6d6d")
# reaction-wheel, steer, drive torque, answered state sequence
COMMAND_PAYLOAD = struct.Struct("<dddQ")

# Joint slots in the sensor payload, in this fixed order (VehicleState JOINT_* names).
JOINTS = ("steer", "front_wheel", "rear_wheel", "reaction_wheel", "fork", "swingarm")

PAYLOAD_SIZE = {TYPE_SENSOR: SENSOR_PAYLOAD.size, TYPE_COMMAND: COMMAND_PAYLOAD.size}
REASONS = ("short", "magic", "version", "type", "flags", "length", "crc", "unsigned", "signed",
           "signature", "link_id", "replay", "joints")
NS_PER_S = 1_000_000_000


class FrameError(ValueError):
    """A datagram that is not a valid frame; ``reason`` is one of ``REASONS``."""

    def __init__(self, reason: str, detail: str) -> None:
        """Refusal for ``reason`` (one of ``REASONS``) with a human-readable ``detail``."""
        super().__init__(f"frame refused ({reason}): {detail}")
        self.reason, self.detail = reason, detail


@dataclass(frozen=True)
class CommandFrame:
    """A torque command (rw_interfaces/ActuatorCommand fields), torques in N m."""

    sequence: int
    stamp_s: float
    state_sequence: int
    torques: ActuatorTorques


@dataclass(frozen=True)
class SensorFrame:
    """A sensor sample (rw_interfaces/VehicleState fields); stamp_s is measurement time, s."""

    sequence: int
    stamp_s: float
    readout: SensorReadout


def encode_command(sequence: int, stamp_s: float, state_sequence: int,
                   torques: ActuatorTorques, signer: Signer | None = None) -> bytes:
    """Torque-command frame bytes (type 2), signed by ``signer`` if given."""
    payload = COMMAND_PAYLOAD.pack(torques.reaction_wheel_n_m, torques.steer_n_m,
                                   torques.drive_n_m, state_sequence)
    return _frame(TYPE_COMMAND, sequence, stamp_s, payload, signer)


def encode_sensor(sequence: int, readout: SensorReadout, signer: Signer | None = None) -> bytes:
    """Sensor frame bytes (type 1) of ``readout``, signed by ``signer`` if given.

    Its joints must be among ``JOINTS``.
    """
    positions = [0.0] * len(JOINTS)
    velocities = [0.0] * len(JOINTS)
    mask = 0
    for name, pos, vel in zip(readout.joint_names, readout.joint_positions, readout.joint_velocities):
        if name not in JOINTS:
            raise ValueError(f"joint {name!r} has no slot in the frame layout {JOINTS}")
        slot = JOINTS.index(name)
        mask |= 1 << slot
        positions[slot], velocities[slot] = pos, vel
    payload = SENSOR_PAYLOAD.pack(*readout.orientation_xyzw, *readout.angular_velocity_rad_s,
                                  *readout.linear_acceleration_m_s2, readout.forward_speed_m_s,
                                  mask, 0, *positions, *velocities)
    return _frame(TYPE_SENSOR, sequence, readout.time_s, payload, signer)


def decode(data: bytes, verifier: Verifier | None = None) -> CommandFrame | SensorFrame:
    """Parse one datagram; raise :class:`FrameError` naming why it is refused.

    With ``verifier`` only frames signed for it pass; without one, only unsigned frames.
    """
    _, msg_type, sequence, stamp_ns, payload = _checked(data, verifier)
    if msg_type == TYPE_COMMAND:
        rw, steer, drive, state_sequence = COMMAND_PAYLOAD.unpack(payload)
        return CommandFrame(sequence, stamp_ns / NS_PER_S, state_sequence,
                            ActuatorTorques(rw, steer, drive))
    values = SENSOR_PAYLOAD.unpack(payload)
    mask = values[11]
    if mask >> len(JOINTS):
        raise FrameError("joints", f"joint mask 0x{mask:x} has bits beyond the {len(JOINTS)} slots")
    slots = [i for i in range(len(JOINTS)) if mask & (1 << i)]
    positions, velocities = values[13:19], values[19:25]
    readout = SensorReadout(
        time_s=stamp_ns / NS_PER_S,
        orientation_xyzw=tuple(values[0:4]),
        angular_velocity_rad_s=tuple(values[4:7]),
        linear_acceleration_m_s2=tuple(values[7:10]),
        joint_names=tuple(JOINTS[i] for i in slots),
        joint_positions=tuple(positions[i] for i in slots),
        joint_velocities=tuple(velocities[i] for i in slots),
        forward_speed_m_s=values[10],
    )
    return SensorFrame(sequence, readout.time_s, readout)


class RejectCounter:
    """Counts refused datagrams per reason of :data:`REASONS` (plus any caller-named reason).

    ``say(text)`` gets one line the first time each reason is counted.
    """

    def __init__(self, say: Callable[[str], None] = lambda text: None) -> None:
        self.counts: Counter[str] = Counter()
        self._say = say

    def decode(self, data: bytes, verifier: Verifier | None = None) -> CommandFrame | SensorFrame | None:
        """:func:`decode`, counting a refusal and returning None instead of raising."""
        try:
            return decode(data, verifier)
        except FrameError as exc:
            self.count(exc.reason, exc.detail)
            return None

    def count(self, reason: str, detail: str = "") -> None:
        """Count one refusal for ``reason`` decided by the caller (e.g. out of order)."""
        if not self.counts[reason]:
            self._say(f"frame refused ({reason}){f': {detail}' if detail else ''}; counted, not logged again")
        self.counts[reason] += 1

    @property
    def total(self) -> int:
        """All refusals so far."""
        return sum(self.counts.values())

    def summary(self) -> str:
        """``reason=count`` pairs, e.g. ``crc=2 magic=1``, or ``none``."""
        return " ".join(f"{k}={v}" for k, v in sorted(self.counts.items())) or "none"


def _frame(msg_type: int, sequence: int, stamp_s: float, payload: bytes, signer: Signer | None) -> bytes:
    flags = FLAG_SIGNED if signer is not None else 0
    head = HEADER.pack(MAGIC, VERSION, msg_type, flags, sequence, round(stamp_s * NS_PER_S), len(payload), 0)
    body = head + payload
    if signer is not None:
        body += signer.sign(body)
    return body + CRC.pack(zlib.crc32(body))


def _checked(data: bytes, verifier: Verifier | None) -> tuple[int, int, int, int, bytes]:
    """Header fields and payload of a datagram whose framing (and signature, with ``verifier``) is valid."""
    if len(data) < HEADER.size + CRC.size:
        raise FrameError("short", f"{len(data)} bytes, a frame has at least {HEADER.size + CRC.size}")
    magic, version, msg_type, flags, sequence, stamp_ns, length, _ = HEADER.unpack_from(data)
    if magic != MAGIC:
        raise FrameError("magic", f"magic {magic!r}, expected {MAGIC!r}")
    if version != VERSION:
        raise FrameError("version", f"version {version}, this side speaks {VERSION}")
    if msg_type not in PAYLOAD_SIZE:
        raise FrameError("type", f"message type {msg_type} is not one of {sorted(PAYLOAD_SIZE)}")
    if flags & ~FLAG_SIGNED:
        raise FrameError("flags", f"flags 0x{flags:04x} has bits other than FLAG_SIGNED")
    signed = bool(flags & FLAG_SIGNED)
    end = HEADER.size + PAYLOAD_SIZE[msg_type]
    expected = end + (SIGNATURE.size if signed else 0) + CRC.size
    if length != PAYLOAD_SIZE[msg_type] or len(data) != expected:
        raise FrameError("length", f"{len(data)} bytes with payload length {length}; type {msg_type} "
                                   f"is {expected} bytes with payload {PAYLOAD_SIZE[msg_type]}")
    (crc,) = CRC.unpack_from(data, len(data) - CRC.size)
    if crc != zlib.crc32(data[:-CRC.size]):
        raise FrameError("crc", f"CRC32 0x{crc:08x} does not match the bytes")
    if verifier is None and signed:
        raise FrameError("signed", "a signed frame, and this side has no link key")
    if verifier is not None:
        if not signed:
            raise FrameError("unsigned", "an unsigned frame on a signed link")
        reason = verifier.verify(data[:end], data[end:end + SIGNATURE.size])
        if reason:
            raise FrameError(reason, f"signature block refused ({reason})")
    return version, msg_type, sequence, stamp_ns, data[HEADER.size:end]
