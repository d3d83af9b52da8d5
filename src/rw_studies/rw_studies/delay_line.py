"""A transport delay in front of a plant's actuators, for in-process delay margins.

:class:`DelayedPlant` wraps any rw_contract.readout.Plant: torques handed to ``step`` at
plant time t reach the plant at t + ``delay_s`` (zero torque until the first one arrives),
quantised to the caller's physics step. It is the in-process counterpart of the delay the
HIL link injects (transport.Impairment), free of host scheduling noise, so the two margins
can be compared: the HIL one also contains the loop's own latency.
"""

from __future__ import annotations

from collections import deque

from rw_contract.signals import ActuatorTorques
from rw_common.command_guard import TorqueLimits, check
from rw_contract.readout import GroundTruthReadout, Plant, SensorReadout

EPS_S = 1e-9


class DelayedPlant:
    """``plant`` whose actuator torques arrive ``delay_s`` (>= 0) after they are commanded.

    It forwards only what it names (no attribute lookup falls through to the wrapped plant):
    a method of the plant that steps it, such as MotorcyclePlant.advance, must not bypass the
    delay line unseen.
    """

    def __init__(self, plant: Plant, delay_s: float, limits: TorqueLimits | None = None) -> None:
        """Wrap ``plant``; ``delay_s`` in seconds; ``limits``: judge arriving torques as the device does.

        An implausible command is a fault there: zero torque.
        """
        if not delay_s >= 0.0:
            raise ValueError(f"delay_s={delay_s} must be >= 0")
        self.plant = plant
        self.delay_s = delay_s
        self.limits = limits
        self.name = plant.name
        self._queue: deque[tuple[float, ActuatorTorques]] = deque()
        self._applied = ActuatorTorques()
        self.safe_stops = 0            # arrived commands judged implausible (zero torque applied)

    @property
    def time_s(self) -> float:
        """Plant time, s."""
        return self.plant.time_s

    def step(self, dt_s: float, torques: ActuatorTorques) -> None:
        """Queue ``torques`` for t + delay_s and advance the plant by dt_s with what has arrived."""
        now = self.plant.time_s
        if not self._queue or self._queue[-1][1] != torques:
            self._queue.append((now + self.delay_s, torques))
        while self._queue and self._queue[0][0] <= now + EPS_S:
            arrived = self._queue.popleft()[1]
            implausible = self.limits is not None and not check(arrived, self.limits).ok
            self.safe_stops += implausible
            self._applied = ActuatorTorques() if implausible else arrived
        self.plant.step(dt_s, self._applied)

    def advance(self, dt_s: float, torques: ActuatorTorques, steps: int) -> None:
        """``steps`` calls of step: the delay line is served every step (not the wrapped advance)."""
        for _ in range(steps):
            self.step(dt_s, torques)

    def sensors(self) -> SensorReadout:
        """The wrapped plant's sensors (not delayed)."""
        return self.plant.sensors()

    def ground_truth(self) -> GroundTruthReadout:
        """The wrapped plant's ground truth."""
        return self.plant.ground_truth()

    def loop_readout(self):
        """The wrapped plant's loop readout (rw_studies.closed_loop), as sensors() not delayed; or None."""
        fast = getattr(self.plant, "loop_readout", None)
        return fast() if fast is not None else None

    @property
    def model(self):
        """The wrapped plant's model."""
        return self.plant.model
