"""The paper's manoeuvre on the 12-DOF motorcycle (paper-like tyres, the paper's poles): every mode turns.

Independent references: the plant's own steady-turn trim (rw_sim_node.eigenmodes.trim), the
point-mass balance -atan(U r / g), the gyroscopic formula r w I_w / wheelbase (paper §3.3),
and the closed-loop linearisation against the nonlinear run (docs/manoeuvre.md).
"""

import math
from dataclasses import replace

import numpy as np
import pytest

from rw_common import metrics
from rw_controller_node.controller import MODES, ControllerConfig, RollController
from rw_controller_node.throw import THROW_CLOSED_LOOP
from rw_rider_node.scenarios import load_scenario
from rw_studies.closed_loop import measurement_of, run_closed_loop
from rw_studies.closed_loop_linearisation import LINEARISED_CONTROL_MODES, closed_loop_matrix, least_stable
from rw_studies.manoeuvre_study import RETUNED_STUDY, make_plant, steady_turn_point
from rw_studies.control_modes import controller_for, lean_time_s
from rw_studies.settings import StudySettings

CFG = StudySettings.load("manoeuvre")
NEUTRAL_PER_S = 1e-6      # the free rotor's spin: an exact zero eigenvalue


def run(mode, config=None, duration=None):
    ctl = RollController(config) if config is not None else controller_for(CFG, mode, None)
    return run_closed_loop(make_plant()(CFG.plant_config), ctl, load_scenario(CFG.scenario),
                           duration or CFG.duration_s, CFG.physics_dt_s, CFG.control_dt_s)


@pytest.fixture(scope="module")
def runs():
    return {mode: run(mode) for mode in MODES}


@pytest.fixture(scope="module")
def turn():
    return steady_turn_point()


def last(r, channel, window_s=1.0):
    return r[channel][r["t_s"] >= r["t_s"][-1] - window_s]


@pytest.mark.parametrize("mode", MODES)
def test_mode_turns_left_on_the_held_steer_without_capsize(runs, mode):
    r = runs[mode]
    assert all(np.all(np.isfinite(v)) for v in r.values())
    assert np.max(np.abs(r["roll_rad"])) < 1.2                       # no capsize
    steer_error = last(r, "steer_angle_rad") - last(r, "steer_angle_demand_rad")
    assert np.max(np.abs(steer_error)) < math.radians(0.1)            # the steer demand is held
    roll, yaw = last(r, "roll_rad"), last(r, "yaw_rate_rad_s")
    assert np.mean(yaw) > 0.0 and np.mean(roll) < 0.0                # a left turn, leaning left
    equilibrium = -np.arctan(last(r, "forward_speed_m_s") * yaw / 9.81)
    assert np.mean(roll) == pytest.approx(np.mean(equilibrium), rel=0.04)


@pytest.mark.parametrize("mode", ["moving_ref_throw", "gain_scheduled"])
def test_moving_reference_modes_settle_on_the_plants_own_steady_turn(runs, turn, mode):
    roll, yaw = last(runs[mode], "roll_rad"), last(runs[mode], "yaw_rate_rad_s")
    assert np.ptp(roll) < 0.01 and np.ptp(yaw) < 0.05 * np.mean(yaw)   # settled, no oscillation
    _, point = turn
    assert np.mean(roll) == pytest.approx(point.roll_rad, rel=0.02)  # the plant's own 0.8 deg trim


def test_zero_ref_settles_on_a_wider_turn_than_the_free_trim(runs, turn):
    """Its 4000 rad/s wheel shifts load off the front (gyroscopic), so the held steer turns less."""
    roll, yaw = last(runs["zero_ref"], "roll_rad"), last(runs["zero_ref"], "yaw_rate_rad_s")
    assert np.ptp(roll) < 0.01
    _, point = turn
    assert 0.5 * abs(point.roll_rad) < abs(np.mean(roll)) < 0.95 * abs(point.roll_rad)
    assert np.mean(yaw) < 0.95 * point.yaw_rate_rad_s


