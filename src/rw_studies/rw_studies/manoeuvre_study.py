"""Study 'manoeuvre': the paper's §3.3 manoeuvre on the 12-DOF motorcycle in every mode.

20 m/s, steer ramp to 0.8 deg in 4 s (scenario paper_ramp_steer). Primary run (study
``manoeuvre`` of rw_studies/config/studies.yaml): the paper-like tyres (the linear reference,
docs/tyre_choice.md), where a steady 0.8 deg turn exists, with the paper's poles; writes
results/paper/manoeuvre_<mode>/metrics.json and the overlaid Figs. 4-9 in
results/paper/manoeuvre/. Secondary run, same layout under its study name:
``manoeuvre_retuned`` (the paper's pole pattern halved). The other tyres and the retune they
need are the study 'tyre_sensitivity'. Also the closed-loop linearisation about the 0.8 deg
turn (results/paper/manoeuvre/closed_loop_eigenmodes.json) and the countersteer throw's gain sweep
and other steer ramps (results/paper/manoeuvre/countersteer.json, docs/throw.md).
"""

from __future__ import annotations

import math
import pathlib
from dataclasses import asdict, replace

import numpy as np

from rw_common import metrics
from rw_common.config import load_yaml
from rw_controller_node.compiled_controller import roll_controller
from rw_controller_node.controller import MODES, ControllerConfig
from rw_rider_node.scenarios import load_scenario
from rw_sim_node.eigenmodes import EigenmodeConfig, trim
from rw_sim_node.motorcycle import MotorcyclePlant
from rw_controller_node.feedback_linearization import gains_from_poles, scaled_gains
from rw_studies.closed_loop_linearisation import (LINEARISED_CONTROL_MODES, Loops, closed_loop_eigenmodes,
                                                  closed_loop_matrix, least_stable)
from rw_studies.closed_loop import run_closed_loop
from rw_studies.control_modes import controller_for, lean_time_s, run_control_modes
from rw_studies.paper import write_json
from rw_studies.settings import DEFAULT_PATH as SETTINGS_PATH
from rw_studies.settings import StudySettings

SWEEP_POINTS = 4          # values per knob in package://rw_studies/config/studies.yaml manoeuvre_sensitivity
GAIN_POINTS = 6           # countersteer gains in rw_studies/config/studies.yaml manoeuvre_countersteer
RAMP_POINTS = 4           # steer ramp variants there
SETTLE_WINDOW_S = 1.0     # the last second of a run, for the settled roll swing
SECONDARY = {"manoeuvre_retuned": MODES}
LOOPS = {"plant, steer torque held": Loops(False, False), "steer PID only": Loops(False, True),
         "roll law only (steer torque held)": Loops(True, False), "roll law and steer PID": Loops(True, True)}


def make_plant(study: str = "manoeuvre"):
    """Plant factory of ``study``: its plant file with its vehicle file (package://rw_studies/config/studies.yaml)."""
    vehicle = StudySettings.load(study).vehicle_config or None
    return lambda path: MotorcyclePlant.from_config(path, vehicle_yaml=vehicle)


def steady_turn_point(study: str = "manoeuvre", cfg: EigenmodeConfig | None = None):
    """(plant, trim) of the study's vehicle at the scenario's final steer and speed (docs/steady_turn.md)."""
    settings = StudySettings.load(study)
    demand = load_scenario(settings.scenario).demand(settings.duration_s)
    plant = make_plant(study)(settings.plant_config)
    return plant, trim(plant, demand.speed_demand_m_s, steer_rad=demand.steer_angle_demand_rad, cfg=cfg)


def _mode_rows(a_mat, names, config: ControllerConfig, tolerance: float, count: int = 3) -> list[dict]:
    rows = closed_loop_eigenmodes(a_mat, names, config.model.pivot_inertia_kg_m2,
                                  config.model.wheel_inertia_kg_m2, tolerance)
    return [{"eigenvalue": [m.eigenvalue.real, m.eigenvalue.imag], "frequency_hz": m.frequency_hz,
             "content": m.content} for m in rows[:count]]


