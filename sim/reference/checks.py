"""Measure a reference on the MuJoCo model: feet, soles, CoM and the support polygon.

Used by the tests and the preview to check references against the real model
(not against the analytic kinematics that produced them).
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from puppet.model import ModelIndex
from puppet.robot import ROBOT
from sim.reference.state import RefState


@dataclass
class Measured:
    """Per state: ankle (N, 2, 3) world, sole_low (N, 2) lowest sole point height (m),
    foot_R (N, 2, 3, 3), com (N, 3), head (N, 3) head joint centre."""

    ankle: np.ndarray
    sole_low: np.ndarray
    foot_R: np.ndarray
    com: np.ndarray
    head: np.ndarray


def _soles(model: mujoco.MjModel, foot: int) -> list[int]:
    capsule = mujoco.mjtGeom.mjGEOM_CAPSULE
    return [g for g in range(model.ngeom) if model.geom_bodyid[g] == foot
            and model.geom_type[g] == capsule and model.geom_conaffinity[g] & 1]


def measure(model: mujoco.MjModel, states: RefState) -> Measured:
    """Run mj_kinematics and mj_comPos for every state on a private MjData."""
    idx = ModelIndex.of(model)
    data = mujoco.MjData(model)
    qpos = states.qpos(model.qpos0, idx.qpos)
    n = len(states)
    out = Measured(np.zeros((n, 2, 3)), np.zeros((n, 2)), np.zeros((n, 2, 3, 3)),
                   np.zeros((n, 3)), np.zeros((n, 3)))
    soles = [_soles(model, f) for f in idx.feet]
    torso = idx.torso
    for i in range(n):
        data.qpos[:] = qpos[i]
        mujoco.mj_kinematics(model, data)
        mujoco.mj_comPos(model, data)
        out.com[i] = data.subtree_com[torso]
        out.head[i] = data.xpos[idx.head]
        for side, foot in enumerate(idx.feet):
            out.ankle[i, side] = data.xpos[foot]
            out.foot_R[i, side] = data.xmat[foot].reshape(3, 3)
            low = np.inf
            for g in soles[side]:
                axis = data.geom_xmat[g].reshape(3, 3)[:, 2] * model.geom_size[g][1]
                low = min(low, data.geom_xpos[g][2] - abs(axis[2]) - model.geom_size[g][0])
            out.sole_low[i, side] = low
    return out


def sole_outline(model: mujoco.MjModel) -> np.ndarray:
    """(4, 2) corners of one sole's footprint in the foot frame (x forward, y left), m."""
    foot = model.body(ROBOT.foot_bodies[0]).id
    pts = []
    for g in _soles(model, foot):
        axis = np.empty(9)
        mujoco.mju_quat2Mat(axis, model.geom_quat[g])
        half = axis.reshape(3, 3)[:, 2] * model.geom_size[g][1]
        r = model.geom_size[g][0]
        for end in (model.geom_pos[g] - half, model.geom_pos[g] + half):
            pts.append(end[:2] + [np.sign(end[0]) * r, np.sign(end[1]) * r])
    pts = np.array(pts)
    x0, x1, y0, y1 = pts[:, 0].min(), pts[:, 0].max(), pts[:, 1].min(), pts[:, 1].max()
    return np.array([[x0, y0], [x1, y0], [x1, y1], [x0, y1]])


def support_margin(point: np.ndarray, ankle: np.ndarray, foot_R: np.ndarray,
                   contact: np.ndarray, outline: np.ndarray) -> float:
    """Signed distance (m) of ``point`` (2,) inside the convex hull of the footprints of the
    feet in contact (positive inside). ankle (2, 3), foot_R (2, 3, 3), contact (2,) bool."""
    corners = [ankle[s, :2] + outline @ foot_R[s, :2, :2].T for s in (0, 1) if contact[s]]
    if not corners:
        return -np.inf
    hull = _convex_hull(np.concatenate(corners))
    margin = np.inf
    for a, b in zip(hull, np.roll(hull, -1, axis=0)):
        edge = b - a
        normal = np.array([-edge[1], edge[0]]) / np.linalg.norm(edge)  # inward (CCW hull)
        margin = min(margin, float(normal @ (point - a)))
    return margin


def _convex_hull(points: np.ndarray) -> np.ndarray:
    """Counter-clockwise hull of 2-D points (monotone chain)."""
    pts = sorted(map(tuple, points))

    def cross(o, a, b):
        return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])

    lower, upper = [], []
    for p in pts:
        while len(lower) >= 2 and cross(lower[-2], lower[-1], p) <= 0:
            lower.pop()
        lower.append(p)
    for p in reversed(pts):
        while len(upper) >= 2 and cross(upper[-2], upper[-1], p) <= 0:
            upper.pop()
        upper.append(p)
    return np.array(lower[:-1] + upper[:-1])
