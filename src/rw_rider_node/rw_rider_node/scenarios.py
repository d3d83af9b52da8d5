"""Rider scenarios: steer-angle and speed demands over time, read from package://rw_rider_node/config/scenarios.yaml.

A scenario is a named, validated entry of the YAML file; ``Scenario.demand(t_s)`` gives the
:class:`rw_contract.signals.RiderDemand` at time t_s. REP-103 signs: a positive steer angle
turns the front wheel left; every turn scenario of the file turns left, so in the steady
turn the vehicle leans left (roll < 0; roll has the same sign in REP-103 and the paper's
SAE axes, while the SAE steer angle of the same turn is negative).

Pure Python (no rclpy): the rider node and the in-process studies use the same code.
"""

from __future__ import annotations

import functools
import math
import os
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING

from rw_common.config import ConfigError, Section, load_yaml, resolve_path
from rw_contract.signals import RiderDemand

if TYPE_CHECKING:
    import numpy as np

DEFAULT_PATH = "package://rw_rider_node/config/scenarios.yaml"

SteerProfile = Callable[[float], float]   # time since start_s (s) -> steer angle (rad)


@functools.cache
def vehicle_geometry(vehicle_path: str) -> tuple[float, float, float]:
    """(wheelbase m, caster rad, g m/s^2) of a vehicle file, read once per file.

    Imported here, not at the top: rw_description pulls in numpy, which cost the rider node 0.27 s
    of start-up (python -X importtime, shared VM), and only the path scenarios need the geometry;
    in a 1 s realtime graph that start-up delay lost rider commands (tests/test_graph.py).
    """
    from rw_description.vehicle_params import load_vehicle
    vehicle = load_vehicle(vehicle_path)
    return vehicle.wheelbase_m(), vehicle.caster_rad, vehicle.gravity_m_s2


@dataclass(frozen=True)
class Kinematics:
    """Geometry for kinematic steering, the vehicle file's: wheelbase (m), caster (rad), gravity (m/s^2)."""

    vehicle_path: str

    @staticmethod
    def from_section(sec: Section) -> Kinematics:
        """Read the ``kinematics`` section: the vehicle file of the geometry, read when first needed."""
        kin = Kinematics(vehicle_path=sec.text("vehicle_path"))
        sec.finish()
        return kin

    @property
    def wheelbase_m(self) -> float:
        """Wheelbase of the vehicle file, m."""
        return vehicle_geometry(self.vehicle_path)[0]

    @property
    def caster_rad(self) -> float:
        """Caster (steering-axis tilt from vertical) of the vehicle file, rad."""
        return vehicle_geometry(self.vehicle_path)[1]

    @property
    def gravity_m_s2(self) -> float:
        """Gravity of the vehicle file, m/s^2."""
        return vehicle_geometry(self.vehicle_path)[2]

    def steer_for_curvature_rad(self, curvature_1_m: float, roll_rad: float = 0.0) -> float:
        """Steer angle (rad) of a path curvature (1/m) at a roll angle (rad), kinematically.

        Ground steer D of steer d: tan(D) = tan(d) cos(caster) / cos(roll); curvature
        tan(D) / wheelbase (Cossalter, Motorcycle Dynamics, §1.4). Positive: left.
        """
        tan_ground = curvature_1_m * self.wheelbase_m
        return math.atan(tan_ground * math.cos(roll_rad) / math.cos(self.caster_rad))

    def steady_roll_rad(self, speed_m_s: float, curvature_1_m: float) -> float:
        """Steady-turn roll (rad) of the ideal thin-tyre vehicle: tan(roll) = -U^2 kappa / g.

        REP-103: a left turn (kappa > 0) leans left, roll < 0.
        """
        return -math.atan(speed_m_s ** 2 * curvature_1_m / self.gravity_m_s2)


@dataclass(frozen=True)
class Scenario:
    """A rider scenario: name, speed demand (m/s), duration (s) and a steer profile."""

    name: str
    kind: str
    speed_m_s: float
    duration_s: float
    start_s: float
    steer_profile: SteerProfile

    def steer_angle_rad(self, t_s: float) -> float:
        """Steer-angle demand (rad, positive left) at t_s; held after duration_s."""
        t_s = min(t_s, self.duration_s)
        if t_s < self.start_s:
            return 0.0
        return self.steer_profile(t_s - self.start_s)

    def demand(self, t_s: float) -> RiderDemand:
        """The rider demand at time t_s (s since the start of the run)."""
        return RiderDemand(steer_angle_demand_rad=self.steer_angle_rad(t_s),
                           speed_demand_m_s=self.speed_m_s, scenario=self.name)

    def demand_rows(self, times_s: list[float]) -> np.ndarray:
        """demand() at each of times_s as rows (steer angle rad, steer torque N m, direct 0/1, speed m/s).

        The numbers of the RiderDemands, without building them: a whole run's demands at once
        for the studies' loop in C (rw_studies.closed_loop), at about a quarter of demand()'s
        cost (docs/performance-log.md, "Compiled loop").
        """
        import numpy as np   # here, not at the top: the rider node does without numpy (vehicle_geometry)

        rows = np.zeros((len(times_s), 4))
        rows[:, 0] = np.fromiter(map(self.steer_angle_rad, times_s), float, len(times_s))
        rows[:, 3] = self.speed_m_s
        return rows


