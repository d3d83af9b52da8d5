"""Fault injection on the command path: forged and flooding publishers against the real graph.

An intruder (tests/helpers/injector.py, a publisher of its own on the contract's topics) runs
beside the simulator, controller and rider. Lock-step is deterministic, so an attack that
the plant refuses leaves every state exactly as in a run without it; the intruder is refused,
counted and named once in the simulator's log, and the bag holds every message.
"""

import json
import os
import re
import sys

import pytest

from rw_studies.bringup import KEY_NEW, KEY_NONE, GraphOptions, NodeSpec, message_key
from rw_studies.graph import graph_specs, run_graph

DURATION_S = 1.0
STATES = 500                       # DURATION_S at the 500 Hz control rate (package://rw_sim_node/config/sim_node.yaml)
TIMEOUT_S = 120.0
U64_MAX = 2 ** 64 - 1
RIDER_RATE_HZ = 500.0              # package://rw_rider_node/config/rider_node.yaml rate_hz


# how a refusal names the intruder: by its node, or by GID alone while its node is not yet discovered
INTRUDER = r"(/intruder|a publisher whose node is not yet discovered) \(GID [0-9a-f]{32}\)"


def _named_once(log: str, prefix: str) -> bool:
    """True when ``log`` names the intruder once after ``prefix`` (by node name or GID)."""
    return len(re.findall(re.escape(prefix) + INTRUDER, log)) == 1


def _owns(log: str, what: str, node: str) -> bool:
    """True when ``log`` says ``node`` owns ``what``: by name, or by GID alone while its node is
    not yet discovered (the real writers' first messages can come before discovery names them)."""
    return re.search(rf"owner of {re.escape(what)}: ({re.escape(node)}|a publisher whose node is not yet "
                     r"discovered) \(GID", log) is not None


@pytest.fixture(autouse=True)
def probe_env(monkeypatch, repo_root):
    monkeypatch.setenv("PYTHONPATH", f"{repo_root / 'tests'}:{os.environ.get('PYTHONPATH', '')}")


def _run(tmp_path, tag, attacks=(), clock_mode="lockstep", bag="", at_state=100, signed=False):
    """One graph run (pendulum, zero_ref) with a state probe and, given attacks, the injector.

    ``signed``: the graph's nodes share a new message key (the injector has none).
    """
    out, stats, report = (tmp_path / f"{name}_{tag}.json" for name in ("probe", "stats", "injector"))
    key = message_key(KEY_NEW if signed else KEY_NONE, tmp_path / f"key_{tag}")
    opt = GraphOptions(vehicle="pendulum", mode="zero_ref", scenario="pendulum_hold", clock_mode=clock_mode,
                       duration_s=DURATION_S, stats_path=str(stats), bag_name=bag, bag_dir=str(tmp_path),
                       message_key_file=key, extra={"sim_node": {"progress_period_s": "0.0"}})
    # the probe is a reliable reader: it matches a lock-step plant only
    lockstep = clock_mode == "lockstep"
    extra = [NodeSpec("state_probe", "", "", subscriptions={"/vehicle/state": 1, "/actuator/command": 1},
                      argv=(sys.executable, "-m", "helpers.state_probe", str(out)))] if lockstep else []
    if attacks:
        extra.append(NodeSpec("intruder", "", "", subscriptions={"/vehicle/state": 2 if lockstep else 1},
                              argv=(sys.executable, "-m", "helpers.injector", str(report),
                                    "--at-state", str(at_state), *attacks)))
    result = run_graph(graph_specs(opt) + extra, tmp_path / f"logs_{tag}", TIMEOUT_S)
    assert result.ok, (result.exit_codes, result.forced)
    sim_log = (result.log_dir / "sim_node.log").read_text()
    (tmp_path / f"controller_{tag}.log").write_text((result.log_dir / "controller_node.log").read_text())
    (tmp_path / f"rider_{tag}.log").write_text((result.log_dir / "rider_node.log").read_text())
    injected = json.loads(report.read_text())["sent"] if attacks else {}
    probe = json.loads(out.read_text()) if lockstep else None
    return probe, json.loads(stats.read_text()), sim_log, injected


