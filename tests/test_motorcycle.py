"""The 12-DOF motorcycle plant against physics: loads, conservation, reactions, turns.

Every expected value comes from physics or from the parameter file through independent
formulas (moment balance, rigid-body momentum, centripetal balance), never from earlier
outputs of the plant.
"""

import dataclasses
import math

import numpy as np
import pinocchio as pin
import pytest
from scipy.optimize import brentq, least_squares

from rw_contract.signals import ActuatorTorques, euler_zyx
from rw_sim_node.motorcycle import MotorcyclePlant, PlantOptions
from rw_sim_node.plant_reference import ErrorCase, integrator_error, standstill_slip
from rw_description.vehicle_params import load_vehicle

DT_S = 0.001


@pytest.fixture(scope="module")
def options():
    return PlantOptions.from_config()


@pytest.fixture(scope="module")
def params(options):
    return load_vehicle(options.vehicle_path)


@pytest.fixture(scope="module")
def plant(params, options):
    return MotorcyclePlant(params, options)


def free_flight_plant(params, options, *, preload=True):
    """No gravity, no tyres, no dampers or drag: a free multibody with conservative springs."""
    fork = dataclasses.replace(params.fork, damping_n_s_m=0.0)
    rear = dataclasses.replace(params.rear_suspension, damping_n_m_s_rad=0.0)
    if not preload:
        fork = dataclasses.replace(fork, preload_n=0.0)
        rear = dataclasses.replace(rear, preload_n_m=0.0)
    free = dataclasses.replace(params, gravity_m_s2=0.0, steering_damper_n_m_s_rad=0.0,
                               drag_area_m2=0.0, fork=fork, rear_suspension=rear)
    return MotorcyclePlant(free, dataclasses.replace(options, tyres_enabled=False, integrator="rk4"))


# ----------------------------------------------------------------------------- statics


def test_model_has_the_paper_degrees_of_freedom(plant, params):
    assert (plant.model.nq, plant.model.nv) == (13, 12)
    total = sum(inertia.mass for inertia in plant.model.inertias)
    assert total == pytest.approx(params.total_mass_kg(with_reaction_wheel=True), rel=1e-12)
    com = pin.centerOfMass(plant.model, plant.data, plant.mm.neutral())
    assert com == pytest.approx(params.total_com_m(with_reaction_wheel=True), abs=1e-12)


def test_static_loads_sum_to_weight_and_split_by_com(plant, params):
    plant.reset(speed_m_s=0.0)
    gt = plant.ground_truth()
    front, rear = gt.front_tyre.normal_load_n, gt.rear_tyre.normal_load_n
    weight = params.total_mass_kg(with_reaction_wheel=True) * params.gravity_m_s2
    assert front + rear == pytest.approx(weight, rel=1e-6)
    # moment balance about the rear contact with the settled geometry
    com_x = pin.centerOfMass(plant.model, plant.data, plant.q)[0]
    x_r, x_f = gt.rear_tyre.contact_point_m[0], gt.front_tyre.contact_point_m[0]
    assert front == pytest.approx(weight * (com_x - x_r) / (x_f - x_r), rel=1e-6)
    # and the nominal-trim split of the parameter file, within 1 %
    nominal_front, nominal_rear = params.static_loads_n()
    assert front == pytest.approx(nominal_front, rel=0.01)
    assert rear == pytest.approx(nominal_rear, rel=0.01)


def test_reset_settles_so_a_run_starts_without_a_bounce(plant, params):
    plant.reset(speed_m_s=20.0)
    q0, _, _ = plant.get_state()
    s = plant.sensors()
    # at rest in the vertical: the accelerometer reads +g along the body's up axis
    assert np.linalg.norm(s.linear_acceleration_m_s2) == pytest.approx(params.gravity_m_s2, rel=1e-6)
    torques = ActuatorTorques(drive_n_m=plant.trim_drive_n_m)
    for _ in range(500):
        plant.step(DT_S, torques)
    iq = plant.mm.iq
    for joint in ("fork", "swingarm"):
        assert abs(plant.q[iq[joint]] - q0[iq[joint]]) < 1e-6
    assert abs(plant.q[2] - q0[2]) < 1e-6
    assert plant.forward_speed_m_s() == pytest.approx(20.0, abs=1e-4)


