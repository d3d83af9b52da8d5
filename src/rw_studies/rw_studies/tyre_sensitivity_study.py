"""Study 'tyre_sensitivity': the paper's manoeuvre on each stand-in tyre, paper's poles first.

For every tyre variant of rw_studies config/tyre_sensitivity.yaml (the same machine, other tyres) the
study finds the operating point (the steady turn of the scenario's final steer, or a lean-given
turn where none exists), the local camber-slope criterion there (s, the load-weighted slope
-dFy/dgamma / Fz of the tyres at the trim's loads, slips and camber: the law expects the roll
moment to change as m g l cos(phi) per rad of lean, before sideslip builds it changes as
m g l cos(phi) (1 - s)), and the closed-loop linearisation (rw_studies.closed_loop_linearisation) with
the paper's poles in zero_ref, moving_ref and gain_scheduled. The nonlinear manoeuvre then runs
with the paper's poles wherever the linearisation says they are stable, and with the retuned set
only where it says they are not (the reason is the least stable eigenvalue, in the table). The
throw (not linearised: its lean plan) runs with the paper's poles, and with the retuned set too
where moving_ref needed it. Beside that, the law with the turn's effective roll stiffness
(``law.camber_slope`` = s) is linearised in every mode on every variant, and run where stable.
Writes results/paper/tyre_sensitivity/{tyre_sensitivity.json, table.md, metrics.json}.
"""

from __future__ import annotations

import math
import pathlib
import time
from dataclasses import dataclass, replace

import numpy as np

from rw_common import metrics
from rw_common.config import load_yaml
from rw_controller_node.compiled_controller import roll_controller
from rw_controller_node.controller import ControllerConfig
from rw_rider_node.scenarios import load_scenario
from rw_sim_node.eigenmodes import EigenmodeConfig, TrimPoint, trim
from rw_sim_node.motorcycle import MotorcyclePlant
from rw_studies.closed_loop import run_closed_loop, stderr_progress
from rw_studies.closed_loop_linearisation import LINEARISED_CONTROL_MODES, closed_loop_matrix, least_stable
from rw_studies.paper import write_json
from rw_studies.settings import StudySettings

DEFAULT_PATH = "package://rw_studies/config/tyre_sensitivity.yaml"
THROW = "moving_ref_throw"
UNSTABLE = "the paper's poles are linearly unstable"     # why a retuned row exists
CRITERION_POINTS = 3                                      # values in criterion_leans_rad


@dataclass(frozen=True)
class SensitivitySettings:
    """rw_studies config/tyre_sensitivity.yaml."""

    study: str                      # config/studies.yaml entry with the run settings
    variants: dict[str, str]        # tyre variant -> vehicle file
    chosen: str                     # the variant the primary runs use (docs/tyre_choice.md)
    paper_controller: str           # the paper's poles and reference lag
    retuned_controller: str         # where the paper's poles are linearly unstable
    fallback_lean_rad: float        # operating lean where no steady turn needs the final steer
    criterion_leans_rad: tuple[float, ...]   # lean-given turns where 1 - s and the paper's poles are compared
    camber_step_rad: float          # central-difference step of the camber slope
    shape_camber_rad: float         # camber where each tyre's camber force over its linear value is read
    settle_band: float              # settled: |roll - final| within this share of |final roll|
    stable_margin_per_s: float      # linearly stable: least stable real part below -this

    @staticmethod
    def load(path: str = DEFAULT_PATH) -> SensitivitySettings:
        """Read and validate ``path``."""
        root = load_yaml(path)
        sec = root.section("variants")
        variants = {name: sec.text(name) for name in sec.keys()}
        sec.finish()
        ctl = root.section("controllers")
        out = SensitivitySettings(
            study=root.text("study"), variants=variants, chosen=root.choice("chosen", variants),
            paper_controller=ctl.text("paper"), retuned_controller=ctl.text("retuned"),
            fallback_lean_rad=root.number("fallback_lean_rad", 0.0, 1.0, open_lo=True),
            criterion_leans_rad=root.vector("criterion_leans_rad", CRITERION_POINTS, 0.0, 1.0),
            camber_step_rad=root.number("camber_step_rad", 0.0, 1e-2, open_lo=True),
            shape_camber_rad=root.number("shape_camber_rad", 0.0, 1.0, open_lo=True),
            settle_band=root.number("settle_band", 0.0, 1.0, open_lo=True),
            stable_margin_per_s=root.number("stable_margin_per_s", 0.0, 10.0))
        ctl.finish()
        root.finish()
        return out


