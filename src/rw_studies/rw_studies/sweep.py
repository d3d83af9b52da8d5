r"""Parameter sweeps of the closed-loop manoeuvre: ``python -m rw_studies.sweep SWEEP.yaml``.

A sweep file names a study of rw_studies/config/studies.yaml (plant, vehicle, controller, scenario,
duration, steps), the controller modes, and the parameters to perturb, each by a path into
one of the study's files:

    vehicle:<dotted key>          a key of the vehicle file, e.g. vehicle:bodies.main_body.mass_kg
    vehicle:com_height_m          the CoM height of the six bodies, moved through the main body
    tyre:<front|rear|both>:<key>  a key of the tyre file(s), e.g. tyre:both:lateral.pKy1
    controller:<dotted key>       e.g. controller:moving_reference.tau_s
    scenario:<key>                a key of the scenario's entry, e.g. scenario:ramp_s

(``key[i]`` picks a vector element). The reaction-wheel rotor follows the six bodies' CoM as
the vehicle's perturbations move it, so it stays where the vehicle file put it relative to the
CoM (the file's validation and the paper want it there). Each parameter has a range [lo, hi], applied to its
nominal value as a ``scale`` (times) or an ``offset`` (plus). ``sampling: grid`` runs the full
factorial of ``points`` evenly spaced values per range; ``monte_carlo`` draws ``samples``
uniform points from ``seed``. Every sample runs under every mode, each run in process (rw_studies.closed_loop
on the compiled plant), in parallel: local worker processes by default, or a Dask cluster
given its scheduler address (``--scheduler tcp://host:8786``; the workers need this workspace
installed and sourced). One CSV row per run (inputs, metrics, stable, capsized, saturated)
is appended as each run finishes, so an interrupted sweep resumes where it stopped.

    scripts/isolated.sh python -m rw_studies.sweep package://rw_studies/config/robustness.yaml --workers 2
    scripts/isolated.sh python -m rw_studies.sweep my_sweep.yaml --scheduler tcp://127.0.0.1:8786
"""

from __future__ import annotations

import argparse
import concurrent.futures
import csv
import hashlib
import itertools
import json
import math
import os
import pathlib
import re
import sys
import tempfile
import time
from collections.abc import Callable, Iterable
from dataclasses import dataclass

import numpy as np
import yaml

from rw_common.config import ConfigError, load_yaml, read_extending, resolve_path, writable_dir

KINDS = ("vehicle", "tyre", "controller", "scenario")
SAMPLINGS = ("grid", "monte_carlo")
SIDES = ("front", "rear", "both")
METRICS = ("peak_power_W", "peak_torque_Nm", "final_wheel_speed_rad_s", "final_roll_rad", "peak_roll_rad",
           "peak_yaw_rate_rad_s", "front_load_change_N", "rear_load_change_N")
FLAGS = ("stable", "capsized", "saturated")
SCHEDULER_TIMEOUT_S = 10.0           # longest wait for a Dask scheduler to answer, s
_INDEX = re.compile(r"^(.*)\[(\d+)\]$")


# ----------------------------------------------------------------------------- the sweep file

@dataclass(frozen=True)
class Parameter:
    """One perturbed quantity: its path, how it is applied (scale or offset) and its range."""

    path: str
    how: str                       # "scale" | "offset"
    lo: float
    hi: float

    @property
    def column(self) -> str:
        """The CSV column of its applied factor or offset."""
        return f"{self.path} ({self.how})"


