"""RollController compiled: the same step as generated C, for the in-process loop of the studies.

rw_controller_node.controller_codegen generates C for symbolic_controller.step (RollController.step
written in CasADi symbols) and gcc builds it into ``libroll_controller.so`` (``make setup``).
CompiledRollController holds the controller's state in a vector, packs ControllerConfig into
the parameter vector and calls the library once per step: the outputs agree with
RollController's to rounding (tests/test_compiled_controller.py), at a fraction of its cost
(``make bench``, plant_realtime_factor). The controller node runs it with ``controller_backend:
compiled`` (default: RollController). numpy and ctypes only at run time.

The library is looked up at ``$RW_CONTROLLER_LIBRARY``, else in rw_controller_node's share
directory (``share/rw_controller_node/compiled/``, through the ament index); one built from other
sources is refused as stale.
"""

from __future__ import annotations

import math
import pathlib
import sys

import numpy as np

from rw_common.generated_code import (GeneratedFunction, LibraryMissing, library_path, load_signed_library,
                                     source_signature)
from rw_contract import faults
from rw_contract.signals import ActuatorTorques, ControlOutput, Measurement, RiderDemand

LIBRARY_NAME = "libroll_controller.so"
LIBRARY_ENV = "RW_CONTROLLER_LIBRARY"
SOURCES = ("controller_codegen.py", "symbolic_controller.py")
"""Generator modules whose text the library's signature covers (with this module's layouts)."""
MODE_CODES = {"zero_ref": 0.0, "moving_ref": 1.0, "moving_ref_throw": 2.0, "gain_scheduled": 3.0}

STATE = ("has_last", "last_time_s", "reference", "predicted_rate", "last_predicted", "correction",
         "plan_target", "plan_ref", "plan_rate", "plan_accel", "measured_rad", "phase", "phase_time_s",
         "armed", "base_rad", "torque_fade_last", "torque_fade_offset", "torque_fade_switch_s",
         "steer_fade_last", "steer_fade_offset", "steer_fade_switch_s", "switch_pending",
         "steer_integral", "speed_integral", "actuator_last")
"""The controller's state: its clock, lags, the throw's plan and phase, fades, PID integrals, last torque."""
INPUT = ("time_s", "roll_rad", "pitch_rad", "roll_rate_rad_s", "yaw_rate_rad_s", "forward_speed_m_s",
         "reaction_wheel_speed_rad_s", "steer_angle_rad", "steer_rate_rad_s",
         "steer_angle_demand_rad", "steer_torque_demand_n_m", "steer_torque_direct", "speed_demand_m_s",
         "mode")
"""The step's input: the Measurement's fields in their order, the RiderDemand's, the mode's code."""
MEASURED = INPUT[1:9]
"""The Measurement fields that must be finite (RollController's _finite), in Measurement's order."""
PARAMS = ("gravity", "mass_height", "pivot_inertia", "wheel_inertia", "det_d", "k1", "k2", "k3",
          "singular_cos_min", "camber_slope", "reference_tau_s", "mode_blend_s", "min_pole_scale",
          "torque_limit", "slew_limit", "power_limit", "wheel_speed_limit",
          "steer_kp", "steer_ki", "steer_kd", "steer_limit",
          "speed_kp", "speed_ki", "speed_kd", "speed_limit",
          "wheelbase_m", "caster_rad", "trigger_rad", "open_loop_s", "blend_s", "plan_omega_rad_s", "lead_s",
          "correction_tau_s", "target_tau_s", "rate_filter_s", "rearm_rate_rad_s", "countersteer_gain",
          "countersteer_limit_rad")
"""ControllerConfig's numbers (pack_parameters), SI: m/s^2, kg m, kg m^2, kg^2 m^4, 1/s^n gains, s,
N m, N m/s, W, rad/s, the PID gains and limits in their own units, m, rad."""
OUTPUT = ("reaction_wheel_n_m", "steer_n_m", "drive_n_m", "throw_phase", "roll_reference_rad", "sigma1",
          "sigma2", "sigma3", "virtual_input", "torque_demand_n_m", "power_w", "faults")