def camber_slope(plant: MotorcyclePlant, point: TrimPoint, step_rad: float) -> dict[str, float]:
    """Local camber slopes at a trim: s_i = -dFy_i/dgamma / Fz_i per tyre and s = sum(-dFy/dgamma) / sum(Fz).

    Each tyre's side force is differentiated in camber at the trim's load, longitudinal slip,
    slip angle and camber (slip held: before sideslip builds). REP-103 tyre signs: camber
    thrust points into the lean, so s > 0.
    """
    plant.set_state(point.q, point.v, point.z)
    truth = plant.ground_truth()
    slopes, loads = [], []
    for wheel, tyre in zip(plant.wheels, (truth.front_tyre, truth.rear_tyre)):
        def fy(gamma, t=tyre, model=wheel.tyre):
            return model.forces(t.normal_load_n, t.longitudinal_slip, t.slip_angle_rad, gamma).fy_n
        slopes.append(-(fy(tyre.camber_rad + step_rad) - fy(tyre.camber_rad - step_rad)) / (2.0 * step_rad))
        loads.append(tyre.normal_load_n)
    return {"front": slopes[0] / loads[0], "rear": slopes[1] / loads[1], "weighted": sum(slopes) / sum(loads)}


def camber_over_linear(tyre, gamma_rad: float, step_rad: float) -> float:
    """Camber force at ``gamma_rad`` over its linear value K_yg gamma, zero slip, nominal (or 1 kN) load."""
    fz = getattr(tyre, "nominal_load_n", 1000.0)

    def fy(gamma):
        return tyre.forces(fz, 0.0, 0.0, gamma).fy_n
    return -fy(gamma_rad) / (-(fy(step_rad) - fy(-step_rad)) / (2.0 * step_rad) * gamma_rad)


def operating_point(plant: MotorcyclePlant, speed_m_s: float, steer_rad: float, fallback_lean_rad: float,
                    cfg: EigenmodeConfig) -> tuple[TrimPoint, str]:
    """The steady turn of ``steer_rad``, or the left turn at ``fallback_lean_rad`` where there is none."""
    try:
        return trim(plant, speed_m_s, steer_rad=steer_rad, cfg=cfg), "steady turn of the final steer"
    except ValueError as exc:
        point = trim(plant, speed_m_s, lean_rad=-fallback_lean_rad, cfg=cfg)
        return point, f"lean-given turn at {fallback_lean_rad} rad ({exc})"


def settling(run: dict, band: float) -> dict:
    """Settling time (s): after it |roll - final| stays within band x |final|.

    None when the last second of the run leaves that band (not settled).
    """
    roll, t = run["roll_rad"], run["t_s"]
    final = metrics.final_roll_rad(run)
    outside = np.abs(roll - final) > band * abs(final)
    late = t >= t[-1] - 1.0
    swing = float(np.ptp(roll[late]))
    if np.any(outside[late]):
        return {"settling_time_s": None, "final_swing_rad": swing}
    last_out = np.nonzero(outside)[0]
    return {"settling_time_s": float(t[last_out[-1] + 1]) if last_out.size else 0.0, "final_swing_rad": swing}


def _run(settings: StudySettings, vehicle: str, config: ControllerConfig, mode: str, band: float,
         label: str) -> dict:
    plant = MotorcyclePlant.from_config(settings.plant_config, vehicle_yaml=vehicle)
    start = time.perf_counter()
    run = run_closed_loop(plant, roll_controller(replace(config, mode=mode), settings.controller_backend),
                          load_scenario(settings.scenario),
                          settings.duration_s, settings.physics_dt_s, settings.control_dt_s,
                          progress=stderr_progress(label, every_s=10.0))
    return {"peak_power_W": metrics.peak_power_w(run), "peak_torque_Nm": metrics.peak_torque_n_m(run),
            "final_roll_rad": metrics.final_roll_rad(run),
            "final_wheel_speed_rad_s": metrics.final_wheel_speed_rad_s(run),
            "peak_roll_rad": metrics.peak_roll_rad(run), **settling(run, band),
            "wall_s": time.perf_counter() - start}


