"""The controller's protocol as a plain object (rw_controller_node.control_protocol): no ROS, no timing.

Every case drives ControlProtocol with hand-made states and rider commands and a steady time the
test chooses, so the results do not depend on the host.
"""

import math

import pytest

from rw_common.config import load_yaml
from rw_contract import faults
from rw_contract.readout import SensorReadout
from rw_contract.signals import RiderDemand
from rw_controller_node.control_protocol import ControlProtocol, ProtocolTiming
from rw_controller_node.controller import RollController
from rw_controller_node.rider_guard import RiderLimits
from rw_controller_node.watchdog import WatchdogLimits

CONTROLLER = "package://rw_controller_node/config/controller.yaml"
LIMITS = WatchdogLimits.from_config(load_yaml("package://rw_controller_node/config/state_watchdog.yaml"))
RIDER_LIMITS = RiderLimits(1.0, 100.0, 100.0)
PERIOD_S = 0.002
NS = 1_000_000_000
PLANT, RIDER = b"plant GID", b"rider GID"         # the publishers of the states and the rider commands


def protocol(lockstep=True, said=None):
    timing = ProtocolTiming(lockstep=lockstep, rider_period_s=PERIOD_S, rider_timeout_s=1.0,
                            rider_buffer_depth=16)
    return ControlProtocol(lambda: RollController.from_config(CONTROLLER, mode="zero_ref"), LIMITS,
                           RIDER_LIMITS, timing, say=(lambda kind, text: said.append((kind, text)))
                           if said is not None else (lambda kind, text: None))


def readout(t_s, roll_rad=0.05, wheel_rad_s=0.0, rate=0.0):
    attitude = (math.sin(roll_rad / 2), 0.0, 0.0, math.cos(roll_rad / 2))
    return SensorReadout(time_s=t_s, orientation_xyzw=attitude, angular_velocity_rad_s=(rate, 0.0, 0.0),
                         linear_acceleration_m_s2=(0.0, 0.0, 9.81), joint_names=("reaction_wheel",),
                         joint_positions=(0.0,), joint_velocities=(wheel_rad_s,), forward_speed_m_s=0.0)


def steer(n_m):
    """A rider demand of steer torque ``n_m`` (N m), passed straight through."""
    return RiderDemand(steer_torque_direct=True, steer_torque_demand_n_m=n_m)


def state(p, seq, now_s=0.0, **kw):
    t_s = (seq - 1) * PERIOD_S
    return p.on_state(PLANT, seq, round(t_s * NS), readout(t_s, **kw), now_s)


def test_lockstep_state_waits_for_the_rider_command_that_covers_it():
    p = protocol()
    assert state(p, 1) is None                        # no rider command yet: waits
    assert p.counters.rider_waits == 1
    answer = p.on_rider(RIDER, 0, RiderDemand())
    assert answer is not None and answer.state_sequence == 1 and answer.t_s == 0.0
    assert answer.output.faults & faults.STALE_RIDER == 0
    assert p.on_rider(RIDER, round(PERIOD_S * NS), RiderDemand()) is None     # nothing waiting
    answer = state(p, 2)                              # covered by the command already held
    assert answer.state_sequence == 2 and p.counters.rider_waits == 1


def test_lockstep_answer_uses_the_demand_in_force_at_the_state_stamp_not_the_newest():
    p = protocol()
    p.on_rider(RIDER, 0, RiderDemand(steer_angle_demand_rad=0.01))
    p.on_rider(RIDER, round(2 * PERIOD_S * NS), RiderDemand(steer_angle_demand_rad=5.0))   # ahead, clamped
    first = state(p, 1)
    assert first.state_sequence == 1 and "clamped" not in first.output.fault_text
    state(p, 2)
    third = state(p, 3)                               # stamped 2 periods: the clamped one is in force
    assert "rider steer_angle_demand_rad 5 clamped to 1" in third.output.fault_text


def test_lockstep_rider_timeout_answers_with_the_stale_rider_fault():
    said = []
    p = protocol(said=said)
    assert state(p, 1, now_s=10.0) is None
    assert p.on_rider_check(10.5) is None             # within rider_timeout_s
    answer = p.on_rider_check(11.0)
    assert answer.state_sequence == 1 and answer.output.faults & faults.STALE_RIDER
    assert p.counters.stale_rider_answers == 1 and "stale_rider" in [kind for kind, _ in said]
    assert p.on_rider_check(12.0) is None             # answered once


