"""Signed states and commands (rw_contract.message_auth, rw_common.signed_topics), without ROS.

The messages are the installed rosidl classes, encoded by rw_common.cdr as the nodes encode
them; the clock is chosen, so every stamp rule is exercised exactly.
"""

import os
import re

import pytest
from rclpy.serialization import deserialize_message
from rw_interfaces.msg import ActuatorCommand, RiderCommand, VehicleState

from rw_common import cdr, messages
from rw_common.cdr import MalformedMessage
from rw_common.command_intake import command_to_judge
from rw_common.config import ConfigError
from rw_common.signed_topics import SignedTopics
from rw_contract.link_auth import write_key
from rw_contract.message_auth import BLOCK_BYTES, CLOCK_SKEW_S, LINK_IDS, MessageSigner, MessageVerifier
from rw_contract.topics import COMMAND, MAX_TAKEN_BYTES, RIDER, STATE
from rw_studies.bringup import KEY_NEW, KEY_NONE, message_key

KEY, OTHER_KEY = bytes(range(32)), bytes(range(1, 33))
WRITER, OTHER_WRITER = bytes(range(16)), bytes(range(100, 116))     # DDS writer GIDs
NOW_US = 1_800_000_000_000_000


def _clock(start_us=NOW_US):
    """A clock in us that advances 1 ms per reading."""
    t = [start_us]

    def now() -> int:
        t[0] += 1000
        return t[0]
    return now


def _unsigned(topic: str) -> bytes:
    """The CDR bytes of a representative message of ``topic``, its signature field empty."""
    if topic == STATE.name:
        msg = messages.fill_vehicle_state(messages.new_vehicle_state(plain=True), _readout(), 7)
        return cdr.codec(VehicleState).encode(msg)
    if topic == COMMAND.name:
        return cdr.codec(ActuatorCommand).encode(ActuatorCommand(sequence=3, state_sequence=2,
                                                                 reaction_wheel_torque_n_m=1.5))
    return cdr.codec(RiderCommand).encode(RiderCommand(steer_angle_demand_rad=0.1, scenario="turn"))


def _readout():
    from rw_sim_node.plants import make_plant
    return make_plant("pendulum", None).sensors()


TOPICS = sorted(LINK_IDS)


@pytest.mark.parametrize("topic", TOPICS)
def test_a_signed_message_passes_once_and_decodes_as_it_was(topic):
    data = _unsigned(topic)
    signed = MessageSigner(KEY, topic, WRITER, _clock()).sign(data)
    assert len(signed) == len(data) + BLOCK_BYTES and len(signed) % 4 == 0
    verifier = MessageVerifier(KEY, topic, _clock())
    assert verifier.refusal(signed, WRITER) == ""
    assert verifier.refusal(signed, WRITER) == "replay"               # the same message again
    msg_class = {STATE.name: VehicleState, COMMAND.name: ActuatorCommand, RIDER.name: RiderCommand}[topic]
    plain, ours = deserialize_message(data, msg_class), deserialize_message(signed, msg_class)
    assert len(ours.signature) == BLOCK_BYTES and ours.signature[0] == LINK_IDS[topic]
    assert cdr.codec(msg_class).decode(signed).signature == bytes(ours.signature) == signed[-BLOCK_BYTES:]
    ours.signature = plain.signature
    assert ours == plain                                       # rclpy reads the other fields unchanged


@pytest.mark.parametrize("topic", TOPICS)
def test_every_changed_byte_is_refused(topic):
    """Flip each byte of a signed message in turn: no version passes (each one to a fresh receiver)."""
    signed = MessageSigner(KEY, topic, WRITER, _clock()).sign(_unsigned(topic))
    passed = []
    for k in range(len(signed)):
        forged = bytearray(signed)
        forged[k] ^= 0x01
        if MessageVerifier(KEY, topic, _clock()).refusal(bytes(forged), WRITER) == "":
            passed.append(k)
    assert passed == []


