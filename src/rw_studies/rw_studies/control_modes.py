"""Run one plant and scenario under every controller mode and collect runs and metrics.

Shared by the studies 'manoeuvre' (motorcycle, paper Figs. 4-9) and 'turn_pendulum' (the
§3.3 pendulum reduction used to design the throw). Plots through rw_bag.plots.
"""

from __future__ import annotations

import pathlib
import time
from collections.abc import Callable
from dataclasses import replace

import numpy as np

from rw_bag.plots import plot_overlays
from rw_common import metrics
from rw_controller_node.compiled_controller import CompiledRollController, roll_controller
from rw_controller_node.controller import MODES, ControllerConfig, RollController
from rw_controller_node.feedback_linearization import gains_from_poles
from rw_controller_node.throw import energy_lower_bound
from rw_rider_node.scenarios import load_scenario
from rw_studies.closed_loop import run_closed_loop, stderr_progress
from rw_studies.paper import write_json
from rw_studies.settings import StudySettings


def lean_time_s(run: dict, fraction: float = 0.9) -> float:
    """First time (s) the roll reaches ``fraction`` of its final value."""
    return metrics.time_to_reach_s(run, "roll_rad", metrics.final_roll_rad(run), fraction)


def mode_metrics(run: dict, mode: str, realtime: float,
                 controller: RollController | CompiledRollController) -> dict:
    """The manoeuvre keys plus energy, lean time and the gyroscopic load-transfer check."""
    out = metrics.manoeuvre_metrics(run, mode, realtime)
    net, absolute = metrics.wheel_energy_j(run)
    wheelbase = controller.config.throw.wheelbase_m
    i_w = controller.config.model.wheel_inertia_kg_m2
    gyro = metrics.final_value(run, "yaw_rate_rad_s") * out["final_wheel_speed_rad_s"] * i_w / wheelbase
    bound = energy_lower_bound(controller.config.model, run["t_s"], run["lateral_acceleration_m_s2"])
    out.update({
        "wheel_energy_net_J": net, "wheel_energy_abs_J": absolute,
        "wheel_energy_positive_J": 0.5 * (net + absolute),
        "energy_lower_bound_J": bound.energy_j, "throw_impulse_lower_bound_N_m_s": bound.impulse_n_m_s,
        "lean_90pct_time_s": lean_time_s(run),
        "gyroscopic_load_transfer_N": gyro,                 # paper §3.3: r w I_w / wheelbase
        "gains": list(controller.config.gains), "actuator_profile": controller.config.actuator_profile,
        "nonfinite_samples": int(sum(np.count_nonzero(~np.isfinite(v)) for v in run.values())),
    })
    return out


def controller_for(cfg: StudySettings, mode: str,
                   poles: tuple[complex, ...] | None) -> RollController | CompiledRollController:
    """The study's controller in ``mode`` (its ``controller_backend``), poles and gains replaced if given."""
    config = ControllerConfig.from_config(cfg.controller_config, mode=mode)
    if poles is not None:
        config = replace(config, poles=poles, gains=gains_from_poles(poles))
    return roll_controller(config, cfg.controller_backend)


def run_control_modes(study: str, make_plant: Callable, out_root: pathlib.Path,
                      modes: tuple[str, ...] = MODES, poles: tuple[complex, ...] | None = None,
                      label: str | None = None) -> dict[str, dict]:
    """Every mode on a fresh plant: writes <out_root>/<label>_<mode>/metrics.json and overlays.

    ``label`` defaults to the study name; ``poles`` replaces the pole set of the controller
    (the study's controller file, package://rw_studies/config/studies.yaml).
    """
    cfg = StudySettings.load(study)
    label = label or study
    rider = load_scenario(cfg.scenario)
    runs, results = {}, {}
    for mode in modes:
        plant = make_plant(cfg.plant_config)
        controller = controller_for(cfg, mode, poles)
        start = time.perf_counter()
        run = run_closed_loop(plant, controller, rider, cfg.duration_s, cfg.physics_dt_s, cfg.control_dt_s,
                              progress=stderr_progress(f"{label} {mode}"))
        realtime = cfg.duration_s / (time.perf_counter() - start)
        runs[mode] = run
        results[mode] = mode_metrics(run, mode, realtime, controller)
        write_json(out_root / f"{label}_{mode}" / "metrics.json", results[mode])
    plot_overlays(runs, out_root / label)
    return results