def test_lockstep_implausible_state_gets_the_safe_ramp_and_is_counted():
    p = protocol()
    p.on_rider(RIDER, 0, RiderDemand())
    assert state(p, 1) is not None
    answer = state(p, 2, rate=100.0)                  # body rate beyond max_body_rate_rad_s
    assert answer.state_sequence == 2 and answer.output.mode == "safe"
    assert answer.output.faults & faults.IMPLAUSIBLE_STATE
    assert p.rejected_messages() == 1 and p.counters.safe_commands == 1


def test_out_of_order_states_and_rider_commands_are_refused():
    p = protocol()
    p.on_rider(RIDER, round(PERIOD_S * NS), RiderDemand())
    assert p.on_rider(RIDER, 0, RiderDemand()) is None       # older than the last
    state(p, 3)
    assert state(p, 2) is None and state(p, 3) is None
    assert p.counters.rejected_out_of_order == 3


def test_nonfinite_rider_command_is_refused_and_the_last_good_one_stays():
    said = []
    p = protocol(said=said)
    p.on_rider(RIDER, 0, RiderDemand(steer_angle_demand_rad=0.01))
    p.on_rider(RIDER, round(PERIOD_S * NS), RiderDemand(steer_angle_demand_rad=math.nan))
    assert p.counters.rejected_rider == 1 and said[-1][0] == "rider_refused"
    answer = state(p, 2)
    assert answer is not None and answer.output.faults & faults.NONFINITE_INPUT


def test_a_state_numbered_1_after_a_silence_starts_a_new_run():
    said = []
    p = protocol(said=said)
    p.on_rider(RIDER, 0, RiderDemand())
    for seq in (1, 2, 3):
        p.on_rider(RIDER, round((seq - 1) * PERIOD_S * NS), RiderDemand())
        state(p, seq)
    first = p.controller
    silence_s = LIMITS.restart_silence_s
    assert state(p, 1, now_s=silence_s) is None       # the new run waits for its own rider command
    assert p.counters.plant_restarts == 1 and p.controller is not first and said[-1][0] == "plant_restart"
    assert p.on_rider(RIDER, 0, RiderDemand()).state_sequence == 1


def test_one_forged_state_neither_locks_the_real_ones_out_nor_restarts_the_run():
    """A state numbered 2^64-1, then one numbered 1, within the real stream: both refused and said."""
    said = []
    p = protocol(said=said)
    p.on_rider(RIDER, 0, RiderDemand())
    for seq in (1, 2, 3):
        p.on_rider(RIDER, round((seq - 1) * PERIOD_S * NS), RiderDemand())
        assert state(p, seq, now_s=seq * PERIOD_S) is not None
    first = p.controller
    assert state(p, 2**64 - 1, now_s=3.5 * PERIOD_S) is None
    assert state(p, 1, now_s=3.6 * PERIOD_S) is None
    assert p.controller is first and p.counters.plant_restarts == 0
    assert p.counters.rejected_out_of_order == 2
    assert [k for k, _ in said if k != "owner"] == ["state_order"] * 2
    p.on_rider(RIDER, round(3 * PERIOD_S * NS), RiderDemand())
    assert state(p, 4, now_s=4 * PERIOD_S).state_sequence == 4    # the real stream goes on


def test_consecutive_states_outside_the_window_resynchronise_it():
    said = []
    p = protocol(said=said)
    p.on_rider(RIDER, 0, RiderDemand())
    state(p, 1)
    jump = 1 + LIMITS.sequence_window + 10
    taken = [state(p, jump + k, now_s=k * PERIOD_S) for k in range(LIMITS.resync_after)]
    assert p.counters.rejected_out_of_order == LIMITS.resync_after - 1
    assert p.counters.state_resyncs == 1 and said[-1][0] == "state_resync"
    assert taken[:-1] == [None] * (LIMITS.resync_after - 1)        # the last one moved the window
    p.on_rider(RIDER, round((jump + LIMITS.resync_after - 1) * PERIOD_S * NS), RiderDemand())
    assert state(p, jump + LIMITS.resync_after).state_sequence == jump + LIMITS.resync_after


def stamped(p, seq, t_s, now_s=0.0):
    return p.on_state(PLANT, seq, round(t_s * NS), readout(t_s), now_s)


