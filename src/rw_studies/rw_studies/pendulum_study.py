"""Study 'pendulum': the paper's §2.2 and Fig. 2, the controlled reaction-wheel pendulum.

Plant package://rw_sim_node/config/pendulum.yaml (0 -> 0.8 g lateral ramp in 2 s), controller package://rw_controller_node/config/controller.yaml
in mode zero_ref with the paper's actuator profile, rider 'pendulum_hold'. Writes
metrics.json and pendulum.png (roll, wheel speed, torque against time).
"""

from __future__ import annotations

import pathlib

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from rw_common import metrics  # noqa: E402
from rw_controller_node.compiled_controller import roll_controller  # noqa: E402
from rw_controller_node.controller import ControllerConfig  # noqa: E402
from rw_controller_node.feedback_linearization import chain_poles, steady_state  # noqa: E402
from rw_rider_node.scenarios import load_scenario  # noqa: E402
from rw_sim_node.pendulum import PendulumPlant  # noqa: E402
from rw_studies.closed_loop import run_closed_loop, stderr_progress  # noqa: E402
from rw_studies.paper import write_json  # noqa: E402
from rw_studies.settings import StudySettings  # noqa: E402

def run(out_dir: pathlib.Path) -> dict:
    """Run the study, write metrics.json and pendulum.png into out_dir; returns the metrics."""
    cfg = StudySettings.load("pendulum")
    plant = PendulumPlant.from_config(cfg.plant_config)
    config = ControllerConfig.from_config(cfg.controller_config, mode="zero_ref", actuator_profile="paper")
    controller = roll_controller(config, cfg.controller_backend)
    rider = load_scenario(cfg.scenario)
    run_ = run_closed_loop(plant, controller, rider, cfg.duration_s, cfg.physics_dt_s,
                           cfg.control_dt_s, progress=stderr_progress("pendulum"))
    gains = controller.config.gains
    accel = plant.disturbance(plant.time_s)
    roll_cf, wheel_cf = steady_state(plant.model, gains, accel)
    result = {
        "gains": list(gains),
        "closed_loop_poles": [[p.real, p.imag] for p in sorted(chain_poles(gains), key=lambda p: p.imag)],
        "final_roll_rad": metrics.final_roll_rad(run_),
        "final_wheel_speed_rad_s": metrics.final_wheel_speed_rad_s(run_),
        "peak_torque_Nm": metrics.peak_torque_n_m(run_),
        "peak_power_W": metrics.peak_power_w(run_),
        "peak_wheel_speed_rad_s": metrics.peak_abs(run_, "reaction_wheel_speed_rad_s"),
        "expected_final_roll_rad": roll_cf,
        "expected_final_wheel_speed_rad_s": wheel_cf,
        "paper_final_roll_rad": -0.675, "paper_final_wheel_speed_rad_s": 7.2e3, "paper_peak_torque_Nm": 300.0,
        "final_lateral_acceleration_g": accel / plant.model.gravity_m_s2,
    }
    result["final_roll_error_pct"] = 100.0 * (result["final_roll_rad"] / roll_cf - 1.0)
    result["final_wheel_speed_error_pct"] = 100.0 * (result["final_wheel_speed_rad_s"] / wheel_cf - 1.0)
    write_json(out_dir / "metrics.json", result)
    plot(run_, out_dir / "pendulum.png", roll_cf)
    return result


def plot(run_: dict, path: pathlib.Path, expected_roll_rad: float) -> None:
    """Fig. 2 of the paper: roll, wheel speed and torque against time."""
    path.parent.mkdir(parents=True, exist_ok=True)
    t = run_["t_s"]
    fig, axes = plt.subplots(3, 1, sharex=True, figsize=(7, 8))
    axes[0].plot(t, run_["roll_rad"], label="roll x1")
    axes[0].axhline(expected_roll_rad, ls="--", c="k", lw=0.8,
                    label=f"-atan(0.8) = {expected_roll_rad:.4f} rad")
    axes[0].set_ylabel("roll angle, rad")
    axes[1].plot(t, run_["reaction_wheel_speed_rad_s"])
    axes[1].set_ylabel("wheel speed x3, rad/s")
    axes[2].plot(t, run_["reaction_wheel_torque_n_m"])
    axes[2].set_ylabel("wheel torque, N m")
    axes[2].set_xlabel("time, s")
    axes[0].legend(loc="best")
    axes[0].set_title("Controlled pendulum response (paper Fig. 2): 0 -> 0.8 g in 2 s, zero_ref")
    for ax in axes:
        ax.grid(True, lw=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