def test_unsigned_foreign_key_other_writer_other_topic_and_old_messages_are_refused_by_cause():
    data = _unsigned(COMMAND.name)
    verifier = MessageVerifier(KEY, COMMAND.name, _clock())
    assert verifier.refusal(data, WRITER) == "unsigned"
    foreign = MessageSigner(OTHER_KEY, COMMAND.name, WRITER, _clock()).sign(data)
    assert verifier.refusal(foreign, WRITER) == "signature"
    signed = MessageSigner(KEY, COMMAND.name, WRITER, _clock()).sign(data)
    assert verifier.refusal(signed, OTHER_WRITER) == "signature"      # relayed or replayed by another writer
    assert verifier.refusal(MessageSigner(KEY, STATE.name, WRITER, _clock()).sign(data), WRITER) == "link_id"
    old = _clock(NOW_US - round((CLOCK_SKEW_S + 1.0) * 1e6))
    assert verifier.refusal(MessageSigner(KEY, COMMAND.name, WRITER, old).sign(data), WRITER) == "replay"
    assert verifier.refusal(data[:8], WRITER) == "unsigned"
    assert verifier.refusal(signed, WRITER) == ""           # no refusal above moved the newest stamp


def test_each_writers_stamps_must_increase_and_two_writers_do_not_refuse_each_other():
    data, clock = _unsigned(COMMAND.name), _clock()
    first = MessageSigner(KEY, COMMAND.name, WRITER, clock)
    second = MessageSigner(KEY, COMMAND.name, OTHER_WRITER, clock)
    early, late = first.sign(data), second.sign(data)
    verifier = MessageVerifier(KEY, COMMAND.name, _clock())
    assert verifier.refusal(late, OTHER_WRITER) == "" and verifier.refusal(early, WRITER) == ""
    newer = first.sign(data)
    assert verifier.refusal(newer, WRITER) == "" and verifier.refusal(early, WRITER) == "replay"
    assert verifier.refusal(newer, OTHER_WRITER) == "signature"       # the same bytes from another writer


@pytest.mark.parametrize("before_s, cause", [(CLOCK_SKEW_S + 0.5, "replay"), (CLOCK_SKEW_S - 0.5, "")])
def test_a_message_signed_before_the_receiver_started_is_a_replay(before_s, cause):
    """Beyond the hosts' clock skew before the receiver was made: stale (a recording); within it: taken."""
    signed = MessageSigner(KEY, RIDER.name, WRITER, _clock(NOW_US - round(before_s * 1e6))).sign(
        _unsigned(RIDER.name))
    assert MessageVerifier(KEY, RIDER.name, _clock()).refusal(signed, WRITER) == cause


def test_a_message_to_sign_must_end_with_an_empty_signature_and_a_writer_has_a_gid():
    data = _unsigned(RIDER.name)
    for bad in (data[:-1], data[:-4] + bytes([1, 0, 0, 0])):
        with pytest.raises(ValueError, match="empty signature"):
            MessageSigner(KEY, RIDER.name, WRITER).sign(bad)
    with pytest.raises(ValueError, match="16 bytes"):
        MessageSigner(KEY, RIDER.name, WRITER[:8])


def _key_file(tmp_path, mode=0o600):
    path = write_key(tmp_path / "graph.key")
    os.chmod(path, mode)
    return str(path)


COMMANDS = cdr.codec(ActuatorCommand)


