"""Batched kinematics of the character, read from its MuJoCo model.

Forward kinematics and the centre of mass walk the model's body tree (body
offsets, hinge axes, masses), so they follow the MJCF without a second copy
of its numbers. The analytic inverse kinematics (5-DoF legs, 4-DoF neck) reads
its link lengths from the same model and is checked against MuJoCo in the tests.

Leg IK: the hip yaw, roll and pitch axes meet at one point, and the knee and
ankle are parallel to the hip pitch axis, so the pitch axis must be
perpendicular to both the hip-to-ankle vector and the foot's forward axis.
That fixes hip yaw and roll in closed form; knee and hip pitch follow from the
two-link triangle and the ankle from the foot pitch. With no ankle roll the
foot's roll is not free: it is what the leg plane gives, and the rounded soles
roll on the ground. All arrays are batched over a leading N.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from puppet.model import load_model
from puppet.robot import ROBOT, RobotDescription


class KinematicsError(ValueError):
    """The model's geometry does not fit the analytic kinematics."""


@dataclass(frozen=True)
class LegGeometry:
    hip: np.ndarray  # (3,) hip joint centre in the torso frame, m
    thigh: float  # m, hip pitch axis to knee axis
    shin: float  # m, knee axis to ankle axis


@dataclass(frozen=True)
class SoleGeometry:
    points: np.ndarray  # (P, 3) capsule segment end points in the foot frame, m
    radius: float  # m
    x_range: tuple[float, float]  # sole extent along the foot x axis (with the radius), m
    half_width: float  # m, lateral extent of the sole about the foot centre line


def _unit_axis(model: mujoco.MjModel, j: int) -> int:
    axis = model.jnt_axis[j]
    k = int(np.argmax(np.abs(axis)))
    if not np.isclose(abs(axis[k]), 1.0) or axis[k] < 0:
        raise KinematicsError(f"joint {model.joint(j).name!r}: axis {axis} is not +x, +y or +z")
    return k


def _apply(R: np.ndarray, v: np.ndarray) -> np.ndarray:
    """(N, 3) = R (N, 3, 3) @ v (3,), using only v's non-zero components."""
    out = np.zeros(R.shape[:-1])
    for k in np.flatnonzero(v):
        out = out + R[:, :, k] * v[k]
    return out


def _rotate_columns(R: np.ndarray, axis: int, angle: np.ndarray) -> np.ndarray:
    """R @ rot_axis(axis, angle) for R (N, 3, 3), angle (N,), without a batched matmul."""
    c, s = np.cos(angle)[:, None], np.sin(angle)[:, None]
    i, j = [(1, 2), (2, 0), (0, 1)][axis]
    out = R.copy()
    out[:, :, i] = c * R[:, :, i] + s * R[:, :, j]
    out[:, :, j] = c * R[:, :, j] - s * R[:, :, i]
    return out