@dataclass(frozen=True)
class Sweep:
    """A validated sweep file."""

    path: str
    study: str
    modes: tuple[str, ...]
    sampling: str
    count: int                     # points per range (grid) or samples (Monte Carlo)
    seed: int
    capsize_roll_rad: float
    duration_s: float              # 0: the study's
    actuator_profile: str          # "": the controller file's
    output_dir: str
    parameters: tuple[Parameter, ...]
    definition_hash: str           # of what sets the runs and their results (not comments, not output_dir)

    @staticmethod
    def load(path: str | os.PathLike) -> Sweep:
        """Read and validate a sweep file (ConfigError naming the key, value and allowed range)."""
        from rw_controller_node.controller import MODES
        from rw_studies.settings import StudySettings

        file = resolve_path(path)
        root = load_yaml(file)
        study = root.text("study")
        StudySettings.load(study)          # refuses an unknown study, naming the studies
        modes = tuple(root.words("modes", MODES, non_empty=True))
        sampling = root.choice("sampling", SAMPLINGS)
        count = root.integer("samples" if sampling == "monte_carlo" else "points", 1, 100000)
        seed = root.integer("seed", 0, 2**32 - 1, default=0)
        capsize = root.number("capsize_roll_rad", 0.1, math.pi / 2)
        duration = root.number("duration_s", 0.0, 3600.0, default=0.0)
        profile = root.text("actuator_profile", default="")
        out = root.text("output_dir")
        params = root.section("parameters")
        for key in params.keys():
            _check_path(key, str(file))
        parameters = tuple(_parameter(params.section(key), key) for key in params.keys())
        params.finish()
        root.finish()
        if not parameters:
            raise ConfigError(f"{file}: parameters is empty; allowed: at least one parameter")
        definition = (study, modes, sampling, count, seed, capsize, duration, profile, parameters)
        sweep = Sweep(str(file), study, modes, sampling, count, seed, capsize, duration, profile, out,
                      parameters, hashlib.sha256(repr(definition).encode()).hexdigest()[:16])
        perturbed_files(sweep, sweep.runs()[0])      # every path names an existing key
        if profile:
            from rw_controller_node.controller import ControllerConfig
            try:
                ControllerConfig.from_config(StudySettings.load(study).controller_config,
                                             actuator_profile=profile)
            except ValueError as exc:
                raise ConfigError(f"{file}: actuator_profile = {profile!r}: {exc}") from None
        return sweep

    def samples(self) -> list[tuple[float, ...]]:
        """Every sample's applied values (one per parameter), in run order; drawn from ``seed``."""
        if self.sampling == "grid":
            axes = [np.linspace(p.lo, p.hi, self.count).tolist() for p in self.parameters]
            return [tuple(s) for s in itertools.product(*axes)]
        draws = np.random.default_rng(self.seed).uniform(0.0, 1.0, size=(self.count, len(self.parameters)))
        return [tuple(float(p.lo + u * (p.hi - p.lo)) for p, u in zip(self.parameters, row)) for row in draws]

    def runs(self) -> list[dict]:
        """Every run: id, mode, sample index and the applied values (the rows' inputs)."""
        out = []
        for index, values in enumerate(self.samples()):
            for mode in self.modes:
                out.append({"run": len(out), "sample": index, "mode": mode,
                            **{p.column: v for p, v in zip(self.parameters, values)}})
        return out


def _parameter(sec, key: str) -> Parameter:
    hows = [h for h in ("scale", "offset") if sec.has(h)]
    if len(hows) != 1:
        raise ConfigError(f"{sec.source}: parameters.{key} has {hows or 'neither'} of scale, offset; "
                          f"allowed: exactly one, a range [lo, hi]")
    how = hows[0]
    lo, hi = sec.vector(how, 2)
    if not lo <= hi or (how == "scale" and lo <= 0.0):
        raise ConfigError(f"{sec.source}: parameters.{key}.{how} = [{lo}, {hi}]; allowed: lo <= hi"
                          f"{' and lo > 0' if how == 'scale' else ''}")
    sec.finish()
    return Parameter(key, how, lo, hi)


def _check_path(key: str, where: str) -> None:
    parts = key.split(":")
    ok = (parts[0] in KINDS and len(parts) == (3 if parts[0] == "tyre" else 2)
          and (parts[0] != "tyre" or parts[1] in SIDES) and parts[-1])
    if not ok:
        raise ConfigError(f"{where}: parameter {key!r} is not vehicle:<key>, vehicle:com_height_m, "
                          f"tyre:<front|rear|both>:<key>, controller:<key> or scenario:<key>")


# ----------------------------------------------------------------------------- one run

