"""What every node of the stack shares: QoS profiles of the topic contract, parameters, life cycle.

The topics are defined in rw_contract.topics (plain data); :func:`qos` and
:func:`publisher_qos` give their rclpy profiles. Node
parameters are declared from a :class:`Param` table with a description and a range
(rcl_interfaces ParameterDescriptor), are read-only, have no default in code (their values
live in the node's installed parameter file, share/<pkg>/config/<node>.yaml) and are refused at
start, with the node, key, value and what is
allowed, when missing, mistyped, out of range, not one of the choices, or unknown.

Used only by the node adapters; the physics and control modules never import it.
"""

from __future__ import annotations

import sys
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor, ParameterType
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from rw_common import scheduling, stop_signals
from rw_common.exit_deadline import exit_deadline
from rw_common.config import ConfigError, read_mapping, resolve_path
from rw_contract.topics import Topic


def qos(topic: Topic, realtime: bool = False) -> QoSProfile:
    """The QoS profile of ``topic``'s subscriptions (publishers: :func:`publisher_qos`).

    ``realtime``: for a realtime plant (the simulator's realtime mode, a hardware bridge)
    or a reader of one; a best-effort reader also matches a reliable writer. Keep-all for a
    ``keep_all`` topic (rw_contract.topics: the commands' readers).
    """
    return _profile(topic, topic.depth, realtime, topic.keep_all)


def publisher_qos(topic: Topic, realtime: bool = False) -> QoSProfile:
    """The publishers' profile: as :func:`qos`, keep-last with the deeper history ``publisher_depth``.

    A reliable reader that falls behind for a while (a busy recorder) is then repaired
    from the history instead of losing samples.
    """
    return _profile(topic, max(topic.depth, topic.publisher_depth), realtime)


def _profile(topic: Topic, depth: int, realtime: bool, keep_all: bool = False) -> QoSProfile:
    history = HistoryPolicy.KEEP_ALL if keep_all else HistoryPolicy.KEEP_LAST
    reliability = ReliabilityPolicy.RELIABLE if topic.reliable_in(realtime) else ReliabilityPolicy.BEST_EFFORT
    durability = DurabilityPolicy.TRANSIENT_LOCAL if topic.transient_local else DurabilityPolicy.VOLATILE
    return QoSProfile(history=history, depth=depth, reliability=reliability,
                      durability=durability)

_ROS_TYPE = {float: ParameterType.PARAMETER_DOUBLE, int: ParameterType.PARAMETER_INTEGER,
             str: ParameterType.PARAMETER_STRING, bool: ParameterType.PARAMETER_BOOL,
             list: ParameterType.PARAMETER_STRING_ARRAY}
_PARAM_TYPE = {float: Parameter.Type.DOUBLE, int: Parameter.Type.INTEGER,
               str: Parameter.Type.STRING, bool: Parameter.Type.BOOL,
               list: Parameter.Type.STRING_ARRAY}
# Set by rclpy itself on every node; accepted in parameter files without a Param entry.
BUILTIN_PARAMETERS = frozenset({"use_sim_time", "start_type_description_service"})


@dataclass(frozen=True)
class Param:
    """A node parameter: name, Python type, description, range [lo, hi] or string choices.

    ``kind`` is float, int, str, bool, or list (a list of strings).
    """

    name: str
    kind: type
    description: str
    lo: float | None = None
    hi: float | None = None
    choices: tuple[str, ...] = ()

    def descriptor(self) -> ParameterDescriptor:
        """The read-only rcl_interfaces descriptor with the range or the choices."""
        desc = ParameterDescriptor(name=self.name, type=_ROS_TYPE[self.kind],
                                   description=self.description, read_only=True)
        if self.choices:
            desc.additional_constraints = "one of: " + ", ".join(self.choices)
        if self.kind is float and self.lo is not None:
            desc.floating_point_range = [FloatingPointRange(from_value=float(self.lo),
                                                            to_value=float(self.hi), step=0.0)]
        if self.kind is int and self.lo is not None:
            desc.integer_range = [IntegerRange(from_value=int(self.lo), to_value=int(self.hi), step=1)]
        return desc

    def allowed(self) -> str:
        """What this parameter accepts, in words."""
        if self.choices:
            return f"one of {list(self.choices)}"
        if self.kind is list:
            return "a list of strings"
        kind = {int: "an integer", float: "a float", str: "a string", bool: "a boolean"}[self.kind]
        if self.lo is not None:
            return f"{kind} in [{self.lo:g}, {self.hi:g}]"
        return kind


