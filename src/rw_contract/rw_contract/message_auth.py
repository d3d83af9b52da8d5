"""Signed ROS messages on the command path: the ``signature`` field of states and commands.

Ownership by publisher GID (rw_common.source_owner) stops a second publisher, not a first
one: whoever sends before the real plant, controller or rider owns that stream. With a key
shared by the graph's nodes (the HIL link's key format, rw_contract.link_auth) each
VehicleState, ActuatorCommand and RiderCommand carries, in its last field ``uint8[]
signature``, the link_auth signature block: the topic's link id (``LINK_IDS``), a timestamp
(us since the Unix epoch, strictly increasing per signer) and the first 16 bytes of
HMAC-SHA256 over the 16-byte GID of the DDS writer that publishes it followed by the
message's CDR bytes before that field; then ``PAD_BYTES`` zero bytes. The GID binds a
signature to its writer: the same bytes taken from any other writer (a relay, or a replay
from another publisher) fail it, so GID ownership cannot be won with the key holder's own
messages. A receiver refuses, before any ownership is decided, an unsigned message
(``unsigned``), a bad tag or one of another writer (``signature``), another topic's link id
(``link_id``) and a stamp not after the newest it took from that writer, or, for a writer's
first, from before the receiver started, less ``CLOCK_SKEW_S`` for the clocks of two hosts
(``replay``): real messages are signed when they are sent, and a receiver is delivered none sent
before its reader existed. The stamps are each writer's own, so two key holders on one topic
do not refuse each other's messages.

The CDR bytes: the field is last, so an unsigned message ends with its 4-byte length 0 at a
4-byte boundary. Signing replaces that length by ``BLOCK_BYTES`` and appends the block; the
padding makes the signed payload a whole number of 4-byte words, so no DDS implementation
pads it further and the block is always the payload's last ``BLOCK_BYTES`` bytes. Free of rclpy.
"""

from __future__ import annotations

import struct
from collections.abc import Callable

from rw_contract.link_auth import SIGNATURE, Signer, Verifier, now_us
from rw_contract.topics import COMMAND, RIDER, STATE

PAD_BYTES = 3                                  # after the 25-byte link_auth block: 28, a whole word count
BLOCK_BYTES = SIGNATURE.size + PAD_BYTES
LENGTH = struct.Struct("<I")                   # a CDR sequence length
SIGNED_LENGTH = LENGTH.pack(BLOCK_BYTES)
UNSIGNED_END = LENGTH.pack(0)
LINK_IDS = {STATE.name: 11, COMMAND.name: 12, RIDER.name: 13}   # one per signed topic (the HIL link: 1, 2)
UNSIGNED = "unsigned"
GID_BYTES = 16                                 # a DDS writer's GID (rmw_gid_t data, RMW_GID_STORAGE_SIZE)
CLOCK_SKEW_S = 1.0                             # hosts' wall clocks may differ by this much, s
MAX_WRITERS = 64                               # writers whose stamps are kept per topic (key holders' only)


class MessageSigner:
    """Signs the CDR bytes of one topic's messages (rw_common.cdr encodes them, signature empty)."""

    def __init__(self, key: bytes, topic: str, writer_gid: bytes, clock: Callable[[], int] = now_us) -> None:
        """``key`` (32 bytes) shared by the graph; ``topic`` one of ``LINK_IDS``; ``clock`` in us.

        ``writer_gid``: the GID of the publisher that sends the messages.
        """
        self._signer, self._gid = Signer(key, LINK_IDS[topic], clock), _gid(writer_gid)

    def sign(self, data: bytes) -> bytes:
        """``data`` (CDR with an empty, last ``signature``) with the signature block in that field.

        ValueError when ``data`` cannot be such a message (its end not an empty field at a word).
        """
        if not data.endswith(UNSIGNED_END) or len(data) % 4:
            raise ValueError("a message to sign must end with an empty signature field at a word boundary")
        body = data[:-len(UNSIGNED_END)]
        return body + SIGNED_LENGTH + self._signer.sign(self._gid + body) + bytes(PAD_BYTES)


class MessageVerifier:
    """Checks the signatures of one topic's messages, each writer's stamps on their own; '' or a cause."""

    def __init__(self, key: bytes, topic: str, clock: Callable[[], int] = now_us) -> None:
        """``key`` shared by the graph; ``topic`` one of ``LINK_IDS``; ``clock`` in us.

        Made when the receiver starts: a message signed before ``clock()`` less CLOCK_SKEW_S is a replay.
        """
        self.key, self.link_id, self._clock = key, LINK_IDS[topic], clock
        self.not_before_us = clock() - round(CLOCK_SKEW_S * 1e6)
        self._writers: dict[bytes, Verifier] = {}

    def refusal(self, data: bytes, writer_gid: bytes) -> str:
        """'' when ``data`` carries a valid, fresh signature of the writer ``writer_gid``; else the cause.

        ``data``: a message's CDR bytes, as taken with the GID of the writer that sent it.
        """
        end = len(data) - BLOCK_BYTES
        if end < len(SIGNED_LENGTH) or data[end - len(SIGNED_LENGTH):end] != SIGNED_LENGTH:
            return UNSIGNED
        if data[len(data) - PAD_BYTES:] != bytes(PAD_BYTES):
            return "signature"
        gid = _gid(writer_gid)
        verifier = self._writers.get(gid) or Verifier(self.key, self.link_id, self._clock, self.not_before_us)
        cause = verifier.verify(gid + data[:end - len(SIGNED_LENGTH)], data[end:len(data) - PAD_BYTES])
        if not cause and gid not in self._writers and len(self._writers) < MAX_WRITERS:
            self._writers[gid] = verifier        # only a key holder's writer is remembered
        return cause


def _gid(writer_gid: bytes) -> bytes:
    if len(writer_gid) != GID_BYTES:
        raise ValueError(f"a writer GID has {GID_BYTES} bytes, not {len(writer_gid)}")
    return bytes(writer_gid)
