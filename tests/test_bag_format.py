"""rosbag2 (Jazzy) MCAP format of rw_bag.writer, checked against rosbag2's own rules and
against independent readers (mcap, mcap_ros2, rosbags). No ROS processes: pure files."""

import os
import pathlib
import subprocess
import sys

import pytest
import yaml
from mcap.reader import make_reader
from mcap.records import Chunk, Metadata
from mcap.stream_reader import StreamReader
from mcap_ros2.reader import read_ros2_messages
from rosbags.highlevel import AnyReader
from rosbags.rosbag2 import Reader as RosbagsReader

from rw_bag import msgdefs
from helpers.bag_checks import RW_TYPES, typestore
from rw_bag.writer import ROSBAG2_CHUNK_SIZE_B, BagWriter, qos_profile

STORE = typestore()


def _fake_prefix(root: pathlib.Path, package: str, msgs: dict) -> None:
    (root / "share/ament_index/resource_index/packages").mkdir(parents=True, exist_ok=True)
    (root / "share/ament_index/resource_index/packages" / package).write_text("")
    (root / "share" / package / "msg").mkdir(parents=True)
    for name, text in msgs.items():
        (root / "share" / package / "msg" / f"{name}.msg").write_text(text)


@pytest.fixture
def fake_ament(tmp_path, monkeypatch):
    def make(package, msgs):
        _fake_prefix(tmp_path / "prefix", package, msgs)
        monkeypatch.setenv("AMENT_PREFIX_PATH", str(tmp_path / "prefix"))
        msgdefs.share_dir.cache_clear()
    yield make
    msgdefs.share_dir.cache_clear()


def test_schema_text_reproduces_rosbag2_unit_test_ground_truth(fake_ament):
    # rosbag2@jazzy test_local_message_definition_source.cpp: ComplexMsg -> BasicMsg
    fake_ament("rosbag2_test_msgdefs",
               {"BasicMsg": "float32 c\n", "ComplexMsg": "rosbag2_test_msgdefs/BasicMsg b\n"})
    expected = ("rosbag2_test_msgdefs/BasicMsg b\n\n" + "=" * 80
                + "\nMSG: rosbag2_test_msgdefs/BasicMsg\nfloat32 c\n")
    assert msgdefs.full_text("rosbag2_test_msgdefs/msg/ComplexMsg") == expected


def test_schema_dependencies_depth_first_alphabetical_once(fake_ament):
    fake_ament("pkg", {
        "Top": "# uses pkg/Ignored only in a comment\npkg/Zed z\npkg/Alpha a\nAlpha[2] again\nuint8 K=1\n",
        "Alpha": "pkg/Leaf leaf\n", "Zed": "pkg/Leaf leaf\nfloat64 v\n", "Leaf": "int32 x\n"})
    text = msgdefs.full_text("pkg/msg/Top")
    names = [line for line in text.splitlines() if line.startswith("MSG: ")]
    assert names == ["MSG: pkg/Alpha", "MSG: pkg/Leaf", "MSG: pkg/Zed"]
    assert text.startswith("# uses pkg/Ignored")
    assert f"\n\n{'=' * 80}\nMSG: pkg/Leaf\nint32 x\n" in text


@pytest.mark.parametrize("name", RW_TYPES)
def test_type_hash_equals_rosbags_rihs01(name):
    assert msgdefs.type_hash(f"rw_interfaces/msg/{name}") == STORE.hash_rihs01(f"rw_interfaces/msg/{name}")


def _ground_truth(i):
    cls = STORE.types["rw_interfaces/msg/GroundTruth"]
    msg = _default(cls)
    msg.sequence = i
    msg.plant = "motorcycle"
    msg.positions = __import__("numpy").arange(19, dtype=float) * i
    msg.position_names = [f"q{k}" for k in range(19)]
    msg.roll_rad = 0.001 * i
    return msg


def _default(cls):
    """A message of ``cls`` with zero/empty fields, built from rosbags' field definitions."""
    import numpy as np
    values = {}
    for name, (kind, arg) in STORE.fielddefs[cls.__msgtype__][1]:
        values[name] = _zero(kind, arg, np)
    return cls(**values)


