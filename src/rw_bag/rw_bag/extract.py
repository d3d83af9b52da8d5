"""The run time series of a bag: rw_common.timeseries.CHANNELS sampled at the controller.

Joined by identity, never by arrival. One sample per answered state: a
``/controller/status`` joined to the VehicleState and GroundTruth whose ``sequence``
equals its ``state_sequence`` (an index by sequence number, built once, so it does not
matter where in the file, or how late, a message was received), and to the RiderCommand
in force at the status' stamp: the newest stamped at or before it, within
rw_contract.signals.RIDER_STAMP_TOLERANCE_NS, as the controller picks it
(rw_controller_node.rider_buffer). Samples are in sequence order; ``t_s`` is the status
stamp (the answered state's stamp) counted from the run's first state or status stamp.

A restarted publisher numbers from 1 again: within each topic a message numbered 1
after higher-numbered ones (the controller's own rule), or a rider command stamped
earlier than the one before, begins a new run, and the n-th run of each topic belongs
together. This relies on one writer per topic, whose messages a recorder stores in the
order they were sent (DDS delivers each writer's samples in order); messages of different
topics may be interleaved in any order.

Nothing is drawn over: channels of a missing message are NaN (the roll and wheel speed
the controller measured come from the status itself), a rider command in force is only
used while no gap in the rider's stamps follows it, and :class:`Gaps` counts what is
missing per topic from the sequence numbers. Numbers are read as columns over each
topic's payloads (rw_bag.columns: one layout, strided views) rather than decoded message by
message; what remains per message is reading the records and the controller's conversion
of each state (docs/bags.md, "Benchmark", has the measured costs). The bag's time range is
cut into slices decoded once each by forked worker processes; the join is numpy in the parent.
"""

from __future__ import annotations

import multiprocessing
import os
from dataclasses import dataclass, field

import numpy as np

from rw_bag.columns import Group, decode_columns
from rw_bag.reader import Bag, BagError
from rw_common.timeseries import CHANNELS, GAP_FACTOR, gaps_after
from rw_contract.signals import RIDER_STAMP_TOLERANCE_NS, Measurement

STATUS_TOPIC = "/controller/status"
STATE_TOPIC = "/vehicle/state"
TRUTH_TOPIC = "/vehicle/ground_truth"
RIDER_TOPIC = "/rider/command"
RUN_TOPICS = (STATUS_TOPIC, STATE_TOPIC, TRUTH_TOPIC, RIDER_TOPIC)
SLICES_PER_WORKER = 2      # more slices: finer progress, a little more per-slice overhead
HOLE_RANGES_LISTED = 20    # missing-number ranges listed per topic (all are counted)

# Values kept per decoded message, by topic (the key and the stamp are kept for all).
STATE_FIELDS = ("roll_rad", "yaw_rate_rad_s", "forward_speed_m_s", "steer_angle_rad",
                "reaction_wheel_speed_rad_s")
TRUTH_FIELDS = ("x_m", "y_m", "yaw_rate_rad_s", "front_normal_load_n", "rear_normal_load_n",
                "lateral_acceleration_m_s2")
STATUS_FIELDS = ("roll_rad", "roll_reference_rad", "reaction_wheel_speed_rad_s",
                 "reaction_wheel_torque_n_m", "reaction_wheel_torque_demand_n_m", "reaction_wheel_power_w",
                 "steer_torque_n_m", "drive_torque_n_m", "throw_phase")
RIDER_FIELDS = ("steer_angle_demand_rad",)
FIELDS = {STATE_TOPIC: STATE_FIELDS, TRUTH_TOPIC: TRUTH_FIELDS, STATUS_TOPIC: STATUS_FIELDS,
          RIDER_TOPIC: RIDER_FIELDS}
NUMBERED = (STATE_TOPIC, TRUTH_TOPIC, STATUS_TOPIC)    # topics with a sequence number