def test_a_plant_frozen_until_armed_repeats_its_stamp_and_every_state_is_answered():
    """A device frozen until its first command sends one time over and over; the states differ by
    number only. Refusing the repeats left a controller that had taken one state of a device's
    previous stream (which the bridge no longer forwards answers to) answering it for good."""
    said = []
    p = protocol(lockstep=False, said=said)
    p.on_rider(RIDER, 0, RiderDemand())
    for seq in range(82, 86):
        assert stamped(p, seq, 0.0, now_s=seq * PERIOD_S) is None
        assert p.on_control_tick(seq * PERIOD_S).state_sequence == seq
    assert p.rejected_messages() == 0 and [kind for kind, _ in said] == ["owner"]


def test_a_state_stamped_back_or_far_ahead_is_refused_counted_and_said():
    said = []
    p = protocol(lockstep=False, said=said)
    p.on_rider(RIDER, 0, RiderDemand())
    stamped(p, 1, 0.010)
    stamped(p, 2, 0.004)                                                  # before the newest taken
    stamped(p, 3, 0.010 + 1.01 * LIMITS.stamp_span_s)                     # beyond the span
    assert p.on_control_tick(0.0).state_sequence == 1
    assert p.counters.rejected_out_of_order == 2 and p.counters.state_resyncs == 0
    stamps = [text for kind, text in said if kind == "state_stamp"]
    assert "state 2 refused: stamped 0.004 s, before the newest taken (0.01 s)" in stamps[0]
    assert f"more than {LIMITS.stamp_span_s:g} s after the newest taken" in stamps[1]
    stamped(p, 4, 0.012)
    assert p.on_control_tick(0.0).state_sequence == 4


def test_one_state_stamped_1e5_s_ahead_neither_locks_the_real_ones_out_nor_steps_the_controller():
    p = protocol()
    p.on_rider(RIDER, 0, RiderDemand())
    for seq in (1, 2):
        p.on_rider(RIDER, round((seq - 1) * PERIOD_S * NS), RiderDemand())
        stamped(p, seq, (seq - 1) * PERIOD_S)
    first, last = p.controller, p.answered_sequence
    held = stamped(p, 3, 1e5)                         # lock-step: the plant waits; the last torques held
    assert held.state_sequence == 3 and p.answered_sequence == 3 and last == 2
    p.on_rider(RIDER, round(3 * PERIOD_S * NS), RiderDemand())
    answer = stamped(p, 4, 3 * PERIOD_S)
    assert answer is not None and answer.t_s == pytest.approx(3 * PERIOD_S)
    assert p.controller is first and p.counters.plant_restarts == 0 and p.counters.state_resyncs == 0


def test_a_plant_clock_that_went_back_starts_a_new_run_after_consecutive_states():
    """A device rebooted behind a bridge that numbers the states itself: numbers run on, time starts again.

    The rider's stamps start again with it; in the old run they were older than its newest and refused.
    """
    said = []
    p = protocol(said=said)
    for seq in range(1, 6):
        p.on_rider(RIDER, round((9.0 + seq * PERIOD_S) * NS), RiderDemand())
        last = stamped(p, seq, 9.0 + seq * PERIOD_S)
    first = p.controller
    verdicts = [stamped(p, 6 + k, k * PERIOD_S) for k in range(LIMITS.resync_after)]
    held = verdicts[:-1]                              # refused: lock-step holds the last torques
    assert [v.state_sequence for v in held] == list(range(6, 5 + LIMITS.resync_after))
    assert all(v.output.torques == last.output.torques for v in held)
    assert verdicts[-1] is None                                       # the new run waits for its rider
    assert p.counters.rejected_out_of_order == LIMITS.resync_after - 1 and p.counters.state_resyncs == 1
    assert p.counters.plant_restarts == 1 and p.controller is not first
    assert any(kind == "plant_restart" and "clock jumped from 9.01 s to 0.004 s" in text
               for kind, text in said)
    answer = p.on_rider(RIDER, round((LIMITS.resync_after - 1) * PERIOD_S * NS), RiderDemand())
    assert answer.state_sequence == 5 + LIMITS.resync_after            # the new run's first state


def test_a_plant_clock_that_jumped_ahead_starts_a_new_run():
    """Followed in the run, the jump would be the controller's next step, seconds long."""
    p = protocol(lockstep=False)
    p.on_rider(RIDER, 0, RiderDemand())
    stamped(p, 1, 0.0)
    first = p.controller
    for k in range(LIMITS.resync_after):
        stamped(p, 2 + k, 2.0 + k * PERIOD_S)
    assert p.counters.state_resyncs == 1 and p.counters.plant_restarts == 1 and p.controller is not first
    assert p.on_control_tick(0.0).state_sequence == 1 + LIMITS.resync_after


