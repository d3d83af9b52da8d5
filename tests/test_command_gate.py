"""The plant's command input without ROS: windows, owner, rate limit, plausibility, hold (pure logic)."""

import math

import pytest

from rw_common.command_gate import APPLY, REFUSED, SAFE, CommandGate, GateConfig
from rw_common.command_guard import TorqueLimits, check
from rw_common.command_hold import CommandHold
from rw_common.trip import Trip
from rw_contract.signals import ActuatorTorques
from rw_contract.windows import ACCEPTED, AHEAD, OLD, RESYNCED, SequenceWindow, StampOrder, StampWindow

LIMITS = TorqueLimits(500.0, 100.0, 2000.0)
CONFIG = GateConfig(window=16, resync_after=3, rate_hz=2000.0, burst=50.0)
U64_MAX = 2 ** 64 - 1


def test_a_window_takes_the_next_numbers_only():
    w = SequenceWindow(size=4, resync_after=3)
    assert w.check(10) == ACCEPTED                      # the first number of a stream
    assert [w.check(n) for n in (11, 15, 14, 15, 20)] == [ACCEPTED, ACCEPTED, OLD, OLD, AHEAD]
    assert w.last == 15


def test_one_huge_number_neither_blinds_nor_moves_the_window():
    w = SequenceWindow(size=16, resync_after=3)
    w.check(1)
    assert w.check(U64_MAX) == AHEAD
    assert [w.check(n) for n in range(2, 50)] == [ACCEPTED] * 48
    assert w.resyncs == 0


def test_consecutive_outsiders_resynchronise_a_sender_that_restarted():
    w = SequenceWindow(size=16, resync_after=3)
    for n in range(1, 101):
        w.check(n)
    assert [w.check(n) for n in (1, 2, 3, 4)] == [OLD, OLD, RESYNCED, ACCEPTED]
    assert w.resyncs == 1 and w.last == 4
    assert [w.check(n) for n in (500, 7, 501)] == [AHEAD, ACCEPTED, AHEAD]     # not consecutive: no resync


def test_stamps_in_order_take_a_repeated_one_and_refuse_one_back_or_far_ahead():
    order = StampOrder(span=10, resync_after=3)
    assert [order.check(t) for t in (0, 0, 0, 5, 4, 5, 16, 15)] == [ACCEPTED] * 4 + [OLD, ACCEPTED, AHEAD,
                                                                                 ACCEPTED]
    assert order.last == 15 and order.resyncs == 0


def test_one_stamp_far_ahead_neither_blinds_nor_moves_and_a_clock_that_jumped_is_followed():
    order = StampOrder(span=10, resync_after=3)
    order.check(100)
    assert order.check(U64_MAX) == AHEAD
    assert [order.check(t) for t in (101, 102)] == [ACCEPTED] * 2 and order.resyncs == 0
    assert [order.check(t) for t in (0, 2, 2, 3)] == [OLD, OLD, RESYNCED, ACCEPTED]   # went back, runs on
    assert order.resyncs == 1 and order.last == 3
    assert [order.check(t) for t in (50, 1, 70, 75, 86)] == [AHEAD, OLD, AHEAD, AHEAD, AHEAD]   # not in a row
    assert order.resyncs == 1 and order.last == 3


def test_a_stamp_window_refuses_the_future_and_the_stale():
    window = StampWindow(future_s=0.01, max_age_s=0.05)
    now = 2_000_000_000
    assert window.judge(now, now) == "" and window.judge(now + 9_000_000, now) == ""
    assert "future" in window.judge(now + round(1e5 * 1e9), now)
    assert "past" in window.judge(now - 60_000_000, now)


def _gate(lines=None):
    return CommandGate(LIMITS, CONFIG, say=lambda kind, text: (lines if lines is not None else []).append(
        (kind, text)))


def test_the_first_source_owns_and_any_other_is_refused_and_named_once():
    lines = []
    gate = _gate(lines)
    owner, intruder = b"controller", b"intruder"
    assert gate.admit(owner, 0.0) and gate.judge(owner, 1, ActuatorTorques(1.0)).kind == APPLY
    assert gate.owner == owner
    for k in range(5):
        assert not gate.admit(intruder, 0.001 * k)
    assert gate.admit(owner, 0.01)
    assert gate.judge(owner, 2, ActuatorTorques(2.0)).torques.reaction_wheel_n_m == 2.0
    assert gate.owners.refused_sources[intruder] == 5 and gate.counts["source"] == 5
    assert sum("refused commands from b'intruder'" in text for _, text in lines) == 1
    assert [kind for kind, _ in lines].count("owner") == 1