@pytest.fixture(scope="module")
def clean_run(tmp_path_factory, repo_root):
    os.environ["PYTHONPATH"] = f"{repo_root / 'tests'}:{os.environ.get('PYTHONPATH', '')}"
    return _run(tmp_path_factory.mktemp("clean"), "clean")


@pytest.mark.parametrize("attack", [
    f"command:{U64_MAX}:{U64_MAX}:0",          # the newest state_sequence: used to stop lock-step for good
    "command:1000000:next:1e300:5",            # ahead of the controller's numbers, answering the next state
    "flood:1400:0.5",                          # a command flood from one publisher
], ids=["state_sequence_2^64-1", "ahead_1e300", "flood_1.4kHz"])
def test_a_forged_command_changes_nothing_in_lockstep(tmp_path, clean_run, attack):
    reference, _, _, _ = clean_run
    probe, stats, sim_log, injected = _run(tmp_path, "attack", [attack])
    assert [s[0] for s in probe["states"]] == list(range(1, STATES + 1))
    assert probe["states"] == reference["states"]            # bit for bit: the controller kept control
    assert stats["lockstep_timeouts"] == 0 and stats["stale_command_periods"] == 0, stats
    # every command that reached the plant beyond the controller's one per state was the intruder's, refused
    assert stats["refused_source_commands"] == stats["commands_received"] - STATES > 0, (stats, injected)
    assert stats["refused_source_commands"] <= sum(injected.values())
    assert stats["refused_sources"] == 1 and stats["hand_overs"] == 0
    assert _named_once(sim_log, "refused commands from "), sim_log[-3000:]
    assert _owns(sim_log, "the actuators", "/controller_node")


@pytest.mark.parametrize("attack", [f"state:{U64_MAX}", "state:1"], ids=["numbered_2^64-1", "numbered_1"])
def test_a_forged_state_changes_nothing_in_lockstep(tmp_path, clean_run, attack):
    """A state numbered 2^64-1 once locked every real one out; one numbered 1 restarted the controller.

    Now the controller takes states from their owner, the simulator, alone: the intruder's is
    refused whatever it carries, and the intruder named once.
    """
    reference, _, _, _ = clean_run
    probe, stats, _, injected = _run(tmp_path, "state", [attack])
    assert injected == {attack: 1}
    assert len(probe["states"]) == STATES + 1                 # the probe saw the forgery too
    assert [s for s in probe["states"] if s in reference["states"]] == reference["states"]
    assert probe["commands"] == reference["commands"]        # bit for bit: answers to the real states only
    assert stats["lockstep_timeouts"] == 0, stats
    log = (tmp_path / "controller_state.log").read_text()
    assert _owns(log, "/vehicle/state", "/sim_node"), log[-3000:]
    assert _named_once(log, "refused states from "), log[-3000:]
    assert "1 rejected messages" in log and "0 plant restarts" in log, log[-3000:]


@pytest.mark.parametrize("attack", ["clock:100000.0", "clock:+0.05"], ids=["far_ahead", "within_window"])
def test_a_second_clock_publisher_moves_nothing(tmp_path, clean_run, attack):
    """One /clock reading of an intruder: 1e5 s ahead (it once moved the rider's next publication
    there: lock-step then crawled), or 0.05 s ahead, within the rider's clock window, where it
    moved the rider's grid and the real readings were refused as older. The graph's rider now
    takes its clock from the simulator's states (clock_source state; the /clock owner rules are
    tests/test_nodes.py's): every state and command as without the reading, nothing to refuse."""
    reference, _, _, _ = clean_run
    probe, stats, _, injected = _run(tmp_path, "clock", [attack])
    assert injected == {attack: 1}
    assert probe["states"] == reference["states"] and probe["commands"] == reference["commands"]
    assert stats["lockstep_timeouts"] == 0, stats
    log = (tmp_path / "rider_clock.log").read_text()
    assert _owns(log, "/vehicle/state", "/sim_node") and "[WARN]" not in log, log[-3000:]
    assert "0 /vehicle/state readings refused, 0 of other publishers" in log, log[-3000:]
    controller_log = (tmp_path / "controller_clock.log").read_text()
    assert "0 stale-rider answers" in controller_log, controller_log[-3000:]