def test_the_door_counts_every_refusal_and_says_each_cause_once(tmp_path):
    said = []
    node = SignedTopics(_key_file(tmp_path), "sim_node", "package://x.yaml",
                        lambda kind, text: said.append((kind, text)))
    data = _unsigned(COMMAND.name)
    assert all(node.take(COMMAND.name, data, OTHER_WRITER, COMMANDS, lambda: "/intruder") is None
               for _ in range(3))
    signed = node.signer(COMMAND.name, lambda: WRITER)(data)
    taken = node.take(COMMAND.name, signed, WRITER, COMMANDS, lambda: "/controller_node")
    assert (taken.sequence, taken.reaction_wheel_torque_n_m, len(taken.signature)) == (3, 1.5, BLOCK_BYTES)
    assert node.take(COMMAND.name, signed, WRITER, COMMANDS, lambda: "/intruder") is None      # replayed
    short = node.signer(COMMAND.name, lambda: WRITER)(data[:12] + data[-4:])  # signed, yet not a command
    assert node.take(COMMAND.name, short, WRITER, COMMANDS, lambda: "/controller_node") is None
    assert node.refused() == 5 and node.counts[(COMMAND.name, "unsigned")] == 3
    told = "message_key_file is set); counted, not logged again for this publisher"
    assert said[:2] == [("signature", f"refused {COMMAND.name} messages: {cause} (from /intruder; {told}")
                        for cause in ("unsigned", "replay")]
    kind, text = said[2]
    assert kind == "malformed" and re.fullmatch(
        rf"refused {COMMAND.name} messages: malformed \(from /controller_node; {len(short)} bytes are not "
        r"a rw_interfaces/ActuatorCommand \(\w+: .+\)\); counted, not logged again for this publisher", text)
    huge = node.signer(COMMAND.name, lambda: WRITER)(data[:-4] + bytes(COMMAND.max_bytes) + data[-4:])
    assert node.take(COMMAND.name, huge, WRITER, COMMANDS, lambda: "/controller_node") is None
    assert len(said) == 3, "a second malformed message of this writer is not said again"
    assert node.text() == (f"6 refused for their signatures or bytes ({COMMAND.name} malformed 2, "
                           f"{COMMAND.name} replay 1, {COMMAND.name} unsigned 3)")
    assert node.summary() == {"signed": True, "refused_signatures": 4, "refused_malformed": 2}


@pytest.mark.parametrize("topic, msg_class", [(COMMAND, ActuatorCommand), (STATE, VehicleState)])
def test_a_message_above_its_topics_size_limit_is_refused_before_its_signature_or_bytes_are_read(
        tmp_path, topic, msg_class):
    said = []
    node = SignedTopics(_key_file(tmp_path), "sim_node", "package://x.yaml",
                        lambda kind, text: said.append(text))
    data, limit = _unsigned(topic.name), MAX_TAKEN_BYTES[topic.name]
    assert limit == topic.max_bytes and len(data) + BLOCK_BYTES < limit
    room = limit - len(data) - BLOCK_BYTES
    for extra, taken in ((room, True), (room + 4, False)):       # 4: the next whole word
        # a message followed by padding its decoder ignores, then signed: valid but for its size
        signed = node.signer(topic.name, lambda: WRITER)(data[:-4] + bytes(extra) + data[-4:])
        assert len(signed) == limit + 4 * (not taken)
        got = node.take(topic.name, signed, WRITER, cdr.codec(msg_class), lambda: "/ctl")
        assert (got is not None) == taken
    assert said == [f"refused {topic.name} messages: malformed (from /ctl; {limit + 4} bytes, above the "
                    f"{limit} taken on {topic.name}); counted, not logged again for this publisher"]


def test_without_a_key_nothing_is_signed_and_only_bytes_that_do_not_decode_are_refused():
    """Unsigned, a short message (an intruder's, or one of a bag recorded before the signature
    field) is refused as malformed: it once stopped the node with the decoder's struct.error.
    """
    node = SignedTopics("", "sim_node", "package://x.yaml", lambda kind, text: None)
    data = _unsigned(COMMAND.name)

    def no_gid():
        raise AssertionError("the writer's GID is not needed unsigned")
    assert node.signer(COMMAND.name, no_gid)(data) is data
    assert node.take(COMMAND.name, data, WRITER, COMMANDS, str).sequence == 3
    for short in (data[:4], data[:20], data[:-4]):
        with pytest.raises(MalformedMessage, match=f"{len(short)} bytes are not a "):
            COMMANDS.from_bytes(short)
        assert node.take(COMMAND.name, short, WRITER, COMMANDS, str) is None
    assert node.text() == f"3 refused for their signatures or bytes ({COMMAND.name} malformed 3); signing off"


@pytest.mark.parametrize("sec, nanosec, usable", [
    (0, 0, True), (2 ** 31 - 3, 0, True), (2 ** 31 - 2, 0, False), (-1, 0, False), (5, 10 ** 9, False)])
def test_a_clock_reading_whose_time_ahead_is_no_stamp_is_refused_as_malformed(sec, nanosec, usable):
    """The rider stamps its command lead_s after the reading: that must still be an int32 time."""
    from rosgraph_msgs.msg import Clock
    clock = Clock()
    clock.clock.sec, clock.clock.nanosec = sec, nanosec
    node = SignedTopics("", "rider_node", "package://r.yaml", lambda kind, text: None)
    taken = node.take("/clock", cdr.codec(Clock).encode(clock), WRITER, cdr.codec(Clock), str,
                      lambda m: messages.stamp_fits(m.clock, 0.002))
    assert (taken is not None) == usable and node.summary()["refused_malformed"] == (not usable)


