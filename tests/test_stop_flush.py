"""rw_common.node_support.flush_publishers with real DDS: a stopping node waits for its readers' acks."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time

READER = """
import rclpy
from rclpy.qos import QoSProfile, ReliabilityPolicy
from std_msgs.msg import Float64
rclpy.init()
node = rclpy.create_node("flush_reader")
qos = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)
node.create_subscription(Float64, "/flush_probe", lambda m: None, qos)
print("ready", flush=True)
rclpy.spin(node)
"""


def test_a_stopping_node_waits_for_acknowledgements_and_names_what_a_stuck_reader_lacks(capfd):
    import rclpy
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from std_msgs.msg import Float64

    from rw_common.node_support import flush_publishers

    reader = subprocess.Popen([sys.executable, "-c", READER], stdout=subprocess.PIPE, text=True)
    ctx = rclpy.Context()
    rclpy.init(context=ctx)
    node = rclpy.create_node("flush_writer", context=ctx)
    pub = node.create_publisher(Float64, "/flush_probe",
                                QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE))
    try:
        assert reader.stdout.readline().strip() == "ready"
        deadline = time.monotonic() + 30
        while pub.get_subscription_count() < 1:
            assert time.monotonic() < deadline, "the reader was never matched"
            time.sleep(0.05)
        for stuck, timeout_s in ((False, 30.0), (True, 1.0)):
            if stuck:
                os.kill(reader.pid, signal.SIGSTOP)      # a reader that cannot acknowledge
                _until_stopped(reader.pid)
            for k in range(10):
                pub.publish(Float64(data=float(k)))
            capfd.readouterr()
            start = time.monotonic()
            flush_publishers(node, timeout_s)
            waited, err = time.monotonic() - start, capfd.readouterr().err
            if stuck:
                assert waited >= 1.0 and "not every reader acknowledged /flush_probe within 1 s" in err, err
            else:
                assert waited < timeout_s and "acknowledged" not in err, err
    finally:
        os.kill(reader.pid, signal.SIGCONT)
        reader.kill()
        reader.wait(timeout=30)
        node.destroy_node()
        rclpy.shutdown(context=ctx)


def _until_stopped(pid: int) -> None:
    """Wait until the kernel shows ``pid`` stopped (state T): SIGSTOP is delivered asynchronously."""
    deadline = time.monotonic() + 30
    while open(f"/proc/{pid}/stat").read().rsplit(")", 1)[1].split()[0] != "T":
        assert time.monotonic() < deadline, "the reader did not stop"
        time.sleep(0.01)