def test_at_rest_the_tyres_do_not_slip(plant):
    """Upright at rest for 1 s with the configured integrator at 1 ms: no slip limit cycle."""
    assert standstill_slip(plant, plant.options.integrator, DT_S) < 1e-6


def test_wheel_in_the_air_carries_no_load_and_the_body_falls_at_g(plant, params):
    q = plant.configuration(z_m=0.5)
    plant.set_state(q, np.zeros(plant.model.nv))
    gt = plant.ground_truth()
    assert gt.front_tyre.normal_load_n == 0.0 and not gt.front_tyre.in_contact
    assert gt.rear_tyre.normal_load_n == 0.0 and not gt.rear_tyre.in_contact
    _, a, _ = plant.derivative(plant.q, plant.v, plant.z, ActuatorTorques())
    data = plant.data
    pin.centerOfMass(plant.model, data, plant.q, plant.v, a)
    assert data.acom[0] == pytest.approx([0.0, 0.0, -params.gravity_m_s2], abs=1e-9)


@pytest.mark.parametrize("backend", ["compiled", "pinocchio"])
def test_the_com_acceleration_by_newton_is_pinocchios(params, options, backend):
    """Gravity plus tyre and drag forces over the mass (both readouts' formula) = pin.centerOfMass's."""
    plant = MotorcyclePlant(params, dataclasses.replace(options, backend=backend))
    assert plant.backend == backend
    q, v, z = plant.get_state()
    v[3] += 0.3
    v[plant.mm.iv["steer"]] += 0.8
    v[plant.mm.iv["fork"]] -= 0.2
    plant.set_state(q, v, z)
    torques = ActuatorTorques(reaction_wheel_n_m=25.0, steer_n_m=-3.0, drive_n_m=40.0)
    plant.step(0.001, torques)
    newton = plant.ground_truth().lateral_acceleration_m_s2
    _, a, _ = plant.derivative(plant.q, plant.v, plant.z, torques)
    data = plant.data
    pin.centerOfMass(plant.model, data, plant.q, plant.v, a)
    rot = plant._views.base_rotation
    yx, yy = rot[0, 1], rot[1, 1]
    lateral = (data.acom[0][0] * yx + data.acom[0][1] * yy) / np.hypot(yx, yy)
    assert abs(newton) > 0.1 and newton == pytest.approx(lateral, rel=1e-10, abs=1e-10)


# ----------------------------------------------------------------------------- free flight


def _invariants(p):
    kinetic, potential = p.energies_j()
    momentum = pin.computeCentroidalMomentum(p.model, p.data, p.q, p.v)
    return kinetic + potential, momentum.angular.copy(), momentum.linear.copy()


def test_free_flight_conserves_energy_and_momentum(params, options):
    """Gravity, tyres, dampers, drag and preloads off (springs stay off their stops); RK4 at 0.25 ms."""
    p = free_flight_plant(params, options, preload=False)
    q = p.configuration(0.0, 0.0, 1.0, 0.1, 0.05, 0.2, steer=0.1, fork=0.01, swingarm=0.02)
    v = np.array([5.0, 0.3, -0.2, 0.5, -0.3, 0.4, 1.0, 0.5, 60.0, -0.4, 55.0, 300.0])
    p.set_state(q, v)
    e0, l0, p0 = _invariants(p)
    for _ in range(40000):
        p.step(0.00025, ActuatorTorques())
    e1, l1, p1 = _invariants(p)
    assert abs(e1 - e0) / abs(e0) < 1e-6
    assert np.linalg.norm(l1 - l0) / np.linalg.norm(l0) < 1e-6
    assert np.linalg.norm(p1 - p0) / np.linalg.norm(p0) < 1e-6


