"""Whole-body pose from task-space targets: torso pose, feet, head; optional CoM balancing.

Every generator (standing, walking, episodic) describes a pose by its torso
pose, the two ankle targets with the feet's forward axes, and the head joint
centre height with the head orientation. ``PoseSolver`` turns that into joint
angles in ROBOT order with the analytic IK of ``Kinematics``, keeps grounded
feet touching the floor when the leg plane rolls them on their rounded soles,
and can shift the torso horizontally so that the centre of mass lands on a
target point (the middle of the support polygon).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from puppet.control.robot_kinematics import Kinematics


@dataclass
class PoseTargets:
    """Task-space targets for N poses (world coordinates, metres, radians).

    torso_pos (N, 3), torso_R (N, 3, 3); ankle (N, 2, 3) ankle targets (left, right) for a
    flat foot (the solver lifts an ankle by as much as the foot's roll lowers its sole, so a
    planted foot keeps touching the floor); foot_x (N, 2, 3) unit forward axes of the feet;
    head_z (N,) head joint centre height; head_R (N, 3, 3) head orientation.
    """

    torso_pos: np.ndarray
    torso_R: np.ndarray
    ankle: np.ndarray
    foot_x: np.ndarray
    head_z: np.ndarray
    head_R: np.ndarray


class PoseSolver:
    """Joint angles for ``PoseTargets``; clipped to the ROBOT joint ranges."""

    def __init__(self, kin: Kinematics | None = None, ground_iterations: int = 1,
                 reach_softness: float = 0.0):
        self.kin = kin if kin is not None else Kinematics()
        self.ground_iterations = ground_iterations
        self.reach_softness = reach_softness  # m, see Kinematics.neck_ik
        self.flat_bottom = float(self.kin.sole_bottom(np.eye(3)[None])[0])  # m, below the ankle
        self.lower, self.upper = self.kin.robot.lower, self.kin.robot.upper
        self._gain: float | None = None  # CoM-per-torso shift, measured on first balance()

    def legs(self, t: PoseTargets, q: np.ndarray) -> np.ndarray:
        """Fill the leg columns of q (N, J) in place; returns the foot rotations (N, 2, 3, 3)."""
        kin = self.kin
        foot_R = np.zeros(t.ankle.shape[:2] + (3, 3))
        for side in (0, 1):
            ankle = t.ankle[:, side].copy()
            legs, R = kin.leg_ik(side, t.torso_pos, t.torso_R, ankle, t.foot_x[:, side])
            for _ in range(self.ground_iterations):
                # A rolled or pitched sole reaches lower than a flat one: lift the ankle by that
                # (for swing feet too, so the correction never switches on or off).
                lift = self.flat_bottom - kin.sole_bottom(R)
                ankle[:, 2] = t.ankle[:, side, 2] + lift
                legs, R = kin.leg_ik(side, t.torso_pos, t.torso_R, ankle, t.foot_x[:, side])
            q[:, kin.leg_columns[side]] = legs
            foot_R[:, side] = R
        return foot_R

    def solve(self, t: PoseTargets, neck: np.ndarray | None = None) -> np.ndarray:
        """(N, J) joint angles, clipped to the joint ranges. ``neck``: neck joint angles to keep,
        (K,) or (N, K) in neck-column order, instead of solving them for the head target."""
        n = t.torso_pos.shape[0]
        q = np.zeros((n, self.kin.robot.num_joints))
        q[:, self.kin.neck_columns] = (self.kin.neck_ik(t.torso_pos, t.torso_R, t.head_z, t.head_R,
                                                        self.reach_softness) if neck is None else neck)
        self.legs(t, q)
        return np.clip(q, self.lower, self.upper)

    def com(self, t: PoseTargets, q: np.ndarray) -> np.ndarray:
        """(N, 3) centre of mass of the pose."""
        return self.kin.com(t.torso_pos, t.torso_R, q)

    def balance(self, t: PoseTargets, com_xy: np.ndarray, iterations: int = 3,
                tol: float = 1e-4, neck: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Shift ``t.torso_pos`` in x, y (in place) so the CoM lies over ``com_xy`` (N, 2).

        Returns the joint angles (N, J) and the remaining horizontal CoM error (N, 2), m.
        The torso moves the CoM a little less than itself (the feet stay put), so each
        step divides the error by that sensitivity, measured once on the first pose seen.
        ``neck``: as for ``solve``.
        """
        q = self.solve(t, neck)
        err = com_xy - self.com(t, q)[:, :2]
        for _ in range(iterations):
            if np.all(np.abs(err) < tol):
                break
            if self._gain is None:
                self._gain = self._sensitivity(t, neck)
            t.torso_pos[:, :2] += err / self._gain
            q = self.solve(t, neck)
            err = com_xy - self.com(t, q)[:, :2]
        return q, err

    def _sensitivity(self, t: PoseTargets, neck: np.ndarray | None, step: float = 0.01) -> float:
        """d(CoM x) / d(torso x) at the first pose of the batch (about the upper-body share)."""
        first = (np.array(getattr(t, f)[:1]) for f in PoseTargets.__dataclass_fields__)
        probe = PoseTargets(*first)
        neck = None if neck is None else np.atleast_2d(neck)[:1]  # (K,) or (N, K): the first pose's
        c0 = self.com(probe, self.solve(probe, neck))[0, 0]
        probe.torso_pos[:, 0] += step
        c1 = self.com(probe, self.solve(probe, neck))[0, 0]
        return float((c1 - c0) / step)
