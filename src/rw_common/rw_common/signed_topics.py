"""One node's door on the command path: it signs what it sends, and checks what it takes.

``message_key_file`` names the graph's key (64 hex digits, mode 600: ``python -m
rw_contract.link_auth new FILE``); '' runs unsigned: nothing is signed and nothing refused for
its signature. With a key, each message the node publishes on a signed topic is signed
(rw_contract.message_auth), and each one it takes there is checked before it is decoded or can
own anything. Signed or not, a message larger than rw_contract.topics.MAX_TAKEN_BYTES (before
its signature is checked; per topic) or whose bytes do not decode is refused (``malformed``)
instead of stopping the node. Every refusal is counted by topic and cause, and the first of
each cause from each publisher is said (kind ``signature`` or ``malformed``, never throttled;
at most MAX_SOURCES such lines). This is the door of the topics a node takes raw, with their
publishers' GIDs: the states, commands, rider commands, /clock and the external steer demand.

Free of rclpy: the node passes the CDR bytes it publishes or took, and its rw_common.cdr codec.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Callable
from typing import Any

from rw_common.cdr import MalformedMessage
from rw_common.config import ConfigError
from rw_common.source_owner import MAX_SOURCES
from rw_contract.link_auth import LinkKeyError, read_key
from rw_contract.message_auth import LINK_IDS, MessageSigner, MessageVerifier
from rw_contract.topics import MAX_TAKEN_BYTES

PARAM = "message_key_file"
MALFORMED = "malformed"


class SignedTopics:
    """The signers and verifiers of node ``node``, whose parameter file is ``params_file``."""

    def __init__(self, key_file: str, node: str, params_file: str, say: Callable[[str, str], None]) -> None:
        """The key in ``key_file`` ('' unsigned); ConfigError naming the parameter when it is unusable."""
        try:
            self.key = read_key(key_file) if key_file else None
        except LinkKeyError as exc:
            raise ConfigError(f"node {node}: parameter {PARAM}: {exc} (set it in {params_file})") from None
        self._say = say
        # made now: a message signed before this node started is a replay (rw_contract.message_auth)
        self._verifiers = {topic: MessageVerifier(self.key, topic) for topic in LINK_IDS} if self.key else {}
        self.counts: Counter[tuple[str, str]] = Counter()     # (topic, cause) -> refused messages
        self._said: set[tuple[str, str, bytes]] = set()       # (topic, cause, writer) already said

    @property
    def signed(self) -> bool:
        """True when this node signs and checks (a key was given)."""
        return self.key is not None

    def signer(self, topic: str, writer_gid: Callable[[], bytes]) -> Callable[[bytes], bytes]:
        """What to apply to the CDR bytes of a message on ``topic`` before its writer publishes them.

        ``writer_gid()``: that writer's GID (rw_common.message_source.publisher_gid), asked only
        when signing.
        """
        return MessageSigner(self.key, topic, writer_gid()).sign if self.signed else _unchanged

    def take(self, topic: str, data: bytes, writer_gid: bytes, codec: Any, source: Callable[[], str],
             usable: Callable[[Any], bool] = lambda msg: True) -> Any:
        """The message in ``data`` taken on ``topic`` from ``writer_gid``, or None when refused.

        Refused: more than the topic's MAX_TAKEN_BYTES (malformed), a bad signature (when signed;
        rw_contract.message_auth), or bytes ``codec`` (rw_common.cdr.Codec) does not decode
        into a message that is ``usable`` (malformed). ``source()`` names the sender for the log.
        """
        return None if self.refuses(topic, data, writer_gid, source) else self.decode(
            topic, data, writer_gid, codec, source, usable)

    def refuses(self, topic: str, data: bytes, writer_gid: bytes, source: Callable[[], str]) -> bool:
        """True (counted, said) for more than ``topic``'s MAX_TAKEN_BYTES, or a bad signature when signed."""
        limit = MAX_TAKEN_BYTES[topic]
        if len(data) > limit:
            self._refuse(topic, MALFORMED, writer_gid, source, f"{len(data)} bytes, above the {limit} "
                                                               f"taken on {topic}")
            return True
        verifier = self._verifiers.get(topic)
        cause = verifier.refusal(data, writer_gid) if verifier else ""
        if cause:
            self._refuse(topic, cause, writer_gid, source, f"{PARAM} is set")
        return bool(cause)

    def decode(self, topic: str, data: bytes, writer_gid: bytes, codec: Any, source: Callable[[], str],
               usable: Callable[[Any], bool] = lambda msg: True) -> Any:
        """The message in ``data`` (that :meth:`refuses` passed), or None (malformed, counted, said)."""
        try:
            msg = codec.from_bytes(data)
        except MalformedMessage as exc:
            return self._refuse(topic, MALFORMED, writer_gid, source, str(exc))
        if not usable(msg):
            return self._refuse(topic, MALFORMED, writer_gid, source, "decoded, but not usable by this node")
        return msg

    def _refuse(self, topic: str, cause: str, writer_gid: bytes, source: Callable[[], str], why: str) -> None:
        """Count a refusal; say it (with ``why``) if it is the first of its cause from this writer."""
        said = (topic, cause, writer_gid)
        if said not in self._said and len(self._said) < MAX_SOURCES:
            self._said.add(said)
            self._say("malformed" if cause == MALFORMED else "signature",
                      f"refused {topic} messages: {cause} (from {source()}; {why}); counted, not logged "
                      "again for this publisher")
        self.counts[(topic, cause)] += 1

    def refused(self) -> int:
        """Messages refused at this door, so far."""
        return sum(self.counts.values())

    def summary(self) -> dict[str, int | bool]:
        """Run statistics: signing on or off, and the refusals for signatures and for bytes."""
        malformed = sum(n for (_, cause), n in self.counts.items() if cause == MALFORMED)
        return {"signed": self.signed, "refused_signatures": self.refused() - malformed,
                "refused_malformed": malformed}

    def text(self) -> str:
        """'N refused for their signatures or bytes (topic cause count, ...)' and whether signing is off."""
        detail = ", ".join(f"{topic} {cause} {n}" for (topic, cause), n in sorted(self.counts.items()))
        return (f"{self.refused()} refused for their signatures or bytes" + (f" ({detail})" if detail else "")
                + ("" if self.signed else "; signing off"))


def _unchanged(data: bytes) -> bytes:
    return data
