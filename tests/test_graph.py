"""The four-node graph end to end: separate processes, real DDS, a bag that rosbags can read."""

import dataclasses
import json
import pathlib
import os
import re
import shutil
import signal
import subprocess
import sys
import time
from dataclasses import dataclass

import numpy as np
import pytest
import yaml
from rosbags.rosbag2 import Reader

from rw_common.config import ConfigError
from rw_common.node_support import default_parameters
from rw_studies.bringup import GraphDescription, GraphOptions
from rw_studies.graph import STOP_TIMEOUT_S, graph_specs, run

VEHICLES = GraphDescription.load().vehicles

DURATION_S = 1.0


def node_parameter(package: str, name: str, key: str):
    """A parameter of the node's installed defaults (share/<package>/config/<name>.yaml)."""
    return default_parameters(f"package://{package}/config/{name}.yaml", name)[key]


CONTROL_RATE_HZ = node_parameter("rw_sim_node", "sim_node", "control_rate_hz")
RIDER_RATE_HZ = node_parameter("rw_rider_node", "rider_node", "rate_hz")
RIDER_LEAD_S = node_parameter("rw_rider_node", "rider_node", "lead_s")


def _counts(bag_dir):
    """Messages per topic, read by rosbags (an independent rosbag2 reader)."""
    counts = {}
    with Reader(bag_dir) as reader:
        for conn, _, _ in reader.messages():
            counts[conn.topic] = counts.get(conn.topic, 0) + 1
    return counts


def _offered_reliability(bag_dir) -> dict[str, set[str]]:
    """Per topic, the reliabilities its publishers offered, as the bag's metadata.yaml stores them."""
    meta = yaml.safe_load((pathlib.Path(bag_dir) / "metadata.yaml").read_text())
    topics = [t["topic_metadata"] for t in meta["rosbag2_bagfile_information"]["topics_with_message_count"]]
    return {t["name"]: {q["reliability"] for q in t["offered_qos_profiles"]} for t in topics}


def test_graph_refuses_to_run_outside_the_isolated_namespace(repo_root):
    env = {k: v for k, v in os.environ.items() if k != "RW_ISOLATED"}
    proc = subprocess.run([sys.executable, "-m", "rw_studies.graph", "--duration", "0.1"], cwd=repo_root,
                          env=env, capture_output=True, text=True, timeout=60)
    assert proc.returncode == 2
    assert "scripts/isolated.sh" in proc.stderr and "network namespace" in proc.stderr


def test_graph_runs_end_to_end_and_leaves_a_complete_bag(tmp_path):
    stats = tmp_path / "stats.json"
    opt = GraphOptions(vehicle="pendulum", mode="zero_ref", scenario="pendulum_hold", duration_s=DURATION_S,
                       bag_name="graph_test", bag_dir=str(tmp_path), stats_path=str(stats))
    result = run(opt, tmp_path / "logs", timeout_s=120.0)
    assert result.ok, (result.exit_codes, result.forced)
    assert set(result.exit_codes) == {"sim_node", "controller_node", "rider_node", "recorder"}
    s = json.loads(stats.read_text())
    n = round(DURATION_S * CONTROL_RATE_HZ)
    assert s["states_published"] == n and s["lockstep_timeouts"] == 0
    counts = _counts(tmp_path / "graph_test")
    for topic in ("/clock", "/vehicle/state", "/vehicle/ground_truth", "/actuator/command",
                  "/controller/status"):
        assert counts.get(topic) == n, (topic, counts)
    # the rider publishes on the grid of 1 / rate_hz of the states' stamps
    # (rw_rider_node/config/rider_node.yaml), lead_s ahead, and with a lead the demand at t = 0 as well
    assert counts.get("/rider/command") == round(DURATION_S * RIDER_RATE_HZ) + (RIDER_LEAD_S > 0)
    # lock-step: every topic reliable (nothing lost, deterministic)
    assert set().union(*_offered_reliability(tmp_path / "graph_test").values()) == {"reliable"}