def test_moving_ref_swings_and_decays_as_its_linearisation_predicts(runs, turn):
    """moving_ref with the paper's poles is lightly damped here: the nonlinear swing has the pair's rate."""
    plant, point = turn
    config = ControllerConfig.from_config(CFG.controller_config)
    predicted = least_stable(closed_loop_matrix(plant, point, config, "moving_ref")[0], NEUTRAL_PER_S)
    assert -0.2 < predicted.real < 0.0 and predicted.imag != 0.0
    r = runs["moving_ref"]
    t, roll = r["t_s"], r["roll_rad"]
    late = t > 5.0                                        # after the steer ramp
    swing = roll[late] - metrics.final_roll_rad(r)
    crossings = t[late][1:][np.diff(np.sign(swing - np.mean(swing))) != 0]
    measured_hz = (len(crossings) - 1) / (2.0 * (crossings[-1] - crossings[0]))
    assert measured_hz == pytest.approx(abs(predicted.imag) / (2 * math.pi), rel=0.15)
    early, final = (np.ptp(roll[(t > a) & (t < a + 2.5)]) for a in (5.0, 9.5))
    decay = math.log(final / early) / 4.5
    assert decay == pytest.approx(predicted.real, rel=0.35)


@pytest.mark.parametrize("mode", ["moving_ref", "moving_ref_throw", "gain_scheduled"])
def test_moving_reference_modes_end_without_the_wheel_speed_error_of_zero_ref(runs, mode):
    zero = abs(runs["zero_ref"]["reaction_wheel_speed_rad_s"][-1])
    assert zero > 3000.0
    assert abs(np.mean(last(runs[mode], "reaction_wheel_speed_rad_s", 2.0))) < 0.03 * zero


def test_moving_reference_leans_further_than_zero_ref(runs):
    """Paper §3.3: the moving reference lets the motorcycle lean more, in a tighter turn."""
    moving, zero = runs["moving_ref"], runs["zero_ref"]
    assert np.mean(last(moving, "roll_rad")) < np.mean(last(zero, "roll_rad")) - 0.005
    assert np.mean(last(moving, "yaw_rate_rad_s")) > np.mean(last(zero, "yaw_rate_rad_s")) * 1.02


def test_zero_ref_load_transfer_is_of_the_gyroscopic_size(runs):
    """Paper §3.3: the front-to-rear shift of zero_ref is about r w I_w / wheelbase."""
    r = runs["zero_ref"]
    config = ControllerConfig.from_config(CFG.controller_config)
    gyro = (np.mean(last(r, "yaw_rate_rad_s")) * np.mean(last(r, "reaction_wheel_speed_rad_s"))
            * config.model.wheel_inertia_kg_m2 / config.throw.wheelbase_m)
    front = np.mean(last(r, "front_normal_load_n")) - r["front_normal_load_n"][0]
    rear = np.mean(last(r, "rear_normal_load_n")) - r["rear_normal_load_n"][0]
    assert front < 0.0 < rear
    assert -front == pytest.approx(gyro, rel=0.2)


def test_throw_lowers_peak_power_and_reaches_the_same_lean(runs):
    """As achieved here (docs/manoeuvre.md): power below 0.05 x moving_ref, same lean, at most 0.6 s later."""
    throw, moving = runs["moving_ref_throw"], runs["moving_ref"]
    assert metrics.final_roll_rad(throw) == pytest.approx(np.mean(last(moving, "roll_rad", 2.0)), rel=0.03)
    assert lean_time_s(throw) <= lean_time_s(moving) + 0.6
    peak = {k: np.max(np.abs(r["reaction_wheel_power_w"])) for k, r in (("t", throw), ("m", moving))}
    assert peak["t"] < 0.05 * peak["m"]
    torque = {k: np.max(np.abs(r["reaction_wheel_torque_n_m"])) for k, r in (("t", throw), ("m", moving))}
    assert torque["t"] < 0.25 * torque["m"]