def _least_stable_row(plant, point, config, mode, cfg) -> list[float]:
    a_mat, _ = closed_loop_matrix(plant, point, config, mode, cfg=cfg)
    value = least_stable(a_mat, cfg.neutral_tolerance_per_s)
    return [value.real, value.imag]


def _sweep() -> dict[str, tuple[float, ...]]:
    """The knobs of package://rw_studies/config/studies.yaml manoeuvre_sensitivity."""
    sec = load_yaml(SETTINGS_PATH).section("manoeuvre_sensitivity")
    out = {"momentum_pole": sec.vector("momentum_pole", SWEEP_POINTS, -100.0, 0.0),
           "reference_tau_s": sec.vector("reference_tau_s", SWEEP_POINTS, 1e-4, 60.0),
           "steer_pid_scale": sec.vector("steer_pid_scale", SWEEP_POINTS, 0.0, 100.0),
           "pattern_scale": sec.vector("pattern_scale", SWEEP_POINTS, 0.01, 100.0)}
    sec.finish()
    return out


def sensitivity(plant, point, paper: ControllerConfig, cfg: EigenmodeConfig) -> dict:
    """Least stable eigenvalue (1/s) about the turn as the paper's law is varied one knob at a time."""
    pair = [p for p in paper.poles if p.imag > 0.0][0]
    sweep = _sweep()
    out = {key: {} for key in sweep}
    for p1 in sweep["momentum_pole"]:
        poles = (complex(p1), pair, pair.conjugate())
        config = replace(paper, poles=poles, gains=gains_from_poles(poles))
        out["momentum_pole"][str(p1)] = {mode: _least_stable_row(plant, point, config, mode, cfg)
                                         for mode in ("zero_ref", "moving_ref")}
    for tau in sweep["reference_tau_s"]:
        config = replace(paper, reference_tau_s=tau)
        out["reference_tau_s"][str(tau)] = _least_stable_row(plant, point, config, "moving_ref", cfg)
    for scale in sweep["steer_pid_scale"]:
        g = paper.steer_pid
        config = replace(paper, steer_pid=replace(g, kp=g.kp * scale, ki=g.ki * scale, kd=g.kd * scale))
        out["steer_pid_scale"][str(scale)] = _least_stable_row(plant, point, config, "zero_ref", cfg)
    for scale in sweep["pattern_scale"]:
        config = replace(paper, gains=scaled_gains(paper.gains, scale))
        out["pattern_scale"][str(scale)] = _least_stable_row(plant, point, config, "zero_ref", cfg)
    return out


RETUNED_STUDY = "manoeuvre_retuned"
"""The rw_studies/config/studies.yaml entry whose controller is linearised beside the primary's."""


def linear_analysis(study: str = "manoeuvre") -> dict:
    """Least stable closed-loop modes about the steady turn: the study's and the retuned poles, all loops."""
    cfg = EigenmodeConfig.from_config()
    settings = StudySettings.load(study)
    plant, point = steady_turn_point(study, cfg)
    out = {"trim": {"roll_rad": point.roll_rad, "steer_rad": point.steer_rad,
                    "yaw_rate_rad_s": point.yaw_rate_rad_s, "speed_m_s": point.speed_m_s}}
    paper = ControllerConfig.from_config(settings.controller_config)
    retuned = ControllerConfig.from_config(StudySettings.load(RETUNED_STUDY).controller_config)
    for label, config in (("paper_poles", paper), ("retuned", retuned)):
        entry = {"poles": [[p.real, p.imag] for p in config.poles]}
        for mode in LINEARISED_CONTROL_MODES:
            a_mat, names = closed_loop_matrix(plant, point, config, mode, cfg=cfg)
            entry[mode] = _mode_rows(a_mat, names, config, cfg.neutral_tolerance_per_s)
        for name, loops in LOOPS.items():
            a_mat, names = closed_loop_matrix(plant, point, config, "moving_ref", loops, cfg=cfg)
            entry[f"moving_ref, {name}"] = _mode_rows(a_mat, names, config, cfg.neutral_tolerance_per_s, 1)
        out[label] = entry
    out["sensitivity"] = sensitivity(plant, point, paper, cfg)
    out["loops"] = {name: asdict(loops) for name, loops in LOOPS.items()}
    out["trim"]["roll_deg"] = math.degrees(point.roll_rad)
    return out


