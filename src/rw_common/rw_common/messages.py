"""Conversions between the plain signal types and the rw_interfaces messages.

One function per direction and message, used by every node (and by anything else that
turns a message into a signal), so that the nodes and the in-process runs see the same
numbers. REP-103 axes throughout; no rclpy (message classes only). Stamps are sim or
wall time in seconds, converted to builtin_interfaces/Time.

The ``new_*`` functions give either the rosidl message or (``plain=True``) a namespace of
the same shape (rw_common.cdr.Codec.blank): the hot path fills that and publishes the bytes
of rw_common.cdr's compiled encoder, which equal rclpy's serialisation of the rosidl message
filled alike (tests/test_messages.py), at a fraction of the cost of filling and serialising
the rosidl message.
"""

from __future__ import annotations

import math
from array import array
from typing import Any

from builtin_interfaces.msg import Time
from rw_interfaces.msg import ActuatorCommand, ControllerStatus, GroundTruth, RiderCommand, TyreState
from rw_interfaces.msg import VehicleState

from rw_common import cdr
from rw_contract.readout import SensorReadout
from rw_contract.signals import ActuatorTorques, ControlOutput, Measurement, RiderDemand

NS_PER_S = 1_000_000_000
STAMP_MAX_S = 2 ** 31 - 1          # builtin_interfaces/Time sec is an int32
BASE_FRAME = "base_link"
WORLD_FRAME = "odom"


def stamp(t_s: float) -> Time:
    """builtin_interfaces/Time of t_s seconds (rounded to the nanosecond)."""
    return set_stamp(Time(), t_s)


def seconds(t: Time) -> float:
    """Seconds of a builtin_interfaces/Time."""
    return t.sec + t.nanosec / NS_PER_S


def stamp_ns(t: Time) -> int:
    """Integer nanoseconds of a builtin_interfaces/Time."""
    return t.sec * NS_PER_S + t.nanosec


def stamp_fits(t: Time, ahead_s: float) -> bool:
    """True when ``t`` is a valid time and ``ahead_s`` s after it is one too (int32 seconds, 0 or later)."""
    return 0 <= t.sec and 0 <= t.nanosec < NS_PER_S and t.sec + math.ceil(ahead_s) + 1 <= STAMP_MAX_S


def set_stamp(t: Time, t_s: float) -> Time:
    """Write t_s seconds (rounded to the nanosecond) into the builtin_interfaces/Time ``t``."""
    t.sec, t.nanosec = divmod(round(t_s * NS_PER_S), NS_PER_S)
    return t


def blank(msg_class: type, plain: bool = False) -> Any:
    """A default ``msg_class`` message: the rosidl object, or (plain) a namespace of its shape."""
    return cdr.codec(msg_class).blank() if plain else msg_class()


def new_vehicle_state(plain: bool = False) -> VehicleState:
    """An empty VehicleState whose IMU and joint headers are its own header (one object).

    Filled by fill_vehicle_state; a publisher may reuse it every cycle (rclpy serialises
    the message inside ``publish``, so it can be refilled at once). ``plain``: see blank.
    """
    msg = blank(VehicleState, plain)
    msg.header.frame_id = BASE_FRAME
    msg.imu.header = msg.header
    msg.joints.header = msg.header
    return msg


def fill_vehicle_state(msg: VehicleState, readout: Any, sequence: int) -> VehicleState:
    """Write a rw_contract.readout.SensorReadout into ``msg`` (from new_vehicle_state), in place."""
    msg.sequence = sequence
    msg.forward_speed_m_s = float(readout.forward_speed_m_s)
    set_stamp(msg.header.stamp, readout.time_s)
    imu = msg.imu
    _set_quaternion(imu.orientation, readout.orientation_xyzw)
    _set_vector(imu.angular_velocity, readout.angular_velocity_rad_s)
    _set_vector(imu.linear_acceleration, readout.linear_acceleration_m_s2)
    joints = msg.joints
    joints.name = list(readout.joint_names)
    joints.position = array("d", readout.joint_positions)
    joints.velocity = array("d", readout.joint_velocities)
    return msg


def vehicle_state(readout: Any, sequence: int) -> VehicleState:
    """VehicleState of a rw_contract.readout.SensorReadout, stamped at its time_s."""
    return fill_vehicle_state(new_vehicle_state(), readout, sequence)


