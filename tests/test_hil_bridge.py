"""HIL bridge and emulated device under bad input and injected faults.

In-process device tests use the real pendulum plant and real UDP sockets on loopback; the
bridge tests run the bridge node with the device in its own network namespace
(rw_studies/scripts/hil_netns.sh); the closed-loop tests run the controller node unchanged against them
(rw_studies.hil_run). Physics references: with zero wheel torque the wheel's absolute spin
p + wheel speed stays constant (eq. 2); under the 0.8 g ramp the pendulum settles at
x1 = -atan(0.8) (paper section 2.2).
"""

import dataclasses
import json
import math
import os
import pathlib
import signal
import subprocess
import sys
import struct
import time

import pytest
import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from rclpy.executors import SingleThreadedExecutor
from rw_interfaces.msg import ActuatorCommand, VehicleState

from helpers import host_stall
from plant_contract import REPO, PlantUnderTest
from rw_common import messages
from rw_common.config import ConfigError
from rw_contract.topics import COMMAND, STATE
from rw_common.node_support import publisher_qos, qos
from rw_contract.signals import ActuatorTorques
from rw_contract import link_frames
from rw_common.command_guard import FIELDS, TorqueLimits
from rw_sim_node.device_emulator import DeviceEmulator, build
from rw_common.config import load_with_overrides
from rw_sim_node.device_emulator import DEFAULT_CONFIG
from rw_studies.hil_run import HilRun, run_hil
from rw_common.udp_link import UdpEndpoint
from rw_sim_node.plants import make_plant
from rw_common.config import resolve_path

LIMITS = TorqueLimits(500.0, 100.0, 2000.0)
BAD_VALUES = (math.nan, math.inf, -math.inf)


def _device(tmp_path, timeout_s=0.02):
    from plant_contract import contract_plant_config
    plant = make_plant("pendulum", str(contract_plant_config("pendulum", tmp_path)))
    link = UdpEndpoint(("127.0.0.1", 0))
    me = UdpEndpoint(("127.0.0.1", 0), peer=link.address)
    link.peer = me.address
    return DeviceEmulator(plant, link, LIMITS, timeout_s, substeps=2), me


def _settle(dev, me, seconds=0.01):
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        if dev.link.wait_readable(0.001):
            dev.take_commands(time.monotonic())


def test_device_faults_on_every_bad_field_and_counts_bad_frames(tmp_path):
    dev, me = _device(tmp_path)
    seq = 0
    for field in FIELDS:
        for value in (*BAD_VALUES, 1e9, -1e9):
            seq += 1
            me.send(link_frames.encode_command(seq, 0.0, 0, ActuatorTorques(**{field: value})))
            _settle(dev, me, 0.002)
            assert dev.hold.torques(time.monotonic()) == ActuatorTorques()   # safe: zero on every axis
    good = link_frames.encode_command(seq + 1, 0.0, 0, ActuatorTorques())
    for bad in (b"", b"junk", b"XXXX" + good[4:], good[:-1] + bytes([good[-1] ^ 0xFF]),
                good[:4] + b"\x07" + good[5:], link_frames.encode_sensor(1, dev.plant.sensors())):
        me.send(bad)
    me.send(link_frames.encode_command(3, 0.0, 0, ActuatorTorques()))       # older than the last one
    _settle(dev, me, 0.02)
    r = dev.report()
    for field in FIELDS:
        assert r["gate"][f"implausible_{field}"] == 5
    assert r["gate"]["refused_sequence_old"] == 1 and dev.commands_accepted == 0
    assert r["rejected"] == {"short": 2, "magic": 1, "crc": 1, "version": 1, "direction": 1}
    dev.link.close(), me.close()


