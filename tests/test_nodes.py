"""Simulator, controller and rider nodes as separate processes over real DDS (isolated netns)."""

import dataclasses
import json
import math
import os
import re
import signal
import subprocess
import sys
import time

import pytest

from helpers import host_stall

from rw_studies.bringup import GraphDescription, GraphOptions, NodeSpec, executable_path, with_await
from rw_studies.graph import graph_specs, run_graph
from rw_common.config import load_yaml
from rw_controller_node.watchdog import WatchdogLimits

DURATION_S = 1.0
CONTROL_RATE_HZ = 500.0     # package://rw_sim_node/config/sim_node.yaml
TIMEOUT_S = 90.0
WATCHDOG_CONFIG = "package://rw_controller_node/config/state_watchdog.yaml"


def _probe(repo_root, out):
    return NodeSpec("state_probe", "", "", subscriptions={"/vehicle/state": 1, "/actuator/command": 1},
                    argv=(sys.executable, "-m", "helpers.state_probe", str(out)))


@pytest.fixture
def probe_env(monkeypatch, repo_root):
    monkeypatch.setenv("PYTHONPATH", f"{repo_root / 'tests'}:{os.environ.get('PYTHONPATH', '')}")


def _lockstep_run(tmp_path, repo_root, tag):
    out = tmp_path / f"probe_{tag}.json"
    stats = tmp_path / f"stats_{tag}.json"
    # the probe is a plain reader the simulator does not wait for on its side: give discovery time to
    # match it both ways (a busy host took over 0.5 s), or it misses the first states
    opt = GraphOptions(vehicle="pendulum", mode="zero_ref", scenario="pendulum_hold",
                       clock_mode="lockstep", stats_path=str(stats),
                       extra={"sim_node": {"progress_period_s": "0.0", "startup_settle_s": "3.0"}})
    specs = graph_specs(dataclasses.replace(opt, duration_s=DURATION_S)) + [_probe(repo_root, out)]
    result = run_graph(specs, tmp_path / f"logs_{tag}", TIMEOUT_S)
    assert result.ok, (result.exit_codes, result.forced)
    return json.loads(out.read_text()), json.loads(stats.read_text())


def test_lockstep_gives_the_same_state_sequence_twice(tmp_path, repo_root, probe_env):
    first, stats1 = _lockstep_run(tmp_path, repo_root, "a")
    second, stats2 = _lockstep_run(tmp_path, repo_root, "b")
    n = round(DURATION_S * CONTROL_RATE_HZ)
    assert [s[0] for s in first["states"]] == list(range(1, n + 1))
    assert stats1["lockstep_timeouts"] == 0 and stats2["lockstep_timeouts"] == 0
    # every state answered by exactly one command carrying its sequence, in order
    assert [c[0] for c in first["commands"]] == list(range(1, n + 1))
    assert first["states"] == second["states"]
    assert first["commands"] == second["commands"]
    # stamps on the control grid: t_N = (N - 1) / rate
    for s in first["states"]:
        assert s[1] == pytest.approx((s[0] - 1) / CONTROL_RATE_HZ * 1e9, abs=2.0)
    # the pendulum really moved: package://rw_sim_node/config/pendulum.yaml ramps a lateral acceleration a > 0
    # (left), whose equilibrium is tan(x1) = -a / g (paper §2.2): roll goes negative
    qx, qw = first["states"][-1][2], first["states"][-1][5]
    roll_end = 2.0 * math.atan2(qx, qw)
    assert roll_end < -0.01


@pytest.mark.parametrize("package, exe, override, words", [
    ("rw_sim_node", "sim_node", "physics_rate_hz:=5.0", ["physics_rate_hz", "5.0", "range"]),
    ("rw_sim_node", "sim_node", "plant:=bicycle", ["plant", "bicycle", "motorcycle", "pendulum"]),
    ("rw_sim_node", "sim_node", "control_rate_hz:=300.0", ["integer multiple", "control_rate_hz"]),
    ("rw_sim_node", "sim_node", "physics_rate:=1000.0", ["unknown", "physics_rate"]),
    ("rw_sim_node", "sim_node", "await_subscribers:=state", ["await_subscribers", "state"]),
    ("rw_sim_node", "sim_node", "realtime_priority:=99", ["realtime_priority", "99", "range"]),
    ("rw_sim_node", "sim_node", "tf_rate_hz:=600.0", ["tf_rate_hz", "600", "control_rate_hz = 500"]),
    ("rw_sim_node", "sim_node", "joint_states_rate_hz:=-1.0", ["joint_states_rate_hz", "-1.0", "range"]),
    ("rw_controller_node", "controller_node", "cpu_affinity:=one", ["cpu_affinity", "'one'", "CPU numbers"]),
    # the EventsExecutor gives no publisher GIDs: the owner checks need them
    *[(pkg, exe, "executor:=events", ["executor", "'events'", "single_threaded"])
      for pkg, exe in (("rw_sim_node", "sim_node"), ("rw_controller_node", "controller_node"),
                       ("rw_hw_bridge", "bridge_node"), ("rw_rider_node", "rider_node"))],
    *[(pkg, exe, "message_key_file:=/nonexistent/graph.key",
       ["message_key_file", "/nonexistent/graph.key", "not found", "rw_contract.link_auth new"])
      for pkg, exe in (("rw_sim_node", "sim_node"), ("rw_controller_node", "controller_node"),
                       ("rw_hw_bridge", "bridge_node"), ("rw_rider_node", "rider_node"))],
    ("rw_controller_node", "controller_node", "mode:=fast", ["mode", "fast", "moving_ref_throw"]),
    ("rw_controller_node", "controller_node", "control_rate_hz:=-1.0", ["control_rate_hz", "range"]),
    ("rw_rider_node", "rider_node", "scenario:=nope", ["nope", "paper_ramp_steer", "pendulum_hold"]),
    ("rw_rider_node", "rider_node", "rate_hz:=0.0", ["rate_hz", "range"]),
    ("rw_rider_node", "rider_node", "source:=external", ["lead_s", "0.002", "source external"]),
    ("rw_rider_node", "rider_node", ("clock_source:=wall", "use_sim_time:=true"),
     ["clock_source", "'wall'", "use_sim_time", "clock_source:=state"]),
])
def test_each_node_refuses_a_bad_parameter(tmp_path, package, exe, override, words):
    argv = [str(executable_path(package, exe)), "--ros-args"]
    for one in (override,) if isinstance(override, str) else override:
        argv += ["-p", one]
    proc = subprocess.run(argv, cwd=tmp_path, capture_output=True, text=True, timeout=60)
    assert proc.returncode == 2, proc.stderr
    for word in words:
        assert word in proc.stderr, proc.stderr
    assert f"{package}/config/{exe}.yaml" in proc.stderr or "scenarios.yaml" in proc.stderr
    assert "Traceback" not in proc.stderr