def test_reaction_wheel_torque_reacts_equal_and_opposite_on_the_body(params, options):
    p = free_flight_plant(params, options, preload=False)
    p.set_state(p.configuration(z_m=1.0), np.zeros(p.model.nv))
    torque, duration = 10.0, 0.2
    for _ in range(round(duration / DT_S)):
        p.step(DT_S, ActuatorTorques(reaction_wheel_n_m=torque))
    impulse = torque * duration
    _, total, _ = _invariants(p)
    rotor = p.reaction_wheel_momentum_n_m_s()
    assert np.linalg.norm(total) < 1e-9 * impulse              # nothing external
    assert rotor[0] == pytest.approx(impulse, rel=1e-3)        # the wheel gets +tau t about x
    assert (total - rotor)[0] == pytest.approx(-impulse, rel=1e-3)   # the body the opposite
    # body rates from the parameter file's own inertia (parallel-axis sums, not Pinocchio):
    # (I_total - I_w x x^T) omega = -tau t x
    inertia = params.total_inertia_about_com_kg_m2(with_reaction_wheel=True)
    inertia[0, 0] -= params.reaction_wheel.inertia_kg_m2[0]
    expected = np.linalg.solve(inertia, [-impulse, 0.0, 0.0])
    assert p.v[3] == pytest.approx(expected[0], rel=0.01)
    # the yaw that the products of inertia couple in; looser, as the free steer turns the front
    # assembly relative to the frame (a rigid-body formula cannot see that)
    assert p.v[5] == pytest.approx(expected[2], rel=0.1)


# ----------------------------------------------------------------------------- steady turns


def run_turn(plant, speed_m_s, steer_rad, rw_speed_rad_s, duration_s=10.0, ramp_s=2.0):
    """Ramp the steer and hold it and the speed; a reaction-wheel PD on roll whose reference
    drifts toward zero mean wheel torque (the paper's steady state, section 2.2)."""
    params = plant.params
    m = params.total_mass_kg(with_reaction_wheel=True)
    h = params.total_com_m(with_reaction_wheel=True)[2]
    gravity_stiffness = m * params.gravity_m_s2 * h
    kp, kd, t_ref = 2.5 * gravity_stiffness, 800.0, 0.5
    plant.reset(speed_m_s=speed_m_s, reaction_wheel_speed_rad_s=rw_speed_rad_s)
    reference = 0.0
    for _ in range(round(duration_s / DT_S)):
        s = plant.sensors()
        roll, _, _ = euler_zyx(s.orientation_xyzw)
        steer, steer_rate = s.joint_positions[0], s.joint_velocities[0]
        demand = steer_rad * min(1.0, plant.time_s / ramp_s)
        tau_rw = kp * (roll - reference) + kd * s.angular_velocity_rad_s[0]
        reference -= DT_S * tau_rw / (kp * t_ref)
        plant.step(DT_S, ActuatorTorques(
            reaction_wheel_n_m=tau_rw, steer_n_m=3000.0 * (demand - steer) - 60.0 * steer_rate,
            drive_n_m=plant.trim_drive_n_m + 200.0 * (speed_m_s - s.forward_speed_m_s)))
    return plant.ground_truth(), tau_rw


@pytest.fixture(scope="module")
def turn(plant):
    """A settled left turn at 20 m/s, 0.8 deg steer (the paper's manoeuvre, section 3.3)."""
    gt, tau_rw = run_turn(plant, 20.0, math.radians(0.8), 0.0)
    return plant, gt, tau_rw, plant.get_state(), plant.torques


def test_steady_turn_settles_at_the_lean_that_balances_gravity_and_centripetal_load(turn):
    plant, gt, tau_rw, (q, v, z), torques = turn
    plant.set_state(q, v, z)
    params = plant.params
    assert abs(tau_rw) < 1.0                       # settled: the wheel no longer holds the lean
    speed, r = plant.forward_speed_m_s(), gt.yaw_rate_rad_s
    assert r > 0.05 and gt.roll_rad < -0.05        # a left turn, leaning left (REP-103)
    simple = math.atan(-speed * r / params.gravity_m_s2)
    # wheel spin momenta H turning at r need an extra roll moment r H: tan(roll) = -(U r / g)(1 + H / (m U h))
    iv = plant.mm.iv
    spin = (params.front_wheel.inertia_kg_m2[1] * v[iv["front_wheel"]]
            + params.rear_wheel.inertia_kg_m2[1] * v[iv["rear_wheel"]])
    m = params.total_mass_kg(with_reaction_wheel=True)
    h = params.total_com_m(with_reaction_wheel=True)[2]
    with_gyro = math.atan(-speed * r / params.gravity_m_s2 * (1.0 + spin / (m * speed * h)))
    assert gt.roll_rad == pytest.approx(with_gyro, rel=0.02)
    assert gt.roll_rad == pytest.approx(simple, rel=0.04)
    assert gt.lateral_acceleration_m_s2 == pytest.approx(speed * r, rel=0.02)
    # the accelerometer near the CoM: gravity plus centripetal load, along the leaned body's z
    f = np.array(plant.sensors().linear_acceleration_m_s2)
    assert np.linalg.norm(f) == pytest.approx(math.hypot(params.gravity_m_s2, speed * r), rel=0.01)
    assert abs(f[1]) < 0.02 * np.linalg.norm(f)