def test_unsigned_datagrams_from_the_bridge_address_do_not_spend_its_rate_budget(tmp_path):
    """A flood of unsigned frames from the bridge's own address and port (a spoofer's) beside its signed ones.

    The rate budget is charged only for frames that pass their checks: every signed command is
    taken, every unsigned one refused as such, and the refusal logged once.
    """
    from rw_contract.link_auth import LINK_ID_BRIDGE, Signer, Verifier
    from rw_sim_node.device_emulator import DEFAULT_GATE
    key = bytes(range(32))
    plant = make_plant("pendulum", None)
    link = UdpEndpoint(("127.0.0.1", 0))
    me = UdpEndpoint(("127.0.0.1", 0), peer=link.address)
    link.peer = me.address
    dev = DeviceEmulator(plant, link, LIMITS, 0.05, security=(None, Verifier(key, LINK_ID_BRIDGE)))
    signer = Signer(key, LINK_ID_BRIDGE)
    flood = round(2 * DEFAULT_GATE.burst)                  # unsigned frames between two signed ones
    signed = 20
    for seq in range(1, signed + 1):
        for k in range(flood):
            me.send(link_frames.encode_command(10**6 + k, 0.0, 0, ActuatorTorques(reaction_wheel_n_m=99.0)))
        me.send(link_frames.encode_command(seq, 0.0, 0, ActuatorTorques(reaction_wheel_n_m=1.0), signer))
        _settle(dev, me, 0.005)
    _settle(dev, me, 0.05)
    r = dev.report()
    received = r["rejected"].get("unsigned", 0)
    assert dev.commands_accepted == signed, (r["rejected"], r["gate"], dev.log[:5])
    assert received > signed * DEFAULT_GATE.burst, r       # far beyond a burst: the budget was not charged
    assert r["gate"].get("refused_rate", 0) == 0, r
    assert sum("frame refused (unsigned)" in line for line in dev.log) == 1, dev.log
    dev.link.close(), me.close()


def test_device_holds_zero_torque_when_commands_stop(tmp_path):
    dev, me = _device(tmp_path, timeout_s=0.02)
    period = 0.002
    spins = []
    seq = 0
    t = time.monotonic()
    for k in range(150):                      # 0.3 s of plant time, commands for the first 0.1 s
        if k < 50:
            seq += 1
            me.send(link_frames.encode_command(seq, 0.0, 0, ActuatorTorques(reaction_wheel_n_m=40.0)))
        while time.monotonic() < t + period:
            pass
        t += period
        dev.tick(period, time.monotonic())
        s = dev.plant.sensors()
        spins.append(s.angular_velocity_rad_s[0] + s.joint_velocities[0])
    i_w = dev.plant.model.wheel_inertia_kg_m2
    pushed = (spins[40] - spins[10]) / (30 * period)
    assert pushed == pytest.approx(40.0 / i_w, rel=0.1)           # eq. (2): I_w d(spin)/dt = tau
    assert abs(spins[-1] - spins[100]) < 1e-6 * abs(spins[100])   # stale: zero torque, spin constant
    assert dev.hold.stale_events == 1
    dev.link.close(), me.close()


def test_device_config_refusals():
    with pytest.raises(ConfigError, match="plant"):
        build(load_with_overrides(DEFAULT_CONFIG, ["plant=bicycle"]))
    with pytest.raises(ConfigError, match="physics_rate_hz"):
        build(load_with_overrides(DEFAULT_CONFIG, ["physics_rate_hz=750"]))
    with pytest.raises(ConfigError, match="command_timeout_s"):
        build(load_with_overrides(DEFAULT_CONFIG, ["command_timeout_s=-1"]))
    with pytest.raises(ConfigError, match="unknown"):
        build(load_with_overrides(DEFAULT_CONFIG, ["torque_limits.camber_n_m=1"]))
    with pytest.raises(ConfigError, match="device_host = 'no-such-device.invalid' is not an IPv4 address"):
        build(load_with_overrides(DEFAULT_CONFIG, ["device_host=no-such-device.invalid"]))


@pytest.fixture(scope="module")
def ros_probe():
    ctx = rclpy.Context()
    rclpy.init(context=ctx)
    node = rclpy.create_node("hil_bridge_probe", context=ctx)
    executor = SingleThreadedExecutor(context=ctx)
    executor.add_node(node)
    yield node, executor
    executor.shutdown()
    node.destroy_node()
    rclpy.shutdown(context=ctx)


def _spin_for(executor, seconds):
    end = time.monotonic() + seconds
    while (left := end - time.monotonic()) > 0:
        executor.spin_once(timeout_sec=left)


def _spin_until(executor, cond, timeout_s):
    end = time.monotonic() + timeout_s
    while time.monotonic() < end and not cond():
        executor.spin_once(timeout_sec=0.02)
    return cond()


