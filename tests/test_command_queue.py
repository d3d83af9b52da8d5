"""The plant's /actuator/command queue with real DDS: a flood from another publisher evicts nothing.

Every publisher of a topic writes into the one queue of each reader. A second process
publishes the owner's command 1, then a flood of forged ones, then the owner's command 2,
while the reader (the plant's profile, rw_common.node_support.qos(COMMAND)) takes nothing;
then it takes all. Beside it a keep-last reader of the same depth shows what the flood does
to a queue that may evict: the owner's first command is gone there.
"""

from __future__ import annotations

import subprocess
import sys
import time

import pytest

PUBLISHER = """
import sys, time
import rclpy
from rclpy.duration import Duration
from rw_interfaces.msg import ActuatorCommand
from rw_common.node_support import publisher_qos
from rw_contract.topics import COMMAND
flood, readers = int(sys.argv[1]), int(sys.argv[2])
rclpy.init()
owner = rclpy.create_node("owner").create_publisher(ActuatorCommand, COMMAND.name, publisher_qos(COMMAND))
forger = rclpy.create_node("forger").create_publisher(ActuatorCommand, COMMAND.name, publisher_qos(COMMAND))
while owner.get_subscription_count() < readers or forger.get_subscription_count() < readers:
    time.sleep(0.05)
owner.publish(ActuatorCommand(sequence=1, reaction_wheel_torque_n_m=1.0))
for k in range(flood):
    forger.publish(ActuatorCommand(sequence=2 ** 63 + k, reaction_wheel_torque_n_m=1.0e6))
owner.publish(ActuatorCommand(sequence=2, reaction_wheel_torque_n_m=2.0))
forger.wait_for_all_acked(Duration(seconds=10))    # false when a keep-all reader is full: it refused some
owner.wait_for_all_acked(Duration(seconds=10))
print("sent", flush=True)
time.sleep(60)
"""
REPAIR_WAIT_S = 30.0     # a full keep-all reader's refused samples come again with the writer's repairs


@pytest.mark.parametrize("flood", [200, 20000], ids=["flood_200", "flood_20000_beyond_the_reader_limit"])
def test_a_flood_evicts_none_of_the_owners_commands_from_the_plants_queue(flood):
    import rclpy
    from rclpy.qos import HistoryPolicy, QoSProfile
    from rw_interfaces.msg import ActuatorCommand

    from rw_common import cdr
    from rw_common.message_source import SourceTake
    from rw_common.node_support import qos
    from rw_contract.topics import COMMAND

    plant_profile = qos(COMMAND)
    keep_last = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=COMMAND.depth,
                           reliability=plant_profile.reliability, durability=plant_profile.durability)
    ctx = rclpy.Context()
    rclpy.init(context=ctx)
    node = rclpy.create_node("command_queue_probe", context=ctx)
    subs = [node.create_subscription(ActuatorCommand, COMMAND.name, lambda m: None, p, raw=True)
            for p in (plant_profile, keep_last)]
    takers = [SourceTake(s) for s in subs]
    publisher = subprocess.Popen([sys.executable, "-c", PUBLISHER, str(flood), str(len(subs))],
                                 stdout=subprocess.PIPE, text=True)
    decode = cdr.codec(ActuatorCommand).from_bytes
    try:
        assert publisher.stdout.readline().strip() == "sent"
        taken: list[list[int]] = [[], []]
        start = time.monotonic()
        while 2 not in taken[0] and time.monotonic() - start < REPAIR_WAIT_S:
            for taker, into in zip(takers, taken):
                while (message := taker.take()) is not None:
                    into.append(decode(message.data).sequence)
            time.sleep(0.001)
        plant, control = ([s for s in t if s < 2 ** 63] for t in taken)
        print(f"flood {flood}: the plant's queue gave {len(taken[0])} commands, the owner's {plant} "
              f"after {time.monotonic() - start:.2f} s; keep-last {COMMAND.depth}: the owner's {control}")
        assert plant == [1, 2], taken[0][:20]
        assert 1 not in control          # the flood was big enough to evict from a keep-last queue
        assert len(taken[0]) > COMMAND.depth
    finally:
        publisher.kill()
        publisher.wait(timeout=30)
        for taker in takers:
            taker.destroy()
        node.destroy_node()
        rclpy.shutdown(context=ctx)