@dataclass
class TopicGaps:
    """What one topic of one run lacks, counted from the sequence numbers.

    ``missing``: numbers in the run's span (lowest to highest number any topic of the run
    carries) that this topic does not hold; for the status topic, states not answered in the
    bag. ``holes``: the first HOLE_RANGES_LISTED missing ranges as (first, last, t_first_s,
    t_last_s). Rider commands carry no number: ``missing`` counts the steps between their
    stamps longer than GAP_FACTOR median steps.
    """

    received: int = 0
    missing: int = 0
    duplicates: int = 0
    holes: list = field(default_factory=list)
    hole_ranges: int = 0
    notes: dict = field(default_factory=dict)

    def as_dict(self) -> dict:
        """JSON-ready form."""
        return {"received": self.received, "missing": self.missing, "duplicates": self.duplicates,
                "hole_ranges": self.hole_ranges,
                "holes": [{"first": a, "last": b, "t_first_s": ta, "t_last_s": tb}
                          for a, b, ta, tb in self.holes],
                **self.notes}


@dataclass
class Run:
    """The channels of one run of a bag and what they came from."""

    channels: dict
    mode: str
    plant: str
    source: str
    truncated: bool
    topics_present: list[str]
    index: int = 1                     # 1-based run number within the bag
    runs: int = 1                      # runs in the bag
    state_sequence: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=np.int64))
    gaps: dict[str, TopicGaps] = field(default_factory=dict)

    def missing_messages(self) -> dict[str, int]:
        """Per topic, the messages missing (rw_bag.extract.TopicGaps.missing)."""
        return {topic: g.missing for topic, g in self.gaps.items()}


# Where FIELDS come from in each message (rw_bag.columns paths); the state's go through the
# controller's own conversion (Measurement.from_sensors) from these.
STATE_PATHS = (*(f"imu.orientation.{a}" for a in "xyzw"), *(f"imu.angular_velocity.{a}" for a in "xyz"),
               "joints.position", "joints.velocity", "forward_speed_m_s")
TRUTH_PATHS = ("pose.position.x", "pose.position.y", "yaw_rate_rad_s", "front_tyre.normal_load_n",
               "rear_tyre.normal_load_n", "lateral_acceleration_m_s2")          # TRUTH_FIELDS
VALUE_PATHS = {STATE_TOPIC: STATE_PATHS, TRUTH_TOPIC: TRUTH_PATHS, STATUS_TOPIC: STATUS_FIELDS,
               RIDER_TOPIC: RIDER_FIELDS}
KEY_PATH = {STATE_TOPIC: "sequence", TRUTH_TOPIC: "sequence", STATUS_TOPIC: "state_sequence"}
TEXT_PATH = {TRUTH_TOPIC: "plant", STATUS_TOPIC: "mode"}
STAMP_PATHS = ("header.stamp.sec", "header.stamp.nanosec")


def _state_values(group: Group, stamps_ns: np.ndarray) -> np.ndarray:
    """STATE_FIELDS of each state of ``group``, as the controller measures them (per message: exact)."""
    c, names = group.columns, group.reference.joints.name
    rows = zip((stamps_ns * 1e-9).tolist(), np.stack([c[p] for p in STATE_PATHS[:4]], axis=1).tolist(),
               np.stack([c[p] for p in STATE_PATHS[4:7]], axis=1).tolist(), c["joints.position"].tolist(),
               c["joints.velocity"].tolist(), c["forward_speed_m_s"].tolist())
    measured = [Measurement.from_sensors(t, q, w, names, p, v, u) for t, q, w, p, v, u in rows]
    return np.array([[getattr(m, name) for name in STATE_FIELDS] for m in measured], dtype=float)


def _group_rows(topic: str, group: Group) -> tuple:
    """(key, stamp ns, values, text) arrays of the messages of one layout."""
    c, n = group.columns, len(group.index)
    stamp = c[STAMP_PATHS[0]].astype(np.int64) * 1_000_000_000 + c[STAMP_PATHS[1]].astype(np.int64)
    key = c[KEY_PATH[topic]].astype(np.int64) if topic in KEY_PATH else np.zeros(n, dtype=np.int64)
    if topic == STATE_TOPIC:
        values = _state_values(group, stamp)
    else:
        values = np.stack([c[p].astype(float) for p in VALUE_PATHS[topic]], axis=1)
    text = getattr(group.reference, TEXT_PATH[topic]) if topic in TEXT_PATH else ""
    return key, stamp, values, [text] * n


