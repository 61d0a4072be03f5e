"""The neck-head chain for the engine: head pose from the configuration and back, per tick.

The configuration c_t = (torso position, torso orientation, neck joints); the
policy commands need the head pose: the height of the head joint centre and
the head orientation, both in path coordinates. The chain is the character's
(sim/reference/kinematics.py reads its geometry from the MuJoCo model and the
same ``Kinematics`` checks it): a lower neck pitch at the torso
(``neck_forward``), a straight link of length L to the head joint centre, then
pitch, yaw and roll there, so

    head orientation  R_h = R_t Ry(q_forward + q_pitch) Rz(q_yaw) Rx(q_roll)
    head centre       p_h = p_t + R_t (b + Ry(q_forward) (0, 0, L))

``HeadChain`` evaluates this (and its closed-form inverse, using the same
forward-leaning branch as ``Kinematics.neck_ik``) in plain floats, about
1-2 us a call, so the engine can afford it every tick.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco

from puppet.animation import quat as Q
from puppet.robot import ROBOT, RobotDescription

NECK_ORDER = ("neck_forward", "neck_pitch", "neck_yaw", "neck_roll")


@dataclass(frozen=True)
class HeadPose:
    """Head joint centre height (m, above the path frame's ground) and orientation (wxyz)."""

    height: float
    quat: Q.Quat


class HeadChain:
    """Scalar forward and inverse kinematics of the neck.

    Neck joint values are tuples in ROBOT's neck order (``ROBOT.indices("neck")``),
    which must be (neck_forward, neck_pitch, neck_yaw, neck_roll).
    """

    def __init__(self, model: mujoco.MjModel | None = None, robot: RobotDescription = ROBOT):
        from sim.reference.kinematics import Kinematics

        names = tuple(robot.joint_names[i] for i in robot.indices("neck"))
        if names != NECK_ORDER:
            raise ValueError(f"HeadChain expects the neck joints {NECK_ORDER}, ROBOT has {names}")
        kin = Kinematics(model, robot)
        self.base = tuple(float(v) for v in kin.neck_base)  # m, neck_forward joint in the torso frame
        self.length = float(kin.neck_length)  # m, neck_forward axis to the head joint centre
        neck = [robot.joints[i] for i in robot.indices("neck")]
        self.lower = tuple(j.lower for j in neck)
        self.upper = tuple(j.upper for j in neck)
        self.nominal_neck = tuple(j.nominal for j in neck)
        self.nominal_torso_pos = (0.0, 0.0, robot.nominal_torso_height)
        self.nominal_head = self.forward(self.nominal_torso_pos, Q.IDENTITY, self.nominal_neck)

    def forward(self, torso_pos: tuple[float, float, float], torso_quat: Q.Quat,
                neck: tuple[float, ...]) -> HeadPose:
        """Head pose of the configuration (torso position m, torso orientation, neck rad)."""
        fwd, pitch, yaw, roll = neck
        # Height: z of p_t + R_t (b + Ry(fwd) (0, 0, L)); only R_t's last row matters.
        r3 = Q.to_matrix_rows(torso_quat)[2]
        L = self.length
        v = (self.base[0] + L * math.sin(fwd), self.base[1], self.base[2] + L * math.cos(fwd))
        height = torso_pos[2] + r3[0] * v[0] + r3[1] * v[1] + r3[2] * v[2]
        a = 0.5 * (fwd + pitch)
        qy = (math.cos(a), 0.0, math.sin(a), 0.0)
        qz = (math.cos(0.5 * yaw), 0.0, 0.0, math.sin(0.5 * yaw))
        qx = (math.cos(0.5 * roll), math.sin(0.5 * roll), 0.0, 0.0)
        return HeadPose(height, Q.mul(Q.mul(Q.mul(torso_quat, qy), qz), qx))

    def inverse(self, torso_pos: tuple[float, float, float], torso_quat: Q.Quat,
                head: HeadPose) -> tuple[float, float, float, float]:
        """Neck joints that put the head at ``head`` for this torso, clipped to the joint ranges.

        Unreachable heights give the nearest reachable one; orientations beyond the joint
        ranges are clipped joint by joint.
        """
        rel = Q.to_matrix_rows(Q.mul(Q.conj(torso_quat), head.quat))  # Ry(a) Rz(yaw) Rx(roll)
        s = rel[1][0]
        yaw = math.asin(1.0 if s > 1.0 else -1.0 if s < -1.0 else s)
        roll = math.atan2(-rel[1][2], rel[1][1])
        pitch_sum = math.atan2(-rel[2][0], rel[0][0])
        r3 = Q.to_matrix_rows(torso_quat)[2]
        L = self.length
        rho = L * math.hypot(r3[0], r3[2])
        phi0 = math.atan2(r3[0], r3[2])
        c = (head.height - torso_pos[2]
             - (r3[0] * self.base[0] + r3[1] * self.base[1] + r3[2] * self.base[2]))
        ratio = c / rho if rho > 1e-9 else 1.0
        fwd = phi0 + math.acos(1.0 if ratio > 1.0 else -1.0 if ratio < -1.0 else ratio)
        lo, hi = self.lower, self.upper
        fwd = min(max(fwd, lo[0]), hi[0])
        return (fwd, min(max(pitch_sum - fwd, lo[1]), hi[1]), min(max(yaw, lo[2]), hi[2]),
                min(max(roll, lo[3]), hi[3]))
