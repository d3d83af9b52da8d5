"""A writer's GID as its own process sees it and as its readers take it (rw_common.message_source).

The signatures of states and commands cover the GID of the writer that sends them
(rw_contract.message_auth), so what rmw gives the publishing process must be, byte for byte,
what rcl gives a reader in another process with each message, and what the graph shows.
"""

import subprocess
import sys
import time

PUBLISHER = r"""
import sys, time
import rclpy
from rw_interfaces.msg import ActuatorCommand
from rw_common.message_source import publisher_gid
rclpy.init()
node = rclpy.create_node("gid_publisher")
pub = node.create_publisher(ActuatorCommand, "/actuator/command", 10)
print(publisher_gid(pub).hex(), flush=True)
end = time.monotonic() + 20.0
while time.monotonic() < end and sys.stdin.readline().strip() != "stop":
    pub.publish(ActuatorCommand(sequence=1))
"""


def test_the_gid_a_writer_signs_with_is_the_one_its_readers_take():
    import rclpy
    from rw_interfaces.msg import ActuatorCommand

    from rw_common.message_source import SourceTake

    ctx = rclpy.Context()
    rclpy.init(context=ctx)
    node = rclpy.create_node("gid_reader", context=ctx)
    sub = node.create_subscription(ActuatorCommand, "/actuator/command", lambda m: None, 10, raw=True)
    taker = SourceTake(sub)
    publisher = subprocess.Popen([sys.executable, "-c", PUBLISHER], stdin=subprocess.PIPE,
                                 stdout=subprocess.PIPE, text=True)
    try:
        own = bytes.fromhex(publisher.stdout.readline().strip())
        taken, end = None, time.monotonic() + 20.0
        while taken is None and time.monotonic() < end:
            publisher.stdin.write("more\n")
            publisher.stdin.flush()
            time.sleep(0.05)
            taken = taker.take()
        assert taken is not None, "no message from the publisher in 20 s"
        assert len(own) == 16 and taken.gid == own
        shown = [bytes(i.endpoint_gid[:16]) for i in node.get_publishers_info_by_topic("/actuator/command")]
        assert shown == [own]
    finally:
        publisher.communicate("stop\n", timeout=30)
        taker.destroy()
        node.destroy_node()
        rclpy.shutdown(context=ctx)