@pytest.mark.parametrize("mode, words", [(0o600, None), (0o644, ["accessible to others", "chmod 600"])])
def test_an_unusable_key_file_is_refused_naming_the_parameter(tmp_path, mode, words):
    path = _key_file(tmp_path, mode)
    if words is None:
        assert SignedTopics(path, "rider_node", "package://r.yaml", print).signed
        return
    with pytest.raises(ConfigError) as err:
        SignedTopics(path, "rider_node", "package://r.yaml", print)
    for word in ["node rider_node", "parameter message_key_file", path, "package://r.yaml", *words]:
        assert word in str(err.value)


def test_a_run_gets_a_new_private_key_none_or_the_file_given(tmp_path):
    path = message_key(KEY_NEW, tmp_path / "run")
    first = open(path).read()
    assert os.stat(path).st_mode & 0o777 == 0o600 and len(first.strip()) == 64
    assert message_key(KEY_NEW, tmp_path / "run") == path and open(path).read() != first   # a rerun: new
    assert message_key(KEY_NONE, tmp_path) == ""
    assert message_key(path, tmp_path) == path
    with pytest.raises(ConfigError, match="message_key_file: .*not found"):
        message_key(str(tmp_path / "missing.key"), tmp_path)


def _intake(door, gate, data, gid, now_s=0.0):
    foreign = []
    msg = command_to_judge(gate, door, COMMANDS, data, gid, now_s, gid.hex, lambda: foreign.append(gid))
    return msg, foreign


def test_junk_under_the_owners_gid_spends_none_of_its_rate_budget_when_signed(tmp_path):
    """A participant that took the owner's GID cannot sign: its commands are refused for their
    signature before the rate limit, so the owner's next command still gets through."""
    from rw_common.command_gate import CommandGate, GateConfig
    from rw_common.command_guard import TorqueLimits
    door = SignedTopics(_key_file(tmp_path), "sim_node", "package://x.yaml", lambda kind, text: None)
    gate = CommandGate(TorqueLimits(500.0, 100.0, 2000.0), GateConfig(16, 3, rate_hz=1000.0, burst=5.0))
    sign = door.signer(COMMAND.name, lambda: WRITER)
    first, _ = _intake(door, gate, sign(_unsigned(COMMAND.name)), WRITER)
    gate.judge(WRITER, first.sequence, messages.torques(first))             # the owner claims the actuators
    assert gate.owner == WRITER
    junk = _unsigned(COMMAND.name)
    assert all(_intake(door, gate, junk, WRITER)[0] is None for _ in range(100))   # at one instant
    assert door.counts[(COMMAND.name, "unsigned")] == 100 and gate.counts["rate"] == 0
    real, _ = _intake(door, gate, sign(_unsigned(COMMAND.name)), WRITER)
    assert real is not None and real.sequence == 3
    other, foreign = _intake(door, gate, junk, OTHER_WRITER)
    assert other is None and foreign == [OTHER_WRITER] and gate.counts["source"] == 1   # unread


def test_unsigned_a_flood_from_the_owner_is_dropped_by_its_rate_before_it_is_decoded():
    from rw_common.command_gate import CommandGate, GateConfig
    from rw_common.command_guard import TorqueLimits
    door = SignedTopics("", "sim_node", "package://x.yaml", lambda kind, text: None)
    gate = CommandGate(TorqueLimits(500.0, 100.0, 2000.0), GateConfig(16, 3, rate_hz=1000.0, burst=5.0))
    short = _unsigned(COMMAND.name)[:20]                  # would be refused as malformed if decoded
    taken = [_intake(door, gate, short, WRITER)[0] for _ in range(50)]
    assert taken == [None] * 50 and gate.counts["rate"] == 45
    assert door.counts[(COMMAND.name, "malformed")] == 5                  # the burst alone was decoded
    assert _intake(door, gate, _unsigned(COMMAND.name), WRITER, now_s=1.0)[0].sequence == 3    # refilled