def _set_vector(v: Any, xyz: Any) -> None:
    """Write three components into a geometry_msgs Vector3 or Point."""
    v.x, v.y, v.z = float(xyz[0]), float(xyz[1]), float(xyz[2])


def _set_quaternion(q: Any, xyzw: Any) -> None:
    """Write x, y, z, w into a geometry_msgs Quaternion."""
    q.x, q.y, q.z, q.w = float(xyzw[0]), float(xyzw[1]), float(xyzw[2]), float(xyzw[3])


def sensor_readout(msg: VehicleState) -> SensorReadout:
    """The SensorReadout a VehicleState carries (the inverse of :func:`vehicle_state`)."""
    imu, joints = msg.imu, msg.joints
    q, w, a = imu.orientation, imu.angular_velocity, imu.linear_acceleration
    return SensorReadout(time_s=seconds(msg.header.stamp), orientation_xyzw=(q.x, q.y, q.z, q.w),
                         angular_velocity_rad_s=(w.x, w.y, w.z), linear_acceleration_m_s2=(a.x, a.y, a.z),
                         joint_names=tuple(joints.name), joint_positions=tuple(joints.position),
                         joint_velocities=tuple(joints.velocity), forward_speed_m_s=msg.forward_speed_m_s)


def measurement(msg: VehicleState) -> Measurement:
    """The controller's Measurement of a VehicleState (through Measurement.from_sensors)."""
    q, w, j = msg.imu.orientation, msg.imu.angular_velocity, msg.joints
    return Measurement.from_sensors(seconds(msg.header.stamp), (q.x, q.y, q.z, q.w),
                                    (w.x, w.y, w.z), list(j.name), list(j.position),
                                    list(j.velocity), msg.forward_speed_m_s)


def _fill_tyre(msg: TyreState, tyre: Any) -> None:
    """Write a rw_contract.readout.TyreReadout into ``msg``, in place."""
    msg.normal_load_n = float(tyre.normal_load_n)
    msg.longitudinal_slip = float(tyre.longitudinal_slip)
    msg.slip_angle_rad = float(tyre.slip_angle_rad)
    msg.camber_rad = float(tyre.camber_rad)
    msg.penetration_m = float(tyre.penetration_m)
    msg.in_contact = bool(tyre.in_contact)
    _set_vector(msg.contact_point, tyre.contact_point_m)
    _set_vector(msg.force_n, tyre.force_n)
    _set_vector(msg.moment_n_m, tyre.moment_n_m)


def new_ground_truth(plain: bool = False) -> GroundTruth:
    """An empty GroundTruth in the odom frame, to be filled (and reused) by fill_ground_truth."""
    msg = blank(GroundTruth, plain)
    msg.header.frame_id = WORLD_FRAME
    return msg


def fill_ground_truth(msg: GroundTruth, truth: Any, sequence: int) -> GroundTruth:
    """Write a rw_contract.readout.GroundTruthReadout into ``msg`` (from new_ground_truth)."""
    msg.sequence, msg.plant = sequence, truth.plant
    set_stamp(msg.header.stamp, truth.time_s)
    msg.position_names = list(truth.position_names)
    msg.positions = array("d", truth.positions)
    msg.velocity_names = list(truth.velocity_names)
    msg.velocities = array("d", truth.velocities)
    msg.roll_rad, msg.pitch_rad = float(truth.roll_rad), float(truth.pitch_rad)
    msg.yaw_rad, msg.yaw_rate_rad_s = float(truth.yaw_rad), float(truth.yaw_rate_rad_s)
    msg.lateral_acceleration_m_s2 = float(truth.lateral_acceleration_m_s2)
    msg.kinetic_energy_j = float(truth.kinetic_energy_j)
    msg.potential_energy_j = float(truth.potential_energy_j)
    msg.reaction_wheel_power_w = float(truth.reaction_wheel_power_w)
    msg.reaction_wheel_momentum_n_m_s[:] = truth.reaction_wheel_momentum_n_m_s   # float64[3]: numpy
    _fill_tyre(msg.front_tyre, truth.front_tyre)
    _fill_tyre(msg.rear_tyre, truth.rear_tyre)
    _set_vector(msg.pose.position, truth.position_m)
    _set_quaternion(msg.pose.orientation, truth.orientation_xyzw)
    _set_vector(msg.twist.linear, truth.linear_velocity_m_s)
    _set_vector(msg.twist.angular, truth.angular_velocity_rad_s)
    return msg


