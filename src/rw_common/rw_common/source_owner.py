"""One owner of an input stream: the source a receiver takes its messages from; every other is refused.

A receiver (a plant taking torque commands, the controller taking vehicle states and rider
commands, the rider taking its plant clock and the external steer demand) takes a stream from
one source, its *owner*: the first whose message passed the receiver's own checks (on ROS the
publisher's GID, rw_common.message_source; on UDP the configured peer). Every other source is
refused, counted and named once. The owner changes only by a hand-over: the caller declares the
owner lost (its publisher left the graph, i.e. its liveliness was lost; or a restart the caller
recognises after a silence) and the next source whose message passes becomes the owner, said as
such. So one forged message, or a second publisher started beside the real one, never takes the
stream, and a plant that restarts in a new process is followed.

Free of rclpy; ``say(kind, text)`` receives each line worth a log, one per event (kinds
``owner``, ``owner_lost``, ``hand_over``, ``source``: never to be throttled; ``owner``, the
first owner's name, is news rather than a warning).
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Callable, Hashable

MAX_SOURCES = 64       # sources tracked one by one; more are counted together
ONCE = frozenset({"owner", "owner_lost", "hand_over", "source"})   # say kinds, one line per event


class SourceOwner:
    """Who owns one stream of ``noun`` messages (``what``: the thing owned, for the logs)."""

    def __init__(self, noun: str, what: str, say: Callable[[str, str], None] = lambda kind, text: None,
                 name: Callable[[Hashable], str] = str) -> None:
        """Name the stream's messages ``noun`` (singular) and the thing owned ``what``."""
        self.noun, self.what, self._say, self._name = noun, what, say, name
        self.owner: Hashable | None = None
        self.vacant = True                       # no owner, or the owner was declared lost
        self.refused_sources: Counter[Hashable] = Counter()   # source -> refused messages
        self.hand_overs = 0

    def admits(self, source: Hashable) -> bool:
        """True for the owner's messages, and for anyone's while the stream has no owner; else refused."""
        if self.vacant or source == self.owner:
            return True
        known = len(self.refused_sources) < MAX_SOURCES or source in self.refused_sources
        key = source if known else "others"
        if key not in self.refused_sources:
            self._say("source", f"refused {self.noun}s from {self._name(source)}: not the owner "
                                f"({self._name(self.owner)}); counted, not logged again")
        self.refused_sources[key] += 1
        return False

    def claim(self, source: Hashable) -> None:
        """``source``'s message passed the receiver's checks: it owns the stream if it was vacant."""
        if not self.vacant:
            return
        if self.owner is None:
            self._say("owner", f"owner of {self.what}: {self._name(source)} (its {self.noun}s only, "
                               "from now on)")
        else:
            self.hand_overs += 1
            self._say("hand_over", f"hand-over: owner of {self.what} is now {self._name(source)} "
                                   f"(was {self._name(self.owner)}; hand-over {self.hand_overs})")
        self.owner, self.vacant = source, False

    def lost(self, why: str) -> None:
        """The owner's liveliness is lost (``why``): the next source whose message passes takes over."""
        if self.vacant:
            return
        self.vacant = True
        self._say("owner_lost", f"owner {self._name(self.owner)} lost ({why}); the next valid "
                                f"{self.noun}'s source becomes the owner")

    def refused(self) -> int:
        """Messages refused as not the owner's, so far."""
        return sum(self.refused_sources.values())