def test_toroidal_tyres_lean_further_by_what_the_crown_radius_explains(params, options):
    """Rolling on crowns of radius rho, the vehicle pivots about a line rho above the road:
    the CoM offset (h - rho) sin(roll) over its height rho + (h - rho) cos(roll) must give the
    balanced tan = U r / g (1 + H / (m U h)); rho from the two crowns at the CoM's position."""
    plant = MotorcyclePlant(params, dataclasses.replace(options, geometry="toroidal"))
    gt, tau_rw = run_turn(plant, 20.0, math.radians(0.8), 0.0)
    assert abs(tau_rw) < 1.0
    speed, r = plant.forward_speed_m_s(), gt.yaw_rate_rad_s
    iv = plant.mm.iv
    spin = (params.front_wheel.inertia_kg_m2[1] * plant.v[iv["front_wheel"]]
            + params.rear_wheel.inertia_kg_m2[1] * plant.v[iv["rear_wheel"]])
    m = params.total_mass_kg(with_reaction_wheel=True)
    com_x, _, h = params.total_com_m(with_reaction_wheel=True)
    balance = speed * r / params.gravity_m_s2 * (1.0 + spin / (m * speed * h))
    front, rear = plant.wheels[0].crown_radius_m, plant.wheels[1].crown_radius_m
    rho = rear + (front - rear) * com_x / params.wheelbase_m()
    lean = brentq(lambda phi: (h - rho) * math.sin(phi) / (rho + (h - rho) * math.cos(phi)) - balance,
                  0.0, 1.5)
    assert gt.roll_rad == pytest.approx(-lean, rel=0.025)
    assert abs(gt.roll_rad + math.atan(balance)) > 0.05 * abs(gt.roll_rad)   # the crowns matter


def test_lateral_relaxation_leaves_the_steady_turn_unchanged(params, options, turn):
    """A first-order slip lag changes transients only: the settled turn is the same."""
    _, gt, _, _, _ = turn
    relaxed = MotorcyclePlant(params, dataclasses.replace(options, lateral_relaxation=True))
    lagged, tau_rw = run_turn(relaxed, 20.0, math.radians(0.8), 0.0)
    assert abs(tau_rw) < 1.0
    assert lagged.roll_rad == pytest.approx(gt.roll_rad, rel=0.01)
    assert lagged.yaw_rate_rad_s == pytest.approx(gt.yaw_rate_rad_s, rel=0.01)
    assert relaxed.z[0] == pytest.approx(lagged.front_tyre.slip_angle_rad)   # the lag state drives the tyre
    assert abs(relaxed.z[0]) > 1e-3


