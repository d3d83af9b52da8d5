"""The real ROS 2 command line against this workspace: ros2 pkg, run, launch, node, topic, param, interface.

The ros2 command line and launch have no wheels; their unmodified Jazzy sources are built once
into build/ros2_tools (a second run rebuilds nothing; tests/helpers/external_tools.py). On a
system ROS 2 Jazzy install its own ros2 is used.
Where neither is there, these tests skip and say so. Every ros2 call runs from a directory
outside the workspace, as a user's would.
"""

import json
import os
import signal
import subprocess
import sys
import time

import pytest

from helpers.external_tools import ros2_tools_env

NODES = {("rw_bag", "recorder"), ("rw_controller_node", "controller_node"), ("rw_hw_bridge", "bridge_node"),
         ("rw_rider_node", "rider_node"), ("rw_sim_node", "sim_node")}
NODE_NAMES = {"recorder": "rw_bag_recorder"}        # the recorder's node name; the others: the executable's
DEMO = ("vehicle:=motorcycle", "mode:=moving_ref_throw", "scenario:=paper_ramp_steer")

pytestmark = pytest.mark.skipif(os.environ.get("RW_ISOLATED") != "1",
                                reason="starts ROS processes: run inside scripts/isolated.sh")


@pytest.fixture(scope="session")
def ros2_env():
    """The environment with ``ros2`` on PATH (built once from the vendored sources when needed).

    Afterwards the ros2 daemon that `ros2 topic echo` starts is stopped: it would outlive the run.
    """
    env = ros2_tools_env()
    yield env
    subprocess.run(["ros2", "daemon", "stop"], env=env, capture_output=True, timeout=60)


def ros2(env, *args, cwd, timeout=60):
    """``ros2 ARGS`` to completion; the CompletedProcess."""
    return subprocess.run(["ros2", *args], env=env, cwd=cwd, capture_output=True, text=True, timeout=timeout)


def start(env, cwd, *argv):
    """A process group started as a terminal would (so SIGINT reaches it as Ctrl-C does)."""
    return subprocess.Popen(list(argv), env=env, cwd=cwd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                            text=True, start_new_session=True)


def interrupt(proc, timeout=30):
    """Ctrl-C to the group; its output after it exited."""
    os.killpg(proc.pid, signal.SIGINT)
    try:
        out, _ = proc.communicate(timeout=timeout)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
    return out


