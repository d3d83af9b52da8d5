"""Bag reading, run extraction, metrics, analyze/compare and their errors, on real MCAP files.

Expected values come from the signals put into the bags (closed-form functions written
out here again), from rosbags as an independent writer, and from hand-made arrays.
"""

import json
import math
import os
import pathlib
import shutil
import sqlite3
import subprocess
import sys

import numpy as np
import pytest
from mcap.writer import Writer as McapWriter
from rosbags.rosbag2 import StoragePlugin
from rosbags.rosbag2 import Writer as RosbagsWriter

from rw_bag.analysis import analyze, compare
from rw_bag.extract import extract_run
from rw_bag.reader import BagError, open_bag
from rw_bag.synth import SynthSpec, synthesise
from rw_common import metrics
from test_bag_format import STORE, _default

REPO = pathlib.Path(__file__).resolve().parents[1]
SPEC = SynthSpec(duration_s=4.0, roll_period_s=4.0, torque_amplitude_n_m=40.0)


@pytest.fixture(scope="module")
def synth_bag(tmp_path_factory):
    path = tmp_path_factory.mktemp("s") / "synth_a"
    counts = synthesise(path, SPEC)
    return path, counts


def test_synthetic_bag_counts_follow_the_graph_rates(synth_bag):
    path, counts = synth_bag
    info = open_bag(path).info
    assert {t: i.count for t, i in info.topics.items()} == counts
    assert counts["/controller/status"] == 2000 and counts["/rider/command"] == 400
    assert info.duration_s == pytest.approx(4.0 - 0.002 + 0.0001, abs=1e-6)
    assert info.ros_distro == "jazzy" and info.metadata_version == 9 and not info.truncated


def test_extracted_channels_equal_the_signals_put_in(synth_bag):
    run = extract_run(open_bag(synth_bag[0]), workers=2)
    c = run.channels
    t = np.arange(2000) * 0.002
    omega = 2 * math.pi / 4.0
    assert c["t_s"] == pytest.approx(t, abs=1e-12)
    assert c["roll_rad"] == pytest.approx(0.3 * np.sin(omega * t), abs=1e-12)
    assert c["reaction_wheel_torque_n_m"] == pytest.approx(40.0 * np.cos(omega * t), abs=1e-12)
    # yaw rate from ground truth: g tan(roll) / U
    assert c["yaw_rate_rad_s"] == pytest.approx(9.81 * np.tan(0.3 * np.sin(omega * t)) / 20.0, abs=1e-12)
    assert c["forward_speed_m_s"] == pytest.approx(np.full(2000, 20.0))
    assert c["front_normal_load_n"] == pytest.approx(1400.0 - 90.0 * np.sin(omega * t), abs=1e-9)
    assert np.all(c["steer_angle_demand_rad"] == 0.01)
    assert run.mode == "moving_ref" and run.plant == "motorcycle"


def test_one_worker_and_two_workers_agree(synth_bag):
    one = extract_run(open_bag(synth_bag[0]), workers=1).channels
    two = extract_run(open_bag(synth_bag[0]), workers=2).channels
    for name in one:
        np.testing.assert_array_equal(one[name], two[name])


def test_metrics_on_hand_made_arrays():
    t = np.linspace(0.0, 1.0, 11)
    run = {"t_s": t, "reaction_wheel_power_w": np.array([0, -5e3, 2e3] + [0] * 8, float),
           "roll_rad": -0.2 * t, "front_normal_load_n": 1000 + 50 * t, "rear_normal_load_n": 1100 - 50 * t,
           "reaction_wheel_torque_n_m": np.full(11, np.nan)}
    m = metrics.manoeuvre_metrics(run, "zero_ref", realtime_factor=3.5)
    assert m["peak_power_W"] == 5e3
    assert m["final_roll_rad"] == pytest.approx(-0.2) and m["peak_roll_rad"] == pytest.approx(0.2)
    assert m["front_load_change_N"] == pytest.approx(50.0) and m["rear_load_change_N"] == pytest.approx(-50.0)
    assert m["peak_torque_Nm"] is None and m["peak_yaw_rate_rad_s"] is None
    assert m["realtime_factor"] == 3.5 and m["mode"] == "zero_ref"


