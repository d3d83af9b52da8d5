"""RollController.step as CasADi symbols: the twin compiled by controller_codegen (``make setup``).

One call maps (state, input, parameters) to (next state, output) with the layouts of
rw_controller_node.compiled_controller; it computes what RollController.step does, in the same
order of operations (so the compiled controller agrees to rounding, tests/test_compiled_controller.py),
and selects with ``if_else`` where the Python branches: the throw's phases, the modes, the
pole-scale bisection (eq. 13 under saturation, its 20 halvings unrolled), the actuator limits
and the non-finite input's safe output. Build time only: needs CasADi.
"""

from __future__ import annotations

import casadi as ca

from rw_contract import faults
from rw_controller_node import compiled_controller as cc
from rw_controller_node.feedback_linearization import BISECTION_STEPS
from rw_controller_node.throw import THROW_BLEND, THROW_CLOSED_LOOP, THROW_INACTIVE, THROW_OPEN_LOOP

DOUBLE_MAX = 1.7976931348623157e308   # |x| <= this: x is finite (x - x would simplify to 0)


def _where(cond, a, b):
    return ca.if_else(cond, a, b)


def _clip(x, lo, hi):
    return ca.fmin(ca.fmax(x, lo), hi)


class _Vector:
    """Named entries of one SX vector (a layout of compiled_controller)."""

    def __init__(self, sx: ca.SX, layout: tuple[str, ...]) -> None:
        self.sx, self.index = sx, {n: k for k, n in enumerate(layout)}

    def __getitem__(self, name: str):
        return self.sx[self.index[name]]


def _lag(value, target, tau, dt):
    """FirstOrderLag.update: value + (1 - exp(-max(dt, 0) / tau)) (target - value)."""
    return value + (1.0 - ca.exp(-ca.fmax(dt, 0.0) / tau)) * (target - value)


def _steady_lean(speed, yaw_rate, g):
    """moving_reference.steady_lean_rad (eq. 20)."""
    return -ca.atan(speed * yaw_rate / g)


class _Law:
    """feedback_linearization.control_torque at one state: sigma, L_f^3 h, L_g L_f^2 h (eqs. 10-11).

    None of them depends on the gains, so the pole-scale bisection re-evaluates only
    ``torque(scale)`` and ``virtual_input(scale)`` (eqs. 13-14 with scaled_gains).
    """

    def __init__(self, p: _Vector, roll, roll_rate, wheel_speed, ref, g, ref_rate, ref_accel) -> None:
        mlg = p["mass_height"] * g
        x1 = roll - ref
        x2 = roll_rate - ref_rate
        s, c = ca.sin(x1), ca.cos(x1)
        self.sigma = (p["pivot_inertia"] * x2 + p["wheel_inertia"] * wheel_speed, mlg * s, mlg * c * x2)
        ratio = p["wheel_inertia"] / p["det_d"]
        self.lf3h = -mlg * s * x2 ** 2 + mlg ** 2 * ratio * c * s - mlg * c * ref_accel
        self.singular = ca.logic_not(c >= p["singular_cos_min"])
        self.lglf2h = _where(self.singular, -p["wheel_inertia"] / p["det_d"] * mlg * p["singular_cos_min"],
                             -ratio * mlg * c)
        self.p = p

    def virtual_input(self, scale):
        """The virtual input u = -k(scale) sigma (eq. 14), k_i scaled by scale^(4-i), N m/s^2."""
        p, sigma = self.p, self.sigma
        return -(p["k1"] * scale ** 3 * sigma[0] + p["k2"] * scale ** 2 * sigma[1]
                 + p["k3"] * scale * sigma[2])

    def torque(self, scale):
        """(u - L_f^3 h) / (L_g L_f^2 h) (eq. 13), N m."""
        return (self.virtual_input(scale) - self.lf3h) / self.lglf2h


def _pole_scale(torque_at, limit, min_scale):
    """feedback_linearization.pole_scale_within, its halvings unrolled."""
    lo, hi = min_scale, 1.0
    for _ in range(BISECTION_STEPS):
        mid = 0.5 * (lo + hi)
        fits = ca.fabs(torque_at(mid)) <= limit
        lo, hi = _where(fits, mid, lo), _where(fits, hi, mid)
    scale = _where(ca.fabs(torque_at(min_scale)) > limit, min_scale, lo)
    return _where(ca.fabs(torque_at(1.0)) <= limit, 1.0, scale)