def wait_for_node(env, cwd, name, timeout_s=60.0):
    """True once ``ros2 node list`` shows /name."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if f"/{name}" in ros2(env, "node", "list", "--no-daemon", cwd=cwd).stdout.split():
            return True
        time.sleep(0.5)
    return False


def test_ros2_pkg_executables_lists_every_node_and_nothing_else(ros2_env, tmp_path):
    proc = ros2(ros2_env, "pkg", "executables", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    ours = {tuple(line.split()) for line in proc.stdout.splitlines() if line.startswith("rw_")}
    assert ours == NODES


@pytest.mark.parametrize("package, executable", sorted(NODES))
def test_ros2_run_starts_each_node_on_its_defaults_and_ctrl_c_stops_it(ros2_env, tmp_path, package,
                                                                        executable):
    proc = start(ros2_env, tmp_path, "ros2", "run", package, executable)
    name = NODE_NAMES.get(executable, executable)
    try:
        up = wait_for_node(ros2_env, tmp_path, name)
    finally:
        out = interrupt(proc)
    assert up, f"/{name} never appeared in ros2 node list:\n{out}"
    assert proc.returncode == 0 and "Traceback" not in out, out


def test_ros2_launch_records_the_demo_as_make_demo_does(ros2_env, tmp_path):
    """The launch file's bag analyses to the same metrics as the demo's graph run (both lock-step)."""
    launched = subprocess.run(["ros2", "launch", "rw_studies", "demo.launch.py", *DEMO, "bag_name:=launched",
                               f"bag_dir:={tmp_path}"], env=ros2_env, cwd=tmp_path, capture_output=True,
                              text=True, timeout=900)
    assert launched.returncode == 0, launched.stdout[-3000:] + launched.stderr[-3000:]
    demo = subprocess.run([sys.executable, "-m", "rw_studies.demo", "--name", "graph_run", "--out",
                           str(tmp_path / "results")], env=ros2_env, cwd=tmp_path, capture_output=True,
                          text=True, timeout=900)
    assert demo.returncode == 0, demo.stdout[-3000:] + demo.stderr[-3000:]
    analysed = subprocess.run(["rw_bag", "analyze", str(tmp_path / "launched"), "--out", str(tmp_path / "a"),
                               "--quiet"], env=ros2_env, cwd=tmp_path, capture_output=True, text=True,
                              timeout=600)
    assert analysed.returncode == 0, analysed.stderr
    ours = json.loads((tmp_path / "a" / "launched" / "metrics.json").read_text())
    theirs = json.loads((tmp_path / "results" / "graph_run" / "graph_run" / "metrics.json").read_text())
    for key, value in theirs.items():
        if isinstance(value, float):
            assert ours[key] == pytest.approx(value, rel=1e-9, abs=1e-12), key


def test_ros2_launch_teaches_its_arguments_and_refuses_a_bad_one(ros2_env, tmp_path):
    shown = ros2(ros2_env, "launch", "rw_studies", "demo.launch.py", "--show-args", cwd=tmp_path)
    assert shown.returncode == 0, shown.stderr
    for name in ("plant", "vehicle", "duration_s", "bag_dir", "scheduling"):
        assert f"'{name}':" in shown.stdout, name
    assert "no description given" not in shown.stdout, shown.stdout
    bad = ros2(ros2_env, "launch", "rw_studies", "demo.launch.py", "duration_s:=abc", cwd=tmp_path)
    assert "launch argument duration_s = 'abc' is not a number of seconds" in bad.stdout + bad.stderr


def test_ros2_launch_ends_when_a_node_other_than_the_plant_dies(ros2_env, tmp_path):
    """A recorder that cannot write its bag fails the launch (exit 1), not a graph left waiting for it.

    A bag name already taken is refused before any process starts.
    """
    demo = ("vehicle:=pendulum", "mode:=zero_ref", "scenario:=pendulum_hold", "duration_s:=30")
    start_s = time.monotonic()
    launched = ros2(ros2_env, "launch", "rw_studies", "demo.launch.py", *demo, "bag_name:=run",
                    "bag_dir:=/proc/no_bags_here", cwd=tmp_path, timeout=120)
    out = launched.stdout + launched.stderr
    assert "recorder: cannot write the bag" in out, out[-3000:]
    assert "recorder exited with code 2 before the plant" in out, out[-3000:]
    assert "run finished" not in out and time.monotonic() - start_s < 45, out[-3000:]
    assert launched.returncode == 1, out[-3000:]
    (tmp_path / "bags" / "taken").mkdir(parents=True)
    taken = ros2(ros2_env, "launch", "rw_studies", "demo.launch.py", *demo, "bag_name:=taken", cwd=tmp_path,
                 timeout=120)
    out = taken.stdout + taken.stderr
    assert taken.returncode == 1 and "bags/taken exists already" in out and "process started" not in out, out


def test_ros2_topic_param_and_interface_on_the_running_graph(ros2_env, tmp_path):
    graph = start(ros2_env, tmp_path, sys.executable, "-m", "rw_studies.graph", "--duration", "600",
                  "--log-dir", str(tmp_path / "logs"))
    try:
        if not wait_for_node(ros2_env, tmp_path, "sim_node", timeout_s=120.0):
            pytest.fail(f"the graph did not come up:\n{interrupt(graph, timeout=90)}")
        # with its type: a fresh `ros2 topic echo` that has not yet discovered the publisher
        # fails at once without it ("Could not determine the type"), with it it waits
        echo = ros2(ros2_env, "topic", "echo", "--once", "/vehicle/state", "rw_interfaces/msg/VehicleState",
                    cwd=tmp_path)
        assert echo.returncode == 0 and "sequence:" in echo.stdout and "reaction_wheel" in echo.stdout, echo
        topics = ros2(ros2_env, "topic", "list", "-t", "--no-daemon", "--spin-time", "5", cwd=tmp_path).stdout
        for topic in ("/actuator/command [rw_interfaces/msg/ActuatorCommand]",
                      "/clock [rosgraph_msgs/msg/Clock]"):
            assert topic in topics, topics
        dump = ros2(ros2_env, "param", "dump", "/controller_node", "--no-daemon", "--spin-time", "5",
                    cwd=tmp_path)
        assert dump.returncode == 0 and "clock_mode: lockstep" in dump.stdout, dump
        sim = ros2(ros2_env, "param", "get", "/sim_node", "plant", "--no-daemon", "--spin-time", "5",
                   cwd=tmp_path)
        assert sim.returncode == 0 and "pendulum" in sim.stdout, sim
        show = ros2(ros2_env, "interface", "show", "rw_interfaces/msg/ActuatorCommand", cwd=tmp_path)
        assert show.returncode == 0 and "state_sequence" in show.stdout, show
    finally:
        out = interrupt(graph, timeout=90)
    assert graph.returncode == 0, out