def test_the_throw_countersteers_and_without_it_the_wheel_alone_capsizes(runs):
    """Steers right before turning left (paper 3.3, opposite-steer); unshaped, the paper's poles capsize."""
    throw = runs["moving_ref_throw"]
    early = throw["t_s"] < 1.0
    assert np.min(throw["steer_angle_rad"][early]) < -math.radians(0.02)     # right, in a left turn
    assert np.all(throw["steer_angle_demand_rad"] >= 0.0)                    # the rider never asks for it
    config = controller_for(CFG, "moving_ref_throw", None).config
    plain = run("moving_ref_throw", replace(config, throw=replace(config.throw, countersteer_gain=0.0)))
    assert np.max(np.abs(plain["roll_rad"])) > 1.2


def torque_turns(r, start_s, window_s=0.5):
    """Sign changes of d(RW torque)/dt in [start_s, start_s + window_s): the torque's extrema."""
    m = (r["t_s"] >= start_s) & (r["t_s"] < start_s + window_s)
    d = np.diff(r["reaction_wheel_torque_n_m"][m])
    return int(np.count_nonzero(np.sign(d[1:]) != np.sign(d[:-1])))


def test_the_throw_torque_does_not_ring_at_its_start_or_at_the_ramp_end(runs):
    """No fast oscillation after the handover and after the steer ramp's end (4 s), docs/throw.md.

    Bound: every designed closed-loop rate (law poles, plan bandwidth, the target's low-pass
    1/target_tau_s) is at most w_max = 20 rad/s; a signal made of such modes turns at most once
    per pi / w_max, so a 0.5 s window holds at most ceil(0.5 w_max / pi) + 1 = 5 extrema. The
    15 Hz ringing of the unfiltered plan (target_tau_s = 0) gives more than twice that at the handover
    and more than that at the ramp end.
    """
    config = controller_for(CFG, "moving_ref_throw", None).config
    p = config.throw
    w_max = max(max(abs(z) for z in config.poles), p.plan_omega_rad_s, 1.0 / p.target_tau_s)
    bound = math.ceil(0.5 * w_max / math.pi) + 1
    throw = runs["moving_ref_throw"]
    handover = throw["t_s"][np.argmax(throw["throw_phase"] == THROW_CLOSED_LOOP)]
    steer = throw["steer_angle_demand_rad"]
    ramp_end = throw["t_s"][np.argmax(steer >= steer.max())]      # the rider's ramp reaches its hold
    assert torque_turns(throw, handover) <= bound
    assert torque_turns(throw, ramp_end) <= bound
    ringing = run("moving_ref_throw", replace(config, throw=replace(p, target_tau_s=0.0)), duration=4.6)
    assert torque_turns(ringing, handover) > 2 * bound
    assert torque_turns(ringing, ramp_end) > bound


def test_with_the_realisable_motor_the_throw_turns_where_moving_ref_capsizes(runs):
    """Motor profile (30 N m, 10 kW, 1000 rad/s): the shaped throw stays inside it and turns."""
    motor = {}
    for mode in ("moving_ref", "moving_ref_throw"):
        config = controller_for(CFG, mode, None).config
        limits = ControllerConfig.from_config(CFG.controller_config, actuator_profile="motor").actuator
        motor[mode] = run(mode, replace(config, actuator=limits))
    throw = motor["moving_ref_throw"]
    assert np.max(np.abs(throw["reaction_wheel_torque_n_m"])) <= limits.torque_n_m + 1e-9
    assert np.max(np.abs(throw["reaction_wheel_power_w"])) <= limits.power_w * 1.01
    lean = metrics.final_roll_rad(runs["moving_ref"])
    assert metrics.final_roll_rad(throw) == pytest.approx(lean, rel=0.02)
    assert np.max(np.abs(motor["moving_ref"]["roll_rad"])) > 1.2                  # capsizes


