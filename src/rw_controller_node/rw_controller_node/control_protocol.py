"""The controller's protocol on the plant topics, free of rclpy: which state is answered, when, with what.

The controller node feeds it decoded inputs with the host's steady time (s) and publishes the
:class:`Answer` it returns; unit tests drive the same object in microseconds.

- Lock-step (``lockstep``): every plausible state is answered once, as soon as the rider command
  in force at its stamp has arrived (rider_buffer.covers); after ``rider_timeout_s`` of steady
  time without it, anyway, with FAULT_STALE_RIDER and the last good demand (zero when none). An
  implausible state is answered by the watchdog's safe ramp: the plant waits for an answer.
- Realtime: :meth:`on_control_tick` answers the newest state at the control rate (the node
  ticks on the steady clock), or while the state is stale (older than the watchdog's deadline)
  sends the safe ramp.
- States and rider commands each have one owner (rw_common.source_owner: the first publisher
  whose message passed; every other is refused, counted and named once; a hand-over once the
  owner's publisher left the graph, or for the states once a new publisher starts at state 1
  after ``restart_silence_s`` without states, which starts a new run): one forged message from
  a second publisher changes nothing while the plant runs.
- A state is taken only when numbered within ``sequence_window`` after the newest taken
  (rw_contract.windows.SequenceWindow): one forged state numbered 2^64 - 1 locks no real one
  out; ``resync_after`` consecutive outsiders move the window (a plant that jumped), logged.
- A state is taken only stamped from the newest taken's stamp to ``stamp_span_s`` after it
  (rw_contract.windows.StampOrder): one stamped far ahead neither locks the real ones out nor
  gives the controller a step of that length; ``resync_after`` consecutive outsiders, each
  within the span after the one before, move it, logged (lock-step: the refused state gets
  the safe ramp, as an implausible one). One stamped the same is taken: a
  plant frozen until armed repeats its time (refusing those once left a controller that had
  taken one state of a device's previous stream deaf for good).
- A restarted plant (a new simulator, a rebooted device) starts a new run: controller,
  watchdog and rider history start over, as in a fresh node; the command sequence runs on.
  It is a state numbered 1 after at least ``restart_silence_s`` without states, or a stamp
  resynchronisation by more than the span (a device behind a bridge that numbers the states
  on: its clock started again, and the rider's stamps with it; or jumped ahead, which would
  give the controller a step of that length). Back to the stream after one outlier stamped
  within the span is no restart. A state 1 within the stream is refused, and one stamped off:
  one message resets nothing.
- Out-of-order, repeated or implausible states and refused rider commands are counted and said
  (throttled, one line a second per kind).
- Rider stamps are judged against the plant clock, the stamp of the newest state
  (``ProtocolTiming.rider_stamps``): one stamped further ahead than the rider can lead, or older
  than the oldest useful, is refused with FAULT_RIDER_STAMP (on the answers until a good one
  comes) and a line, and never becomes the newest rider command (one stamped 1e5 s ahead
  used to lock every real one out). Those received before any state are judged by the first.
  Until then no rider publisher owns the stream and each one's commands are held apart: after
  the first state one publisher's are in force, of several none; the first publisher to send a
  command after it owns the stream, with its own commands only (an intruder's held command
  stamped just ahead once made the real rider's refused as older).
- Trips and recoveries of the stale-state ramp and of stale-rider answers each say one line
  with their cause (rw_common.trip).

The demand used for a state is the one in force at its stamp (rider_buffer), not the newest
received: a rider publishing ahead may already have sent later ones.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Hashable
from dataclasses import dataclass

from rw_common.source_owner import MAX_SOURCES, SourceOwner
from rw_common.trip import Trip
from rw_contract import faults
from rw_contract.readout import SensorReadout
from rw_contract.signals import ActuatorTorques, ControlOutput, Measurement, RiderDemand
from rw_contract.topics import RIDER, STATE
from rw_contract.windows import AHEAD, OLD, RESYNCED, SequenceWindow, StampOrder, StampWindow
from rw_controller_node.controller import RollController
from rw_controller_node.rider_buffer import RiderBuffer, covers
from rw_controller_node.rider_guard import RiderLimits, check_rider
from rw_controller_node.watchdog import StateWatchdog, WatchdogLimits

NS_PER_S = 1_000_000_000


@dataclass(frozen=True)
class ProtocolTiming:
    """Trigger and rider timing: lock-step or realtime, rider period and timeout (s), buffer depth.

    ``rider_stamps``: the window of rider stamps around the newest state's (s).
    """

    lockstep: bool
    rider_period_s: float
    rider_timeout_s: float
    rider_buffer_depth: int
    rider_stamps: StampWindow = StampWindow(future_s=0.1, max_age_s=1.0)


@dataclass(frozen=True)
class Answer:
    """What to publish: the output (after the watchdog and the rider guard) answering a state at t_s."""

    output: ControlOutput
    state_sequence: int
    t_s: float                         # the answered state's plant time, s


@dataclass
class ProtocolCounters:
    """What the protocol refused or did instead of a normal answer, counted since start."""

    rejected_out_of_order: int = 0     # states out of their number or stamp window; rider commands older
    rejected_rider: int = 0            # rider commands with a non-finite field, or of a publisher beyond
                                       # MAX_SOURCES before the first state
    rejected_rider_stamp: int = 0      # rider commands stamped off the plant clock
    stale_rider_answers: int = 0       # lock-step answers given without the rider command in force
    rider_waits: int = 0               # lock-step states that waited for their rider command
    plant_restarts: int = 0            # runs begun: state 1 after a silence, clock jump, new plant publisher
    state_resyncs: int = 0             # state number or stamp windows moved by consecutive outsiders
    safe_commands: int = 0             # answers of the watchdog's ramp


class ControlProtocol:
    """Answers states by the lock-step or realtime rules, behind the state watchdog and rider guard."""

    def __init__(self, new_controller: Callable[[], RollController], watchdog_limits: WatchdogLimits,
                 rider_limits: RiderLimits, timing: ProtocolTiming,
                 say: Callable[[str, str], None] = lambda kind, text: None,
                 name: Callable[[str, Hashable], str] = lambda topic, source: str(source)) -> None:
        """Answer states with the controller ``new_controller`` builds (afresh on a plant restart).

        ``say(kind, text)`` receives one line per event worth a log (kind: a short key to throttle
        by; those of rw_common.source_owner.ONCE come once per event); ``name(topic, source)``
        names a publisher of ``topic`` in those lines.
        """
        self._new_controller, self._timing, self._say = new_controller, timing, say
        self._rider_name = lambda source: name(RIDER.name, source)
        self.state_owner, self.rider_owner = (
            SourceOwner(noun, topic, say, lambda source, topic=topic: name(topic, source))
            for noun, topic in (("state", STATE.name), ("rider command", RIDER.name)))
        self._rider_limits = rider_limits
        self._rider_period_ns = round(timing.rider_period_s * NS_PER_S)
        self.watchdog = StateWatchdog(watchdog_limits)
        limits = watchdog_limits
        self._states = SequenceWindow(limits.sequence_window, limits.resync_after)
        self._stamps = StampOrder(round(limits.stamp_span_s * NS_PER_S), limits.resync_after)
        self.counters = ProtocolCounters()
        self.stale_state = Trip("stale-state ramp", lambda text: say("trip", text))
        self.stale_rider = Trip("stale-rider answers", lambda text: say("trip", text))
        self._stamp_fault = ""                 # why the last rider command was refused by its stamp
        self._start_run()
        self._last_out: ControlOutput | None = None
        self.answered_sequence = 0     # state_sequence of the newest answer

    def _start_run(self) -> None:
        self.controller = self._new_controller()
        self._state: tuple[int, int, SensorReadout] | None = None   # newest accepted: sequence, ns, readout
        self._state_received_s = 0.0
        self._pending_since_s: float | None = None   # lock-step: steady time the newest state began waiting
        self._riders = self._new_riders()   # the rider commands in use
        self._riders_source = self.rider_owner.owner    # whose they are (None: nobody's yet)
        self._early: dict[Hashable, RiderBuffer] = {}   # no owner, no state yet: each publisher's apart
        self._rider_faults, self._rider_text = 0, ""

    def _new_riders(self) -> RiderBuffer:
        return RiderBuffer(self._timing.rider_buffer_depth)

    def rejected_messages(self) -> int:
        """Every input message refused so far: another publisher's, out of order, implausible, non-finite."""
        c = self.counters
        return (c.rejected_out_of_order + c.rejected_rider + c.rejected_rider_stamp
                + self.watchdog.rejected_messages + self.state_owner.refused() + self.rider_owner.refused())

    def on_state(self, source: Hashable, sequence: int, stamp_ns: int, readout: SensorReadout,
                 now_s: float) -> Answer | None:
        """A state of publisher ``source`` received at ``now_s``: judged, kept, answered (lock-step).

        Lock-step: answered once the rider command in force at its stamp is held.
        """
        owners = self.state_owner
        if sequence == 1 and source != owners.owner and self._silent_for(now_s):
            owners.lost(f"no state for {now_s - self._state_received_s:.3g} s, and a new publisher "
                        "starts at state 1")             # a plant restarted in a new process
        if not owners.admits(source):
            return None
        if owners.vacant and owners.owner not in (None, source):
            self._restart(f"state {sequence} from a new publisher after the owner's left")
        if not self._take_sequence(sequence, now_s):
            return None
        if not self._take_stamp(sequence, stamp_ns):      # the owner's clock is off: a fault
            return self._safe(now_s, sequence) if self._timing.lockstep else None
        owners.claim(source)
        if self.watchdog.on_state(readout, now_s):     # implausible (counted by the watchdog)
            self._say("state_implausible", f"state {sequence} refused: {self.watchdog.reason}")
            return self._safe(now_s, sequence) if self._timing.lockstep else None
        first = self._state is None
        self._state, self._state_received_s = (sequence, stamp_ns, readout), now_s
        if first:
            self._judge_early_riders(stamp_ns)
        if not self._timing.lockstep:
            return None
        self._pending_since_s = now_s
        answer = self._answer_if_covered()
        self.counters.rider_waits += answer is None
        return answer

    def on_rider(self, source: Hashable, stamp_ns: int, demand: RiderDemand) -> Answer | None:
        """A rider command of publisher ``source`` stamped ``stamp_ns``: judged, guarded, held.

        Lock-step: the waiting state answered. Its publisher owns the rider commands from the
        first one that passed once a state gave the plant's clock (before it, none is judged,
        and each publisher's are held apart).
        """
        owners = self.rider_owner
        if not owners.admits(source):
            return None
        if owners.vacant and self._state is None:
            early = self._early_riders(source)
            if early is not None:
                self._hold(early, stamp_ns, demand)
            return None
        if self._state is not None:
            why = self._timing.rider_stamps.judge(stamp_ns, self._state[1])
            if why:
                self._refuse_stamp(stamp_ns, why)
                return None
        if owners.vacant and source != self._riders_source:    # a claim: its own commands only
            self._riders, self._riders_source = self._new_riders(), source
        if not self._hold(self._riders, stamp_ns, demand):
            return None
        owners.claim(source)
        return self._answer_if_covered() if self._timing.lockstep else None

    def _early_riders(self, source: Hashable) -> RiderBuffer | None:
        """The buffer of ``source``'s commands held before the first state (None: too many publishers)."""
        if source not in self._early and len(self._early) >= MAX_SOURCES:
            self.counters.rejected_rider += 1
            name = self._rider_name(source)
            self._say("rider_publishers", f"rider command of {name} refused: {MAX_SOURCES} publishers sent "
                                          "rider commands before the first state")
            return None
        if source not in self._early:
            self._early[source] = self._new_riders()
        return self._early[source]

    def _hold(self, riders: RiderBuffer, stamp_ns: int, demand: RiderDemand) -> bool:
        """Hold a rider command in ``riders``, guarded; False when older than the newest there."""
        newest_ns = riders.newest_stamp()
        if newest_ns is not None and stamp_ns < newest_ns:
            self.counters.rejected_out_of_order += 1
            self._say("rider_order", f"rider command stamped {stamp_ns / NS_PER_S:.9g} s refused: older than "
                                     f"the newest taken ({newest_ns / NS_PER_S:.9g} s)")
            return False
        self._stamp_fault = ""
        check = check_rider(demand, self._rider_limits)
        if check.demand is None:
            self.counters.rejected_rider += 1          # the last good demand stays in force
            self._say("rider_refused", check.reason)
        riders.add(stamp_ns, check)
        return True

    def _refuse_stamp(self, stamp_ns: int, why: str) -> None:
        """Count and say a rider command refused for its stamp; its fault bit rides on the answers."""
        self.counters.rejected_rider_stamp += 1
        t_s = self._state[1] / NS_PER_S
        self._stamp_fault = f"rider command refused: {why} of the plant's t = {t_s:.6f} s"
        self._say("rider_stamp", f"{self._stamp_fault} (stamp {stamp_ns / NS_PER_S:.6g} s; "
                                 f"{self.counters.rejected_rider_stamp} refused so far)")

    def _judge_early_riders(self, stamp_ns: int) -> None:
        """Judge the rider commands held before the first state by its stamp (the plant clock now known).

        Held apart by publisher (no owner yet, or the owner lost: its commands are one publisher's),
        one publisher's are in force after it, of several none: the first to send after this
        state owns the stream.
        """
        limit_ns = stamp_ns + round(self._timing.rider_stamps.future_s * NS_PER_S)
        early, self._early = self._early, {}
        if self.rider_owner.vacant and self._riders_source is not None:
            early.setdefault(self._riders_source, self._riders)
            self._riders, self._riders_source = self._new_riders(), None
        for riders in (self._riders, *early.values()):
            for _ in range(riders.discard_after(limit_ns)):
                self._refuse_stamp(limit_ns + 1, "stamped in the future, before the first state")
        left = [source for source, riders in early.items() if riders.newest_stamp() is not None]
        if len(left) == 1:
            self._riders, self._riders_source = early[left[0]], left[0]
        elif left:
            names = ", ".join(map(self._rider_name, left))
            self._say("rider_sources", f"rider commands of {len(left)} publishers before the first state "
                                       f"({names}): none in force; the first to send after it owns the "
                                       "rider commands")

    def on_rider_check(self, now_s: float) -> Answer | None:
        """Lock-step, every ``rider_timeout_s`` / 4: answer a state that waited too long for its rider."""
        if self._pending_since_s is None or now_s - self._pending_since_s < self._timing.rider_timeout_s:
            return None
        self.counters.stale_rider_answers += 1
        self._say("stale_rider", f"no rider command for state {self._state[0]} within "
                                 f"{self._timing.rider_timeout_s} s; answering with the last one")
        return self._answer(self._state_received_s, stale_rider=True)

    def on_control_tick(self, now_s: float) -> Answer | None:
        """Realtime, at the control rate: the newest state answered, or the safe ramp while it is stale."""
        if self._state is None:
            return None
        if self.watchdog.stale(now_s):
            return self._safe(now_s, self.answered_sequence)
        return self._answer(now_s, stale_rider=not self._riders.has_demand())

    def _take_sequence(self, sequence: int, now_s: float) -> bool:
        """True when state ``sequence`` (received at steady ``now_s``) is the next to take; else refused."""
        limits = self.watchdog.limits
        if sequence == 1 and self._silent_for(now_s):
            self._restart(f"state 1 after state {self._state[0]} and "
                          f"{now_s - self._state_received_s:.3g} s without states")
        verdict = self._states.check(sequence)
        if verdict in (OLD, AHEAD):
            return self._refused_state("state_order", f"state {sequence} refused: sequence {verdict} "
                                       f"(window {limits.sequence_window} after {self._states.last})")
        if verdict == RESYNCED:
            self._resynced(f"state sequence resynchronised to {sequence} after {limits.resync_after} "
                           "consecutive states outside the window")
        return True

    def _silent_for(self, now_s: float) -> bool:
        """True when a state was taken, and none for ``restart_silence_s`` up to ``now_s``."""
        return (self._state is not None
                and now_s - self._state_received_s >= self.watchdog.limits.restart_silence_s)

    def _take_stamp(self, sequence: int, stamp_ns: int) -> bool:
        """True when state ``sequence`` stamped ``stamp_ns`` is in order; else refused, counted and said."""
        limits, before_ns = self.watchdog.limits, self._stamps.last
        verdict = self._stamps.check(stamp_ns)
        if verdict in (OLD, AHEAD):
            where = "before" if verdict == OLD else f"more than {limits.stamp_span_s:g} s after"
            return self._refused_state("state_stamp", f"state {sequence} refused: stamped "
                                       f"{stamp_ns / NS_PER_S:.9g} s, {where} the newest taken "
                                       f"({self._stamps.last / NS_PER_S:.9g} s)")
        if verdict == RESYNCED:
            self._resynced(f"state stamps resynchronised to {stamp_ns / NS_PER_S:.9g} s after "
                           f"{limits.resync_after} consecutive states out of order")
            if abs(stamp_ns - before_ns) > self._stamps.span:   # not one outlier of the stream left behind
                self._restart(f"the plant's clock jumped from {before_ns / NS_PER_S:.9g} s to "
                              f"{stamp_ns / NS_PER_S:.9g} s")
                self._states.check(sequence)
                self._stamps.check(stamp_ns)   # the new run's first state
        return True

    def _refused_state(self, kind: str, text: str) -> bool:
        """A state refused by one of its windows: counted, said; False."""
        self.counters.rejected_out_of_order += 1
        self._say(kind, text)
        return False

    def _resynced(self, text: str) -> None:
        """A state window moved by consecutive outsiders: counted, said."""
        self.counters.state_resyncs += 1
        self._say("state_resync", text)

    def _restart(self, cause: str) -> None:
        """The plant restarted (a new simulator, a rebooted device), as ``cause`` says: a new run."""
        self.counters.plant_restarts += 1
        self._say("plant_restart", f"{cause}: the plant restarted; controller, watchdog and rider "
                                   "history reset")
        self.watchdog = StateWatchdog(self.watchdog.limits)
        self._states.reset()
        self._stamps.reset()
        self.answered_sequence = 0
        self._start_run()

    def _answer_if_covered(self) -> Answer | None:
        if self._pending_since_s is None or not covers(self._riders.newest_stamp(), self._state[1],
                                                       self._rider_period_ns):
            return None
        return self._answer(self._state_received_s, stale_rider=False)

    def _answer(self, now_s: float, stale_rider: bool) -> Answer:
        """One controller step on the newest state (judged by the watchdog at ``now_s``)."""
        self._pending_since_s = None
        sequence, stamp_ns, readout = self._state
        out = self.controller.step(_measurement(readout), self._demand_at(stamp_ns))
        self.stale_rider.update(stale_rider, now_s, "no rider command in force at the state's stamp")
        if stale_rider:
            out = dataclasses.replace(out, faults=out.faults | faults.STALE_RIDER)
        return self._emit(self._guarded(out, now_s), sequence, stamp_ns / NS_PER_S, now_s)

    def _demand_at(self, stamp_ns: int) -> RiderDemand:
        """The guarded rider demand in force at ``stamp_ns`` (zero when none); keeps its flags."""
        held = self._riders.take(stamp_ns)
        if held is None:
            return RiderDemand()
        self._rider_faults, self._rider_text = held.faults, held.reason
        return held.demand if held.demand is not None else RiderDemand()

    def _safe(self, now_s: float, state_sequence: int) -> Answer:
        """The watchdog's ramp of the last torques, answering ``state_sequence``."""
        self.counters.safe_commands += 1
        last = self._last_out or ControlOutput(torques=ActuatorTorques(), mode="safe")
        t_s = self._state[1] / NS_PER_S if self._state is not None else 0.0
        return self._emit(self._guarded(last, now_s), state_sequence, t_s, now_s)

    def _guarded(self, out: ControlOutput, now_s: float) -> ControlOutput:
        """``out`` through the state watchdog, with the rider guard's flags and the fault text."""
        w = self.watchdog.filter(now_s, out.torques)
        self.stale_state.update(bool(w.faults & faults.STALE_STATE), now_s, w.reason)
        bits = out.faults | w.faults | self._rider_faults | (faults.RIDER_STAMP if self._stamp_fault else 0)
        notes = (faults.describe(bits), w.reason, self._rider_text, self._stamp_fault)
        text = "; ".join(t for t in notes if t)
        return dataclasses.replace(out, torques=w.torques, faults=bits, fault_text=text,
                                   mode="safe" if w.safe else out.mode)

    def _emit(self, out: ControlOutput, state_sequence: int, t_s: float, now_s: float) -> Answer:
        self.answered_sequence = max(self.answered_sequence, state_sequence)
        self._last_out = out
        return Answer(out, state_sequence, t_s)


def _measurement(r: SensorReadout) -> Measurement:
    return Measurement.from_sensors(r.time_s, r.orientation_xyzw, r.angular_velocity_rad_s, r.joint_names,
                                    r.joint_positions, r.joint_velocities, r.forward_speed_m_s)
