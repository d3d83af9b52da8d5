"""``ros2 launch rw_studies demo.launch.py``: the node graph of rw_studies/config/graph.yaml.

The same processes and overrides as ``python -m rw_studies.graph`` (rw_studies.bringup builds
both from the graph description). The launch shuts down when any node exits: the plant's exit
with code 0 is the normal end (a simulator, after duration_s); any other exit before the
shutdown is an error, named in one line, and ``ros2 launch`` exits 1. Arguments mirror the
graph's options (``--show-args`` lists them), for example ``ros2 launch rw_studies
demo.launch.py vehicle:=pendulum mode:=zero_ref scenario:=pendulum_hold duration_s:=5.0
bag_name:=pendulum``; ``plant:=hil`` starts the HIL bridge instead of the simulator, the
controller unchanged. Runs from any directory: the nodes read their installed defaults; the
bag goes to bag_dir (relative: to the current directory).
"""

import pathlib
import tempfile

from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, EmitEvent, LogInfo, OpaqueFunction, RegisterEventHandler
from launch.event_handlers import OnProcessExit
from launch.events import Shutdown
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node

from rw_controller_node.controller import MODES
from rw_studies.bringup import KEY_NEW, KEY_NONE, SCHEDULING, GraphOptions, message_key, with_await
from rw_studies.graph import graph_specs

ARGUMENTS = {   # name: (default, description)
    "plant": ("", "sim (the simulator) or hil (the HIL bridge to a device); '': graph.yaml's"),
    "vehicle": ("motorcycle", "pendulum or motorcycle (graph.yaml vehicles: plant and controller files)"),
    "mode": ("moving_ref_throw", f"controller mode: {', '.join(MODES)}"),
    "scenario": ("paper_ramp_steer", "rider scenario (rw_rider_node/config/scenarios.yaml); '': no rider"),
    "clock_mode": ("", "lockstep or realtime; '': the plant's first (sim: lockstep, hil: realtime)"),
    "duration_s": ("0.0", "plant time of a simulator run, s; 0: the scenario's length"),
    "bag_name": ("demo", "bag directory name; '': no recorder"),
    "bag_dir": ("bags", "parent directory of the bag (relative: to the current directory)"),
    "scheduling": ("pinned", f"loop nodes' scheduling: {', '.join(SCHEDULING)} (rw_studies.bringup)"),
    "message_key_file": (KEY_NEW, "key signing states and commands (docs/interfaces.md, 'Signed messages'): "
                         f"a key file, {KEY_NEW} (a new key in a new temporary directory) or {KEY_NONE}"),
}
CHOICES = {"scheduling": SCHEDULING}


def _options(value: dict[str, str]) -> GraphOptions:
    """GraphOptions of the arguments' values; ValueError naming a bad one."""
    for name, allowed in CHOICES.items():
        if value[name] not in allowed:
            raise ValueError(f"launch argument {name} = {value[name]!r} is not one of {list(allowed)}")
    try:
        duration_s = float(value["duration_s"])
    except ValueError:
        raise ValueError(f"launch argument duration_s = {value['duration_s']!r} is not a number "
                         "of seconds") from None
    return GraphOptions(plant=value["plant"], vehicle=value["vehicle"], mode=value["mode"],
                        scenario=value["scenario"], clock_mode=value["clock_mode"], duration_s=duration_s,
                        bag_name=value["bag_name"], bag_dir=value["bag_dir"],
                        scheduling=value["scheduling"], message_key_file=_key(value["message_key_file"]))


def _key(choice: str) -> str:
    """The graph's message_key_file: a new key goes into a new private temporary directory."""
    return message_key(choice, pathlib.Path(tempfile.mkdtemp(prefix="rw_graph_key_")) if choice == KEY_NEW
                       else pathlib.Path())


def _nodes(context):
    """Launch actions of the graph's NodeSpecs, with the launch arguments' values."""
    opt = _options({k: LaunchConfiguration(k).perform(context) for k in ARGUMENTS})
    specs = with_await(graph_specs(opt))
    actions = [Node(package=spec.package, executable=spec.executable, output="screen",
                    ros_arguments=spec.ros_arguments()[1:])     # after "--ros-args"
               for spec in specs]
    handlers = [RegisterEventHandler(OnProcessExit(target_action=a, on_exit=_ended(spec.executable, k == 0)))
                for k, (a, spec) in enumerate(zip(actions, specs))]
    return actions + handlers


def _ended(executable: str, plant: bool):
    """A node's exit: the plant's with code 0 shuts the launch down, any other before then fails it."""
    def on_exit(event, context):
        if context.is_shutdown:
            return None                     # stopped by the shutdown itself
        if plant and event.returncode == 0:
            return [LogInfo(msg="shutting down: the plant finished"),
                    EmitEvent(event=Shutdown(reason="the plant finished"))]
        raise RuntimeError(f"{executable} exited with code {event.returncode}"
                           f"{'' if plant else ' before the plant'}")
    return on_exit


def generate_launch_description():
    """The plant, controller, rider and recorder as rw_studies.graph starts them."""
    args = [DeclareLaunchArgument(k, default_value=v, description=d) for k, (v, d) in ARGUMENTS.items()]
    return LaunchDescription(args + [OpaqueFunction(function=_nodes)])
