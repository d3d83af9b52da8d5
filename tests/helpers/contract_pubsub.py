"""Publish or receive one filled message of every contract type (two-process test).

    python contract_pubsub.py sub OUT.json   # writes {type: hex(serialized)} once all arrived
    python contract_pubsub.py pub SECONDS    # publishes every type repeatedly for SECONDS
"""

import json
import sys
import time

import rclpy
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rclpy.serialization import serialize_message
from rw_common.node_support import end_ros

from helpers.messages import CONTRACT_TYPES, filled, message_class

QOS = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.VOLATILE)


def topic(name: str) -> str:
    return f"/contract_test/{name.lower()}"


def subscribe(out_path: str, timeout_s: float = 30.0) -> int:
    rclpy.init()
    node = rclpy.create_node("contract_sub")
    got = {}
    for name in CONTRACT_TYPES:
        node.create_subscription(message_class(name), topic(name),
                                 lambda msg, n=name: got.setdefault(n, serialize_message(msg).hex()), QOS)
    deadline = time.monotonic() + timeout_s
    while len(got) < len(CONTRACT_TYPES) and time.monotonic() < deadline:
        rclpy.spin_once(node, timeout_sec=0.05)
    with open(out_path, "w") as f:
        json.dump(got, f)
    code = 0 if len(got) == len(CONTRACT_TYPES) else 1
    end_ros(node, code)
    return code


def publish(seconds: float) -> int:
    rclpy.init()
    node = rclpy.create_node("contract_pub")
    pubs = {n: node.create_publisher(message_class(n), topic(n), QOS) for n in CONTRACT_TYPES}
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        for name, pub in pubs.items():
            pub.publish(filled(message_class(name)))
        time.sleep(0.05)
    end_ros(node, 0)
    return 0


if __name__ == "__main__":
    role, arg = sys.argv[1], sys.argv[2]
    sys.exit(subscribe(arg) if role == "sub" else publish(float(arg)))
