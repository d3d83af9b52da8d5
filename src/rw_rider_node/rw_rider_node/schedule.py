"""When the rider publishes, and for which plant time: rider_node's timing rules, free of rclpy.

A RiderCommand's stamp is the plant time from which its demand applies (sample and hold). On
the plant's clock (``clock_source`` state or sim) the rider publishes whenever the clock crosses
the next multiple of 1 / rate_hz (from t = 0); at clock reading t it sends the demand for
t + lead_s, stamped so, and on its very first publication also the demand for t itself, so
that t = 0 is covered. On a wall timer (``clock_source: wall``) every tick publishes, with the
scenario's time counted from the first tick.

Plant clock readings are taken only within ``clock_window`` grid points after the last one taken
(rw_contract.windows.SequenceWindow on the grid index): one reading far ahead (forged, or
a plant's glitch) once moved the next publication there, and the rider fell silent for good.
``resync_after`` consecutive grid points outside the window (a restarted plant counting from 0
again, a long loss) move it, said; every refusal is counted and said.
"""

from __future__ import annotations

from collections.abc import Callable

from rw_contract.windows import AHEAD, OLD, RESYNCED, SequenceWindow

NS_PER_S = 1_000_000_000


class RiderSchedule:
    """The (scenario time, stamp) pairs, ns, to publish at each clock reading."""

    def __init__(self, rate_hz: float, lead_s: float, clock_window: int, resync_after: int,
                 say: Callable[[str], None] = lambda text: None) -> None:
        """Publish every 1 / ``rate_hz`` (Hz), ``lead_s`` (s, >= 0) ahead of the clock.

        ``clock_window`` (grid points) and ``resync_after``: the plant clock's acceptance window;
        ``say(text)`` gets each refusal and resynchronisation.
        """
        self.period_ns = round(NS_PER_S / rate_hz)
        self.lead_ns = round(lead_s * NS_PER_S)
        self.grid = SequenceWindow(clock_window, resync_after)   # plant clock: grid points taken
        self._seen: int | None = None      # the grid point of the last reading, taken or not
        self.refused_readings = 0
        self._say = say
        self.start_ns: int | None = None  # wall timer: the first tick's clock
        self.sent = 0

    def on_plant_clock(self, now_ns: int) -> list[tuple[int, int]]:
        """At plant time now_ns: what to publish (nothing between grid points, nothing off the window)."""
        point = now_ns // self.period_ns
        if point == self._seen:
            return []
        self._seen = point
        verdict = self.grid.check(point)
        if verdict in (OLD, AHEAD):
            self.refused_readings += 1
            self._say(f"reading {now_ns / NS_PER_S:.9g} s refused: {verdict} (window {self.grid.size} "
                      f"rider periods after {self.grid.last * self.period_ns / NS_PER_S:.9g} s)")
            return []
        if verdict == RESYNCED:
            self._say(f"reading resynchronised to {now_ns / NS_PER_S:.9g} s after {self.grid.resync_after} "
                      "consecutive rider periods outside the window")
        return self._at(now_ns, now_ns)

    def restart(self) -> None:
        """A new plant's clock: its first reading is taken wherever it is, and covered from itself."""
        self.grid.reset()
        self._seen = None
        self.sent = 0

    def on_timer(self, now_ns: int) -> list[tuple[int, int]]:
        """At a wall-timer tick (node clock now_ns): what to publish, scenario time from the first tick."""
        if self.start_ns is None:
            self.start_ns = now_ns
        return self._at(now_ns - self.start_ns, now_ns)

    def _at(self, scenario_ns: int, stamp_ns: int) -> list[tuple[int, int]]:
        first = [(scenario_ns, stamp_ns)] if self.sent == 0 and self.lead_ns > 0 else []
        out = first + [(scenario_ns + self.lead_ns, stamp_ns + self.lead_ns)]
        self.sent += len(out)
        return out
