"""The compiled roll controller against RollController, output by output.

Both controllers get the same inputs: the Measurements and RiderDemands of a closed-loop run
of RollController on the paper's manoeuvre (every mode, both controller files: the paper's
throw, and the motorcycle's with its plan target lag and countersteer; the paper's actuator
profile and the realisable motor's, whose torque, slew, power and wheel-speed limits and the
singular divisor all act), and a scripted sequence with mode switches, non-finite and
infinite measurements, the rider's direct steer torque, standstill and a clock that stalls
and steps back. Every field of every ControlOutput must agree to 1e-12 relative; the closed
loop through the compiled controller must give the same channels.
"""

import dataclasses
import math
import shutil

import pytest

from rw_contract import faults
from rw_controller_node import compiled_controller
from rw_controller_node.compiled_controller import CompiledRollController, roll_controller
from rw_controller_node.controller import MODES, ControllerConfig, RollController
from rw_controller_node.throw import THROW_OPEN_LOOP
from rw_rider_node.scenarios import load_scenario
from rw_sim_node.motorcycle import MotorcyclePlant
from rw_studies.closed_loop import run_closed_loop
from rw_studies.settings import StudySettings

STUDY = StudySettings.load("manoeuvre")
RUN_S = 6.0                 # the steer ramp, the throw's phases, and (motor profile) the saturations
FILES = (STUDY.controller_config, "package://rw_controller_node/config/controller.yaml")
TOLERANCE = 1e-12


class _Recorder:
    """RollController, keeping every (Measurement, RiderDemand) it was given."""

    def __init__(self, controller: RollController) -> None:
        self.controller, self.inputs = controller, []

    def step(self, m, demand):
        self.inputs.append((m, demand))
        return self.controller.step(m, demand)


def _inputs(config: ControllerConfig) -> list:
    plant = MotorcyclePlant.from_config(STUDY.plant_config, STUDY.vehicle_config)
    recorder = _Recorder(RollController(config))
    run_closed_loop(plant, recorder, load_scenario(STUDY.scenario), RUN_S, STUDY.physics_dt_s,
                    STUDY.control_dt_s)
    return recorder.inputs


def _assert_same(a, b, where: str) -> None:
    for field in dataclasses.fields(a):
        x, y = getattr(a, field.name), getattr(b, field.name)
        if field.name == "torques":
            _assert_same(x, y, f"{where} torques")
        elif isinstance(x, float) or field.name == "sigma":
            for u, v in zip(*(t if isinstance(t, tuple) else (t,) for t in (x, y))):
                same = abs(u - v) <= TOLERANCE * max(1.0, abs(u)) or (math.isnan(u) and math.isnan(v))
                assert same, f"{where} {field.name}: {u} != {v}"
        else:
            assert x == y, f"{where} {field.name}: {x!r} != {y!r}"


def _compare(config: ControllerConfig, inputs, actions=None) -> int:
    """Feed ``inputs`` to both controllers (``actions[k](controller)`` before step k); the fault bits seen."""
    python, compiled = RollController(config), CompiledRollController(config)
    bits = 0
    for k, (m, demand) in enumerate(inputs):
        for ctl in (python, compiled):
            if actions and k in actions:
                actions[k](ctl)
        expected = python.step(m, demand)
        _assert_same(expected, compiled.step(m, demand), f"step {k} ({python.mode})")
        bits |= expected.faults
    return bits


@pytest.mark.parametrize("profile", ["paper", "motor"])
@pytest.mark.parametrize("path", FILES, ids=["motorcycle", "default"])
@pytest.mark.parametrize("mode", MODES)
def test_every_mode_matches_roll_controller(mode, path, profile):
    config = ControllerConfig.from_config(path, mode, profile)
    bits = _compare(config, _inputs(config))
    every = (faults.TORQUE_LIMIT | faults.SLEW_LIMIT | faults.POWER_LIMIT | faults.WHEEL_SPEED_LIMIT
             | faults.SINGULAR)
    if profile == "motor":                   # limits acted, so their branches ran; in moving_ref every one
        assert bits & every, bits
        assert mode != "moving_ref" or bits & every == every, bits