NODES = [("rw_sim_node", "sim_node"), ("rw_controller_node", "controller_node"),
         ("rw_rider_node", "rider_node"), ("rw_hw_bridge", "bridge_node"), ("rw_bag", "recorder")]


@pytest.mark.parametrize("package, exe", NODES)
def test_help_teaches_every_parameter_and_starts_nothing(tmp_path, package, exe):
    """--help prints the usage, what the node does and each parameter with its default and range, exit 0."""
    import importlib
    module = importlib.import_module({"recorder": "rw_bag.recorder_node"}.get(exe, f"{package}.{exe}"))
    names = [p.name for p in module.params()] if exe == "recorder" else [p.name for p in module.PARAMS]
    proc = subprocess.run([str(executable_path(package, exe)), "--help"], cwd=tmp_path, capture_output=True,
                          text=True, timeout=60)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.startswith(f"usage: ros2 run {package} {exe}")
    for name in names:
        assert f"\n  {name} = " in proc.stdout, name
    assert "[INFO]" not in proc.stderr and not list(tmp_path.iterdir())   # no scheduler, no bag: nothing ran


def test_integer_values_of_float_and_string_parameters_are_taken_as_meant(tmp_path):
    """-p physics_rate_hz:=2000 (a float parameter) and -p cpu_affinity:=0 (a string one) as typed by hand."""
    argv = [str(executable_path("rw_sim_node", "sim_node")), "--ros-args", "-p", "duration_s:=0.1",
            "-p", "physics_rate_hz:=2000", "-p", "cpu_affinity:=0", "-p", "clock_mode:=realtime",
            "-p", "await_subscribers:=''", "-p", "startup_settle_s:=0.0", "-p", "realtime_priority:=0",
            "-p", "middleware_priority:=0"]
    proc = subprocess.run(argv, cwd=tmp_path, capture_output=True, text=True, timeout=60)
    assert proc.returncode == 0, proc.stderr
    assert "on CPUs 0" in proc.stderr and "run finished: plant=pendulum" in proc.stderr, proc.stderr


def test_a_node_started_elsewhere_runs_on_its_installed_defaults(tmp_path):
    """No parameter file and no workspace: the installed defaults (share/<pkg>/config) are found."""
    argv = [str(executable_path("rw_sim_node", "sim_node")), "--ros-args", "-p", "duration_s:=0.1",
            "-p", "clock_mode:=realtime",
            "-p", "await_subscribers:=''", "-p", "startup_settle_s:=0.0", "-p", "realtime_priority:=0",
            "-p", "middleware_priority:=0"]
    proc = subprocess.run(argv, cwd=tmp_path, capture_output=True, text=True, timeout=60)
    assert proc.returncode == 0, proc.stderr
    assert "run finished: plant=pendulum" in proc.stderr, proc.stderr   # the defaults: the pendulum


def test_sigint_stops_every_node_cleanly(tmp_path, repo_root):
    opt = GraphOptions(vehicle="pendulum", mode="zero_ref", scenario="pendulum_hold",
                       extra={"sim_node": {"progress_period_s": "0.2"}})
    specs = with_await(GraphDescription.load().specs(opt))     # duration 0: the simulator runs until stopped
    logs = {s.name: open(tmp_path / f"{s.name}.log", "w") for s in specs}
    procs = {s.name: subprocess.Popen(s.command(), cwd=repo_root, stdout=logs[s.name],
                                      stderr=subprocess.STDOUT) for s in specs}
    try:
        deadline = time.monotonic() + 60
        while "t = 0.40 s" not in (tmp_path / "sim_node.log").read_text():
            assert time.monotonic() < deadline, "the graph did not start"
            assert all(p.poll() is None for p in procs.values())
            time.sleep(0.1)
        for p in procs.values():
            p.send_signal(signal.SIGINT)
        codes = {name: p.wait(timeout=20) for name, p in procs.items()}
    finally:
        for p in procs.values():
            if p.poll() is None:
                p.kill()
        for f in logs.values():
            f.close()
    assert codes == {name: 0 for name in procs}
    assert "run finished" in (tmp_path / "sim_node.log").read_text()
    for name in procs:                       # no shutdown race escaping as a traceback
        assert "Traceback" not in (tmp_path / f"{name}.log").read_text(), name