def test_analyze_writes_metrics_figures_and_report(synth_bag, tmp_path):
    bags = analyze([synth_bag[0]], tmp_path, show_progress=False)
    m = json.loads((tmp_path / "synth_a" / "metrics.json").read_text())
    assert {k: m[k] for k in bags[0].metrics} == pytest.approx(bags[0].metrics)
    assert m["missing_messages"] == {"/controller/status": 0, "/vehicle/state": 0, "/vehicle/ground_truth": 0,
                                     "/rider/command": 0}
    assert m["peak_roll_rad"] == pytest.approx(0.3)                  # sample at t = 1 s
    assert m["peak_torque_Nm"] == pytest.approx(40.0)
    assert m["final_roll_rad"] == pytest.approx(0.3 * math.sin(2 * math.pi * 3.998 / 4.0))
    figures = sorted(p.name for p in tmp_path.glob("fig*.png"))
    assert figures == ["fig4_path.png", "fig5_roll.png", "fig6_wheel_speed.png", "fig7_torque_power.png",
                       "fig8_yaw_rate.png", "fig9_normal_loads.png"]
    report = (tmp_path / "report.md").read_text()
    assert all(f"]({name})" in report for name in figures) and "peak_power_W" in report


def test_compare_reports_b_minus_a(synth_bag, tmp_path):
    other = tmp_path / "synth_b"
    synthesise(other, SynthSpec(duration_s=4.0, roll_period_s=4.0, torque_amplitude_n_m=60.0))
    rows, table = compare(synth_bag[0], other, tmp_path / "cmp", show_progress=False)
    torque = next(r for r in rows if r["metric"] == "peak_torque_Nm")
    assert torque["difference"] == pytest.approx(20.0) and torque["relative"] == pytest.approx(0.5)
    roll = next(r for r in rows if r["metric"] == "peak_roll_rad")
    assert roll["difference"] == pytest.approx(0.0, abs=1e-12)
    assert "| peak_torque_Nm |" in table
    assert len(list((tmp_path / "cmp").glob("diff_fig*.png"))) == 5


def test_truncated_bag_is_analysed_up_to_its_end(synth_bag, tmp_path):
    source = next(synth_bag[0].glob("*.mcap"))
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(source.read_bytes()[: int(source.stat().st_size * 0.6)])
    bag = open_bag(cut)
    assert bag.info.truncated and "cut.mcap" in bag.info.problem
    run = extract_run(bag, workers=1)
    n = len(run.channels["t_s"])
    assert 0 < n < 2000
    t = np.arange(n) * 0.002
    assert run.channels["t_s"] == pytest.approx(t, abs=1e-12)
    assert run.channels["roll_rad"] == pytest.approx(0.3 * np.sin(2 * math.pi * t / 4.0), abs=1e-12)


def test_errors_name_the_file_and_the_problem(tmp_path):
    cases = {}
    cases["missing"] = tmp_path / "nope"
    (tmp_path / "text.mcap").write_text("hello")
    cases["text"] = tmp_path / "text.mcap"
    db = tmp_path / "old.db3"
    sqlite3.connect(db).execute("create table t (x)").connection.close()
    cases["sqlite"] = db
    (tmp_path / "empty").mkdir()
    cases["empty"] = tmp_path / "empty"
    listed = tmp_path / "listed"
    listed.mkdir()
    (listed / "metadata.yaml").write_text(
        "rosbag2_bagfile_information:\n  version: 9\n  storage_identifier: mcap\n"
        "  relative_file_paths: [gone_0.mcap]\n")
    cases["listed"] = listed
    json_mcap = tmp_path / "json.mcap"
    with open(json_mcap, "wb") as f:
        w = McapWriter(f)
        w.start(profile="", library="test")
        w.register_channel("/x", "json", 0)
        w.finish()
    cases["foreign"] = json_mcap
    words = {"missing": "no such bag", "text": "not an MCAP file", "sqlite": "SQLite3",
             "empty": "neither metadata.yaml nor", "listed": "missing", "foreign": "not encoded as ROS 2 CDR"}
    for name, path in cases.items():
        with pytest.raises(BagError) as err:
            open_bag(path)
        assert str(path) in str(err.value) and words[name] in str(err.value), name