def test_bridge_bad_commands_and_bad_frames_are_counted_not_fatal(ros_probe, tmp_path):
    node, executor = ros_probe
    states, diags = [], []
    node.create_subscription(VehicleState, STATE.name, states.append, qos(STATE, realtime=True))
    node.create_subscription(DiagnosticArray, "/diagnostics", diags.append, 10)
    pub = node.create_publisher(ActuatorCommand, COMMAND.name, publisher_qos(COMMAND))
    # plausibility is judged here, not the answers' age: a stalled host must not make them stale
    put = PlantUnderTest("bridge_bad_input", "pendulum", "bridge", True, 500.0, ("command_timeout_s:=5.0",))
    put.start(tmp_path)
    try:
        assert _spin_until(executor, lambda: len(states) > 20, 30.0), "bridge publishes states"
        seq = 0
        bad = [{f: v} for f in FIELDS for v in (*BAD_VALUES, 1e9)]
        for fields in bad:
            seq += 1
            pub.publish(messages.actuator_command(ActuatorTorques(**fields), seq, states[-1].sequence, 0.0))
            _spin_for(executor, 0.02)         # paced: a starved bridge must not lose them from the queue
        pub.publish(messages.actuator_command(ActuatorTorques(), 1, states[-1].sequence, 0.0))  # number again
        sock = UdpEndpoint(("0.0.0.0", 0), peer=("10.213.0.1", 47101))      # not the device's address
        good = link_frames.encode_sensor(1, make_plant("pendulum", "package://rw_sim_node/config/pendulum.yaml").sensors())
        wrong_version = struct.pack("<4sB", b"RWHL", 9) + good[5:]
        upright = make_plant("pendulum", "package://rw_sim_node/config/pendulum.yaml").sensors()
        nan_state = link_frames.encode_sensor(10 ** 9,
                                              dataclasses.replace(upright, forward_speed_m_s=math.nan))
        for junk in (b"x" * 10, b"XXXX" + good[4:], good[:-1] + b"\0", wrong_version, nan_state):
            sock.send(junk)
        sock.close()
        n_before = len(states)
        diags.clear()
        assert _spin_until(executor, lambda: len(diags) >= 2, 5.0)
        values = {kv.key: kv.value for kv in diags[-1].status[0].values}
        assert len(states) > n_before + 100, "still publishing after the bad input"
    finally:
        put.stop()
    assert int(values["implausible_commands"]) == len(bad)       # each a fault: zero torque forwarded
    for field in FIELDS:
        assert int(values[f"implausible_{field}"]) == 4
    assert int(values["refused_sequence_old"]) == 1
    assert int(values["refused_address"]) == 5                  # frames from a stranger: dropped unread
    assert all(math.isfinite(s.forward_speed_m_s) for s in states)
    device = json.loads((tmp_path / "device_report.json").read_text().strip().splitlines()[-1])
    assert device["signed"] and device["rejected_total"] == 0, "the bridge sent only valid, signed frames"
    assert not any(v for k, v in device["gate"].items() if k.startswith("implausible")), device["gate"]


def _pids_in_group(pgid: int, needle: bytes) -> list[int]:
    """PIDs of process group ``pgid`` whose command line (NUL between arguments) holds ``needle``."""
    pids = []
    for entry in os.listdir("/proc"):
        try:
            if entry.isdigit() and os.getpgid(int(entry)) == pgid and \
                    needle in pathlib.Path(f"/proc/{entry}/cmdline").read_bytes():
                pids.append(int(entry))
        except (OSError, ProcessLookupError):
            pass
    return pids