def _fade(x: _Vector, name: str, blend, time_s, value, switched):
    """SwitchFade.apply: (output, offset, switch time)."""
    offset = _where(switched, x[f"{name}_last"] - value, x[f"{name}_offset"])
    switch_s = _where(switched, time_s, x[f"{name}_switch_s"])
    fade = ca.fmax(0.0, 1.0 - (time_s - switch_s) / blend)
    return value + offset * fade, offset, switch_s


def _power_cap(p: _Vector, wheel_speed):
    """|torque| the power limit allows at ``wheel_speed`` (infinite at rest), N m."""
    return _where(wheel_speed != 0.0, p["power_limit"] / ca.fabs(wheel_speed), ca.inf)


def _actuator(p: _Vector, last, demand, wheel_speed, dt):
    """ReactionWheelActuator.apply: (torque sent, FAULT_* bits)."""
    tau = _where(ca.fabs(demand) <= DOUBLE_MAX, demand, 0.0)
    spin = ca.logic_and(ca.fabs(wheel_speed) >= p["wheel_speed_limit"], tau * wheel_speed > 0.0)
    tau = _where(spin, 0.0, tau)
    cap = _power_cap(p, wheel_speed)
    power = ca.fabs(tau) > cap
    tau = _where(power, ca.copysign(cap, tau), tau)
    torque = ca.fabs(tau) > p["torque_limit"]
    tau = _where(torque, ca.copysign(p["torque_limit"], tau), tau)
    step = p["slew_limit"] * ca.fmax(dt, 0.0)
    slew = ca.fabs(tau - last) > step
    tau = _where(slew, last + ca.copysign(step, tau - last), tau)
    bits = (_where(spin, faults.WHEEL_SPEED_LIMIT, 0) + _where(power, faults.POWER_LIMIT, 0)
            + _where(torque, faults.TORQUE_LIMIT, 0) + _where(slew, faults.SLEW_LIMIT, 0))
    return tau, bits


def _pid(p: _Vector, name: str, integral, error, error_rate, dt):
    """Pid.update: (output, next integral)."""
    kp, ki, kd, limit = p[f"{name}_kp"], p[f"{name}_ki"], p[f"{name}_kd"], p[f"{name}_limit"]
    unlimited = kp * error + ki * integral + kd * error_rate
    out = _clip(unlimited, -limit, limit)
    saturated = out != unlimited
    integrate = ca.logic_and(ki > 0.0, ca.logic_not(ca.logic_and(saturated, error * unlimited > 0.0)))
    bound = limit / ki
    return out, _where(integrate, _clip(integral + error * dt, -bound, bound), integral)


