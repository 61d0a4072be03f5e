"""The robot backend interface: what the onboard loop drives at the low-level rate.

The MuJoCo twin implements it now; a hardware backend would implement the same
methods against the real drives and state estimator.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass

import numpy as np

from puppet.control.commands import ShowCommand


@dataclass
class RobotState:
    """The state estimate at one low-level step. J = ROBOT.num_joints.

    t: s. q, qdot: (J,) measured joint positions (rad) and velocities (rad/s).
    torso_pos: (3,) world m. torso_quat: (4,) world wxyz. torso_linvel, torso_angvel:
    (3,) in torso (body) coordinates, m/s and rad/s. tau: (J,) the torque the drives
    apply (N m, within their limits; joint friction is not included); tau_lower,
    tau_upper: (J,) the velocity-dependent torque limits that torque was held to.
    foot_contact: (2,) left, right. body_ground_contact: torso or head touching the ground.
    self_collision: head touching torso.
    """

    t: float
    q: np.ndarray
    qdot: np.ndarray
    torso_pos: np.ndarray
    torso_quat: np.ndarray
    torso_linvel: np.ndarray
    torso_angvel: np.ndarray
    tau: np.ndarray
    tau_lower: np.ndarray
    tau_upper: np.ndarray
    foot_contact: np.ndarray
    body_ground_contact: bool
    self_collision: bool


class RobotBackend(ABC):
    """The methods the onboard loop calls: the low-level ones at 600 Hz (write, step, the
    joint encoders), the state estimate once per policy period (50 Hz)."""

    @abstractmethod
    def reset(self, qpos: np.ndarray | None = None) -> None:
        """Start (or restart) in ``qpos`` (full MuJoCo layout), or the nominal standing pose."""

    @abstractmethod
    def write_setpoints(self, setpoints: np.ndarray, gain_scale: float = 1.0) -> None:
        """Joint position setpoints (J,) rad for the drives' PD loop; ``gain_scale``
        multiplies kP, and kD by its square root, so the damping ratio stays (motion stop
        freezes with high gains)."""

    @abstractmethod
    def step(self) -> None:
        """Advance one low-level period (1/600 s)."""

    @abstractmethod
    def read_state(self) -> RobotState:
        """The current state estimate."""

    def read_joint_positions(self) -> np.ndarray:
        """(J,) the measured joint positions: all the low-level path needs between policy
        ticks. Backends override it when the full estimate costs more than the encoders."""
        return self.read_state().q

    @abstractmethod
    def apply_show(self, show: ShowCommand) -> None:
        """Antennas, eye colour and radius, head lamp."""
