"""``rw_bag play``: republish a bag's raw messages with their original timing (imports rclpy).

Messages go out in log-time order, as the stored CDR bytes (``Publisher.publish(bytes)``),
each at ``start + (log_time - first) / rate`` of the wall clock (sleep, then a short spin
on ``perf_counter`` for sub-millisecond timing). Publisher QoS follows the recorded offers
(rw_bag.ros_types.playback_qos). The bag's own /clock is replayed like any topic; with
``clock_hz`` > 0 the player instead publishes /clock from the bag time (``ros2 bag play
--clock``). Run it inside scripts/isolated.sh.
"""

from __future__ import annotations

import gc
import signal
import sys
import time
from dataclasses import dataclass, field

from rw_bag.reader import RawMessage, open_bag

CLOCK_TOPIC = "/clock"
CLOCK_TYPE = "rosgraph_msgs/msg/Clock"
NS_PER_S = 1_000_000_000
SPIN_MARGIN_S = 0.002        # sleep until this close to a deadline, then spin
WAIT_POLL_S = 0.02           # subscriber-wait polling period, s


@dataclass
class PlayOptions:
    """What to play and how (the ``rw_bag play`` flags)."""

    rate: float = 1.0
    topics: list[str] | None = None
    loop: bool = False
    start_offset_s: float = 0.0
    clock_hz: float = 0.0
    delay_s: float = 0.0
    wait_for_subscribers_s: float = 0.0
    qos_depth: int = 1000
    realtime_priority: int = 0


@dataclass
class PlayResult:
    """Counts per topic and the worst lateness of a publish call behind its schedule, s."""

    published: dict[str, int] = field(default_factory=dict)
    max_lateness_s: float = 0.0
    loops: int = 0
    interrupted: bool = False


def schedule(messages: list[RawMessage], start_offset_s: float) -> list[RawMessage]:
    """Messages in log-time order from ``start_offset_s`` after the first one."""
    ordered = sorted(messages, key=lambda m: m.log_time_ns)
    if not ordered:
        return []
    first = ordered[0].log_time_ns + round(start_offset_s * NS_PER_S)
    return [m for m in ordered if m.log_time_ns >= first]


def _wait_until(deadline: float) -> None:
    remaining = deadline - time.perf_counter()
    if remaining > SPIN_MARGIN_S:
        time.sleep(remaining - SPIN_MARGIN_S)
    while time.perf_counter() < deadline:
        pass


def play(bag_path: str, options: PlayOptions) -> PlayResult:
    """Play ``bag_path`` once (or until interrupted with ``loop``); return what was sent."""
    import rclpy
    from rclpy.signals import SignalHandlerOptions

    from rw_bag.ros_types import import_message_type, playback_qos
    from rw_common.node_support import ack_timeout_s, end_ros, flush_publishers

    bag = open_bag(bag_path)
    missing = sorted(set(options.topics or ()) - set(bag.info.topics))
    if missing:
        raise LookupError(f"topic(s) {', '.join(missing)} not in {bag_path}; its topics: "
                          f"{', '.join(sorted(bag.info.topics))}")
    span_s = (bag.info.end_ns - bag.info.start_ns) / NS_PER_S
    if options.start_offset_s > span_s:
        raise LookupError(f"--start-offset {options.start_offset_s:g} s is beyond the bag's {span_s:.3f} s")
    wanted = [t for t in bag.info.topics if options.topics is None or t in options.topics]
    if options.clock_hz > 0:
        wanted = [t for t in wanted if t != CLOCK_TOPIC]
    messages = schedule(list(bag.messages(wanted)), options.start_offset_s)
    result = PlayResult()
    stop = {"now": False}

    def on_signal(_signum, _frame):
        stop["now"] = True

    old = {s: signal.signal(s, on_signal) for s in (signal.SIGINT, signal.SIGTERM)}
    rclpy.init(signal_handler_options=SignalHandlerOptions.NO)
    node = rclpy.create_node("rw_bag_player")
    if options.realtime_priority > 0:
        _realtime(options.realtime_priority)
    try:
        publishers = {}
        for topic in wanted:
            info = bag.info.topics[topic]
            try:
                msg_type = import_message_type(info.type)
            except LookupError as exc:
                print(f"play: skipping {topic}: {exc}", file=sys.stderr)
                continue
            publishers[topic] = node.create_publisher(msg_type, topic,
                                                      playback_qos(info.qos_profiles, options.qos_depth))
        clock_pub = None
        if options.clock_hz > 0:
            from rclpy.qos import QoSProfile
            clock_pub = node.create_publisher(import_message_type(CLOCK_TYPE), CLOCK_TOPIC,
                                              QoSProfile(depth=options.qos_depth))
        _wait_for_subscribers(list(publishers.values()), options.wait_for_subscribers_s, stop)
        if options.delay_s > 0:
            time.sleep(options.delay_s)
        gc.disable()           # no collector pauses while on the schedule
        while not stop["now"]:
            _play_once(messages, publishers, clock_pub, options, result, stop)
            result.loops += 1
            if not options.loop or not messages:
                break
    finally:
        gc.enable()
        result.interrupted = stop["now"]
        # a slow reader still gets the last ones
        flush_publishers(node, ack_timeout_s(stop["now"]))
        end_ros(node, 1 if sys.exc_info()[0] else 0)
        for s, handler in old.items():
            signal.signal(s, handler)
    return result


def _realtime(priority: int) -> None:
    """Run the publishing thread SCHED_FIFO at ``priority`` (as a hardware loop would); warn if refused."""
    import os

    try:
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(priority))
    except (PermissionError, OSError, AttributeError) as exc:
        print(f"play: real-time priority {priority} refused ({exc}); playing at normal priority",
              file=sys.stderr)


def _wait_for_subscribers(publishers: list, timeout_s: float, stop: dict) -> None:
    deadline = time.monotonic() + timeout_s
    while (timeout_s > 0 and not stop["now"] and time.monotonic() < deadline
           and not all(p.get_subscription_count() for p in publishers)):
        time.sleep(WAIT_POLL_S)


def _play_once(messages: list[RawMessage], publishers: dict, clock_pub, options: PlayOptions,
               result: PlayResult, stop: dict) -> None:
    if not messages:
        return
    from rosgraph_msgs.msg import Clock

    first_ns = messages[0].log_time_ns
    start = time.perf_counter()
    clock_period = 1.0 / options.clock_hz if clock_pub is not None else None
    next_clock = start
    for message in messages:
        if stop["now"]:
            return
        due = start + (message.log_time_ns - first_ns) / NS_PER_S / options.rate
        while clock_period is not None and next_clock <= due:
            _wait_until(next_clock)
            bag_ns = first_ns + round((next_clock - start) * options.rate * NS_PER_S)
            tick = Clock()
            tick.clock.sec, tick.clock.nanosec = divmod(bag_ns, NS_PER_S)
            clock_pub.publish(tick)
            next_clock += clock_period
        publisher = publishers.get(message.topic)
        if publisher is None:
            continue
        _wait_until(due)
        result.max_lateness_s = max(result.max_lateness_s, time.perf_counter() - due)
        publisher.publish(message.data)
        result.published[message.topic] = result.published.get(message.topic, 0) + 1
