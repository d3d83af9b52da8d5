"""One node's door on the command path: it signs what it sends, and checks what it takes.

``message_key_file`` names the graph's key (64 hex digits, mode 600: ``python -m
rw_contract.link_auth new FILE``); '' runs unsigned: nothing is signed and nothing refused for
its signature. With a key, each message the node publishes on a signed topic is signed
(rw_contract.message_auth), and each one it takes there is checked before it is decoded or can
own anything. Signed or not, a message whose bytes do not decode is refused (``malformed``)
instead of stopping the node. Every refusal is counted by topic and cause, and the first of
each pair is said (kind ``signature`` or ``malformed``, never throttled).

Free of rclpy: the node passes the CDR bytes it publishes or took, and its rw_common.cdr codec.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Callable
from typing import Any

from rw_common.config import ConfigError
from rw_contract.link_auth import LinkKeyError, read_key
from rw_contract.message_auth import LINK_IDS, MessageSigner, MessageVerifier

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
        self._verifiers: dict[str, MessageVerifier] = {}
        self.counts: Counter[tuple[str, str]] = Counter()     # (topic, cause) -> refused messages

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

    def take(self, topic: str, data: bytes, writer_gid: bytes, codec: Any, source: Callable[[], str]) -> Any:
        """The message in ``data`` taken on ``topic`` from ``writer_gid``, or None when refused.

        Refused: a bad signature (when signed; rw_contract.message_auth) or bytes ``codec``
        (rw_common.cdr.Codec) does not decode. ``source()`` names the sender for the log.
        """
        cause = self._signature_refusal(topic, data, writer_gid)
        msg = None if cause else codec.from_bytes(data)
        if msg is None:
            self._refuse(topic, cause or MALFORMED, source)
        return msg

    def _signature_refusal(self, topic: str, data: bytes, writer_gid: bytes) -> str:
        if not self.signed or topic not in LINK_IDS:
            return ""
        if topic not in self._verifiers:
            self._verifiers[topic] = MessageVerifier(self.key, topic)
        return self._verifiers[topic].refusal(data, writer_gid)

    def _refuse(self, topic: str, cause: str, source: Callable[[], str]) -> None:
        if not self.counts[(topic, cause)]:
            why = f"({PARAM} is set)" if cause != MALFORMED else "(not a message of its type)"
            self._say("malformed" if cause == MALFORMED else "signature",
                      f"refused {topic} messages: {cause} (the first from {source()}); counted, not "
                      f"logged again {why}")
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
