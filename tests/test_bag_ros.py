"""Recorder and player as separate processes over real DDS (inside scripts/isolated.sh).

A publisher process publishes every contract message type; the recorder process records
them raw; SIGINT (and SIGTERM) finalise the bag; counts and bytes must equal what was
published, and rosbags and mcap_ros2 must read and decode every message. Then ``rw_bag
play`` replays the bag to a subscriber process, which must receive the recorded bytes with
the recorded spacing (DDS source stamps of the player vs. the bag's log times).
"""

import hashlib
import json
import os
import pathlib
import signal
import subprocess
import sys
import time

import numpy as np
import pytest
import yaml
from mcap_ros2.reader import read_ros2_messages
from rosbags.highlevel import AnyReader
from rosbags.rosbag2 import Reader as RosbagsReader

from rw_common.config import resolve_path
from helpers import host_stall
from test_bag_format import STORE

pytestmark = pytest.mark.skipif(os.environ.get("RW_ISOLATED") != "1",
                                reason="starts ROS processes: run inside scripts/isolated.sh")

TOPICS = {
    "/vehicle/state": "rw_interfaces/msg/VehicleState",
    "/vehicle/ground_truth": "rw_interfaces/msg/GroundTruth",
    "/controller/status": "rw_interfaces/msg/ControllerStatus",
    "/actuator/command": "rw_interfaces/msg/ActuatorCommand",
    "/rider/command": "rw_interfaces/msg/RiderCommand",
    "/test/tyre": "rw_interfaces/msg/TyreState",
    "/clock": "rosgraph_msgs/msg/Clock",
}
COUNT = 150
PERIOD_S = 0.002
RECORDER = [sys.executable, "-m", "rw_bag.recorder_node"]

PUBLISHER = r"""
import hashlib, importlib, json, sys, time
import rclpy
from rclpy.qos import QoSProfile
from rclpy.serialization import serialize_message
from rw_common.config import resolve_path
topics, count, period, out = json.loads(sys.argv[1]), int(sys.argv[2]), float(sys.argv[3]), sys.argv[4]
rclpy.init()
node = rclpy.create_node("contract_publisher")
pubs, types = {}, {}
for topic, name in topics.items():
    pkg, _, cls = name.split("/")
    types[topic] = getattr(importlib.import_module(pkg + ".msg"), cls)
    pubs[topic] = node.create_publisher(types[topic], topic, QoSProfile(depth=1000))
deadline = time.monotonic() + 20
while time.monotonic() < deadline and not all(p.get_subscription_count() for p in pubs.values()):
    time.sleep(0.02)
time.sleep(0.5)
digests = {t: [] for t in topics}
for i in range(count):
    for topic, cls in types.items():
        msg = cls()
        for field, value in (("sequence", i + 1), ("state_sequence", i + 1), ("normal_load_n", 10.0 * i),
                             ("forward_speed_m_s", 0.5 * i), ("mode", "moving_ref"), ("scenario", "t%d" % i)):
            if hasattr(msg, field):
                setattr(msg, field, value)
        if hasattr(msg, "header"):
            msg.header.stamp.sec, msg.header.stamp.nanosec = i, 1000 * i
        if hasattr(msg, "clock"):
            msg.clock.sec = i
        data = serialize_message(msg)    # published as bytes: the exact bytes must come back,
        pubs[topic].publish(data)        # except that RTPS pads a payload to a multiple of 4 bytes
        digests[topic].append(hashlib.sha256(data + bytes(-len(data) % 4)).hexdigest())
    time.sleep(period)
json.dump(digests, open(out, "w"))
time.sleep(0.5)
from rw_common.node_support import end_ros    # bounded: the middleware's teardown can hang
end_ros(node, 0)
"""