@dataclass
class Decoded:
    """The messages of one topic: receive time, number (0 if none), stamp (ns), values, text."""

    log_ns: np.ndarray
    key: np.ndarray
    stamp_ns: np.ndarray
    values: np.ndarray
    text: list

    @staticmethod
    def empty(topic: str) -> Decoded:
        """No messages of ``topic``."""
        none = np.zeros(0, dtype=np.int64)
        return Decoded(none, none, none, np.zeros((0, len(FIELDS[topic]))), [])

    def __len__(self) -> int:
        return len(self.log_ns)

    def take(self, index: np.ndarray) -> Decoded:
        """The messages at ``index``, in that order."""
        return Decoded(self.log_ns[index], self.key[index], self.stamp_ns[index], self.values[index],
                       [self.text[i] for i in index])

    @staticmethod
    def join(parts: list[Decoded]) -> Decoded:
        """Concatenation, then sorted by receive time (stable: storage order among equal times)."""
        d = Decoded(*(np.concatenate([getattr(p, f) for p in parts]) for f in ("log_ns", "key", "stamp_ns",
                                                                                "values")),
                    [t for p in parts for t in p.text])
        return d.take(np.argsort(d.log_ns, kind="stable"))

    def column(self, name: str, topic: str) -> np.ndarray:
        """The values of field ``name`` (one of FIELDS[topic])."""
        return self.values[:, FIELDS[topic].index(name)]


def _decode_slice(path: str, lo_ns: int, hi_ns: int) -> dict[str, Decoded]:
    """Every message of RUN_TOPICS received in [lo_ns, hi_ns), decoded once, by topic, storage order."""
    bag = Bag(path)
    stored: dict[str, list] = {t: [] for t in RUN_TOPICS}
    for message in bag.messages(RUN_TOPICS, lo_ns, hi_ns):
        stored[message.topic].append(message)
    return {topic: _decode_topic(bag, topic, messages) for topic, messages in stored.items()}


def _decode_topic(bag: Bag, topic: str, messages: list) -> Decoded:
    """The messages of one topic, read as columns (rw_bag.columns), in the order given."""
    if not messages:
        return Decoded.empty(topic)
    paths = (*STAMP_PATHS, *([KEY_PATH[topic]] if topic in KEY_PATH else []), *VALUE_PATHS[topic])
    by_schema: dict[int, list[int]] = {}
    for i, m in enumerate(messages):
        by_schema.setdefault(m.schema.id if m.schema else -1, []).append(i)
    parts, positions = [], []
    for chosen in map(np.array, by_schema.values()):
        payloads = [messages[i].data for i in chosen]
        for group in decode_columns(payloads, lambda k, c=chosen: bag.decode(messages[c[k]]),
                                    bag.layout(messages[chosen[0]]), paths):
            parts.append(_group_rows(topic, group))
            positions.append(chosen[group.index])
    at = np.concatenate(positions)
    log = np.array([messages[i].log_time_ns for i in at], dtype=np.int64)
    key, stamp, values = (np.concatenate([p[k] for p in parts]) for k in range(3))
    return Decoded(log, key, stamp, values, [t for p in parts for t in p[3]]).take(np.argsort(at))


def _star_slice(job: tuple) -> dict[str, Decoded]:
    return _decode_slice(*job)