def _get_set(data: dict, dotted: str, change: Callable[[float], float], where: str) -> None:
    """Apply ``change`` to the number at ``dotted`` (a.b.c or a.b.c[i]) of a parsed YAML mapping."""
    match = _INDEX.match(dotted)
    keys, index = (match.group(1), int(match.group(2))) if match else (dotted, None)
    node = data
    *head, last = keys.split(".")
    for key in head:
        if not isinstance(node, dict) or key not in node:
            raise ConfigError(f"{where}: no key {keys!r} (missing {key!r})")
        node = node[key]
    if not isinstance(node, dict) or last not in node:
        raise ConfigError(f"{where}: no key {keys!r}")
    if index is None:
        node[last] = change(_number(node[last], dotted, where))
        return
    vector = node[last]
    if not isinstance(vector, list) or index >= len(vector):
        size = f"a list of {len(vector)}" if isinstance(vector, list) else f"a {type(vector).__name__}"
        raise ConfigError(f"{where}: {dotted!r} indexes {size}; allowed: an index below its length")
    vector[index] = change(_number(vector[index], dotted, where))


def _number(value, dotted: str, where: str) -> float:
    """``value`` as a float, or a ConfigError saying what is at ``dotted`` instead."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ConfigError(f"{where}: {dotted!r} is {type(value).__name__} {value!r:.60}, not a number; "
                          "allowed: a path to a number (key[i] for a vector element)")
    return float(value)


def _apply(how: str, value: float) -> Callable[[float], float]:
    if how == "scale":
        return lambda nominal: nominal * value
    return lambda nominal: nominal + value


def _write(folder: pathlib.Path, name: str, data: dict) -> pathlib.Path:
    path = folder / name
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


def _six_body_com(bodies: dict) -> tuple[float, np.ndarray]:
    """Mass (kg) and CoM (m, vehicle frame) of every body but the rotor."""
    six = [b for name, b in bodies.items() if name != "reaction_wheel"]
    mass = sum(float(b["mass_kg"]) for b in six)
    return mass, sum(float(b["mass_kg"]) * np.asarray(b["com_m"], float) for b in six) / mass


def _com_height(vehicle: dict, change: Callable[[float], float]) -> None:
    """Move the six bodies' CoM height to change(height) by shifting the main body vertically."""
    bodies = vehicle["bodies"]
    mass, com = _six_body_com(bodies)
    main = bodies["main_body"]
    main["com_m"][2] = float(main["com_m"][2]) + (change(float(com[2])) - float(com[2])) * mass / float(
        main["mass_kg"])


def _rotor_follows(vehicle: dict, com_before: np.ndarray) -> None:
    """Move the reaction-wheel rotor by the six bodies' CoM change since ``com_before`` (m)."""
    rotor = vehicle["bodies"]["reaction_wheel"]
    shift = _six_body_com(vehicle["bodies"])[1] - com_before
    rotor["com_m"] = [float(c + d) for c, d in zip(rotor["com_m"], shift)]


def perturbed_files(sweep: Sweep, run: dict) -> dict:
    """The study's files as parsed mappings with the run's perturbations applied (nothing written)."""
    from rw_rider_node.scenarios import DEFAULT_PATH as SCENARIOS
    from rw_sim_node.motorcycle import PlantOptions
    from rw_studies.settings import StudySettings

    settings = StudySettings.load(sweep.study)
    options = PlantOptions.from_config(settings.plant_config)
    vehicle_file = resolve_path(settings.vehicle_config or options.vehicle_path)
    vehicle, _ = read_extending(vehicle_file)
    tyres = {side: read_extending(resolve_path(vehicle["tyres"][f"{side}_path"]))[0] for side in SIDES[:2]}
    controller, _ = read_extending(resolve_path(settings.controller_config))
    scenarios, _ = read_extending(resolve_path(SCENARIOS))
    com_before = _six_body_com(vehicle["bodies"])[1]
    for p in sweep.parameters:
        kind, *rest = p.path.split(":")
        change = _apply(p.how, run[p.column])
        if kind == "vehicle" and rest[0] == "com_height_m":
            _com_height(vehicle, change)
        elif kind == "vehicle":
            _get_set(vehicle, rest[0], change, f"{vehicle_file} ({p.path})")
        elif kind == "tyre":
            for side in (("front", "rear") if rest[0] == "both" else (rest[0],)):
                _get_set(tyres[side], rest[1], change, f"{side} tyre ({p.path})")
        elif kind == "controller":
            _get_set(controller, rest[0], change, f"{settings.controller_config} ({p.path})")
        else:
            _get_set(scenarios["scenarios"][settings.scenario], rest[0], change, f"scenario ({p.path})")
    _rotor_follows(vehicle, com_before)
    return {"settings": settings, "options": options, "vehicle": vehicle, "tyres": tyres,
            "controller": controller, "scenarios": scenarios}