def _zero(kind, arg, np):
    if kind == 1:        # base type
        return {"string": "", "bool": False}.get(arg[0], 0.0 if arg[0].startswith("float") else 0)
    if kind == 2:        # name of a message type
        return _default(STORE.types[arg])
    sub_kind, sub_arg = arg[0]
    length = arg[1] if kind == 3 else 0
    if sub_kind == 1 and sub_arg[0] != "string":
        dtype = {"float64": np.float64, "float32": np.float32, "uint8": np.uint8, "bool": np.bool_}.get(
            sub_arg[0], np.int64)
        return np.zeros(length, dtype=dtype)
    return [_zero(sub_kind, sub_arg, np) for _ in range(length)]


@pytest.fixture(scope="module")
def written_bag(tmp_path_factory):
    bag_dir = tmp_path_factory.mktemp("w") / "run_a"
    clock_cls = STORE.types["rosgraph_msgs/msg/Clock"]
    time_cls = STORE.types["builtin_interfaces/msg/Time"]
    sent = {"/vehicle/ground_truth": [], "/clock": []}
    with BagWriter(bag_dir) as bag:
        bag.add_topic("/vehicle/ground_truth", "rw_interfaces/msg/GroundTruth", [qos_profile()])
        bag.add_topic("/clock", "rosgraph_msgs/msg/Clock", [qos_profile(reliability="best_effort")])
        for i in range(2500):      # ~3 MB: several 768 KiB chunks
            data = STORE.serialize_cdr(_ground_truth(i), "rw_interfaces/msg/GroundTruth")
            log_ns = 1_000_000_000 + 2_000_000 * i
            bag.write("/vehicle/ground_truth", data, log_ns, log_ns - 1_000_000)
            sent["/vehicle/ground_truth"].append(data)
            if i % 2 == 0:
                clk = STORE.serialize_cdr(clock_cls(clock=time_cls(sec=i, nanosec=7)),
                                          "rosgraph_msgs/msg/Clock")
                bag.write("/clock", clk, 1_000_000_000 + 2_000_000 * i + 1)
                sent["/clock"].append(clk)
    return bag_dir, sent


def test_layout_and_header(written_bag):
    bag_dir, _ = written_bag
    assert sorted(p.name for p in bag_dir.iterdir()) == ["metadata.yaml", "run_a_0.mcap"]
    with open(bag_dir / "run_a_0.mcap", "rb") as f:
        reader = make_reader(f)
        assert reader.get_header().profile == "ros2"
        summary = reader.get_summary()
    schemas = {s.name: s for s in summary.schemas.values()}
    assert set(schemas) == {"rw_interfaces/msg/GroundTruth", "rosgraph_msgs/msg/Clock"}
    assert all(s.encoding == "ros2msg" for s in schemas.values())
    gt_type = "rw_interfaces/msg/GroundTruth"
    assert schemas[gt_type].data.decode() == msgdefs.full_text(gt_type)
    for channel in summary.channels.values():
        assert channel.message_encoding == "cdr"
        profiles = yaml.safe_load(channel.metadata["offered_qos_profiles"])
        assert isinstance(profiles, list) and profiles[0]["reliability"] in ("reliable", "best_effort")
        assert profiles[0]["history"] == "unknown"
        assert profiles[0]["deadline"] == {"sec": 9223372036, "nsec": 854775807}
        expected_hash = STORE.hash_rihs01(schemas_by_id(summary)[channel.schema_id])
        assert channel.metadata["topic_type_hash"] == expected_hash


def schemas_by_id(summary):
    return {i: s.name for i, s in summary.schemas.items()}


