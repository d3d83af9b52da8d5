"""A plant's ROS command intake: which taken command is worth judging, in the order that costs least.

The simulator and the HIL bridge take /actuator/command raw with the publisher's GID
(rw_common.message_source). A command is judged (rw_common.command_gate) only once it is

1. from the owner, or a claimant while there is none (a dict lookup: another's is dropped
   unread and counted);
2. no larger than rw_contract.topics.MAX_TAKEN_BYTES and, where commands are signed
   (rw_common.signed_topics), signed by that GID's writer;
3. within that GID's rate limit;
4. decodable.

The signature comes before the rate limit: a participant that took the owner's GID (Fast DDS
lets one choose its GUID prefix) cannot sign, so its junk is refused without spending the
owner's budget, which it once did, holding the real commands out. Unsigned, the rate limit
still comes before the decode.

Free of rclpy: the node passes its gate, its door and the taken bytes.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from rw_common.command_gate import CommandGate
from rw_common.signed_topics import SignedTopics
from rw_contract.topics import COMMAND


def command_to_judge(gate: CommandGate, door: SignedTopics, codec: Any, data: bytes, gid: bytes,
                     rate_now_s: float, name: Callable[[], str], foreign: Callable[[], None]) -> Any:
    """The ActuatorCommand in ``data`` from writer ``gid`` worth judging, or None (counted).

    ``rate_now_s``: the gate's clock (s); ``name()`` names the writer for the log; ``foreign()``
    is called for a command of a source that is not the owner (the caller's hand-over check).
    """
    if not gate.admits_source(gid):
        foreign()
        return None
    if door.refuses(COMMAND.name, data, gid, name) or not gate.within_rate(gid, rate_now_s):
        return None
    return door.decode(COMMAND.name, data, gid, codec, name)