def build_run(sweep: Sweep, run: dict, folder: pathlib.Path):
    """(plant, controller, rider, settings) of one run, its perturbed files written into ``folder``."""
    from rw_controller_node.compiled_controller import roll_controller
    from rw_controller_node.controller import ControllerConfig
    from rw_rider_node.scenarios import load_scenario
    from rw_sim_node.motorcycle import MotorcyclePlant
    from rw_sim_node.tyre import load_tyre
    from rw_description.vehicle_params import load_vehicle

    files = perturbed_files(sweep, run)
    settings = files["settings"]
    params = load_vehicle(_write(folder, "vehicle.yaml", files["vehicle"]))
    tyres = tuple(load_tyre(_write(folder, f"{side}.yaml", files["tyres"][side])) for side in SIDES[:2])
    plant = MotorcyclePlant(params, files["options"], tyres)
    control = roll_controller(ControllerConfig.from_config(
        _write(folder, "controller.yaml", files["controller"]), mode=run["mode"],
        actuator_profile=sweep.actuator_profile or None), settings.controller_backend)
    rider = load_scenario(settings.scenario, _write(folder, "scenarios.yaml", files["scenarios"]))
    plant.reset(speed_m_s=rider.speed_m_s)
    return plant, control, rider, settings


def run_one(sweep: Sweep, run: dict) -> dict:
    """One perturbed manoeuvre: the run's inputs, its metrics, stable/capsized/saturated (or error)."""
    from rw_common import metrics
    from rw_studies.closed_loop import run_closed_loop

    row = dict(run)
    try:
        with tempfile.TemporaryDirectory(prefix="rw_sweep_") as tmp:
            plant, controller, rider, settings = build_run(sweep, run, pathlib.Path(tmp))
            with np.errstate(all="ignore"):
                rec = run_closed_loop(plant, controller, rider, sweep.duration_s or settings.duration_s,
                                      settings.physics_dt_s, settings.control_dt_s)
        values = metrics.manoeuvre_metrics(rec, run["mode"])
        finite = all(np.all(np.isfinite(v)) for v in rec.values())
        peak_roll = values["peak_roll_rad"]
        capsized = not finite or peak_roll is None or peak_roll >= sweep.capsize_roll_rad
        limits = controller.config.actuator
        saturated = bool((values["peak_torque_Nm"] or 0.0) >= limits.torque_n_m * (1.0 - 1e-9)
                         or (values["peak_power_W"] or 0.0) >= limits.power_w * (1.0 - 1e-9))
        row.update({key: values[key] for key in METRICS})
        row.update(stable=not capsized, capsized=bool(capsized), saturated=saturated, error="")
    except (ConfigError, ValueError, ArithmeticError) as exc:
        row.update({key: None for key in METRICS})
        row.update(stable=False, capsized=False, saturated=False, error=f"{type(exc).__name__}: {exc}")
    return row


# ----------------------------------------------------------------------------- the table

def columns(sweep: Sweep) -> list[str]:
    """CSV header: run, sample, mode, the parameters, the metrics, the flags, error."""
    return ["run", "sample", "mode", *(p.column for p in sweep.parameters), *METRICS, *FLAGS, "error"]


def read_rows(path: pathlib.Path) -> list[dict]:
    """The rows of a sweep table (values as text)."""
    if not path.exists():
        return []
    with path.open(newline="") as f:
        return list(csv.DictReader(f))


def _format(value) -> str:
    if value is None:
        return ""
    if isinstance(value, float):
        return repr(value)
    return str(value)