@pytest.mark.parametrize("how", ["bridge_stopped", "controller_behind"])
def test_no_command_answering_an_old_state_reaches_the_device(ros_probe, tmp_path, how):
    """The owner sends 100 commands answering a state older than ``command_timeout_s``.

    ``bridge_stopped``: they queue while the bridge is stopped (SIGSTOP, then SIGCONT), and the
    keep-all reader hands it all of them at once (the bridge finds the device silent meanwhile
    and holds them at zero); ``controller_behind``: the bridge runs on and they arrive late (it
    refuses them by the age of the state they answer). Either way none may reach the device: the
    first command it forwards is one sent afterwards, answering a fresh state.
    """
    from plant_contract import command_timeout_s
    from rw_hw_bridge.bridge_node import FORWARDED_LOG
    node, executor = ros_probe
    states = []
    node.create_subscription(VehicleState, STATE.name, states.append, qos(STATE, realtime=True))
    pub = node.create_publisher(ActuatorCommand, COMMAND.name, publisher_qos(COMMAND))
    put = PlantUnderTest(f"bridge_{how}", "pendulum", "bridge", True, 500.0)
    put.start(tmp_path)
    log = tmp_path / f"bridge_{how}.log"
    backlog, age_s = 100, 4 * command_timeout_s()
    try:
        assert _spin_until(executor, lambda: len(states) > 20, 30.0), "bridge publishes states"
        answered = states[-1].sequence
        if how == "bridge_stopped":
            bridge = _pids_in_group(put.procs[0].pid, b"-m\0rw_hw_bridge.bridge_node\0")
            assert len(bridge) == 1, bridge
            os.kill(bridge[0], signal.SIGSTOP)
        else:
            _spin_for(executor, age_s)              # the bridge publishes newer states meanwhile
        push = ActuatorTorques(reaction_wheel_n_m=1.0)
        try:
            for seq in range(1, backlog + 1):
                pub.publish(messages.actuator_command(push, seq, answered, 0.0))
            if how == "bridge_stopped":
                time.sleep(age_s)
        finally:
            if how == "bridge_stopped":
                os.kill(bridge[0], signal.SIGCONT)
        seq = backlog
        end = time.monotonic() + 30.0          # fresh answers until one is forwarded (a busy host delays it)
        while FORWARDED_LOG not in log.read_text() and time.monotonic() < end:
            n = len(states)
            _spin_until(executor, lambda: len(states) > n, 1.0)  # noqa: B023 (called in this iteration)
            seq += 1
            pub.publish(messages.actuator_command(ActuatorTorques(), seq, states[-1].sequence, 0.0))
            _spin_for(executor, 0.05)
    finally:
        put.stop()
    text = log.read_text()
    forwarded = [line for line in text.splitlines() if FORWARDED_LOG in line]
    assert forwarded, f"no command forwarded after the backlog; log:\n{text[-3000:]}"
    first = int(forwarded[0].rsplit("(command ", 1)[1].rstrip(")"))
    assert first > backlog, f"command {first} of the backlog reached the device"
    if how == "controller_behind":
        assert f"command 1 refused: answers state {answered} published" in text, "refused, cause logged"


def test_a_late_first_answer_arms_a_device_frozen_until_armed(ros_probe, tmp_path):
    """A device frozen until its first command (``start_on_first_command``) has not left its state.

    The first answer comes 4 x ``command_timeout_s`` of wall time after the state it answers;
    the device's time has stood still meanwhile, so the bridge forwards it and the device arms.
    Judged by the wall clock it was refused, and the loop never closed: a controller that
    cannot answer a frozen plant's states in time (they do not advance) answers the first one.
    """
    from plant_contract import command_timeout_s
    from rw_hw_bridge.bridge_node import FORWARDED_LOG
    node, executor = ros_probe
    states = []
    node.create_subscription(VehicleState, STATE.name, states.append, qos(STATE, realtime=True))
    pub = node.create_publisher(ActuatorCommand, COMMAND.name, publisher_qos(COMMAND))
    put = PlantUnderTest("bridge_frozen", "pendulum", "bridge", True, 500.0,
                         device=("start_on_first_command=true",))
    put.start(tmp_path)
    log = tmp_path / "bridge_frozen.log"

    def stamp_s(state) -> float:
        return state.header.stamp.sec + 1e-9 * state.header.stamp.nanosec
    try:
        assert _spin_until(executor, lambda: len(states) > 20, 30.0), "bridge publishes states"
        first = states[0]
        _spin_for(executor, 4 * command_timeout_s())
        assert stamp_s(states[-1]) == stamp_s(first), "frozen: the device's time stands still"
        pub.publish(messages.actuator_command(ActuatorTorques(), 1, first.sequence, 0.0))
        assert _spin_until(executor, lambda: FORWARDED_LOG in log.read_text(), 10.0), log.read_text()[-2000:]
        assert _spin_until(executor, lambda: stamp_s(states[-1]) > stamp_s(first), 10.0), "armed: time runs"
    finally:
        put.stop()


