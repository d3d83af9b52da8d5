"""The plant contract: what any plant node (simulator or hardware bridge) must do on the graph.

A plant under test is started as processes (``PlantUnderTest.start``), then a probe node
plays the controller: it answers every /vehicle/state with an /actuator/command following a
torque script (zero, then +TORQUE_N_M, then silence to make the commands stale) and records
what it sees. test_plant_contract.py asserts on the recording: topic names and types, QoS,
rates, units and frames, and the reaction to commands.
"""

from __future__ import annotations

import dataclasses
import math
import os
import pathlib
import signal
import subprocess
import sys
import time

import numpy as np
import rclpy
import yaml
from rclpy.executors import SingleThreadedExecutor
from rw_interfaces.msg import ActuatorCommand, VehicleState

from rw_common import messages
from rw_contract.topics import COMMAND, STATE
from rw_common.node_support import default_parameters, publisher_qos, qos
from rw_contract.signals import ActuatorTorques
from rw_common.config import resolve_path

REPO = pathlib.Path(__file__).resolve().parents[1]
TORQUE_N_M = 60.0            # reaction-wheel torque of the push phase, N m
ZERO_S, PUSH_S, SILENT_S = 0.2, 0.2, 0.2     # script phases in plant time, s
STARTUP_TIMEOUT_S = 60.0


@dataclasses.dataclass
class Recording:
    """What the probe saw: states with their wall receive time, and the graph as discovered."""

    states: list = dataclasses.field(default_factory=list)
    receive_s: list = dataclasses.field(default_factory=list)
    push_start_s: float = math.nan       # plant time of the first state answered with +torque
    silent_start_s: float = math.nan     # plant time of the first state left unanswered
    topics: dict = dataclasses.field(default_factory=dict)
    state_publishers: list = dataclasses.field(default_factory=list)
    command_subscribers: list = dataclasses.field(default_factory=list)

    def array(self, fn) -> np.ndarray:
        """fn(state) for every recorded state."""
        return np.array([fn(s) for s in self.states])

    def time_s(self) -> np.ndarray:
        """Header stamps, s."""
        return self.array(lambda s: messages.seconds(s.header.stamp))

    def roll_rate_rad_s(self) -> np.ndarray:
        """Euler roll rates through the controller's own conversion, rad/s."""
        return self.array(lambda s: messages.measurement(s).roll_rate_rad_s)

    def roll_rad(self) -> np.ndarray:
        """Roll angles, rad."""
        return self.array(lambda s: messages.measurement(s).roll_rad)


@dataclasses.dataclass
class PlantUnderTest:
    """A plant node and how to start it; ``realtime`` plants are paced by the wall clock."""

    name: str
    plant: str                       # pendulum | motorcycle
    kind: str                        # sim | bridge
    realtime: bool
    state_rate_hz: float
    params: tuple[str, ...] = ()     # extra node parameters, NAME:=VALUE
    device: tuple[str, ...] = ()     # bridge: device emulator overrides, KEY=VALUE
    procs: list = dataclasses.field(default_factory=list)

    def start(self, tmp: pathlib.Path, clock_mode: str = "lockstep") -> None:
        """Start the plant's processes with a plant configuration for the contract run."""
        plant_config = contract_plant_config(self.plant, tmp)
        env = dict(os.environ)
        if self.kind == "sim":
            cmd = [sys.executable, "-m", "rw_sim_node.sim_node", "--ros-args",
                   "--params-file", str(resolve_path("package://rw_sim_node/config/sim_node.yaml")),
                   "-p", f"plant:={self.plant}", "-p", f"plant_config:={plant_config}",
                   "-p", f"clock_mode:={clock_mode}", "-p", "duration_s:=0.0",
                   "-p", "lockstep_timeout_s:=0.04",
                   "-p", "progress_period_s:=0.0",
                   "-p", f"control_rate_hz:={self.state_rate_hz}", *self._params()]
        else:
            env["HIL_DEVICE_REPORT"] = str(tmp / "device_report.json")
            cmd = [str(resolve_path("package://rw_studies/scripts/hil_netns.sh")), f"plant={self.plant}",
                   f"plant_config={plant_config}",
                   f"sensor_rate_hz={self.state_rate_hz}", "report_period_s=0", *self.device, "--",
                   "bash", "-c", f"exec {sys.executable} -m rw_hw_bridge.bridge_node --ros-args "
                   "-p bridge_host:=$HIL_BRIDGE_HOST -p device_host:=$HIL_DEVICE_HOST "
                   "-p link_key_file:=$HIL_LINK_KEY_FILE " + " ".join(self._params())]
        log = open(tmp / f"{self.name}.log", "w")
        self.procs.append(subprocess.Popen(cmd, cwd=REPO, env=env, stdout=log, stderr=subprocess.STDOUT,
                                           start_new_session=True))

    def _params(self) -> list[str]:
        return [a for p in self.params for a in ("-p", p)]

    def stop(self) -> None:
        """SIGTERM the process groups, then SIGKILL what is left after 10 s."""
        for p in self.procs:
            if p.poll() is None:
                os.killpg(p.pid, signal.SIGTERM)
        for p in self.procs:
            try:
                p.wait(timeout=10.0)
            except subprocess.TimeoutExpired:
                os.killpg(p.pid, signal.SIGKILL)
                p.wait()


