"""Recorder node (executable ``recorder``): raw topics into a Jazzy rosbag2 MCAP bag.

Subscribes with ``raw=True`` (CDR bytes, never deserialised) to every topic, or to the
``topics`` listed, as publishers appear (graph polled every ``discovery_period_s``), with
a QoS adapted to what the publishers offer (reliable only if all are, as rosbag2 does).
Each message is written with log time = receive time (the node clock under use_sim_time,
else the DDS reception stamp) and publish time = the DDS source stamp, through
rw_bag.writer (with ``executor: events``, whose Jazzy callbacks get no message info, both
are the receive time taken in the callback). SIGINT and SIGTERM finalise the bag (summary,
final metadata record, metadata.yaml) and print the count per topic. Parameters:
package://rw_bag/config/recorder.yaml.

With ``executor: single_threaded`` the messages do not go through the executor: the node's
subscriptions (the raw ones, created in rw_common.subscription_wait.WaitSetOnly, and under
use_sim_time rclpy's /clock one) are waited on through one SubscriptionWait, whose wait set
is rebuilt only when discovery adds a topic; ``spin_once`` rebuilt the node's whole wait
set per message. The executor serves the rest (the discovery and flush timers, parameter
services) every ``discovery_period_s`` of wall time, and whenever a wait brings nothing.
"""

from __future__ import annotations

import functools
import sys
import time

from rw_bag.writer import BagWriter, default_bag_name

DEFAULT_PARAMS_FILE = "package://rw_bag/config/recorder.yaml"
NODE_NAME = "rw_bag_recorder"
STOP_CHECK_S = 0.05        # longest wait before the main loop looks at the stop flag, s


PARAMS_TABLE = (
    ("topics", list, "topics to record; [''] or [] records every topic"),
    ("exclude_topics", list, "topics never recorded"),
    ("output_dir", str, "parent directory of the bag (relative paths: to the current directory)"),
    ("bag_name", str, "bag directory name; '' -> rosbag2_%Y_%m_%d-%H_%M_%S"),
    ("discovery_period_s", float, "graph polling period for new topics, and longest time between "
     "two services of the node's timers and services while messages flow, s", 0.01, 10.0),
    ("qos_depth", int, "keep-last depth of each raw subscription", 1, 100000),
    ("chunk_size_b", int, "MCAP chunk size, bytes", 4096, 1 << 30),
    ("flush_period_s", float, "close the open chunk this often, s (0: when full)", 0.0, 3600.0),
    ("max_duration_s", float, "stop after this wall time, s (0: until a signal)", 0.0, 1e7),
    ("stop_quiet_s", float, "after a stop, go on taking messages until none arrived for this long, s "
     "(what was still in flight when the publishers ended)", 0.0, 10.0),
    ("stop_drain_max_s", float, "longest that taking messages after a stop may go on, s "
     "(publishers that still run)", 0.0, 60.0),
)


def params() -> tuple:
    """The recorder's parameters (rw_common.node_support.Param)."""
    from rw_common.node_support import EXECUTORS, Param

    executor = Param("executor", str, "rclpy executor", choices=EXECUTORS)
    return (*(Param(*row) for row in PARAMS_TABLE), executor)


def declare(node, params_file: str) -> dict:
    """Declare the recorder's parameters (read-only, described, ranged) and return their values.

    Refuses missing, mistyped, out-of-range and unknown parameters with one message that
    names the node, key, value and what is allowed (rw_common.config.ConfigError), through
    the same rw_common.node_support table as every other node.
    """
    from rw_common.node_support import declare_parameters

    values = declare_parameters(node, params(), params_file)
    values["topics"] = [t for t in values["topics"] if t]
    return values


def bag_directory(output_dir: str, bag_name: str) -> str:
    """``output_dir/bag_name`` with rosbag2's timestamp name when ``bag_name`` is empty.

    ``bag_name`` is one directory name inside ``output_dir`` (no '/', not '..'): ConfigError otherwise.
    """
    from rw_common.config import ConfigError, resolve_path

    name = bag_name or default_bag_name()
    if "/" in name or name in (".", "..") or "\0" in name:
        raise ConfigError(f"node rw_bag_recorder: parameter bag_name = {bag_name!r} must be one directory "
                          f"name inside output_dir ({output_dir!r}), without '/' or '..'")
    return str(resolve_path(output_dir) / name)


