"""rw_common.subscription_wait.spin_on_inputs on a stop: real DDS in one process."""

from __future__ import annotations

import pytest


def test_a_stop_still_runs_the_callbacks_of_messages_already_received_only_with_drain():
    import rclpy
    from rclpy.duration import Duration
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from std_msgs.msg import Float64

    from rw_common.subscription_wait import spin_on_inputs

    ctx = rclpy.Context()
    rclpy.init(context=ctx)
    node = rclpy.create_node("drain_probe", context=ctx)
    executor = SingleThreadedExecutor(context=ctx)
    executor.add_node(node)
    qos = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
    got = []
    node.inputs = [node.create_subscription(Float64, "/drain_probe", lambda m: got.append(m.data), qos)]
    pub = node.create_publisher(Float64, "/drain_probe", qos)
    try:
        while pub.get_subscription_count() < 1:
            executor.spin_once(timeout_sec=0.05)

        def arrive_then_stop():
            """After the loop's first wait: three messages reach the reader, then the stop."""
            for value in (1.0, 2.0, 3.0):
                pub.publish(Float64(data=value))
            assert pub.wait_for_all_acked(Duration(seconds=10))     # in the reader's queue
            raise KeyboardInterrupt

        for drain, expected in ((True, [1.0, 2.0, 3.0]), (False, [])):
            got.clear()
            with pytest.raises(KeyboardInterrupt):
                spin_on_inputs(node, executor, 0.0, arrive_then_stop, drain=drain)
            assert got == expected, drain
    finally:
        executor.shutdown()
        node.destroy_node()
        rclpy.shutdown(context=ctx)