def _countersteer_settings() -> dict[str, tuple[float, ...]]:
    sec = load_yaml(SETTINGS_PATH).section("manoeuvre_countersteer")
    out = {"countersteer_gain": sec.vector("countersteer_gain", GAIN_POINTS, 0.0, 10.0),
           "steer_scale": sec.vector("steer_scale", RAMP_POINTS, 0.1, 3.0),
           "ramp_time_scale": sec.vector("ramp_time_scale", RAMP_POINTS, 0.1, 10.0)}
    sec.finish()
    return out


def _turn_metrics(run: dict, mode: str) -> dict:
    late = run["t_s"] >= run["t_s"][-1] - SETTLE_WINDOW_S
    return {"peak_power_W": metrics.peak_power_w(run), "peak_torque_Nm": metrics.peak_torque_n_m(run),
            "final_roll_rad": metrics.final_roll_rad(run), "lean_90pct_time_s": lean_time_s(run),
            "settled_roll_swing_rad": float(np.ptp(run["roll_rad"][late])), "mode": mode}


def countersteer_study(study: str = "manoeuvre") -> dict:
    """The throw's steer shaping: peak power (W) and torque (N m) against countersteer gain.

    Also on the scenario's ramp scaled in steer angle and duration, moving_ref beside it.
    """
    settings = StudySettings.load(study)
    knobs = _countersteer_settings()
    base = load_scenario(settings.scenario)
    plant = make_plant(study)

    def one(mode: str, rider, gain: float | None = None) -> dict:
        config = controller_for(settings, mode, None).config
        if gain is not None:
            config = replace(config, throw=replace(config.throw, countersteer_gain=gain))
        controller = roll_controller(config, settings.controller_backend)
        run = run_closed_loop(plant(settings.plant_config), controller, rider, settings.duration_s,
                              settings.physics_dt_s, settings.control_dt_s)
        return _turn_metrics(run, mode)

    gains = knobs["countersteer_gain"]
    out = {"countersteer_gain": {str(g): one("moving_ref_throw", base, g) for g in gains}, "ramps": []}
    for amp, slow in zip(knobs["steer_scale"], knobs["ramp_time_scale"]):
        rider = replace(base, steer_profile=lambda t, a=amp, k=slow: a * base.steer_profile(t / k))
        out["ramps"].append({"steer_scale": amp, "ramp_time_scale": slow,
                             **{mode: one(mode, rider) for mode in ("moving_ref", "moving_ref_throw")}})
    return out


def run(out_dir: pathlib.Path) -> dict:
    """Primary and secondary runs of every mode, and the closed-loop linearisation; returns metrics."""
    out = {"manoeuvre": run_control_modes("manoeuvre", make_plant(), out_dir.parent)}
    linear = linear_analysis()
    write_json(out_dir / "closed_loop_eigenmodes.json", linear)
    countersteer = countersteer_study()
    write_json(out_dir / "countersteer.json", countersteer)
    for study, modes in SECONDARY.items():
        out[study] = run_control_modes(study, make_plant(study), out_dir.parent, modes=modes)
    out["closed_loop_eigenmodes"] = {k: v for k, v in linear.items() if k != "loops"}
    out["countersteer"] = countersteer
    return out