def test_back_to_the_stream_after_one_outlier_within_the_span_is_no_restart():
    p = protocol(lockstep=False)
    p.on_rider(RIDER, 0, RiderDemand())
    stamped(p, 1, 0.0)
    first = p.controller
    stamped(p, 2, 0.9 * LIMITS.stamp_span_s)          # taken: within the span
    for k in range(LIMITS.resync_after):
        stamped(p, 3 + k, (2 + k) * PERIOD_S)          # the stream's own times, older: refused, then followed
    assert p.counters.state_resyncs == 1 and p.counters.plant_restarts == 0 and p.controller is first
    assert p.on_control_tick(0.0).state_sequence == 2 + LIMITS.resync_after


def test_states_and_rider_commands_of_a_second_publisher_are_refused_and_it_is_named_once():
    """An intruder's state (numbered next, plausible) and rider command (stamped right): both refused."""
    said = []
    p = protocol(said=said)
    p.on_rider(RIDER, 0, steer(0.01))
    assert state(p, 1) is not None
    real = steer(0.02)
    p.on_rider(RIDER, round(PERIOD_S * NS), real)
    forged = steer(9.0)
    for _ in range(3):
        assert p.on_rider(b"intruder", round(PERIOD_S * NS), forged) is None
        assert p.on_state(b"intruder", 2, round(PERIOD_S * NS), readout(PERIOD_S, roll_rad=0.5), 0.0) is None
    answer = state(p, 2)
    assert answer.state_sequence == 2 and answer.output.torques.steer_n_m == pytest.approx(0.02)
    assert p.state_owner.refused() == 3 == p.rider_owner.refused() and p.rejected_messages() == 6
    assert [text for kind, text in said if kind == "source"] == [
        "refused rider commands from b'intruder': not the owner (b'rider GID'); counted, not logged again",
        "refused states from b'intruder': not the owner (b'plant GID'); counted, not logged again"]


def test_a_rider_command_before_the_first_state_owns_nothing():
    """Before a state gives the plant's clock no stamp can be judged: a forged one there claims nothing."""
    p = protocol()
    p.on_rider(RIDER, 0, RiderDemand())
    p.on_rider(b"intruder", round(1e5 * NS), RiderDemand())
    assert state(p, 1) is not None and p.rider_owner.owner is None
    p.on_rider(RIDER, round(PERIOD_S * NS), RiderDemand())
    assert p.rider_owner.owner == RIDER
    assert p.on_rider(b"intruder", round(PERIOD_S * NS), RiderDemand()) is None


def test_an_intruders_rider_command_before_the_first_state_does_not_hold_the_rider_back():
    """Two publishers before the first state: neither is in force; the real rider's next command owns.

    The intruder's command is stamped just ahead of the first state, within what a rider may
    lead: held with the real rider's in one history, it made the real ones refused as older.
    """
    said = []
    p = protocol(said=said)
    p.on_rider(RIDER, 0, steer(0.01))
    p.on_rider(b"intruder", round(0.9 * ProtocolTiming.rider_stamps.future_s * NS), steer(0.9))
    assert state(p, 1) is None                        # neither publisher's command is in force: waits
    assert [text for kind, text in said if kind == "rider_sources"] == [
        "rider commands of 2 publishers before the first state (b'rider GID', b'intruder'): none in force; "
        "the first to send after it owns the rider commands"]
    answer = p.on_rider(RIDER, round(PERIOD_S * NS), steer(0.02))
    assert answer.state_sequence == 1 and answer.output.torques.steer_n_m == pytest.approx(0.02)
    assert p.rider_owner.owner == RIDER and p.counters.rejected_out_of_order == 0
    assert p.on_rider(b"intruder", round(2 * PERIOD_S * NS), steer(0.9)) is None
    assert p.rider_owner.refused() == 1


def test_a_lone_intruder_before_the_first_state_gives_way_to_the_first_rider_after_it():
    """The only early publisher's command is in force at state 1; another's first one after it owns."""
    p = protocol()
    p.on_rider(b"intruder", round(0.9 * ProtocolTiming.rider_stamps.future_s * NS), steer(0.9))
    assert state(p, 1).output.torques.steer_n_m == pytest.approx(0.9)
    p.on_rider(RIDER, round(PERIOD_S * NS), steer(0.02))          # older than the intruder's: its own history
    assert p.rider_owner.owner == RIDER and p.counters.rejected_out_of_order == 0
    assert state(p, 2).output.torques.steer_n_m == pytest.approx(0.02)


