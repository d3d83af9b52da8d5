"""Timing benchmarks: ``make bench`` -> results/bench/bench.json (package://rw_studies/config/bench.yaml).

A small registry: an entry is a function taking the parsed bench configuration's root (and its
path) and returning ``{key: {"value": number, "unit": str, ...details}}``; ``@register("name")`` adds
it. ``main`` runs the entries (all, or ``--only NAME``: an entry, or every entry NAME_*), each on
its own: its keys are merged into the JSON file as soon as it finishes (keys of entries not
run are kept, each tagged with its ``entry``); an entry that raises is written under
``failed_entries`` with its error, the figures it gave before are marked ``stale``, the
others still run, and the command exits 1. Timings are medians of repeated runs in this one
process: wall time (time.perf_counter) for the real-time factor, with the CPU time
(time.process_time) beside it, and CPU time for the step ratios.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import pathlib
import shutil
import statistics
import sys
import time
import traceback
from collections.abc import Callable, Sequence

import numpy as np

from rw_common.config import ConfigError, Section, load_yaml, resolve_path

DEFAULT_PATH = "package://rw_studies/config/bench.yaml"
# the file's top-level keys
SECTIONS = ("output_path", "plant", "loop_instructions", "integrator_error", "analysis", "hil", "graph",
            "message_auth")
Entry = Callable[[Section, str], dict[str, dict]]   # (config root, config path) -> results
ENTRIES: dict[str, Entry] = {}
FAILED_KEY = "failed_entries"       # bench.json: entry name -> its error, for entries that raised
TRACEBACK_LINES = 12                # last lines of a failed entry's traceback kept in bench.json


def register(name: str) -> Callable[[Entry], Entry]:
    """Decorator adding an entry to the registry under ``name``."""
    def add(fn: Entry) -> Entry:
        ENTRIES[name] = fn
        return fn
    return add


def median_time_s(fn: Callable[[], object], repeats: int, cpu: bool = False) -> float:
    """Median wall time (or with ``cpu`` this process's CPU time) of ``repeats`` calls of fn, s.

    On a shared machine the CPU time is the steadier figure: other processes stretch the
    wall time but not the time this process computes.
    """
    clock = time.process_time if cpu else time.perf_counter
    times = []
    for _ in range(repeats):
        start = clock()
        fn()
        times.append(clock() - start)
    return statistics.median(times)


def wall_and_cpu_s(fns: dict[str, Callable[[], object]], repeats: int,
                   prepare: Callable[[], object] = lambda: None) -> dict[str, tuple[float, float]]:
    """Medians of wall and CPU time (s) of each of ``fns`` over ``repeats`` rounds.

    Each round calls every function once, in turn, so that the variants compared share the
    host's state of the moment (on this VM a loop's speed drifts by 2x within minutes);
    ``prepare`` before each call, not timed.
    """
    times: dict[str, list[tuple[float, float]]] = {name: [] for name in fns}
    for _ in range(repeats):
        for name, fn in fns.items():
            prepare()
            w0, c0 = time.perf_counter(), time.process_time()
            fn()
            times[name].append((time.perf_counter() - w0, time.process_time() - c0))
    return {name: (statistics.median(w for w, _ in t), statistics.median(c for _, c in t))
            for name, t in times.items()}


# ----------------------------------------------------------------------------- plant entries

@register("plant")
def plant_entries(root: Section, path: str) -> dict[str, dict]:
    """plant_realtime_factor, plant_only_realtime_factor (both backends) and plant_step_over_aba.

    The manoeuvre is exactly the README's primary one: study ``manoeuvre`` of
    rw_studies/config/studies.yaml (its plant, vehicle, controller and mode, scenario, duration and rates),
    in process through run_closed_loop. ``plant_only`` replays the torques the controller sent
    in that very run and the rider's demands it saw (same trajectory, no controller or rider
    work): the plant's steps, its loop readout and the loop itself. Each figure is simulated
    time over the median CPU time of ``repeats`` runs (wall time beside it), the variants of
    one backend interleaved run by run, the compiled backend and the Pinocchio backend timed
    in turn in this one process.
    """
    from rw_sim_node.motorcycle import INTEGRATORS, MotorcyclePlant
    from rw_sim_node.plant_reference import ErrorCase, integrator_error, standstill_slip

    sec = root.section("plant")
    study = sec.text("study")
    repeats = sec.integer("repeats", 1, 100)
    samples = sec.integer("step_samples", 1, 10**6)
    heavier = sec.number("standstill_heavier_main_body", 1.0, 10.0)
    chosen = sec.section("integrators")
    methods = [m for m in INTEGRATORS if chosen.flag(m)]
    chosen.finish()
    sec.finish()

    loops = {backend: _manoeuvre_loops(study, backend, repeats) for backend in ("compiled", "pinocchio")}
    compiled, reference = loops["compiled"], loops["pinocchio"]
    plant = reference["plant"]
    configured = plant.options.integrator
    aba_s = _bare_aba_s(plant, samples, repeats)
    breakdown = _cost_breakdown(plant, compiled["plant"], compiled["settings"], samples, repeats)
    q, v, z = plant.get_state()
    case = ErrorCase.from_config(path)
    options = plant.options
    body = plant.params.main_body
    heavy = MotorcyclePlant(dataclasses.replace(plant.params, main_body=dataclasses.replace(
        body, mass_kg=heavier * body.mass_kg)), options)   # stability margin of the wheel-spin mode at rest
    dt_s = compiled["settings"].physics_dt_s
    per_method = {}
    for method in methods:
        per_method[method] = {}
        for label, p in (("pinocchio", plant), ("compiled", compiled["plant"])):
            p.options = dataclasses.replace(p.options, integrator=method)
            p.set_state(q, v, z)
            step_s = median_time_s(lambda p=p: [p.step(dt_s, p.torques) for _ in range(samples)],
                                   repeats, cpu=True) / samples
            p.options = options
            per_method[method][f"{label}_step_cpu_us"] = step_s * 1e6
            per_method[method][f"{label}_step_over_aba"] = step_s / aba_s
        calls = _calls_per_step(plant, lambda m=method: _steps(plant, m, dt_s, samples), samples)
        dq, dv = integrator_error(plant, case, method, dt_s)
        per_method[method].update({
            "step_cpu_us": per_method[method]["pinocchio_step_cpu_us"],
            "step_over_aba": per_method[method]["pinocchio_step_over_aba"],
            "aba_calls_per_step": calls[0], "tyre_calls_per_step": calls[1],
            "tyre_share_of_step": calls[1] * breakdown["tyre_forces"]
            / per_method[method]["pinocchio_step_cpu_us"],
            "error_q": dq, "error_v": dv,
            "standstill_max_kappa": standstill_slip(plant, method, dt_s),
            "standstill_max_kappa_heavier": standstill_slip(heavy, method, dt_s)})
    settings = compiled["settings"]
    what = {"study": f"{study} (rw_studies/config/studies.yaml)", "plant_config": settings.plant_config,
            "vehicle_config": settings.vehicle_config, "controller_config": settings.controller_config,
            "mode": compiled["mode"], "scenario": settings.scenario, "duration_s": settings.duration_s,
            "physics_dt_s": settings.physics_dt_s, "control_dt_s": settings.control_dt_s,
            "integrator": configured, "repeats": repeats, "clock": "CPU time (time.process_time), median",
            "load_average_1min": os.getloadavg()[0]}

    def entry(loop: dict, key: str, unit: str) -> dict:
        return {"value": loop[key]["cpu_factor"], "unit": unit, "cpu_s": loop[key]["cpu_s"],
                "wall_s": loop[key]["wall_s"], "wall_realtime_factor": loop[key]["wall_factor"],
                "backend": loop["plant"].backend, "reset_cpu_ms": loop["reset_cpu_s"] * 1e3, **what}
    from_reset = "from a reset plant (the reset's trim, reset_cpu_ms, is not counted)"
    with_controller = ("simulated s per CPU s: plant, loop readout and the study's roll controller in "
                       f"process, {from_reset}")
    plant_only = ("simulated s per CPU s: plant steps, loop readout and the loop (the controller's torques "
                  f"and the rider's demands replayed), {from_reset}")
    return {
        "plant_realtime_factor": {**entry(compiled, "closed", with_controller), "goal": ">= 50",
                                  "pinocchio_value": reference["closed"]["cpu_factor"],
                                  "python_controller_value": compiled["closed_python"]["cpu_factor"],
                                  "controller": compiled["controller"]},
        "plant_only_realtime_factor": {**entry(compiled, "replay", plant_only), "goal": ">= 150",
                                       "pinocchio_value": reference["replay"]["cpu_factor"]},
        "plant_pinocchio_realtime_factor": entry(reference, "closed", f"{with_controller} (Pinocchio)"),
        "plant_pinocchio_only_realtime_factor": entry(reference, "replay", f"{plant_only} (Pinocchio)"),
        "plant_step_over_aba": {
            "value": per_method[configured]["compiled_step_over_aba"] if configured in per_method else None,
            "unit": "one compiled plant step / one bare pin.aba (CPU time)", "aba_cpu_us": aba_s * 1e6,
            "pinocchio_backend": per_method[configured]["pinocchio_step_over_aba"] if configured in per_method
            else None, "integrator": configured, "per_integrator": per_method, "breakdown_cpu_us": breakdown,
            "error_case": "rw_studies/config/bench.yaml integrator_error "
                          "(max |q - q_ref|, |v - v_ref| at the horizon)",
        },
    }


class _Recording:
    """A controller wrapper keeping every output of the controller it wraps (``step_values``' too)."""

    def __init__(self, controller) -> None:
        self.controller, self.outputs, self.demands = controller, [], []
        if hasattr(controller, "step_values"):
            self.step_values = self._record_values

    def step(self, measurement, demand):
        out = self.controller.step(measurement, demand)
        self.outputs.append(out)
        self.demands.append(demand)
        return out

    def _record_values(self, time_s, measured, demand):
        out = self.controller.step_values(time_s, measured, demand)
        self.outputs.append(out)
        self.demands.append(demand)
        return out


def _manoeuvre_loops(study: str, backend: str, repeats: int) -> dict:
    """Time the study's manoeuvre on ``backend``: with its controller, and with its torques replayed.

    ``closed`` runs the study's ``controller_backend`` (rw_controller_node.compiled_controller),
    ``closed_python`` RollController itself; ``replay`` sends the outputs of a run of the
    study's controller again (closed_loop.Replay, with the demands it saw), through the same
    path of the loop (in C for the compiled one), so it times that loop less the controller's
    and the rider's own work. Each run starts from plant.reset(), which is timed apart.
    """
    from rw_controller_node.compiled_controller import roll_controller
    from rw_controller_node.controller import ControllerConfig, RollController
    from rw_rider_node.scenarios import load_scenario
    from rw_sim_node.motorcycle import MotorcyclePlant
    from rw_studies.closed_loop import Replay, run_closed_loop
    from rw_studies.settings import StudySettings

    settings = StudySettings.load(study)
    plant = MotorcyclePlant.from_config(settings.plant_config, settings.vehicle_config or None)
    plant = MotorcyclePlant(plant.params, dataclasses.replace(plant.options, backend=backend))
    if plant.backend != backend:
        raise SystemExit(f"bench plant: backend {backend} is not available (see the message above)")
    rider = load_scenario(settings.scenario)
    steps = (settings.duration_s, settings.physics_dt_s, settings.control_dt_s)
    config = ControllerConfig.from_config(settings.controller_config)
    recording = _Recording(roll_controller(config, settings.controller_backend))
    plant.reset()
    run_closed_loop(plant, recording, rider, *steps)          # the torques to replay (not timed)
    outputs = recording.outputs

    def closed() -> None:
        run_closed_loop(plant, roll_controller(config, settings.controller_backend), rider, *steps)

    def closed_python() -> None:
        run_closed_loop(plant, RollController(config), rider, *steps)

    def replay() -> None:
        run_closed_loop(plant, replayed.pop(), rider, *steps)

    replayed = [Replay(outputs, recording.demands) for _ in range(repeats)]
    out = {"plant": plant, "settings": settings, "mode": config.mode,
           "controller": f"{type(roll_controller(config, settings.controller_backend)).__name__} "
                         f"(controller_backend {settings.controller_backend}, in process)",
           "reset_cpu_s": median_time_s(plant.reset, repeats, cpu=True)}
    variants = {"closed": closed, "replay": replay}
    if backend == "compiled":          # the Python controller's cost is the same on both backends
        variants["closed_python"] = closed_python
    for key, (wall_s, cpu_s) in wall_and_cpu_s(variants, repeats, plant.reset).items():
        out[key] = {"cpu_s": cpu_s, "wall_s": wall_s, "cpu_factor": settings.duration_s / cpu_s,
                    "wall_factor": settings.duration_s / wall_s}
    return out


def _bare_aba_s(plant, samples: int, repeats: int) -> float:
    """CPU time of one bare pin.aba at the plant's state, s."""
    import pinocchio as pin

    model = plant.model
    data = model.createData()
    q, v, _ = plant.get_state()
    tau = np.zeros(model.nv)
    fext = pin.StdVec_Force()
    for _ in range(model.njoints):
        fext.append(pin.Force.Zero())
    return median_time_s(lambda: [pin.aba(model, data, q, v, tau, fext) for _ in range(samples)],
                         repeats, cpu=True) / samples


def _steps(plant, method: str, dt_s: float, count: int) -> None:
    """``count`` plant steps of ``dt_s`` with ``method`` and the plant's last torques, no readouts."""
    options = plant.options
    plant.options = dataclasses.replace(options, integrator=method)
    try:
        for _ in range(count):
            plant.step(dt_s, plant.torques)
    finally:
        plant.options = options


def _calls_per_step(plant, run: Callable[[], object], steps: int) -> tuple[float, float]:
    """(pin.aba calls, tyre-model calls) per plant step while ``run`` makes ``steps`` steps.

    Counts by wrapping pin.aba and both tyres' ``forces`` for the duration of the run (the
    plant looks both up at each call); the originals are restored after.
    """
    import pinocchio as pin

    count = [0, 0]
    aba = pin.aba

    def counted(fn, slot):
        def wrapper(*args):
            count[slot] += 1
            return fn(*args)
        return wrapper

    tyres = list({id(wheel.tyre): wheel.tyre for wheel in plant.wheels}.values())
    pin.aba = counted(aba, 0)
    for tyre in tyres:
        tyre.forces = counted(tyre.forces, 1)
    try:
        run()
    finally:
        pin.aba = aba
        for tyre in tyres:
            del tyre.forces
    return count[0] / steps, count[1] / steps


def _cost_breakdown(plant, compiled, settings, samples: int, repeats: int) -> dict[str, float]:
    """CPU time (us) of the pieces of one control step at the plant's current state.

    ``derivative``: one Pinocchio force evaluation (contact, tyres, drag, pin.aba);
    ``tyre_forces``: one call of the front tyre's model at its current inputs; ``readout``:
    sensors() plus ground_truth() at a fresh state (Pinocchio backend); ``compiled_step``,
    ``compiled_loop_readout``: the compiled backend's step and loop readout;
    ``compiled_period_<set>``: one control period's library call (its steps and the loop
    readout, as MotorcyclePlant.advance makes it) on each of the library's function sets
    (compiled_plant.VARIANTS); ``controller``: one RollController.step of the study's
    controller; ``compiled_controller``: one step of its compiled twin as the loop calls it
    (``step_values``).
    """
    from rw_contract.signals import Measurement
    from rw_controller_node.compiled_controller import CompiledRollController
    from rw_controller_node.controller import RollController
    from rw_rider_node.scenarios import load_scenario
    from rw_sim_node import compiled_plant

    q, v, z = plant.get_state()
    torques = plant.torques
    truth = plant.ground_truth().front_tyre
    tyre = plant.wheels[0].tyre
    inputs = (truth.normal_load_n, truth.longitudinal_slip, truth.slip_angle_rad, truth.camber_rad)
    compiled.set_state(q, v, z)
    sample = compiled.loop_readout().tolist()
    controller = RollController.from_config(settings.controller_config)
    twin = CompiledRollController(controller.config)
    demand = load_scenario(settings.scenario).demand(plant.time_s)
    measurement = Measurement(plant.time_s, *sample[0:8])

    def readout() -> None:
        plant.set_state(q, v, z)
        plant.sensors()
        plant.ground_truth()

    pieces = {
        "derivative": lambda: plant.derivative(q, v, z, torques),
        "tyre_forces": lambda: tyre.forces(*inputs),
        "readout": readout,
        "compiled_step": lambda: compiled.step(settings.physics_dt_s, torques),
        "compiled_loop_readout": compiled.loop_readout,
        "controller": lambda: controller.step(measurement, demand),
        "compiled_controller": lambda: twin.step_values(plant.time_s, sample[0:8], demand),
    }
    lib = compiled_plant.load_library(compiled.model)
    steps = round(settings.control_dt_s / settings.physics_dt_s)
    method, substeps = compiled.options.integrator, compiled.options.substeps
    for variant in compiled_plant.VARIANTS:
        dyn = compiled_plant.CompiledDynamics(lib, compiled._compiled.params, variant)
        dyn.set_state(q, v, z)
        dyn.set_torques(torques.reaction_wheel_n_m, torques.steer_n_m, torques.drive_n_m)
        pieces[f"compiled_period_{variant}"] = lambda dyn=dyn: dyn.step(
            method, settings.physics_dt_s / substeps, steps * substeps, readout=True)
    out = {name: median_time_s(lambda fn=fn: [fn() for _ in range(samples)], repeats, cpu=True)
           / samples * 1e6 for name, fn in pieces.items()}
    plant.set_state(q, v, z)
    return out


@register("loop_instructions")
def loop_instruction_entries(root: Section, path: str) -> dict[str, dict]:
    """loop_instructions_per_period: the closed loop's instructions per control period (callgrind).

    Load-free beside plant_realtime_factor: rw_studies.loop_instructions counts a short and a
    long run of the study's manoeuvre for each controller backend.
    """
    from rw_controller_node.compiled_controller import BACKENDS
    from rw_studies.loop_instructions import per_period

    sec = root.section("loop_instructions")
    study = sec.text("study")
    short_s = sec.number("short_s", 0.0, 3600.0, open_lo=True)
    long_s = sec.number("long_s", short_s, 3600.0, open_lo=True)
    backends = tuple(sec.words("controller_backends", BACKENDS, non_empty=True))
    sec.finish()
    first = backends[0]
    unit = (f"instructions per control period, controller {first} (valgrind callgrind: {long_s:g} s run "
            f"less {short_s:g} s run, study {study})")
    if shutil.which("valgrind") is None:     # a result, not a crash: the other entries' figures stand
        return {"loop_instructions_per_period": {"value": None, "unit": unit,
                                                 "note": "valgrind not found (apt-get install valgrind)"}}
    counts = per_period(study, short_s, long_s, backends)
    return {"loop_instructions_per_period": {"value": counts[first]["per_period"], "unit": unit,
                                             **{f"{b}_controller": counts[b] for b in backends}}}


# ----------------------------------------------------------------------------- bag analysis entry

@register("analysis")
def analysis_entries(root: Section, path: str) -> dict[str, dict]:
    """analysis_60s_bag_s: rw_bag analyze of a 60 s bag (rw_bag.benchmark).

    The bag is recorded from the full node graph (source graph), synthesised (synthetic) or
    a given file (bag).
    """
    import tempfile

    from rw_bag.benchmark import analysis_time

    sec = root.section("analysis")
    source = sec.choice("source", ("graph", "synthetic", "bag"))
    bag = sec.text("bag")
    duration_s = sec.number("duration_s", 0.0, 3600.0, open_lo=True)
    graph = sec.section("graph")
    vehicle, mode, scenario = graph.text("vehicle"), graph.text("mode"), graph.text("scenario")
    timeout_s = graph.number("timeout_s", 0.0, 1e5, open_lo=True)
    graph.finish()
    repeats = sec.integer("repeats", 1, 100)
    workers = sec.integer("workers", 0, 64)
    sec.finish()
    with tempfile.TemporaryDirectory(prefix="rw_bench_graph_") as tmp:
        what = f"recorded bag {bag}"
        if source == "graph":
            from rw_studies.graph import GraphOptions, run
            opt = GraphOptions(vehicle=vehicle, mode=mode, scenario=scenario, duration_s=duration_s,
                               bag_name="analysis60", bag_dir=tmp)
            logs = pathlib.Path("build") / "graph_logs" / "bench_analysis"
            result = run(opt, logs, timeout_s=timeout_s)
            if not result.ok:
                raise RuntimeError(f"the graph run failed {result.exit_codes}; logs in {logs}")
            bag = str(pathlib.Path(tmp) / "analysis60")
            what = f"recorded from the full graph ({vehicle}, {mode}, {scenario}, {duration_s:g} s lockstep)"
        elif source == "synthetic":
            bag = ""
        return analysis_time(bag, duration_s, repeats, workers, what)


# ----------------------------------------------------------------------------- HIL entry

@register("hil")
def hil_entries(root: Section, path: str) -> dict[str, dict]:
    """max_tolerated_delay_ms: command delay the manoeuvre survives over the HIL link."""
    from rw_studies.delay_study import bench_entry

    sec = root.section("hil")
    study, pendulum, out = sec.text("study_config"), sec.text("pendulum_study_config"), sec.text("output_dir")
    sec.finish()
    return bench_entry(study, pendulum, out)


# ----------------------------------------------------------------------------- node graph entries

@register("graph_lockstep")
def graph_lockstep_entries(root: Section, path: str) -> dict[str, dict]:
    """graph_lockstep_realtime_factor: the four-process graph in lock-step (rw_studies.graph_bench)."""
    from rw_studies.graph_bench import GraphBench, lockstep_entries

    return lockstep_entries(GraphBench.from_config(root.section("graph")))


@register("graph_realtime")
def graph_realtime_entries(root: Section, path: str) -> dict[str, dict]:
    """realtime_jitter_p50/p99_ms, deadline_misses and the host's floor (rw_studies.graph_bench)."""
    from rw_studies.graph_bench import GraphBench, realtime_entries

    return realtime_entries(GraphBench.from_config(root.section("graph")))


# ----------------------------------------------------------------------------- signed messages

@register("message_auth")
def message_auth_entries(root: Section, path: str) -> dict[str, dict]:
    """message_sign_us, message_verify_us: CPU time to sign and to check one state and one command.

    The messages are the nodes' own (rw_common.cdr encodings of a pendulum state and a command);
    each round checks them all with a new verifier (every message fresh).
    """
    from rw_interfaces.msg import ActuatorCommand, VehicleState

    from rw_common import cdr, messages
    from rw_contract.topics import COMMAND, STATE
    from rw_sim_node.plants import make_plant

    sec = root.section("message_auth")
    count, repeats = sec.integer("messages", 1, 10 ** 7), sec.integer("repeats", 1, 100)
    sec.finish()
    state = messages.fill_vehicle_state(messages.new_vehicle_state(plain=True),
                                        make_plant("pendulum", None).sensors(), 1)
    data = {STATE.name: cdr.codec(VehicleState).encode(state),
            COMMAND.name: cdr.codec(ActuatorCommand).encode(ActuatorCommand(sequence=1))}
    out = {}
    for kind, topic in (("state", STATE.name), ("command", COMMAND.name)):
        sign_s, verify_s, size = _auth_costs(topic, data[topic], count, repeats)
        unit = f"us of CPU per {kind} message of {size} bytes (median of {repeats} rounds of {count})"
        out[f"message_sign_{kind}_us"] = {"value": sign_s / count * 1e6, "unit": unit}
        out[f"message_verify_{kind}_us"] = {"value": verify_s / count * 1e6, "unit": unit}
    return out


def _auth_costs(topic: str, data: bytes, count: int, repeats: int) -> tuple[float, float, int]:
    """Median CPU s to sign ``count`` copies of ``data`` and to check them; the signed size in bytes."""
    from rw_contract.message_auth import GID_BYTES, MessageSigner, MessageVerifier

    key = bytes(32)
    writer = bytes(GID_BYTES)
    signer = MessageSigner(key, topic, writer)
    signed = [signer.sign(data) for _ in range(count)]     # stamps increasing: all fresh to a new verifier

    def check() -> list[str]:
        verifier = MessageVerifier(key, topic, lambda: 0)
        return [verifier.refusal(m, writer) for m in signed]
    if any(check()):
        raise RuntimeError(f"message_auth: a {topic} message signed here was refused: {set(check())}")
    sign_s = median_time_s(lambda: [signer.sign(data) for _ in range(count)], repeats, cpu=True)
    return sign_s, median_time_s(check, repeats, cpu=True), len(signed[0])


# ----------------------------------------------------------------------------- running

def selected(names: Sequence[str] | None) -> list[str]:
    """The entries ``names`` select (each an entry or the prefix of entries NAME_*); all if None."""
    if not names:
        return list(ENTRIES)
    chosen = []
    for name in names:
        matches = [e for e in ENTRIES if e == name or e.startswith(f"{name}_")]
        if not matches:
            raise ConfigError(f"--only {name}: no such entry; entries: {', '.join(sorted(ENTRIES))}")
        chosen += [m for m in matches if m not in chosen]
    return chosen


def _failure(exc: BaseException) -> dict:
    """What bench.json keeps of an entry that raised: the error, where, and the machine load."""
    lines = traceback.format_exception(exc)
    return {"error": f"{type(exc).__name__}: {exc}", "traceback": "".join(lines[-TRACEBACK_LINES:]),
            "load_average_1min": os.getloadavg()[0], "at_unix_s": round(time.time())}


def _record(merged: dict, name: str, results: dict | None, failure: dict | None) -> None:
    """Merge one entry's outcome: its keys (tagged with the entry), or its failure (older keys: stale)."""
    failed = merged.setdefault(FAILED_KEY, {})
    if failure is None:
        failed.pop(name, None)
        merged.update({key: {**value, "entry": name} for key, value in results.items()})
        return
    failed[name] = failure
    for key, value in merged.items():
        if key != FAILED_KEY and isinstance(value, dict) and value.get("entry") == name:
            value["stale"] = f"entry {name} failed in the latest run ({FAILED_KEY}): an earlier figure"


Outcome = Callable[[str, dict | None, dict | None], None]     # (entry, results, failure)


def run(names: Sequence[str] | None = None, path: str = DEFAULT_PATH,
        report: Outcome | None = None) -> tuple[pathlib.Path, dict, dict]:
    """Run the entries ``names`` (default all), each on its own, into the output file.

    Returns (output path, results of the entries that succeeded, failures by entry name);
    the file is rewritten after every entry, so what finished is kept whatever comes after.
    ``report(name, results, failure)`` is called as each entry ends.
    """
    root = load_yaml(path)
    unknown = sorted(set(root.keys()) - set(SECTIONS))
    if unknown:
        raise ConfigError(f"{root.source}: unknown key(s) {', '.join(unknown)}; known: {', '.join(SECTIONS)}")
    out_path = resolve_path(root.text("output_path"))
    chosen = selected(names)
    merged = json.loads(out_path.read_text()) if out_path.exists() else {}
    results: dict[str, dict] = {}
    failures: dict[str, dict] = {}
    for name in chosen:
        try:
            got, failure = ENTRIES[name](root, path), None
        except Exception as exc:       # noqa: BLE001 - an entry's failure is its result; the others still run
            got, failure = None, _failure(exc)
            failures[name] = failure
        else:
            results.update(got)
        _record(merged, name, got, failure)
        if not merged[FAILED_KEY]:
            del merged[FAILED_KEY]
        out_path.parent.mkdir(parents=True, exist_ok=True)
        out_path.write_text(json.dumps(merged, indent=2, sort_keys=True) + "\n")
        if report is not None:
            report(name, got, failure)
    return out_path, results, failures


def _print_outcome(name: str, results: dict | None, failure: dict | None) -> None:
    if failure is not None:
        print(f"bench: entry {name} FAILED: {failure['error']}", file=sys.stderr, flush=True)
        return
    for key, result in results.items():
        print(f"{key}: {result['value']} ({result['unit']})", flush=True)


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m rw_studies.bench [--only NAME ...] [--config PATH]``; exit 1 if an entry failed."""
    parser = argparse.ArgumentParser(prog="rw_studies.bench", description=__doc__.splitlines()[0])
    parser.add_argument("--only", nargs="+", default=None,
                        help=f"entries to run, or prefixes of entries NAME_* (of {sorted(ENTRIES)}; "
                             "default: all)")
    parser.add_argument("--config", default=DEFAULT_PATH, help=f"bench settings (default: {DEFAULT_PATH})")
    args = parser.parse_args(argv)
    try:
        out_path, _, failures = run(args.only, args.config, report=_print_outcome)
    except ConfigError as exc:
        print(f"bench: {' '.join(str(exc).split())}", file=sys.stderr)
        return 2
    print(f"wrote {out_path}", file=sys.stderr)
    if failures:
        print(f"bench: {len(failures)} entr{'y' if len(failures) == 1 else 'ies'} failed: "
              f"{', '.join(failures)} (errors in {out_path} under {FAILED_KEY}); the others were written",
              file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