class Recorder:
    """The recorder node's behaviour, around one rclpy Node and one BagWriter."""

    def __init__(self, node, values: dict) -> None:
        """Open the bag and start polling the graph."""
        self.node = node
        self.values = values
        self.writer = BagWriter(bag_directory(values["output_dir"], values["bag_name"]),
                                chunk_size_b=values["chunk_size_b"])
        self.use_sim_time = node.get_parameter("use_sim_time").value
        self.subscriptions = {}
        self.skipped: set[str] = set()
        # single_threaded: every subscription of the node (so far rclpy's /clock one under
        # use_sim_time, listed first) waited on alone; events: all through the executor
        self.inputs = None
        if values["executor"] != "events":
            from rw_common.subscription_wait import SubscriptionWait
            self.inputs = SubscriptionWait(node, list(node.subscriptions))
        self.discover()
        # Wall-clock timers: under use_sim_time a ROS-time timer would wait for /clock, which
        # the simulator only sends once the recorder has subscribed.
        from rclpy.clock import Clock, ClockType
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        node.create_timer(values["discovery_period_s"], self.discover, clock=steady)
        if values["flush_period_s"] > 0:
            node.create_timer(values["flush_period_s"], self.writer.flush, clock=steady)
        node.get_logger().info(f"recording into {self.writer.bag_dir}")

    def wanted(self, topic: str) -> bool:
        """True for topics to record (selected or all, minus the excluded ones)."""
        selected = self.values["topics"]
        return topic not in self.values["exclude_topics"] and (not selected or topic in selected)

    def discover(self) -> None:
        """Subscribe to topics that now have publishers (QoS adapted to their offers)."""
        from rw_bag.ros_types import import_message_type, offered_profile
        from rw_common.node_support import adapted_qos

        for topic, types in self.node.get_topic_names_and_types():
            if topic in self.subscriptions or topic in self.skipped or not self.wanted(topic):
                continue
            if len(types) != 1:
                self._skip(topic, f"has {len(types)} types {types}; rosbag2 records one type per topic")
                continue
            offers = [info.qos_profile for info in self.node.get_publishers_info_by_topic(topic)]
            if not offers:
                continue       # wait until a publisher shows its QoS
            try:
                msg_type = import_message_type(types[0])
                self.writer.add_topic(topic, types[0], [offered_profile(q) for q in offers])
            except LookupError as exc:
                self._skip(topic, str(exc))
                continue
            self._subscribe(topic, msg_type, adapted_qos(offers, self.values["qos_depth"]))
            self.node.get_logger().info(f"subscribed to {topic} [{types[0]}]")

    def _subscribe(self, topic: str, msg_type, qos) -> None:
        """One raw subscription: into the SubscriptionWait (single_threaded) or the executor (events)."""
        if self.inputs is None:
            # rclpy's EventsExecutor (Jazzy) cannot deliver message info: no source stamps there
            self.subscriptions[topic] = self.node.create_subscription(
                msg_type, topic, functools.partial(self.on_bytes, topic), qos, raw=True)
            return
        from rw_common.subscription_wait import WaitSetOnly
        sub = self.node.create_subscription(msg_type, topic, functools.partial(self.on_message, topic),
                                            qos, raw=True, callback_group=WaitSetOnly())
        self.subscriptions[topic] = sub
        self.inputs.add(sub)

    def _skip(self, topic: str, why: str) -> None:
        self.skipped.add(topic)
        self.node.get_logger().warning(f"not recording {topic}: {why}")

    def on_message(self, topic: str, data: bytes, info: dict) -> None:
        """Write one raw message: log time = receive time, publish time = source time."""
        received = info.get("received_timestamp") or time.time_ns()
        log_ns = self.node.get_clock().now().nanoseconds if self.use_sim_time else received
        self.writer.write(topic, data, log_ns, info.get("source_timestamp") or received)

    def on_bytes(self, topic: str, data: bytes) -> None:
        """Write one raw message without DDS stamps: log and publish time = receive time now."""
        log_ns = self.node.get_clock().now().nanoseconds if self.use_sim_time else time.time_ns()
        self.writer.write(topic, data, log_ns, log_ns)

    def record(self, executor, stopped) -> None:
        """Record until ``stopped()`` is true (checked at least every STOP_CHECK_S of wall time).

        single_threaded: wait on the subscriptions alone; let ``executor`` serve the node's
        other entities when a wait brings nothing and at least every discovery_period_s of
        wall time, so that discovery also runs while messages keep arriving; after the stop,
        take what is still arriving (:meth:`_drain`). events: spin the executor.
        """
        if self.inputs is None:
            while not stopped():
                executor.spin_once(timeout_sec=STOP_CHECK_S)
            return
        from rw_common.subscription_wait import serve_ready
        period = self.values["discovery_period_s"]
        timeout = min(STOP_CHECK_S, period)
        serve_at = time.monotonic() + period
        while not stopped():
            if self.inputs.wait(timeout) == 0 or time.monotonic() >= serve_at:
                serve_ready(executor)
                serve_at = time.monotonic() + period
        self._drain()

    def _drain(self) -> None:
        """Take messages until none arrived for stop_quiet_s, at most stop_drain_max_s (wall s).

        The graph stops the recorder after every other node, but a loaded machine can leave
        the last few samples still on their way to this reader (3 of 500 seen under two busy
        loops); taking only what had arrived lost them.
        """
        quiet, end = self.values["stop_quiet_s"], time.monotonic() + self.values["stop_drain_max_s"]
        while self.inputs.wait(min(quiet, max(0.0, end - time.monotonic()))) > 0 and time.monotonic() < end:
            pass

    def close(self) -> dict:
        """Finalise the bag; return its metadata."""
        if self.inputs is not None:
            self.inputs.destroy()
        for sub in self.subscriptions.values():
            self.node.destroy_subscription(sub)
        self.subscriptions.clear()
        return self.writer.close()