def _rosbags_run(path, n):
    """A run written by rosbags' own MCAP writer (metadata v9): status, state, truth, rider."""
    names = {"/controller/status": "rw_interfaces/msg/ControllerStatus",
             "/vehicle/state": "rw_interfaces/msg/VehicleState",
             "/vehicle/ground_truth": "rw_interfaces/msg/GroundTruth",
             "/rider/command": "rw_interfaces/msg/RiderCommand"}
    with RosbagsWriter(path, version=9, storage_plugin=StoragePlugin.MCAP) as writer:
        conns = {t: writer.add_connection(t, ty, typestore=STORE) for t, ty in names.items()}
        for k in range(n):
            log_ns = 5_000_000_000 + k * 2_000_000
            stamp = STORE.types["builtin_interfaces/msg/Time"](sec=k // 500, nanosec=(k % 500) * 2_000_000)
            state = _default(STORE.types[names["/vehicle/state"]])
            state.header.stamp, state.sequence, state.forward_speed_m_s = stamp, k + 1, 10.0 + k
            roll = -0.01 * k                     # attitude: pure roll about x
            state.imu.orientation.x, state.imu.orientation.w = math.sin(roll / 2), math.cos(roll / 2)
            truth = _default(STORE.types[names["/vehicle/ground_truth"]])
            truth.header.stamp, truth.sequence, truth.plant = stamp, k + 1, "pendulum"
            truth.front_tyre.normal_load_n = 100.0 * k
            status = _default(STORE.types[names["/controller/status"]])
            status.header.stamp, status.state_sequence, status.mode = stamp, k + 1, "zero_ref"
            status.roll_rad, status.reaction_wheel_power_w = 99.0, 3.0 * k   # roll comes from the state
            rider = _default(STORE.types[names["/rider/command"]])
            rider.header.stamp, rider.steer_angle_demand_rad = stamp, 0.5
            for topic, msg, dt in (("/vehicle/state", state, 0), ("/vehicle/ground_truth", truth, 1),
                                   ("/rider/command", rider, 2), ("/controller/status", status, 50_000)):
                writer.write(conns[topic], log_ns + dt, STORE.serialize_cdr(msg, names[topic]))


def test_reads_a_bag_written_by_rosbags(tmp_path):
    path = tmp_path / "by_rosbags"
    _rosbags_run(path, 300)
    bag = open_bag(path)
    assert bag.info.topics["/controller/status"].count == 300
    run = extract_run(bag, workers=1)
    c = run.channels
    k = np.arange(300)
    assert c["roll_rad"] == pytest.approx(-0.01 * k) and c["t_s"] == pytest.approx(0.002 * k)
    assert c["forward_speed_m_s"] == pytest.approx(10.0 + k)
    assert c["front_normal_load_n"] == pytest.approx(100.0 * k)
    assert np.all(c["steer_angle_demand_rad"] == 0.5)
    assert run.mode == "zero_ref" and run.plant == "pendulum"
    m = metrics.manoeuvre_metrics(c, run.mode)
    assert m["peak_power_W"] == pytest.approx(3.0 * 299)


NO_ROS_BOOT = r"""
import importlib.util, sys
sys.path.insert(0, sys.argv[1])
for name in ("rclpy", "rw_interfaces", "rosbags"):
    assert importlib.util.find_spec(name) is None, name + " is importable"
from rw_bag.cli import main
sys.exit(main(sys.argv[2:]))
"""
ANALYSIS_DEPS = ("numpy", "numpy.libs", "mcap", "mcap_ros2", "yaml", "_yaml", "matplotlib", "mpl_toolkits",
                 "contourpy", "cycler", "fontTools", "kiwisolver", "packaging", "PIL", "pillow.libs",
                 "pyparsing", "dateutil")


def test_analysis_runs_from_the_packages_alone_without_ros(synth_bag, tmp_path):
    """Build rw_contract, rw_common and rw_bag with their own setup.py (the modules a pip install copies; this
    venv's setuptools has no bdist_wheel, so no pip) into a fresh dir beside only the analysis
    deps; a Python without site-packages and without the ROS environment then analyses the bag."""
    target = tmp_path / "site"
    for package in ("rw_contract", "rw_common", "rw_bag"):
        build = subprocess.run([sys.executable, "setup.py", "-q", "build_py", "-d", str(target)],
                               cwd=REPO / "src" / package, capture_output=True, text=True)
        assert build.returncode == 0, build.stderr
    assert (target / "rw_bag" / "extract.py").exists() and (target / "rw_common" / "metrics.py").exists()
    site = pathlib.Path(np.__file__).parents[1]
    for name in ANALYSIS_DEPS:
        if (site / name).exists():
            (target / name).symlink_to(site / name)
    env = {"PATH": "/usr/bin:/bin", "HOME": str(tmp_path), "MPLCONFIGDIR": str(tmp_path / "mpl")}
    out = tmp_path / "out"
    proc = subprocess.run([sys.executable, "-I", "-S", "-c", NO_ROS_BOOT, str(target), "analyze",
                           str(synth_bag[0]), "--out", str(out), "--quiet"], env=env, capture_output=True,
                          text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    m = json.loads((out / "synth_a" / "metrics.json").read_text())
    assert m["peak_roll_rad"] == pytest.approx(0.3) and (out / "fig9_normal_loads.png").exists()
    shutil.rmtree(target)


def test_cli_info_and_help(synth_bag):
    env = os.environ.copy()
    info = subprocess.run([sys.executable, "-m", "rw_bag", "info", str(synth_bag[0])], capture_output=True,
                          text=True, env=env)
    assert info.returncode == 0
    assert "Topic: /controller/status | Type: rw_interfaces/msg/ControllerStatus | Count: 2000" in info.stdout
    assert "Messages:          10400" in info.stdout
    bad = subprocess.run([sys.executable, "-m", "rw_bag", "info", "/nonexistent/bag"], capture_output=True,
                         text=True, env=env)
    assert bad.returncode == 2 and "/nonexistent/bag: no such bag" in bad.stderr     # bad input: exit 2
    helptext = subprocess.run([sys.executable, "-m", "rw_bag", "--help"], capture_output=True, text=True,
                              env=env)
    assert "examples:" in helptext.stdout and "analyze" in helptext.stdout


@pytest.mark.parametrize("argv, words", [
    (["play", "{bag}", "--rate", "0"], "argument --rate: 0: must be > 0"),
    (["play", "{bag}", "--qos-depth", "-1"], "argument --qos-depth: -1: allowed 1 to 1000000"),
    (["play", "{bag}", "--realtime-priority", "200"], "argument --realtime-priority: 200: allowed 0 to 99"),
    (["synth", "{tmp}/negative", "--duration", "-5"], "argument --duration: -5: must be > 0"),
    (["synth", "{tmp}/nan", "--duration", "nan"], "argument --duration: nan: must be finite"),
])
def test_cli_refuses_bad_numbers_before_doing_anything(synth_bag, tmp_path, argv, words):
    argv = [a.format(bag=synth_bag[0], tmp=tmp_path) for a in argv]
    proc = subprocess.run([sys.executable, "-m", "rw_bag", *argv], capture_output=True, text=True, timeout=60)
    assert proc.returncode == 2 and words in proc.stderr, proc.stderr
    assert "Traceback" not in proc.stderr and not list(tmp_path.iterdir())      # no bag made


@pytest.mark.parametrize("argv, words", [
    (["play", "{bag}", "--topics", "/rider/comand"], "topic(s) /rider/comand not in"),
    (["play", "{bag}", "--start-offset", "100"], "--start-offset 100 s is beyond the bag's 3."),
    (["animate", "{bag}", "--still", "999", "--out", "{tmp}/s.png"], "--still 999 s is beyond the run's 3."),
])
def test_cli_refuses_what_the_bag_does_not_hold_in_one_line(synth_bag, tmp_path, argv, words):
    argv = [a.format(bag=synth_bag[0], tmp=tmp_path) for a in argv]
    proc = subprocess.run([sys.executable, "-m", "rw_bag", *argv], capture_output=True, text=True,
                          timeout=120)
    assert proc.returncode == 2, proc.stderr
    assert words in proc.stderr and len(proc.stderr.strip().splitlines()) == 1, proc.stderr


def _plain(value):
    """Decoded mcap_ros2 message -> nested dicts and lists (for comparing two decodes)."""
    slots = getattr(type(value), "__slots__", None)
    if slots:
        return {name: _plain(getattr(value, name)) for name in slots}
    if hasattr(value, "__dict__"):
        return {k: _plain(v) for k, v in vars(value).items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    return value


def test_compiled_decoders_decode_exactly_as_mcap_ros2_does(synth_bag, tmp_path):
    _rosbags_run(tmp_path / "rb", 20)      # rosbags-serialised messages too
    for path in (synth_bag[0], tmp_path / "rb"):
        bag = open_bag(path)
        messages = [m for i, m in enumerate(bag.messages()) if i % 7 == 0]
        fast = [_plain(bag.decode(m)) for m in messages]
        stock = [_plain(bag.decode_mcap_ros2(m)) for m in messages]
        assert fast == stock and len({m.topic for m in messages}) >= 4
        assert all(bag._compiled[m.schema.id] is not None for m in messages)


def test_compiled_decoder_handles_every_field_kind(tmp_path):
    """Arrays of every primitive, bounded and fixed arrays, nested sequences, empty messages."""
    from mcap_ros2._dynamic import serialize_dynamic

    from rw_bag.cdr_compiled import compile_decoder
    from test_columns import BASE as value
    from test_columns import TEXT as text
    encode = serialize_dynamic("pkg/msg/Outer", text)["pkg/msg/Outer"]
    decode = compile_decoder("pkg/msg/Outer", text)
    other = {**value, "f": ["x", "q", "yz", "w"], "n": "other"}
    for v in (value, other, value):          # repeated string arrays come from the cache
        decoded = decode(encode(v))
        assert _plain(decoded) == v
    decoded.f.append("mutated")              # a caller's change does not reach the cache
    assert _plain(decode(encode(value)))["f"] == value["f"]


def test_a_bag_without_controller_status_is_refused_with_the_topics_it_has(tmp_path):
    from rw_bag.writer import BagWriter
    with BagWriter(tmp_path / "clock_only") as bag:
        bag.add_topic("/clock", "rosgraph_msgs/msg/Clock")
        bag.write("/clock", b"\x00\x01\x00\x00" + bytes(8), 1)
    with pytest.raises(BagError) as err:
        extract_run(open_bag(tmp_path / "clock_only"))
    assert "clock_only: no /controller/status messages" in str(err.value) and "['/clock']" in str(err.value)