def command_timeout_s() -> float:
    """The bridge's stale-command timeout (package://rw_hw_bridge/config/bridge_node.yaml), s."""
    return float(default_parameters("package://rw_hw_bridge/config/bridge_node.yaml", "bridge_node")
                 ["command_timeout_s"])


def contract_plant_config(plant: str, tmp: pathlib.Path) -> pathlib.Path:
    """The plant's own config, but starting at rest upright and without disturbance (pendulum)."""
    if plant != "pendulum":
        return resolve_path("package://rw_sim_node/config/motorcycle_plant.yaml")
    data = yaml.safe_load(resolve_path("package://rw_sim_node/config/pendulum.yaml").read_text())
    data["disturbance"] = {"kind": "none"}
    path = tmp / "pendulum_contract.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


def torque_at(t_rel_s: float) -> ActuatorTorques | None:
    """The probe's script: zero, +TORQUE_N_M, then no command at all (None)."""
    if t_rel_s < ZERO_S:
        return ActuatorTorques()
    if t_rel_s < ZERO_S + PUSH_S:
        return ActuatorTorques(reaction_wheel_n_m=TORQUE_N_M)
    return None


def probe(put: PlantUnderTest) -> Recording:
    """Play the controller against the running plant and record what it does."""
    ctx = rclpy.Context()
    rclpy.init(context=ctx)
    node = rclpy.create_node("contract_probe", context=ctx)
    executor = SingleThreadedExecutor(context=ctx)
    executor.add_node(node)
    rec = Recording()
    pub = node.create_publisher(ActuatorCommand, COMMAND.name, publisher_qos(COMMAND))
    seq = [0]
    t0 = [None]

    def on_state(msg: VehicleState) -> None:
        t = messages.seconds(msg.header.stamp)
        if t0[0] is None:
            t0[0] = t
        rec.states.append(msg)
        rec.receive_s.append(time.monotonic())
        cmd = torque_at(t - t0[0])
        if cmd is None:
            if math.isnan(rec.silent_start_s):
                rec.silent_start_s = t
            return
        if cmd.reaction_wheel_n_m and math.isnan(rec.push_start_s):
            rec.push_start_s = t
        seq[0] += 1
        pub.publish(messages.actuator_command(cmd, seq[0], msg.sequence, t))

    node.create_subscription(VehicleState, STATE.name, on_state, qos(STATE, put.realtime))
    try:
        deadline = time.monotonic() + STARTUP_TIMEOUT_S
        total = ZERO_S + PUSH_S + SILENT_S
        while time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.05)
            if any(p.poll() is not None for p in put.procs):
                break
            if t0[0] is not None and messages.seconds(rec.states[-1].header.stamp) - t0[0] >= total:
                break
        rec.topics = dict(node.get_topic_names_and_types())
        rec.state_publishers = node.get_publishers_info_by_topic(STATE.name)
        rec.command_subscribers = node.get_subscriptions_info_by_topic(COMMAND.name)
    finally:
        executor.shutdown()
        node.destroy_node()
        rclpy.shutdown(context=ctx)
    return rec


def slope(t: np.ndarray, y: np.ndarray, t_from: float, t_to: float) -> float:
    """Least-squares slope of y(t) over [t_from, t_to]."""
    sel = (t >= t_from) & (t <= t_to)
    if sel.sum() < 3:
        return math.nan
    return float(np.polyfit(t[sel], y[sel], 1)[0])