def test_realtime_mode_runs_on_the_wall_clock(tmp_path, repo_root):
    stats = tmp_path / "stats.json"
    opt = GraphOptions(vehicle="pendulum", mode="zero_ref", scenario="pendulum_hold", duration_s=DURATION_S,
                       clock_mode="realtime", stats_path=str(stats),
                       extra={"sim_node": {"progress_period_s": "0.0"}})
    result = run_graph(graph_specs(opt), tmp_path / "logs", TIMEOUT_S)
    assert result.ok, result.exit_codes
    s = json.loads(stats.read_text())
    assert s["states_published"] == round(DURATION_S * CONTROL_RATE_HZ) + 1
    # paced by the wall clock: never faster than real time (lock-step runs as fast as it can);
    # slower only by the periods that overran (each miss re-anchors the schedule)
    assert s["wall_time_s"] >= 0.95 * DURATION_S
    assert s["wall_time_s"] <= DURATION_S + (s["deadline_misses"] + 5) * 2.0 / CONTROL_RATE_HZ + 1.0
    # the timer-driven controller answered (loosely: a loaded 2-core machine skips timer ticks)
    assert s["commands_received"] > 0.2 * s["states_published"]
    # every miss is put down to exactly one phase of its period
    from rw_sim_node.sim_node import REALTIME_PHASES
    assert sum(s[f"deadline_misses_{p}"] for p in REALTIME_PHASES) == s["deadline_misses"]
    # and to exactly one cause (rw_common.period_clock); a period's work takes time, less than a period
    from rw_common.period_clock import MISS_CAUSES
    assert sum(s[f"miss_cause_{c}"] for c in MISS_CAUSES) == s["deadline_misses"]
    assert 0.0 < s["work_p50_ms"] < 1e3 / CONTROL_RATE_HZ
    # the loop's scheduling is reported (granted here or refused, by name)
    assert s["scheduler"] == "SCHED_FIFO" or "SCHED_FIFO" in s["scheduling_refused"]