def settle_in_plane(plant, q, v, z, torques):
    """Re-balance height, pitch (about the road's lateral axis), fork and swing arm at fixed
    roll, yaw, world velocities and joint rates, as a steady turn needs: no vertical momentum
    change, the rate of change of the centroidal angular momentum about the road's lateral
    axis equal to r z x L (L turning with the yaw rate r), no fork or swing-arm acceleration."""
    x0, y0, z0 = q[0:3]
    roll, pitch, yaw = euler_zyx(q[3:7])
    rot0 = pin.Quaternion(q[6], q[3], q[4], q[5]).toRotationMatrix()
    lin_w, ang_w = rot0 @ v[0:3], rot0 @ v[3:6]
    iq, iv = plant.mm.iq, plant.mm.iv
    lateral = np.array([-math.sin(yaw), math.cos(yaw), 0.0])
    model, data = plant.model, plant.data

    def state(x):
        qq = plant.configuration(x0, y0, z0 + x[0], roll, pitch + x[1], yaw,
                                 **{n: q[iq[n]] for n in iq})
        qq[iq["fork"]] += x[2]
        qq[iq["swingarm"]] += x[3]
        rot = pin.Quaternion(qq[6], qq[3], qq[4], qq[5]).toRotationMatrix()
        vv = v.copy()
        vv[0:3], vv[3:6] = rot.T @ lin_w, rot.T @ ang_w
        return qq, vv

    def residual(x):
        qq, vv = state(x)
        _, a, _ = plant.derivative(qq, vv, z, torques)
        momentum = pin.computeCentroidalMomentum(model, data, qq, vv).angular.copy()
        rate = pin.computeCentroidalMomentumTimeVariation(model, data, qq, vv, a)
        turning = np.cross([0.0, 0.0, ang_w[2]], momentum)
        return [rate.linear[2], (rate.angular - turning) @ lateral, a[iv["fork"]], a[iv["swingarm"]]]

    sol = least_squares(residual, np.zeros(4), xtol=1e-14, ftol=1e-14, gtol=1e-14)
    plant.set_state(*state(sol.x), z)
    return plant.ground_truth()


def tyre_moment_about_com(plant, gt):
    """Total moment of both tyres' road forces and moments about the CoM, world axes, N m."""
    com = pin.centerOfMass(plant.model, plant.data, plant.q)
    total = np.zeros(3)
    for name, tyre in (("front_wheel", gt.front_tyre), ("rear_wheel", gt.rear_tyre)):
        ax, ay, _ = plant.data.oMi[plant.mm.joint_id[name]].rotation[:, 1]
        x_c = np.array([ay, -ax, 0.0]) / math.hypot(ax, ay)       # TyreState contact frame
        axes = np.array([x_c, [-x_c[1], x_c[0], 0.0], [0.0, 0.0, 1.0]]).T
        force, moment = axes @ tyre.force_n, axes @ tyre.moment_n_m
        total += np.cross(np.array(tyre.contact_point_m) - com, force) + moment
    return total


def test_reaction_wheel_gyroscopic_pitch_moment_shifts_load_front_to_rear(turn):
    plant, gt, _, (q, v, z), torques = turn
    k = plant.mm.iv["reaction_wheel"]
    w = v[k]
    assert w > 5000.0                              # the lean-in left the wheel spinning fast
    _, _, yaw = euler_zyx(q[3:7])
    lateral = np.array([-math.sin(yaw), math.cos(yaw), 0.0])
    cases = []
    for spin in (w, 0.0):
        v_case = v.copy()
        v_case[k] = spin
        g = settle_in_plane(plant, q, v_case, z, torques)
        cases.append((g.front_tyre.normal_load_n, g.rear_tyre.normal_load_n,
                      tyre_moment_about_com(plant, g) @ lateral))
    (f1, r1, m1), (f0, r0, m0) = cases
    # d(H)/dt = r z x (I_w w x) = r I_w w y: the tyres must supply that moment about the road's
    # lateral axis, so the front unloads by about r w I_w / wheelbase and the rear loads by as much
    gyro = gt.yaw_rate_rad_s * w * plant.params.reaction_wheel.inertia_kg_m2[0]
    about = gyro / plant.params.wheelbase_m()
    assert f1 - f0 == pytest.approx(-about, rel=0.1)
    assert r1 - r0 == pytest.approx(about, rel=0.1)
    # exactly: the tyres' moment about the CoM changes by r w I_w (Euler's law); the rest of the
    # load change is the pitch it causes (CoM over the contacts), the paper's "small differences
    # in pitch-angle" (section 3.3)
    assert m1 - m0 == pytest.approx(gyro, rel=0.01)


# ----------------------------------------------------------------------------- integrator


