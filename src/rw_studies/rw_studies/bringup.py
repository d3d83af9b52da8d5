"""The node graph of one run, built from the graph description (rw_studies/config/graph.yaml).

``plant`` (sim | hil) picks the process that owns the actuators and publishes the vehicle
state; the rest follows from it. The controller's ``clock_mode`` is the plant's (lockstep only
against a lock-step simulator; hardware runs realtime) and its ``use_sim_time`` stays false,
so the controller's code and parameter file are the same in simulation and on the bench, as
ros2_control keeps a controller ignorant of whether its hardware is real. Read by
rw_studies.graph (make demo), rw_studies.hil_run and launch/demo.launch.py.
"""

from __future__ import annotations

import dataclasses
import math
import os
import pathlib
from dataclasses import dataclass, field

from rw_common.config import ConfigError, Section, load_yaml
from rw_contract.link_auth import LinkKeyError, read_key, write_key

GRAPH_FILE = "package://rw_studies/config/graph.yaml"
ROLES = ("plant", "control", "recording")
CLOCK_MODES = ("lockstep", "realtime")
SCHEDULING = ("pinned", "fifo", "none")
KEY_NEW, KEY_NONE = "new", "none"      # message_key choices besides a key file: a new key per run, unsigned
# How the loop nodes (``loop: true``: the plant and the controller) are scheduled (rw_common.scheduling):
#   pinned: their parameter files' SCHED_FIFO priorities, each on a CPU of its own (when there are
#           enough), so neither waits for the other's CPU;
#   fifo:   the priorities alone; none: the default time-sharing scheduler for every node.


@dataclass(frozen=True)
class NodeSpec:
    """One process of the graph: executable, ``-p`` overrides, role and subscriptions (topic -> count)."""

    name: str
    package: str
    executable: str
    overrides: dict[str, str] = field(default_factory=dict)
    subscriptions: dict[str, int] = field(default_factory=dict)
    role: str = "control"              # one of ROLES: what losing it means to the run
    awaits_graph: bool = False         # a plant that waits for the graph's subscriptions (await_subscribers)
    argv: tuple[str, ...] = ()         # a process other than an installed node (e.g. a test probe)

    def command(self) -> list[str]:
        """The argv of this process: the installed executable and its ``--ros-args`` (or ``argv``)."""
        return list(self.argv) if self.argv else [str(executable_path(self.package, self.executable)),
                                                  *self.ros_arguments()]

    def ros_arguments(self) -> list[str]:
        """``--ros-args`` and the ``-p name:=value`` overrides (the node reads its installed defaults)."""
        args = ["--ros-args"]
        for key, value in self.overrides.items():
            args += ["-p", f"{key}:={value}"]
        return args


@dataclass(frozen=True)
class GraphOptions:
    """What to run: plant process, vehicle, controller mode, rider scenario, clock mode, length, bag."""

    plant: str = ""                    # sim | hil; "": the description's
    vehicle: str = "pendulum"
    mode: str = "zero_ref"
    scenario: str = "pendulum_hold"    # "": no rider node
    clock_mode: str = ""               # "": the plant's first (sim: lockstep, hil: realtime)
    duration_s: float = 0.0            # plant time of a simulator run, s; 0: the scenario's (graph.run)
    bag_name: str = ""                 # "": no recorder
    bag_dir: str = "bags"
    stats_path: str = ""
    scheduling: str = "pinned"         # one of SCHEDULING
    message_key_file: str = ""         # the graph's signing key (message_key below); "": unsigned
    extra: dict[str, dict[str, str]] = field(default_factory=dict)   # node name -> more overrides


@dataclass(frozen=True)
class Entry:
    """A process of the description: a plant (``plants:``) or a node every graph runs (``nodes:``)."""

    name: str
    package: str
    executable: str
    role: str
    loop: bool
    subscribes: tuple[str, ...]
    parameters: dict[str, str]
    runs_if: str = ""                  # a run value that must not be empty; "" always runs
    awaits_graph: bool = False         # plants: waits for the graph's subscriptions at start
    awaits_readers_of: str = ""        # topic whose readers its await_subscribers counts
    clock_modes: tuple[str, ...] = ()  # plants: the clock modes it runs, the first the default
    wired_by: tuple[str, ...] = ()     # parameters its ``subscribes`` follow: not to be overridden


