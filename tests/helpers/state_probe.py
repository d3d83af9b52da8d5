"""Record every /vehicle/state and /actuator/command until SIGINT (a test probe process).

    python -m helpers.state_probe OUT.json
writes {"states": [[seq, stamp_ns, qx, qy, qz, qw, p, q, r, ...joint positions, ...velocities]],
        "commands": [[state_sequence, rw_torque, steer_torque, drive_torque]]}.
"""

import json
import sys

import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rw_interfaces.msg import ActuatorCommand, VehicleState

QOS = QoSProfile(depth=10000, reliability=ReliabilityPolicy.RELIABLE)   # never drops a sample it lags behind


def main(out_path: str) -> int:
    rclpy.init()
    node = rclpy.create_node("state_probe")
    states, commands = [], []

    def on_state(m):
        q, w = m.imu.orientation, m.imu.angular_velocity
        states.append([m.sequence, m.header.stamp.sec * 10**9 + m.header.stamp.nanosec,
                       q.x, q.y, q.z, q.w, w.x, w.y, w.z, *m.joints.position, *m.joints.velocity])

    def on_command(m):
        commands.append([m.state_sequence, m.reaction_wheel_torque_n_m, m.steer_torque_n_m,
                         m.drive_torque_n_m])

    node.create_subscription(VehicleState, "/vehicle/state", on_state, QOS)
    node.create_subscription(ActuatorCommand, "/actuator/command", on_command, QOS)
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    with open(out_path, "w") as f:
        json.dump({"states": states, "commands": commands}, f)
    node.destroy_node()
    rclpy.try_shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1]))