def declare_parameters(node: Any, params: tuple[Param, ...], params_file: str) -> dict[str, Any]:
    """Declare ``params`` on ``node`` and return their values; refuse bad ones (ConfigError).

    ``params_file`` is the node's installed parameter file (``package://<pkg>/config/<node>.yaml``):
    its values are the defaults, so ``ros2 run <pkg> <exe>`` starts from any directory with no
    argument; ``--params-file`` and ``-p`` override them, as for any ROS 2 node.
    """
    defaults = default_parameters(params_file, node.get_name())
    _take_integers_as_meant(node, params)
    errors: list[str] = []
    values: dict[str, Any] = {}
    where = f"node {node.get_name()}: parameter"
    for p in params:
        try:
            default = p.kind(defaults[p.name]) if p.name in defaults else _PARAM_TYPE[p.kind]
            node.declare_parameter(p.name, default, p.descriptor())
            value = node.get_parameter(p.name).value
        except Exception as exc:   # rclpy's range, type and uninitialised refusals
            given = getattr(node, "_parameter_overrides", {}).get(p.name)
            errors.append(f"{where} {p.name}{_reason(exc, given)}; expected {p.allowed()}")
            continue
        if p.choices and value not in p.choices:
            errors.append(f"{where} {p.name} = {value!r} is not {p.allowed()}")
        values[p.name] = value
    given = set(getattr(node, "_parameter_overrides", {})) | set(defaults)
    unknown = sorted(given - {p.name for p in params} - BUILTIN_PARAMETERS)
    if unknown:
        errors.append(f"{where}(s) unknown: {', '.join(unknown)}; known: "
                      f"{', '.join(p.name for p in params)}")
    if errors:
        raise ConfigError("\n".join(errors) + f" (defaults: {resolve_path(params_file)}; set them with "
                          "--ros-args --params-file FILE or -p NAME:=VALUE)")
    return values


def _take_integers_as_meant(node: Any, params: tuple[Param, ...]) -> None:
    """Integer overrides of float and string parameters as that type: 2000.0, '7'.

    rcl types ``-p physics_rate_hz:=2000`` and ``-p cpu_affinity:=7`` (and such values of a
    ``--params-file``) as integers, which rclpy would refuse for a DOUBLE or STRING parameter.
    """
    overrides = getattr(node, "_parameter_overrides", {})
    for p in params:
        given = overrides.get(p.name)
        if given is None or given.type_ != Parameter.Type.INTEGER or p.kind not in (float, str):
            continue
        kind = Parameter.Type.DOUBLE if p.kind is float else Parameter.Type.STRING
        overrides[p.name] = Parameter(p.name, kind, p.kind(given.value))


HELP_FLAGS = ("-h", "--help")


def help_requested(argv: list[str] | None) -> bool:
    """True when the arguments outside ``--ros-args ... --`` ask for help (-h, --help).

    Scanned by hand: rcl's own parser would already read (and fail on) a ``--params-file``.
    """
    inside = False
    for arg in list(sys.argv if argv is None else argv)[1:]:
        if arg == "--ros-args":
            inside = True
        elif arg == "--" and inside:
            inside = False
        elif not inside and arg in HELP_FLAGS:
            return True
    return False


def node_help(package: str, executable: str, summary: str, params: tuple[Param, ...], params_file: str,
              node_name: str | None = None) -> str:
    """The ``--help`` text of a node: usage, ``summary`` and every parameter with its default.

    The defaults are those of ``params_file`` (the node's installed parameter file) for
    ``node_name`` (default: ``executable``).
    """
    defaults = default_parameters(params_file, node_name or executable)
    lines = [f"usage: ros2 run {package} {executable} [--ros-args [-p NAME:=VALUE ...] [--params-file FILE]]",
             "", summary.strip(), "", f"parameters (defaults: {resolve_path(params_file)}):"]
    for p in params:
        default = defaults.get(p.name, "(none: must be given)")
        lines.append(f"  {p.name} = {default!r}  ({p.allowed()})")
        lines.append(f"      {p.description}")
    return "\n".join(lines)


def default_parameters(params_file: str, node_name: str) -> dict[str, Any]:
    """The ``ros__parameters`` of ``params_file`` for ``node_name`` (its ``/**`` entry, then its own)."""
    data = read_mapping(params_file)
    merged: dict[str, Any] = {}
    for key in ("/**", node_name, "/" + node_name):
        entry = data.get(key)
        if entry is not None:
            if not isinstance(entry, dict) or not isinstance(entry.get("ros__parameters"), dict):
                raise ConfigError(f"{resolve_path(params_file)}: {key}: expected a ros__parameters mapping")
            merged.update(entry["ros__parameters"])
    return merged