def test_of_a_queued_burst_only_the_newest_command_reaches_the_device(ros_probe, tmp_path):
    """While the bridge is stopped, the owner sends 20 commands answering the newest state.

    After SIGCONT the reader hands them over in one take or a few: of each take only the newest
    is forwarded, the others are counted as superseded (the long timeouts keep them neither
    stale nor answers to a silent device, so each is admitted).
    """
    node, executor = ros_probe
    states, diags = [], []
    node.create_subscription(VehicleState, STATE.name, states.append, qos(STATE, realtime=True))
    node.create_subscription(DiagnosticArray, "/diagnostics", diags.append, 10)
    pub = node.create_publisher(ActuatorCommand, COMMAND.name, publisher_qos(COMMAND))
    put = PlantUnderTest("bridge_burst", "pendulum", "bridge", True, 500.0,
                         ("command_timeout_s:=5.0", "sensor_timeout_s:=5.0", "diagnostics_period_s:=0.2"))
    put.start(tmp_path)
    burst = 20
    try:
        assert _spin_until(executor, lambda: len(states) > 20, 30.0), "bridge publishes states"
        bridge = _pids_in_group(put.procs[0].pid, b"-m\0rw_hw_bridge.bridge_node\0")
        assert len(bridge) == 1, bridge
        os.kill(bridge[0], signal.SIGSTOP)
        try:
            for seq in range(1, burst + 1):
                pub.publish(messages.actuator_command(ActuatorTorques(reaction_wheel_n_m=0.01 * seq), seq,
                                                      states[-1].sequence, 0.0))
            time.sleep(0.2)
        finally:
            os.kill(bridge[0], signal.SIGCONT)
        diags.clear()

        def counted() -> dict:
            values = {kv.key: kv.value for kv in diags[-1].status[0].values} if diags else {}
            done = int(values.get("commands_forwarded", 0)) + int(values.get("commands_superseded", 0))
            return values if done >= burst else {}
        assert _spin_until(executor, counted, 10.0), f"the burst is not accounted for: {diags[-1:]}"
        values = counted()
    finally:
        put.stop()
    forwarded, superseded = int(values["commands_forwarded"]), int(values["commands_superseded"])
    assert forwarded + superseded == burst and superseded >= 1, values
    assert not {k: v for k, v in values.items() if k.startswith("refused_") and int(v)}, values


def test_bridge_refuses_bad_parameters(tmp_path):
    out = subprocess.run([sys.executable, "-m", "rw_hw_bridge.bridge_node", "--ros-args",
                          "-p", "command_timeout_s:=-1.0", "-p", "bogus:=1"],
                         cwd=REPO, capture_output=True, text=True, timeout=30)
    assert out.returncode == 2
    assert "command_timeout_s" in out.stderr and "bogus" in out.stderr
    out = subprocess.run([sys.executable, "-m", "rw_hw_bridge.bridge_node", "--ros-args",
                          "-p", "device_host:=no-such-device.invalid"],
                         cwd=REPO, capture_output=True, text=True, timeout=30)
    assert out.returncode == 2 and "Traceback" not in out.stderr, out.stderr
    assert "device_host = 'no-such-device.invalid' is not an IPv4 address" in out.stderr


def test_a_device_named_by_host_name_is_resolved_once():
    """'localhost' (a name, as a bench names its device) is its IPv4 address; an address stays itself."""
    from rw_common.udp_link import ipv4_address
    assert ipv4_address("localhost", "device_host") == "127.0.0.1"
    assert ipv4_address("10.213.0.2", "device_host") == "10.213.0.2"


def _expected_roll():
    return -math.atan(0.8)


def _host_overloaded(result) -> bool:
    """Evidence the host failed, not the loop: device overruns or a controller gap beyond the timeout."""
    from plant_contract import command_timeout_s
    dev, bridge = result["device"] or {}, result["bridge"] or {}
    gap_ms = bridge.get("controller_latency_max_ms", 0.0)
    return dev.get("overruns", 0) > 0 or gap_ms > 1e3 * command_timeout_s()


