"""Record every /vehicle/state and /actuator/command until SIGINT (a test probe process).

    python -m helpers.state_probe OUT.json

After SIGINT it takes what is still queued (a starved probe on a busy host may not have taken
a single sample yet when the run ends) before it writes the file. It takes the bytes and decodes
them as the nodes do (rw_common.cdr), leaving out what is not a message of its type.
writes {"states": [[seq, stamp_ns, qx, qy, qz, qw, p, q, r, ...joint positions, ...velocities]],
        "commands": [[state_sequence, rw_torque, steer_torque, drive_torque]]}.
"""

import json
import signal
import sys
import time

import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.signals import SignalHandlerOptions
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rw_interfaces.msg import ActuatorCommand, VehicleState
from rw_common import cdr
from rw_common.node_support import end_ros

QOS = QoSProfile(depth=10000, reliability=ReliabilityPolicy.RELIABLE)   # never drops a sample it lags behind
QUIET_S, DRAIN_MAX_S = 0.3, 10.0       # after SIGINT: stop once nothing came for QUIET_S, at most DRAIN_MAX_S


def main(out_path: str) -> int:
    stop = []
    signal.signal(signal.SIGINT, lambda *_: stop.append(True))
    rclpy.init(signal_handler_options=SignalHandlerOptions.NO)
    node = rclpy.create_node("state_probe")
    states, commands = [], []

    def on_state(data):
        try:
            m = cdr.codec(VehicleState).from_bytes(data)
        except cdr.MalformedMessage:
            return
        q, w = m.imu.orientation, m.imu.angular_velocity
        states.append([m.sequence, m.header.stamp.sec * 10**9 + m.header.stamp.nanosec,
                       q.x, q.y, q.z, q.w, w.x, w.y, w.z, *m.joints.position, *m.joints.velocity])

    def on_command(data):
        try:
            m = cdr.codec(ActuatorCommand).from_bytes(data)
        except cdr.MalformedMessage:
            return
        commands.append([m.state_sequence, m.reaction_wheel_torque_n_m, m.steer_torque_n_m,
                         m.drive_torque_n_m])

    node.create_subscription(VehicleState, "/vehicle/state", on_state, QOS, raw=True)
    node.create_subscription(ActuatorCommand, "/actuator/command", on_command, QOS, raw=True)
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    while not stop:
        executor.spin_once(timeout_sec=0.05)
    quiet_since, end = time.monotonic(), time.monotonic() + DRAIN_MAX_S
    while time.monotonic() - quiet_since < QUIET_S and time.monotonic() < end:
        before = len(states) + len(commands)
        executor.spin_once(timeout_sec=0.05)
        if len(states) + len(commands) > before:
            quiet_since = time.monotonic()
    with open(out_path, "w") as f:
        json.dump({"states": states, "commands": commands}, f)
    end_ros(node, 0)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1]))
