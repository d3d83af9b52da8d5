"""Watchdogs that speak and end: the plant's hand-over, lock-step nodes without their peer.

Real node processes over real DDS (isolated namespace); the peers are publishers of the test's
own, each in an rclpy context of its own (a participant, as another process would be).
"""

import json
import signal
import subprocess
import sys
import time

import pytest
import rclpy
from rclpy.executors import SingleThreadedExecutor
from rw_interfaces.msg import ActuatorCommand, VehicleState

from rw_common.node_support import EXIT_PEER_LOST, publisher_qos, qos
from rw_contract.topics import COMMAND, STATE
from rw_studies.bringup import executable_path


class Peer:
    """One participant: a node in a context of its own, with the publishers and subscriptions asked for."""

    def __init__(self, name):
        self.ctx = rclpy.Context()
        rclpy.init(context=self.ctx)
        self.node = rclpy.create_node(name, context=self.ctx)
        self.executor = SingleThreadedExecutor(context=self.ctx)
        self.executor.add_node(self.node)
        self.sequence = 0
        self.stamp = None                   # the newest state's, for commands stamped on the plant's clock
        for realtime in (False, True):
            self.node.create_subscription(VehicleState, STATE.name, self._on_state, qos(STATE, realtime))

    def _on_state(self, msg):
        self.stamp = msg.header.stamp

    def spin(self, seconds):
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            self.executor.spin_once(timeout_sec=0.005)

    def close(self):
        self.executor.shutdown()
        self.node.destroy_node()
        rclpy.shutdown(context=self.ctx)


def _start(tmp_path, package, exe, *overrides):
    log = tmp_path / f"{exe}.log"
    argv = [str(executable_path(package, exe)), "--ros-args"]
    for o in overrides:
        argv += ["-p", o]
    return subprocess.Popen(argv, stdout=open(log, "w"), stderr=subprocess.STDOUT), log


def _gid(peer, name):
    """GID (hex) of ``name``'s /actuator/command publisher, as the graph gives it."""
    for info in peer.node.get_publishers_info_by_topic(COMMAND.name):
        if info.node_name == name:
            return bytes(info.endpoint_gid[:16]).hex()
    raise AssertionError(f"{name} is not in the graph")


def _command(peer, pub, torque):
    for _ in range(20):                       # take every state waiting: stamp with the newest
        peer.executor.spin_once(timeout_sec=0.0)
    peer.sequence += 1
    msg = ActuatorCommand(sequence=peer.sequence, state_sequence=0, reaction_wheel_torque_n_m=torque)
    if peer.stamp is not None:
        msg.header.stamp = peer.stamp
    pub.publish(msg)


def test_the_plant_hands_over_only_after_its_owner_left_the_graph(tmp_path):
    stats = tmp_path / "stats.json"
    sim, log = _start(tmp_path, "rw_sim_node", "sim_node", "clock_mode:=realtime", "duration_s:=0.0",
                      "await_subscribers:=''", "startup_settle_s:=0.0", "progress_period_s:=0.0",
                      f"stats_path:={stats}", "realtime_priority:=0", "middleware_priority:=0")
    first, second = Peer("controller_a"), Peer("controller_b")
    pub_a = first.node.create_publisher(ActuatorCommand, COMMAND.name, publisher_qos(COMMAND))
    pub_b = second.node.create_publisher(ActuatorCommand, COMMAND.name, publisher_qos(COMMAND))
    try:
        for peer, pub in ((first, pub_a), (second, pub_b)):
            deadline = time.monotonic() + 30.0
            while (pub.get_subscription_count() < 1 or peer.stamp is None) and time.monotonic() < deadline:
                peer.spin(0.02)
        gid_a, gid_b = _gid(first, "controller_a"), _gid(second, "controller_b")
        for _ in range(50):                               # a owns the actuators; b is refused meanwhile
            _command(first, pub_a, 1.0)
            _command(second, pub_b, 2.0)
            time.sleep(0.004)
        first.close()                                     # a leaves the graph (a controller stopped)
        for _ in range(500):
            _command(second, pub_b, 2.0)
            time.sleep(0.004)
    finally:
        second.close()
        sim.send_signal(signal.SIGINT)
        assert sim.wait(timeout=30) == 0
    text = log.read_text()
    s = json.loads(stats.read_text())
    # by GID: discovery may not have brought the node names yet when the lines are written
    kinds = ("owner of the actuators:", "refused commands from", "lost (its publisher left", "hand-over:")
    lines = {kind: next((line for line in text.splitlines() if kind in line), "") for kind in kinds}
    assert gid_a in lines["owner of the actuators:"], text[-3000:]
    assert gid_b in lines["refused commands from"] and text.count("refused commands from") == 1
    assert gid_a in lines["lost (its publisher left"]
    assert gid_b in lines["hand-over:"].split("(was")[0] and gid_a in lines["hand-over:"].split("(was")[1]
    assert s["hand_overs"] == 1 and s["refused_source_commands"] >= 50


@pytest.mark.parametrize("package, exe, overrides, words", [
    ("rw_controller_node", "controller_node", ["clock_mode:=lockstep", "startup_timeout_s:=0.0"],
     "no /vehicle/state for"),
    ("rw_rider_node", "rider_node", ["clock_source:=sim", "startup_timeout_s:=0.0"],
     "no /clock from its owner for"),
    ("rw_rider_node", "rider_node", ["clock_source:=state", "startup_timeout_s:=0.0"],
     "no /vehicle/state from its owner for"),
])
def test_a_lockstep_node_without_its_plant_gives_up(tmp_path, package, exe, overrides, words):
    proc, log = _start(tmp_path, package, exe, "peer_timeout_s:=1.0", *overrides)
    try:
        code = proc.wait(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
    text = log.read_text()
    assert code == EXIT_PEER_LOST, text[-3000:]
    assert "giving up: " + words in text and "Traceback" not in text


def test_a_lockstep_simulator_without_its_controller_gives_up(tmp_path):
    """The controller answers five states, then dies: the simulator ends with exit 3, not in 50 s per ms."""
    peer = Peer("short_lived_controller")
    pub = peer.node.create_publisher(ActuatorCommand, COMMAND.name, publisher_qos(COMMAND))
    answered = []

    def answer(state):
        if len(answered) < 5:
            answered.append(state.sequence)
            peer.sequence += 1
            pub.publish(ActuatorCommand(sequence=peer.sequence, state_sequence=state.sequence,
                                        header=state.header))
    peer.node.create_subscription(VehicleState, STATE.name, answer, qos(STATE, realtime=False))
    sim, log = _start(tmp_path, "rw_sim_node", "sim_node", "peer_timeout_s:=1.0", "lockstep_timeout_s:=0.2",
                      "duration_s:=10.0", "startup_settle_s:=0.0", "progress_period_s:=0.0")
    try:
        deadline = time.monotonic() + 60.0
        while sim.poll() is None and time.monotonic() < deadline:
            peer.spin(0.05)
    finally:
        peer.close()
        if sim.poll() is None:
            sim.kill()
    text = log.read_text()
    assert answered == [1, 2, 3, 4, 5]
    assert sim.returncode == EXIT_PEER_LOST, text[-3000:]
    assert "giving up: no command of the actuators' owner for" in text and "Traceback" not in text
    assert sys.executable