@pytest.mark.parametrize("attack", ["rider:100000.0", "rider:+0.05:5"],
                         ids=["stamped_1e5_s", "stamped_in_force"])
def test_a_second_rider_publisher_steers_nothing_and_locks_nobody_out(tmp_path, clean_run, attack):
    """Rider commands of an intruder, 0.3 rad of steer demand: stamped 1e5 s ahead (once it locked
    every real one out), or 0.05 s ahead of the newest state, within the stamps a rider may lead
    by, where they were taken and in force and the real rider's were refused as older. The
    controller takes its rider commands from their owner alone: every state and command as without."""
    reference, _, _, _ = clean_run
    probe, stats, _, injected = _run(tmp_path, "rider", [attack])
    assert injected == {attack: int(attack.split(":")[2]) if attack.count(":") == 2 else 1}
    assert probe["states"] == reference["states"] and probe["commands"] == reference["commands"]
    assert stats["lockstep_timeouts"] == 0
    log = (tmp_path / "controller_rider.log").read_text()
    assert _owns(log, "/rider/command", "/rider_node"), log[-3000:]
    assert _named_once(log, "refused rider commands from "), log[-3000:]
    assert f"{injected[attack]} rejected messages" in log and "0 stale-rider answers" in log, log[-3000:]


FORGED_AT_START = ("command:1:0:5.0:20", "rider:0.004:5")   # answering state 0; stamped at 0.004 s
FORGED_COMMAND = [0, 5.0, 0.0, 0.0]                            # as the state probe records it


def test_with_the_graph_signed_a_forger_first_on_the_topics_takes_nothing(tmp_path, clean_run):
    """Commands and rider commands of an intruder sent before the controller's first answer.

    By publisher GID alone the first to send owns a stream, so an intruder faster than the
    controller could take the actuators. With the graph's nodes signing (message_key_file)
    each unsigned message is refused before ownership is decided: the controller and the rider
    own their streams, and every state is bit for bit the unsigned clean run's.
    """
    reference, _, _, _ = clean_run
    probe, stats, sim_log, injected = _run(tmp_path, "first", FORGED_AT_START, at_state=0, signed=True)
    assert injected == {FORGED_AT_START[0]: 20, FORGED_AT_START[1]: 5}
    assert probe["states"] == reference["states"]
    assert [c for c in probe["commands"] if c != FORGED_COMMAND] == reference["commands"]
    assert stats["refused_signatures"] == stats["commands_received"] - STATES == 20, stats
    assert stats["refused_source_commands"] == 0 and stats["hand_overs"] == 0, stats
    assert stats["lockstep_timeouts"] == 0, stats
    assert _named_once(sim_log, "refused /actuator/command messages: unsigned (from "), sim_log[-3000:]
    assert _owns(sim_log, "the actuators", "/controller_node")
    log = (tmp_path / "controller_first.log").read_text()
    assert _named_once(log, "refused /rider/command messages: unsigned (from "), log[-3000:]
    assert _owns(log, "/rider/command", "/rider_node") and _owns(log, "/vehicle/state", "/sim_node")
    assert "(5 refused for their signatures or bytes (/rider/command unsigned 5))" in log, log[-3000:]
    assert "0 stale-rider answers" in log, log[-3000:]


