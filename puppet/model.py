"""Load the character's MuJoCo model with the robot description applied.

The MJCF (sim/character/puppet.xml) holds geometry, masses and show-function
parts. Joint ranges, reflected inertia (armature), one torque motor per
actuated joint and the physics rate come from ``puppet.robot`` so that there
is one source of truth. Training and the twin both load the model here.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np

from puppet.robot import LOWLEVEL_RATE_HZ, MODEL_PATH, ROBOT, RobotDescription


class ModelError(ValueError):
    """The MJCF does not match the robot description."""


FIXED_BASE_HEIGHT = 0.45  # m: torso height when welded to the world, feet clear of the floor


def load_spec(path: Path | str = MODEL_PATH, robot: RobotDescription = ROBOT,
              fixed_base: bool = False) -> mujoco.MjSpec:
    """The model spec with the description's joint ranges, armature and motors applied.

    ``fixed_base`` removes the free joint and hangs the torso in the air (bench tests).
    """
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"{path}: robot model not found")
    spec = mujoco.MjSpec.from_file(str(path))
    spec.option.timestep = 1.0 / LOWLEVEL_RATE_HZ
    if fixed_base:
        torso = spec.body(robot.torso_body)
        spec.delete(spec.joint("root"))
        torso.pos = [0.0, 0.0, FIXED_BASE_HEIGHT]
    for joint in robot.joints:
        mj_joint = spec.joint(joint.name)
        if mj_joint is None:
            raise ModelError(f"{path}: joint {joint.name!r} of the robot description is missing")
        mj_joint.range = [joint.lower, joint.upper]
        mj_joint.limited = mujoco.mjtLimited.mjLIMITED_TRUE
        mj_joint.armature = robot.actuator(joint).armature
        motor = spec.add_actuator()
        motor.name = joint.name
        motor.target = joint.name
        motor.trntype = mujoco.mjtTrn.mjTRN_JOINT
        motor.set_to_motor()
        # The actuator model clamps torque itself; the wide range only guards against NaN blow-ups.
        tau = robot.actuator(joint).tau_max
        motor.ctrlrange = [-2 * tau, 2 * tau]
        motor.ctrllimited = mujoco.mjtLimited.mjLIMITED_TRUE
    return spec


def nominal_qpos(model: mujoco.MjModel, robot: RobotDescription = ROBOT) -> np.ndarray:
    """The nominal standing pose: torso at its nominal height, joints at nominal."""
    qpos = model.qpos0.copy()
    if model.jnt_type[0] == mujoco.mjtJoint.mjJNT_FREE:
        qpos[2] = robot.nominal_torso_height
    for joint in robot.joints:
        qpos[model.joint(joint.name).qposadr[0]] = joint.nominal
    return qpos


def load_model(path: Path | str = MODEL_PATH, robot: RobotDescription = ROBOT,
               fixed_base: bool = False) -> mujoco.MjModel:
    """Compile the character model; adds the keyframe ``nominal`` (the standing pose)."""
    spec = load_spec(path, robot, fixed_base)
    model = spec.compile()
    key = spec.add_key()
    key.name = "nominal"
    key.qpos = nominal_qpos(model, robot)
    return spec.compile()


@dataclass(frozen=True)
class ModelIndex:
    """Addresses of the description's joints and key bodies in a compiled model."""

    qpos: np.ndarray  # (J,) qpos address of each actuated joint, in description order
    qvel: np.ndarray  # (J,) dof address of each actuated joint
    ctrl: np.ndarray  # (J,) actuator index of each joint's torque motor
    antenna_qpos: np.ndarray  # (2,)
    antenna_ctrl: np.ndarray  # (2,)
    torso: int
    head: int
    feet: np.ndarray  # (2,) body ids, left then right

    @classmethod
    def of(cls, model: mujoco.MjModel, robot: RobotDescription = ROBOT) -> "ModelIndex":
        def joint(name: str):
            return model.joint(name)

        return cls(
            qpos=np.array([joint(n).qposadr[0] for n in robot.joint_names]),
            qvel=np.array([joint(n).dofadr[0] for n in robot.joint_names]),
            ctrl=np.array([model.actuator(n).id for n in robot.joint_names]),
            antenna_qpos=np.array([joint(n).qposadr[0] for n in robot.show.antenna_joints]),
            antenna_ctrl=np.array([model.actuator(n).id for n in robot.show.antenna_joints]),
            torso=model.body(robot.torso_body).id,
            head=model.body(robot.head_body).id,
            feet=np.array([model.body(n).id for n in robot.foot_bodies]),
        )
