"""One owner of the actuators: which torque command a plant (simulator, bridge, device) applies.

A plant takes commands from one source, its *owner* (rw_common.source_owner: the first one
whose command came in its turn; on ROS the publisher's GID, on UDP the configured peer, whose
frames may also be signed, rw_contract.link_auth); every other source is refused, counted and
logged once, and the owner changes only by a hand-over after the caller declared it lost.
From the owner a command must then

1. come within its source's rate limit (a token bucket in the caller's clock, s): a flood from
   one publisher is dropped at the door, before it is decoded (and after its signature is
   checked, where commands are signed: rw_common.command_intake);
2. carry a sequence number inside the window after the last one taken (rw_contract.windows):
   one command numbered 2^64 - 1 neither blinds the plant nor takes over;
3. pass the caller's own protocol checks (stamp, answered state), given as a refusal text;
4. be plausible (rw_common.command_guard): otherwise it is a fault and the verdict is SAFE,
   zero torque on every axis, not the limit.

Free of rclpy: the node or device feeds it sources, numbers and torques; ``say(kind, text)``
receives each line worth a log (kind: a key to throttle by; the kinds in ``ONCE`` come once
per event and are never to be throttled; ``owner``, the first owner's name, is news rather
than a warning).
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Callable, Hashable
from dataclasses import dataclass

from rw_common.command_guard import FIELDS, TorqueLimits, check
from rw_common.config import Section
from rw_common.source_owner import MAX_SOURCES, SourceOwner
from rw_common.source_owner import ONCE as OWNER_ONCE
from rw_contract.signals import ActuatorTorques
from rw_contract.windows import AHEAD, OLD, RESYNCED, SequenceWindow

APPLY = "apply"        # apply these torques
SAFE = "safe"          # a fault: zero torque now (the plant's safe state)
REFUSED = "refused"    # ignore the command (counted)
ONCE = OWNER_ONCE | {"resync"}   # say kinds not to throttle


@dataclass(frozen=True)
class GateConfig:
    """Sequence window size and resync count, per-source rate limit (1/s) and burst (commands)."""

    window: int
    resync_after: int
    rate_hz: float
    burst: float

    @staticmethod
    def from_config(section: Section) -> GateConfig:
        """``sequence_window``, ``resync_after``, ``rate_limit_hz``, ``burst`` of a section, finished."""
        config = GateConfig(section.integer("sequence_window", 1, 10000),
                            section.integer("resync_after", 2, 1000),
                            section.number("rate_limit_hz", 1.0, 1.0e6), section.number("burst", 1.0, 1.0e5))
        section.finish()
        return config


@dataclass(frozen=True)
class Verdict:
    """What to do with one command, and why (empty for a plain APPLY)."""

    kind: str
    torques: ActuatorTorques = ActuatorTorques()
    reason: str = ""


class CommandGate:
    """Owner, rate limit, sequence window and plausibility of one plant's command input."""

    def __init__(self, limits: TorqueLimits, config: GateConfig,
                 say: Callable[[str, str], None] = lambda kind, text: None,
                 name: Callable[[Hashable], str] = str) -> None:
        """Judge commands against ``limits`` and ``config``; ``name(source)`` names a source in logs."""
        self.limits, self.config, self._say, self._name = limits, config, say, name
        self.window = SequenceWindow(config.window, config.resync_after)
        self.owners = SourceOwner("command", "the actuators", say, name)
        self.counts: Counter[str] = Counter()    # refusals and faults by cause
        self.faulted_fields: Counter[str] = Counter()
        self._buckets: dict[Hashable, tuple[float, float]] = {}   # source -> (tokens, time s)

    # --- at the door, before decoding ------------------------------------------------------
    def admit(self, source: Hashable, now_s: float) -> bool:
        """True when a message of ``source`` at ``now_s`` is worth decoding.

        That is the owner's (or, while there is none, a claimant's) within its rate limit.
        """
        return self.admits_source(source) and self.within_rate(source, now_s)

    def admits_source(self, source: Hashable) -> bool:
        """True for the owner (or, while there is none, a claimant); another source counted."""
        if not self.owners.admits(source):
            self.counts["source"] += 1
            return False
        return True

    @property
    def owner(self) -> Hashable | None:
        """The owner's source (None before the first)."""
        return self.owners.owner

    # --- after decoding ---------------------------------------------------------------------
    def judge(self, source: Hashable, sequence: int, torques: ActuatorTorques,
              refusal: str = "") -> Verdict:
        """The verdict on an admitted command numbered ``sequence``.

        ``refusal``: the caller's own protocol objection (stamp, answered state), '' when none.
        """
        if refusal:
            return self._refused("protocol", f"command {sequence} refused: {refusal}")
        claim = self.owners.vacant
        if claim:
            self.window.reset()
        verdict = self.window.check(sequence)
        if verdict in (OLD, AHEAD):
            return self._refused(f"sequence_{verdict}", f"command {sequence} refused: sequence {verdict} "
                                 f"(window {self.config.window} after {self.window.last})")
        if verdict == RESYNCED:
            self.counts["resynchronised"] += 1
            self._say("resync", f"command sequence resynchronised to {sequence} after "
                                f"{self.config.resync_after} consecutive commands outside the window "
                                f"(resync {self.window.resyncs})")
        if claim:
            self.owners.claim(source)
        plausible = check(torques, self.limits)
        if not plausible.ok:
            self.counts["implausible"] += 1
            self.faulted_fields.update(plausible.nonfinite + plausible.beyond_limit)
            reason = f"command {sequence} implausible ({plausible.text}): zero torque (safe state)"
            self._say("implausible", reason)
            return Verdict(SAFE, ActuatorTorques(), reason)
        return Verdict(APPLY, torques)

    def summary(self) -> dict[str, int]:
        """Counters for run statistics: causes, faulted fields, refused sources, hand-overs."""
        out = {f"refused_{k}": v for k, v in self.counts.items()}
        out.update({f"implausible_{f}": self.faulted_fields[f] for f in FIELDS})
        out["refused_sources"] = len(self.owners.refused_sources)
        out["refused_source_commands"] = self.owners.refused()
        out["hand_overs"] = self.owners.hand_overs
        return out

    def within_rate(self, source: Hashable, now_s: float) -> bool:
        """True while ``source``'s token bucket at ``now_s`` holds a command; a drop counted."""
        rate, burst = self.config.rate_hz, self.config.burst
        tokens, last_s = self._buckets.get(source, (burst, now_s))
        tokens = min(burst, tokens + max(0.0, now_s - last_s) * rate)
        if tokens < 1.0:
            self._buckets[source] = (tokens, now_s)
            if not self.counts["rate"]:
                self._say("rate", f"commands of {self._name(source)} beyond {rate:g}/s (burst {burst:g}) "
                                  "dropped undecoded; counted")
            self.counts["rate"] += 1
            return False
        if len(self._buckets) < MAX_SOURCES or source in self._buckets:
            self._buckets[source] = (tokens - 1.0, now_s)
        return True

    def _refused(self, cause: str, text: str) -> Verdict:
        self.counts[cause] += 1
        self._say(cause, text)
        return Verdict(REFUSED, reason=text)