def main(argv: list[str] | None = None) -> int:
    """Run the recorder until SIGINT, SIGTERM or max_duration_s; print the counts."""
    import rclpy
    from rclpy.signals import SignalHandlerOptions

    from rw_common.config import ConfigError
    from rw_common import stop_signals
    from rw_common.node_support import checked_init, end_ros, help_requested, make_executor, node_help

    argv = list(sys.argv if argv is None else argv)
    if help_requested(argv):
        print(node_help("rw_bag", "recorder", __doc__, params(), DEFAULT_PARAMS_FILE, NODE_NAME))
        return 0
    stop_signals.install(unwind=False)          # recorded, polled by record(): the bag is finished
    try:
        checked_init(argv, SignalHandlerOptions.NO)
    except ConfigError as exc:
        print(f"recorder: refused to start: {exc}", file=sys.stderr)
        return 2
    node = rclpy.create_node(NODE_NAME)
    try:
        values = declare(node, DEFAULT_PARAMS_FILE)
        recorder = Recorder(node, values)
    except ConfigError as exc:
        print(f"recorder: {exc}", file=sys.stderr)
        end_ros(node, 2)
        return 2
    except OSError as exc:              # an existing bag, an unwritable or missing output_dir
        why = f"{exc.filename}: {exc.strerror}" if exc.filename else str(exc)
        print(f"recorder: cannot write the bag: {why} (parameters output_dir, "
              f"bag_name; {DEFAULT_PARAMS_FILE})", file=sys.stderr)
        end_ros(node, 2)
        return 2
    executor = make_executor(values["executor"])
    executor.add_node(node)
    end = time.monotonic() + values["max_duration_s"] if values["max_duration_s"] else float("inf")
    try:
        recorder.record(executor, lambda: stop_signals.requested() or time.monotonic() >= end)
    finally:
        info = recorder.close()
        end_ros(node, 1 if sys.exc_info()[0] else 0, executor)    # the bag is finalised
    _print_summary(recorder.writer.bag_dir, info, stop_signals.first_signal_name() or "max_duration_s")
    return 0


def _print_summary(bag_dir, info: dict, why: str) -> None:
    lines = [f"recorder: stopped by {why}; bag {bag_dir} finalised "
             f"({info['message_count']} messages, {info['duration']['nanoseconds'] * 1e-9:.3f} s)"]
    for entry in info["topics_with_message_count"]:
        lines.append(f"  {entry['topic_metadata']['name']}: {entry['message_count']}")
    print("\n".join(lines), file=sys.stderr, flush=True)


if __name__ == "__main__":
    sys.exit(main())
