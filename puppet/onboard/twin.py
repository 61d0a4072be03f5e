"""The MuJoCo digital twin: the robot backend the onboard process drives by default.

Physics runs at the low-level rate (600 Hz) with the appendix actuator model in
the loop: every step turns the setpoints into joint torques through
``ActuatorModel`` and reports encoder readings with offset, backlash and
noise. Show functions change the model's appearance only.
"""

from __future__ import annotations


import mujoco
import numpy as np

from puppet.control.actuator import ActuatorModel, ActuatorRandomization
from puppet.control.commands import ShowCommand
from puppet.control.disturbance import DisturbanceProcess
from puppet.control.noise import StateNoise
from puppet.model import ModelIndex, load_model
from puppet.onboard.backend import RobotBackend, RobotState
from puppet.robot import ROBOT, RobotDescription


class GroundContacts:
    """Classifies the current MuJoCo contacts: feet on the ground, body down, self-collision."""

    def __init__(self, model: mujoco.MjModel, robot: RobotDescription = ROBOT):
        self.floor = model.geom("floor").id
        body = model.geom_bodyid
        self.geom_body = body
        self.feet = [model.body(n).id for n in robot.foot_bodies]
        self.torso = model.body(robot.torso_body).id
        self.head = model.body(robot.head_body).id

    def classify(self, data: mujoco.MjData) -> tuple[np.ndarray, bool, bool]:
        pairs = data.contact.geom[: data.ncon]
        feet = np.zeros(2, dtype=bool)
        body_down = self_collision = False
        for g1, g2 in pairs:
            b1, b2 = self.geom_body[g1], self.geom_body[g2]
            if g1 == self.floor or g2 == self.floor:
                other = b2 if g1 == self.floor else b1
                if other == self.feet[0]:
                    feet[0] = True
                elif other == self.feet[1]:
                    feet[1] = True
                elif other in (self.torso, self.head):
                    body_down = True
            elif {b1, b2} == {self.torso, self.head}:
                self_collision = True
        return feet, body_down, self_collision