"""ControlOutput's numbers: torques N m, THROW_* phase, roll reference rad, sigma of eq. (11)
(N m s, N m, N m/s), u of eq. (14) N m/s^2, torque demand N m, wheel power W, FAULT_* bits."""


def signature() -> str:
    """Hash of the generating sources and the layouts the library must carry."""
    here = pathlib.Path(__file__).resolve().parent
    return source_signature((STATE, INPUT, PARAMS, OUTPUT, MODE_CODES), (here / name for name in SOURCES))


def default_library_path() -> pathlib.Path:
    """$RW_CONTROLLER_LIBRARY, else share/rw_controller_node/compiled/libroll_controller.so (ament index)."""
    return library_path("rw_controller_node", LIBRARY_NAME, LIBRARY_ENV)


def load_library(path: pathlib.Path | None = None):
    """The compiled controller library (LibraryMissing when missing or stale)."""
    return load_signed_library(path or default_library_path(), "rw_controller_signature", signature(),
                               "python -m rw_controller_node.controller_codegen")


def pack_parameters(config) -> np.ndarray:
    """The parameter vector (PARAMS) of a ControllerConfig."""
    m, a, t = config.model, config.actuator, config.throw
    values = {
        "gravity": m.gravity_m_s2, "mass_height": m.total_mass_kg * m.com_height_m,
        "pivot_inertia": m.pivot_inertia_kg_m2, "wheel_inertia": m.wheel_inertia_kg_m2, "det_d": m.det_d,
        "k1": config.gains[0], "k2": config.gains[1], "k3": config.gains[2],
        "singular_cos_min": config.singular_cos_min, "camber_slope": config.camber_slope,
        "reference_tau_s": config.reference_tau_s, "mode_blend_s": config.mode_blend_s,
        "min_pole_scale": config.min_pole_scale, "torque_limit": a.torque_n_m, "slew_limit": a.slew_n_m_s,
        "power_limit": a.power_w, "wheel_speed_limit": a.wheel_speed_rad_s,
        **{f"{name}_{k}": getattr(gains, k if k != "limit" else "output_limit")
           for name, gains in (("steer", config.steer_pid), ("speed", config.speed_pi))
           for k in ("kp", "ki", "kd", "limit")},
        **{name: getattr(t, name) for name in PARAMS[PARAMS.index("wheelbase_m"):]}}
    return np.array([values[name] for name in PARAMS], dtype=float)


def initial_state() -> np.ndarray:
    """A controller at rest (RollController.__init__): no step yet, armed throw, no switch."""
    x = np.zeros(len(STATE))
    x[STATE.index("armed")] = 1.0
    x[STATE.index("torque_fade_switch_s")] = x[STATE.index("steer_fade_switch_s")] = -math.inf
    return x


