"""Controller state watchdog: deadline, plausibility, ramp to zero, fault bits."""

import math
import pathlib

import pytest

from rw_common.config import ConfigError, Section, load_yaml
from rw_contract.signals import ActuatorTorques
from rw_contract import faults
from rw_controller_node.watchdog import StateWatchdog, WatchdogLimits, plausibility
from rw_contract.readout import SensorReadout
from rw_common.config import resolve_path

REPO = pathlib.Path(__file__).resolve().parents[1]
LIMITS = WatchdogLimits.from_config(load_yaml(resolve_path("package://rw_controller_node/config/state_watchdog.yaml")))


def state(t, **kw):
    base = dict(time_s=t, orientation_xyzw=(0.0, 0.0, 0.0, 1.0), angular_velocity_rad_s=(0.1, 0.0, 0.0),
                linear_acceleration_m_s2=(0.0, 0.0, 9.81), joint_names=("reaction_wheel",),
                joint_positions=(0.0,), joint_velocities=(10.0,), forward_speed_m_s=0.0)
    base.update(kw)
    return SensorReadout(**base)


def test_fault_bits_equal_the_message_constants():
    from rw_interfaces.msg import ControllerStatus
    assert faults.STALE_STATE == ControllerStatus.FAULT_STALE_STATE
    assert faults.IMPLAUSIBLE_STATE == ControllerStatus.FAULT_IMPLAUSIBLE_STATE
    assert faults.NONFINITE_INPUT == ControllerStatus.FAULT_NONFINITE_INPUT


def test_fresh_state_passes_torques_through():
    wd = StateWatchdog(LIMITS)
    assert wd.on_state(state(0.0), now_s=100.0) == 0
    cmd = ActuatorTorques(50.0, 2.0, 10.0)
    out = wd.filter(100.0 + 0.5 * LIMITS.deadline_s, cmd)
    assert out.torques == cmd and out.faults == 0 and out.reason == "" and not out.safe


def test_stale_state_ramps_linearly_to_zero_with_reason():
    wd = StateWatchdog(LIMITS)
    wd.on_state(state(0.0), now_s=0.0)
    cmd = ActuatorTorques(80.0, -4.0, 20.0)
    wd.filter(0.001, cmd)
    t_fault = LIMITS.deadline_s * 1.01
    first = wd.filter(t_fault, cmd)
    assert first.faults & faults.STALE_STATE and "stale state" in first.reason and first.safe
    assert first.torques == cmd                                   # ramp starts from the last sent value
    half = wd.filter(t_fault + 0.5 * LIMITS.ramp_time_s, cmd)
    assert half.torques.reaction_wheel_n_m == pytest.approx(40.0)
    assert half.torques.steer_n_m == pytest.approx(-2.0) and half.torques.drive_n_m == pytest.approx(10.0)
    end = wd.filter(t_fault + 1.01 * LIMITS.ramp_time_s, cmd)
    assert end.torques == ActuatorTorques() and "held at zero" in end.reason
    # a fresh state clears the fault at once
    wd.on_state(state(1.0), now_s=1.0)
    assert wd.filter(1.0, cmd).faults == 0


def test_no_state_yet_is_stale():
    out = StateWatchdog(LIMITS).filter(0.0, ActuatorTorques(10.0))
    assert out.faults & faults.STALE_STATE and out.torques == ActuatorTorques()


@pytest.mark.parametrize("field,value", [
    ("orientation_xyzw", (math.nan, 0.0, 0.0, 1.0)),
    ("angular_velocity_rad_s", (math.inf, 0.0, 0.0)),
    ("linear_acceleration_m_s2", (0.0, -math.inf, 9.81)),
    ("joint_positions", (math.nan,)),
    ("joint_velocities", (math.nan,)),
    ("forward_speed_m_s", math.nan),
    ("time_s", math.inf),
])
def test_nonfinite_state_is_refused_and_flagged(field, value):
    bits, reason = plausibility(state(0.0, **{field: value}), LIMITS)
    assert bits & faults.NONFINITE_INPUT and bits & faults.IMPLAUSIBLE_STATE and "non-finite" in reason


@pytest.mark.parametrize("field,value", [
    ("orientation_xyzw", (0.0, 0.0, 0.0, 1.1)),
    ("angular_velocity_rad_s", (0.0, 0.0, 1.5 * LIMITS.max_body_rate_rad_s)),
    ("linear_acceleration_m_s2", (0.0, 0.0, 1.5 * LIMITS.max_specific_force_m_s2)),
    ("joint_velocities", (-1.5 * LIMITS.max_joint_speed_rad_s,)),
    ("forward_speed_m_s", 1.5 * LIMITS.max_forward_speed_m_s),
])
def test_out_of_range_state_is_implausible(field, value):
    bits, reason = plausibility(state(0.0, **{field: value}), LIMITS)
    assert bits == faults.IMPLAUSIBLE_STATE and "implausible" in reason


def test_implausible_state_latches_ramp_and_counts():
    wd = StateWatchdog(LIMITS)
    wd.on_state(state(0.0), 0.0)
    wd.filter(0.0, ActuatorTorques(30.0))
    assert wd.on_state(state(0.002, forward_speed_m_s=math.nan), 0.002) != 0
    out = wd.filter(0.002, ActuatorTorques(30.0))
    assert out.faults & faults.IMPLAUSIBLE_STATE and "non-finite" in out.reason
    assert wd.rejected_messages == 1
    assert wd.on_state(state(0.004), 0.004) == 0 and wd.filter(0.004, ActuatorTorques(5.0)).faults == 0


def test_config_refuses_bad_deadline():
    with pytest.raises(ConfigError, match="deadline_s"):
        WatchdogLimits.from_config(Section({"deadline_s": -1.0}, "test.yaml"))


def test_vehicle_state_message_round_trips_into_the_watchdog():
    from rw_common import messages
    original = state(12.5, joint_names=("steer", "reaction_wheel"), joint_positions=(0.01, 2.0),
                     joint_velocities=(0.1, 300.0), forward_speed_m_s=20.0)
    msg = messages.vehicle_state(original, sequence=3)
    assert messages.sensor_readout(msg) == original
    wd = StateWatchdog(LIMITS)
    assert wd.on_state(messages.sensor_readout(msg), now_s=1.0) == 0
    msg.forward_speed_m_s = math.inf
    assert wd.on_state(messages.sensor_readout(msg), now_s=1.001) & faults.NONFINITE_INPUT
