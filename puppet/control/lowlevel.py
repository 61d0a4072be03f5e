"""The low-level path from 50 Hz policy actions to 600 Hz joint setpoints.

Identical in training and at runtime (paper, Low-level Control section):
first-order hold between the previous and the current action target, a
second-order Butterworth low-pass at 37.5 Hz, and clipping of the setpoint to
a maximum deviation around the measured joint position. Shapes are (N, J).
"""

from __future__ import annotations

import numpy as np

from puppet.robot import FILTER_CUTOFF_HZ, LOWLEVEL_RATE_HZ, ROBOT, SUBSTEPS, RobotDescription


def action_to_target(action: np.ndarray, robot: RobotDescription = ROBOT) -> np.ndarray:
    """Policy action -> joint position target: 0 is the nominal pose, 1 the joint's range."""
    return robot.nominal + robot.action_scale * action


def target_to_action(target: np.ndarray, robot: RobotDescription = ROBOT) -> np.ndarray:
    """Inverse of :func:`action_to_target`."""
    return (target - robot.nominal) / robot.action_scale


def butterworth2(cutoff_hz: float, rate_hz: float) -> tuple[np.ndarray, np.ndarray]:
    """Second-order Butterworth low-pass (b, a), bilinear transform with pre-warping,
    so that the discrete filter's -3 dB point is exactly ``cutoff_hz``."""
    k = np.tan(np.pi * cutoff_hz / rate_hz)
    q = 1.0 / np.sqrt(2.0)
    norm = 1.0 / (1.0 + k / q + k * k)
    b0 = k * k * norm
    b = np.array([b0, 2 * b0, b0])
    a = np.array([1.0, 2.0 * (k * k - 1.0) * norm, (1.0 - k / q + k * k) * norm])
    return b, a


class LowPassFilter:
    """Vectorised biquad (transposed direct form II) over arrays of shape ``shape``."""

    def __init__(self, shape: tuple[int, ...], cutoff_hz: float = FILTER_CUTOFF_HZ,
                 rate_hz: float = LOWLEVEL_RATE_HZ):
        self.b, self.a = butterworth2(cutoff_hz, rate_hz)
        self.z1 = np.zeros(shape)
        self.z2 = np.zeros(shape)

    def reset(self, value: np.ndarray, ids: np.ndarray | slice = slice(None)) -> None:
        """Put the filter in steady state at ``value`` (its output stays ``value``)."""
        b, a = self.b, self.a
        value = np.asarray(value, dtype=float)
        self.z1[ids] = (b[1] + b[2] - a[1] - a[2]) * value
        self.z2[ids] = (b[2] - a[2]) * value

    def __call__(self, x: np.ndarray) -> np.ndarray:
        b, a = self.b, self.a
        y = b[0] * x + self.z1
        self.z1 = b[1] * x - a[1] * y + self.z2
        self.z2 = b[2] * x - a[2] * y
        return y


class LowLevelController:
    """Turns one policy target per 50 Hz tick into SUBSTEPS setpoints at 600 Hz.

    Call :meth:`set_target` once per policy tick, then :meth:`setpoint` once per
    low-level step with the measured joint positions.
    """

    def __init__(self, num_envs: int = 1, max_deviation: np.ndarray | None = None,
                 robot: RobotDescription = ROBOT):
        shape = (num_envs, robot.num_joints)
        self.robot = robot
        self.filter = LowPassFilter(shape)
        self.previous = np.tile(robot.nominal, (num_envs, 1))
        self.current = self.previous.copy()
        self.substep = np.zeros(num_envs, dtype=int)
        if max_deviation is None:
            max_deviation = robot.actuator_param("tau_max") / robot.actuator_param("kp")
        self.max_deviation = np.asarray(max_deviation, dtype=float)
        self.filter.reset(self.previous)

    def reset(self, target: np.ndarray, ids: np.ndarray | slice = slice(None)) -> None:
        """Hold ``target`` (N, J) or (J,) as both previous and current target, filter settled."""
        self.previous[ids] = target
        self.current[ids] = target
        self.filter.reset(self.current[ids], ids)
        self.substep[ids] = 0

    def restore(self, ids: np.ndarray, target: np.ndarray, filter_z1: np.ndarray, filter_z2: np.ndarray) -> None:
        """Continue, for ``ids``, a controller that held ``target`` (N, J) at the end of a tick,
        its filter state (``filter_z1``, ``filter_z2``) mid-motion (the training environment
        starting where another policy's control left off)."""
        self.previous[ids] = target
        self.current[ids] = target
        self.filter.z1[ids] = filter_z1
        self.filter.z2[ids] = filter_z2
        self.substep[ids] = SUBSTEPS

    def set_target(self, target: np.ndarray) -> None:
        """A new policy target; the hold ramps from the last target to this one."""
        self.previous = self.current
        self.current = np.array(target, dtype=float, copy=True)
        self.substep[:] = 0

    def setpoint(self, q_measured: np.ndarray) -> np.ndarray:
        """The next 600 Hz setpoint: hold, filter, then clip around ``q_measured``."""
        self.substep += 1
        w = (np.minimum(self.substep, SUBSTEPS) / SUBSTEPS)[:, None]
        held = self.previous + w * (self.current - self.previous)
        filtered = self.filter(held)
        return np.clip(filtered, q_measured - self.max_deviation, q_measured + self.max_deviation)