def test_drop_ten_percent_of_commands_is_reported_and_stays_stable(tmp_path):
    cfg = HilRun(duration_s=4.0, drop_fraction=0.1, seed=7)
    for attempt in range(2):              # one rerun, only when the host demonstrably stalled the loop
        result = run_hil(cfg, tmp_path / f"attempt{attempt}")
        dev = result["device"] or {}
        if dev.get("max_abs_roll_rad", math.inf) < 0.75 or not _host_overloaded(result):
            break
    dev, bridge = result["device"], result["bridge"]
    assert dev is not None and bridge is not None, "no reports; logs in " + str(tmp_path)
    offered = bridge["link_sent"] + bridge["link_dropped_injected"]
    n, p = offered, 0.1
    assert abs(bridge["link_dropped_injected"] - n * p) < 4 * math.sqrt(n * p * (1 - p))
    assert dev["plant_time_s"] >= cfg.duration_s - 1e-6
    assert dev["max_abs_roll_rad"] < 0.75
    assert dev["final_roll_rad"] == pytest.approx(_expected_roll(), abs=0.02)


def test_killed_device_leaves_the_bridge_safe_and_reporting(tmp_path):
    """The device killed 1 s after the bridge forwarded the controller's first command; the run
    ends once the bridge held a command at zero (events, not fixed times: load cannot race them)."""
    # realtime trigger: the controller keeps commanding on its own timer after the device dies
    result = run_hil(HilRun(duration_s=30.0, timeout_s=60.0), tmp_path, kill_device_after_s=1.0)
    bridge = result["bridge"]
    assert (tmp_path / "device_killed_at").exists(), "the loop closed and the device was killed"
    assert result["device"] is None, "SIGKILL: the device wrote no final report"
    assert bridge is not None, "the bridge survived the device and wrote its report"
    assert bridge["commands_forwarded"] > 0 and bridge["states_published"] > 0
    assert bridge["device_silent_events"] >= 1
    # the controller keeps answering the last state on its timer; the bridge sends zero instead
    assert bridge["commands_held_device_silent"] > 0


def test_killed_plant_puts_the_controller_safe_within_one_deadline(ros_probe, tmp_path):
    """Kill the simulator mid-run: /controller/status reports FAULT_STALE_STATE within a deadline.

    Timed by the controller's own send times (DDS source timestamps) against the kill, not by
    this probe's receive times, which a busy host delays. The host's own stall over the same
    time is allowed on top: the worst lateness of a paced loop (rw_studies.timing_floor) on the
    default scheduler, as this probe and the DDS traffic to it run, which the controller's
    reliable writes wait for. The stack is judged against its host: strict on a quiet one.
    """
    from rw_common.config import load_yaml
    from rw_contract.topics import STATUS
    from rw_contract import faults
    from rw_controller_node.watchdog import WatchdogLimits
    from rw_interfaces.msg import ControllerStatus
    from rw_common.node_support import default_parameters
    limits = WatchdogLimits.from_config(load_yaml(resolve_path("package://rw_controller_node/config/state_watchdog.yaml")))
    params = default_parameters("package://rw_controller_node/config/controller_node.yaml", "controller_node")
    period_s = 1.0 / params["control_rate_hz"]
    node, executor = ros_probe
    statuses = []            # (controller's send time, s since the epoch; status)
    node.create_subscription(ControllerStatus, STATUS.name,
                             lambda m, info: statuses.append((info["source_timestamp"] * 1e-9, m)),
                             qos(STATUS))
    meter = host_stall.start_meter()                # starts up beside the graph
    sim = PlantUnderTest("sim_for_kill", "pendulum", "sim", True, 500.0)
    sim.start(tmp_path, clock_mode="realtime")
    ctl = subprocess.Popen([sys.executable, "-m", "rw_controller_node.controller_node", "--ros-args",
                            "--params-file", str(resolve_path("package://rw_controller_node/config/controller_node.yaml")),
                            "-p", "use_sim_time:=false", "-p", "clock_mode:=realtime",
                            "-p", "mode:=zero_ref"],
                           cwd=REPO, stdout=open(tmp_path / "controller.log", "w"), stderr=subprocess.STDOUT,
                           start_new_session=True)
    try:
        assert _spin_until(executor, lambda: len(statuses) > 200, 120.0), "controller runs against the sim"
        if not host_stall.started(meter, 60.0):
            pytest.skip("host stall not measurable: the meter did not start within 60 s")
        killed = time.time()
        os.killpg(sim.procs[0].pid, signal.SIGKILL)
        _spin_until(executor, lambda: any(t > killed + 3 * limits.deadline_s for t, _ in statuses), 10.0)
    finally:
        host = host_stall.stop_meter(meter)
        sim.stop()
        os.killpg(ctl.pid, signal.SIGINT)
        ctl.wait(timeout=10)
    after = [(t - killed, m) for t, m in statuses if t > killed]
    safe = [dt for dt, m in after if m.faults & faults.STALE_STATE]
    assert safe, "no status with FAULT_STALE_STATE after the plant died"
    assert host["started_unix_s"] <= killed, "the meter's loop spans the kill"
    stall_s = host["jitter_max_ms"] * 1e-3
    print(f"FAULT_STALE_STATE {1e3 * safe[0]:.1f} ms after the kill; host stall {1e3 * stall_s:.1f} ms")
    # the last state left at most one control period before the kill; two periods of latency
    assert safe[0] <= limits.deadline_s + 2 * period_s + stall_s, \
        f"safe after {1e3 * safe[0]:.1f} ms; host stall {1e3 * stall_s:.1f} ms"


