"""The 12-DOF nonlinear motorcycle plant (paper section 3) on Pinocchio.

Forward dynamics come from Pinocchio (``pin.aba``, one call per stage); tyre forces enter
as external forces on the wheel bodies (``pin.Force`` in each wheel joint's local frame),
suspension, steering damper and actuator torques as joint torques. The reaction-wheel motor
torque acts on the rotor joint, so the body gets the opposite torque through the joint.
Flat road z = 0. REP-103 axes (x forward, y left, z up), see motorcycle_model.

Tyre contact (paper section 3.2): ``disc`` takes the lowest point of the wheel disc (wheel
centre + R times the in-plane unit vector pointing most downward, moving with steer and
roll); ``toroidal`` the lowest point of a torus of crown radius rho. The normal load is
stiffness * penetration + damping * penetration rate, never pulling (zero at lift-off).
Slips: kappa = -V_sx / |V_x|, alpha = atan(-V_y / |V_x|) (positive for a contact velocity
to the right of the heading, force to the left), camber gamma = asin(a_z) of the spin axis
a (positive leaning right, like roll); |V_x| is floored at ``min_longitudinal_slip_speed_m_s``
in kappa and at ``min_slip_speed_m_s`` in alpha.
Optional first-order lateral relaxation: sigma d(alpha')/dt = |V_x| (alpha - alpha').

State: q (13, Pinocchio, quaternion x y z w), v (12, base velocity in base_link, then joint
rates), z (2, lagged slip angles front/rear, rad). Fixed-step integration with the torques
held over a step: semi-implicit Euler, RK2 (midpoint) or RK4 on the Lie group through
``pin.integrate`` (package://rw_sim_node/config/motorcycle_plant.yaml).
"""

from __future__ import annotations

import math
import operator
import os
import sys
from dataclasses import dataclass

import numpy as np
import pinocchio as pin
from scipy.optimize import least_squares

from rw_common.config import ConfigError, load_yaml
from rw_common.generated_code import LibraryMissing
from rw_contract.signals import ActuatorTorques, euler_zyx, quaternion_from_euler_zyx
from rw_sim_node import compiled_plant
from rw_sim_node.motorcycle_model import JOINT_NAMES, MotorcycleModel, build_model
from rw_contract.readout import GroundTruthReadout, SensorReadout, TyreReadout
from rw_description.vehicle_params import VehicleParams, load_vehicle

DEFAULT_PATH = "package://rw_sim_node/config/motorcycle_plant.yaml"
INTEGRATORS = ("semi_implicit_euler", "rk2", "rk3", "rk4")
GEOMETRIES = ("disc", "toroidal")
BACKENDS = ("compiled", "pinocchio")
FRONT, REAR = 0, 1


# ----------------------------------------------------------------------------- options

@dataclass(frozen=True)
class PlantOptions:
    """Integrator, contact and start options of package://rw_sim_node/config/motorcycle_plant.yaml."""

    vehicle_path: str
    backend: str = "compiled"
    integrator: str = "rk4"
    substeps: int = 1
    geometry: str = "disc"
    tyres_enabled: bool = True
    lateral_relaxation: bool = False
    min_slip_speed_m_s: float = 1.0
    min_longitudinal_slip_speed_m_s: float = 1.0
    imu_position_m: tuple[float, float, float] = (0.0, 0.0, 0.0)
    initial_speed_m_s: float = 20.0
    settle_tolerance: float = 1e-9

    @staticmethod
    def from_config(path: str | os.PathLike = DEFAULT_PATH) -> PlantOptions:
        """Read and validate ``path``."""
        root = load_yaml(path)
        integ = root.section("integrator")
        contact = root.section("contact")
        imu = root.section("imu")
        init = root.section("initial_state")
        opts = PlantOptions(
            vehicle_path=root.text("vehicle_path"),
            backend=root.choice("backend", BACKENDS),
            integrator=integ.choice("method", INTEGRATORS),
            substeps=integ.integer("substeps", 1, 100),
            geometry=contact.choice("geometry", GEOMETRIES),
            tyres_enabled=contact.flag("tyres_enabled"),
            lateral_relaxation=contact.flag("lateral_relaxation"),
            min_slip_speed_m_s=contact.number("min_slip_speed_m_s", 0.0, 10.0, open_lo=True),
            min_longitudinal_slip_speed_m_s=contact.number("min_longitudinal_slip_speed_m_s", 0.0, 10.0,
                                                           open_lo=True),
            imu_position_m=imu.vector("position_m", 3, -5.0, 5.0),
            initial_speed_m_s=init.number("speed_m_s", 0.0, 100.0),
            settle_tolerance=init.number("settle_tolerance", 0.0, 1e-3, open_lo=True),
        )
        for sec in (integ, contact, imu, init, root):
            sec.finish()
        return opts


# ----------------------------------------------------------------------------- contact

_LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
_ZERO6 = (0.0,) * 6
_NO_CONTACT = (0.0,) * 17
_NO_CONTACTS = (_NO_CONTACT, _NO_CONTACT)
_KAPPA, _VX, _RADIUS, _ENERGY = 10, 14, 15, 16   # indices in a raw contact tuple (see _tyre)
_WARNED: list[bool] = []                          # the compiled backend's absence is told once per process