def test_the_rider_owner_keeps_its_history_across_a_plant_restart_and_a_spurious_loss():
    """After a plant restart the owner's commands are its own still: lost and back, it keeps them."""
    p = protocol(lockstep=False)
    p.on_rider(RIDER, 0, steer(0.01))
    stamped(p, 1, 0.0)
    p.on_rider(RIDER, round(PERIOD_S * NS), steer(0.01))             # after a state: the owner
    p.on_state(PLANT, 1, 0, readout(0.0), LIMITS.restart_silence_s + 1.0)    # state 1 after a silence
    assert p.counters.plant_restarts == 1 and p.rider_owner.owner == RIDER
    p.on_rider(RIDER, 0, steer(0.03))
    p.on_rider(RIDER, round(2 * PERIOD_S * NS), steer(0.05))
    p.rider_owner.lost("its publisher left the graph")             # a discovery glitch: it is back
    p.on_rider(RIDER, round(3 * PERIOD_S * NS), steer(0.07))
    p.on_state(PLANT, 2, round(PERIOD_S * NS), readout(PERIOD_S), LIMITS.restart_silence_s + 1.0)
    assert p.on_control_tick(0.0).output.torques.steer_n_m == pytest.approx(0.03)   # in force at 2 ms


def test_a_departed_rider_owners_commands_are_one_publishers_among_the_others_before_a_first_state():
    """A new plant whose first state is refused leaves a run without a state; the rider owner sends,
    leaves, a newcomer sends: at the run's first state that is two publishers, none in force."""
    said = []
    p = protocol(said=said)
    p.on_rider(RIDER, 0, steer(0.01))
    state(p, 1)
    p.on_rider(RIDER, round(PERIOD_S * NS), steer(0.01))             # after a state: the owner
    p.state_owner.lost("its publisher left the graph")
    p.on_state(b"new plant", 1, 0, readout(0.0, rate=100.0), 0.0)      # a new run; implausible: not taken
    p.on_rider(RIDER, 0, steer(0.7))                                   # the owner's, in the new run
    p.rider_owner.lost("its publisher left the graph")
    p.on_rider(b"new rider", 0, steer(0.02))
    assert p.on_state(b"new plant", 2, round(PERIOD_S * NS), readout(PERIOD_S), 0.0) is None
    assert any(kind == "rider_sources" and "2 publishers" in text for kind, text in said), said
    answer = p.on_rider(b"new rider", round(PERIOD_S * NS), steer(0.02))
    assert answer.output.torques.steer_n_m == pytest.approx(0.02) and p.rider_owner.owner == b"new rider"


def test_a_new_plant_publisher_after_the_owner_left_starts_a_new_run():
    said = []
    p = protocol(said=said)
    p.on_rider(RIDER, 0, RiderDemand())
    state(p, 1)
    state(p, 2)
    first = p.controller
    p.state_owner.lost("its publisher left the graph")
    assert p.on_state(b"new plant", 2, round(PERIOD_S * NS), readout(PERIOD_S), 0.0) is None   # waits: rider
    assert p.controller is not first and p.counters.plant_restarts == 1
    assert p.state_owner.owner == b"new plant"
    assert [kind for kind, _ in said if kind in ("owner_lost", "plant_restart", "hand_over")] == \
        ["owner_lost", "plant_restart", "hand_over"]


def test_an_implausible_state_is_said_with_its_cause():
    said = []
    p = protocol(lockstep=False, said=said)
    p.on_rider(RIDER, 0, RiderDemand())
    stamped(p, 1, 0.0)
    assert p.on_state(PLANT, 2, round(PERIOD_S * NS), readout(PERIOD_S, rate=100.0), 0.0) is None
    assert said[1:] == [("state_implausible", "state 2 refused: implausible state: body rate rad/s 100 > 20")]