def decode_bag(bag: Bag, progress=None, workers: int | None = None) -> dict[str, Decoded]:
    """The run topics of ``bag``, each sorted by receive time; ``workers`` processes decode slices."""
    lo, hi = bag.info.start_ns, bag.info.end_ns + 1
    workers = max(1, workers or os.cpu_count() or 1)
    n = workers * SLICES_PER_WORKER if workers > 1 else 1
    edges = [lo + (hi - lo) * k // n for k in range(n + 1)]
    jobs = [(str(bag.path), a, b) for a, b in zip(edges[:-1], edges[1:])]
    parts = []
    if workers == 1 or "fork" not in multiprocessing.get_all_start_methods():
        for k, job in enumerate(jobs):
            parts.append(_decode_slice(*job))
            _report(progress, k + 1, len(jobs))
    else:
        with multiprocessing.get_context("fork").Pool(workers) as pool:
            for k, part in enumerate(pool.imap(_star_slice, jobs)):
                parts.append(part)
                _report(progress, k + 1, len(jobs))
    return {topic: Decoded.join([p[topic] for p in parts]) for topic in RUN_TOPICS}


def _report(progress, done: int, total: int) -> None:
    if progress is not None:
        progress(done / total)


# ----------------------------------------------------------------------------- runs

def run_starts(keys: np.ndarray) -> np.ndarray:
    """Indices (in receive order) where a run begins: 0, and each 1 that follows higher numbers."""
    starts = [0]
    for i in np.flatnonzero(keys == 1):
        if i > starts[-1] and keys[starts[-1]:i].max() > 1:
            starts.append(int(i))
    return np.array(starts, dtype=np.int64)


def rider_run_starts(stamps_ns: np.ndarray) -> np.ndarray:
    """Indices where a rider run begins: 0, and each command stamped earlier than the one before."""
    return np.concatenate([[0], np.flatnonzero(np.diff(stamps_ns) < 0) + 1]).astype(np.int64)


def split_runs(d: Decoded, starts: np.ndarray) -> list[Decoded]:
    """``d`` cut at ``starts`` (receive order kept)."""
    bounds = list(starts) + [len(d)]
    return [d.take(np.arange(a, b)) for a, b in zip(bounds[:-1], bounds[1:])] if len(d) else []


def _first_by_key(d: Decoded) -> tuple[Decoded, int]:
    """One message per number (the first received), sorted by number; and how many repeats were dropped."""
    keys, first = np.unique(d.key, return_index=True)
    return d.take(first), len(d) - len(keys)


def _lookup(sorted_keys: np.ndarray, wanted: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(index into sorted_keys, found) for each wanted key."""
    index = np.clip(np.searchsorted(sorted_keys, wanted), 0, max(len(sorted_keys) - 1, 0))
    found = (sorted_keys[index] == wanted) if len(sorted_keys) else np.zeros(len(wanted), dtype=bool)
    return index, found


def rider_in_force(stamps_ns: np.ndarray, t_ns: np.ndarray) -> np.ndarray:
    """Index of the rider command in force at each t_ns, -1 where the bag cannot tell.

    In force: the newest stamped at or before t (within RIDER_STAMP_TOLERANCE_NS), as
    rw_controller_node.rider_buffer.in_force picks it; ``stamps_ns`` ascending. The rider
    publishes every (median) step, so a command is known to be in force until the next one,
    or, where a gap in the stamps follows it (rw_common.timeseries.GAP_FACTOR) or it is the
    last, for one median step only: past that, a command the bag lacks may have been in force.
    A lone command (no step to judge by) counts only at its own stamp. Before the first: -1.
    """
    t = np.asarray(t_ns, dtype=np.int64) + RIDER_STAMP_TOLERANCE_NS
    if not len(stamps_ns):
        return np.full(len(t), -1, dtype=np.int64)
    index = np.searchsorted(stamps_ns, t, side="right") - 1
    steps = np.diff(stamps_ns)
    median = int(np.median(steps)) if len(steps) else 2 * RIDER_STAMP_TOLERANCE_NS   # a lone one: its stamp
    until = np.append(np.where(steps > GAP_FACTOR * median, stamps_ns[:-1] + median, stamps_ns[1:]),
                      stamps_ns[-1] + median)
    index[(index >= 0) & (t >= until[np.maximum(index, 0)])] = -1
    return index


def _holes(present: np.ndarray, lo: int, hi: int, t_of) -> tuple[int, list, int]:
    """(missing count, first ranges with times, number of ranges) of lo..hi not in ``present``."""
    have = np.zeros(hi - lo + 1, dtype=bool)
    have[np.unique(present[(present >= lo) & (present <= hi)]) - lo] = True
    missing = np.flatnonzero(~have) + lo
    if not len(missing):
        return 0, [], 0
    breaks = np.flatnonzero(np.diff(missing) > 1)
    firsts = np.concatenate([[missing[0]], missing[breaks + 1]])
    lasts = np.concatenate([missing[breaks], [missing[-1]]])
    listed = [(int(a), int(b), t_of(a), t_of(b)) for a, b in zip(firsts[:HOLE_RANGES_LISTED],
                                                                  lasts[:HOLE_RANGES_LISTED])]
    return len(missing), listed, len(firsts)


def _run(index: int, count: int, topics: dict[str, Decoded], bag: Bag, state_present: bool) -> Run:
    """Samples and gaps of one run: ``topics`` holds that run's messages of each topic."""
    status, status_repeats = _first_by_key(topics[STATUS_TOPIC])
    no_state = int(np.count_nonzero(status.key <= 0))
    status = status.take(np.flatnonzero(status.key > 0))
    state, state_repeats = _first_by_key(topics[STATE_TOPIC])
    truth, truth_repeats = _first_by_key(topics[TRUTH_TOPIC])
    rider = topics[RIDER_TOPIC].take(np.argsort(topics[RIDER_TOPIC].stamp_ns, kind="stable"))
    stamps = [d.stamp_ns for d in (state, status) if len(d)]
    t0 = int(min(s.min() for s in stamps)) if stamps else 0
    out, found, in_force = _channels(status, state, truth, rider, t0, state_present)
    gaps = _gaps(topics, state, truth, status, rider, t0,
                 {STATUS_TOPIC: status_repeats, STATE_TOPIC: state_repeats, TRUTH_TOPIC: truth_repeats})
    gaps[STATUS_TOPIC].notes.update(answering_no_state=no_state,
                                    without_their_state=int(np.count_nonzero(~found)))
    gaps[STATE_TOPIC].notes["not_answered"] = int(np.count_nonzero(~_lookup(status.key, state.key)[1])) \
        if len(status) else len(state)
    gaps[RIDER_TOPIC].notes["samples_without_demand"] = int(np.count_nonzero(in_force < 0))
    raw_status = topics[STATUS_TOPIC]
    mode = raw_status.text[-1] if len(raw_status) else ""
    plant = topics[TRUTH_TOPIC].text[-1] if len(topics[TRUTH_TOPIC]) else ""
    present = [t for t in RUN_TOPICS if bag.info.topics.get(t) and bag.info.topics[t].count]
    return Run(out, mode, plant, str(bag.path), bag.info.truncated, present, index, count,
               status.key.copy(), gaps)


def _channels(status: Decoded, state: Decoded, truth: Decoded, rider: Decoded, t0: int,
              state_present: bool) -> tuple[dict, np.ndarray, np.ndarray]:
    """The samples' channels (one per status, in number order), which found their state, rider.

    Returns (channels, state found per sample, index of the rider command in force, -1: not known).
    """
    n = len(status)
    out = {name: np.full(n, np.nan) for name in CHANNELS}
    out["t_s"] = (status.stamp_ns - t0) * 1e-9
    for name in STATUS_FIELDS:
        out[name] = status.column(name, STATUS_TOPIC).copy()
    at, found = _lookup(state.key, status.key)
    for name in STATE_FIELDS:
        if name == "yaw_rate_rad_s" and not state_present:
            continue                                   # the bag has no states: ground truth gives it
        values = state.column(name, STATE_TOPIC)[at] if len(state) else np.full(n, np.nan)
        # roll and wheel speed: the status carries what the controller measured from that very state
        out[name] = np.where(found, values, out[name] if name in STATUS_FIELDS else np.nan)
    at_g, found_g = _lookup(truth.key, status.key)
    for name in TRUTH_FIELDS:
        if name == "yaw_rate_rad_s" and state_present:
            continue                                   # the measured one, as in-process runs record it
        values = truth.column(name, TRUTH_TOPIC)[at_g] if len(truth) else np.full(n, np.nan)
        out[name] = np.where(found_g, values, np.nan)
    in_force = rider_in_force(rider.stamp_ns, status.stamp_ns)
    if len(rider):
        demand = rider.column("steer_angle_demand_rad", RIDER_TOPIC)[np.maximum(in_force, 0)]
        out["steer_angle_demand_rad"] = np.where(in_force >= 0, demand, np.nan)
    return out, found, in_force


def _gaps(topics, state, truth, status, rider, t0, repeats) -> dict[str, TopicGaps]:
    """Per topic: received, missing (from the numbers, or the rider's stamp steps), repeats."""
    known = [(d.key, d.stamp_ns) for d in (state, truth, status) if len(d)]
    keys = np.concatenate([k for k, _ in known]) if known else np.zeros(0, dtype=np.int64)
    gaps = {}
    if len(keys):
        lo, hi = int(keys.min()), int(keys.max())
        order = np.argsort(keys, kind="stable")
        k_sorted = keys[order]
        t_sorted = (np.concatenate([s for _, s in known])[order] - t0) * 1e-9

        def t_of(k: int) -> float:
            return float(np.interp(k, k_sorted, t_sorted))
    for topic, d in ((STATE_TOPIC, state), (TRUTH_TOPIC, truth), (STATUS_TOPIC, status)):
        g = TopicGaps(received=len(topics[topic]), duplicates=repeats[topic])
        if len(keys):
            g.missing, g.holes, g.hole_ranges = _holes(d.key, lo, hi, t_of)
        gaps[topic] = g
    g = TopicGaps(received=len(rider))
    if len(rider):
        long = gaps_after((rider.stamp_ns - rider.stamp_ns[0]) * 1e-9)
        g.missing, g.hole_ranges = len(long), len(long)
        g.holes = [(None, None, (rider.stamp_ns[i] - t0) * 1e-9, (rider.stamp_ns[i + 1] - t0) * 1e-9)
                   for i in long[:HOLE_RANGES_LISTED]]
    gaps[RIDER_TOPIC] = g
    return gaps


def extract_runs(bag: Bag, progress=None, workers: int | None = None) -> list[Run]:
    """The runs of ``bag`` (one unless a publisher restarted), each with its channels and gaps."""
    if not (bag.info.topics.get(STATUS_TOPIC) and bag.info.topics[STATUS_TOPIC].count):
        raise BagError(f"{bag.path}: no {STATUS_TOPIC} messages; the run series is sampled at them "
                       f"(topics present: {sorted(bag.info.topics)})")
    decoded = decode_bag(bag, progress, workers)
    parts = {t: split_runs(decoded[t], run_starts(decoded[t].key)) for t in NUMBERED}
    rider = decoded[RIDER_TOPIC]
    parts[RIDER_TOPIC] = split_runs(rider, rider_run_starts(rider.stamp_ns))
    count = max(len(p) for p in parts.values())
    empty = {t: Decoded.empty(t) for t in RUN_TOPICS}
    state_present = len(decoded[STATE_TOPIC]) > 0
    return [_run(k + 1, count, {t: p[k] if k < len(p) else empty[t] for t, p in parts.items()}, bag,
                 state_present) for k in range(count)]


def extract_run(bag: Bag, progress=None, workers: int | None = None) -> Run:
    """The run of a bag that holds one (BagError naming the count when a publisher restarted)."""
    runs = extract_runs(bag, progress, workers)
    if len(runs) != 1:
        raise BagError(f"{bag.path}: holds {len(runs)} runs (a publisher numbered its messages from 1 "
                       f"again); use extract_runs")
    return runs[0]