class Table:
    """The sweep's CSV, appended row by row (flushed), with the sweep's identity beside it."""

    def __init__(self, sweep: Sweep, out_dir: pathlib.Path, restart: bool) -> None:
        """Open ``out_dir``/runs.csv; resume its rows when they come from the same sweep definition.

        A table of another definition (or any, with ``restart``) is kept, renamed, never deleted.
        """
        self.path = out_dir / "runs.csv"
        self.meta = out_dir / "sweep.json"
        out_dir.mkdir(parents=True, exist_ok=True)
        identity = {"sweep": sweep.path, "hash": sweep.definition_hash, "columns": columns(sweep)}
        same = self.meta.exists() and json.loads(self.meta.read_text()).get("hash") == sweep.definition_hash
        if self.path.exists() and (restart or not same):
            kept = out_dir / f"runs.{time.strftime('%Y%m%dT%H%M%S')}.csv"
            self.path.rename(kept)
            why = "--restart" if restart else "the sweep's definition changed"
            print(f"sweep: {why}: the previous table is kept as {kept}", file=sys.stderr)
        self.meta.write_text(json.dumps(identity, indent=2) + "\n")
        self.done = {int(r["run"]) for r in read_rows(self.path)}
        new = not self.path.exists()
        self._file = self.path.open("a", newline="")
        self._writer = csv.DictWriter(self._file, fieldnames=columns(sweep))
        if new:
            self._writer.writeheader()
            self._file.flush()

    def add(self, row: dict) -> None:
        """Append one run's row and flush it to disk."""
        self._writer.writerow({k: _format(v) for k, v in row.items()})
        self._file.flush()

    def close(self) -> None:
        """Close the file."""
        self._file.close()


# ----------------------------------------------------------------------------- running

class Progress:
    """A one-line progress bar on stderr: runs done, capsized, saturated, errors, rate, ETA."""

    def __init__(self, total: int, done: int, stream=sys.stderr) -> None:
        """``done`` of ``total`` runs already in the table."""
        self.total, self.done, self.start_done = total, done, done
        self.capsized = self.saturated = self.errors = 0
        self.start = time.monotonic()
        self.stream = stream

    def add(self, row: dict) -> None:
        """Count one finished run and redraw."""
        self.done += 1
        self.capsized += bool(row["capsized"])
        self.saturated += bool(row["saturated"])
        self.errors += bool(row["error"])
        elapsed = time.monotonic() - self.start
        rate = (self.done - self.start_done) / elapsed if elapsed > 0 else 0.0
        eta = (self.total - self.done) / rate if rate > 0 else math.inf
        width = 30
        filled = int(width * self.done / max(self.total, 1))
        end = "\n" if self.done >= self.total else "\r"
        self.stream.write(f"\rsweep [{'#' * filled}{'.' * (width - filled)}] {self.done}/{self.total} runs, "
                          f"{self.capsized} capsized, {self.saturated} saturated, {self.errors} errors, "
                          f"{rate:.2f} runs/s, ETA {eta:.0f} s{end}")
        self.stream.flush()


def _pool(workers: int):
    import multiprocessing
    return concurrent.futures.ProcessPoolExecutor(max_workers=workers,
                                                  mp_context=multiprocessing.get_context("spawn"))


def connect(scheduler: str):
    """A Dask Client of the scheduler at ``scheduler``; ConfigError naming it when it cannot be reached."""
    from distributed import Client
    try:
        return Client(scheduler, timeout=SCHEDULER_TIMEOUT_S)
    except (OSError, ValueError, TimeoutError) as exc:
        raise ConfigError(f"--scheduler {scheduler!r}: {' '.join(str(exc).split())}; allowed: the address "
                          "of a running Dask scheduler, e.g. tcp://10.0.0.5:8786") from None


def execute(sweep: Sweep, pending: list[dict], workers: int, scheduler: str | None,
            on_row: Callable[[dict], None]) -> None:
    """Run ``pending`` on local worker processes or, with ``scheduler``, on that Dask cluster.

    Rows arrive in completion order; ``on_row`` stores each as it comes.
    """
    if scheduler:
        from distributed import as_completed
        with connect(scheduler) as client:
            futures = [client.submit(run_one, sweep, run, pure=False) for run in pending]
            for future in as_completed(futures):
                on_row(future.result())
        return
    with _pool(workers) as pool:
        futures = [pool.submit(run_one, sweep, run) for run in pending]
        for future in concurrent.futures.as_completed(futures):
            on_row(future.result())