def ground_truth(truth: Any, sequence: int) -> GroundTruth:
    """GroundTruth of a rw_contract.readout.GroundTruthReadout, stamped at its time_s."""
    return fill_ground_truth(new_ground_truth(), truth, sequence)


def new_command(msg_class: type, plain: bool = False) -> Any:
    """An empty ActuatorCommand or ControllerStatus in base_link, to be filled (and reused)."""
    msg = blank(msg_class, plain)
    msg.header.frame_id = BASE_FRAME
    return msg


def fill_actuator_command(msg: ActuatorCommand, torques: ActuatorTorques, sequence: int,
                          state_sequence: int, t_s: float) -> ActuatorCommand:
    """Write the command answering state ``state_sequence``, computed at t_s, into ``msg``."""
    msg.sequence, msg.state_sequence = sequence, state_sequence
    msg.reaction_wheel_torque_n_m = float(torques.reaction_wheel_n_m)
    msg.steer_torque_n_m = float(torques.steer_n_m)
    msg.drive_torque_n_m = float(torques.drive_n_m)
    set_stamp(msg.header.stamp, t_s)
    return msg


def actuator_command(torques: ActuatorTorques, sequence: int, state_sequence: int,
                     t_s: float) -> ActuatorCommand:
    """ActuatorCommand answering state ``state_sequence``, computed at t_s."""
    return fill_actuator_command(new_command(ActuatorCommand), torques, sequence, state_sequence, t_s)


def torques(msg: ActuatorCommand) -> ActuatorTorques:
    """The torques of an ActuatorCommand."""
    return ActuatorTorques(reaction_wheel_n_m=msg.reaction_wheel_torque_n_m,
                           steer_n_m=msg.steer_torque_n_m, drive_n_m=msg.drive_torque_n_m)


def fill_controller_status(msg: ControllerStatus, out: ControlOutput, state_sequence: int,
                           t_s: float, rejected_messages: int) -> ControllerStatus:
    """Write the ControllerStatus of one controller update into ``msg`` (from new_command)."""
    msg.state_sequence, msg.mode, msg.throw_phase = state_sequence, out.mode, int(out.throw_phase)
    msg.roll_rad, msg.roll_reference_rad = float(out.roll_rad), float(out.roll_reference_rad)
    msg.sigma = [float(v) for v in out.sigma]
    msg.virtual_input = float(out.virtual_input)
    msg.reaction_wheel_torque_demand_n_m = float(out.reaction_wheel_torque_demand_n_m)
    msg.reaction_wheel_torque_n_m = float(out.torques.reaction_wheel_n_m)
    msg.steer_torque_n_m = float(out.torques.steer_n_m)
    msg.drive_torque_n_m = float(out.torques.drive_n_m)
    msg.reaction_wheel_speed_rad_s = float(out.reaction_wheel_speed_rad_s)
    msg.reaction_wheel_power_w = float(out.reaction_wheel_power_w)
    msg.faults, msg.fault_text, msg.rejected_messages = int(out.faults), out.fault_text, rejected_messages
    set_stamp(msg.header.stamp, t_s)
    return msg


def rider_command(demand: RiderDemand, t_s: float) -> RiderCommand:
    """RiderCommand of a RiderDemand at t_s."""
    msg = RiderCommand(steer_angle_demand_rad=float(demand.steer_angle_demand_rad),
                       speed_demand_m_s=float(demand.speed_demand_m_s),
                       steer_torque_direct=bool(demand.steer_torque_direct),
                       steer_torque_demand_n_m=float(demand.steer_torque_demand_n_m),
                       scenario=demand.scenario)
    msg.header.stamp = stamp(t_s)
    msg.header.frame_id = BASE_FRAME
    return msg


def rider_demand(msg: RiderCommand) -> RiderDemand:
    """The RiderDemand of a RiderCommand."""
    return RiderDemand(steer_angle_demand_rad=msg.steer_angle_demand_rad,
                       speed_demand_m_s=msg.speed_demand_m_s,
                       steer_torque_direct=msg.steer_torque_direct,
                       steer_torque_demand_n_m=msg.steer_torque_demand_n_m, scenario=msg.scenario)
