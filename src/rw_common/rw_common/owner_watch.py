"""A node's side of input ownership (rw_common.source_owner), for every node that owns an input.

The simulator's and the HIL bridge's commands, the controller's states and rider commands, the
rider's plant clock (states or /clock) and external steer demand: the owner's messages
throttled per kind, publishers named by GID, and the owner's leaving noticed.
"""

from __future__ import annotations

import time
from typing import Any

from rw_common.command_gate import ONCE
from rw_common.message_source import publisher_names
from rw_common.source_owner import SourceOwner

GRAPH_CHECK_PERIOD_S = 1.0     # wall time between looks for the owner's publisher in the graph


class OwnerWatch:
    """For ``node``, whose owned input arrives on ``topic``."""

    def __init__(self, node: Any, topic: str) -> None:
        self.node, self.topic = node, topic
        self._said_s: dict[str, float] = {}
        self._sources: dict[bytes, str] = {}
        self._graph_checked_s = -1.0e9

    def say(self, kind: str, text: str, period_s: float = 1.0) -> None:
        """One warning per kind at most every period_s of wall time (0: every one); the owner as news."""
        now = time.monotonic()
        if kind in ONCE or now - self._said_s.get(kind, -1.0e9) >= period_s:
            self._said_s[kind] = now
            if kind == "owner":
                self.node.get_logger().info(text)
            else:
                self.node.get_logger().warning(text)

    def source_name(self, gid: bytes | None) -> str:
        """'node (GID hex)' of a publisher of the topic, looked up in the graph once."""
        if gid is None:
            return "none"
        if gid not in self._sources:
            self._sources.update(publisher_names(self.node, self.topic))
        name = self._sources.get(gid, f"a publisher no longer in the graph (GID {gid.hex()})")
        if "_UNKNOWN_" in name:                   # its node not yet discovered: ask again next time
            del self._sources[gid]
            return f"a publisher whose node is not yet discovered (GID {gid.hex()})"
        return name

    def check_owner(self, owners: SourceOwner, now_s: float) -> None:
        """At most once a second, see whether the owner's publisher left the graph (hand-over)."""
        owner = owners.owner
        if owner is None or now_s - self._graph_checked_s < GRAPH_CHECK_PERIOD_S:
            return
        self._graph_checked_s = now_s
        if owner not in publisher_names(self.node, self.topic):
            owners.lost("its publisher left the graph")

    def check_source(self, owners: SourceOwner, source: object, now_s: float) -> None:
        """A message of ``source``, not the owner: see (:meth:`check_owner`) whether the owner left."""
        if owners.owner is not None and source != owners.owner:
            self.check_owner(owners, now_s)
