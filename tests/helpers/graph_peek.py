"""A participant that looks at the graph and speaks on it (discovery test).

    python -m helpers.graph_peek OUT.json SECONDS NAME LISTEN_TOPIC SPEAK_TOPIC

as node NAME for SECONDS: publishes std_msgs/String on SPEAK_TOPIC at 20 Hz, counts what
arrives on LISTEN_TOPIC, and records every other node the graph shows; writes
{"nodes": [...], "received": N, "sent": N} to OUT.json.
"""

import json
import sys
import time

import rclpy
from rclpy.qos import QoSProfile
from std_msgs.msg import String
from rw_common.node_support import end_ros


def main(out: str, seconds: float, name: str, listen: str, speak: str) -> int:
    rclpy.init()
    node = rclpy.create_node(name)
    received, sent, nodes = [0], 0, set()
    node.create_subscription(String, listen, lambda m: received.__setitem__(0, received[0] + 1),
                             QoSProfile(depth=10))
    pub = node.create_publisher(String, speak, QoSProfile(depth=10))
    end, next_pub = time.monotonic() + seconds, 0.0
    while time.monotonic() < end:
        if time.monotonic() >= next_pub:
            pub.publish(String(data="hello"))
            sent += 1
            next_pub = time.monotonic() + 0.05
        rclpy.spin_once(node, timeout_sec=0.01)
        nodes.update(n for n in node.get_node_names() if n != name)
    with open(out, "w") as f:
        json.dump({"nodes": sorted(nodes), "received": received[0], "sent": sent}, f)
    end_ros(node, 0)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1], float(sys.argv[2]), *sys.argv[3:6]))