# Parameters of a loop node's process scheduling (rw_common.scheduling), for its PARAMS table.
SCHEDULING_PARAMS = (
    Param("realtime_priority", int, "SCHED_FIFO priority of every thread of the process, 1-98 "
          "(rw_common.scheduling); 0: the default time-sharing scheduler", 0, scheduling.MAX_PRIORITY),
    Param("cpu_affinity", str, "CPUs the process may run on, e.g. '1' or '0,1'; '': every CPU"),
    Param("middleware_priority", int, "SCHED_FIFO priority of the process's other (DDS) threads, below "
          "realtime_priority; 0: the default scheduler", 0, scheduling.MAX_PRIORITY),
)


def apply_scheduling(node: Any, values: dict[str, Any], params_file: str) -> scheduling.SchedulingReport:
    """Apply ``values``' realtime_priority and cpu_affinity to the node's process; log the result.

    A refused request (no privilege) leaves the default scheduler in place: the node runs,
    later, and says so; a malformed value is a ConfigError naming ``params_file``.
    """
    where = f"node {node.get_name()} (set it in {params_file})"
    report = scheduling.apply(scheduling.Scheduling.from_parameters(
        values["realtime_priority"], values["cpu_affinity"], where, values["middleware_priority"]))
    if report.refused:
        node.get_logger().warning(report.summary())
    else:
        node.get_logger().info(report.summary())
    return report


def release_scheduling(node: Any) -> None:
    """Undo :func:`apply_scheduling` for ``node`` (its ``scheduling`` report), before teardown."""
    scheduling.release(node.scheduling)


def _reason(exc: Exception, given: Any) -> str:
    """What rclpy refused, after the parameter's name: ' is missing', ' = 5.0 is out of range', ..."""
    text = " ".join(str(exc).split())
    if "not initialized" in text:
        return " is missing"
    if given is None:
        return f": {text}"
    if "out of range" in text:
        return f" = {given.value!r} is out of range"
    if "expecting type" in text:
        return f" = {given.value!r} has the wrong type ({given.type_.name.lower()})"
    return f" = {given.value!r}: {text}"


EXECUTORS = ("single_threaded", "events")
# The simulator, controller, bridge and rider take their inputs with their publishers' GIDs (the
# owner checks) in an input-wait loop that serves the executor through wait_for_ready_callbacks:
# the EventsExecutor gives its callbacks no message info and has no wait_for_ready_callbacks (the
# rider under it, before it took /clock so, answered no /clock and did not stop on SIGTERM).
EXECUTOR_PARAM = Param("executor", str, "rclpy executor of this process (single_threaded: the inputs are "
                       "taken with their publishers' GIDs, which the EventsExecutor does not give)",
                       choices=("single_threaded",))
MESSAGE_KEY_PARAM = Param("message_key_file", str, "the graph's key signing the command path's states and "
                          "commands (rw_common.signed_topics; python -m rw_contract.link_auth new FILE, "
                          "mode 600, the same file for every node); '': unsigned")


def make_executor(kind: str):
    """One executor per process: rclpy's SingleThreadedExecutor or the EventsExecutor.

    A stop signal wakes it (rw_common.stop_signals), so a spin blocked in its wait ends.
    """
    if kind == "events":
        from rclpy.experimental import EventsExecutor
        executor = EventsExecutor()
    else:
        from rclpy.executors import SingleThreadedExecutor
        executor = SingleThreadedExecutor()
    if hasattr(executor, "wake"):               # the EventsExecutor has none
        stop_signals.register(executor.wake)
    return executor


def init_ros(args: list[str] | None = None) -> None:
    """``rclpy.init(args)`` with SIGINT and SIGTERM handled by rw_common.stop_signals.

    A stop signal raises KeyboardInterrupt in the main thread, which unwinds the node's loop
    and tears it down itself (rclpy's own handlers would shut the context down from another
    thread meanwhile). Raised inside a pybind11 call (rclpy taking a message), that
    KeyboardInterrupt arrives as a RuntimeError ("Unable to convert call argument");
    :func:`stop_requested` tells such an error from a real one.

    Each ``--params-file`` is read first (rw_common.config.read_mapping), so a missing or
    malformed one is a ConfigError naming it, not rcl's traceback; whatever else rcl refuses in
    the arguments is a ConfigError too.
    """
    from rclpy.signals import SignalHandlerOptions
    checked_init(args, SignalHandlerOptions.NO)
    stop_signals.install()


