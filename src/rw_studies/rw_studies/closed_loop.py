"""The one in-process closed loop: plant, controller and rider stepped together, no ROS.

Every study and bench runs through :func:`run_closed_loop`; the controller sees exactly what
the controller node sees, a Measurement built by Measurement.from_sensors from the plant's
sensor readout, and its torques are held over the control period (zero-order hold), as the
simulator node does. The result has the channels of rw_common.timeseries, sampled at the
control rate (channels a plant does not have are zeros).

The hot path builds no readout objects: a plant with ``loop_readout()`` (the motorcycle on its
compiled backend) returns the Measurement's fields and the recorded truth in one call, and
each sample is written straight into one preallocated array. Other plants go through
``sensors()`` and ``ground_truth()`` (loop_sample), with the same numbers.
"""

from __future__ import annotations

import math
import sys
import time
from collections.abc import Callable
from typing import Protocol

import numpy as np

from rw_common.generated_code import LibraryMissing
from rw_common.timeseries import CHANNELS
from rw_contract.signals import ActuatorTorques, ControlOutput, Measurement, RiderDemand
from rw_controller_node.compiled_controller import OUTPUT
from rw_studies import compiled_loop
from rw_contract.readout import Plant, SensorReadout

Progress = Callable[[float, float, float], None]   # (simulated s, duration s, wall s)


class Controller(Protocol):
    """What the loop needs of a controller (rw_controller_node.controller.RollController).

    A controller that also has ``step_values(time_s, measured, demand)`` (the compiled one,
    rw_controller_node.compiled_controller) is stepped through it on the hot path.
    """

    def step(self, measurement: Measurement, demand: RiderDemand) -> ControlOutput:
        """One control update."""


class Rider(Protocol):
    """What the loop needs of a rider (rw_rider_node.scenarios.Scenario)."""

    def demand(self, t_s: float) -> RiderDemand:
        """The rider demand at t_s."""


def measurement_of(sensors: SensorReadout) -> Measurement:
    """The controller's input from a sensor readout (the node's conversion, same function)."""
    return Measurement.from_sensors(sensors.time_s, sensors.orientation_xyzw, sensors.angular_velocity_rad_s,
                                    sensors.joint_names, sensors.joint_positions, sensors.joint_velocities,
                                    sensors.forward_speed_m_s)


def stderr_progress(label: str, every_s: float = 2.0) -> Progress:
    """A progress callback printing to stderr at most every ``every_s`` wall seconds."""
    last = [-math.inf]

    def report(sim_s: float, duration_s: float, wall_s: float) -> None:
        if wall_s - last[0] >= every_s or sim_s >= duration_s * (1.0 - 1e-9):
            last[0] = wall_s
            rate = sim_s / wall_s if wall_s > 0 else math.inf
            print(f"{label}: {sim_s:6.2f}/{duration_s:.2f} s simulated, {rate:5.2f}x real time",
                  file=sys.stderr, flush=True)
    return report


def loop_sample(plant: Plant) -> tuple[float, ...]:
    """rw_contract.readout.LOOP_FIELDS from the plant's readouts (a plant without ``loop_readout``)."""
    m, truth = measurement_of(plant.sensors()), plant.ground_truth()
    return (m.roll_rad, m.pitch_rad, m.roll_rate_rad_s, m.yaw_rate_rad_s, m.forward_speed_m_s,
            m.reaction_wheel_speed_rad_s, m.steer_angle_rad, m.steer_rate_rad_s, truth.position_m[0],
            truth.position_m[1], truth.front_tyre.normal_load_n, truth.rear_tyre.normal_load_n,
            truth.lateral_acceleration_m_s2)