def test_with_the_graph_signed_a_relayed_and_a_forged_state_are_refused_for_their_signatures(
        tmp_path, clean_run):
    """The newest real state relayed unchanged, then renumbered 1: neither reaches the protocol.

    Both carry the real state's signature. It was made for the simulator's writer, so the relay
    from another writer fails it, and the renumbered bytes fail it too.
    """
    reference, _, _, _ = clean_run
    attacks = ["state:same", "state:1"]
    probe, stats, _, injected = _run(tmp_path, "state_signed", attacks, signed=True)
    rider_log = (tmp_path / "rider_state_signed.log").read_text()           # the rider's clock too
    assert _named_once(rider_log, "refused /vehicle/state messages: signature (from "), rider_log[-3000:]
    assert ("0 /vehicle/state readings refused, 0 of other publishers, 2 refused for their signatures or "
            "bytes (/vehicle/state signature 2)") in rider_log, rider_log[-3000:]
    assert injected == {"state:same": 1, "state:1": 1}
    real = []                                  # the probe's states, the relayed copy and the forgery left out
    for state in probe["states"]:
        if state in reference["states"] and state not in real:
            real.append(state)
    assert real == reference["states"] and len(probe["states"]) == STATES + 2
    assert probe["commands"] == reference["commands"]
    log = (tmp_path / "controller_state_signed.log").read_text()
    assert _named_once(log, "refused /vehicle/state messages: signature (from "), log[-3000:]
    assert "(2 refused for their signatures or bytes (/vehicle/state signature 2))" in log, log[-3000:]
    assert "refused states from" not in log and "0 plant restarts" in log, log[-3000:]


SHORT = ["short:command", "short:rider", "short:state", "short:clock", "clock:2147483647.5"]


def test_messages_too_short_for_their_type_stop_no_node(tmp_path, clean_run):
    """8 bytes on each input topic: the controller's and the rider's decoders once raised
    struct.error in their callbacks, which stopped the node; and a /clock reading of 2^31 - 0.5 s,
    which from the owner of /clock stopped a rider on /clock (its command's stamp, beyond int32
    seconds, does not encode; that refusal is tests/test_message_auth.py's, as the graph's rider
    now reads the states). Each is refused as malformed, named once, and every state and command
    is as without them (unsigned graph).
    """
    reference, _, _, injected_none = clean_run
    probe, stats, _, injected = _run(tmp_path, "short", SHORT)      # every node exits 0
    assert injected == dict.fromkeys(SHORT, 1)
    assert probe["states"] == reference["states"] and probe["commands"] == reference["commands"]
    assert stats["lockstep_timeouts"] == 0 and stats["refused_malformed"] == 0, stats   # another's: unread
    log = (tmp_path / "controller_short.log").read_text()
    for topic in ("/vehicle/state", "/rider/command"):
        assert _named_once(log, f"refused {topic} messages: malformed (from "), log[-3000:]
    assert "(/rider/command malformed 1, /vehicle/state malformed 1); signing off)" in log, log[-3000:]
    rider_log = (tmp_path / "rider_short.log").read_text()
    assert "(/vehicle/state malformed 1); signing off" in rider_log, rider_log[-3000:]
    assert _named_once(rider_log, "refused /vehicle/state messages: malformed (from "), rider_log[-3000:]


def test_the_bag_keeps_every_message_of_an_attacked_run(tmp_path, clean_run):
    """The recorder takes the intruder's commands as well as the controller's: nothing lost."""
    from rw_bag.reader import open_bag

    attack = f"command:{U64_MAX - 2}:{U64_MAX}:0:3"
    probe, stats, _, injected = _run(tmp_path, "bag", [attack], bag="attacked")
    counts = {name: topic.count for name, topic in open_bag(tmp_path / "attacked").info.topics.items()}
    assert counts["/vehicle/state"] == STATES
    assert counts["/actuator/command"] == STATES + 3 == len(probe["commands"])
    assert counts["/controller/status"] == STATES
    assert stats["refused_source_commands"] == 3 == sum(injected.values())