def test_delayed_plant_applies_torque_exactly_one_delay_later(tmp_path):
    from plant_contract import contract_plant_config
    from rw_studies.delay_line import DelayedPlant
    delay, dt, tau = 0.05, 0.001, 30.0
    config = str(contract_plant_config("pendulum", tmp_path))
    plant = DelayedPlant(make_plant("pendulum", config), delay, LIMITS)
    i_w = plant.model.wheel_inertia_kg_m2

    def spin():
        s = plant.sensors()
        return s.angular_velocity_rad_s[0] + s.joint_velocities[0]

    trace = []
    for _ in range(100):
        trace.append((plant.time_s, spin()))
        plant.step(dt, ActuatorTorques(reaction_wheel_n_m=tau))
    before = [w for t, w in trace if t < delay - 0.5 * dt]
    after = [(t, w) for t, w in trace if t > delay + 1.5 * dt]
    assert max(abs(w) for w in before) == 0.0                    # nothing arrived yet: zero torque
    (t1, w1), (t2, w2) = after[0], after[-1]
    assert (w2 - w1) / (t2 - t1) == pytest.approx(tau / i_w, rel=1e-6)   # eq. (2), then exactly tau
    faulted = DelayedPlant(make_plant("pendulum", config), 0.0, LIMITS)
    faulted.step(dt, ActuatorTorques(reaction_wheel_n_m=1e6))      # implausible, as on the device: no torque
    s = faulted.sensors()
    assert s.angular_velocity_rad_s[0] + s.joint_velocities[0] == 0.0


def _namespaces_of(pid: int) -> list[str]:
    out = subprocess.run(["ip", "netns", "list"], capture_output=True, text=True).stdout
    return [line.split()[0] for line in out.splitlines() if line.startswith(f"rwhil{pid}_")]