def run_closed_loop(plant: Plant, controller: Controller, rider: Rider, duration_s: float,
                    physics_dt_s: float, control_dt_s: float,
                    progress: Progress | None = None) -> dict[str, np.ndarray]:
    """Run for duration_s (s); control every control_dt_s, physics every physics_dt_s (s).

    control_dt_s must be a whole multiple of physics_dt_s. Sample i holds the state at
    t_i, the rider demand at t_i and the command computed from them (applied over
    [t_i, t_i + control_dt_s)).
    """
    substeps = round(control_dt_s / physics_dt_s)
    if substeps < 1 or abs(substeps * physics_dt_s - control_dt_s) > 1e-9 * control_dt_s:
        raise ValueError(f"control_dt_s={control_dt_s} is not a whole multiple of "
                         f"physics_dt_s={physics_dt_s}")
    n = int(round(duration_s / control_dt_s)) + 1
    table = _compiled_run(plant, controller, rider, n, physics_dt_s, substeps, duration_s, progress)
    if table is None:
        table = _python_run(plant, controller, rider, n, physics_dt_s, substeps, duration_s, progress)
    return {name: table[:, k].copy() for k, name in enumerate(CHANNELS)}


def _python_run(plant, controller, rider, n: int, physics_dt_s: float, substeps: int, duration_s: float,
                progress: Progress | None) -> np.ndarray:
    """The loop in Python: any plant, any controller (one row per sample, ROW order)."""
    rows = []                # one tuple per sample (ROW order), one array at the end
    fast = getattr(plant, "loop_readout", None)
    values = getattr(controller, "step_values", None)
    advance = getattr(plant, "advance", None)        # several steps in one call (the motorcycle)
    start = time.perf_counter()
    t0 = plant.time_s
    for i in range(n):
        block = fast() if fast is not None else None
        sample = block.tolist() if block is not None else loop_sample(plant)
        time_s = plant.time_s
        demand = rider.demand(time_s - t0)
        if values is not None:          # compiled_controller.OUTPUT values: no Measurement, no ControlOutput
            rw, steer, drive, phase, ref, _, _, _, _, tau, _, _ = values(time_s, sample[0:8], demand)
            torques = ActuatorTorques(rw, steer, drive)
        else:
            out = controller.step(Measurement(time_s, *sample[0:8]), demand)
            torques, ref, phase = out.torques, out.roll_reference_rad, out.throw_phase
            tau = out.reaction_wheel_torque_demand_n_m
            rw, steer, drive = torques.reaction_wheel_n_m, torques.steer_n_m, torques.drive_n_m
        rows.append((time_s, sample[8], sample[9], sample[0], ref, sample[3], sample[4],
                     sample[6], demand.steer_angle_demand_rad, sample[5], rw, tau, rw * sample[5], steer,
                     drive, sample[10], sample[11], sample[12], phase))
        if i < n - 1:
            if advance is not None:
                advance(physics_dt_s, torques, substeps)
            else:
                for _ in range(substeps):
                    plant.step(physics_dt_s, torques)
        if progress is not None and (i % _PROGRESS_EVERY == 0 or i == n - 1):
            progress(plant.time_s - t0, duration_s, time.perf_counter() - start)
    return np.array(rows, dtype=float)


def _compiled_run(plant, controller, rider, n: int, physics_dt_s: float, substeps: int, duration_s: float,
                  progress: Progress | None) -> np.ndarray | None:
    """The loop in C (rw_studies.compiled_loop), the same rows bit for bit; None where it does not apply.

    It applies to a plant with ``period_calls`` (the motorcycle on its compiled backend) and a
    controller with ``step_calls`` (CompiledRollController) or a Replay of value rows. The
    sample times and the rider's demands are taken first: the rider depends on time only.
    """
    period = getattr(plant, "period_calls", None)
    calls = getattr(controller, "step_calls", None)
    replay, demands = controller.value_rows(n) if isinstance(controller, Replay) else (None, None)
    if period is None or (calls is None and replay is None) or (lib := _loop_library()) is None:
        return None
    plant_calls = period(physics_dt_s, substeps)
    if plant_calls is None:
        return None
    t0 = plant.time_s
    # time_s as the plant accumulates it, one step after the other (accumulate adds in order)
    times = np.add.accumulate(np.concatenate(([t0], np.full((n - 1) * substeps, physics_dt_s))))[::substeps]
    if demands is None:
        since = (times - t0).tolist()
        rows = getattr(rider, "demand_rows", None)
        demands = rows(since) if rows is not None else np.array([_demand_row(rider.demand(t)) for t in since])
    loop = compiled_loop.CompiledLoop(lib, plant_calls, calls() if calls is not None else None, replay, times,
                                      demands)
    start = time.perf_counter()
    stops = list(range(1, n, _PROGRESS_EVERY)) + [n] if progress is not None else [n]
    first = 0
    for stop in stops:
        loop.run(first, stop)
        first = stop
        if progress is not None:
            progress(times[min(stop, n - 1)] - t0, duration_s, time.perf_counter() - start)
    rows = loop.rows
    held = ActuatorTorques(*rows[n - 2, [10, 13, 14]].tolist()) if n > 1 else plant.torques
    plant.periods_done(loop.plant_current, held, float(times[-1]))
    if calls is not None:
        controller.steps_done(loop.controller_current)
    else:
        controller.i += n
    return rows


