"""Timing robustness: the largest injected command delay at which the manoeuvre still holds.

Sweeps the one-way delay added to the command datagrams of the HIL link
(package://rw_studies/config/hil_delay_study.yaml: the paper's ramp-steer manoeuvre on the motorcycle;
package://rw_studies/config/hil_delay_study_pendulum.yaml: the pendulum disturbance study of section 2.2),
running the controller node unchanged against the bridge and the emulated device
(rw_studies.hil_run), then bisects between the largest delay that
passed and the smallest that failed. A run passes when the plant ran its whole duration,
|roll| stayed below ``capsize_roll_rad`` and the device never had to stop safely (a command
beyond its torque limits). For each delay it reports how the metrics degrade:
peak |roll|, final roll (for the pendulum against the steady state tan(x1) = -a/g under the
lateral acceleration a, paper section 2.2), peak torque and power.

    scripts/isolated.sh python -m rw_studies.delay_study [--out results/hil]
"""

from __future__ import annotations

import argparse
import json
import math
import os
import pathlib
import sys
from dataclasses import dataclass, replace

from rw_common.config import ConfigError, load_with_overrides, resolve_path, writable_dir
from rw_studies.hil_run import HilRun, run_hil

DEFAULT_CONFIG = "package://rw_studies/config/hil_delay_study.yaml"
MS_PER_S = 1000.0


@dataclass(frozen=True)
class DelayStudy:
    """Parameters of package://rw_studies/config/hil_delay_study.yaml."""

    base: HilRun
    capsize_roll_rad: float
    delays_ms: tuple[float, ...]        # coarse sweep: 0, then first_delay_ms doubling coarse_steps times
    refine_steps: int
    jitter_fraction: float

    @staticmethod
    def from_config(path: str = DEFAULT_CONFIG, overrides: tuple[str, ...] = ()) -> DelayStudy:
        """Read and validate the study file."""
        sec = load_with_overrides(path, overrides)
        base = HilRun(plant=sec.choice("plant", ["pendulum", "motorcycle"]),
                      plant_config=sec.text("plant_config"),
                      duration_s=sec.number("duration_s", 0.0, 600.0, open_lo=True),
                      controller_config=sec.text("controller_config"),
                      controller_mode=sec.text("controller_mode"),
                      actuator_profile=sec.text("actuator_profile"),
                      scenario=sec.text("scenario"),
                      device_overrides=(f"physics_rate_hz={sec.number('device_physics_rate_hz', 1.0, 1e5)}",),
                      drop_fraction=sec.number("drop_fraction", 0.0, 1.0),
                      seed=sec.integer("seed", 0, 2 ** 31 - 1),
                      timeout_s=sec.number("run_timeout_s", 1.0, 3600.0))
        first = sec.number("first_delay_ms", 0.0, 10000.0, open_lo=True)
        coarse = sec.integer("coarse_steps", 1, 20)
        capsize = sec.number("capsize_roll_rad", 0.0, math.pi, open_lo=True)
        study = DelayStudy(base=base, capsize_roll_rad=capsize,
                           delays_ms=(0.0, *(first * 2.0 ** k for k in range(coarse))),
                           refine_steps=sec.integer("refine_steps", 0, 20),
                           jitter_fraction=sec.number("jitter_fraction", 0.0, 10.0))
        sec.finish()
        return study


def expected_final_roll_rad(plant_config: str) -> float | None:
    """Steady roll under the configured final lateral acceleration, atan(-a/g) (pendulum only)."""
    from rw_sim_node.pendulum import PendulumSetup
    try:
        setup = PendulumSetup.from_config(plant_config)
    except ConfigError:
        return None
    a = setup.disturbance(1.0e9)
    return math.atan2(-a, setup.model.gravity_m_s2)


def judge(result: dict, study: DelayStudy, delay_ms: float, expected_roll: float | None) -> dict:
    """Pass/fail and the metrics of one run.

    A run fails when it capsizes, stops early, or the bridge or the device had to stop safely (a
    command beyond the torque limits: zero torque instead, the controller has lost the bike; a
    bike held upright by its own stability after that has not survived the manoeuvre).
    """
    dev = result["device"] or {}
    completed = dev.get("plant_time_s", 0.0) >= study.base.duration_s - 1e-6
    max_roll = dev.get("max_abs_roll_rad", math.inf)
    bridge = result["bridge"] or {}
    safe_stops = (dev.get("gate") or {}).get("refused_implausible", 0) + bridge.get("refused_implausible", 0)
    capsized = not completed or max_roll > study.capsize_roll_rad
    row = {"delay_ms": delay_ms, "completed": completed, "max_abs_roll_rad": max_roll,
           "error": not dev.get("armed", False),      # the graph never ran (a node failed to start)
           "capsized": capsized, "safe_stops": safe_stops, "failed": capsized or safe_stops > 0,
           "final_roll_rad": dev.get("final_roll_rad"), "max_abs_torque_n_m": dev.get("max_abs_torque_n_m"),
           "max_abs_power_w": dev.get("max_abs_power_w"), "final_wheel_speed_rad_s":
           dev.get("final_wheel_speed_rad_s"), "device_overruns": dev.get("overruns"),
           "commands_accepted": dev.get("commands_accepted"),
           "bridge_link_dropped": bridge.get("link_dropped_injected"),
           "controller_latency_p99_ms": bridge.get("controller_latency_p99_ms")}
    if expected_roll is not None and row["final_roll_rad"] is not None:
        row["final_roll_error_rad"] = row["final_roll_rad"] - expected_roll
    return row


