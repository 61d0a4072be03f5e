"""Simple motor temperature and battery voltage models, so telemetry has real numbers on the twin.

Motors: one thermal node per joint, C dT/dt = P_cu - (T - T_amb) / R_th with
copper loss P_cu = R (tau / k_t)^2 from the joint torque. Battery: a Li-ion
pack whose open-circuit voltage falls with the charge drawn, minus the
internal-resistance drop of the present current; the load is the electrical
power of the drives (mechanical power, clipped at zero, plus copper losses)
and a constant base load (computer, radios, lights). Parameters are plausible
estimates for the actuator classes, not identified values.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from puppet.robot import ROBOT, RobotDescription


@dataclass(frozen=True)
class MotorThermalParams:
    """Per actuator class: torque constant at the joint (N m/A), winding resistance (ohm),
    thermal resistance to ambient (K/W) and heat capacity (J/K)."""

    k_t: float
    resistance: float
    r_th: float
    capacity: float


THERMAL = {
    "A1": MotorThermalParams(1.1, 0.3, 1.5, 150.0),
    "Go1": MotorThermalParams(0.9, 0.35, 1.8, 120.0),
    "XH540": MotorThermalParams(1.5, 2.5, 8.0, 25.0),
}


class MotorThermal:
    """Motor temperatures (J,) deg C, integrated from joint torques."""

    def __init__(self, ambient_c: float = 25.0, robot: RobotDescription = ROBOT):
        params = [THERMAL[j.actuator] for j in robot.joints]
        self.k_t = np.array([p.k_t for p in params])
        self.resistance = np.array([p.resistance for p in params])
        self.r_th = np.array([p.r_th for p in params])
        self.capacity = np.array([p.capacity for p in params])
        self.ambient = ambient_c
        self.temperature = np.full(robot.num_joints, ambient_c)
        self.copper_w = np.zeros(robot.num_joints)  # the last update's copper losses
        self._decay_dt, self._decay = None, None

    def copper_loss(self, tau: np.ndarray) -> np.ndarray:
        """(J,) W for joint torques tau (J,) N m."""
        return self.resistance * (np.asarray(tau) / self.k_t) ** 2

    def update(self, tau: np.ndarray, dt: float) -> np.ndarray:
        """Advance by dt seconds under torque tau; returns the temperatures (exact for constant tau)."""
        self.copper_w = p = self.copper_loss(tau)
        steady = self.ambient + p * self.r_th
        if dt != self._decay_dt:  # the loop's dt is constant: one exp per run, not per tick
            self._decay_dt, self._decay = dt, np.exp(-dt / (self.r_th * self.capacity))
        self.temperature = steady + (self.temperature - steady) * self._decay
        return self.temperature


class Battery:
    """Pack voltage (V) from the charge drawn: 10 cells in series, ``capacity_ah`` amp-hours."""

    # Open-circuit voltage per cell over the state of charge 0 .. 1.
    SOC = np.array([0.0, 0.05, 0.1, 0.2, 0.4, 0.6, 0.8, 0.95, 1.0])
    OCV = np.array([3.0, 3.3, 3.45, 3.55, 3.65, 3.8, 3.95, 4.1, 4.2])

    def __init__(self, cells: int = 10, capacity_ah: float = 5.0, resistance: float = 0.12,
                 base_load_w: float = 25.0, efficiency: float = 0.85, soc: float = 1.0):
        self.cells, self.capacity_c = cells, capacity_ah * 3600.0
        self.resistance, self.base_load_w, self.efficiency = resistance, base_load_w, efficiency
        self.soc = soc
        self.current = 0.0
        self.voltage = self.open_circuit()

    def open_circuit(self) -> float:
        return self.cells * float(np.interp(self.soc, self.SOC, self.OCV))

    def update(self, drive_power_w: float, dt: float) -> float:
        """Draw ``drive_power_w`` (W, >= 0) plus the base load for dt s; returns the voltage."""
        power = max(0.0, drive_power_w) / self.efficiency + self.base_load_w
        ocv = self.open_circuit()
        # V = OCV - I R and P = V I: the smaller root of R I^2 - OCV I + P = 0.
        disc = max(ocv * ocv - 4 * self.resistance * power, 0.0)
        self.current = (ocv - math.sqrt(disc)) / (2 * self.resistance)
        self.soc = max(0.0, self.soc - self.current * dt / self.capacity_c)
        self.voltage = float(ocv - self.current * self.resistance)
        return self.voltage


def drive_power(tau: np.ndarray, qdot: np.ndarray, copper_w: np.ndarray) -> float:
    """Electrical power (W) of the drives: positive mechanical power plus the copper losses
    ``copper_w`` (J,) W (``MotorThermal.copper_w`` after its update at ``tau``)."""
    mech = np.maximum(np.asarray(tau) * np.asarray(qdot), 0.0).sum()
    return float(mech + copper_w.sum())