def test_switches_nonfinite_input_direct_steer_standstill_and_clock_steps():
    config = ControllerConfig.from_config(STUDY.controller_config)
    inputs = _inputs(config)[:2400]

    def changed(k, **fields):
        m, d = inputs[k]
        m_fields = {f: v for f, v in fields.items() if hasattr(m, f)}
        d_fields = {f: v for f, v in fields.items() if hasattr(d, f)}
        inputs[k] = (dataclasses.replace(m, **m_fields), dataclasses.replace(d, **d_fields))
    for k in range(800, 806):
        changed(k, roll_rad=math.nan)
    changed(900, forward_speed_m_s=math.inf)
    changed(901, pitch_rad=-math.inf)
    for k in range(1000, 1100):
        changed(k, steer_torque_direct=True, steer_torque_demand_n_m=3.0)
    for k in range(1300, 1320):
        changed(k, forward_speed_m_s=0.0, reaction_wheel_speed_rad_s=0.0)
    changed(1400, time_s=inputs[1399][0].time_s)                 # the clock stalls: dt = 0
    changed(1401, time_s=inputs[1399][0].time_s - 0.01)          # and steps back: dt clamped to 0
    reference = RollController(config)
    phases = [reference.step(m, d).throw_phase for m, d in inputs]
    open_ends = next(k for k in range(1, len(phases)) if phases[k - 1] == THROW_OPEN_LOOP != phases[k])
    assert open_ends < 800
    switches = {open_ends: "moving_ref",        # inactive when its open loop would end: no anchoring
                open_ends + 50: "moving_ref_throw", 806: "moving_ref",   # right after the safe outputs
                1200: "moving_ref_throw", 1700: "gain_scheduled", 2000: "zero_ref", 2100: "moving_ref_throw"}
    actions = {k: (lambda ctl, mode=mode: ctl.set_mode(mode)) for k, mode in switches.items()}
    bits = _compare(config, inputs, actions)
    assert bits & faults.NONFINITE_INPUT


def test_closed_loop_through_the_compiled_controller_gives_the_same_channels():
    config = ControllerConfig.from_config(STUDY.controller_config)
    runs = [run_closed_loop(MotorcyclePlant.from_config(STUDY.plant_config, STUDY.vehicle_config), ctl,
                            load_scenario(STUDY.scenario), RUN_S, STUDY.physics_dt_s, STUDY.control_dt_s)
            for ctl in (RollController(config), CompiledRollController(config))]
    for name, values in runs[0].items():
        assert abs(runs[1][name] - values).max() <= TOLERANCE * max(1.0, abs(values).max()), name


def test_missing_library_falls_back_to_roll_controller(tmp_path, monkeypatch, capsys):
    monkeypatch.setenv(compiled_controller.LIBRARY_ENV, str(tmp_path / "absent.so"))
    monkeypatch.setattr(compiled_controller, "_WARNED", [])
    config = ControllerConfig.from_config(STUDY.controller_config)
    assert isinstance(roll_controller(config, "compiled"), RollController)
    assert "absent.so does not exist" in capsys.readouterr().err
    assert isinstance(roll_controller(config, "python"), RollController)
    with pytest.raises(ValueError, match="backends"):
        roll_controller(config, "numba")


def test_library_built_from_other_sources_is_refused(tmp_path, monkeypatch):
    from rw_common.generated_code import LibraryMissing
    copy = tmp_path / compiled_controller.LIBRARY_NAME       # a path not loaded yet in this process
    shutil.copyfile(compiled_controller.default_library_path(), copy)
    monkeypatch.setattr(compiled_controller, "signature", lambda: "0" * 32)
    with pytest.raises(LibraryMissing, match="stale"):
        compiled_controller.load_library(copy)