def test_reliable_publishers_before_a_realtime_plant_do_not_deafen_the_rider(tmp_path):
    """Reliable /clock and /vehicle/state publishers started before the realtime plant: the rider
    still hears the plant.

    The rider once adopted the QoS of the first /clock publisher it saw (reliable here), and the
    plant's best-effort /clock then never matched; now its clock_mode, the plant's, chooses.
    """
    _run(tmp_path, "early_clock", ["--early-publishers"], clock_mode="realtime")     # every node exits 0
    log = (tmp_path / "rider_early_clock.log").read_text()
    published = int(re.search(r"stopping after (\d+) rider commands", log).group(1))
    # best-effort: how many states a loaded host's rider takes is the host's business
    print(f"rider: {published} commands for {DURATION_S * RIDER_RATE_HZ:g} grid points")
    assert published > 0.5 * DURATION_S * RIDER_RATE_HZ, log[-3000:]


def _unanswered_before(bag, first_state: int) -> int:
    """The longest run of states before ``first_state`` that no command of the controller answered.

    The intruder floods from ``first_state`` on (its commands are numbered from 2^63), so a
    controller that fell silent before it was stalled by the host, not by the flood.
    """
    answered = sorted({m.state_sequence for _, m in bag.decoded(["/actuator/command"])
                       if m.sequence < 2 ** 63 and m.state_sequence < first_state})
    marks = [0, *answered, first_state]
    return max(b - a - 1 for a, b in zip(marks, marks[1:]))


def test_a_command_flood_does_not_starve_the_owner_in_realtime(tmp_path):
    """Realtime plant, forged 1e6 N m commands asked at 5.5 kHz for 0.7 s: the pendulum stays up.

    On the shared two-core machine the intruder reaches 1-1.5 kHz beside the graph (it still
    sends more commands than the controller, mostly); every one reaching the plant is refused unread.
    Judged against the host: when the controller left more than a watchdog deadline of states
    unanswered before the flood began, the host starved it (once seen: 0.3 s, after which its
    law asked beyond the plant's plausibility bound); the run is repeated once, and a second such
    run is skipped with the figure.
    """
    from rw_bag.reader import open_bag
    from rw_common.config import load_yaml
    from rw_contract.signals import euler_zyx
    from rw_controller_node.watchdog import WatchdogLimits

    limits = WatchdogLimits.from_config(load_yaml("package://rw_controller_node/config/state_watchdog.yaml"))
    deadline_states = limits.deadline_s * STATES / DURATION_S
    for attempt in range(2):
        run_dir = tmp_path / f"attempt{attempt}"
        run_dir.mkdir()
        _, stats, sim_log, injected = _run(run_dir, "flood_rt", ["flood:5500:0.7"], clock_mode="realtime",
                                           bag="flood")
        bag = open_bag(run_dir / "flood")
        first_state = json.loads((run_dir / "injector_flood_rt.json").read_text())["first_state"]
        stalled = _unanswered_before(bag, first_state)
        if stalled <= deadline_states:
            break
        print(f"attempt {attempt}: the host left {stalled} states unanswered before the flood began")
    else:
        pytest.skip(f"the host starved the controller before the flood twice ({stalled} states unanswered, "
                    f"deadline {deadline_states:g})")
    flood, controller_meanwhile = injected["flood:5500:0.7"], 0.7 * 500
    # how fast the intruder floods is the host's business (237 to about 1000 per 0.7 s seen here);
    # judged: what reached the plant (it ends at 1 s, possibly before the flood) was refused, and
    # the owner was not starved
    print(f"flood: {flood} commands in 0.7 s beside the controller's {controller_meanwhile:.0f}")
    assert stats["refused_source_commands"] > 0.5 * min(flood, controller_meanwhile), (stats, flood)
    assert stats["implausible_commands"] == 0       # none of the flood's 1e6 N m was even judged
    assert stats["stale_command_periods"] < 0.05 * stats["states_published"], stats
    rolls = []
    for _, msg in bag.decoded(["/vehicle/state"]):
        q = msg.imu.orientation
        rolls.append(euler_zyx((q.x, q.y, q.z, q.w))[0])
    assert len(rolls) > 0.9 * stats["states_published"]
    # pendulum_hold: the ramp leans it a little, no capsize
    assert max(abs(r) for r in rolls) < 0.3
    assert _named_once(sim_log, "refused commands from ")