def _eig(value: complex) -> list[float]:
    return [value.real, value.imag]


def variant(name: str, vehicle: str, s: SensitivitySettings, run_cfg: StudySettings, cfg: EigenmodeConfig,
            paper: ControllerConfig, retuned: ControllerConfig) -> dict:
    """Operating point, camber slopes, linearisations and runs of one tyre variant (module docstring)."""
    plant = MotorcyclePlant.from_config(run_cfg.plant_config, vehicle_yaml=vehicle)
    demand = load_scenario(run_cfg.scenario).demand(run_cfg.duration_s)
    point, how = operating_point(plant, demand.speed_demand_m_s, demand.steer_angle_demand_rad,
                                 s.fallback_lean_rad, cfg)
    slope = camber_slope(plant, point, s.camber_step_rad)
    effective = replace(paper, camber_slope=slope["weighted"])

    def linear(config, mode):
        a_mat, _ = closed_loop_matrix(plant, point, config, mode, cfg=cfg)
        return least_stable(a_mat, cfg.neutral_tolerance_per_s)

    def stable(value):
        return value.real < -s.stable_margin_per_s

    def row(mode, poles, law, config, run=True, reason=None):
        value = None if mode == THROW else linear(config, mode)
        out = {"mode": mode, "poles": poles, "law": law,
               "linearised_least_stable": None if value is None else _eig(value)}
        if run and (value is None or stable(value)):
            out["run"] = _run(run_cfg, vehicle, config, mode, s.settle_band, f"{name} {poles} {law} {mode}")
        if reason:
            out["reason"] = reason
        return out

    rows, paper_stable = [], {}
    for mode in LINEARISED_CONTROL_MODES:
        rows.append(row(mode, "paper", "paper", paper))
        paper_stable[mode] = "run" in rows[-1]
        if not paper_stable[mode]:
            rows.append(row(mode, "retuned", "paper", retuned, reason=UNSTABLE))
    rows.append(row(THROW, "paper", "paper", paper))
    if not paper_stable["moving_ref"]:
        rows.append(row(THROW, "retuned", "paper", retuned,
                        reason=f"moving_ref, the throw's closed loop: {UNSTABLE}"))
    for mode in LINEARISED_CONTROL_MODES:
        rows.append(row(mode, "paper", "effective_stiffness", effective))
    tyres = {side: camber_over_linear(w.tyre, s.shape_camber_rad, s.camber_step_rad)
             for side, w in zip(("front", "rear"), plant.wheels)}
    criterion = []
    for lean in s.criterion_leans_rad:
        turn = trim(plant, demand.speed_demand_m_s, lean_rad=-lean, cfg=cfg)
        one_minus_s = 1.0 - camber_slope(plant, turn, s.camber_step_rad)["weighted"]
        least = {mode: _eig(least_stable(closed_loop_matrix(plant, turn, paper, mode, cfg=cfg)[0],
                                         cfg.neutral_tolerance_per_s)) for mode in LINEARISED_CONTROL_MODES}
        criterion.append({"lean_rad": lean, "steer_rad": turn.steer_rad, "one_minus_s": one_minus_s,
                          "paper_poles_least_stable": least})
    return {"vehicle": vehicle, "operating_point": how, "trim_roll_rad": point.roll_rad,
            "trim_steer_rad": point.steer_rad, "trim_yaw_rate_rad_s": point.yaw_rate_rad_s,
            "camber_slope": slope, "one_minus_s": 1.0 - slope["weighted"],
            "camber_over_linear_at_shape_camber": tyres, "criterion_across_leans": criterion,
            "paper_poles_stable": paper_stable,
            "effective_stiffness_restores_paper_poles": all(
                r["linearised_least_stable"][0] < -s.stable_margin_per_s for r in rows
                if r["law"] == "effective_stiffness"),
            "rows": rows}


def _fmt_eig(value) -> str:
    if value is None:
        return "not linearised"
    re_, im = value
    return f"{re_:+.3f}" if abs(im) < 1e-9 else f"{re_:+.3f} ± {abs(im):.2f}j"