LATE_PUBLISHER = r"""
import hashlib, json, sys, time
import rclpy
from rclpy.qos import QoSProfile
from rclpy.serialization import serialize_message
from rw_interfaces.msg import RiderCommand, VehicleState
count, period, out = int(sys.argv[2]), float(sys.argv[3]), sys.argv[4]
rclpy.init()
node = rclpy.create_node("late_publisher")
digests = {"/vehicle/state": [], "/rider/command": []}
def send(pub, topic, msg):
    data = serialize_message(msg)
    pub.publish(data)
    digests[topic].append(hashlib.sha256(data + bytes(-len(data) % 4)).hexdigest())
state, msg = node.create_publisher(VehicleState, "/vehicle/state", QoSProfile(depth=1000)), VehicleState()
def tick():        # one state per period, before, while and after the rider topic appears
    msg.sequence += 1
    send(state, "/vehicle/state", msg)
    time.sleep(period)
deadline = time.monotonic() + 20
while not state.get_subscription_count() and time.monotonic() < deadline:
    time.sleep(0.02)
time.sleep(0.5)
for _ in range(count):
    tick()
rider = node.create_publisher(RiderCommand, "/rider/command", QoSProfile(depth=1000))
deadline = time.monotonic() + 20
while not rider.get_subscription_count() and time.monotonic() < deadline:
    tick()
for i in range(count):
    tick()
    send(rider, "/rider/command", RiderCommand(scenario="t%d" % i))
json.dump(digests, open(out, "w"))
time.sleep(0.5)
from rw_common.node_support import end_ros    # bounded: the middleware's teardown can hang
end_ros(node, 0)
"""

ONE_PROCESS_PROBE = r"""
import json, sys, time
import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.qos import QoSProfile
from rw_bag.recorder_node import Recorder, declare
from rw_interfaces.msg import RiderCommand, VehicleState
params_file, out_dir = sys.argv[1], sys.argv[2]
rclpy.init(args=["--ros-args", "--params-file", params_file, "-p", "output_dir:=" + out_dir,
                 "-p", "bag_name:=one_process", "-p", "discovery_period_s:=0.05"])
node, source = rclpy.create_node("rw_bag_recorder"), rclpy.create_node("source")
state = source.create_publisher(VehicleState, "/vehicle/state", QoSProfile(depth=1000))
recorder = Recorder(node, declare(node, params_file))
executor = SingleThreadedExecutor()
executor.add_node(node)
published, rider, deadline = [], [], time.monotonic() + 10.0
def stopped():
    state.publish(VehicleState())
    published.append(1)
    if recorder.writer.counts()["/vehicle/state"] and not rider:
        rider.append(source.create_publisher(RiderCommand, "/rider/command", QoSProfile(depth=10)))
    return "/rider/command" in recorder.subscriptions or time.monotonic() > deadline
recorder.record(executor, stopped)
counts = recorder.writer.counts()
recorder.close()
print(json.dumps({"published": len(published), "counts": counts}))
"""

SUBSCRIBER = r"""
import hashlib, importlib, json, sys, time
import rclpy
from rclpy.qos import QoSProfile
topics, expected, out = json.loads(sys.argv[1]), int(sys.argv[2]), sys.argv[3]
rclpy.init()
node = rclpy.create_node("replay_listener")
got = []
def make(topic):
    def on(data, info):
        got.append((topic, info["source_timestamp"], hashlib.sha256(data).hexdigest()))
    return on
subs = []
for topic, name in topics.items():
    pkg, _, cls = name.split("/")
    t = getattr(importlib.import_module(pkg + ".msg"), cls)
    subs.append(node.create_subscription(t, topic, make(topic), QoSProfile(depth=1000), raw=True))
open(out + ".ready", "w").close()
deadline = time.monotonic() + 30
while len(got) < expected and time.monotonic() < deadline:
    rclpy.spin_once(node, timeout_sec=0.05)
json.dump(got, open(out, "w"))
from rw_common.node_support import end_ros    # bounded: the middleware's teardown can hang
end_ros(node, 0)
"""