def test_switching_in_and_out_of_the_shaped_throw_does_not_jump_the_steer_or_wheel_torque():
    """Mid turn entry (countersteer active): the steer offset fades like the torque (mode_blend_s)."""
    ctl = RollController(controller_for(CFG, "moving_ref_throw", None).config)   # its throw is read below
    plant, rider = make_plant()(CFG.plant_config), load_scenario(CFG.scenario)
    schedule = {0.6: "moving_ref", 0.8: "moving_ref_throw", 1.4: "moving_ref", 2.0: "moving_ref_throw"}
    kp, step_limit = ctl.config.steer_pid.kp, ctl.config.actuator.slew_n_m_s * CFG.control_dt_s
    last, raw_jumps = None, []
    for k in range(int(2.5 / CFG.control_dt_s)):
        t = round(k * CFG.control_dt_s, 9)
        m, demand = measurement_of(plant.sensors()), rider.demand(t)
        if t in schedule:
            ctl.set_mode(schedule[t])
            raw_jumps.append(abs(ctl.throw.steer_demand_rad(True, demand, m.forward_speed_m_s)
                                 - demand.steer_angle_demand_rad))
        out = ctl.step(m, demand)
        if t in schedule:
            assert abs(out.torques.steer_n_m - last.torques.steer_n_m) < 1.0            # N m
            assert abs(out.reaction_wheel_torque_demand_n_m - last.reaction_wheel_torque_demand_n_m) \
                <= step_limit
        last = out
        for _ in range(round(CFG.control_dt_s / CFG.physics_dt_s)):
            plant.step(CFG.physics_dt_s, out.torques)
    assert kp * max(raw_jumps) > 10.0          # unfaded, the PID would have jumped by this, N m
    assert abs(m.roll_rad) < 0.5


def test_the_paper_poles_and_the_retuned_set_are_linearly_stable_in_the_turn(turn):
    plant, point = turn
    paper = ControllerConfig.from_config(CFG.controller_config)
    assert [p for p in paper.poles] == [complex(-6.0, 0.0), complex(-6.0, 5.29), complex(-6.0, -5.29)]
    retuned = ControllerConfig.from_config(StudySettings.load(RETUNED_STUDY).controller_config)
    for config in (paper, retuned):
        for mode in LINEARISED_CONTROL_MODES:
            a_mat, _ = closed_loop_matrix(plant, point, config, mode)
            assert least_stable(a_mat, NEUTRAL_PER_S).real < -0.05, (config.poles, mode)


def test_measurement_matches_the_ground_truth_in_the_turn_entry():
    """Measurement.from_sensors on the motorcycle: roll, yaw rate = ground truth; roll rate = d(roll)/dt."""
    plant, rider = make_plant()(CFG.plant_config), load_scenario(CFG.scenario)
    ctl = controller_for(CFG, "moving_ref", None)
    dt, rolls, rates, yaw_err, roll_err = CFG.control_dt_s, [], [], [], []
    for _ in range(int(3.0 / dt)):
        m, truth = measurement_of(plant.sensors()), plant.ground_truth()
        rolls.append(truth.roll_rad)
        rates.append(m.roll_rate_rad_s)
        roll_err.append(m.roll_rad - truth.roll_rad)
        yaw_err.append(m.yaw_rate_rad_s - truth.yaw_rate_rad_s)
        torques = ctl.step(m, rider.demand(plant.time_s)).torques
        for _ in range(round(dt / CFG.physics_dt_s)):
            plant.step(CFG.physics_dt_s, torques)
    derivative = np.gradient(np.array(rolls), dt)[1:-1]
    assert np.max(np.abs(roll_err)) < 1e-12 and np.max(np.abs(yaw_err)) < 1e-12
    assert np.max(np.abs(np.array(rates)[1:-1] - derivative)) < 0.02 * np.max(np.abs(derivative))
