"""A live 2D view of the twin from telemetry: MuJoCo forward kinematics, projected outlines.

Telemetry carries the joint positions ``q`` and the path frame (x, y, yaw),
not the full torso pose, so the view poses the model with the torso level,
turned to the path-frame yaw at the path-frame position, and lifted so that
the lower foot stands on the ground as it does in the nominal pose. That is
exact for the legs and neck relative to the torso and close enough for a
glance at posture and gait.

``TwinView.shapes(q, path_frame, show)`` returns ``Shape`` outlines in world
coordinates (m); ``project`` maps them to a side view (robot forward to the
right, up) or a top view (world x right, world y up). Nothing here draws.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from puppet.control.commands import ShowCommand
from puppet.model import load_model
from puppet.robot import ROBOT, RobotDescription

# Geom roles, for the renderer's colours.
BODY, LIMB, EYE, LAMP = "body", "limb", "eye", "lamp"

_G = mujoco.mjtGeom
_BOX, _SPHERE, _CAPSULE, _CYLINDER = (int(_G.mjGEOM_BOX), int(_G.mjGEOM_SPHERE),
                                      int(_G.mjGEOM_CAPSULE), int(_G.mjGEOM_CYLINDER))
_BOX_CORNERS = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)],
                        dtype=float)  # (8, 3)


@dataclass(frozen=True)
class Shape:
    """One geom outline. ``kind``: "poly" (box corners, drawn as their 2D hull), "line"
    (capsule/cylinder axis ends, drawn ``radius`` thick) or "dot" (sphere). ``points``:
    (N, 3) world m. ``side``: +1 left of the robot, -1 right, 0 centre (depth cue).
    ``color``: RGB 0..1 for eyes (from the show command), else None."""

    kind: str
    points: np.ndarray
    radius: float
    role: str
    side: int
    color: tuple[float, float, float] | None = None


def _yaw_quat(yaw: float) -> np.ndarray:
    return np.array([np.cos(yaw / 2), 0.0, 0.0, np.sin(yaw / 2)])


class TwinView:
    """Poses a private copy of the model from telemetry and lists its geom outlines."""

    def __init__(self, model: mujoco.MjModel | None = None,
                 robot: RobotDescription = ROBOT) -> None:
        self.model = model if model is not None else load_model()
        self.data = mujoco.MjData(self.model)
        self.robot = robot
        m = self.model
        self._qpos_adr = np.array([m.joint(n).qposadr[0] for n in robot.joint_names])
        self._antenna_adr = np.array([m.joint(n).qposadr[0] for n in robot.show.antenna_joints])
        self._feet = [m.body(n).id for n in robot.foot_bodies]
        self._torso = m.body(robot.torso_body).id
        self._eyes = {m.geom(n).id: i for i, n in enumerate(robot.show.eye_geoms)}
        self._lamp = m.geom(robot.show.lamp_geom).id
        self._geoms = [g for g in range(m.ngeom)
                       if m.geom_bodyid[g] != 0 and m.geom_type[g] in (_BOX, _SPHERE, _CAPSULE,
                                                                      _CYLINDER)]
        self._foot_z0 = self._pose(robot.nominal, (0.0, 0.0, 0.0), None, lift=False)

    def _pose(self, q, path_frame, show: ShowCommand | None, lift: bool = True) -> float:
        """Run kinematics; return the lower foot's height before any lift (m)."""
        d = self.data
        d.qpos[:] = self.model.qpos0
        d.qpos[0:3] = (path_frame[0], path_frame[1], self.robot.nominal_torso_height)
        d.qpos[3:7] = _yaw_quat(path_frame[2])
        d.qpos[self._qpos_adr] = np.asarray(q, dtype=float)
        if show is not None:
            d.qpos[self._antenna_adr] = (show.left_antenna, show.right_antenna)
        mujoco.mj_kinematics(self.model, d)
        foot_z = float(min(d.xpos[b][2] for b in self._feet))
        if lift:
            d.qpos[2] += self._foot_z0 - foot_z
            mujoco.mj_kinematics(self.model, d)
        return foot_z

    def torso_position(self) -> np.ndarray:
        """(3,) world position of the torso after the last ``shapes`` call, m."""
        return self.data.xpos[self._torso].copy()

    def shapes(self, q, path_frame=(0.0, 0.0, 0.0), show: ShowCommand | None = None
               ) -> list[Shape]:
        """Outlines of the robot at joint positions ``q`` (J,) rad and ``path_frame``
        (x m, y m, yaw rad); antennas and eye colours from ``show`` when given."""
        if len(q) != self.robot.num_joints:
            raise ValueError(f"q has {len(q)} values, the robot has {self.robot.num_joints} joints")
        self._pose(q, path_frame, show)
        m, d = self.model, self.data
        yaw = path_frame[2]
        left = np.array([-np.sin(yaw), np.cos(yaw), 0.0])
        centre = d.xpos[self._torso]
        out = []
        for g in self._geoms:
            pos, mat, size = d.geom_xpos[g], d.geom_xmat[g].reshape(3, 3), m.geom_size[g]
            lateral = float((pos - centre) @ left)
            side = 0 if abs(lateral) < 0.02 else (1 if lateral > 0 else -1)
            kind = int(m.geom_type[g])
            role, color = LIMB, None
            if g in self._eyes:
                role = EYE
                if show is not None:
                    p = ("left", "right")[self._eyes[g]]
                    color = tuple(float(getattr(show, f"{p}_eye_{c}")) for c in "rgb")
            elif g == self._lamp:
                role = LAMP
                if show is not None:
                    lit = float(show.lamp)  # dark grey (off) to warm white (100 %)
                    color = (0.25 + 0.75 * lit, 0.25 + 0.7 * lit, 0.25 + 0.35 * lit)
            if role in (EYE, LAMP):  # thin discs facing forward: draw them as dots
                r = float(size[0])
                if role == EYE and show is not None:
                    r *= float(getattr(show, f"{('left', 'right')[self._eyes[g]]}_eye_radius"))
                out.append(Shape("dot", pos[None, :].copy(), r, role, side, color))
            elif kind == _BOX:
                pts = pos + (_BOX_CORNERS * size) @ mat.T
                out.append(Shape("poly", pts, 0.0, role if role != LIMB else BODY, side, color))
            elif kind == _SPHERE:
                out.append(Shape("dot", pos[None, :].copy(), float(size[0]), role, side, color))
            else:
                half = mat[:, 2] * size[1]
                out.append(Shape("line", np.stack([pos - half, pos + half]), float(size[0]), role,
                                 side, color))
        return out