@dataclass(frozen=True)
class GraphDescription:
    """The validated graph description."""

    plant: str
    plants: dict[str, Entry]
    vehicles: dict[str, dict[str, str]]       # name -> plant_config, controller_config
    nodes: tuple[Entry, ...]
    stop_on_recorder_loss: bool
    source: str

    @staticmethod
    def load(path: str = GRAPH_FILE) -> GraphDescription:
        """Read and validate ``path`` (ConfigError naming the file and key)."""
        root = load_yaml(path)
        plants_sec, vehicles_sec, nodes_sec = (root.section(k) for k in ("plants", "vehicles", "nodes"))
        plants = {name: _entry(plants_sec.section(name), name, plant=True) for name in plants_sec.keys()}
        vehicles = {name: _vehicle(vehicles_sec.section(name)) for name in vehicles_sec.keys()}
        nodes = tuple(_entry(nodes_sec.section(name), name, plant=False) for name in nodes_sec.keys())
        desc = GraphDescription(root.choice("plant", tuple(plants)), plants, vehicles, nodes,
                                root.flag("stop_on_recorder_loss"), root.source)
        for sec in (plants_sec, vehicles_sec, nodes_sec, root):
            sec.finish()
        return desc

    def specs(self, opt: GraphOptions) -> list[NodeSpec]:
        """The processes of the run ``opt``, the plant first (ConfigError for a bad choice)."""
        plant = self.plant_entry(opt.plant)
        clock_mode = opt.clock_mode or plant.clock_modes[0]
        if clock_mode not in plant.clock_modes:
            raise ConfigError(f"clock_mode = {clock_mode!r}: plant {plant.name!r} runs "
                              f"{list(plant.clock_modes)} only ({self.source})")
        if opt.vehicle not in self.vehicles:
            raise ConfigError(f"vehicle = {opt.vehicle!r} is not one of {sorted(self.vehicles)} "
                              f"({self.source})")
        if opt.scheduling not in SCHEDULING:
            raise ConfigError(f"scheduling = {opt.scheduling!r} is not one of {list(SCHEDULING)}")
        _check_run(opt)
        values = {"vehicle": opt.vehicle, **self.vehicles[opt.vehicle], "mode": opt.mode,
                  "scenario": opt.scenario, "clock_mode": clock_mode,
                  "duration_s": repr(float(opt.duration_s)),
                  "bag_name": opt.bag_name, "bag_dir": opt.bag_dir, "stats_path": opt.stats_path,
                  "message_key_file": opt.message_key_file}
        entries = [plant] + [n for n in self.nodes if not n.runs_if or values[n.runs_if]]
        readers: dict[str, int] = {}
        for e in entries:
            for topic in e.subscribes:
                readers[topic] = readers.get(topic, 0) + 1
        cpus = loop_cpus(sum(e.loop for e in entries)) if opt.scheduling == "pinned" else []
        specs = []
        for e in entries:
            overrides = {k: _value(v, values, self.source) for k, v in e.parameters.items()}
            overrides = {k: v for k, v in overrides.items() if v is not None}
            if e.awaits_readers_of:
                overrides["await_subscribers"] = str(readers.get(e.awaits_readers_of, 0))
            if e.loop:
                overrides |= _scheduling(opt.scheduling, cpus.pop(0) if cpus else None)
            extra = opt.extra.get(e.executable, {})
            wired = sorted(set(extra) & set(e.wired_by))
            if wired:
                raise ConfigError(f"override {e.executable}:{wired[0]}: the graph's subscriptions of "
                                  f"{e.executable} ({', '.join(e.subscribes)}) follow its value "
                                  f"{e.parameters[wired[0]]!r}; run that node outside the graph to change it "
                                  f"({self.source})")
            specs.append(NodeSpec(e.executable, e.package, e.executable, {**overrides, **extra},
                                  {t: 1 for t in e.subscribes}, e.role, e.awaits_graph))
        unknown = sorted(set(opt.extra) - {s.name for s in specs})
        if unknown:
            raise ConfigError(f"overrides for node(s) {', '.join(unknown)}, which this graph does not run; "
                              f"its nodes: {', '.join(s.name for s in specs)}")
        return specs

    def plant_entry(self, name: str) -> Entry:
        """The plant process ``name`` ("": the description's ``plant``)."""
        name = name or self.plant
        if name not in self.plants:
            raise ConfigError(f"plant = {name!r} is not one of {sorted(self.plants)} ({self.source})")
        return self.plants[name]


def _check_run(opt: GraphOptions) -> None:
    """Refuse, before any process starts, what a node would refuse at its start (ConfigError).

    The controller's mode, the rider's scenario, the run's length, and a bag that exists (the
    recorder would exit and the simulator wait for its subscriptions).
    """
    from rw_controller_node.controller import MODES
    from rw_rider_node.scenarios import scenario_names

    if opt.mode not in MODES:
        raise ConfigError(f"mode = {opt.mode!r} is not one of {list(MODES)}")
    if opt.scenario and opt.scenario not in scenario_names():
        raise ConfigError(f"scenario = {opt.scenario!r} is not one of {scenario_names()} "
                          "(rw_rider_node/config/scenarios.yaml)")
    if not math.isfinite(opt.duration_s) or opt.duration_s < 0.0:
        raise ConfigError(f"duration_s = {opt.duration_s!r} s; allowed: 0 (the scenario's length) or more")
    bag = pathlib.Path(opt.bag_dir) / opt.bag_name
    if opt.bag_name and bag.exists():
        raise ConfigError(f"bag {opt.bag_name!r}: {bag} exists already; choose another bag name or remove it")