def run_sweep(sweep: Sweep, out_dir: pathlib.Path, workers: int = 0, scheduler: str | None = None,
              restart: bool = False, limit: int | None = None, progress: bool = True) -> list[dict]:
    """Run every run of ``sweep`` not yet in out_dir/runs.csv; returns all rows, sorted by run."""
    runs = sweep.runs()[:limit]
    if scheduler:
        connect(scheduler).close()          # reachable, before the table is touched
    table = Table(sweep, out_dir, restart)
    pending = [r for r in runs if r["run"] not in table.done]
    bar = Progress(len(runs), len(runs) - len(pending)) if progress else None

    def store(row: dict) -> None:
        table.add(row)
        if bar is not None:
            bar.add(row)
    try:
        if pending:
            execute(sweep, pending, workers or os.cpu_count() or 1, scheduler, store)
    finally:
        table.close()
    wanted = {r["run"] for r in runs}
    return sorted((r for r in read_rows(table.path) if int(r["run"]) in wanted), key=lambda r: int(r["run"]))


def summary(rows: Iterable[dict]) -> dict:
    """Per mode: runs, stable, capsized, saturated, errors, worst peak power and torque of the stable runs.

    A capsized run's wheel power means nothing (the machine lies on the road), so it is left out.
    """
    out: dict[str, dict] = {}
    for row in rows:
        entry = out.setdefault(row["mode"], {"runs": 0, "stable": 0, "capsized": 0, "saturated": 0,
                                             "errors": 0, "max_peak_power_W": 0.0, "max_peak_torque_Nm": 0.0})
        entry["runs"] += 1
        for flag in ("stable", "capsized", "saturated"):
            entry[flag] += row[flag] == "True"
        entry["errors"] += bool(row["error"])
        if row["peak_power_W"] and row["stable"] == "True":
            entry["max_peak_power_W"] = max(entry["max_peak_power_W"], float(row["peak_power_W"]))
            entry["max_peak_torque_Nm"] = max(entry["max_peak_torque_Nm"], float(row["peak_torque_Nm"]))
    return out


# ----------------------------------------------------------------------------- command line

def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="python -m rw_studies.sweep", description=__doc__.split("\n\n")[0],
                                     epilog=__doc__.split("\n\n", 1)[1],
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("sweep", help="sweep file (a path or package://rw_studies/config/robustness.yaml)")
    parser.add_argument("--out", type=pathlib.Path, default=None,
                        help="output folder (default: the file's output_dir)")
    parser.add_argument("--workers", type=int, default=0,
                        help="local worker processes (default: one per CPU)")
    parser.add_argument("--scheduler", default=None, help="Dask scheduler address, e.g. tcp://10.0.0.5:8786")
    parser.add_argument("--restart", action="store_true",
                        help="start a new table (the previous one is kept as runs.<time>.csv)")
    parser.add_argument("--limit", type=int, default=None,
                        help="run only the first N >= 1 runs (a quick look)")
    parser.add_argument("--no-plots", action="store_true", help="write the table only")
    return parser


def main(argv: list[str] | None = None) -> int:
    """Entry point: run the sweep, write runs.csv, summary.json and the plots; exit 2 on a bad file."""
    args = _parser().parse_args(argv)
    try:
        sweep = Sweep.load(args.sweep)
    except (ConfigError, FileNotFoundError) as exc:
        print(f"sweep: {exc}", file=sys.stderr)
        return 2
    if args.workers < 0:
        print(f"sweep: --workers {args.workers}; allowed: 0 (one per CPU) or more", file=sys.stderr)
        return 2
    if args.limit is not None and args.limit < 1:
        print(f"sweep: --limit {args.limit}; allowed: 1 or more", file=sys.stderr)
        return 2
    try:
        out = writable_dir(args.out or resolve_path(sweep.output_dir), "--out")
        rows = run_sweep(sweep, out, args.workers, args.scheduler, args.restart, args.limit)
    except ConfigError as exc:
        print(f"sweep: {exc}", file=sys.stderr)
        return 2
    result = summary(rows)
    (out / "summary.json").write_text(json.dumps(result, indent=2) + "\n")
    if not args.no_plots:
        from rw_studies.sweep_plots import plot_sweep
        plot_sweep(sweep, rows, out)
    print(f"sweep: {len(rows)} runs in {out / 'runs.csv'}: {json.dumps(result)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