def step(x_sx: ca.SX, i_sx: ca.SX, p_sx: ca.SX) -> tuple[ca.SX, ca.SX]:
    """(next state, output) of one RollController.step (layouts STATE, INPUT, PARAMS, OUTPUT)."""
    x, i, p = _Vector(x_sx, cc.STATE), _Vector(i_sx, cc.INPUT), _Vector(p_sx, cc.PARAMS)
    nx = {name: x[name] for name in cc.STATE}
    t = i["time_s"]
    dt = _where(x["has_last"] > 0.5, ca.fmax(t - x["last_time_s"], 0.0), 0.0)
    nx["has_last"], nx["last_time_s"] = 1.0, t
    finite = 1                                                    # controller._finite
    for name in cc.MEASURED:
        finite = ca.logic_and(finite, ca.fabs(i[name]) <= DOUBLE_MAX)
    roll, roll_rate, yaw_rate = i["roll_rad"], i["roll_rate_rad_s"], i["yaw_rate_rad_s"]
    speed, wheel_speed = i["forward_speed_m_s"], i["reaction_wheel_speed_rad_s"]
    mode = i["mode"]
    is_throw = mode == cc.MODE_CODES["moving_ref_throw"]

    # _reference: the lagged steady lean, the throw's plan (kept current in every mode)
    g0 = p["gravity"]
    lagged = _lag(x["reference"], _steady_lean(speed, yaw_rate, g0), p["reference_tau_s"], dt)
    predicted = _steady_lean(speed, speed * i["steer_angle_demand_rad"] * ca.cos(p["caster_rad"])
                             / p["wheelbase_m"], g0)
    rate = _where(dt > 0.0, _lag(x["predicted_rate"], (predicted - x["last_predicted"]) / dt,
                                 p["rate_filter_s"], dt), x["predicted_rate"])
    measured = _steady_lean(speed, yaw_rate, g0)
    correction = _lag(x["correction"], measured - predicted, p["correction_tau_s"], dt)
    target = predicted + correction + p["lead_s"] * rate
    has_target_lag = p["target_tau_s"] > 0.0
    target_lag = _where(has_target_lag, _lag(x["plan_target"], target, p["target_tau_s"], dt),
                        x["plan_target"])
    target = _where(has_target_lag, target_lag, target)
    w = p["plan_omega_rad_s"]
    accel = w * w * (target - x["plan_ref"]) - 2.0 * w * x["plan_rate"]
    plan_rate = x["plan_rate"] + accel * dt
    plan_ref = x["plan_ref"] + plan_rate * dt
    zero_ref, gain_scheduled = mode == cc.MODE_CODES["zero_ref"], mode == cc.MODE_CODES["gain_scheduled"]
    ref = _where(zero_ref, 0.0, _where(is_throw, plan_ref, lagged))
    ref_rate = _where(is_throw, plan_rate, 0.0)
    ref_accel = _where(is_throw, accel, 0.0)
    g = _where(gain_scheduled, g0 / ca.cos(lagged), g0) * (1.0 - p["camber_slope"])

    # the law (eqs. 11-14), slowed when the actuator cannot give its torque
    available = ca.fmin(p["torque_limit"], _power_cap(p, wheel_speed))   # actuator.available_n_m

    law = _Law(p, roll, roll_rate, wheel_speed, ref, g, ref_rate, ref_accel)
    scale = _where(ca.fabs(law.torque(1.0)) > available,
                   _pole_scale(law.torque, available, p["min_pole_scale"]), 1.0)
    law_n_m, sigma, u, singular = law.torque(scale), law.sigma, law.virtual_input(scale), law.singular

    # Throw.update
    phase_time = x["phase_time_s"] + dt
    armed, base, phase = x["armed"] > 0.5, x["base_rad"], x["phase"]
    trigger = ca.logic_and(armed, ca.fabs(predicted - base) > p["trigger_rad"])
    rearm = ca.logic_and(ca.logic_and(ca.logic_not(armed), phase == THROW_CLOSED_LOOP),
                         ca.fabs(rate) < p["rearm_rate_rad_s"])
    phase = _where(trigger, THROW_OPEN_LOOP, phase)
    phase_time = _where(trigger, 0.0, phase_time)
    base = _where(rearm, predicted, base)
    armed = _where(trigger, 0.0, _where(rearm, 1.0, x["armed"]))
    open_loop_n_m = -(p["pivot_inertia"] - p["wheel_inertia"]) * accel
    in_open = ca.logic_and(is_throw, phase == THROW_OPEN_LOOP)      # inactive: no anchoring either
    open_ends = ca.logic_and(in_open, phase_time >= p["open_loop_s"])
    plan_ref = _where(open_ends, roll, plan_ref)                  # the closed loop starts on the state
    plan_rate = _where(open_ends, roll_rate, plan_rate)
    phase = _where(open_ends, THROW_BLEND, phase)
    phase_time = _where(open_ends, 0.0, phase_time)
    blend_x = _clip(phase_time / p["blend_s"], 0.0, 1.0)
    weight = blend_x * blend_x * (3.0 - 2.0 * blend_x)
    in_blend = ca.logic_and(phase == THROW_BLEND, weight < 1.0)
    blend_ends = ca.logic_and(phase == THROW_BLEND, ca.logic_not(weight < 1.0))
    phase = _where(blend_ends, THROW_CLOSED_LOOP, phase)
    phase_time = _where(blend_ends, 0.0, phase_time)
    thrown = _where(ca.logic_and(in_open, ca.logic_not(open_ends)), open_loop_n_m,
                    _where(in_blend, (1.0 - weight) * open_loop_n_m + weight * law_n_m, law_n_m))
    tau = _where(is_throw, thrown, law_n_m)
    throw = {"phase": _where(is_throw, phase, THROW_INACTIVE), "phase_time_s": _where(is_throw, phase_time,
                                                                                         x["phase_time_s"]),
             "armed": _where(is_throw, armed, x["armed"]), "base_rad": _where(is_throw, base, x["base_rad"]),
             "plan_ref": plan_ref, "plan_rate": plan_rate, "plan_accel": accel}

    # mode switch fade, actuator limits
    switched = x["switch_pending"] > 0.5
    tau, torque_offset, torque_switch_s = _fade(x, "torque_fade", p["mode_blend_s"], t, tau, switched)
    sent, bits = _actuator(p, x["actuator_last"], tau, wheel_speed, dt)
    bits = bits + _where(singular, faults.SINGULAR, 0)

    # Throw.steer_demand_rad, the steer PID (or the rider's torque), the speed PI
    rider = i["steer_angle_demand_rad"]
    w2 = p["mass_height"] * g0 / (p["pivot_inertia"] - p["wheel_inertia"])
    wanted_lean = plan_ref - accel / w2
    slope = -speed ** 2 * ca.cos(p["caster_rad"]) / (p["wheelbase_m"] * g0)
    counter = p["countersteer_gain"] * (wanted_lean - measured) / slope
    shaped = ca.logic_and(ca.logic_and(is_throw, p["countersteer_gain"] != 0.0), speed != 0.0)
    wanted = _where(shaped, rider + _clip(counter, -p["countersteer_limit_rad"], p["countersteer_limit_rad"]),
                    rider)
    wanted, steer_offset, steer_switch_s = _fade(x, "steer_fade", p["mode_blend_s"], t, wanted, switched)
    direct = i["steer_torque_direct"] > 0.5
    pid_steer, steer_integral = _pid(p, "steer", x["steer_integral"], wanted - i["steer_angle_rad"],
                                     -i["steer_rate_rad_s"], dt)
    steer = _where(direct, i["steer_torque_demand_n_m"], pid_steer)
    steer_integral = _where(direct, x["steer_integral"], steer_integral)
    drive, speed_integral = _pid(p, "speed", x["speed_integral"], i["speed_demand_m_s"] - speed, 0.0, dt)

    run = {"reference": lagged, "predicted_rate": rate, "last_predicted": predicted, "correction": correction,
           "plan_target": target_lag, "measured_rad": measured, **throw,
           "torque_fade_last": tau, "torque_fade_offset": torque_offset,
           "torque_fade_switch_s": torque_switch_s, "steer_fade_last": wanted,
           "steer_fade_offset": steer_offset, "steer_fade_switch_s": steer_switch_s,
           "switch_pending": 0.0, "steer_integral": steer_integral, "speed_integral": speed_integral,
           "actuator_last": sent}
    # _safe_output: a non-finite measurement slews the torque to zero and changes nothing else
    safe_sent, safe_bits = _actuator(p, x["actuator_last"], 0.0, 0.0, dt)
    safe = {"actuator_last": safe_sent, "torque_fade_last": 0.0}
    for name in cc.STATE:
        if name in run:
            nx[name] = _where(finite, run[name], safe.get(name, x[name]))
    out = {"reaction_wheel_n_m": _where(finite, sent, safe_sent), "steer_n_m": _where(finite, steer, 0.0),
           "drive_n_m": _where(finite, drive, 0.0), "throw_phase": _where(finite, throw["phase"], 0.0),
           "roll_reference_rad": _where(finite, ref, 0.0), "sigma1": _where(finite, sigma[0], 0.0),
           "sigma2": _where(finite, sigma[1], 0.0), "sigma3": _where(finite, sigma[2], 0.0),
           "virtual_input": _where(finite, u, 0.0), "torque_demand_n_m": _where(finite, tau, 0.0),
           "power_w": _where(finite, sent * wheel_speed, 0.0),
           "faults": _where(finite, bits, safe_bits + faults.NONFINITE_INPUT)}
    return ca.vertcat(*(nx[n] for n in cc.STATE)), ca.vertcat(*(out[n] for n in cc.OUTPUT))
