"""The vectorised training environment, one class for all three motion types.

Per policy step (50 Hz) and for all N environments: the shared low-level path
(puppet.control.lowlevel) turns the action into 12 setpoints, the shared
actuator model (puppet.control.actuator) turns each into torques, MuJoCo
steps at 600 Hz, the path frame and phase advance with the shared
code (puppet.control.path_frame / phase), the reference is looked up, the
paper's rewards are computed and the observation is built with the runtime's
own function (puppet.control.observation.build_observation).

Motion-type specifics (commands, phase, path frame, reference) live in the
Task (sim/envs/tasks.py).
"""

from __future__ import annotations

import logging
from dataclasses import dataclass

import numpy as np

from puppet.control import path_frame as pf
from puppet.control.actuator import ActuatorModel, ActuatorRandomization
from puppet.control.commands import sweep, sweep_step
from puppet.control.disturbance import ALL, DisturbanceProcess
from puppet.control.lowlevel import LowLevelController, action_to_target, target_to_action
from puppet.control.noise import StateNoise
from puppet.control.observation import ObservationLayout, build_observation
from puppet.control.rotations import rotate, rotate_inverse, wrap_angle, yaw_of
from puppet.model import load_model
from puppet.robot import POLICY_DT, POLICY_RATE_HZ, ROBOT, SUBSTEPS
from sim.envs.physics import BatchPhysics
from sim.envs.rewards import RewardInputs, weighted_reward

log = logging.getLogger(__name__)
DT = POLICY_DT
# Bodies whose disturbance wrenches the critic sees (every category's, so the critic input
# has one size with or without disturbances).
WRENCH_BODIES = tuple(dict.fromkeys(b for c in ALL for b in c.bodies))
WRENCH_FORCE_SCALE = 0.1  # critic input per N; torques enter in N m


@dataclass
class EnvConfig:
    num_envs: int = 256
    seed: int = 0
    num_threads: int = 2
    randomize: bool = True  # actuator terms, masses, friction, observation noise
    disturbances: bool = True
    mass_range: tuple[float, float] = (0.9, 1.1)
    friction_range: tuple[float, float] = (0.5, 1.25)
    # Sample efficiency (the paper's formulation plus early termination on large deviation).
    terminate_on_deviation: bool = True
    max_torso_height_error: float = 0.12  # m
    # Tilt from the reference: the angle between the torso's up axis and the reference's.
    # Heading is left out: in a fast turn the torso lags the path frame's yaw by up to its
    # clamp (0.6 rad), which is no fall, and a full orientation error then ended episodes
    # at a tilt of 0.45 rad.
    max_tilt_error: float = 0.8  # rad
    # Episodic motions: the heading error (torso against reference) that ends an episode; 0: none.
    # An episodic path frame stays the start frame, so the authored heading is what to face. A
    # spin trained without it stepped on the spot: the turn's orientation reward (exp(-20 e^2))
    # gives no gradient once the torso lags by 0.5 rad, and the joints track as well unturned.
    max_heading_error: float = 0.0  # rad
    init_joint_noise: float = 0.03  # rad, on reference state initialisation
    action_clip: float = 4.0
    # Added to the paper's survival weight (20) while the policy is young: with the neck
    # weight of 100, a poorly tracking policy's step reward is below zero and the zero clip
    # then hides every gradient; a larger survival term keeps most steps above zero.
    extra_survival: float = 30.0
    # The weighted reward sum is multiplied by the policy period, as legged_gym does: a
    # uniform scale that leaves the optimal policy unchanged but keeps value targets small
    # (about 0.4 per step instead of 20), which the critic learns far more easily.
    reward_scale: float = DT