def test_fixed_step_integrator_error_against_tight_reference(plant):
    """The configured integrator at 1 ms vs DOP853 (rtol 1e-10) on rw_studies/config/bench.yaml's case.

    Measured figures: `make bench` (plant_step_over_aba.per_integrator), docs/plant.md.
    """
    case = ErrorCase.from_config()
    dq, dv = integrator_error(plant, case, plant.options.integrator, DT_S)
    assert dq < 1e-6 and dv < 1e-5
    # the one-stage alternative at the same step is orders of magnitude worse
    dq_euler, dv_euler = integrator_error(plant, case, "semi_implicit_euler", DT_S)
    assert dq_euler > 100.0 * dq and dv_euler > 100.0 * dv


@pytest.mark.parametrize("geometry", ["disc", "toroidal"])
def test_contact_point_of_a_leaned_wheel_just_touching_the_road(params, options, geometry):
    """Leaning right by phi, the contact lies left of the wheel centre: disc, the rim circle's
    lowest point, R sin(phi); torus, below the crown circle's centre, (R - rho) sin(phi)."""
    p = MotorcyclePlant(params, dataclasses.replace(options, geometry=geometry))
    wheel = p.wheels[1]                                # rear: its axle is the body's y axis
    radius, rho = wheel.radius_m, wheel.crown_radius_m
    roll = 0.5
    centre_z = params.rear_wheel_centre_m[1]
    touching = radius * math.cos(roll) if geometry == "disc" else (radius - rho) * math.cos(roll) + rho
    # rotate about the rear wheel centre, then lift so the chosen surface just touches the road
    q = p.configuration(0.0, centre_z * math.sin(roll), touching - centre_z * math.cos(roll), roll)
    p.set_state(q, np.zeros(p.model.nv))
    tyre = p.ground_truth().rear_tyre
    side = radius if geometry == "disc" else radius - rho
    assert tyre.penetration_m == pytest.approx(0.0, abs=1e-12)
    assert tyre.contact_point_m[1] == pytest.approx(side * math.sin(roll), abs=1e-12)
    assert tyre.contact_point_m[2] == pytest.approx(0.0, abs=1e-12)
    assert tyre.camber_rad == pytest.approx(roll, abs=1e-12)


def test_the_simulator_can_build_and_read_the_plant():
    """The simulator's factory builds it from its config; readouts carry the contract's names."""
    from rw_sim_node.plants import make_plant

    plant = make_plant("motorcycle", "package://rw_sim_node/config/motorcycle_plant.yaml")
    assert plant.name == "motorcycle" and plant.time_s == 0.0
    plant.step(DT_S, ActuatorTorques(drive_n_m=plant.trim_drive_n_m))
    s, gt = plant.sensors(), plant.ground_truth()
    assert s.time_s == gt.time_s == pytest.approx(DT_S)
    assert set(s.joint_names) == {"steer", "front_wheel", "rear_wheel", "reaction_wheel", "fork", "swingarm"}
    assert len(gt.position_names) == len(gt.positions) == 13
    assert len(gt.velocity_names) == len(gt.velocities) == 12
    assert gt.front_tyre.in_contact and gt.rear_tyre.in_contact


def test_readouts_between_steps_leave_the_dynamics_unchanged(params, options):
    """Reading sensors and ground truth before each step (whose force evaluation the step reuses)
    gives exactly the trajectory of stepping without readouts, and derivative() is pure: the same
    state gives the same rates after other states were evaluated (no stale cached kinematics)."""
    read, blind = MotorcyclePlant(params, options), MotorcyclePlant(params, options)
    for i in range(200):
        torques = ActuatorTorques(reaction_wheel_n_m=20.0 * math.sin(0.05 * i), steer_n_m=2.0,
                                  drive_n_m=read.trim_drive_n_m)
        read.sensors()
        read.ground_truth()
        read.step(DT_S, torques)
        blind.step(DT_S, torques)
    np.testing.assert_array_equal(read.q, blind.q)
    np.testing.assert_array_equal(read.v, blind.v)
    q, v, z = read.get_state()
    _, a_here, _ = read.derivative(q, v, z, torques)
    blind.derivative(*MotorcyclePlant(params, options).get_state(), torques)   # another state in between
    _, a_after, _ = blind.derivative(q, v, z, torques)
    np.testing.assert_array_equal(a_here, a_after)
    assert np.max(np.abs(a_here)) > 0.0


