"""Noise of the torso state estimate (IMU-based estimator), shared by the twin and training.

The joint-position reading's noise is the actuator model's (encoder offset,
backlash, velocity-proportional noise); this adds the estimator's: a small
random rotation of the orientation and Gaussian noise on the body-frame
velocities and the joint velocities. Batched over N.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from puppet.control.rotations import quat_mul


@dataclass(frozen=True)
class StateNoise:
    """Standard deviations of the estimate's noise."""

    linvel: float = 0.02  # m/s
    angvel: float = 0.02  # rad/s
    orientation: float = 0.005  # rad
    joint_velocity: float = 0.02  # rad/s

    @classmethod
    def off(cls) -> "StateNoise":
        return cls(0.0, 0.0, 0.0, 0.0)

    def apply(self, rng: np.random.Generator, quat: np.ndarray, linvel: np.ndarray, angvel: np.ndarray,
              qdot: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Noisy copies of quat (N, 4), linvel and angvel (N, 3), qdot (N, J)."""
        n = quat.shape[0]
        if self.orientation:
            axis = rng.standard_normal((n, 3))
            axis /= np.linalg.norm(axis, axis=1, keepdims=True)
            half = 0.5 * self.orientation * rng.standard_normal((n, 1))
            quat = quat_mul(quat, np.concatenate([np.cos(half), np.sin(half) * axis], axis=1))
        return (quat,
                linvel + self.linvel * rng.standard_normal(linvel.shape),
                angvel + self.angvel * rng.standard_normal(angvel.shape),
                qdot + self.joint_velocity * rng.standard_normal(qdot.shape))