def _demand_row(d: RiderDemand) -> tuple[float, float, float, float]:
    """compiled_loop.DEMAND of a RiderDemand (a rider without ``demand_rows``)."""
    return (d.steer_angle_demand_rad, d.steer_torque_demand_n_m, float(d.steer_torque_direct),
            d.speed_demand_m_s)


_LOOP: list = []


def _loop_library():
    """The compiled loop's library, or None (said once on stderr) when it is missing or stale."""
    if not _LOOP:
        try:
            _LOOP.append(compiled_loop.load_library())
        except LibraryMissing as exc:
            _LOOP.append(None)
            print(f"closed loop: compiled loop unavailable, its periods run in Python: {exc}",
                  file=sys.stderr, flush=True)
    return _LOOP[0]


class Replay:
    """A controller that sends the outputs of another run again, in order (costs nothing).

    ``outputs``: OUTPUT value rows (of CompiledRollController.step_values; then it answers
    through ``step_values``, and the loop can run in C) or ControlOutputs (``step``).
    ``demands``: the RiderDemands that run's controller saw; given, the loop in C records them
    instead of asking the rider again (the same numbers: the rider depends on time only).
    """

    def __init__(self, outputs: list, demands: list[RiderDemand] | None = None) -> None:
        self.outputs, self.i, self._table, self._demands = outputs, 0, None, None
        if outputs and not isinstance(outputs[0], ControlOutput):
            self.step_values = self._next_values
            self._table = np.array(outputs, dtype=float)
        if demands:
            self._demands = np.array([_demand_row(d) for d in demands])

    def step(self, measurement: Measurement, demand: RiderDemand) -> ControlOutput:
        """The next recorded output."""
        self.i += 1
        return self.outputs[self.i - 1]

    def _next_values(self, time_s, measured, demand) -> list[float]:
        self.i += 1
        return self.outputs[self.i - 1]

    def value_rows(self, n: int) -> tuple[np.ndarray | None, np.ndarray | None]:
        """The next ``n`` outputs as OUTPUT rows, and compiled_loop.DEMAND rows of their demands.

        None for ControlOutputs or too few left; demands None when not recorded.
        """
        if self._table is None or self.i + n > len(self.outputs):
            return None, None
        demands = self._demands[self.i:self.i + n] if self._demands is not None else None
        return self._table[self.i:self.i + n], demands


_PROGRESS_EVERY = 50       # samples between progress reports


ROW = ("t_s", "x_m", "y_m", "roll_rad", "roll_reference_rad", "yaw_rate_rad_s", "forward_speed_m_s",
       "steer_angle_rad", "steer_angle_demand_rad", "reaction_wheel_speed_rad_s", "reaction_wheel_torque_n_m",
       "reaction_wheel_torque_demand_n_m", "reaction_wheel_power_w", "steer_torque_n_m", "drive_torque_n_m",
       "front_normal_load_n", "rear_normal_load_n", "lateral_acceleration_m_s2", "throw_phase")
"""The order in which run_closed_loop writes a sample's channels."""
assert tuple(CHANNELS) == ROW, "rw_common.timeseries.CHANNELS changed: update run_closed_loop's row"
_UNPACKED = ("reaction_wheel_n_m", "steer_n_m", "drive_n_m", "throw_phase", "roll_reference_rad")
assert (OUTPUT[0:5], OUTPUT[9], len(OUTPUT)) == (_UNPACKED, "torque_demand_n_m", 12), \
    "compiled_controller.OUTPUT changed: update run_closed_loop's unpacking of step_values"
