"""Publish a steer demand on /rider/steer_demand and report the RiderCommands seen (test probe).

    python -m helpers.rider_probe STEER_RAD SECONDS [INTRUDER_RAD]
prints one JSON line: {"steer": [...], "speed": [...], "scenario": [...]} of every
/rider/command received while publishing STEER_RAD at 50 Hz for SECONDS. With INTRUDER_RAD a
second publisher of /rider/steer_demand publishes that value too, from SECONDS / 2 on.
"""

import json
import sys
import time

import rclpy
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rw_interfaces.msg import RiderCommand
from std_msgs.msg import Float64
from rw_common.node_support import end_ros

QOS = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)


def main(steer_rad: float, seconds: float, intruder_rad: float | None = None) -> int:
    rclpy.init()
    node = rclpy.create_node("rider_probe")
    seen = {"steer": [], "speed": [], "scenario": []}

    def on_command(m):
        seen["steer"].append(m.steer_angle_demand_rad)
        seen["speed"].append(m.speed_demand_m_s)
        seen["scenario"].append(m.scenario)

    node.create_subscription(RiderCommand, "/rider/command", on_command, QOS)
    pub = node.create_publisher(Float64, "/rider/steer_demand", QOS)
    intruder = None if intruder_rad is None else node.create_publisher(Float64, "/rider/steer_demand", QOS)
    end = time.monotonic() + seconds
    next_pub = 0.0
    while time.monotonic() < end:
        if time.monotonic() >= next_pub:
            pub.publish(Float64(data=steer_rad))
            if intruder is not None and end - time.monotonic() < seconds / 2:
                intruder.publish(Float64(data=intruder_rad))
            next_pub = time.monotonic() + 0.02
        rclpy.spin_once(node, timeout_sec=0.005)
    print(json.dumps(seen), flush=True)
    end_ros(node, 0)
    return 0


if __name__ == "__main__":
    sys.exit(main(*(float(a) for a in sys.argv[1:4])))
