"""The perpetual (standing) reference f_perp(path frame, g_perp) (paper, Animation Input).

A static whole-body pose: the torso takes the commanded height and ZYX
orientation in path coordinates, both feet stay planted flat at the nominal
stance in the path frame (the path frame sits between the feet), the neck
solves for the head height and orientation offsets, and the torso shifts
horizontally so the centre of mass projects onto the middle of the support
polygon. Evaluated directly, vectorised over N environments.

What the geometry cannot do is done as closely as it can: the neck is
vertical at the nominal pose, so a head above its nominal height is only
reachable with the torso raised or pitched back, and head yaw beyond the
neck's range relative to the torso is clipped.
"""

from __future__ import annotations

import numpy as np

from puppet.control.commands import StandCommand
from puppet.control.robot_kinematics import Kinematics
from sim.reference.pose import PoseSolver, PoseTargets
from puppet.control.rotations import euler_zyx, matrix_to_quat, rot_axis
from sim.reference.state import RefState

_CMD = {name: i for i, name in enumerate(StandCommand.names())}


class StandingReference:
    """f_perp. ``evaluate(path_frame (N, 3) (x, y, yaw), cmd (N, 8) StandCommand order)``."""

    def __init__(self, solver: PoseSolver | None = None, balance_iterations: int = 1):
        self.solver = solver if solver is not None else PoseSolver()
        kin: Kinematics = self.solver.kin
        self.kin = kin
        self.balance_iterations = balance_iterations
        # Nominal stance in path coordinates: each ankle under its hip, the path frame between.
        self.stance = np.array([[0.0, leg.hip[1]] for leg in kin.legs])  # (2, 2) m
        self.ankle_height = -self.solver.flat_bottom  # m
        # The support polygon's middle: between the feet, at the middle of the sole length.
        self.support_centre = np.array([0.5 * sum(kin.sole.x_range), 0.0])  # path coords, m
        head0 = kin.neck_base + np.array([0.0, 0.0, kin.neck_length])
        self.nominal_head_z = kin.robot.nominal_torso_height + float(head0[2])  # m
        self._torso_offset = np.zeros(2)  # learned from the nominal pose: a better first guess
        self._torso_offset = self.evaluate(np.zeros((1, 3)),
                                           StandCommand().to_array()[None]).torso_pos[0, :2]

    def targets(self, path_frame: np.ndarray, cmd: np.ndarray) -> PoseTargets:
        """Task-space targets for the command (clipped to its declared ranges)."""
        path_frame = np.asarray(path_frame, dtype=float).reshape(-1, 3)
        cmd = np.clip(np.asarray(cmd, dtype=float).reshape(-1, len(_CMD)),
                      StandCommand.lower(), StandCommand.upper())
        n = path_frame.shape[0]
        if cmd.shape[0] != n:
            raise ValueError(f"path_frame has {n} rows but cmd has {cmd.shape[0]}")
        px, py, yaw = path_frame.T
        Rz = rot_axis(2, yaw)
        c = {k: cmd[:, i] for k, i in _CMD.items()}
        torso_R = Rz @ euler_zyx(c["torso_roll"], c["torso_pitch"], c["torso_yaw"])
        head_R = Rz @ euler_zyx(c["head_roll"], c["head_pitch"], c["head_yaw"])
        xy = np.stack([px, py], -1)
        rot2 = Rz[:, :2, :2]
        torso_xy = xy + (rot2 @ self._torso_offset)
        torso_pos = np.concatenate([torso_xy, c["torso_height"][:, None]], axis=-1)
        ankle = np.zeros((n, 2, 3))
        for side in (0, 1):
            ankle[:, side, :2] = xy + rot2 @ self.stance[side]
        ankle[:, :, 2] = self.ankle_height
        foot_x = np.repeat(Rz[:, None, :, 0], 2, axis=1)
        return PoseTargets(torso_pos=torso_pos, torso_R=torso_R, ankle=ankle, foot_x=foot_x,
                           head_z=self.nominal_head_z + c["head_height"], head_R=head_R)

    def support_centre_world(self, path_frame: np.ndarray) -> np.ndarray:
        """(N, 2) world xy of the support polygon's middle for the nominal stance."""
        path_frame = np.asarray(path_frame, dtype=float).reshape(-1, 3)
        Rz = rot_axis(2, path_frame[:, 2])[:, :2, :2]
        return path_frame[:, :2] + Rz @ self.support_centre

    def evaluate(self, path_frame: np.ndarray, cmd: np.ndarray) -> RefState:
        """The standing reference for N environments; velocities are zero (a static pose)."""
        t = self.targets(path_frame, cmd)
        q, _ = self.solver.balance(t, self.support_centre_world(path_frame),
                                   iterations=self.balance_iterations)
        n = q.shape[0]
        zeros3 = np.zeros((n, 3))
        return RefState(torso_pos=t.torso_pos, torso_quat=matrix_to_quat(t.torso_R),
                        torso_linvel=zeros3, torso_angvel=zeros3.copy(), q=q,
                        qdot=np.zeros_like(q), contact=np.ones((n, 2), bool))