def _record(tmp_path, name, topics, count, stop_signal, extra=(), period_s=PERIOD_S, publisher=PUBLISHER):
    """Run recorder + publisher; stop the recorder with ``stop_signal``; return (bag dir, digests, stderr)."""
    bag_dir = tmp_path / name
    digests_path = tmp_path / f"{name}_published.json"
    recorder = subprocess.Popen(RECORDER + ["--ros-args", "-p", f"output_dir:={tmp_path}", "-p",
                                            f"bag_name:={name}", "-p", "discovery_period_s:=0.05", *extra],
                                stderr=subprocess.PIPE, text=True)
    try:
        pub = subprocess.run([sys.executable, "-c", publisher, json.dumps(topics), str(count), str(period_s),
                              str(digests_path)], timeout=60, capture_output=True, text=True)
        assert pub.returncode == 0, pub.stderr
    finally:
        recorder.send_signal(stop_signal)
        _, err = recorder.communicate(timeout=30)
    assert recorder.returncode == 0, err
    return bag_dir, json.loads(digests_path.read_text()), err


@pytest.fixture(scope="module")
def recorded(tmp_path_factory):
    return _record(tmp_path_factory.mktemp("rec"), "contract", TOPICS, COUNT, signal.SIGINT)


def test_sigint_finalises_and_counts_equal_what_was_published(recorded):
    bag_dir, digests, err = recorded
    assert "stopped by SIGINT" in err
    meta = yaml.safe_load((bag_dir / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert meta["version"] == 9
    counts = {e["topic_metadata"]["name"]: e["message_count"] for e in meta["topics_with_message_count"]}
    assert counts == {t: COUNT for t in TOPICS}
    for entry in meta["topics_with_message_count"]:
        qos = entry["topic_metadata"]["offered_qos_profiles"]
        assert qos[0]["reliability"] == "reliable" and qos[0]["durability"] == "volatile"
        topic = entry["topic_metadata"]
        assert topic["type_description_hash"] == STORE.hash_rihs01(topic["type"])


def test_recorded_bytes_are_the_published_bytes_and_rosbags_decodes_them(recorded):
    bag_dir, digests, _ = recorded
    stored = {t: [] for t in TOPICS}
    with RosbagsReader(bag_dir) as reader:
        assert {c.topic: c.msgcount for c in reader.connections} == {t: COUNT for t in TOPICS}
        for connection, _, raw in reader.messages():
            stored[connection.topic].append(hashlib.sha256(raw).hexdigest())
    assert stored == digests
    with AnyReader([bag_dir]) as reader:
        decoded = [(c.topic, _rosbags_decode(reader.typestore, raw, c.msgtype))
                   for c, _, raw in reader.messages()]
    assert len(decoded) == COUNT * len(TOPICS)
    states = [m for topic, m in decoded if topic == "/vehicle/state"]
    assert [m.sequence for m in states] == list(range(1, COUNT + 1))
    assert [m.forward_speed_m_s for m in states] == pytest.approx([0.5 * i for i in range(COUNT)])


def _rosbags_decode(store, raw, typename):
    """rosbags' deserializer on the bag's own definitions, allowing trailing payload bytes.

    rmw_fastrtps (Fast CDR 2) payloads can end with bytes past the last field (8 for an
    empty JointState, so for VehicleState), and rosbags 0.11's deserialize_cdr refuses more
    than 3; rosbag2 and mcap_ros2 accept them. The fields are still decoded by rosbags itself.
    """
    msgdef = store.get_msgdef(typename)
    message, pos = msgdef.deserialize_cdr_le(raw[4:], 0, msgdef.cls, store)
    assert raw[:2] == b"\x00\x01" and pos + 4 <= len(raw)
    return message


def test_mcap_ros2_decodes_every_recorded_message(recorded):
    bag_dir, _, _ = recorded
    msgs = list(read_ros2_messages(str(next(bag_dir.glob("*.mcap")))))
    assert len(msgs) == COUNT * len(TOPICS)
    loads = [m.ros_msg.normal_load_n for m in msgs if m.channel.topic == "/test/tyre"]
    assert loads == pytest.approx([10.0 * i for i in range(COUNT)])
    # publish time = DDS source stamp, log time = reception: source first, within a second
    assert all(0 <= m.log_time_ns - m.publish_time_ns < 1_000_000_000 for m in msgs)


def test_sigterm_finalises_too_with_the_events_executor(tmp_path):
    topics = {"/rider/command": TOPICS["/rider/command"], "/clock": TOPICS["/clock"]}
    bag_dir, digests, err = _record(tmp_path, "term", topics, 40, signal.SIGTERM, ["-p", "executor:=events"])
    assert "stopped by SIGTERM" in err
    with RosbagsReader(bag_dir) as reader:
        assert {c.topic: c.msgcount for c in reader.connections} == {t: 40 for t in topics}


def _replay(bag_dir, tmp_path, attempt):
    """Play the bag to a listener process; return what it heard: (topic, source stamp, sha256)."""
    out = tmp_path / f"heard{attempt}.json"
    listener = subprocess.Popen([sys.executable, "-c", SUBSCRIBER, json.dumps(TOPICS),
                                 str(COUNT * len(TOPICS)), str(out)], stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 20
    while not pathlib.Path(f"{out}.ready").exists() and time.monotonic() < deadline:
        time.sleep(0.05)
    # The player sees the listener's readers before the listener sees the player's writers (DDS
    # discovery is per direction); samples sent in between are not delivered to a volatile
    # reader. Under load that took longer than 0.5 s once, so the player waits 2 s.
    play = subprocess.run([sys.executable, "-m", "rw_bag", "play", str(bag_dir), "--wait-for-subscribers",
                           "10", "--delay", "2.0", "--realtime-priority", "20"],
                          capture_output=True, text=True, timeout=60)
    assert play.returncode == 0, play.stderr
    _, err = listener.communicate(timeout=40)
    assert listener.returncode == 0, err
    return json.loads(out.read_text())


def _timing_error_s(bag_dir, heard):
    """|player send time - recorded log time| per message, s, after removing the median offset."""
    with RosbagsReader(bag_dir) as reader:
        log = sorted((ts, c.topic, hashlib.sha256(raw).hexdigest()) for c, ts, raw in reader.messages())
    sent = {(topic, h): src for topic, src, h in heard}
    log_ns = np.array([ts for ts, _, _ in log], dtype=np.int64)
    src_ns = np.array([sent[(topic, h)] for _, topic, h in log], dtype=np.int64)
    lag_ns = src_ns - log_ns
    return np.abs(lag_ns - np.median(lag_ns)) * 1e-9


def test_play_republishes_recorded_bytes_with_recorded_timing(recorded, tmp_path):
    """Every message, its recorded bytes, in order; send times within 1 ms of the recorded log
    times for 95 % of the messages (0.2 ms at the median), plus the host's own stall over the
    playback: the p99 lateness of a paced loop on the default scheduler beside the player
    (tests/helpers/host_stall.py), so a burst of load from other work does not fail the player."""
    bag_dir, digests, _ = recorded
    meter = host_stall.start_meter()
    try:
        if not host_stall.started(meter, 60.0):
            pytest.skip("host stall not measurable: the meter did not start within 60 s")
        heard = _replay(bag_dir, tmp_path, 0)
    finally:
        host = host_stall.stop_meter(meter)
    by_topic = {t: [h for (tt, _, h) in heard if tt == t] for t in TOPICS}
    counts = {t: (len(by_topic[t]), len(digests[t])) for t in TOPICS}
    assert by_topic == digests, counts
    p50, p95, p99, worst = np.percentile(_timing_error_s(bag_dir, heard), [50, 95, 99, 100])
    stall_s = host["jitter_p99_ms"] * 1e-3
    text = (f"median {p50 * 1e3:.3f} ms, p95 {p95 * 1e3:.3f}, p99 {p99 * 1e3:.3f} ms, "
            f"max {worst * 1e3:.3f} ms; host stall p99 {stall_s * 1e3:.3f} ms")
    print(f"replay timing error: {text}")
    assert p95 <= 1e-3 + stall_s and p50 <= 2e-4 + stall_s, text


def test_recorder_refuses_bad_parameters_before_creating_a_bag(tmp_path):
    proc = subprocess.run(RECORDER + ["--ros-args", "-p", "qos_depth:=0", "-p", "executor:=fast", "-p",
                                      "bogus:=1", "-p", f"output_dir:={tmp_path}", "-p", "bag_name:=never"],
                          capture_output=True, text=True, timeout=60)
    assert proc.returncode == 2
    assert "qos_depth = 0 is out of range; expected an integer in [1, 100000]" in proc.stderr, proc.stderr
    assert "executor = 'fast' is not one of" in proc.stderr and "unknown: bogus" in proc.stderr
    assert not (tmp_path / "never").exists()


def test_recorder_keeps_up_with_twice_the_graph_rate(tmp_path):
    """7 topics at ~1 kHz (the graph publishes at 500 Hz): no message lost, in order."""
    start = time.monotonic()
    bag_dir, digests, err = _record(tmp_path, "fast", TOPICS, 1000, signal.SIGINT, period_s=0.001)
    with RosbagsReader(bag_dir) as reader:
        stored = {t: [] for t in TOPICS}
        for connection, _, raw in reader.messages():
            stored[connection.topic].append(hashlib.sha256(raw).hexdigest())
    print(f"7000 messages recorded in a {time.monotonic() - start:.1f} s run")
    assert stored == digests


def test_a_topic_that_appears_while_messages_flow_is_discovered_and_recorded(tmp_path):
    """A topic that appears while another streams is subscribed and both are recorded whole.

    /vehicle/state flows every millisecond from the start; /rider/command gets its publisher
    only then. The recorder must subscribe to it (the publisher waits up to 20 s for that),
    and the stream must lose nothing while the recorder adds the new subscription to its
    wait set. (That discovery runs at all under traffic is the next test's: between
    processes, a publisher stalled by load lets some waits come back empty.)
    """
    topics = {"/vehicle/state": TOPICS["/vehicle/state"], "/rider/command": TOPICS["/rider/command"]}
    bag_dir, digests, _ = _record(tmp_path, "late", topics, 300, signal.SIGINT, period_s=0.001,
                                  publisher=LATE_PUBLISHER)
    with RosbagsReader(bag_dir) as reader:
        stored = {t: [] for t in topics}
        for connection, _, raw in reader.messages():
            stored[connection.topic].append(hashlib.sha256(raw).hexdigest())
    assert {t: len(v) for t, v in stored.items()} == {t: len(v) for t, v in digests.items()}
    assert stored == digests


def test_discovery_runs_while_every_wait_brings_a_message(tmp_path, repo_root):
    """The recorder's own wait loop lets the discovery timer run although no wait comes back empty.

    In one process (one DDS participant, so delivery is synchronous; a child process, so
    that no DDS thread lives in the test process, which forks), a state message is
    published before every wait of the recorder (the ``stopped`` check of Recorder.record);
    a /rider/command publisher appears once the recorder holds state messages. The recorder
    must subscribe to it within 10 s, and the state message published with the stop must
    still be written (the loop takes what has arrived before it closes the bag).
    """
    probe = subprocess.run([sys.executable, "-c", ONE_PROCESS_PROBE, str(resolve_path("package://rw_bag/config/recorder.yaml")),
                            str(tmp_path)], capture_output=True, text=True, timeout=60)
    assert probe.returncode == 0, probe.stderr
    result = json.loads(probe.stdout.splitlines()[-1])
    counts = result["counts"]
    assert "/rider/command" in counts, f"not subscribed after {result['published']} waits with a message each"
    assert counts["/vehicle/state"] == result["published"]


def test_use_sim_time_logs_clock_time(tmp_path):
    """With use_sim_time the log time is the node clock, i.e. the /clock the publisher sends (i s)."""
    topics = {"/clock": TOPICS["/clock"], "/rider/command": TOPICS["/rider/command"]}
    bag_dir, _, _ = _record(tmp_path, "sim", topics, 40, signal.SIGINT, ["-p", "use_sim_time:=true"])
    with RosbagsReader(bag_dir) as reader:
        logs = [ts for c, ts, _ in reader.messages() if c.topic == "/rider/command"]
    assert len(logs) == 40
    assert max(logs) <= 40 * 1_000_000_000 and logs == sorted(logs)   # sim seconds, not wall time
    assert logs[-1] >= 30 * 1_000_000_000