class Kinematics:
    """Forward kinematics, centre of mass and analytic IK for batches of poses."""

    def __init__(self, model: mujoco.MjModel | None = None, robot: RobotDescription = ROBOT):
        self.model = model if model is not None else load_model()
        self.robot = robot
        m = self.model
        torso = m.body(robot.torso_body).id
        if m.jnt_type[m.body_jntadr[torso]] != mujoco.mjtJoint.mjJNT_FREE:
            raise KinematicsError(f"body {robot.torso_body!r} must carry the free joint")
        joint_index = {name: i for i, name in enumerate(robot.joint_names)}
        # Body tree below the torso: (body, parent, offset, constant rotation, joint column, axis).
        self._bodies: list[tuple] = []
        for b in range(m.nbody):
            if b == 0 or b == torso:
                continue
            if m.body_jntnum[b] > 1:
                raise KinematicsError(f"body {m.body(b).name!r} has more than one joint")
            quat = m.body_quat[b]
            rot = None
            if not np.allclose(quat, [1, 0, 0, 0]):
                rot = np.empty(9)
                mujoco.mju_quat2Mat(rot, quat)
                rot = rot.reshape(3, 3)
            col, axis, anchor = -1, 0, np.zeros(3)
            if m.body_jntnum[b] == 1:
                j = m.body_jntadr[b]
                if m.jnt_type[j] != mujoco.mjtJoint.mjJNT_HINGE:
                    raise KinematicsError(f"joint {m.joint(j).name!r} is not a hinge")
                axis = _unit_axis(m, j)
                anchor = m.jnt_pos[j].copy()
                col = joint_index.get(m.joint(j).name, -1)  # show-function joints stay at 0
            self._bodies.append((b, int(m.body_parentid[b]), m.body_pos[b].copy(), rot, col, axis,
                                 anchor))
        self.torso = torso
        self.mass = m.body_mass.copy()
        self.total_mass = float(self.mass[1:].sum())
        self.ipos = m.body_ipos.copy()
        self.legs = tuple(self._leg_geometry(side) for side in ("left", "right"))
        self.feet = tuple(m.body(n).id for n in robot.foot_bodies)
        self.sole = self._sole_geometry(robot.foot_bodies[0])
        self.neck_base, self.neck_length = self._neck_geometry()
        self.head = m.body(robot.head_body).id
        self._leg_cols = tuple(np.array([robot.index(f"{side}_{n}") for n in
                                         ("hip_yaw", "hip_roll", "hip_pitch", "knee", "ankle")])
                               for side in ("left", "right"))
        self._neck_cols = np.array([robot.index(n) for n in
                                    ("neck_forward", "neck_pitch", "neck_yaw", "neck_roll")])

    # -- geometry read from the model ------------------------------------------------------
    def _leg_geometry(self, side: str) -> LegGeometry:
        m = self.model
        names = [f"{side}_{n}" for n in ("hip_yaw", "hip_roll", "hip_pitch", "knee", "ankle")]
        bodies = [m.body(m.joint(n).bodyid[0]).id for n in names]
        expect_axes = [2, 0, 1, 1, 1]
        for n, k in zip(names, expect_axes):
            if _unit_axis(m, m.joint(n).id) != k:
                raise KinematicsError(f"joint {n!r}: expected axis {'xyz'[k]}")
            if np.any(m.jnt_pos[m.joint(n).id] != 0):
                raise KinematicsError(f"joint {n!r}: anchor must be the body origin")
        if m.body_parentid[bodies[0]] != self.torso:
            raise KinematicsError(f"{names[0]!r} must hang from the torso")
        for b in bodies[1:3]:
            if np.any(m.body_pos[b] != 0):
                raise KinematicsError(f"body {m.body(b).name!r}: hip axes must intersect")
        thigh, shin = m.body_pos[bodies[3]], m.body_pos[bodies[4]]
        for vec, what in ((thigh, "thigh"), (shin, "shin")):
            if not np.allclose(vec[:2], 0) or vec[2] >= 0:
                raise KinematicsError(f"{side} {what} must point straight down at zero angles")
        return LegGeometry(hip=m.body_pos[bodies[0]].copy(), thigh=float(-thigh[2]),
                           shin=float(-shin[2]))

    def _sole_geometry(self, foot: str) -> SoleGeometry:
        m = self.model
        fid = m.body(foot).id
        pts, radius = [], None
        for g in range(m.ngeom):
            if m.geom_bodyid[g] != fid or m.geom_type[g] != mujoco.mjtGeom.mjGEOM_CAPSULE:
                continue
            if not m.geom_conaffinity[g] & 1:
                continue
            rot = np.empty(9)
            mujoco.mju_quat2Mat(rot, m.geom_quat[g])
            half = rot.reshape(3, 3)[:, 2] * m.geom_size[g][1]
            pts += [m.geom_pos[g] - half, m.geom_pos[g] + half]
            radius = float(m.geom_size[g][0])
        if radius is None:
            raise KinematicsError(f"body {foot!r}: no floor-contact capsule soles found")
        pts = np.array(pts)
        x_range = (float(pts[:, 0].min() - radius), float(pts[:, 0].max() + radius))
        return SoleGeometry(points=pts, radius=radius, x_range=x_range,
                            half_width=float(np.abs(pts[:, 1]).max() + radius))

    def _neck_geometry(self) -> tuple[np.ndarray, float]:
        m = self.model
        base = m.body(m.joint("neck_forward").bodyid[0])
        top = m.body(m.joint("neck_pitch").bodyid[0])
        if base.parentid[0] != self.torso or not np.allclose(top.pos[:2], 0):
            raise KinematicsError("neck: expected a straight link from the torso to the head "
                                  "joints")
        for n in ("neck_yaw", "neck_roll"):
            if np.any(m.body(m.joint(n).bodyid[0]).pos != 0):
                raise KinematicsError(f"neck: joint {n!r} must sit at the head joint centre")
        return base.pos.copy(), float(top.pos[2])

    # -- forward kinematics ----------------------------------------------------------------
    def _chain(self, torso_pos: np.ndarray, torso_R: np.ndarray, q: np.ndarray
               ) -> tuple[dict[int, np.ndarray], dict[int, np.ndarray]]:
        """Body origins {body: (N, 3)} and rotations {body: (N, 3, 3)} down the tree."""
        pos, rot = {self.torso: torso_pos}, {self.torso: torso_R}
        for b, parent, offset, const, col, axis, anchor in self._bodies:
            Rp = rot[parent]
            p = pos[parent] + _apply(Rp, offset)
            R = Rp if const is None else Rp @ const
            if col >= 0:
                R_joint = _rotate_columns(R, axis, q[:, col])
                if np.any(anchor):
                    p = p + _apply(R, anchor) - _apply(R_joint, anchor)
                R = R_joint
            pos[b], rot[b] = p, R
        return pos, rot

    def forward(self, torso_pos: np.ndarray, torso_R: np.ndarray, q: np.ndarray
                ) -> tuple[np.ndarray, np.ndarray]:
        """Body origins (N, nbody, 3) and rotations (N, nbody, 3, 3) in world coordinates.

        torso_pos (N, 3), torso_R (N, 3, 3), q (N, J) in ROBOT order; show-function joints
        are at zero. Entry 0 (the world body) is the identity at the origin.
        """
        pos, rot = self._chain(torso_pos, torso_R, q)
        n = torso_pos.shape[0]
        out_p = np.zeros((n, self.model.nbody, 3))
        out_R = np.zeros((n, self.model.nbody, 3, 3))
        out_R[:, 0] = np.eye(3)
        for b in pos:
            out_p[:, b], out_R[:, b] = pos[b], rot[b]
        return out_p, out_R

    def com(self, torso_pos: np.ndarray, torso_R: np.ndarray, q: np.ndarray) -> np.ndarray:
        """(N, 3) whole-body centre of mass (m, world) of the pose."""
        pos, rot = self._chain(torso_pos, torso_R, q)
        total = np.zeros_like(torso_pos)
        for b in pos:
            if self.mass[b] > 0:
                total += self.mass[b] * (pos[b] + _apply(rot[b], self.ipos[b]))
        return total / self.total_mass

    def sole_bottom(self, foot_R: np.ndarray) -> np.ndarray:
        """(N,) height of the lowest sole point relative to the ankle (negative), m."""
        z = foot_R[:, 2, :] @ self.sole.points.T
        return z.min(axis=1) - self.sole.radius

    # -- inverse kinematics ----------------------------------------------------------------
    def leg_ik(self, side: int, torso_pos: np.ndarray, torso_R: np.ndarray,
               ankle: np.ndarray, foot_x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Joint angles (N, 5) (hip yaw, roll, pitch, knee, ankle) and the foot rotation (N, 3, 3).

        side 0 = left, 1 = right. ``ankle`` (N, 3) is the target ankle position in world
        coordinates, ``foot_x`` (N, 3) the target direction of the foot's forward axis. Out of
        reach targets get the straight (or fully bent) leg in the right direction. Angles are
        not clipped to the joint ranges here.
        """
        geo = self.legs[side]
        d = np.einsum("nji,nj->ni", torso_R, ankle - torso_pos) - geo.hip  # torso frame
        b = np.einsum("nji,nj->ni", torso_R, foot_x)
        a = np.cross(b, d)  # the pitch axis is perpendicular to the leg and the foot
        a /= np.linalg.norm(a, axis=-1, keepdims=True)
        roll = np.arcsin(np.clip(a[:, 2], -1, 1))
        yaw = np.arctan2(-a[:, 0], a[:, 1])
        cy, sy, cr, sr = np.cos(yaw), np.sin(yaw), np.cos(roll), np.sin(roll)

        def in_plane(v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
            # x and z of Rx(-roll) Rz(-yaw) v: coordinates in the leg plane.
            return cy * v[:, 0] + sy * v[:, 1], -sr * (-sy * v[:, 0] + cy * v[:, 1]) + cr * v[:, 2]

        ex, ez = in_plane(d)
        cx, cz = in_plane(b)
        L1, L2 = geo.thigh, geo.shin
        dist = np.clip(np.hypot(ex, ez), abs(L1 - L2) + 1e-9, L1 + L2)
        knee = -np.arccos(np.clip((dist ** 2 - L1 ** 2 - L2 ** 2) / (2 * L1 * L2), -1, 1))
        pitch = np.arctan2(-ex, -ez) - np.arctan2(L2 * np.sin(knee), L1 + L2 * np.cos(knee))
        foot_pitch = np.arctan2(-cz, cx)
        ankle_angle = foot_pitch - pitch - knee
        # Foot axes in the torso frame: x = Rz Rx (cos s, 0, -sin s), y = the pitch axis.
        cs, ss = np.cos(foot_pitch), np.sin(foot_pitch)
        fx = np.stack([cy * cs - sy * sr * ss, sy * cs + cy * sr * ss, -cr * ss], axis=-1)
        axes = np.stack([fx, a, np.cross(fx, a)], axis=-1)
        foot_R = torso_R @ axes
        return np.stack([yaw, roll, pitch, knee, ankle_angle], axis=-1), foot_R

    def neck_ik(self, torso_pos: np.ndarray, torso_R: np.ndarray, head_z: np.ndarray,
                head_R: np.ndarray, reach_softness: float = 0.0) -> np.ndarray:
        """Neck angles (N, 4) (neck_forward, neck_pitch, neck_yaw, neck_roll) for a head target.

        head_z (N,) is the target height of the head joint centre (m), head_R (N, 3, 3) the
        target head orientation. Neck forward sets the height (the forward-leaning branch),
        the head joints the orientation. Unreachable targets give the nearest reachable
        height and the orientation clipped to the joint ranges.

        ``reach_softness`` (m) > 0 replaces the hard height limit with a smooth minimum of
        that width: at the top of its arc the neck angle changes without bound for a small
        change of height, so moving targets (a head bob) need it to keep velocities bounded.
        """
        rel = np.swapaxes(torso_R, -1, -2) @ head_R  # = Ry(nf + np) Rz(yaw) Rx(roll)
        yaw = np.arcsin(np.clip(rel[:, 1, 0], -1, 1))
        roll = np.arctan2(-rel[:, 1, 2], rel[:, 1, 1])
        pitch_sum = np.arctan2(-rel[:, 2, 0], rel[:, 0, 0])
        r3 = torso_R[:, 2, :]
        L = self.neck_length
        rho = L * np.hypot(r3[:, 0], r3[:, 2])
        phi0 = np.arctan2(r3[:, 0], r3[:, 2])
        C = head_z - torso_pos[:, 2] - r3 @ self.neck_base
        if reach_softness > 0:
            C = 0.5 * (C + rho - np.sqrt((C - rho) ** 2 + reach_softness ** 2))
        forward = phi0 + np.arccos(np.clip(C / rho, -1, 1))
        lo, hi = self.robot.lower[self._neck_cols], self.robot.upper[self._neck_cols]
        forward = np.clip(forward, lo[0], hi[0])
        angles = np.stack([forward, pitch_sum - forward, yaw, roll], axis=-1)
        return np.clip(angles, lo, hi)

    @property
    def leg_columns(self) -> tuple[np.ndarray, np.ndarray]:
        """Joint-order indices of (hip yaw, roll, pitch, knee, ankle) for the left and right leg."""
        return self._leg_cols

    @property
    def neck_columns(self) -> np.ndarray:
        return self._neck_cols
