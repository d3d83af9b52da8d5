"""One node's signing and checking of the command path (rw_contract.message_auth), from its key file.

``message_key_file`` names the graph's key (64 hex digits, mode 600: ``python -m
rw_contract.link_auth new FILE``); '' runs unsigned: nothing is signed and nothing refused for
its signature. With a key, each message the node publishes on a signed topic is signed, and
each one it takes there is checked before ownership is decided: a refused message is counted
by topic and cause, and the first of each pair is said (kind ``signature``, never throttled).

Free of rclpy: the node passes the CDR bytes it publishes or took.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Callable

from rw_common.config import ConfigError
from rw_contract.link_auth import LinkKeyError, read_key
from rw_contract.message_auth import LINK_IDS, MessageSigner, MessageVerifier

PARAM = "message_key_file"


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

    def signer(self, topic: str) -> Callable[[bytes], bytes]:
        """What to apply to the CDR bytes of a message on ``topic`` before publishing them."""
        return MessageSigner(self.key, topic).sign if self.signed else _unchanged

    def refuses(self, topic: str, data: bytes, source: Callable[[], str]) -> bool:
        """True when ``data`` taken on ``topic`` fails its signature check; ``source()`` names its sender."""
        if not self.signed or topic not in LINK_IDS:
            return False
        if topic not in self._verifiers:
            self._verifiers[topic] = MessageVerifier(self.key, topic)
        cause = self._verifiers[topic].refusal(data)
        if not cause:
            return False
        if not self.counts[(topic, cause)]:
            self._say("signature", f"refused {topic} messages: {cause} (the first from {source()}); "
                                   f"counted, not logged again ({PARAM} is set)")
        self.counts[(topic, cause)] += 1
        return True

    def refused(self) -> int:
        """Messages refused for their signatures, so far."""
        return sum(self.counts.values())

    def text(self) -> str:
        """'N refused for their signatures (topic cause count, ...)', or 'unsigned' without a key."""
        if not self.signed:
            return "unsigned"
        detail = ", ".join(f"{topic} {cause} {n}" for (topic, cause), n in sorted(self.counts.items()))
        return f"{self.refused()} refused for their signatures" + (f" ({detail})" if detail else "")


def _unchanged(data: bytes) -> bytes:
    return data
