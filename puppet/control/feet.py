"""Forward kinematics of the state estimate: where the feet are, for the path frame.

Training reads the feet from MuJoCo sensors of the simulated robot; at runtime
the same quantities (foot body positions and headings in the world) come from
the state estimate (torso pose + measured joint positions) through
``mj_kinematics`` on a private MjData, so the standing path frame converges to
the same feet frame in both.
"""

from __future__ import annotations

import mujoco
import numpy as np

from puppet.control.path_frame import feet_frame
from puppet.model import ModelIndex, load_model
from puppet.robot import ROBOT, RobotDescription


class FeetKinematics:
    """Feet poses of one robot from (torso position, torso quaternion, joint positions)."""

    def __init__(self, model: mujoco.MjModel | None = None, robot: RobotDescription = ROBOT):
        self.model = model if model is not None else load_model(robot=robot)
        if self.model.jnt_type[0] != mujoco.mjtJoint.mjJNT_FREE:
            raise ValueError("FeetKinematics needs the free-base model (the torso pose is an input)")
        self.data = mujoco.MjData(self.model)
        self.index = ModelIndex.of(self.model, robot)
        self.data.qpos[:] = self.model.key("nominal").qpos
        qpos = self.index.qpos  # a slice when consecutive (as in the robot's model): cheaper per tick
        consecutive = np.array_equal(qpos, np.arange(qpos[0], qpos[0] + len(qpos)))
        self._joint_qpos = slice(int(qpos[0]), int(qpos[0]) + len(qpos)) if consecutive else qpos

    def feet(self, torso_pos: np.ndarray, torso_quat: np.ndarray, q: np.ndarray
             ) -> tuple[np.ndarray, np.ndarray]:
        """Feet xy (2, 2) world m and yaw (2,) rad, left then right (inertial frames).

        torso_pos (3,) world m, torso_quat (4,) wxyz, q (J,) rad in ROBOT.joint_names order.
        """
        d = self.data
        d.qpos[0:3] = torso_pos
        d.qpos[3:7] = torso_quat
        d.qpos[self._joint_qpos] = q
        mujoco.mj_kinematics(self.model, d)
        feet = self.index.feet
        # The training sensors (framepos/framequat of objtype "body") report the body's
        # inertial frame: xipos and ximat, not the body frame.
        mat = d.ximat[feet]
        return d.xipos[feet, :2], np.arctan2(mat[:, 3], mat[:, 0])  # fancy indexing copies

    def frame(self, torso_pos: np.ndarray, torso_quat: np.ndarray, q: np.ndarray) -> np.ndarray:
        """The feet frame (3,) = (x, y, yaw) that the standing path frame converges to."""
        xy, yaw = self.feet(torso_pos, torso_quat, q)
        return feet_frame(xy[None], yaw[None])[0]