def test_realtime_graph_offers_the_plant_topics_best_effort_and_the_rider_follows(tmp_path):
    """Realtime: the simulator's sensor topics best-effort (docs/interfaces.md, QoS); the rider,
    whose clock_mode the graph sets to the plant's, still publishes on its grid and the controller
    still answers."""
    stats = tmp_path / "stats.json"
    opt = GraphOptions(vehicle="pendulum", mode="zero_ref", scenario="pendulum_hold", duration_s=DURATION_S,
                       clock_mode="realtime", bag_name="realtime_qos", bag_dir=str(tmp_path),
                       stats_path=str(stats))
    result = run(opt, tmp_path / "logs", timeout_s=120.0)
    assert result.ok, (result.exit_codes, result.forced)
    offered = _offered_reliability(tmp_path / "realtime_qos")
    for topic in ("/clock", "/vehicle/state", "/vehicle/ground_truth"):
        assert offered[topic] == {"best_effort"}, (topic, offered)
    for topic in ("/actuator/command", "/controller/status", "/rider/command"):
        assert offered[topic] == {"reliable"}, (topic, offered)
    # How many grid points the rider serves and how many states the controller answers depends
    # on the host's speed (a best-effort /clock is lost while the rider is descheduled): that is
    # measured by make bench (graph_realtime: rider_commands_per_grid_point). Guaranteed: the
    # rider publishes on its grid, in order, at most once per grid period, for as long as it
    # runs; the controller answers states the plant published, newest first, never going back.
    from rw_bag.reader import Bag
    bag = Bag(str(tmp_path / "realtime_qos"))
    period_ns, lead_ns = round(1e9 / RIDER_RATE_HZ), round(RIDER_LEAD_S * 1e9)
    rider = np.array([m.header.stamp.sec * 10**9 + m.header.stamp.nanosec
                      for m in map(bag.decode, bag.messages(["/rider/command"]))])
    assert len(rider) > 1 and np.all(np.diff(rider) > 0), "rider commands in stamp order, each once"
    assert np.all(np.diff((rider - lead_ns) // period_ns) >= 1), "at most one rider command per grid period"
    answered = [m.state_sequence for m in map(bag.decode, bag.messages(["/actuator/command"]))]
    published = json.loads(stats.read_text())["states_published"]
    assert len(answered) > 0 and max(answered) <= published and np.all(np.diff(answered) >= 0)


def test_sigint_to_the_graph_stops_every_node_and_finalises_the_bag(tmp_path, repo_root):
    cmd = [sys.executable, "-m", "rw_studies.graph", "--vehicle", "pendulum", "--mode", "zero_ref",
           "--scenario", "pendulum_hold", "--duration", "600", "--bag", "sigint_test",
           "--log-dir", str(tmp_path / "logs")]
    bag = repo_root / "bags" / "sigint_test"
    shutil.rmtree(bag, ignore_errors=True)          # an earlier run's, which the recorder would refuse
    # started with SIGINT ignored, as a shell starts a background job: the supervisor still stops
    proc = subprocess.Popen(cmd, cwd=repo_root, env=dict(os.environ), stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_IGN))
    try:
        deadline = time.monotonic() + 60
        for line in proc.stdout:                  # progress lines: "  sim: t = 1.00 s of 600 s ..."
            if "t = 1.00 s" in line:
                break
            assert time.monotonic() < deadline, "the graph did not start"
        proc.send_signal(signal.SIGINT)
        # longer than the supervisor's own escalation (SIGTERM, SIGKILL), which then says who hung
        out, _ = proc.communicate(timeout=2 * 3 * STOP_TIMEOUT_S + 30)
        assert "interrupted (SIGINT)" in out
        for name in ("sim_node", "controller_node", "rider_node", "recorder"):
            assert f"{name}" in out and "forced" not in out, out
        assert proc.returncode == 0, out
        counts = _counts(bag)
        assert counts["/vehicle/state"] >= CONTROL_RATE_HZ * 1.0 * 0.9
        assert abs(counts["/actuator/command"] - counts["/vehicle/state"]) <= 1
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait(timeout=60)
        shutil.rmtree(bag, ignore_errors=True)


def _processes_mentioning(text: str) -> list[int]:
    """PIDs whose command line contains ``text`` (Linux /proc)."""
    found = []
    for entry in pathlib.Path("/proc").iterdir():
        try:
            if entry.name.isdigit() and text in (entry / "cmdline").read_bytes().decode(errors="replace"):
                found.append(int(entry.name))
        except OSError:
            continue
    return found


def test_a_killed_supervisor_takes_its_nodes_with_it_and_the_bag_is_finalised(tmp_path, repo_root):
    """SIGKILL to rw_studies.graph (no chance to stop anything): its nodes get SIGINT from the
    kernel (parent-death signal) and stop as on Ctrl-C, the recorder finalising the bag."""
    stats, bag_name = tmp_path / "orphan_stats.json", f"orphan_{os.getpid()}"
    cmd = [sys.executable, "-m", "rw_studies.graph", "--vehicle", "pendulum", "--duration", "600",
           "--bag", bag_name, "--stats", str(stats), "--log-dir", str(tmp_path / "logs")]
    proc = subprocess.Popen(cmd, cwd=repo_root, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    bag = repo_root / "bags" / bag_name
    try:
        deadline = time.monotonic() + 60
        for line in proc.stdout:
            if "t = 1.00 s" in line:
                break
            assert time.monotonic() < deadline, "the graph did not start"
        nodes = set(_processes_mentioning(str(stats)) + _processes_mentioning(bag_name)) - {proc.pid}
        assert len(nodes) >= 2, "simulator and recorder not found"
        proc.kill()
        proc.wait(timeout=10)
        deadline = time.monotonic() + 30
        while _processes_mentioning(str(stats)) or _processes_mentioning(f"bag_name:={bag_name}"):
            assert time.monotonic() < deadline, "nodes still running 30 s after their supervisor died"
            time.sleep(0.2)
        assert json.loads(stats.read_text())["states_published"] >= CONTROL_RATE_HZ
        # finalised: metadata.yaml written and agreeing with the messages the file holds (the
        # recorder stops with the others here, so the last states in flight may be missing)
        counts = _counts(bag)
        meta = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
        listed = {t["topic_metadata"]["name"]: t["message_count"] for t in meta["topics_with_message_count"]}
        assert counts["/vehicle/state"] > 0 and listed["/vehicle/state"] == counts["/vehicle/state"]
    finally:
        if proc.poll() is None:
            proc.kill()
        shutil.rmtree(bag, ignore_errors=True)


def test_param_overrides_reach_the_named_node_and_bad_ones_are_refused():
    from rw_studies.graph import graph_specs, parse_overrides

    extra = parse_overrides(["rider_node:lead_s=0.0", "controller_node:rider_timeout_s=2.0",
                             "rider_node:rate_hz=250.0"])
    assert extra == {"rider_node": {"lead_s": "0.0", "rate_hz": "250.0"},
                     "controller_node": {"rider_timeout_s": "2.0"}}
    specs = {s.name: s for s in graph_specs(GraphOptions(extra=extra, duration_s=1.0))}
    assert specs["rider_node"].overrides["lead_s"] == "0.0"
    assert specs["controller_node"].overrides["rider_timeout_s"] == "2.0"
    for bad in ("lead_s=0.0", "rider_node:lead_s", ":lead_s=1"):
        with pytest.raises(ValueError, match="NODE:NAME=VALUE"):
            parse_overrides([bad])
    with pytest.raises(ConfigError, match="rider_nod, which this graph does not run"):
        graph_specs(GraphOptions(extra={"rider_nod": {"lead_s": "0.0"}}, duration_s=1.0))
    # the simulator would wait for a state reader that a rider on /clock is not
    assert specs["rider_node"].subscriptions == {"/vehicle/state": 1}
    with pytest.raises(ConfigError, match=r"override rider_node:clock_source: .*\(/vehicle/state\) follow "
                                          "its value 'state'"):
        graph_specs(GraphOptions(extra={"rider_node": {"clock_source": "sim"}}, duration_s=1.0))


@pytest.mark.parametrize("change, words", [
    ({"mode": "zeroref"}, "mode = 'zeroref' is not one of ['zero_ref'"),
    ({"scenario": "nope"}, "scenario = 'nope' is not one of ["),
    ({"duration_s": -1.0}, "duration_s = -1.0 s; allowed: 0"),
    ({"bag_name": "taken"}, "exists already; choose another bag name"),
])
def test_what_a_node_would_refuse_is_refused_before_any_process_starts(tmp_path, change, words):
    """graph, demo and the launch file build their processes through graph_specs: it refuses first."""
    (tmp_path / "taken").mkdir()
    opt = dataclasses.replace(GraphOptions(duration_s=1.0, bag_dir=str(tmp_path)), **change)
    with pytest.raises(ConfigError, match=re.escape(words)):
        graph_specs(opt)


def test_launch_file_starts_what_the_graph_starts(repo_root, tmp_path):
    """launch is not installable here: check the launch file builds on graph_specs and that
    the argv it hands to launch_ros is the graph's own, for the demo's options."""
    from rw_studies.bringup import with_await
    from rw_studies.graph import graph_specs

    text = (repo_root / "src" / "rw_studies" / "launch" / "demo.launch.py").read_text()
    assert "graph_specs(" in text and "with_await(" in text and "ros_arguments=" in text
    specs = with_await(graph_specs(GraphOptions(vehicle="motorcycle", mode="moving_ref_throw",
                                                scenario="paper_ramp_steer", bag_name="demo",
                                                bag_dir=str(tmp_path))))
    assert [s.executable for s in specs] == ["sim_node", "controller_node", "rider_node", "recorder"]
    for spec in specs:
        argv = spec.command()
        assert argv[1] == "--ros-args" and pathlib.Path(argv[0]).exists()
    assert "duration_s:=10.0" in specs[0].command()          # the scenario's length


def _in_process(mode, rider, duration_s):
    """The motorcycle as the graph runs it, in process (rw_studies.closed_loop): its channels."""
    from rw_controller_node.controller import RollController
    from rw_sim_node.motorcycle import MotorcyclePlant
    from rw_studies.closed_loop import run_closed_loop

    return run_closed_loop(MotorcyclePlant.from_config(VEHICLES["motorcycle"]["plant_config"]),
                           RollController.from_config(VEHICLES["motorcycle"]["controller_config"], mode=mode),
                           rider,
                           duration_s, 1.0 / 1000.0, 1.0 / CONTROL_RATE_HZ)


@dataclass(frozen=True)
class _Shifted:
    """A rider scenario whose demand comes shift_s early (the demand at t + shift_s at t)."""

    scenario: object
    shift_s: float

    def demand(self, t_s):
        return self.scenario.demand(t_s + self.shift_s)


# A lock-step graph waits for every answer, so its results are the stamps' alone, except where
# a wall-time timeout fires: the simulator's for a command (lockstep_timeout_s) and the
# controller's for a rider command (rider_timeout_s). Raised to their maximum here, beyond any
# stall of a busy host, and checked not to have fired; everything else is then guaranteed.
PATIENT = {"sim_node": {"lockstep_timeout_s": "60.0"}, "controller_node": {"rider_timeout_s": "60.0"}}


@pytest.mark.parametrize(("lead_periods", "backend"), [(1, "python"), (0, "compiled")],
                         ids=["rider_lead-python_controller", "no_lead-compiled_controller"])
def test_lockstep_commands_are_the_in_process_ones_with_and_without_rider_lead(tmp_path, lead_periods,
                                                                               backend):
    """State by state, the graph's torques are run_closed_loop's (demand(t) at state t) to rounding.

    The paper's manoeuvre for 1 s, the rider lead_s ahead (or not at all: then the controller
    waits for each state's rider command): the controller must use the command stamped at the
    state's time, not a later one already there. The check can fail: a demand one rider period
    early or late moves the torques far beyond the bound. The in-process run is RollController's;
    the node runs ``controller_backend`` (its compiled twin in the second case).
    """
    from rw_bag.reader import Bag
    from rw_interfaces.msg import ControllerStatus
    from rw_rider_node.scenarios import load_scenario

    mode, duration_s, bound_n_m = "moving_ref_throw", 1.0, 1.0e-9
    stats = tmp_path / "stats.json"
    opt = GraphOptions(vehicle="motorcycle", mode=mode, scenario="paper_ramp_steer", duration_s=duration_s,
                       bag_name="lead", bag_dir=str(tmp_path), stats_path=str(stats),
                       extra={**PATIENT, "rider_node": {"lead_s": repr(lead_periods / RIDER_RATE_HZ)},
                              "controller_node": {**PATIENT["controller_node"],
                                                  "controller_backend": backend}})
    result = run(opt, tmp_path / "logs", timeout_s=300.0)
    assert result.ok, result.exit_codes
    assert json.loads(stats.read_text())["lockstep_timeouts"] == 0
    bag = Bag(str(tmp_path / "lead"))
    stale = [m.state_sequence for m in map(bag.decode, bag.messages(["/controller/status"]))
             if m.faults & ControllerStatus.FAULT_STALE_RIDER]
    assert stale == [], "every state was answered with its rider command, none after a timeout"
    commands = sorted((m.state_sequence, m.reaction_wheel_torque_n_m, m.steer_torque_n_m)
                      for m in map(bag.decode, bag.messages(["/actuator/command"])))
    n = round(duration_s * CONTROL_RATE_HZ)
    assert [c[0] for c in commands] == list(range(1, n + 1))
    got = np.array([c[1:] for c in commands])
    sc = load_scenario("paper_ramp_steer")

    def torques(rider):
        channels = _in_process(mode, rider, duration_s)
        return np.stack([channels["reaction_wheel_torque_n_m"], channels["steer_torque_n_m"]], 1)[:n]

    assert np.max(np.abs(got - torques(sc))) <= bound_n_m
    for shift_s in (-1.0 / RIDER_RATE_HZ, 1.0 / RIDER_RATE_HZ):
        assert np.max(np.abs(got - torques(_Shifted(sc, shift_s)))) > 1.0e3 * bound_n_m
    # the bag's analysis shows the demand in force at each state, not the one published ahead
    from rw_bag.extract import extract_run
    from rw_bag.reader import open_bag
    shown = extract_run(open_bag(tmp_path / "lead"), workers=1).channels["steer_angle_demand_rad"][:n]
    expected = _in_process(mode, sc, duration_s)["steer_angle_demand_rad"][:n]
    assert np.allclose(shown, expected, rtol=0.0, atol=1.0e-9) and np.ptp(expected) > 1.0e-3


def test_lockstep_metrics_equal_the_in_process_run_within_1_percent(tmp_path):
    """The paper's manoeuvre on the graph (bag -> rw_bag analysis) against run_closed_loop."""
    from rw_bag.analysis import analyse_bag
    from rw_common.metrics import manoeuvre_metrics
    from rw_rider_node.scenarios import load_scenario

    mode, scenario = "moving_ref_throw", "paper_ramp_steer"
    sc = load_scenario(scenario)
    expected = manoeuvre_metrics(_in_process(mode, sc, sc.duration_s), mode)
    opt = GraphOptions(vehicle="motorcycle", mode=mode, scenario=scenario, bag_name="cmp",
                       bag_dir=str(tmp_path), extra=PATIENT)
    result = run(opt, tmp_path / "logs", timeout_s=300.0)
    assert result.ok, result.exit_codes
    (got,) = (b.metrics for b in analyse_bag(tmp_path / "cmp", "graph", show_progress=False))
    assert got["mode"] == mode
    numeric = {k: v for k, v in expected.items() if isinstance(v, float)}
    assert len(numeric) >= 6
    for key, value in numeric.items():
        assert got[key] == pytest.approx(value, rel=0.01), key