def project(points: np.ndarray, view: str, path_frame=(0.0, 0.0, 0.0)) -> np.ndarray:
    """(N, 3) world points -> (N, 2) view coordinates in metres.

    ``side``: seen from the robot's right, forward to the right, up up, centred on the
    path frame; ``top``: world x right, world y up (absolute, so walking moves the robot).
    """
    points = np.asarray(points, dtype=float)
    if view == "top":
        return points[:, :2].copy()
    if view == "side":
        x0, y0, yaw = path_frame
        c, s = np.cos(yaw), np.sin(yaw)
        rel = points[:, :2] - (x0, y0)
        forward = rel[:, 0] * c + rel[:, 1] * s
        return np.stack([forward, points[:, 2]], axis=1)
    raise ValueError(f"unknown view {view!r}; valid: side, top")


def hull(points: np.ndarray) -> np.ndarray:
    """Convex hull of (N, 2) points, counter-clockwise (monotone chain)."""
    pts = sorted(map(tuple, np.asarray(points, dtype=float)))
    if len(pts) <= 2:
        return np.array(pts)

    def half(seq):
        h: list[tuple[float, float]] = []
        for p in seq:
            while len(h) >= 2 and ((h[-1][0] - h[-2][0]) * (p[1] - h[-2][1])
                                   - (h[-1][1] - h[-2][1]) * (p[0] - h[-2][0])) <= 0:
                h.pop()
            h.append(p)
        return h

    lower, upper = half(pts), half(reversed(pts))
    return np.array(lower[:-1] + upper[:-1])