def tyre_readout(raw: tuple) -> TyreReadout:
    """A TyreReadout (rw_interfaces/TyreState) from a raw contact tuple of MotorcyclePlant._tyre."""
    fz = raw[5]
    return TyreReadout(contact_point_m=tuple(raw[0:3]), force_n=tuple(raw[3:6]), moment_n_m=tuple(raw[6:9]),
                       normal_load_n=fz, longitudinal_slip=raw[10], slip_angle_rad=raw[11],
                       camber_rad=raw[13], penetration_m=raw[9], in_contact=fz > 0.0)


@dataclass(frozen=True)
class _Wheel:
    joint: int          # Pinocchio joint of the wheel (origin = wheel centre, local y = axle)
    iv: int             # index of its spin rate in v
    tyre: object        # rw_sim_node.tyre model
    radius_m: float
    crown_radius_m: float
    stiffness_n_m: float
    damping_n_s_m: float


class _DataViews:
    """NumPy views into Pinocchio's model data and external forces, bound once at construction.

    Pinocchio updates ``data.oMi`` and ``data.v`` in place (forwardKinematics, aba) and the
    views alias that memory, so reading them costs no binding call; writing a force view
    writes the ``pin.Force`` that aba reads. Valid as long as ``data`` and ``fext`` live.
    """

    def __init__(self, model, data, fext, wheels, root: int, rotor: int | None) -> None:
        """Views of both wheels' placements and forces, the base and the rotor (None: no rotor)."""
        self.wheel_rotation = tuple(data.oMi[w.joint].rotation for w in wheels)
        self.wheel_centre = tuple(data.oMi[w.joint].translation for w in wheels)
        self.wheel_force = tuple(fext[w.joint].vector for w in wheels)
        self.base_force = fext[root].vector
        self.base_rotation = data.oMi[root].rotation
        self.rotor_rotation = None if rotor is None else data.oMi[rotor].rotation
        self.rotor_angular_velocity = None if rotor is None else data.v[rotor].angular


# ----------------------------------------------------------------------------- plant