def test_the_owner_changes_only_after_it_is_declared_lost():
    lines = []
    gate = _gate(lines)
    gate.admit(b"a", 0.0)
    gate.judge(b"a", 1, ActuatorTorques())
    assert not gate.admit(b"b", 0.0)
    gate.owners.lost("its publisher left the graph")
    assert gate.admit(b"b", 0.1)
    assert gate.judge(b"b", 1, ActuatorTorques(3.0)).kind == APPLY     # a new owner counts from 1 again
    assert gate.owner == b"b" and gate.owners.hand_overs == 1
    assert not gate.admit(b"a", 0.2)
    assert any("hand-over" in text and "was b'a'" in text for _, text in lines)


@pytest.mark.parametrize("torques, fields", [
    (ActuatorTorques(1e300, 0.0, 0.0), ["reaction_wheel_n_m"]),
    (ActuatorTorques(501.0, 0.0, 0.0), ["reaction_wheel_n_m"]),
    (ActuatorTorques(0.0, math.nan, -math.inf), ["steer_n_m", "drive_n_m"]),
    (ActuatorTorques(10.0, 100.5, 0.0), ["steer_n_m"]),
])
def test_an_implausible_command_of_the_owner_is_a_fault_not_a_clamp(torques, fields):
    gate = _gate()
    gate.admit(b"a", 0.0)
    gate.judge(b"a", 1, ActuatorTorques(5.0))
    gate.admit(b"a", 0.002)
    verdict = gate.judge(b"a", 2, torques)
    assert verdict.kind == SAFE and verdict.torques == ActuatorTorques()      # zero on every axis
    assert all(field in verdict.reason for field in fields)
    assert sorted(f for f, n in gate.faulted_fields.items() if n) == sorted(fields)
    assert check(torques, LIMITS).beyond_limit or check(torques, LIMITS).nonfinite


def test_an_implausible_first_command_is_a_fault_of_the_owner_it_makes():
    gate = _gate()
    gate.admit(b"controller", 0.0)
    assert gate.judge(b"controller", 1, ActuatorTorques(math.nan)).kind == SAFE
    assert gate.owner == b"controller"
    assert not gate.admit(b"x", 0.0)


def test_the_owners_numbers_are_checked_and_a_protocol_objection_refuses():
    gate = _gate()
    for seq in (1, 2):
        gate.admit(b"a", 0.0)
        gate.judge(b"a", seq, ActuatorTorques())
    assert gate.judge(b"a", 2, ActuatorTorques()).kind == REFUSED                  # repeated
    assert gate.judge(b"a", U64_MAX, ActuatorTorques()).kind == REFUSED            # far ahead
    assert gate.judge(b"a", 3, ActuatorTorques(), "answers state 9, newest 4").kind == REFUSED
    # the objection took no number
    assert gate.judge(b"a", 3, ActuatorTorques()).kind == APPLY
    assert gate.counts["sequence_old"] == 1 and gate.counts["sequence_ahead"] == 1
    assert gate.counts["protocol"] == 1


def test_a_flood_from_the_owner_is_cut_to_its_rate_at_the_door():
    gate = CommandGate(LIMITS, GateConfig(16, 3, rate_hz=500.0, burst=5.0))
    admitted = sum(gate.admit(b"a", k * 1e-4) for k in range(1000))      # 10 kHz for 0.1 s
    assert 5 + 50 - 2 <= admitted <= 5 + 50 + 1                          # the burst, then 500/s
    assert gate.counts["rate"] == 1000 - admitted


def test_the_hold_speaks_when_it_trips_and_when_it_recovers():
    lines = []
    hold = CommandHold(0.05, say=lines.append)
    assert hold.torques(0.0) == ActuatorTorques() and not lines      # nothing said before the first command
    hold.accept(ActuatorTorques(7.0), 0.0)
    assert hold.torques(0.04).reaction_wheel_n_m == 7.0
    assert hold.torques(0.06) == ActuatorTorques() and hold.stale_events == 1
    hold.accept(ActuatorTorques(8.0), 0.1)
    assert hold.torques(0.1).reaction_wheel_n_m == 8.0
    hold.safe_stop(0.11, "command 9 implausible")
    assert hold.torques(0.111) == ActuatorTorques() and hold.stale_events == 2
    assert lines[0].startswith("zero-torque hold tripped (no accepted command for 0.05 s)")
    assert lines[1].startswith("zero-torque hold recovered after 0.040 s")
    assert "command 9 implausible" in lines[2]


def test_a_trip_counts_its_onsets_only():
    lines = []
    trip = Trip("stale state", lines.append)
    for t, active in enumerate([False, True, True, False, False, True]):
        trip.update(active, float(t), "no state for 0.05 s")
    assert trip.trips == 2 and trip.active and len(lines) == 3