class CompiledRollController:
    """RollController's ``step``, ``set_mode`` and ``mode`` on the generated step (one C call per step)."""

    def __init__(self, config, lib=None) -> None:
        """A controller at rest in ``config.mode``; ``lib`` the loaded library (default: load_library())."""
        lib = lib if lib is not None else load_library()
        self.config = config
        self.mode = config.mode
        self.params = pack_parameters(config)
        self.states = (initial_state(), np.zeros(len(STATE)))
        self.current = 0
        self.input = np.zeros(len(INPUT))
        self.output = np.zeros(len(OUTPUT))
        self._calls = tuple(GeneratedFunction(lib, "rw_controller_step",
                                              (self.states[k], self.input, self.params),
                                              (self.states[1 - k], self.output)) for k in (0, 1))
        self.input[INPUT.index("mode")] = MODE_CODES[self.mode]

    @staticmethod
    def from_config(path=None, mode: str | None = None, actuator_profile: str | None = None,
                    ) -> CompiledRollController:
        """From a controller file, as RollController.from_config."""
        from rw_controller_node.controller import DEFAULT_PATH, ControllerConfig
        config = ControllerConfig.from_config(path or DEFAULT_PATH, mode, actuator_profile)
        return CompiledRollController(config)

    def set_mode(self, mode: str) -> None:
        """Switch mode at the next step, bumplessly (RollController.set_mode)."""
        if mode not in MODE_CODES:
            raise ValueError(f"unknown controller mode {mode!r}; modes: {', '.join(MODE_CODES)}")
        if mode != self.mode:
            self.mode = mode
            self.input[INPUT.index("mode")] = MODE_CODES[mode]
            self.states[self.current][STATE.index("switch_pending")] = 1.0

    def step_values(self, time_s: float, measured, demand: RiderDemand) -> list[float]:
        """One control update from the Measurement's time (s) and its MEASURED fields; the OUTPUT values.

        The in-process loop calls this with its readout block, building no Measurement and no
        ControlOutput (rw_studies.closed_loop).
        """
        i = self.input
        i[0] = time_s
        i[1:9] = measured
        i[9], i[10] = demand.steer_angle_demand_rad, demand.steer_torque_demand_n_m
        i[11], i[12] = demand.steer_torque_direct, demand.speed_demand_m_s
        current = self.current
        self._calls[current]()
        self.current = 1 - current
        return self.output.tolist()

    def step_calls(self) -> tuple[tuple[tuple[int, ...], tuple[int, ...]], np.ndarray, np.ndarray, int]:
        """The bound steps from state buffer 0 and from 1, the INPUT and OUTPUT buffers, the buffer in use.

        For a loop in C (rw_studies.compiled_loop); steps_done() after it.
        """
        return tuple(c.address() for c in self._calls), self.input, self.output, self.current

    def steps_done(self, current: int) -> None:
        """After a loop in C: state buffer ``current`` holds the controller's state."""
        self.current = current

    def step(self, m: Measurement, demand: RiderDemand) -> ControlOutput:
        """One control update (RollController.step)."""
        (rw, steer, drive, phase, ref, s1, s2, s3, u, tau, power, bits) = self.step_values(
            m.time_s, (m.roll_rad, m.pitch_rad, m.roll_rate_rad_s, m.yaw_rate_rad_s, m.forward_speed_m_s,
                       m.reaction_wheel_speed_rad_s, m.steer_angle_rad, m.steer_rate_rad_s), demand)
        bits = int(bits)
        if bits & faults.NONFINITE_INPUT:
            return ControlOutput(torques=ActuatorTorques(reaction_wheel_n_m=rw), mode=self.mode,
                                 roll_rad=m.roll_rad, faults=bits, fault_text=faults.describe(bits))
        return ControlOutput(
            torques=ActuatorTorques(reaction_wheel_n_m=rw, steer_n_m=steer, drive_n_m=drive),
            mode=self.mode, throw_phase=int(phase), roll_rad=m.roll_rad, roll_reference_rad=ref,
            sigma=(s1, s2, s3), virtual_input=u, reaction_wheel_torque_demand_n_m=tau,
            reaction_wheel_speed_rad_s=m.reaction_wheel_speed_rad_s, reaction_wheel_power_w=power,
            faults=bits, fault_text=faults.describe(bits) if bits else "")


BACKENDS = ("compiled", "python")
_WARNED: list[bool] = []


def roll_controller(config, backend: str = "compiled"):
    """The controller of ``config`` on ``backend``: CompiledRollController, or RollController.

    ``compiled`` without a current library (no gcc at setup, or stale) says so once on stderr
    and gives RollController: the same outputs to rounding, slower.
    """
    from rw_controller_node.controller import RollController

    if backend not in BACKENDS:
        raise ValueError(f"controller backend {backend!r}; backends: {', '.join(BACKENDS)}")
    if backend == "compiled":
        try:
            return CompiledRollController(config)
        except LibraryMissing as exc:
            if not _WARNED:
                _WARNED.append(True)
                print("roll controller: backend compiled unavailable, running RollController in Python: "
                      f"{exc}", file=sys.stderr, flush=True)
    return RollController(config)