def hil_trial(study: DelayStudy, out_dir: pathlib.Path, expected: float | None):
    """A trial runner: one closed-loop HIL run at a delay (ms) -> its judged row."""
    def trial(delay_ms: float) -> dict:
        cfg = replace(study.base, delay_s=delay_ms / MS_PER_S,
                      jitter_s=study.jitter_fraction * delay_ms / MS_PER_S)
        run_dir = out_dir / f"delay_{delay_ms:08.3f}ms"
        row = judge(run_hil(cfg, run_dir), study, delay_ms, expected)
        if row["error"]:
            raise RuntimeError(f"delay {delay_ms} ms: the device was never armed, the graph did not "
                               f"run (logs in {run_dir})")
        return row
    return trial


def inprocess_trial(study: DelayStudy, expected: float | None):
    """A trial runner without ROS or host timing: rw_studies.closed_loop with a DelayedPlant.

    Same plant, controller mode, actuator profile, rider scenario, device torque limits and
    rates as the HIL run; the command delay is exact in plant time (no jitter, no drops).
    """
    from rw_controller_node.controller import RollController
    from rw_common.command_guard import TorqueLimits
    from rw_studies.delay_line import DelayedPlant
    from rw_rider_node.scenarios import load_scenario
    from rw_sim_node import device_emulator
    from rw_sim_node.plants import make_plant
    from rw_studies.closed_loop import run_closed_loop
    device = load_with_overrides(device_emulator.DEFAULT_CONFIG, study.base.device_overrides)
    control_dt = 1.0 / device.number("sensor_rate_hz", 1.0, 10000.0)
    physics_dt = 1.0 / device.number("physics_rate_hz", 1.0, 100000.0)
    limits = TorqueLimits.from_config(device.section("torque_limits"))

    def trial(delay_ms: float) -> dict:
        base = study.base
        plant = DelayedPlant(make_plant(base.plant, base.plant_config), delay_ms / MS_PER_S, limits)
        controller = RollController.from_config(base.controller_config, mode=base.controller_mode,
                                                actuator_profile=base.actuator_profile)
        rider = load_scenario(base.scenario)
        try:
            rec = run_closed_loop(plant, controller, rider, base.duration_s, physics_dt, control_dt)
        except (ArithmeticError, ValueError) as exc:     # the plant's numbers ran away: capsized
            row = judge({"device": {"armed": True}, "bridge": None}, study, delay_ms, expected)
            return dict(row, diverged=f"{type(exc).__name__}: {exc} at t = {plant.time_s:.3f} s")
        roll, torque = rec["roll_rad"], rec["reaction_wheel_torque_n_m"]
        finite = bool(all(math.isfinite(v) for v in roll))
        device_like = {"plant_time_s": plant.time_s if finite else 0.0, "armed": True,
                       "max_abs_roll_rad": float(max(abs(roll))) if finite else math.inf,
                       "final_roll_rad": float(roll[-1]), "max_abs_torque_n_m": float(max(abs(torque))),
                       "max_abs_power_w": float(max(abs(rec["reaction_wheel_power_w"]))),
                       "final_wheel_speed_rad_s": float(rec["reaction_wheel_speed_rad_s"][-1]),
                       "gate": {"refused_implausible": plant.safe_stops}}
        return judge({"device": device_like, "bridge": None}, study, delay_ms, expected)
    return trial