class MotorcyclePlant:
    """The motorcycle as a Plant (rw_contract.readout.Plant); see module docstring."""

    name = "motorcycle"

    def __init__(self, params: VehicleParams, options: PlantOptions,
                 tyres: tuple[object, object] | None = None) -> None:
        """Build the model from ``params``; ``tyres`` (front, rear) default to the vehicle's files."""
        self.params = params
        self.options = options
        self.mm: MotorcycleModel = build_model(params)
        self.model = self.mm.model
        self.data = self.model.createData()
        if tyres is None:
            from rw_sim_node.tyre import load_tyre
            tyres = (load_tyre(params.front_tyre_path),
                     load_tyre(params.rear_tyre_path))
        if options.lateral_relaxation:
            for tyre in tyres:
                if not tyre.has_relaxation:
                    raise ConfigError(f"contact.lateral_relaxation = true needs a relaxation length, "
                                      f"but tyre {tyre.name!r} has no relaxation section; "
                                      f"allowed: false for this vehicle")
        self.wheels = (self._wheel("front_wheel", tyres[0]), self._wheel("rear_wheel", tyres[1]))
        self._fext = pin.StdVec_Force()
        for _ in range(self.model.njoints):
            self._fext.append(pin.Force.Zero())
        self._tau = np.zeros(self.model.nv)
        self._imu_frame = self.model.addFrame(pin.Frame(
            "imu", self.mm.joint_id["root"], 0, pin.SE3(np.eye(3), np.asarray(options.imu_position_m)),
            pin.FrameType.OP_FRAME))
        self.data = self.model.createData()
        self._iv = self.mm.iv
        self._iq = self.mm.iq
        self._jv = (self._iv["steer"], self._iv.get("reaction_wheel"), self._iv["rear_wheel"])
        # (q index, v index, suspension_force law) of each suspension joint built (none if rigid)
        laws = {"fork": _fork_law(params.fork), "swingarm": _rear_law(params.rear_suspension)}
        self._suspensions = tuple((self._iq[name], self._iv[name], law) for name, law in laws.items()
                                  if name in self._iq)
        self._root = self.mm.joint_id["root"]
        self._external_joints = tuple(self.mm.joint_id[n] for n in ("front_wheel", "rear_wheel", "root"))
        self._total_mass_kg = sum(self.model.inertias[j].mass for j in range(1, self.model.njoints))
        self._joint_q = operator.itemgetter(*(self._iq[n] for n in self.mm.joints))   # list -> tuple
        self._joint_v = operator.itemgetter(*(self._iv[n] for n in self.mm.joints))
        self._rw_joint = self.mm.joint_id.get("reaction_wheel")          # None: the vehicle has no rotor
        self._rw_inertia = (None if self._rw_joint is None      # about its CoM, local axes
                            else self.model.inertias[self._rw_joint].inertia.copy())
        self._disc = options.geometry == "disc"
        self._relaxation = options.lateral_relaxation
        self._min_slip_speed = options.min_slip_speed_m_s
        self._min_long_slip_speed = options.min_longitudinal_slip_speed_m_s
        self._steer_damping = params.steering_damper_n_m_s_rad
        com = tuple(float(c) for c in params.total_com_m(with_reaction_wheel=True))
        self._drag_point_m = com            # drag acts at the total CoM (no centre of pressure data)
        self._drag_k = 0.5 * params.air_density_kg_m3 * params.drag_area_m2
        self._tyres_enabled = options.tyres_enabled
        self._views = _DataViews(self.model, self.data, self._fext, self.wheels, self._root, self._rw_joint)
        self.time_s = 0.0
        self.q = self.mm.neutral()
        self.v = np.zeros(self.model.nv)
        self.z = np.zeros(2)
        self.torques = ActuatorTorques()
        self.trim_drive_n_m = 0.0
        self._cache: tuple | None = None
        self._forces_here: np.ndarray | None = None   # lag rates when fext holds this state's forces
        self._compiled = self._compiled_backend()
        self.backend = "compiled" if self._compiled is not None else "pinocchio"
        self.reset(speed_m_s=options.initial_speed_m_s)

    def _compiled_backend(self) -> compiled_plant.CompiledDynamics | None:
        """The generated step and readout for backend ``compiled`` (None: Pinocchio steps the plant).

        Without a current library (no gcc at setup, or stale), or for a vehicle whose joints are
        not the full set the library is generated for (a rigid suspension, no rotor: the Whipple
        benchmark), the plant says so once on stderr and runs on Pinocchio: same results, slower
        (docs/plant.md "Backends").
        """
        if self.options.backend != "compiled":
            return None
        try:
            if self.mm.joints != JOINT_NAMES:
                raise LibraryMissing(
                    f"the library is generated for the joints {list(JOINT_NAMES)}; vehicle "
                    f"{self.params.name!r} has {list(self.mm.joints)}")
            lib = compiled_plant.load_library(self.model)
        except LibraryMissing as exc:
            if not _WARNED:
                _WARNED.append(True)
                print(f"motorcycle plant: backend compiled unavailable, running on Pinocchio: {exc}",
                      file=sys.stderr, flush=True)
            return None
        return compiled_plant.CompiledDynamics(lib, compiled_plant.pack_parameters(
            self.model, self.wheels, self.params, self.options, self.options.imu_position_m))

    @staticmethod
    def from_config(plant_yaml: str | os.PathLike = DEFAULT_PATH,
                    vehicle_yaml: str | os.PathLike | None = None) -> MotorcyclePlant:
        """A plant from a plant file, e.g. rw_sim_node/config/motorcycle_plant.yaml (or ``vehicle_yaml``)."""
        options = PlantOptions.from_config(plant_yaml)
        params = load_vehicle(vehicle_yaml or options.vehicle_path)
        return MotorcyclePlant(params, options)

    def _wheel(self, name: str, tyre: object) -> _Wheel:
        return _Wheel(joint=self.mm.joint_id[name], iv=self.mm.iv[name], tyre=tyre,
                      radius_m=tyre.radius_m, crown_radius_m=tyre.crown_radius_m,
                      stiffness_n_m=tyre.radial_stiffness_n_m,
                      damping_n_s_m=tyre.radial_damping_n_s_m)

    # ------------------------------------------------------------------ dynamics

    def derivative(self, q: np.ndarray, v: np.ndarray, z: np.ndarray,
                   torques: ActuatorTorques) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Pure state derivative: (v, a, dz/dt) at (q, v, z) with ``torques`` (no plant state changes).

        ``a`` (12) is dv/dt in Pinocchio's convention (base part: spatial acceleration in
        base_link); q advances as pin.integrate(model, q, v dt).
        """
        a, zdot, _ = self._evaluate(q, v, z, torques)
        return v, a, zdot

    def _evaluate(self, q, v, z, torques):
        """Accelerations, lag rates and the raw contact tuples (see _tyre) of both wheels."""
        model, data = self.model, self.data
        self._forces_here = None
        pin.forwardKinematics(model, data, q, v)
        contacts, v_list = _NO_CONTACTS, v.tolist()
        if self._tyres_enabled:
            rate_front, front = self._tyre(FRONT, v_list, z[0])
            rate_rear, rear = self._tyre(REAR, v_list, z[1])
            zdot = np.array((rate_front, rate_rear))
            contacts = (front, rear)
        else:
            zdot = np.zeros(2)
        if self._drag_k > 0.0:
            self._drag(v_list)
        return pin.aba(model, data, q, v, self._joint_torques(q, v, torques), self._fext), zdot, contacts

    def _joint_torques(self, q, v, torques: ActuatorTorques) -> np.ndarray:
        """Generalised joint torques: actuators, steering damper, suspension (springs, dampers, stops).

        A vehicle without a rotor ignores the reaction-wheel torque (there is no motor).
        """
        v_steer, v_rw, v_dr = self._jv
        tau = self._tau
        tau[v_steer] = torques.steer_n_m - self._steer_damping * v[v_steer]
        if v_rw is not None:
            tau[v_rw] = torques.reaction_wheel_n_m
        tau[v_dr] = torques.drive_n_m
        for i_q, i_v, law in self._suspensions:
            tau[i_v] = -suspension_force(float(q[i_q]), float(v[i_v]), *law)
        return tau

    def _drag(self, v: list[float]) -> None:
        """Aerodynamic drag -0.5 rho CdA |u| u at the total CoM, written into the main body's local force.

        ``v`` is the velocity as a list (base twist in base_link first).
        """
        rx, ry, rz = self._drag_point_m
        vx, vy, vz, wx, wy, wz = v[0:6]
        ux, uy, uz = vx + wy * rz - wz * ry, vy + wz * rx - wx * rz, vz + wx * ry - wy * rx
        k = -self._drag_k * math.sqrt(ux * ux + uy * uy + uz * uz)
        fx, fy, fz = k * ux, k * uy, k * uz
        self._views.base_force[:] = (fx, fy, fz, ry * fz - rz * fy, rz * fx - rx * fz, rx * fy - ry * fx)

    def _tyre(self, index: int, v: list[float], lag_alpha: float) -> tuple[float, tuple]:
        """Contact geometry, slips and tyre forces of wheel ``index`` (scalar math, world axes).

        Needs the forward kinematics of the state in self.data; ``v`` is the velocity as a
        list. Writes the road force on the wheel (local joint frame, about the wheel centre)
        into its external force and returns (lag-state rate, contact tuple) with the contact
        tuple (px, py, pz, fx, fy, fz, mx, my, mz, penetration, kappa, alpha, alpha_ss,
        gamma, V_x, rolling radius, spring energy) in the contact frame of
        rw_interfaces/TyreState.
        """
        wheel, views = self.wheels[index], self._views
        (r00, r01, r02), (r10, r11, r12), (r20, r21, r22) = views.wheel_rotation[index].tolist()
        cx, cy, cz = views.wheel_centre[index].tolist()
        dcx, dcy, dcz, wx, wy, wz = pin.getVelocity(self.model, self.data, wheel.joint, _LWA).vector.tolist()
        spin = v[wheel.iv]
        ax, ay, az = r01, r11, r21                       # spin axis (left), world
        s = math.sqrt(ax * ax + ay * ay)                 # = cos(gamma)
        xcx, xcy = ay / s, -ax / s                       # heading on the road (x_c); y_c = (-xcy, xcx, 0)
        az_dot = wx * ay - wy * ax                       # (omega x a)_z
        s_dot = -az * az_dot / s
        dx, dy, dz = -az * xcy, az * xcx, -s             # in-plane unit vector pointing most downward
        if self._disc:
            reach = cz / s                               # centre to road along d
            pen = wheel.radius_m - reach
            pen_dot = -dcz / s + cz * s_dot / (s * s)
            rx, ry, rz = reach * dx, reach * dy, reach * dz
        else:
            lever = wheel.radius_m - wheel.crown_radius_m
            height = cz - lever * s                      # crown-circle centre above the road
            pen = wheel.crown_radius_m - height
            pen_dot = -(dcz - lever * s_dot)
            rx, ry, rz = lever * dx, lever * dy, lever * dz - height
        px, py, pz = cx + rx, cy + ry, cz + rz
        gamma = math.atan2(az, s)
        # carrier (non-spinning) velocity at the contact point: c' + (omega - spin a) x r
        ox, oy, oz = wx - spin * ax, wy - spin * ay, wz - spin * az
        vpx, vpy = dcx + oy * rz - oz * ry, dcy + oz * rx - ox * rz
        vx = vpx * xcx + vpy * xcy
        vy = -vpx * xcy + vpy * xcx
        v_slip_x = vx + spin * ((ay * rz - az * ry) * xcx + (az * rx - ax * rz) * xcy)
        kappa = -v_slip_x / max(abs(vx), self._min_long_slip_speed)
        alpha_ss = math.atan(-vy / max(abs(vx), self._min_slip_speed))
        alpha, lag_rate = alpha_ss, 0.0
        fz = wheel.stiffness_n_m * pen + wheel.damping_n_s_m * pen_dot if pen > 0.0 else 0.0
        if self._relaxation:
            alpha = lag_alpha
            sigma = wheel.tyre.relaxation_length_m(max(fz, 0.0), abs(vx))
            lag_rate = abs(vx) * (alpha_ss - lag_alpha) / sigma
        radius = math.sqrt(rx * rx + ry * ry + rz * rz)
        energy = 0.5 * wheel.stiffness_n_m * pen * pen if pen > 0.0 else 0.0
        out = views.wheel_force[index]
        if fz <= 0.0:
            out[:] = _ZERO6
            return lag_rate, (px, py, pz, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, max(pen, 0.0), kappa, alpha,
                              alpha_ss, gamma, vx, radius, energy)
        fx, fy, mx, my, mz = wheel.tyre.forces(fz, kappa, alpha, gamma)
        gx, gy, gz = fx * xcx - fy * xcy, fx * xcy + fy * xcx, fz            # world force
        tx = ry * gz - rz * gy + mx * xcx - my * xcy                          # world torque about the centre
        ty = rz * gx - rx * gz + mx * xcy + my * xcx
        tz = rx * gy - ry * gx + mz
        out[:] = (r00 * gx + r10 * gy + r20 * gz, r01 * gx + r11 * gy + r21 * gz,
                  r02 * gx + r12 * gy + r22 * gz, r00 * tx + r10 * ty + r20 * tz,
                  r01 * tx + r11 * ty + r21 * tz, r02 * tx + r12 * ty + r22 * tz)
        return lag_rate, (px, py, pz, fx, fy, fz, mx, my, mz, pen, kappa, alpha, alpha_ss, gamma, vx,
                          radius, energy)

    # ------------------------------------------------------------------ integration

    def step(self, dt_s: float, torques: ActuatorTorques) -> None:
        """Advance by dt_s (split into the configured substeps) with ``torques`` held."""
        if self._compiled is not None:
            self._compiled_advance(dt_s, torques, 1, False)
            return
        self.torques = torques
        h = dt_s / self.options.substeps
        method = self.options.integrator
        for _ in range(self.options.substeps):
            if method == "rk4":
                self._rk4(h, torques)
            elif method == "rk3":
                self._rk3(h, torques)
            elif method == "rk2":
                self._rk2(h, torques)
            else:
                self._semi_implicit_euler(h, torques)
            self._forces_here = None
        self.time_s += dt_s
        self._cache = None

    def advance(self, dt_s: float, torques: ActuatorTorques, steps: int) -> None:
        """``steps`` calls of step(dt_s, torques); the same states and time_s.

        The in-process loop advances a control period so. On the compiled backend it is one
        call of the library that also evaluates the loop block the loop samples next
        (loop_readout) and the carry of the next period's first stage (docs/plant.md "Backends").
        """
        if self._compiled is None:
            for _ in range(steps):
                self.step(dt_s, torques)
            return
        self._compiled_advance(dt_s, torques, steps, True)

    def _compiled_advance(self, dt_s: float, torques: ActuatorTorques, steps: int, readout: bool) -> None:
        """``steps`` periods of dt_s on the compiled backend, the readout with them if ``readout``."""
        compiled = self._compiled
        self.torques = torques
        substeps = self.options.substeps
        compiled.set_torques(torques.reaction_wheel_n_m, torques.steer_n_m, torques.drive_n_m)
        compiled.step(self.options.integrator, dt_s / substeps, steps * substeps, readout)
        self.q, self.v, self.z = compiled.views()
        for _ in range(steps):
            self.time_s += dt_s
        self._cache = None

    def period_calls(self, dt_s: float, steps: int) -> compiled_plant.PeriodCalls | None:
        """What a loop in C needs to make advance(dt_s, torques, steps) calls; None on Pinocchio.

        rw_studies.compiled_loop sets ``torques``, calls ``calls[current]`` and flips
        ``current`` by ``flip`` each period, reads the loop block from ``loop``; then
        periods_done().
        """
        compiled = self._compiled
        if compiled is None:
            return None
        count = steps * self.options.substeps
        self.loop_readout()            # the first sample's block, at the torques held now
        calls = compiled.period_calls(self.options.integrator, dt_s / self.options.substeps, count)
        return compiled_plant.PeriodCalls(calls, compiled.torques, compiled.loop, compiled.current, count % 2)

    def periods_done(self, current: int, torques: ActuatorTorques, time_s: float) -> None:
        """After a loop in C: the state in buffer ``current``, ``torques`` the last held, at time_s (s)."""
        self._compiled.adopt(current)
        self.q, self.v, self.z = self._compiled.views()
        self.torques, self.time_s, self._cache = torques, time_s, None

    def _first_stage(self, torques):
        """Accelerations and lag rates at the current state.

        Reuses the road and drag forces of a readout evaluated at this very state (they do
        not depend on the torques), so a readout before each step costs no extra tyre call.
        """
        if self._forces_here is None:
            a, zdot, _ = self._evaluate(self.q, self.v, self.z, torques)
            return a, zdot
        tau = self._joint_torques(self.q, self.v, torques)
        return pin.aba(self.model, self.data, self.q, self.v, tau, self._fext), self._forces_here

    def _semi_implicit_euler(self, h, torques):
        a, zdot = self._first_stage(torques)
        self.v = self.v + h * a
        self.q = pin.integrate(self.model, self.q, h * self.v)
        if self._relaxation:
            self.z = self.z + h * zdot

    # rk2, rk3 and rk4 are written out rather than run from one Butcher-tableau loop: that
    # loop gave the same results (errors vs DOP853 equal to 7 digits) but cost 8 % more per
    # step (110 against 101 us, docs/plant.md "Integration").
    def _rk2(self, h, torques):
        model, q, v, z = self.model, self.q, self.v, self.z
        relax = self._relaxation
        a1, z1 = self._first_stage(torques)
        v2 = v + 0.5 * h * a1
        a2, z2, _ = self._evaluate(pin.integrate(model, q, 0.5 * h * v), v2,
                                   z + 0.5 * h * z1 if relax else z, torques)
        self.q = pin.integrate(model, q, h * v2)
        self.v = v + h * a2
        if relax:
            self.z = z + h * z2

    def _rk3(self, h, torques):
        """Kutta's third-order method: stages at t, t + h/2 (k1) and t + h (2 k2 - k1), weights 1 4 1 / 6."""
        model, q, v, z = self.model, self.q, self.v, self.z
        relax = self._relaxation
        half = 0.5 * h
        a1, z1 = self._first_stage(torques)
        v2 = v + half * a1
        a2, z2, _ = self._evaluate(pin.integrate(model, q, half * v), v2,
                                   z + half * z1 if relax else z, torques)
        v3 = v + h * (2.0 * a2 - a1)
        a3, z3, _ = self._evaluate(pin.integrate(model, q, h * (2.0 * v2 - v)), v3,
                                   z + h * (2.0 * z2 - z1) if relax else z, torques)
        sixth = h / 6.0
        self.q = pin.integrate(model, q, sixth * (v + 4.0 * v2 + v3))
        self.v = v + sixth * (a1 + 4.0 * a2 + a3)
        if relax:
            self.z = z + sixth * (z1 + 4.0 * z2 + z3)

    def _rk4(self, h, torques):
        model, q, v, z = self.model, self.q, self.v, self.z
        relax = self._relaxation
        half = 0.5 * h
        a1, z1 = self._first_stage(torques)
        v2 = v + half * a1
        a2, z2, _ = self._evaluate(pin.integrate(model, q, half * v), v2,
                                   z + half * z1 if relax else z, torques)
        v3 = v + half * a2
        a3, z3, _ = self._evaluate(pin.integrate(model, q, half * v2), v3,
                                   z + half * z2 if relax else z, torques)
        v4 = v + h * a3
        a4, z4, _ = self._evaluate(pin.integrate(model, q, h * v3), v4,
                                   z + h * z3 if relax else z, torques)
        sixth = h / 6.0
        self.q = pin.integrate(model, q, sixth * (v + 2.0 * (v2 + v3) + v4))
        self.v = v + sixth * (a1 + 2.0 * (a2 + a3) + a4)
        if relax:
            self.z = z + sixth * (z1 + 2.0 * (z2 + z3) + z4)

    # ------------------------------------------------------------------ state access

    def get_state(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Copies of (q, v, z)."""
        return self.q.copy(), self.v.copy(), self.z.copy()

    def set_state(self, q: np.ndarray, v: np.ndarray, z: np.ndarray | None = None,
                  time_s: float | None = None) -> None:
        """Set the state (q is re-normalised on its quaternion)."""
        self.q = pin.normalize(self.model, np.asarray(q, dtype=float).copy())
        self.v = np.asarray(v, dtype=float).copy()
        self.z = np.zeros(2) if z is None else np.asarray(z, dtype=float).copy()
        if self._compiled is not None:
            self._compiled.set_state(self.q, self.v, self.z)
            self.q, self.v, self.z = self._compiled.views()
        if time_s is not None:
            self.time_s = time_s
        self._cache = None
        self._forces_here = None

    def configuration(self, x_m: float = 0.0, y_m: float = 0.0, z_m: float = 0.0,
                      roll_rad: float = 0.0, pitch_rad: float = 0.0, yaw_rad: float = 0.0,
                      **joints: float) -> np.ndarray:
        """A q from a base pose (Z-Y-X Euler angles) and joint positions by name."""
        q = self.mm.neutral()
        q[0:3] = (x_m, y_m, z_m)
        q[3:7] = quaternion_from_euler_zyx(roll_rad, pitch_rad, yaw_rad)
        for name, value in joints.items():
            q[self._iq[name]] = value
        return q

    def rolling_velocity(self, q: np.ndarray, speed_m_s: float,
                         yaw_rate_rad_s: float = 0.0) -> np.ndarray:
        """A v for rigid motion of the body at q (speed along the heading, yaw rate), wheels rolling.

        The base gets world velocity (U cos yaw, U sin yaw, 0) and world angular velocity
        (0, 0, r); each wheel spins so that its contact point has no longitudinal slip.
        """
        rot = pin.Quaternion(q[6], q[3], q[4], q[5]).toRotationMatrix()
        _, _, yaw = euler_zyx(q[3:7])
        v = np.zeros(self.model.nv)
        v[0:3] = rot.T @ np.array([speed_m_s * math.cos(yaw), speed_m_s * math.sin(yaw), 0.0])
        v[3:6] = rot.T @ np.array([0.0, 0.0, yaw_rate_rad_s])
        for _ in range(2):   # spin depends on the contact point's speed only, not on spin: one pass settles
            _, _, raw = self._evaluate(q, v, self.z, ActuatorTorques())
            for wheel, contact in zip(self.wheels, raw):
                if contact[_RADIUS] > 0.0:
                    ref = max(abs(contact[_VX]), self._min_long_slip_speed)
                    v[wheel.iv] -= contact[_KAPPA] * ref / contact[_RADIUS]
        return v

    def reset(self, speed_m_s: float | None = None, x_m: float = 0.0, y_m: float = 0.0,
              yaw_rad: float = 0.0, reaction_wheel_speed_rad_s: float = 0.0) -> None:
        """Upright straight running at ``speed_m_s`` with static sag (settled loads), time 0.

        Solves for base height, pitch, fork travel, swing-arm angle and the drive torque
        (stored as ``trim_drive_n_m``) that make the vertical, pitch, suspension and forward
        accelerations zero, with the wheels rolling without longitudinal slip.
        """
        speed = self.options.initial_speed_m_s if speed_m_s is None else speed_m_s
        self.z = np.zeros(2)

        iv = self._iv
        springs = tuple(n for n in ("fork", "swingarm") if n in iv)    # suspension joints built
        n = len(springs)

        def state(x):     # x = (height, pitch, *suspension, drive, front spin, rear spin offsets)
            q = self.configuration(x_m, y_m, x[0], 0.0, x[1], yaw_rad, **dict(zip(springs, x[2:2 + n])))
            v = self.rolling_velocity(q, speed)
            if "reaction_wheel" in iv:
                v[iv["reaction_wheel"]] = reaction_wheel_speed_rad_s
            v[iv["front_wheel"]] += x[n + 3]
            v[iv["rear_wheel"]] += x[n + 4]
            return q, v

        rows = [0, 2, 4, *(iv[s] for s in springs), iv["rear_wheel"], iv["front_wheel"]]

        def residual(x):
            q, v = state(x)
            a, _, _ = self._evaluate(q, v, self.z, ActuatorTorques(drive_n_m=x[n + 2]))
            return a[rows]

        sol = least_squares(residual, np.zeros(n + 5), xtol=self.options.settle_tolerance,
                            ftol=self.options.settle_tolerance, gtol=self.options.settle_tolerance)
        self.settle_residual = float(np.max(np.abs(sol.fun)))
        q, v = state(sol.x)
        self.trim_drive_n_m = float(sol.x[n + 2])
        self.torques = ActuatorTorques(drive_n_m=self.trim_drive_n_m)
        self.set_state(q, v, np.zeros(2), time_s=0.0)

    # ------------------------------------------------------------------ readouts

    def _current(self):
        """Evaluation at the current state with the last torques (cached until the next step)."""
        if self._cache is None and self._compiled is not None:
            self._cache = self._compiled_cache()
        if self._cache is None:
            model, data = self.model, self.data
            a, zdot, raw = self._evaluate(self.q, self.v, self.z, self.torques)
            pin.forwardKinematics(model, data, self.q, self.v, a)
            pin.updateFramePlacements(model, data)
            acc = pin.getFrameClassicalAcceleration(model, data, self._imu_frame, pin.LOCAL).linear.copy()
            rot = self._views.base_rotation.copy()
            rw_momentum = self._rw_momentum()
            kinetic = pin.computeKineticEnergy(model, data)
            gravity = pin.computePotentialEnergy(model, data)
            self._cache = (a, raw, acc, self._com_acceleration(), rw_momentum, kinetic, gravity, rot)
            self._forces_here = zdot
        return self._cache

    def _com_acceleration(self) -> np.ndarray:
        """Acceleration of the total CoM, world axes, m/s^2, by Newton's second law.

        Gravity plus the tyre and drag forces (this state's, in self._fext) over the total mass:
        the actuators, suspension and damper are internal and drop out. pin.centerOfMass at
        ACCELERATION gives the same to rounding (tests/test_motorcycle.py), and the compiled
        readout's loop block needs no accelerations so (symbolic_dynamics.com_acceleration).
        """
        force = np.zeros(3)
        for joint in self._external_joints:
            force = force + self.data.oMi[joint].rotation @ self._fext[joint].linear
        return self.model.gravity.linear + force / self._total_mass_kg

    def _compiled_cache(self) -> tuple:
        """_current's cache from the generated readout (compiled_plant.READOUT)."""
        t = self.torques
        self._compiled.set_torques(t.reaction_wheel_n_m, t.steer_n_m, t.drive_n_m)
        r = self._compiled.evaluate_readout().copy()
        part = {name: r[start:start + size] for name, (start, size) in compiled_plant.READOUT.items()}
        raw = (tuple(part["front"].tolist()), tuple(part["rear"].tolist()))
        return (part["a"], raw, part["imu_acc"], part["acom"], part["rw_momentum"], float(part["kinetic"][0]),
                float(part["gravity"][0]), part["rotation"].reshape(3, 3))

    def loop_readout(self) -> np.ndarray | None:
        """rw_contract.readout.LOOP_FIELDS at the current state from the generated loop readout.

        No readout objects are built; after advance() no call either (it evaluated the block).
        None on the Pinocchio backend (the loop then uses sensors() and ground_truth()).
        """
        if self._compiled is None:
            return None
        t = self.torques
        self._compiled.set_torques(t.reaction_wheel_n_m, t.steer_n_m, t.drive_n_m)
        return self._compiled.loop_block()

    def _rotation(self) -> np.ndarray:
        q = self.q
        return pin.Quaternion(q[6], q[3], q[4], q[5]).toRotationMatrix()

    def forward_speed_m_s(self) -> float:
        """Speed over ground of the base_link origin along the heading, m/s."""
        return self._forward_speed(self._rotation())

    def _forward_speed(self, rot: np.ndarray) -> float:
        """Forward speed with the base rotation ``rot`` (heading = body x projected on the road)."""
        (vx, vy, _), (hx, hy) = (rot @ self.v[0:3]).tolist(), rot[0:2, 0].tolist()
        norm = math.hypot(hx, hy)
        return (vx * hx + vy * hy) / norm

    def joint_readings(self) -> tuple[tuple[str, ...], tuple[float, ...], tuple[float, ...]]:
        """(names, positions, velocities) of the joints built, rw_interfaces/VehicleState names."""
        return self.mm.joints, self._joint_q(self.q.tolist()), self._joint_v(self.v.tolist())

    def sensors(self) -> SensorReadout:
        """IMU (attitude, body rates, specific force at the IMU point), joints, forward speed."""
        cache = self._current()
        acc, rot = cache[2], cache[7]
        g_body = self.params.gravity_m_s2 * rot[2]        # R^T (0, 0, g)
        names, pos, vel = self.joint_readings()
        return SensorReadout(
            time_s=self.time_s,
            orientation_xyzw=tuple(self.q[3:7].tolist()),
            angular_velocity_rad_s=tuple(self.v[3:6].tolist()),
            linear_acceleration_m_s2=tuple((acc + g_body).tolist()),
            joint_names=names, joint_positions=pos, joint_velocities=vel,
            forward_speed_m_s=self._forward_speed(rot))

    def energies_j(self) -> tuple[float, float]:
        """(kinetic, potential) energy, J; potential = gravity + suspension springs + tyre radial springs."""
        _, raw, _, _, _, kinetic, gravity, _ = self._current()
        springs = (sum(suspension_energy(self.q[i_q], law[0], *law[2:]) for i_q, _, law in self._suspensions)
                   + raw[FRONT][_ENERGY] + raw[REAR][_ENERGY])
        return float(kinetic), float(gravity + springs)

    def reaction_wheel_momentum_n_m_s(self) -> np.ndarray:
        """Angular momentum of the rotor about its CoM, world axes, N m s."""
        return self._current()[4].copy()

    def _rw_momentum(self) -> np.ndarray:
        """Rotor angular momentum from the kinematics in self.data (world axes; zero without a rotor)."""
        views = self._views
        if views.rotor_rotation is None:
            return np.zeros(3)
        return views.rotor_rotation @ (self._rw_inertia @ views.rotor_angular_velocity)   # CoM on the axis

    def ground_truth(self) -> GroundTruthReadout:
        """Simulator ground truth (rw_interfaces/GroundTruth)."""
        _, raw, _, acom, rw_momentum, _, _, rot = self._current()
        q, v = self.q.tolist(), self.v.tolist()
        roll, pitch, yaw = euler_zyx(q[3:7])
        p_, q_, r_ = v[3:6]
        yaw_rate = (q_ * math.sin(roll) + r_ * math.cos(roll)) / math.cos(pitch)
        (_, yx, _), (_, yy, _) = rot[0:2].tolist()       # base_link y, horizontal part
        ax, ay, _ = acom.tolist()
        kinetic, potential = self.energies_j()
        rw_speed = self.v[self._iv["reaction_wheel"]] if self._rw_joint is not None else 0.0
        return GroundTruthReadout(
            time_s=self.time_s, plant=self.name,
            position_names=self.mm.position_names, positions=tuple(q),
            velocity_names=self.mm.velocity_names, velocities=tuple(v),
            position_m=tuple(q[0:3]), orientation_xyzw=tuple(q[3:7]),
            linear_velocity_m_s=tuple(v[0:3]), angular_velocity_rad_s=tuple(v[3:6]),
            roll_rad=roll, pitch_rad=pitch, yaw_rad=yaw, yaw_rate_rad_s=float(yaw_rate),
            lateral_acceleration_m_s2=(ax * yx + ay * yy) / math.hypot(yx, yy),
            kinetic_energy_j=kinetic, potential_energy_j=potential,
            reaction_wheel_power_w=float(self.torques.reaction_wheel_n_m * rw_speed),
            reaction_wheel_momentum_n_m_s=tuple(rw_momentum.tolist()),
            front_tyre=tyre_readout(raw[FRONT]), rear_tyre=tyre_readout(raw[REAR]))


# ----------------------------------------------------------------------------- suspension

def _fork_law(fork) -> tuple[float, ...] | None:
    """suspension_force's parameters of the fork (None: rigid)."""
    return None if fork is None else (fork.stiffness_n_m, fork.damping_n_s_m, fork.preload_n,
                                      fork.travel_min_m, fork.travel_max_m, fork.stop_stiffness_n_m)


def _rear_law(rear) -> tuple[float, ...] | None:
    """suspension_force's parameters of the swing arm (None: rigid)."""
    return None if rear is None else (rear.stiffness_n_m_rad, rear.damping_n_m_s_rad, rear.preload_n_m,
                                      rear.angle_min_rad, rear.angle_max_rad, rear.stop_stiffness_n_m_rad)


def suspension_force(x: float, x_dot: float, stiffness: float, damping: float, preload: float,
                     x_min: float, x_max: float, stop_stiffness: float) -> float:
    """Spring + damper + end-stop force (or torque) opposing compression x (m or rad).

    preload + k x + c x' inside [x_min, x_max]; beyond a limit an extra stop_stiffness
    times the overshoot. Positive pushes toward extension.
    """
    force = preload + stiffness * x + damping * x_dot
    if x > x_max:
        force += stop_stiffness * (x - x_max)
    elif x < x_min:
        force += stop_stiffness * (x - x_min)
    return force


def suspension_energy(x: float, stiffness: float, preload: float, x_min: float, x_max: float,
                      stop_stiffness: float) -> float:
    """Potential energy of suspension_force's conservative part, zero at x = 0, J."""
    energy = preload * x + 0.5 * stiffness * x * x
    if x > x_max:
        energy += 0.5 * stop_stiffness * (x - x_max) ** 2
    elif x < x_min:
        energy += 0.5 * stop_stiffness * (x - x_min) ** 2
    return energy