def test_realtime_answers_the_newest_state_then_ramps_to_zero_when_it_goes_stale():
    p = protocol(lockstep=False)
    assert p.on_control_tick(0.0) is None             # no state yet: nothing to answer
    p.on_rider(RIDER, 0, RiderDemand())
    for seq in (1, 2, 3):                             # the torque slews up from zero over the states
        assert state(p, seq, now_s=seq * PERIOD_S, roll_rad=0.2) is None   # realtime: the tick answers
        live = p.on_control_tick(seq * PERIOD_S)
    assert live.state_sequence == 3 and live.output.mode == "zero_ref"
    tau = live.output.torques.reaction_wheel_n_m
    assert tau != 0.0
    onset = 3 * PERIOD_S + LIMITS.deadline_s + 1e-6
    first = p.on_control_tick(onset)                  # stale: the ramp starts from the last torque
    assert first.output.mode == "safe" and first.output.faults & faults.STALE_STATE
    assert first.output.torques.reaction_wheel_n_m == pytest.approx(tau)
    half = p.on_control_tick(onset + LIMITS.ramp_time_s / 2)
    assert half.output.torques.reaction_wheel_n_m == pytest.approx(tau / 2)
    assert p.on_control_tick(onset + LIMITS.ramp_time_s).output.torques.reaction_wheel_n_m == 0.0


def test_a_rider_command_stamped_1e5_s_ahead_is_refused_and_locks_nobody_out():
    """The campaign's attack: one command stamped 1e5 s; every real one after it must still count."""
    said = []
    p = protocol(said=said)
    p.on_rider(RIDER, 0, steer(0.01))
    assert state(p, 1) is not None
    forged = steer(9.0)
    assert p.on_rider(RIDER, round(1e5 * NS), forged) is None
    for seq in range(2, 6):
        demand = steer(seq / 100)
        p.on_rider(RIDER, round((seq - 1) * PERIOD_S * NS), demand)
        answer = state(p, seq)
        assert answer is not None, f"state {seq} waits for a rider command the forged one hid"
        assert answer.output.torques.steer_n_m == pytest.approx(seq / 100)
    assert p.counters.rejected_rider_stamp == 1 and p.rejected_messages() == 1
    assert any(kind == "rider_stamp" and "in the future" in text for kind, text in said)


def test_a_refused_stamp_sets_the_fault_bit_until_a_good_command_comes():
    p = protocol()
    p.on_rider(RIDER, 0, RiderDemand())
    state(p, 1)
    p.on_rider(RIDER, -round(5.0 * NS), RiderDemand())                         # older than the oldest useful
    p.on_rider(RIDER, round(PERIOD_S * NS) + round(3.0 * NS), RiderDemand())   # far ahead
    assert p.counters.rejected_rider_stamp == 2
    assert state(p, 2) is None                                          # waits: nothing covers t_2
    answer = p.on_rider(RIDER, round(PERIOD_S * NS), RiderDemand())
    assert answer is not None and not answer.output.faults & faults.RIDER_STAMP   # the good one cleared it


def test_a_stamp_fault_rides_on_the_answers_while_no_good_command_came():
    p = protocol(lockstep=False)
    p.on_rider(RIDER, 0, RiderDemand())
    state(p, 1)
    p.on_rider(RIDER, round(50.0 * NS), RiderDemand())
    answer = p.on_control_tick(0.001)
    assert answer.output.faults & faults.RIDER_STAMP and "in the future" in answer.output.fault_text


def test_rider_commands_held_before_the_first_state_are_judged_by_it():
    p = protocol()
    p.on_rider(RIDER, 0, RiderDemand())
    p.on_rider(RIDER, round(1e5 * NS), RiderDemand())                      # before any plant time is known
    answer = state(p, 1)
    assert p.counters.rejected_rider_stamp == 1
    assert answer is not None                                      # the good one covers t = 0
    p.on_rider(RIDER, round(PERIOD_S * NS), RiderDemand())
    assert state(p, 2) is not None                                 # and the newest marker came back


def test_the_stale_state_trip_speaks_once_each_way():
    said = []
    p = protocol(lockstep=False, said=said)
    p.on_rider(RIDER, 0, RiderDemand())
    state(p, 1, now_s=0.0)
    p.on_control_tick(0.001)
    p.on_control_tick(LIMITS.deadline_s + 0.01)                   # stale: the ramp
    p.on_control_tick(LIMITS.deadline_s + 0.02)
    state(p, 2, now_s=LIMITS.deadline_s + 0.03)
    p.on_control_tick(LIMITS.deadline_s + 0.031)
    trips = [text for kind, text in said if kind == "trip"]
    assert len(trips) == 2 and "stale-state ramp tripped" in trips[0] and "recovered" in trips[1]
    assert p.stale_state.trips == 1
