"""The actuator model of the paper's appendix, vectorised over environments.

Shapes: N environments by J actuated joints (ROBOT order). Units: rad, rad/s,
N m. One instance serves a batch of training environments or the single
digital twin (N = 1); both use exactly this code.

Equations (paper, Actuator Model appendix):
  q~     = q + eps_q                                   encoder offset, per episode
  tau_m  = kP (a - q~) - kD qdot                       quasi-direct drives (A1, Go1)
  tau_m  = kP (a - q~) + kD d/dt (a - q~)              head servos (XH540)
  tau_f  = mu_s tanh(qdot / qdot_s) + mu_d qdot        friction
  tau    = clamp(tau_m, [tau_lo(qdot), tau_hi(qdot)]) - tau_f
  q^     = q~ + 0.5 b tanh(tau_m / tau_b) + N(0, sigma_q^2),  sigma_q = s0 + s1 |qdot|
  armature I_m randomised up to +-20 % per episode.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from puppet.robot import ROBOT, RobotDescription


@dataclass
class ActuatorRandomization:
    """Which per-episode terms are drawn. All on reproduces the paper's training setup."""

    encoder_offset: bool = True
    backlash: bool = True
    armature: bool = True
    position_noise: bool = True
    armature_range: float = 0.2  # relative offset bound

    @classmethod
    def off(cls) -> "ActuatorRandomization":
        return cls(False, False, False, False, 0.0)


class ActuatorModel:
    """Torque and measurement model of the robot's drives for N environments.

    Per-episode terms (encoder offset, backlash, armature scale) are drawn from
    the seeded generator passed in, at construction and on ``reset``.
    """

    def __init__(
        self,
        num_envs: int = 1,
        rng: np.random.Generator | None = None,
        randomization: ActuatorRandomization | None = None,
        robot: RobotDescription = ROBOT,
    ):
        self.num_envs = num_envs
        self.robot = robot
        self.rng = rng if rng is not None else np.random.default_rng(0)
        self.randomization = randomization or ActuatorRandomization()
        p = robot.actuator_param
        self.kp, self.kd = p("kp"), p("kd")
        self.tau_max, self.qdot_tau_max, self.qdot_max = p("tau_max"), p("qdot_tau_max"), p("qdot_max")
        self.mu_s, self.mu_d, self.qdot_s = p("mu_s"), p("mu_d"), p("qdot_s")
        self.b_min, self.b_max, self.tau_b = p("b_min"), p("b_max"), p("tau_b")
        self.eps_q_max = p("eps_q_max")
        self.sigma_q0, self.sigma_q1 = p("sigma_q0"), p("sigma_q1")
        self.armature_nominal = p("armature")
        self.head_pd = np.array([robot.actuator(j).pd == "setpoint_error" for j in robot.joints])
        # Maximum setpoint deviation around the measured position that still allows full torque.
        self.max_setpoint_deviation = self.tau_max / self.kp
        self._limit_span = self.qdot_max - self.qdot_tau_max
        shape = (num_envs, robot.num_joints)
        self.encoder_offset = np.zeros(shape)
        self.backlash = np.zeros(shape)
        self.armature_scale = np.ones(shape)
        self._prev_error = np.zeros(shape)
        self._has_prev_error = np.zeros(num_envs, dtype=bool)
        self.gain_scale = np.ones((num_envs, 1))  # multiplies kP, and kD by its square root
        self.limits = (np.zeros(shape), np.zeros(shape))  # set by joint_torque, for reporting
        self.drive_torque = np.zeros(shape)
        self.reset()

    def reset(self, env_ids: np.ndarray | slice | None = None) -> None:
        """Draw new per-episode terms for ``env_ids`` (all environments by default)."""
        ids = slice(None) if env_ids is None else env_ids
        n = np.arange(self.num_envs)[ids].size
        J = self.robot.num_joints
        r = self.randomization
        self.encoder_offset[ids] = (
            self.rng.uniform(-1, 1, (n, J)) * self.eps_q_max if r.encoder_offset else 0.0)
        self.backlash[ids] = (
            self.rng.uniform(self.b_min, self.b_max, (n, J)) if r.backlash else 0.0)
        self.armature_scale[ids] = (
            1.0 + self.rng.uniform(-1, 1, (n, J)) * r.armature_range if r.armature else 1.0)
        self._has_prev_error[ids] = False
        self.gain_scale[ids] = 1.0

    @property
    def armature(self) -> np.ndarray:
        """(N, J) reflected inertia to set as joint armature in the physics model."""
        return self.armature_nominal * self.armature_scale

    def torque_limits(self, qdot: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Velocity-dependent (lower, upper) torque limits.

        Full torque up to qdot_tau_max in the direction of motion, then a linear
        ramp reaching zero at qdot_max; braking torque is always available.
        """
        # minimum/maximum rather than np.clip: the same values without np.clip's call
        # overhead, which dominates on the twin's (1, J) rows at 600 Hz.
        span = self._limit_span
        upper = self.tau_max * np.minimum(np.maximum((self.qdot_max - qdot) / span, 0.0), 1.0)
        lower = -self.tau_max * np.minimum(np.maximum((self.qdot_max + qdot) / span, 0.0), 1.0)
        return lower, upper

    def friction(self, qdot: np.ndarray) -> np.ndarray:
        return self.mu_s * np.tanh(qdot / self.qdot_s) + self.mu_d * qdot

    def motor_torque(self, setpoint: np.ndarray, q: np.ndarray, qdot: np.ndarray, dt: float) -> np.ndarray:
        """tau_m before limits. Keeps the head servos' previous error for the derivative."""
        error = setpoint - (q + self.encoder_offset)
        # kD by the square root keeps each joint's damping ratio. Scaled with kP, kD outgrew what
        # a 600 Hz loop damps stably: a frozen twin rang and fell sideways from 30x on.
        kp = self.kp * self.gain_scale
        kd = self.kd * np.sqrt(self.gain_scale)
        error_rate = np.where(self._has_prev_error[:, None], (error - self._prev_error) / dt, 0.0)
        self._prev_error = error
        self._has_prev_error[:] = True
        # kp e + kd d(e)/dt for the servos, kp e - kd qdot for the drives, in one expression.
        return kp * error + kd * np.where(self.head_pd, error_rate, -qdot)

    def joint_torque(
        self, setpoint: np.ndarray, q: np.ndarray, qdot: np.ndarray, dt: float
    ) -> tuple[np.ndarray, np.ndarray]:
        """(tau, tau_m): the torque at the joint and the motor torque before limits.

        Also kept for reporting: ``drive_torque`` (the motor torque held to its limits,
        before joint friction) and ``limits`` (the velocity-dependent limits it was held to)."""
        tau_m = self.motor_torque(setpoint, q, qdot, dt)
        self.limits = self.torque_limits(qdot)
        lower, upper = self.limits
        self.drive_torque = np.minimum(np.maximum(tau_m, lower), upper)
        return self.drive_torque - self.friction(qdot), tau_m

    def measure(self, q: np.ndarray, qdot: np.ndarray, tau_m: np.ndarray) -> np.ndarray:
        """The joint position the encoders report: offset, backlash side and noise."""
        q_hat = q + self.encoder_offset + 0.5 * self.backlash * np.tanh(tau_m / self.tau_b)
        if self.randomization.position_noise:
            sigma = self.sigma_q0 + self.sigma_q1 * np.abs(qdot)
            q_hat = q_hat + self.rng.standard_normal(q.shape) * sigma
        return q_hat
