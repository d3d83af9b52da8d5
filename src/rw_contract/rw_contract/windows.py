"""Acceptance windows for numbered and stamped inputs: which message a receiver takes as the next one.

A receiver that took "any larger number" as the newest could be blinded by one message numbered
2^64 - 1: every real one after it looks old. Here a number is taken only inside a window of the
next ``size`` numbers after the last one taken (:class:`SequenceWindow`), a stamp only within a
tolerance of the receiver's own notion of now (:class:`StampWindow`), and a stream's stamps only
in order and not far ahead of the last one taken (:class:`StampOrder`).

A sender that really jumped (a device that rebooted and counts from 1 again, or whose clock
starts again, a link that lost more than a window of frames) is followed again by a
*resynchronisation*: ``resync_after`` consecutive numbers (each the previous + 1) outside the
window move it there, or as many consecutive stamps outside theirs (each within the span after
the one before). One forged number or stamp never does; the caller logs every
resynchronisation (the model is MAVLink 2's per-link sequence and timestamp rules, and
rosbag2's refusal of out-of-order stamps).
"""

from __future__ import annotations

from dataclasses import dataclass

ACCEPTED = "accepted"          # inside the window (or the first number of a stream)
RESYNCED = "resynchronised"    # the resync_after-th consecutive number outside the window
OLD = "old"                    # not newer than the last one taken (repeated, late, a sender counting again)
AHEAD = "ahead"                # more than the window beyond the last one taken


class _Follower:
    """The last value taken from a stream, and the run of consecutive outsiders that moves it."""

    def __init__(self, resync_after: int) -> None:
        if resync_after < 2:
            raise ValueError(f"resync_after = {resync_after} must be >= 2")
        self.resync_after = resync_after
        self.last: int | None = None
        self.resyncs = 0
        self._outsider: int | None = None     # the last value refused, and how many in a row
        self._streak = 0

    def reset(self) -> None:
        """Forget the stream: the next value is taken as its first (a new sender)."""
        self.last, self._outsider, self._streak = None, None, 0

    def _inside(self, n: int) -> bool:
        """Whether ``n`` is inside the window after ``last`` (not None)."""
        raise NotImplementedError

    def _continues(self, outsider: int, n: int) -> bool:
        """Whether ``n`` continues the run of refused values ending with ``outsider``."""
        raise NotImplementedError

    def _follow(self, n: int) -> str | None:
        """ACCEPTED or RESYNCED when ``n`` is taken, None when refused."""
        if self.last is None or self._inside(n):
            self.last, self._outsider, self._streak = n, None, 0
            return ACCEPTED
        consecutive = self._outsider is not None and self._continues(self._outsider, n)
        self._streak = self._streak + 1 if consecutive else 1
        self._outsider = n
        if self._streak < self.resync_after:
            return None
        self.last, self._outsider, self._streak = n, None, 0
        self.resyncs += 1
        return RESYNCED


class SequenceWindow(_Follower):
    """Takes n when last < n <= last + size; resynchronises on ``resync_after`` consecutive outsiders."""

    def __init__(self, size: int, resync_after: int) -> None:
        """A window of ``size`` (>= 1) numbers; ``resync_after`` (>= 2) consecutive outsiders move it."""
        if size < 1:
            raise ValueError(f"size = {size} must be >= 1")
        super().__init__(resync_after)
        self.size = size

    def check(self, n: int) -> str:
        """The verdict on number ``n``: ACCEPTED or RESYNCED (taken), OLD or AHEAD (refused)."""
        return self._follow(n) or (OLD if n <= self.last else AHEAD)

    def _inside(self, n: int) -> bool:
        return self.last < n <= self.last + self.size

    def _continues(self, outsider: int, n: int) -> bool:
        return n == outsider + 1


class StampOrder(_Follower):
    """Takes a stamp t when last <= t <= last + span; resynchronises on ``resync_after`` outsiders in a row.

    An equal stamp is taken: a plant frozen until armed (or paused) repeats its time, and the
    sequence number, not the stamp, tells its states apart. Outsiders are consecutive when each
    is within ``span`` after the one before (a clock that went back, or jumped ahead, and runs on).
    """

    def __init__(self, span: int, resync_after: int) -> None:
        """Stamps up to ``span`` (>= 0, in the stamps' unit) after the last; ``resync_after`` >= 2."""
        if span < 0:
            raise ValueError(f"span = {span} must be >= 0")
        super().__init__(resync_after)
        self.span = span

    def check(self, stamp: int) -> str:
        """The verdict on ``stamp``: ACCEPTED or RESYNCED (taken), OLD or AHEAD (refused)."""
        return self._follow(stamp) or (OLD if stamp < self.last else AHEAD)

    def _inside(self, stamp: int) -> bool:
        return self.last <= stamp <= self.last + self.span

    def _continues(self, outsider: int, stamp: int) -> bool:
        return outsider <= stamp <= outsider + self.span


@dataclass(frozen=True)
class StampWindow:
    """Stamps taken within [now - max_age_s, now + future_s] of the receiver's reference time, s."""

    future_s: float
    max_age_s: float

    def __post_init__(self) -> None:
        """Refuse negative tolerances."""
        if not (self.future_s >= 0.0 and self.max_age_s >= 0.0):
            raise ValueError(f"future_s = {self.future_s} and max_age_s = {self.max_age_s} must be >= 0")

    def judge(self, stamp_ns: int, now_ns: int) -> str:
        """'' when ``stamp_ns`` is acceptable at ``now_ns``, else why not (both ns, one clock)."""
        ahead_s = (stamp_ns - now_ns) * 1e-9
        if ahead_s > self.future_s:
            return f"stamped {ahead_s:.6g} s in the future (tolerance {self.future_s:g} s)"
        if -ahead_s > self.max_age_s:
            return f"stamped {-ahead_s:.6g} s in the past (oldest accepted {self.max_age_s:g} s)"
        return ""