def test_rider_passes_an_external_steer_demand_through(repo_root, probe_env):
    from rw_rider_node.scenarios import load_scenario

    argv = [str(executable_path("rw_rider_node", "rider_node")), "--ros-args",
            "-p", "source:=external", "-p", "lead_s:=0.0",
            "-p", "clock_source:=wall", "-p", "scenario:=paper_ramp_steer"]
    rider = subprocess.Popen(argv, cwd=repo_root,
                             stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    try:
        # a second publisher of 0.3 rad from 2 s on: the first publisher owns the topic
        probe = subprocess.run([sys.executable, "-m", "helpers.rider_probe", "0.05", "4.0", "0.3"],
                               cwd=repo_root, capture_output=True, text=True, timeout=60)
    finally:
        rider.send_signal(signal.SIGINT)
        log = rider.communicate(timeout=20)[1]
    assert rider.returncode == 0, log[-3000:]
    seen = json.loads(probe.stdout.strip().splitlines()[-1])
    # steady-clock ticks at rate_hz (500 Hz): well over 100 commands in 4 s once discovery is done
    assert len(seen["steer"]) > 100
    assert seen["steer"][-1] == 0.05                 # the external demand, not the scenario's ramp
    assert set(seen["steer"]) <= {0.0, 0.05}         # 0 until the first external message arrived
    assert log.count("refused steer demands from") == 1, log[-3000:]
    refused = int(re.search(r"(\d+) steer demands of other publishers", log).group(1))
    assert refused >= 50, log[-3000:]                # 2 s at 50 Hz, less discovery
    assert seen["speed"][-1] == load_scenario("paper_ramp_steer").speed_m_s
    assert seen["scenario"][-1] == "paper_ramp_steer"


# --- bad input, stale commands and watchdogs --------------------------------------------

class _Probe:
    """A probe node in its own context: publishes states, rider commands and /clock, records answers."""

    def __init__(self, on_state=None):
        import rclpy
        from rclpy.executors import SingleThreadedExecutor
        from rosgraph_msgs.msg import Clock
        from rw_interfaces.msg import ActuatorCommand, ControllerStatus, RiderCommand, VehicleState

        from rw_contract.topics import CLOCK, COMMAND, RIDER, STATE, STATUS
        from rw_common.node_support import publisher_qos, qos
        self.ctx = rclpy.Context()
        rclpy.init(context=self.ctx)
        self.node = rclpy.create_node("nodes_probe", context=self.ctx)
        self.executor = SingleThreadedExecutor(context=self.ctx)
        self.executor.add_node(self.node)
        self.state_pub = self.node.create_publisher(VehicleState, STATE.name, qos(STATE))
        self.rider_pub = self.node.create_publisher(RiderCommand, RIDER.name, qos(RIDER))
        self.clock_pub = self.node.create_publisher(Clock, CLOCK.name, qos(CLOCK))
        self.command_pub = self.node.create_publisher(ActuatorCommand, COMMAND.name, publisher_qos(COMMAND))
        self.commands, self.statuses, self.states = [], [], []
        self.command_sub = self.node.create_subscription(
            ActuatorCommand, COMMAND.name, lambda m: self.commands.append((time.monotonic(), m)),
            qos(COMMAND))
        # statuses timed by the controller's send (DDS source timestamp, s since the epoch), not by
        # this probe's callback, which runs late whenever a busy host leaves its executor behind
        deep = qos(STATUS)
        deep.depth = 1000         # 2 s at 500 Hz: a probe left behind by a busy host still sees the first
        self.node.create_subscription(
            ControllerStatus, STATUS.name,
            lambda m, info: self.statuses.append((info["source_timestamp"] * 1e-9, m)), deep)
        self.node.create_subscription(VehicleState, STATE.name, on_state or self.states.append, qos(STATE))

    def spin_until(self, cond, timeout_s):
        end = time.monotonic() + timeout_s
        while time.monotonic() < end and not cond():
            self.executor.spin_once(timeout_sec=0.01)
        return cond()

    def status(self, pred, timeout_s):
        """(send time, s since the epoch; status) of the first status satisfying ``pred``, waiting up
        to timeout_s."""
        def found():
            return next(((t, m) for t, m in self.statuses if pred(m)), None)
        self.spin_until(lambda: found() is not None, timeout_s)
        return found()

    def matched_controller(self, sim_time=False, timeout_s=30.0):
        """True once a controller subscribes to state and rider (and /clock) and publishes commands."""
        pubs = (self.state_pub, self.rider_pub) + ((self.clock_pub,) if sim_time else ())
        return self.spin_until(lambda: min(p.get_subscription_count() for p in pubs) >= 1
                               and self.command_sub.get_publisher_count() >= 1, timeout_s)

    def close(self):
        import rclpy
        self.executor.shutdown()
        self.node.destroy_node()
        rclpy.shutdown(context=self.ctx)


def _node(repo_root, log_path, package, name, *overrides):
    """``python -m package.name`` on its installed defaults with ``-p`` overrides, logging to log_path."""
    argv = [sys.executable, "-m", f"{package}.{name}", "--ros-args"]
    for o in overrides:
        argv += ["-p", o]
    return subprocess.Popen(argv, cwd=repo_root, stdout=open(log_path, "w"), stderr=subprocess.STDOUT)


def _controller(repo_root, log_path, *overrides):
    return _node(repo_root, log_path, "rw_controller_node", "controller_node", *overrides)


def _stop_cleanly(proc, log_path):
    """SIGINT: exit 0 and no traceback in the node's output (an RCLError after SIGINT once escaped)."""
    if proc.poll() is None:
        proc.send_signal(signal.SIGINT)
    try:
        code = proc.wait(timeout=20)
    finally:
        if proc.poll() is None:
            proc.kill()
    out = log_path.read_text()
    assert code == 0, out[-3000:]
    assert "Traceback" not in out, out[-3000:]


def _wheel_spin_rad_s(state):
    """Absolute wheel spin about base_link x: body roll rate + wheel speed relative to the body."""
    joints = dict(zip(state.joints.name, state.joints.velocity))
    return state.imu.angular_velocity.x + joints["reaction_wheel"]


def test_sim_node_takes_nonfinite_and_out_of_range_commands_as_faults(tmp_path, repo_root):
    """NaN/inf in an ActuatorCommand field, or a value beyond its limit: a fault, zero torque on every
    axis (the plant's safe state), never the limit; counted per field, logged, no crash.

    The probe is the actuators' owner (its commands are the first). A recorder runs beside:
    every bad command is in the bag as it was sent.
    """
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory
    from plant_contract import contract_plant_config

    from rw_common import messages
    limit_n_m, n_bad, n_big = 30.0, 50, 50
    stats = tmp_path / "stats.json"
    config = contract_plant_config("pendulum", tmp_path)
    probe = _Probe(on_state=lambda m: (probe.states.append(m), answer(m)))
    rec_log = tmp_path / "recorder.log"
    recorder = subprocess.Popen(
        [sys.executable, "-m", "rw_bag.recorder_node", "--ros-args", "-p", f"output_dir:={tmp_path}",
         "-p", "bag_name:=bad",
         "-p", "topics:=['/actuator/command']", "-p", "discovery_period_s:=0.05"],
        cwd=repo_root, stdout=open(rec_log, "w"), stderr=subprocess.STDOUT)
    # the probe answers the very first state: its writer must have matched the recorder by then
    # (the simulator's await counts the recorder's subscription in the graph, not this match)
    assert probe.spin_until(lambda: probe.command_pub.get_subscription_count() >= 1, 60.0), \
        "the recorder never subscribed to /actuator/command"
    log = tmp_path / "sim.log"
    sim = subprocess.Popen(
        [sys.executable, "-m", "rw_sim_node.sim_node", "--ros-args", "-p", "plant:=pendulum",
         "-p", f"plant_config:={config}",
         "-p", f"duration_s:={(n_bad + n_big) / CONTROL_RATE_HZ}", "-p", "progress_period_s:=0.0",
         "-p", f"limit_reaction_wheel_n_m:={limit_n_m}", "-p", f"stats_path:={stats}",
         "-p", "await_subscribers:=/vehicle/state=1,/actuator/command=2"],      # probe; sim + recorder
        cwd=repo_root, stdout=open(log, "w"), stderr=subprocess.STDOUT)
    inf, nan = math.inf, math.nan

    def answer(msg):
        bad = msg.sequence <= n_bad
        cmd = messages.ActuatorCommand(sequence=msg.sequence, state_sequence=msg.sequence,
                                       reaction_wheel_torque_n_m=nan if bad else 1.0e6,
                                       steer_torque_n_m=inf if bad else 1.0e9,
                                       drive_torque_n_m=-inf if bad else -1.0e9)
        cmd.header.stamp = msg.header.stamp
        probe.command_pub.publish(cmd)

    try:
        assert probe.spin_until(lambda: sim.poll() is not None, 60.0), "the simulator did not finish"
        probe.spin_until(lambda: False, 1.0)                # the recorder takes the last ones
    finally:
        probe.close()
        _stop_cleanly(sim, log)
        _stop_cleanly(recorder, rec_log)
    with open(tmp_path / "bad" / "bad_0.mcap", "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        bagged = [m for _, _, _, m in reader.iter_decoded_messages()]
    assert len(bagged) == n_bad + n_big
    assert all(math.isnan(m.reaction_wheel_torque_n_m) and m.steer_torque_n_m == inf
               and m.drive_torque_n_m == -inf for m in bagged[:n_bad])
    assert all(m.reaction_wheel_torque_n_m == 1.0e6 for m in bagged[n_bad:])
    s = json.loads(stats.read_text())
    assert s["lockstep_timeouts"] == 0 and s["states_published"] == n_bad + n_big
    assert s["implausible_commands"] == n_bad + n_big, s
    for field in ("reaction_wheel_n_m", "steer_n_m", "drive_n_m"):
        assert s[f"implausible_{field}"] == n_bad + n_big, s
    # physics: I_w d/dt(p + wheel speed) = tau (eq. 2): no torque ever reached the wheel
    assert max(abs(_wheel_spin_rad_s(m)) for m in probe.states) == 0.0
    assert "implausible (reaction_wheel_n_m = nan" in log.read_text()     # logged once a second


def _pendulum_states(n):
    """n VehicleState messages of a real pendulum plant at rest, one control period apart."""
    from rw_common import messages
    from rw_contract.signals import ActuatorTorques
    from rw_sim_node.plants import make_plant
    plant = make_plant("pendulum", "package://rw_sim_node/config/pendulum.yaml")
    out = []
    for k in range(1, n + 1):
        out.append(messages.vehicle_state(plant.sensors(), k))
        for _ in range(2):
            plant.step(0.5 / CONTROL_RATE_HZ, ActuatorTorques())
    return out


def test_controller_refuses_nonfinite_and_clamps_out_of_range_rider_demands(tmp_path, repo_root):
    """Lock-step: every state answered at once; bad rider demands and implausible states counted."""
    from rw_common import messages
    from rw_contract.signals import RiderDemand
    from rw_contract import faults
    states = _pendulum_states(20)
    phases = {range(1, 6): RiderDemand(),
              range(6, 11): RiderDemand(steer_angle_demand_rad=math.nan, speed_demand_m_s=math.inf,
                                        steer_torque_demand_n_m=-math.inf),
              range(11, 21): RiderDemand(steer_angle_demand_rad=10.0, speed_demand_m_s=-5.0,
                                         steer_torque_demand_n_m=1.0e6)}
    implausible = range(16, 19)
    probe = _Probe()
    log = tmp_path / "controller.log"
    # rider_period_s below the state period: state k waits for rider command k itself (deterministic)
    ctl = _controller(repo_root, log, "mode:=zero_ref", "clock_mode:=lockstep", "rider_timeout_s:=5.0",
                      f"rider_period_s:={0.5 / CONTROL_RATE_HZ}")
    answered = {}
    try:
        assert probe.matched_controller()
        for state in states:
            k = state.sequence
            demand = next(d for r, d in phases.items() if k in r)
            probe.rider_pub.publish(messages.rider_command(demand, messages.seconds(state.header.stamp)))
            if k in implausible:
                state.imu.orientation.x = math.nan if k == 16 else 0.5        # non-finite, then |q| != 1
            sent = time.time()
            probe.state_pub.publish(state)
            answered[k] = probe.status(lambda m, k=k: m.state_sequence == k, 4.0)
            assert answered[k] is not None, f"state {k} not answered"
            assert answered[k][0] - sent < 2.0, "answered without waiting for the rider timeout"
        # the status can reach the probe before the command published just ahead of it (another reader)
        probe.spin_until(lambda: len(probe.commands) >= len(states), 4.0)
    finally:
        probe.close()
        _stop_cleanly(ctl, log)
    assert [m.state_sequence for _, m in probe.commands] == list(range(1, 21))
    status = {k: m for k, (_, m) in answered.items()}
    assert all(status[k].faults & faults.NONFINITE_INPUT for k in range(6, 11))
    names = ("steer_angle_demand_rad", "speed_demand_m_s", "steer_torque_demand_n_m")
    assert f"non-finite {', '.join(names)}" in status[6].fault_text
    assert status[10].rejected_messages == 5
    for name in names:
        assert f"rider {name}" in status[11].fault_text and "clamped" in status[11].fault_text
    assert not status[11].faults & faults.NONFINITE_INPUT
    for k in implausible:
        assert status[k].mode == "safe" and status[k].faults & faults.IMPLAUSIBLE_STATE, status[k]
    assert status[16].faults & faults.NONFINITE_INPUT
    assert "quaternion" in status[17].fault_text
    assert status[19].mode == "zero_ref" and not status[19].faults & faults.IMPLAUSIBLE_STATE
    assert status[20].rejected_messages == 5 + len(implausible)


def test_controller_follows_a_restarted_plant_without_being_restarted(tmp_path, repo_root):
    """Lock-step: states 1..8, then the plant restarts (after a silence, states 1..8 again, stamps from 0).

    The second run is answered state by state like the first, out of safe mode, with the
    same torques (the controller started over); the log says the plant restarted. Each
    state goes out before its rider command, as in the graph (the rider follows the states).
    """
    from rw_common import messages
    from rw_contract.signals import RiderDemand
    states = _pendulum_states(8)
    silence_s = WatchdogLimits.from_config(load_yaml(WATCHDOG_CONFIG)).restart_silence_s
    probe = _Probe()
    log = tmp_path / "controller.log"
    ctl = _controller(repo_root, log, "mode:=zero_ref", "clock_mode:=lockstep", "rider_timeout_s:=5.0",
                      f"rider_period_s:={0.5 / CONTROL_RATE_HZ}")
    answers = []
    try:
        assert probe.matched_controller()
        for run in range(2):
            time.sleep(run * (silence_s + 0.1))       # a plant restarts after a silence (restart_silence_s)
            for state in states:
                k = state.sequence
                seen = len(probe.statuses)
                probe.state_pub.publish(state)         # the graph's order: state, then /clock -> rider
                probe.rider_pub.publish(messages.rider_command(RiderDemand(),
                                                               messages.seconds(state.header.stamp)))

                def answered(k=k, seen=seen):
                    return any(m.state_sequence == k for _, m in probe.statuses[seen:])
                assert probe.spin_until(answered, 4.0), f"run {run + 1}: state {k} not answered"
                answers.append(next(m for _, m in probe.statuses[seen:] if m.state_sequence == k))
    finally:
        probe.close()
        _stop_cleanly(ctl, log)
    assert [m.state_sequence for m in answers] == [s.sequence for s in states] * 2
    assert all(m.mode == "zero_ref" for m in answers), [m.mode for m in answers]
    first, second = answers[:len(states)], answers[len(states):]
    assert [m.reaction_wheel_torque_n_m for m in first] == [m.reaction_wheel_torque_n_m for m in second]
    assert "the plant restarted" in log.read_text() and "1 plant restarts" in log.read_text()


@pytest.mark.parametrize("clock_mode", ["lockstep", "realtime"])
def test_controller_answers_a_stale_rider_and_a_stale_state_with_a_frozen_clock(tmp_path, repo_root,
                                                                                 clock_mode):
    """use_sim_time with /clock frozen at 0: the steady-clock rider timeout and state watchdog still act.

    Lock-step, no rider at all: each state is answered after rider_timeout_s with FAULT_STALE_RIDER.
    Realtime: fresh states, then none: FAULT_STALE_STATE and mode safe within the deadline of the
    last state's publication, by the controller's send time of the status.
    """
    from rosgraph_msgs.msg import Clock

    from rw_common.node_support import default_parameters
    from rw_contract import faults
    deadline_s = WatchdogLimits.from_config(load_yaml(WATCHDOG_CONFIG)).deadline_s
    tick_s = 1.0 / default_parameters("package://rw_controller_node/config/controller_node.yaml",
                                      "controller_node")["control_rate_hz"]
    rider_timeout_s = 0.2
    states = _pendulum_states(30)
    probe = _Probe()
    log = tmp_path / "controller.log"
    ctl = _controller(repo_root, log, "mode:=zero_ref", f"clock_mode:={clock_mode}", "use_sim_time:=true",
                      f"rider_timeout_s:={rider_timeout_s}", "await_subscribers:=0")
    try:
        assert probe.matched_controller(sim_time=True)
        probe.clock_pub.publish(Clock())                   # t = 0, then never again
        if clock_mode == "lockstep":
            for state in states[:3]:
                sent = time.time()
                probe.state_pub.publish(state)
                got = probe.status(lambda m, k=state.sequence: m.state_sequence == k, rider_timeout_s + 2.0)
                assert got is not None, f"state {state.sequence} never answered"
                assert got[0] - sent >= rider_timeout_s
                assert got[1].faults & faults.STALE_RIDER
        else:
            # the deadline is judged against the host's own stall over the same time (the worst
            # lateness of a paced loop beside it), which delays the controller and this probe alike
            meter = host_stall.start_meter()
            try:
                if not host_stall.started(meter, 60.0):
                    pytest.skip("host stall not measurable: the meter did not start within 60 s")
                for state in states:
                    last = time.time()
                    probe.state_pub.publish(state)
                    probe.spin_until(lambda: False, 1.0 / CONTROL_RATE_HZ)
                got = probe.status(lambda m: m.faults & faults.STALE_STATE, 2.0)
            finally:
                host = host_stall.stop_meter(meter)
            assert got is not None, "no FAULT_STALE_STATE with /clock frozen"
            stall_s = host["jitter_max_ms"] * 1e-3
            # the last state reached the controller within a tick (10 ms more for its delivery on a
            # busy host, which a meter in another process need not see); the fault goes out a tick on
            assert got[0] - last <= deadline_s + 2 * tick_s + 0.01 + stall_s, \
                f"fault sent {1e3 * (got[0] - last):.1f} ms after the last state; host stall " \
                f"{1e3 * stall_s:.1f} ms"
            assert got[1].mode == "safe" and "stale state" in got[1].fault_text
    finally:
        probe.close()
        _stop_cleanly(ctl, log)


def test_controller_uses_the_rider_demand_in_force_not_a_later_one_already_there(tmp_path, repo_root):
    """Lock-step with the rider ahead (rider_node lead_s): state k gets the demand stamped t_k.

    States 1-10: the commands stamped t_k and t_k+1 are both there before state k. States
    11-20, even k: state k first (it waits: the newest command is t_k-1's), then t_k and t_k+1
    together; odd k: t_k's is already there. The demand is a direct steer torque of k / 100
    N m, which the command carries unchanged.
    """
    from rw_common import messages
    from rw_contract.signals import RiderDemand
    from rw_contract import faults
    states = _pendulum_states(20)
    probe = _Probe()
    log = tmp_path / "controller.log"
    ctl = _controller(repo_root, log, "mode:=zero_ref", "clock_mode:=lockstep", "rider_timeout_s:=5.0",
                      f"rider_period_s:={1.0 / CONTROL_RATE_HZ}")

    def rider(k):          # the command stamped t_k = (k - 1) / rate
        demand = RiderDemand(steer_torque_direct=True, steer_torque_demand_n_m=k / 100.0)
        probe.rider_pub.publish(messages.rider_command(demand, (k - 1) / CONTROL_RATE_HZ))

    def answered(k, timeout_s):
        return probe.status(lambda m: m.state_sequence == k, timeout_s)

    try:
        assert probe.matched_controller()
        rider(1)
        for state in states:
            k = state.sequence
            waits = k >= 12 and k % 2 == 0
            if k <= 10:
                rider(k + 1)
            probe.state_pub.publish(state)
            if waits:
                assert answered(k, 0.3) is None, f"state {k} answered before its rider command"
                rider(k)
                rider(k + 1)
            assert answered(k, 4.0) is not None, f"state {k} not answered"
    finally:
        probe.close()
        _stop_cleanly(ctl, log)
    assert [m.state_sequence for _, m in probe.commands] == list(range(1, 21))
    assert [m.steer_torque_n_m for _, m in probe.commands] == [k / 100.0 for k in range(1, 21)]
    assert not any(m.faults & faults.STALE_RIDER for _, m in probe.statuses)


@pytest.mark.parametrize("clock_source", ["state", "sim"])
@pytest.mark.parametrize("lead_periods", [1, 0])
def test_rider_publishes_lead_s_ahead_on_the_plant_clock(tmp_path, repo_root, lead_periods, clock_source):
    """A state stamped t (clock_source state) or /clock t (sim) -> the demand for t + lead_s stamped
    so; the first reading also covers t itself."""
    from rosgraph_msgs.msg import Clock
    from rw_interfaces.msg import RiderCommand

    from rw_common.node_support import qos
    from rw_contract.topics import RIDER
    from rw_rider_node.scenarios import load_scenario
    period_ns = round(1e9 / CONTROL_RATE_HZ)
    lead_ns = lead_periods * period_ns
    clocks_ns = [k * period_ns for k in range(1000, 1010)]          # 2.0 s on: the ramp is moving
    probe = _Probe()
    seen = []
    profile = qos(RIDER)
    profile.depth = 100           # a probe starved by a busy host keeps all 11 until it takes them
    sub = probe.node.create_subscription(RiderCommand, RIDER.name, seen.append, profile)
    log = tmp_path / "rider.log"
    rider = _node(repo_root, log, "rw_rider_node", "rider_node", "scenario:=paper_ramp_steer",
                  f"rate_hz:={CONTROL_RATE_HZ}", f"lead_s:={lead_ns / 1e9}", f"clock_source:={clock_source}")
    expected = ([clocks_ns[0]] if lead_ns else []) + [t + lead_ns for t in clocks_ns]
    readings = _pendulum_states(len(clocks_ns)) if clock_source == "state" else [Clock() for _ in clocks_ns]
    pub = probe.state_pub if clock_source == "state" else probe.clock_pub
    readers = 2 if clock_source == "state" else 1          # the probe reads its own states too
    try:
        assert probe.spin_until(lambda: sub.get_publisher_count() >= 1
                                and pub.get_subscription_count() >= readers, 30.0)
        for t_ns, msg in zip(clocks_ns, readings):
            t = msg.header.stamp if clock_source == "state" else msg.clock
            t.sec, t.nanosec = divmod(t_ns, 1_000_000_000)
            pub.publish(msg)
            probe.spin_until(lambda: False, 0.02)
        got = probe.spin_until(lambda: len(seen) >= len(expected), 10.0)
        stamps = [m.header.stamp.sec * 1_000_000_000 + m.header.stamp.nanosec for m in seen]
        assert got, f"{len(seen)} of {len(expected)} commands: stamps {stamps}, expected {expected}"
    finally:
        probe.close()
        _stop_cleanly(rider, log)
    assert stamps == expected
    scenario = load_scenario("paper_ramp_steer")
    steer = [m.steer_angle_demand_rad for m in seen]
    assert steer == pytest.approx([scenario.demand(t / 1e9).steer_angle_demand_rad for t in expected],
                                  rel=1e-12)
    assert len(set(steer)) == len(steer)                             # a different demand at each stamp


@pytest.mark.parametrize("clock_source", ["state", "sim"])
def test_rider_takes_clock_from_its_owner_and_a_restarted_plant_after_a_silence(tmp_path, repo_root,
                                                                                clock_source):
    """The plant clock (states' stamps, or /clock) has one owner, the first reading's publisher.
    Other publishers' readings are refused: one ahead within the window; one that began at a
    run's start, while the owner runs; one that began elsewhere, after a silence. The one that
    began at a run's start takes the clock over once the owner has been silent for
    clock_restart_silence_s, and the rider's grid restarts there."""
    from rosgraph_msgs.msg import Clock
    from rw_interfaces.msg import RiderCommand, VehicleState

    from rw_common.node_support import default_parameters, qos
    from rw_contract.topics import CLOCK, RIDER, STATE
    silence_s = default_parameters("package://rw_rider_node/config/rider_node.yaml",
                                   "rider_node")["clock_restart_silence_s"]
    period_ns = round(1e9 / CONTROL_RATE_HZ)
    on_state = clock_source == "state"
    msg_class, topic = (VehicleState, STATE) if on_state else (Clock, CLOCK)
    probe = _Probe()
    owner = probe.state_pub if on_state else probe.clock_pub
    forger, restarted = (probe.node.create_publisher(msg_class, topic.name, qos(topic)) for _ in range(2))
    state = _pendulum_states(1)[0]
    seen = []
    profile = qos(RIDER)
    profile.depth = 100
    sub = probe.node.create_subscription(RiderCommand, RIDER.name, seen.append, profile)
    log = tmp_path / "rider.log"
    rider = _node(repo_root, log, "rw_rider_node", "rider_node", "scenario:=paper_ramp_steer",
                  f"rate_hz:={CONTROL_RATE_HZ}", "lead_s:=0.0", f"clock_source:={clock_source}")

    def tick(pub, k, pause_s=0.02):
        msg = state if on_state else Clock()
        t = msg.header.stamp if on_state else msg.clock
        t.sec, t.nanosec = divmod(k * period_ns, 1_000_000_000)
        pub.publish(msg)
        probe.spin_until(lambda: False, pause_s)

    readers = 2 if on_state else 1          # the probe reads its own states too
    try:
        assert probe.spin_until(lambda: sub.get_publisher_count() >= 1 and min(
            p.get_subscription_count() for p in (owner, forger, restarted)) >= readers, 30.0)
        # each writer's readings arrive in order, different writers' need not: wait for the rider
        for k in range(1000, 1005):
            tick(owner, k)
        assert probe.spin_until(lambda: len(seen) >= 5, 10.0)
        tick(forger, 1010)                            # ahead, within clock_window_s: refused
        tick(restarted, 0, silence_s + 0.1)           # a run's start while the owner runs: refused
        tick(forger, 0)                               # after the silence, but it began elsewhere: refused
        tick(restarted, 1)                            # began at a start, the owner silent: takes over
        tick(restarted, 2)
        assert probe.spin_until(lambda: len(seen) >= 7, 10.0)
        tick(owner, 1005)                             # the old owner, now refused
        got = not probe.spin_until(lambda: len(seen) > 7, 0.5)
    finally:
        probe.close()
        _stop_cleanly(rider, log)
    stamps = [(m.header.stamp.sec * 1_000_000_000 + m.header.stamp.nanosec) // period_ns for m in seen]
    assert got and stamps == [1000, 1001, 1002, 1003, 1004, 1, 2], stamps
    out = log.read_text()
    noun = "states" if on_state else "clock readings"
    assert out.count(f"refused {noun} from") == 3 and f"hand-over: owner of {topic.name}" in out, out[-3000:]
    assert f"0 {topic.name} readings refused, 4 of other publishers" in out, out[-3000:]


@pytest.mark.parametrize("clock_mode", ["lockstep", "realtime"])
def test_controller_names_clock_mode_when_a_realtime_plant_offers_its_state_best_effort(
        tmp_path, repo_root, clock_mode):
    """A best-effort /vehicle/state (a realtime plant) matches a realtime controller only; a
    lock-step one says which parameter to set instead of waiting in silence."""
    from rw_interfaces.msg import VehicleState

    from rw_common.node_support import qos
    from rw_contract.topics import STATE
    probe = _Probe()
    realtime_state = probe.node.create_publisher(VehicleState, STATE.name, qos(STATE, realtime=True))
    log = tmp_path / "controller.log"
    controller = _controller(repo_root, log, f"clock_mode:={clock_mode}")
    hint = f"clock_mode is '{clock_mode}': a realtime plant"
    try:
        if clock_mode == "lockstep":
            assert probe.spin_until(lambda: hint in log.read_text(), 30.0), log.read_text()[-3000:]
            assert realtime_state.get_subscription_count() == 0
        else:
            assert probe.spin_until(lambda: realtime_state.get_subscription_count() >= 1, 30.0)
    finally:
        probe.close()
        _stop_cleanly(controller, log)
    assert (hint in log.read_text()) == (clock_mode == "lockstep")