class MujocoTwin(RobotBackend):
    """One simulated robot. ``seed`` fixes every random draw (actuator terms, noise, pushes)."""

    def __init__(
        self,
        model: mujoco.MjModel | None = None,
        seed: int = 0,
        actuator_randomization: ActuatorRandomization | None = None,
        state_noise: StateNoise | None = None,
        disturbances=(),
        robot: RobotDescription = ROBOT,
    ):
        self.robot = robot
        self.model = model if model is not None else load_model(robot=robot)
        self.data = mujoco.MjData(self.model)
        self.index = ModelIndex.of(self.model, robot)
        self.rng = np.random.default_rng(seed)
        self.actuators = ActuatorModel(1, self.rng, actuator_randomization, robot)
        self.noise = state_noise if state_noise is not None else StateNoise()
        self.disturbances = (
            DisturbanceProcess(1, disturbances, self.rng) if disturbances else None)
        self._disturbed_bodies = (
            np.array([self.model.body(b).id for b in self.disturbances.bodies])
            if self.disturbances else np.zeros(0, dtype=int))
        self.contacts = GroundContacts(self.model, robot)
        self._free_base = self.model.jnt_type[0] == mujoco.mjtJoint.mjJNT_FREE
        self.dt = self.model.opt.timestep
        self._setpoints = robot.nominal.copy()
        self._tau = np.zeros(robot.num_joints)  # the drives' torque of the last step, limited
        self._tau_limits = (np.zeros(robot.num_joints), np.zeros(robot.num_joints))
        self._tau_m = np.zeros(robot.num_joints)
        self._q_measured = robot.nominal.copy()
        self._nominal_armature = self.model.dof_armature[self.index.qvel].copy()
        self._lamp = self.model.light(robot.show.lamp_light).id
        self._lamp_material = self.model.geom_matid[self.model.geom(robot.show.lamp_geom).id]
        self._eyes = np.array([self.model.geom(g).id for g in robot.show.eye_geoms])
        self.reset()

    # -- RobotBackend ---------------------------------------------------------------------
    def reset(self, qpos: np.ndarray | None = None) -> None:
        mujoco.mj_resetDataKeyframe(self.model, self.data, self.model.key("nominal").id)
        if qpos is not None:
            self.data.qpos[:] = qpos
        self.actuators.reset()
        self.model.dof_armature[self.index.qvel] = self.actuators.armature[0]
        if self.disturbances:
            self.disturbances.reset()
        self._setpoints = self.data.qpos[self.index.qpos].copy()
        self._tau = np.zeros(self.robot.num_joints)
        lower, upper = self.actuators.torque_limits(self.data.qvel[self.index.qvel][None])
        self._tau_limits = (lower[0], upper[0])
        mujoco.mj_forward(self.model, self.data)
        self._q_measured = self.actuators.measure(
            self.data.qpos[self.index.qpos][None], np.zeros((1, self.robot.num_joints)),
            np.zeros((1, self.robot.num_joints)))[0]
        self.apply_show(ShowCommand.default())

    def write_setpoints(self, setpoints: np.ndarray, gain_scale: float = 1.0) -> None:
        self._setpoints = np.asarray(setpoints, dtype=float)
        self.actuators.gain_scale[:] = gain_scale

    def step(self) -> None:
        d, idx = self.data, self.index
        q = d.qpos[idx.qpos][None]
        qdot = d.qvel[idx.qvel][None]
        tau, tau_m = self.actuators.joint_torque(self._setpoints[None], q, qdot, self.dt)
        # Reported: the drives' torque and the limits it was held to, both at this step's
        # velocity (the joint torque also carries friction, which is the plant's, not the drive's).
        lower, upper = self.actuators.limits
        self._tau_limits = (lower[0], upper[0])
        d.ctrl[idx.ctrl] = tau[0]
        # The wrenches change only when a slot switches on or off (every second or so).
        if self.disturbances and self.disturbances.step(self.dt):
            d.xfrc_applied[self._disturbed_bodies] = self.disturbances.wrenches()[0]
        mujoco.mj_step(self.model, d)
        self._tau, self._tau_m = self.actuators.drive_torque[0], tau_m[0]
        self._q_measured = self.actuators.measure(
            d.qpos[idx.qpos][None], d.qvel[idx.qvel][None], tau_m)[0]

    def read_state(self) -> RobotState:
        d, idx, n = self.data, self.index, self.noise
        rng = self.rng
        qdot_true = d.qvel[idx.qvel]
        pos, quat, linvel, angvel = self._torso_state()
        quat, linvel, angvel, qdot = (a[0] for a in n.apply(
            rng, quat[None], linvel[None], angvel[None], qdot_true[None]))
        lower, upper = self._tau_limits
        feet, body_down, self_collision = self.contacts.classify(d)
        return RobotState(
            t=float(d.time),
            q=self._q_measured.copy(),
            qdot=qdot,
            torso_pos=pos,
            torso_quat=quat,
            torso_linvel=linvel,
            torso_angvel=angvel,
            tau=self._tau.copy(),
            tau_lower=lower.copy(),
            tau_upper=upper.copy(),
            foot_contact=feet,
            body_ground_contact=body_down,
            self_collision=self_collision,
        )

    def read_joint_positions(self) -> np.ndarray:
        # The encoder reading of the last step; no estimator noise is drawn for it.
        return self._q_measured.copy()

    def apply_show(self, show: ShowCommand) -> None:
        s = show.clamped()
        m = self.model
        self.data.ctrl[self.index.antenna_ctrl] = (s.left_antenna, s.right_antenna)
        colours = ((s.left_eye_r, s.left_eye_g, s.left_eye_b), (s.right_eye_r, s.right_eye_g, s.right_eye_b))
        radii = (s.left_eye_radius, s.right_eye_radius)
        for geom, rgb, radius in zip(self._eyes, colours, radii):
            m.geom_rgba[geom, :3] = rgb
            # An eye at 0 % radius is closed: shrink it to a slit, dark.
            m.geom_size[geom, 0] = max(radius, 0.05) * self.robot.show.eye_radius_max
        m.light_diffuse[self._lamp] = 1.5 * s.lamp
        m.light_active[self._lamp] = s.lamp > 0.0
        m.mat_emission[self._lamp_material] = s.lamp
        self.show = s

    def _torso_state(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Torso position, quaternion (world) and velocities (torso frame), noise-free."""
        d = self.data
        if not self._free_base:
            zero = np.zeros(3)
            return d.xpos[self.index.torso].copy(), d.xquat[self.index.torso].copy(), zero, zero.copy()
        rot = np.empty(9)
        mujoco.mju_quat2Mat(rot, d.qpos[3:7])
        # Free-joint qvel: linear velocity in world coordinates, angular in the body frame.
        return d.qpos[0:3].copy(), d.qpos[3:7].copy(), rot.reshape(3, 3).T @ d.qvel[0:3], d.qvel[3:6].copy()

    # -- twin-only helpers ----------------------------------------------------------------
    @property
    def time(self) -> float:
        return float(self.data.time)

    def true_joint_positions(self) -> np.ndarray:
        return self.data.qpos[self.index.qpos].copy()
