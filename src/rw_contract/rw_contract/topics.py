"""The topic contract: every topic of the graph with its type and QoS, as plain data.

Defined once here and documented in docs/interfaces.md; the node adapters turn an entry into
an rclpy QoS profile (rw_common.node_support.qos / publisher_qos), tools read it as it is.
All topics are keep-last and volatile, but for the two that a late reader must still get
(``transient_local``: the robot description and the static transforms, as
robot_state_publisher and tf2's static broadcaster offer them), and for the commands' readers
(``keep_all``, below).

Control path: reliable, so that lock-step never loses the one message in flight; a small
subscriber depth bounds latency (a lagging controller never works through a backlog).
Publishers keep ``publisher_depth`` samples so a reliable reader that lags (the recorder) is
repaired; analysis-only topics also get a deeper subscriber queue. The plant reads
/actuator/command keep-all: every publisher writes into one reader queue, so with keep-last
a flood from any publisher would evict the owner's command before the plant takes it (a
depth-10 queue kept none of the owner's commands sent before 200 forged ones,
tests/test_command_queue.py); a full keep-all reader refuses a sample instead, and its
reliable writer sends it again. What the plant writes
every period (``sensor_data``) is best-effort in realtime mode, the ROS convention for sensor
data, since every reliable reader of the simulator's writers made its loop wait inside the
DDS write (docs/interfaces.md, QoS). The viewer topics (/tf, /tf_static, /joint_states,
/robot_description) stay reliable in both modes: tf2's listeners and robot_state_publisher
subscribe reliably, and a best-effort writer would match none of them.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Topic:
    """A topic of the contract: name, ROS type, keep-last depth and reliability.

    ``sensor_data``: written by the plant every control period (state, ground truth,
    /clock); best-effort for a realtime plant and its realtime readers. ``keep_all``: its
    subscriptions are keep-all, so no writer's samples push another's out; publishers keep
    ``publisher_depth``.
    """

    name: str
    type_name: str
    depth: int
    reliable: bool = True
    publisher_depth: int = 1000        # 2 s at 500 Hz: a reader that lags that long is still repaired
    sensor_data: bool = False
    transient_local: bool = False      # late readers get what was published (latched)
    keep_all: bool = False             # subscriptions keep every sample (depth unused): none evicted
    max_bytes: int = 65536             # the largest message (CDR bytes) a node takes raw (MAX_TAKEN_BYTES)

    def reliable_in(self, realtime: bool) -> bool:
        """Whether this topic is reliable for a realtime plant (``realtime``) or a lock-step one."""
        return self.reliable and not (realtime and self.sensor_data)


CLOCK = Topic("/clock", "rosgraph_msgs/msg/Clock", depth=10, sensor_data=True, max_bytes=64)
STATE = Topic("/vehicle/state", "rw_interfaces/msg/VehicleState", depth=10, sensor_data=True)
GROUND_TRUTH = Topic("/vehicle/ground_truth", "rw_interfaces/msg/GroundTruth", depth=50, sensor_data=True)
COMMAND = Topic("/actuator/command", "rw_interfaces/msg/ActuatorCommand", depth=10, keep_all=True,
                max_bytes=1024)
STATUS = Topic("/controller/status", "rw_interfaces/msg/ControllerStatus", depth=50)
RIDER = Topic("/rider/command", "rw_interfaces/msg/RiderCommand", depth=10, max_bytes=1024)
EXTERNAL_STEER = Topic("/rider/steer_demand", "std_msgs/msg/Float64", depth=10, max_bytes=64)
# Viewer topics (ground truth of a simulator; a hardware driver need not give them). Depths as
# tf2_ros (100 for /tf, 1 for /tf_static) and robot_state_publisher (1, latched description).
TF = Topic("/tf", "tf2_msgs/msg/TFMessage", depth=100, publisher_depth=100)
TF_STATIC = Topic("/tf_static", "tf2_msgs/msg/TFMessage", depth=1, publisher_depth=1, transient_local=True)
JOINT_STATES = Topic("/joint_states", "sensor_msgs/msg/JointState", depth=10, publisher_depth=100)
ROBOT_DESCRIPTION = Topic("/robot_description", "std_msgs/msg/String", depth=1, publisher_depth=1,
                          transient_local=True)
VIEWER_TOPICS = (TF, TF_STATIC, JOINT_STATES, ROBOT_DESCRIPTION)
TOPICS = (CLOCK, STATE, GROUND_TRUTH, COMMAND, STATUS, RIDER, EXTERNAL_STEER, *VIEWER_TOPICS)
MAX_TAKEN_BYTES = {t.name: t.max_bytes for t in TOPICS}
"""Largest message, bytes of CDR, a node takes raw on each topic (states, commands, rider
commands, /clock, the external steer demand); a larger one is refused before its signature is
checked or it is decoded, so that it costs a receiver its copy and no HMAC or decode. A state
may be 65536 bytes, about 100 times the motorcycle's signed state (636), for any vehicle's
joints; a command or a rider command 1024, about 10 times the nodes' signed ones (92 and 100:
the header's frame and the scenario's name are strings); a /clock reading or a steer demand 64
(12 are used)."""