def _ramp(sec: Section, kin: Kinematics, speed_m_s: float) -> SteerProfile:
    """Linear steer ramp from 0 to steer_rad over ramp_s, then held."""
    steer = sec.number("steer_rad", -0.5, 0.5)
    ramp_s = sec.number("ramp_s", 0.0, 60.0, open_lo=True)
    return lambda t: steer * min(t / ramp_s, 1.0)


def _step(sec: Section, kin: Kinematics, speed_m_s: float) -> SteerProfile:
    """Steer step to steer_rad at start_s, held."""
    steer = sec.number("steer_rad", -0.5, 0.5)
    return lambda t: steer


def _sine_sweep(sec: Section, kin: Kinematics, speed_m_s: float) -> SteerProfile:
    """Linear chirp A sin(2 pi (f0 t + (f1 - f0) t^2 / (2 T))) for T = sweep_s, then 0."""
    amp = sec.number("steer_rad", -0.5, 0.5)
    f0 = sec.number("f0_hz", 0.0, 50.0)
    f1 = sec.number("f1_hz", 0.0, 50.0)
    sweep_s = sec.number("sweep_s", 0.0, 600.0, open_lo=True)

    def profile(t: float) -> float:
        if t > sweep_s:
            return 0.0
        return amp * math.sin(2.0 * math.pi * (f0 * t + 0.5 * (f1 - f0) * t * t / sweep_s))
    return profile


def _lane_change(sec: Section, kin: Kinematics, speed_m_s: float) -> SteerProfile:
    """One sine period A sin(2 pi t / T) of steer, giving a lateral offset y (left > 0).

    Small-angle kinematics: yaw rate U kappa with kappa = kappa_0 sin(2 pi t / T) gives
    heading back to 0 at T and offset y = U^2 kappa_0 T^2 / (2 pi), so
    kappa_0 = 2 pi y / (U T)^2 and A is its kinematic steer angle.
    """
    period_s = sec.number("manoeuvre_s", 0.0, 60.0, open_lo=True)
    offset_m = sec.number("offset_m", -20.0, 20.0)
    sec.number("speed_m_s", 0.0, 100.0, open_lo=True)   # refuses a lane change at standstill
    amp = kin.steer_for_curvature_rad(2.0 * math.pi * offset_m / (speed_m_s * period_s) ** 2)
    return lambda t: amp * math.sin(2.0 * math.pi * t / period_s) if t <= period_s else 0.0


def _constant_radius(sec: Section, kin: Kinematics, speed_m_s: float) -> SteerProfile:
    """Steer of a steady turn of radius_m (centre left > 0) at its steady lean, ramped in."""
    radius_m = sec.number("radius_m", 2.0, 1.0e4)
    ramp_s = sec.number("ramp_s", 0.0, 60.0, open_lo=True)
    curvature = 1.0 / radius_m
    steer = kin.steer_for_curvature_rad(curvature, kin.steady_roll_rad(speed_m_s, curvature))
    return lambda t: steer * min(t / ramp_s, 1.0)


def _hold(sec: Section, kin: Kinematics, speed_m_s: float) -> SteerProfile:
    """No steer (the pendulum plant, or straight running)."""
    return lambda t: 0.0


_KINDS: dict[str, Callable[[Section, Kinematics, float], SteerProfile]] = {
    "ramp": _ramp, "step": _step, "sine_sweep": _sine_sweep, "lane_change": _lane_change,
    "constant_radius": _constant_radius, "hold": _hold,
}


def _load(path: str | os.PathLike) -> tuple[Section, Kinematics, Section]:
    root = load_yaml(path)
    kin = Kinematics.from_section(root.section("kinematics"))
    scenarios = root.section("scenarios")
    root.finish()
    return root, kin, scenarios


def scenario_names(path: str | os.PathLike = DEFAULT_PATH) -> list[str]:
    """Names of the scenarios defined in ``path``."""
    return _load(path)[2].keys()


def load_scenario(name: str, path: str | os.PathLike = DEFAULT_PATH) -> Scenario:
    """The validated scenario ``name`` of ``path``; unknown names are refused, listing the known."""
    _, kin, scenarios = _load(path)
    if not scenarios.has(name):
        raise ConfigError(f"{resolve_path(path)}: unknown scenario {name!r}; known: "
                          f"{', '.join(scenarios.keys())}")
    sec = scenarios.section(name)
    kind = sec.choice("kind", list(_KINDS))
    speed_m_s = sec.number("speed_m_s", 0.0, 100.0)
    duration_s = sec.number("duration_s", 0.0, 3600.0, open_lo=True)
    start_s = sec.number("start_s", 0.0, duration_s)
    profile = _KINDS[kind](sec, kin, speed_m_s)
    sec.finish()
    return Scenario(name=name, kind=kind, speed_m_s=speed_m_s, duration_s=duration_s,
                    start_s=start_s, steer_profile=profile)