def tilt_between(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """(N,) angle (rad) between the up axes of orientations a and b (N, 4), whatever their yaw."""
    up = np.array([0.0, 0.0, 1.0])
    cos = np.einsum("ni,ni->n", rotate(a, up), rotate(b, up))
    return np.arccos(np.clip(cos, -1.0, 1.0))


class PuppetEnv:
    """N environments of one task. ``step(actions (N, J)) -> (obs, critic_obs, reward, done, timeout, info)``."""

    def __init__(self, task, cfg: EnvConfig | None = None):
        self.cfg = cfg or EnvConfig()
        self.task = task
        n = self.num_envs = self.cfg.num_envs
        self.rng = np.random.default_rng(self.cfg.seed)
        self.model = load_model()
        self.physics = BatchPhysics(self.model, n, self.cfg.num_threads)
        self.index = self.physics.index
        J = self.num_actions = ROBOT.num_joints
        self.layout = ObservationLayout.for_kind(task.kind)
        randomization = ActuatorRandomization() if self.cfg.randomize else ActuatorRandomization.off()
        self.actuators = ActuatorModel(n, self.rng, randomization)
        self.noise = StateNoise() if self.cfg.randomize else StateNoise.off()
        self.lowlevel = LowLevelController(n)
        self.disturbances = DisturbanceProcess(n, ALL, self.rng, scale=0.0) if self.cfg.disturbances else None
        if self.disturbances:
            self._disturbed = np.array([self.model.body(b).id for b in self.disturbances.bodies])
            assert tuple(self.disturbances.bodies) == WRENCH_BODIES  # the critic's wrench order
        self._floor = self.model.geom("floor").id
        self.sole_geoms = np.array([self.model.geom(f"{side}_sole_{part}").id
                                for side in ("left", "right") for part in ("in", "out")])
        self._base_mass = self.model.body_mass.copy()
        self._base_inertia = self.model.body_inertia.copy()
        self.friction = np.ones(n)
        self.episode_length = np.zeros(n, dtype=int)
        self.max_episode_length = int(round(task.episode_seconds * POLICY_RATE_HZ))
        self.action_prev1 = np.zeros((n, J))
        self.action_prev2 = np.zeros((n, J))
        self.q_measured = np.tile(ROBOT.nominal, (n, 1))
        self.tau = np.zeros((n, J))
        self.path_frame = np.zeros((n, 3))
        self.phase = np.zeros(n)
        self.command = np.zeros((n, task.command_size))
        self.command_target = np.zeros((n, task.command_size))
        ctype = task.command_type
        # Commands move towards each new random target at a bounded rate (puppet.control.commands:
        # a full-range sweep takes COMMAND_SWEEP_SECONDS), as the runtime switcher passes them on,
        # instead of jumping: the head servos cannot follow a 2 rad step, and the paper's neck
        # weight (100) would drown every other term while they try.
        self._command_step = np.zeros(0) if ctype is None else sweep_step(ctype.lower(), ctype.upper(), DT)
        self.command_scale = 1.0  # curriculum: commands are drawn this fraction of the way out
        self.command_timer = np.zeros(n)
        self.ref = None
        self.reset(np.arange(n))

    # -- state views ------------------------------------------------------------------------
    @property
    def q(self) -> np.ndarray:
        return self.physics.qpos[:, self.index.qpos]

    @property
    def qdot(self) -> np.ndarray:
        return self.physics.qvel[:, self.index.qvel]

    def torso(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Noise-free torso position, quaternion, and world linear and angular velocity."""
        qpos, qvel = self.physics.qpos, self.physics.qvel
        quat = qpos[:, 3:7]
        return qpos[:, :3], quat, qvel[:, :3], rotate(quat, qvel[:, 3:6])

    # -- reset ------------------------------------------------------------------------------
    def reset(self, ids: np.ndarray) -> None:
        """Reference state initialisation for environments ``ids``."""
        if ids.size == 0:
            return
        rng, task, n = self.rng, self.task, ids.size
        command = self._sample_commands(n)
        self.command_target[ids] = command
        self.command_timer[ids] = task.sample_command_hold(rng, n)
        phase = task.initial_phase(rng, n)
        frame = np.zeros((n, 3))
        frame[:, 2] = rng.uniform(-np.pi, np.pi, n)
        self.path_frame[ids] = frame
        ref, history = task.start_state(rng, frame, phase, command)  # may move a phase and a command
        self.phase[ids] = phase
        self.command[ids] = command
        q = np.clip(ref.q + rng.normal(0, self.cfg.init_joint_noise, ref.q.shape), ROBOT.lower, ROBOT.upper)
        qpos = ref.qpos(self.model.qpos0, self.index.qpos)
        qpos[:, self.index.qpos] = q
        qvel = np.zeros((n, self.model.nv))
        qvel[:, :3] = ref.torso_linvel
        qvel[:, 3:6] = rotate_inverse(ref.torso_quat, ref.torso_angvel)
        qvel[:, self.index.qvel] = ref.qdot
        self.physics.set_state(ids, qpos, qvel)
        self._randomize_models(ids)
        self.actuators.reset(ids)
        for i in ids:
            self.physics.models[i].dof_armature[self.index.qvel] = self.actuators.armature[i]
        if self.disturbances:
            self.disturbances.reset(ids)
        self.lowlevel.reset(q, ids)
        held = target_to_action(q)
        self.action_prev1[ids] = held
        self.action_prev2[ids] = held
        if history is not None:  # another policy was running: go on from its control
            given = history.given()
            h, g = history.take(given), ids[given]
            self.action_prev1[g], self.action_prev2[g] = h.actions[:, 0], h.actions[:, 1]
            self.lowlevel.restore(g, action_to_target(h.actions[:, 0]), h.filter_state[:, 0], h.filter_state[:, 1])
        self.q_measured[ids] = q
        self.tau[ids] = 0.0
        self.episode_length[ids] = 0
        self.physics.forward_sensors(ids, self.sole_geoms)

    def _randomize_models(self, ids: np.ndarray) -> None:
        if not self.cfg.randomize:
            return
        lo, hi = self.cfg.mass_range
        flo, fhi = self.cfg.friction_range
        for i in ids:
            m = self.physics.models[i]
            scale = self.rng.uniform(lo, hi, self.model.nbody)
            m.body_mass[:] = self._base_mass * scale
            m.body_inertia[:] = self._base_inertia * scale[:, None]
            self.friction[i] = self.rng.uniform(flo, fhi)
            m.geom_friction[self._floor, 0] = self.friction[i]

    # -- step -------------------------------------------------------------------------------
    def step(self, actions: np.ndarray):
        cfg, ph, act = self.cfg, self.physics, self.actuators
        a = np.clip(np.asarray(actions, dtype=float), -cfg.action_clip, cfg.action_clip)
        self.lowlevel.set_target(action_to_target(a))
        qdot_before = self.qdot.copy()
        dt = self.model.opt.timestep
        for _ in range(SUBSTEPS):
            q, qdot = self.q, self.qdot
            setpoint = self.lowlevel.setpoint(self.q_measured)
            tau, tau_m = act.joint_torque(setpoint, q, qdot, dt)
            ph.ctrl[:, self.index.ctrl] = tau
            if self.disturbances:
                self.disturbances.step(dt)
                ph.xfrc[:, self._disturbed] = self.disturbances.wrenches()
            ph.step()
            self.q_measured = act.measure(self.q, self.qdot, tau_m)
            self.tau = tau
        qddot = (self.qdot - qdot_before) / DT
        self.episode_length += 1

        self._advance_task()
        ref, _ = self.task.reference(self.path_frame, self.phase, self.command)
        self.ref = ref
        pos, quat, linvel, angvel = self.torso()
        contact = self.foot_contact()
        reward, terms = weighted_reward(RewardInputs(
            pos, quat, linvel, angvel, self.q, self.qdot, qddot, self.tau, contact,
            a, self.action_prev1, self.action_prev2, ref, self.phase), self.task.boosts, clip_negative=False)
        reward = np.maximum(reward + cfg.extra_survival, 0.0)  # see EnvConfig.extra_survival
        terms["extra_survival"] = cfg.extra_survival

        fell = ((ph.sensor("torso_ground")[:, 0] > 0) | (ph.sensor("head_ground")[:, 0] > 0)
                | (ph.sensor("head_torso")[:, 0] > 0))
        deviated = np.zeros_like(fell)
        if cfg.terminate_on_deviation:
            deviated = ((np.abs(pos[:, 2] - ref.torso_pos[:, 2]) > cfg.max_torso_height_error)
                        | (tilt_between(quat, ref.torso_quat) > cfg.max_tilt_error))
            if cfg.max_heading_error > 0.0 and self.task.kind == "episodic":
                deviated |= np.abs(wrap_angle(yaw_of(quat) - yaw_of(ref.torso_quat))) > cfg.max_heading_error
        terminated = fell | deviated | ~np.isfinite(ph.state).all(axis=1)
        timeout = (self.episode_length >= self.max_episode_length) & ~terminated
        done = terminated | timeout

        self.action_prev2 = self.action_prev1
        self.action_prev1 = a
        info = {"terms": terms, "fell": float(fell.mean()), "deviated": float(deviated.mean()),
                "zero_reward": float((reward <= 0.0).mean())}
        reset_ids = np.nonzero(done)[0]
        self.reset(reset_ids)
        return self.observations(), reward * cfg.reward_scale, terminated, timeout, info

    def _move_commands(self) -> None:
        self.command = sweep(self.command, self.command_target, self._command_step)

    def _sample_commands(self, n: int) -> np.ndarray:
        cmd = self.task.sample_commands(self.rng, n)
        if self.task.command_type is None or self.command_scale >= 1.0:
            return cmd
        default = self.task.command_type.default().to_array()
        return default + self.command_scale * (cmd - default)

    def _advance_task(self) -> None:
        self.command_timer -= DT
        resample = np.nonzero(self.command_timer <= 0)[0]
        if resample.size:
            self.command_target[resample] = self._sample_commands(resample.size)
            self.command_timer[resample] = self.task.sample_command_hold(self.rng, resample.size)
        self._move_commands()
        pos, quat, _, _ = self.torso()
        kind, task = self.task.kind, self.task
        feet = self.feet_frame() if kind == "perpetual" else None
        self.path_frame, self.phase = pf.advance(
            kind, self.path_frame, self.phase, self.command, DT, torso_xy=pos[:, :2], torso_yaw=yaw_of(quat),
            feet=feet, phase_rate=task.phase_rate(self.command) if kind == "periodic" else None,
            duration=task.duration if kind == "episodic" else None)

    def feet_frame(self) -> np.ndarray:
        """(N, 3) the frame at the mean position and heading of the feet (standing's path frame
        converges to it)."""
        sensor = self.physics.sensor
        feet_xy = np.stack([sensor("left_foot_pos")[:, :2], sensor("right_foot_pos")[:, :2]], axis=1)
        feet_yaw = np.stack([yaw_of(sensor("left_foot_quat")), yaw_of(sensor("right_foot_quat"))], axis=1)
        return pf.feet_frame(feet_xy, feet_yaw)

    def foot_contact(self) -> np.ndarray:
        """(N, 2) bool, left and right foot touching."""
        sensor = self.physics.sensor
        return np.stack([sensor("left_foot_touch")[:, 0], sensor("right_foot_touch")[:, 0]], 1) > 0

    # -- observations -----------------------------------------------------------------------
    def observations(self) -> tuple[np.ndarray, np.ndarray]:
        """(actor obs with sensor noise, privileged critic obs: noise-free obs, friction and the
        disturbance wrenches)."""
        pos, quat, linvel, angvel = self.torso()
        linvel_body = rotate_inverse(quat, linvel)
        angvel_body = self.physics.qvel[:, 3:6]
        rng, noise = self.rng, self.noise
        common = dict(action_prev1=self.action_prev1, action_prev2=self.action_prev2,
                      path_frame=self.path_frame, phase=self.phase, command=self.command)
        clean = build_observation(self.layout, pos, quat, linvel_body, angvel_body, self.q, self.qdot, **common)
        sensed = noise.apply(rng, quat, linvel_body, angvel_body, self.qdot)  # quat, linvel, angvel, qdot
        actor = build_observation(self.layout, pos, *sensed[:3], self.q_measured, sensed[3], **common)
        critic = np.concatenate([clean, self.friction[:, None].astype(np.float32), self.critic_wrenches(quat)],
                                axis=1)
        return actor, critic

    def critic_wrenches(self, torso_quat: np.ndarray) -> np.ndarray:
        """(N, 6 B) the disturbance wrench on each of WRENCH_BODIES in the torso frame (force
        times WRENCH_FORCE_SCALE, torque), zeros without disturbances. Privileged, critic only:
        the pushes are inputs of the simulation that the policy has to infer from their effect,
        and a value function that knows them can tell a bad state from a pushed one."""
        n = self.num_envs
        if not self.disturbances:
            return np.zeros((n, 6 * len(WRENCH_BODIES)), dtype=np.float32)
        w = self.disturbances.wrenches()
        q = torso_quat[:, None, :]
        force = rotate_inverse(q, w[..., :3]) * WRENCH_FORCE_SCALE
        torque = rotate_inverse(q, w[..., 3:])
        return np.concatenate([force, torque], axis=-1).reshape(n, -1).astype(np.float32)

    def close(self) -> None:
        self.physics.close()