def test_chunks_uncompressed_768k_and_metadata_records_at_open_and_close(written_bag):
    bag_dir, sent = written_bag
    chunks, metas = [], []
    with open(bag_dir / "run_a_0.mcap", "rb") as f:
        for record in StreamReader(f, emit_chunks=True).records:
            if isinstance(record, Chunk):
                chunks.append(record)
            elif isinstance(record, Metadata):
                metas.append(record)
    largest = max(len(d) for d in sent["/vehicle/ground_truth"]) + 100   # one message past the limit
    assert len(chunks) >= 3
    assert all(c.compression == "" for c in chunks)
    assert all(c.uncompressed_size <= ROSBAG2_CHUNK_SIZE_B + largest for c in chunks)
    assert [m.name for m in metas] == ["rosbag2", "rosbag2"]
    first, last = (yaml.safe_load(m.metadata["serialized_metadata"]) for m in metas)
    assert first["message_count"] == 0 and first["version"] == 9
    assert last["message_count"] == sum(len(v) for v in sent.values())
    assert last["ros_distro"] == "jazzy"


def test_messages_times_sequence_and_bytes(written_bag):
    bag_dir, sent = written_bag
    with open(bag_dir / "run_a_0.mcap", "rb") as f:
        got = {"/vehicle/ground_truth": [], "/clock": []}
        for _, channel, message in make_reader(f).iter_messages():
            got[channel.topic].append(message)
    gt = got["/vehicle/ground_truth"]
    assert [m.data for m in gt] == sent["/vehicle/ground_truth"]
    assert [m.data for m in got["/clock"]] == sent["/clock"]
    assert all(m.sequence == 0 for m in gt)
    assert gt[3].log_time == 1_006_000_000 and gt[3].publish_time == 1_005_000_000


def test_metadata_yaml_v9_parsed_by_rosbags_and_all_messages_decode(written_bag):
    bag_dir, sent = written_bag
    meta = yaml.safe_load((bag_dir / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert meta["version"] == 9 and meta["storage_identifier"] == "mcap"
    qos = meta["topics_with_message_count"][0]["topic_metadata"]["offered_qos_profiles"]
    assert isinstance(qos, list) and qos[0]["reliability"] == "reliable"     # v9: list of string enums
    with RosbagsReader(bag_dir) as reader:
        counts = {c.topic: c.msgcount for c in reader.connections}
        assert counts == {t: len(v) for t, v in sent.items()}
        assert reader.connections[0].ext.offered_qos_profiles[0].reliability.name == "RELIABLE"
    with AnyReader([bag_dir]) as reader:
        decoded = [reader.deserialize(raw, c.msgtype) for c, _, raw in reader.messages()]
    rolls = sorted(m.roll_rad for m in decoded if hasattr(m, "roll_rad"))
    assert len(decoded) == sum(len(v) for v in sent.values())
    assert rolls[-1] == pytest.approx(0.001 * 2499)


def test_mcap_ros2_decodes_every_message(written_bag):
    bag_dir, sent = written_bag
    msgs = list(read_ros2_messages(str(bag_dir / "run_a_0.mcap")))
    assert len(msgs) == sum(len(v) for v in sent.values())
    gts = [m.ros_msg for m in msgs if m.channel.topic == "/vehicle/ground_truth"]
    assert [m.sequence for m in gts] == list(range(2500))
    assert list(gts[10].positions) == pytest.approx([10.0 * k for k in range(19)])


KILLED_WRITER = r"""
import os, signal, sys
from rw_bag.writer import BagWriter
bag = BagWriter(sys.argv[1], chunk_size_b=4096)
bag.add_topic("/clock", "rosgraph_msgs/msg/Clock")
for i in range(3000):
    bag.write("/clock", b"\x00\x01\x00\x00" + i.to_bytes(4, "little") + b"\x00" * 4, 10 + i)
os.kill(os.getpid(), signal.SIGKILL)
"""


def test_killed_writer_leaves_a_file_readers_can_scan(tmp_path):
    from rw_bag.reader import open_bag
    bag_dir = tmp_path / "killed"
    proc = subprocess.run([sys.executable, "-c", KILLED_WRITER, str(bag_dir)], env=os.environ.copy())
    assert proc.returncode == -9
    assert not (bag_dir / "metadata.yaml").exists()
    bag = open_bag(bag_dir)
    assert bag.info.truncated
    count = bag.info.topics["/clock"].count
    assert 2000 < count < 3000                      # whole chunks survive, the open one is lost
    stamps = [int.from_bytes(m.data[4:8], "little") for m in bag.messages()]
    assert stamps == list(range(count))