def checked_init(args: list[str] | None, signal_handlers: Any) -> None:
    """``rclpy.init`` after reading each ``--params-file`` (ConfigError naming a bad one or a refusal)."""
    import rclpy
    from rclpy.impl.implementation_singleton import rclpy_implementation
    argv = list(sys.argv if args is None else args)
    for flag, path in zip(argv, argv[1:]):
        if flag == "--params-file":
            data = read_mapping(path)
            bad = [k for k, v in data.items() if not isinstance(v, dict) or "ros__parameters" not in v]
            if bad:
                raise ConfigError(f"--params-file {path}: {', '.join(map(str, bad))}: expected "
                                  "'<node name or /**>: ros__parameters: {...}' entries")
    try:
        rclpy.init(args=args, signal_handler_options=signal_handlers)
    except rclpy_implementation.RCLError as exc:
        raise ConfigError(f"the ROS arguments were refused: {' '.join(str(exc).split())}") from None


def stop_requested() -> bool:
    """True once this process received SIGINT or SIGTERM, or its context is shut down."""
    import rclpy
    return stop_signals.requested() or not rclpy.ok()


def log_final(node: Any, text: str) -> None:
    """Log a node's last words; after SIGINT shut the context down, print them instead."""
    if node.context.ok():
        node.get_logger().info(text)
    else:
        print(f"[{node.get_name()}] {text}", file=sys.stderr, flush=True)


EXIT_PEER_LOST = 3          # a lock-step node whose peer stopped answering gave up


class PeerLost(RuntimeError):
    """A lock-step node waited ``peer_timeout_s`` for its peer in vain; the message says for what."""


# Wall time a going node waits for its readers' acknowledgements, in all (flush_publishers), s:
STOP_ACK_TIMEOUT_S = 2.0   # after a stop signal: prompt; a killed reader stays matched until its lease ends
DONE_ACK_TIMEOUT_S = 10.0  # after finishing its work: the readers are there, maybe far behind (with 2 s, a
                           # recorder 2.4 s behind under load lost the last 0.2 s of /clock)


def ack_timeout_s(stopped: bool) -> float:
    """How long a going node waits for acknowledgements (s): ``stopped`` by a signal, or done."""
    return STOP_ACK_TIMEOUT_S if stopped else DONE_ACK_TIMEOUT_S


def run_node(executable: str, make_node: Callable[[], Any], serve: Callable[[Any, Any], int | None],
             last_words: Callable[[Any], str], args: list[str] | None = None,
             usage: Callable[[], str] | None = None) -> int:
    """The life of one node process; the exit code (serve's, 0 after a stop, 2 for refused parameters).

    With -h or --help among the non-ROS arguments: print ``usage()`` (:func:`node_help`) and
    exit 0, starting nothing. Otherwise :func:`init_ros`, build the node (ConfigError: print
    why, exit 2), add it to the executor its ``executor`` parameter names,
    ``serve(node, executor)`` until it returns (its exit code, None for 0), SIGINT or
    shutdown (a RuntimeError after a stop request is that stop arriving inside an rclpy call)
    or :class:`PeerLost` (logged as an error, exit EXIT_PEER_LOST), then :func:`log_final`
    with ``last_words(node)``, destroy the node and shut rclpy down.
    """
    from rclpy.executors import ExternalShutdownException

    if usage is not None and help_requested(args):
        print(usage())
        return 0
    try:
        init_ros(args)
    except ConfigError as exc:
        print(f"{executable}: refused to start: {exc}", file=sys.stderr)
        return 2
    node, code = None, 1          # 1: an unexpected exception is on its way out
    try:
        node = make_node()
        executor = make_executor(node.cfg["executor"])
        executor.add_node(node)
        code = serve(node, executor) or 0
    except ConfigError as exc:
        print(f"{executable}: refused to start: {exc}", file=sys.stderr)
        code = 2
    except PeerLost as exc:
        node.get_logger().error(f"giving up: {exc}")
        code = EXIT_PEER_LOST
    except (KeyboardInterrupt, ExternalShutdownException):
        code = 0
    except RuntimeError:
        if not stop_requested():
            raise
        code = 0
    finally:
        if node is not None:
            log_final(node, last_words(node))
            flush_publishers(node, ack_timeout_s(stop_requested()))
        end_ros(node, code)
    return code


def end_ros(node: Any | None, code: int, executor: Any | None = None) -> None:
    """Shut ``executor`` down, destroy ``node`` and shut rclpy down, all within :func:`teardown_deadline`.

    For a process that ends next, with exit code ``code``: should the middleware's teardown
    hang, the deadline ends the process with that code.
    """
    import rclpy

    with teardown_deadline(code):
        if executor is not None:
            executor.shutdown()
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()


TEARDOWN_TIMEOUT_S = 5.0    # longest a going node waits for the middleware to destroy its node, s