def _fmt_run(run: dict | None) -> list[str]:
    if run is None:
        return ["not run (unstable)"] + [""] * 4
    settled = (f"{run['settling_time_s']:.2f} s" if run["settling_time_s"] is not None
               else f"no ({run['final_swing_rad']:.3f} rad swing in the last s)")
    return [f"{run['peak_power_W'] / 1e3:.1f} kW", f"{run['peak_torque_Nm']:.1f} N m",
            f"{run['final_roll_rad']:+.3f} rad", f"{run['final_wheel_speed_rad_s']:.0f} rad/s", settled]


def markdown(result: dict) -> str:
    """The sensitivity table as Markdown (docs/tyre_choice.md embeds it)."""
    lines = ["| tyre variant | 1 - s (s front / rear) | turn lean | poles | law | mode "
             "| linearised least stable | peak power | peak torque | final lean | final wheel speed "
             "| settled (2 %) |", "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for name, v in result["variants"].items():
        cs = v["camber_slope"]
        turn = v["operating_point"].startswith("steady")
        head = [name, f"{v['one_minus_s']:+.2f} ({cs['front']:.2f} / {cs['rear']:.2f})",
                f"{-v['trim_roll_rad']:.3f} rad" + ("" if turn else " (no steady turn: lean-given)")]
        for row in v["rows"]:
            lines.append("| " + " | ".join(head + [row["poles"], row["law"], row["mode"],
                                                  _fmt_eig(row["linearised_least_stable"]),
                                                  *_fmt_run(row.get("run"))]) + " |")
            head = ["", "", ""]
    return "\n".join(lines) + "\n"


def criterion_markdown(result: dict) -> str:
    """1 - s and the paper's poles' least stable eigenvalue at lean-given turns, every variant."""
    lines = ["| tyre variant | lean | steer | 1 - s | zero_ref | moving_ref | gain_scheduled |",
             "|---|---|---|---|---|---|---|"]
    for name, v in result["variants"].items():
        for c in v["criterion_across_leans"]:
            least = " | ".join(_fmt_eig(c["paper_poles_least_stable"][m]) for m in LINEARISED_CONTROL_MODES)
            lines.append(f"| {name} | {c['lean_rad']:.2f} rad | {math.degrees(c['steer_rad']):.3f} deg "
                         f"| {c['one_minus_s']:+.2f} | {least} |")
    return "\n".join(lines) + "\n"


def criterion_agreement(result: dict) -> dict[str, dict[str, int]]:
    """Per mode: in how many turns 1 - s > 0 holds iff the paper's poles are linearly stable."""
    out = {}
    for mode in LINEARISED_CONTROL_MODES:
        cases = [(v["one_minus_s"], v["paper_poles_stable"][mode]) for v in result["variants"].values()]
        cases += [(c["one_minus_s"], c["paper_poles_least_stable"][mode][0] < 0.0)
                  for v in result["variants"].values() for c in v["criterion_across_leans"]]
        out[mode] = {"agree": sum((x > 0.0) == stable for x, stable in cases), "cases": len(cases)}
    return out


def run(out_dir: pathlib.Path) -> dict:
    """Every variant (module docstring); writes the JSON, the Markdown table and metrics.json."""
    s = SensitivitySettings.load()
    run_cfg = StudySettings.load(s.study)
    cfg = EigenmodeConfig.from_config()
    paper = ControllerConfig.from_config(s.paper_controller)
    retuned = ControllerConfig.from_config(s.retuned_controller)
    result = {"study": s.study, "chosen": s.chosen,
              "controllers": {"paper": s.paper_controller, "retuned": s.retuned_controller},
              "poles": {"paper": [_eig(p) for p in paper.poles], "retuned": [_eig(p) for p in retuned.poles]},
              "variants": {name: variant(name, vehicle, s, run_cfg, cfg, paper, retuned)
                           for name, vehicle in s.variants.items()}}
    out_dir = pathlib.Path(out_dir)
    write_json(out_dir / "tyre_sensitivity.json", result)
    (out_dir / "table.md").write_text(markdown(result))
    (out_dir / "criterion.md").write_text(criterion_markdown(result))
    keys = ("one_minus_s", "trim_roll_rad", "paper_poles_stable", "effective_stiffness_restores_paper_poles")
    summary = {name: {k: v[k] for k in keys} for name, v in result["variants"].items()}
    summary["chosen"] = s.chosen
    summary["sign_of_1_minus_s_predicts_the_paper_poles"] = criterion_agreement(result)
    write_json(out_dir / "metrics.json", summary)
    return summary

