"""The neck-head chain for the engine: head pose from the configuration and back, per tick.

The configuration c_t = (torso position, torso orientation, neck joints); the
policy commands need the head pose: the height of the head joint centre and
the head orientation, both in path coordinates. The chain is the character's
(puppet/control/robot_kinematics.py reads its geometry from the MuJoCo model and the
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
from typing import NamedTuple

import mujoco

from puppet.animation import quat as Q
from puppet.robot import ROBOT, RobotDescription

NECK_ORDER = ("neck_forward", "neck_pitch", "neck_yaw", "neck_roll")


def _clamp(x: float, lo: float, hi: float) -> float:
    """Exactly ``min(max(x, lo), hi)`` (NaN and signed zeros alike), at a fraction of the
    cost: the builtins take ~0.1 us a call, which adds up at 50 Hz."""
    x = lo if lo > x else x
    return hi if hi < x else x


class Configuration(NamedTuple):
    """The robot configuration c_t the engine works on (leg joints are not part of it).

    ``torso_pos`` (x, y, z) m and ``torso_quat`` (w, x, y, z) in path coordinates;
    ``neck`` the neck joints in ROBOT's neck order, rad.
    """

    torso_pos: tuple[float, float, float]
    torso_quat: Q.Quat
    neck: tuple[float, ...]


class HeadPose(NamedTuple):
    """Head joint centre height (m, above the path frame's ground) and orientation (wxyz)."""

    height: float
    quat: Q.Quat


class HeadChain:
    """Scalar forward and inverse kinematics of the neck.

    Neck joint values are tuples in ROBOT's neck order (``ROBOT.indices("neck")``),
    which must be (neck_forward, neck_pitch, neck_yaw, neck_roll).
    """

    def __init__(self, model: mujoco.MjModel | None = None, robot: RobotDescription = ROBOT):
        from puppet.control.robot_kinematics import Kinematics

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
        w, x, y, z = torso_quat
        # Height: z of p_t + R_t (b + Ry(fwd) (0, 0, L)); only R_t's last row matters. (Float
        # literals throughout: mixed int/float arithmetic is slower in CPython, same results.)
        r30, r31 = 2.0 * (x * z - w * y), 2.0 * (y * z + w * x)
        r32 = 1.0 - 2.0 * (x * x + y * y)
        L, b = self.length, self.base
        height = (torso_pos[2] + r30 * (b[0] + L * math.sin(fwd)) + r31 * b[1]
                  + r32 * (b[2] + L * math.cos(fwd)))
        # Ry(fwd + pitch) Rz(yaw) Rx(roll), expanded.
        a = 0.5 * (fwd + pitch)
        ca, sa = math.cos(a), math.sin(a)
        cy, sy = math.cos(0.5 * yaw), math.sin(0.5 * yaw)
        cr, sr = math.cos(0.5 * roll), math.sin(0.5 * roll)
        local = (ca * cy * cr - sa * sy * sr, ca * cy * sr + sa * sy * cr,
                 sa * cy * cr + ca * sy * sr, ca * sy * cr - sa * cy * sr)
        return HeadPose(height, Q.mul(torso_quat, local))

    def reach(self, torso_pos: tuple[float, float, float], torso_quat: Q.Quat) -> float:
        """The highest head joint centre (m) the neck can reach from this torso pose."""
        w, x, y, z = torso_quat
        r30, r31 = 2.0 * (x * z - w * y), 2.0 * (y * z + w * x)
        r32 = 1.0 - 2.0 * (x * x + y * y)
        b = self.base
        return torso_pos[2] + r30 * b[0] + r31 * b[1] + r32 * b[2] + self.length * math.hypot(r30, r32)

    def inverse(self, torso_pos: tuple[float, float, float], torso_quat: Q.Quat,
                head: HeadPose) -> tuple[float, float, float, float]:
        """Neck joints that put the head at ``head`` for this torso, clipped to the joint ranges.

        The forward-leaning branch of ``Kinematics.neck_ik``. Orientation has priority: when
        the height would push neck_pitch out of its range, the height gives way. Unreachable
        heights give the nearest reachable one; orientations beyond the joint ranges are
        clipped joint by joint.
        """
        # rel = R_t^T R_h = Ry(a) Rz(yaw) Rx(roll); only five of its entries are needed.
        w, x, y, z = Q.mul(Q.conj(torso_quat), head.quat)
        s = 2.0 * (x * y + w * z)  # rel[1][0]
        yaw = math.asin(1.0 if s > 1.0 else -1.0 if s < -1.0 else s)
        # roll from -rel[1][2], rel[1][1]; pitch_sum from -rel[2][0], rel[0][0]
        roll = math.atan2(-2.0 * (y * z - w * x), 1.0 - 2.0 * (x * x + z * z))
        pitch_sum = math.atan2(-2.0 * (x * z - w * y), 1.0 - 2.0 * (y * y + z * z))
        w, x, y, z = torso_quat
        r30, r31 = 2.0 * (x * z - w * y), 2.0 * (y * z + w * x)
        r32 = 1.0 - 2.0 * (x * x + y * y)
        L, b = self.length, self.base
        rho = L * math.hypot(r30, r32)
        phi0 = math.atan2(r30, r32)
        c = head.height - torso_pos[2] - (r30 * b[0] + r31 * b[1] + r32 * b[2])
        ratio = c / rho if rho > 1e-9 else 1.0
        fwd = phi0 + math.acos(1.0 if ratio > 1.0 else -1.0 if ratio < -1.0 else ratio)
        lo, hi = self.lower, self.upper
        # Orientation before height: keep neck_pitch = pitch_sum - fwd inside its range if the
        # forward joint can, and let the height give way.
        fwd = min(max(fwd, lo[0], pitch_sum - hi[1]), hi[0], pitch_sum - lo[1])
        fwd = _clamp(fwd, lo[0], hi[0])
        return (fwd, _clamp(pitch_sum - fwd, lo[1], hi[1]), _clamp(yaw, lo[2], hi[2]),
                _clamp(roll, lo[3], hi[3]))