def _entry(sec: Section, name: str, plant: bool) -> Entry:
    params = sec.section("parameters")
    entry = Entry(
        name=name, package=sec.text("package"), executable=sec.text("executable"),
        role="plant" if plant else sec.choice("role", ROLES[1:]), loop=sec.flag("loop", False),
        subscribes=tuple(sec.words("subscribes")),
        parameters={k: _scalar(params, k) for k in params.keys()},
        runs_if="" if plant else sec.choice("runs_if", ("", "scenario", "bag_name"), ""),
        awaits_graph=sec.flag("awaits_graph") if plant else False,
        awaits_readers_of="" if plant else sec.text("awaits_readers_of", ""),
        clock_modes=tuple(sec.words("clock_modes", CLOCK_MODES, non_empty=True)) if plant else (),
        wired_by=tuple(sec.words("wired_by")) if sec.has("wired_by") else ())
    sec.finish()
    unset = [w for w in entry.wired_by if w not in entry.parameters]
    if unset:
        raise ConfigError(f"{name}: wired_by names {unset[0]!r}, which its parameters do not set")
    return entry


def _vehicle(sec: Section) -> dict[str, str]:
    vehicle = {"plant_config": sec.text("plant_config"), "controller_config": sec.text("controller_config")}
    sec.finish()
    return vehicle


def _scalar(sec: Section, key: str) -> str:
    """A parameter value as the text a ``-p`` override carries (booleans as ROS spells them)."""
    value = sec.scalar(key)
    return str(value).lower() if isinstance(value, bool) else str(value)


def _value(template: str, values: dict[str, str], source: str) -> str | None:
    """``template`` with ``$name`` replaced by that run value, quoted (ROS keeps it a string).

    None when that value is empty: the node keeps its installed default.
    """
    if not template.startswith("$"):
        return template
    name = template[1:]
    if name not in values:
        raise ConfigError(f"{source}: ${name} is not a run value; known: {', '.join(sorted(values))}")
    if not values[name]:
        return None
    return values[name] if name == "duration_s" else quoted(values[name])


def message_key(choice: str, directory: pathlib.Path) -> str:
    """The run's message_key_file for ``choice``; ConfigError for a key file that cannot be used.

    KEY_NEW: a new key in ``directory``; KEY_NONE: '' (unsigned); else the key file named.
    """
    if choice == KEY_NONE:
        return ""
    if choice != KEY_NEW:
        try:
            read_key(choice)
        except LinkKeyError as exc:
            raise ConfigError(f"message_key_file: {exc}") from None
        return choice
    directory.mkdir(parents=True, exist_ok=True)
    path = directory / "message.key"
    path.unlink(missing_ok=True)
    return str(write_key(path).resolve())


def with_await(specs: list[NodeSpec]) -> list[NodeSpec]:
    """``specs`` with the plant (specs[0]) told to wait for every subscription of the others.

    Only a plant that ``awaits_graph`` (the simulator) takes it; the others' subscriptions,
    probes included, tell it what to wait for before t = 0.
    """
    plant = specs[0]
    if not plant.awaits_graph:
        return specs
    wanted: dict[str, int] = {}
    for spec in specs[1:]:
        for topic, count in spec.subscriptions.items():
            wanted[topic] = wanted.get(topic, 0) + count
    overrides = {"await_subscribers": quoted(",".join(f"{t}={n}" for t, n in sorted(wanted.items()))),
                 **plant.overrides}
    return [dataclasses.replace(plant, overrides=overrides)] + specs[1:]


def executable_path(package: str, executable: str) -> pathlib.Path:
    """``<prefix>/lib/<package>/<executable>`` of an installed package, as ``ros2 run`` finds it."""
    from ament_index_python.packages import PackageNotFoundError, get_package_prefix
    try:
        return pathlib.Path(get_package_prefix(package)) / "lib" / package / executable
    except PackageNotFoundError:
        raise ConfigError(f"package {package!r} is not installed in the ament index; build the workspace "
                          "and source it (source scripts/env.sh)") from None


def quoted(text: str) -> str:
    """A string parameter value that ROS will not re-type (e.g. a path that looks like a number)."""
    return "'" + text.replace("'", "") + "'"


def _scheduling(kind: str, cpu: int | None) -> dict[str, str]:
    """Scheduling overrides of one loop node for a SCHEDULING ``kind``."""
    if kind == "none":
        return {"realtime_priority": "0", "middleware_priority": "0"}
    return {"cpu_affinity": quoted(str(cpu))} if kind == "pinned" and cpu is not None else {}


def loop_cpus(count: int) -> list[int]:
    """The CPUs ``pinned`` gives the loop nodes, one each in order; [] with too few CPUs."""
    cpus = sorted(os.sched_getaffinity(0))
    return cpus[:count] if len(cpus) >= count else []
