"""State telemetry (50 Hz): what the operator screen and recorders see of the robot.

``Telemetry.update`` advances the motor temperature and battery models by one
policy period from the robot state; ``Telemetry.message`` builds the protocol's
``StateMsg`` (docs/protocol.md, section 4.8).
"""

from __future__ import annotations

import math

import numpy as np

from puppet.onboard.backend import RobotState
from puppet.onboard.thermal import Battery, MotorThermal, drive_power
from puppet.transport.messages import StateMsg


class Telemetry:
    """Models that telemetry reports beside the state estimate, and the message builder."""

    def __init__(self, thermal: MotorThermal | None = None, battery: Battery | None = None):
        self.thermal = thermal or MotorThermal()
        self.battery = battery or Battery()

    def update(self, state: RobotState, dt: float) -> None:
        """Advance the temperature and battery models by dt seconds at ``state``'s torques."""
        self.thermal.update(state.tau, dt)
        self.battery.update(drive_power(state.tau, state.qdot, self.thermal.copper_w), dt)

    def message(self, *, policy: str, phase: float | None, path_frame: np.ndarray,
                state: RobotState, setpoints: np.ndarray, link: dict,
                faults: set[str] | tuple[str, ...]) -> StateMsg:
        """One StateMsg (the header is stamped by the publisher)."""
        def floats(a: np.ndarray) -> tuple[float, ...]:
            return tuple(np.asarray(a, dtype=float).tolist())

        return StateMsg(
            policy=policy, phase=None if phase is None else float(phase),
            path_frame=floats(path_frame), q=floats(state.q), qdot=floats(state.qdot),
            q_des=floats(setpoints), tau=floats(state.tau),
            tau_limit=floats(np.minimum(state.tau_upper, -state.tau_lower)),
            motor_temp=floats(self.thermal.temperature), battery_v=float(self.battery.voltage),
            link=_finite(link), faults=tuple(sorted(faults)))


def _finite(d: dict) -> dict:
    """The link statistics with any non-finite number replaced by None (JSON has no NaN)."""
    out = {}
    for k, v in d.items():
        if isinstance(v, dict):
            out[k] = _finite(v)
        elif isinstance(v, float) and not math.isfinite(v):
            out[k] = None
        else:
            out[k] = v
    return out