def test_hil_netns_cleans_up_on_device_failure_and_on_sigterm(tmp_path):
    script = str(resolve_path("package://rw_studies/scripts/hil_netns.sh"))
    bad = subprocess.Popen([script, "plant=bicycle", "--", "sleep", "20"], cwd=REPO,
                           stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    _, err = bad.communicate(timeout=30)
    assert bad.returncode == 2 and "bicycle" in err and "stopping the command" in err
    assert _namespaces_of(bad.pid) == []
    log = tmp_path / "hil_netns.log"
    with open(log, "w") as err_file:
        run = subprocess.Popen([script, "--", "sleep", "20"], cwd=REPO, stdout=subprocess.DEVNULL,
                               stderr=err_file)
    end = time.monotonic() + 10.0
    while not _namespaces_of(run.pid) and time.monotonic() < end:
        time.sleep(0.05)
    assert len(_namespaces_of(run.pid)) == 1, "the device namespace exists while running"
    run.terminate()
    try:
        code = run.wait(timeout=20)
    except subprocess.TimeoutExpired:       # once in a quiet run: say what was still running
        alive = subprocess.run(["ps", "-eo", "pid,ppid,etimes,stat,cmd"], capture_output=True,
                               text=True).stdout
        run.kill()
        pytest.fail(f"hil_netns.sh still running 20 s after SIGTERM; its stderr:\n{log.read_text()}\n{alive}")
    assert code == 143
    assert _namespaces_of(run.pid) == []
    links = subprocess.run(["ip", "-o", "link"], capture_output=True, text=True).stdout
    assert f"rwh{run.pid}_" not in links


def test_forged_frames_neither_blind_the_bridge_nor_move_the_device(ros_probe, tmp_path):
    """The campaign's HIL attacks, against the signed link of a running bridge and device.

    A sensor frame numbered 2^64-1 (once blinded the bridge until the device restarted), one
    numbered 1 (injected a state and rewound /clock) and a command frame numbered 2^64-1 with
    500 N m (applied for 50 ms), each from a stranger's port and spoofed from the peer's own
    address and port: the first are dropped by address, the spoofed ones by signature. States
    keep coming at the device's rate, their stamps never go back, no torque reaches the plant.
    """
    sys.path.insert(0, str(REPO / "tests"))
    from helpers.udp_forger import send, spoof
    node, executor = ros_probe
    states, diags = [], []
    node.create_subscription(VehicleState, STATE.name, states.append, qos(STATE, realtime=True))
    node.create_subscription(DiagnosticArray, "/diagnostics", diags.append, 10)
    put = PlantUnderTest("bridge_forged", "pendulum", "bridge", True, 500.0)
    put.start(tmp_path)
    bridge, device = ("10.213.0.1", 47101), ("10.213.0.2", 47100)
    plant = make_plant("pendulum", "package://rw_sim_node/config/pendulum.yaml")
    tipped = dataclasses.replace(plant.sensors(), orientation_xyzw=(0.5, 0.0, 0.0, math.sqrt(0.75)))
    forged = [(link_frames.encode_sensor(2 ** 64 - 1, tipped), bridge, device),
              (link_frames.encode_sensor(1, tipped), bridge, device),
              (link_frames.encode_command(2 ** 64 - 1, 0.0, 0, ActuatorTorques(reaction_wheel_n_m=500.0)),
               device, bridge)]
    try:
        assert _spin_until(executor, lambda: len(states) > 20, 30.0), "bridge publishes states"
        before = len(states)
        for frame, to, posing_as in forged:
            send(to, frame)                   # a stranger
            spoof(posing_as, to, frame)       # the peer's own address and port, without the key
        # not blinded: the device's states keep coming, their stamps 0.5 s past the forgeries (how
        # many of them a busy probe takes from its best-effort queue, and how soon, is the host's)
        sent = messages.seconds(states[before - 1].header.stamp)
        _spin_until(executor, lambda: len(states) > before + 10
                    and messages.seconds(states[-1].header.stamp) - sent >= 0.5, 30.0)
        after = len(states)
        diags.clear()
        assert _spin_until(executor, lambda: len(diags) >= 1, 5.0)
        values = {kv.key: kv.value for kv in diags[-1].status[0].values}
    finally:
        put.stop()
    stamps = [messages.seconds(s.header.stamp) for s in states]
    assert after - before > 10 and stamps[after - 1] - stamps[before - 1] >= 0.5, \
        "the bridge went on publishing the device's states"
    assert all(b > a for a, b in zip(stamps, stamps[1:])), "/clock and the state stamps never went back"
    assert all(abs(s.imu.orientation.x) < 0.1 for s in states), "no forged (tipped) state was published"
    assert int(values["refused_address"]) == 2 and int(values["rejected_frames_unsigned"]) == 2, values
    report = json.loads((tmp_path / "device_report.json").read_text().strip().splitlines()[-1])
    assert report["refused_address"] == 1 and report["rejected"].get("unsigned") == 1, report
    assert report["max_abs_torque_n_m"] == 0.0 and report["commands_accepted"] == 0