def teardown_deadline(code: int):
    """Within the block (the middleware's teardown): after TEARDOWN_TIMEOUT_S, the stacks, then exit ``code``.

    Under load a stopped node (rider, controller) can stay tens of seconds inside rclpy's
    destroy_node, holding the GIL. gdb on one (the lock-step fault-injection tests in a loop
    beside scripts/under_load.sh): destroying the last node makes rmw_fastrtps delete the DDS
    participant, whose ``set_listener(nullptr)`` waits without a timeout for a discovery
    callback in flight (peers leave at the same moment); in Fast DDS 2.14.5 as built in the
    wheels that wait spins (``system_clock::now`` under it) and keeps re-taking the mutex the
    callback needs to finish (a ``dds.udp`` thread waiting for it in ``onWriterDiscovery``).
    The node has done its work and flushed its publishers by then: it goes anyway, with the
    exit code it would have had (rw_common.exit_deadline).
    """
    return exit_deadline(TEARDOWN_TIMEOUT_S, code)


def clock_mode_mismatch(node: Any, topic: str, params_file: str):
    """Event callbacks of a ``topic`` subscription whose QoS the node's ``clock_mode`` chose.

    An incompatible publisher gets an error line naming the parameter, not a silent wait for data.
    """
    from rclpy.event_handler import SubscriptionEventCallbacks
    from rclpy.qos import qos_policy_name_from_kind

    def on_incompatible(event) -> None:
        node.get_logger().error(
            f"{topic}: a publisher offers a QoS this subscription cannot match "
            f"({qos_policy_name_from_kind(event.last_policy_kind)}); nothing of it will arrive. "
            f"clock_mode is {node.cfg['clock_mode']!r}: a realtime plant (simulator clock_mode "
            "realtime, rw_hw_bridge) offers its sensor topics and /clock best-effort, a lock-step "
            "simulator reliable; start the graph through rw_studies (its plant value sets clock_mode) "
            f"or set clock_mode to the plant's ({params_file})")
    return SubscriptionEventCallbacks(incompatible_qos=on_incompatible)


def flush_publishers(node: Any, timeout_s: float) -> None:
    """Before a node goes: wait until every reliable reader acknowledged what it published.

    A reliable writer that is destroyed takes its unacknowledged samples with it; a recorder
    starved of CPU (two busy loops beside the graph) then lost the last commands of a run
    although it was stopped after every other node. At most ``timeout_s`` (wall s) in all,
    for readers that are gone; nothing to wait for once the context is shut down.
    """
    from rclpy.duration import Duration
    if not node.context.ok():
        return
    deadline = time.monotonic() + timeout_s
    unacknowledged = []
    for publisher in node.publishers:
        left_s = max(0.0, deadline - time.monotonic())
        try:
            if not publisher.wait_for_all_acked(Duration(nanoseconds=round(left_s * 1e9))):
                unacknowledged.append(publisher.topic_name)
        except RuntimeError:           # the context went meanwhile
            return
    if unacknowledged:
        topics = ", ".join(unacknowledged)
        node.get_logger().warning(f"stopping: not every reader acknowledged {topics} within {timeout_s:g} s: "
                                  "a slow reader (a recorder) lacks the last samples")


def adapted_qos(offered: list[QoSProfile], depth: int) -> QoSProfile:
    """Subscription QoS compatible with every offered profile, keep-last ``depth``.

    Reliable only if every publisher is, transient-local only if every publisher is (as
    rosbag2 subscribes): for readers that take whatever is offered (the recorder).
    """
    reliable = bool(offered) and all(q.reliability == ReliabilityPolicy.RELIABLE for q in offered)
    latched = bool(offered) and all(q.durability == DurabilityPolicy.TRANSIENT_LOCAL for q in offered)
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=depth,
                      reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
                      durability=DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE)


def _poll(probe: Callable[[], Any], timeout_s: float, poll_s: float) -> Any:
    """``probe()`` every poll_s (s) until it gives something true, for at most timeout_s; its last value."""
    deadline = time.monotonic() + timeout_s
    while not (value := probe()) and time.monotonic() < deadline:
        time.sleep(poll_s)
    return value


def wait_matched(publisher: Any, count: int, timeout_s: float, poll_s: float = 0.005) -> bool:
    """Block until ``publisher`` has ``count`` matched subscriptions; False after timeout_s.

    DDS matches endpoints in its own threads, so no spinning is needed. Used before a
    node's first publication, so that the first message of a run reaches every reader the
    graph started (docs/interfaces.md, lock-step protocol).
    """
    return _poll(lambda: publisher.get_subscription_count() >= count, timeout_s, poll_s)