def sweep(study: DelayStudy, trial, progress=print) -> dict:
    """Coarse sweep, then bisection, with ``trial(delay_ms) -> row``; rows and max_tolerated_delay_ms."""
    expected = expected_for(study)
    rows: list[dict] = []

    def passes(delay_ms: float) -> bool:
        row = trial(delay_ms)
        rows.append(row)
        verdict = ("CAPSIZE" if row["capsized"] else
                   f"SAFE STOP ({row['safe_stops']})" if row["failed"] else "ok")
        progress(f"delay {delay_ms:7.2f} ms: {verdict}, max |roll| {row['max_abs_roll_rad']:.3f} rad, "
                 f"max |torque| {row['max_abs_torque_n_m']:.0f} N m")
        return not row["failed"]

    good, bad = None, None
    for d in study.delays_ms:
        if passes(d):
            good = d
        else:
            bad = d
            break
    if good is not None and bad is not None:
        for _ in range(study.refine_steps):
            mid = 0.5 * (good + bad)
            if passes(mid):
                good = mid
            else:
                bad = mid
    rows.sort(key=lambda r: r["delay_ms"])
    return {"max_tolerated_delay_ms": good, "smallest_failing_delay_ms": bad,
            "expected_final_roll_rad": expected, "capsize_roll_rad": study.capsize_roll_rad,
            "jitter_fraction": study.jitter_fraction, "drop_fraction": study.base.drop_fraction,
            "plant": study.base.plant, "duration_s": study.base.duration_s, "runs": rows}


def expected_for(study: DelayStudy) -> float | None:
    """The pendulum's closed-form final roll, None for the motorcycle."""
    return expected_final_roll_rad(study.base.plant_config) if study.base.plant == "pendulum" else None


def bench_entry(study_config: str, pendulum_config: str, out_dir: str | pathlib.Path) -> dict[str, dict]:
    """The ``make bench`` result: max_tolerated_delay_ms of ``study_config`` over the HIL link.

    Beside it: the same manoeuvre's in-process margin (no host timing), the pendulum study's
    HIL and in-process margins, the zero-delay baseline's device overruns and controller
    latency (how loaded the host was) and the load average. Rows go to ``out_dir``.
    """
    out = resolve_path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    summary = {}
    for name, path in (("manoeuvre", study_config), ("pendulum", pendulum_config)):
        study = DelayStudy.from_config(path)
        expected = expected_for(study)
        hil = sweep(study, hil_trial(study, out / f"runs_{name}", expected))
        local = sweep(study, inprocess_trial(study, expected))
        (out / f"delay_study_{name}.json").write_text(json.dumps({"hil": hil, "inprocess": local}, indent=1))
        baseline = next((r for r in hil["runs"] if r["delay_ms"] == 0.0), {})
        summary[name] = {"config": path, "hil_max_ms": hil["max_tolerated_delay_ms"],
                         "hil_baseline_ok": bool(baseline) and not baseline["failed"],
                         "hil_first_fail_ms": hil["smallest_failing_delay_ms"],
                         "inprocess_max_ms": local["max_tolerated_delay_ms"],
                         "inprocess_first_fail_ms": local["smallest_failing_delay_ms"],
                         "baseline_device_overruns": baseline.get("device_overruns"),
                         "baseline_controller_latency_p99_ms": baseline.get("controller_latency_p99_ms")}
    return {"max_tolerated_delay_ms": {
        "value": summary["manoeuvre"]["hil_max_ms"],
        "unit": "ms of one-way command delay added on the HIL link, manoeuvre without capsize or safe stop",
        "manoeuvre": summary["manoeuvre"], "pendulum": summary["pendulum"],
        "details": str(out), "load_average_1min": os.getloadavg()[0],
        "note": "null when even the zero-delay HIL run failed: the loop's own latency on this host "
                "(see baseline latency) exceeded the margin; inprocess_max_ms is the dynamics' own margin"}}


def main(argv: list[str] | None = None) -> int:
    """Run the sweep and write <out>/delay_study.json."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--config", default=DEFAULT_CONFIG, help=f"study file (default: {DEFAULT_CONFIG})")
    parser.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                        help="override one key of the study file (dotted), repeatable")
    parser.add_argument("--out", default="results/hil",
                        help="folder of the result JSON and the runs (default: results/hil)")
    parser.add_argument("--inprocess", action="store_true",
                        help="no ROS: the in-process closed loop with an exact delay line (DelayedPlant)")
    args = parser.parse_args(argv)
    try:
        study = DelayStudy.from_config(args.config, tuple(args.set))
        out = writable_dir(resolve_path(args.out), "--out")
    except ConfigError as exc:
        print(f"delay_study: {exc}", file=sys.stderr)
        return 2
    try:
        trial = (inprocess_trial(study, expected_for(study)) if args.inprocess
                 else hil_trial(study, out / "runs", expected_for(study)))
        result = sweep(study, trial, progress=lambda s: print(s, file=sys.stderr, flush=True))
    except RuntimeError as exc:
        print(f"delay_study: {exc}", file=sys.stderr)
        return 1
    out.mkdir(parents=True, exist_ok=True)
    result["runner"] = "inprocess" if args.inprocess else "hil"
    name = "delay_study_inprocess.json" if args.inprocess else "delay_study.json"
    (out / name).write_text(json.dumps(result, indent=1))
    print(json.dumps({k: v for k, v in result.items() if k != "runs"}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
