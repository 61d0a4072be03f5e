"""Path frame dynamics (paper, Animation Input section), vectorised over N robots.

The path frame (x, y, yaw) in world coordinates anchors every reference
motion. Standing: it slowly converges to the mean position and heading of
the feet. Walking: it integrates the commanded path velocity. Either way it
is then projected to lie within a maximum distance from the torso.
Identical in training and at runtime.
"""

from __future__ import annotations

import math

import numpy as np

from puppet.control import phase as ph
from puppet.control.commands import WalkCommand
from puppet.control.rotations import wrap_angle

STANDING_TIME_CONSTANT = 1.0  # s
MAX_DISTANCE = 0.25  # m, from the torso's ground projection
MAX_YAW_DEVIATION = 0.6  # rad, from the torso heading

_WALK = WalkCommand.names()
_VELOCITY = np.array([_WALK.index("vx"), _WALK.index("vy")])  # path-frame velocity (vx, vy)
_YAW_RATE = _WALK.index("yaw_rate")


def feet_frame(feet_xy: np.ndarray, feet_yaw: np.ndarray) -> np.ndarray:
    """(N, 3) frame at the mean of the two feet: feet_xy (N, 2, 2), feet_yaw (N, 2)."""
    # Two feet: sums written out, cheaper than numpy's reductions on the 50 Hz (1, 2) rows.
    sin, cos = np.sin(feet_yaw), np.cos(feet_yaw)
    out = np.empty((feet_xy.shape[0], 3))
    out[:, :2] = 0.5 * (feet_xy[:, 0] + feet_xy[:, 1])
    out[:, 2] = np.arctan2(sin[:, 0] + sin[:, 1], cos[:, 0] + cos[:, 1])
    return out


def converge(frame: np.ndarray, target: np.ndarray, dt: float,
             time_constant: float = STANDING_TIME_CONSTANT) -> np.ndarray:
    """First-order convergence of ``frame`` towards ``target`` (both (N, 3))."""
    k = 1.0 - math.exp(-dt / time_constant)
    out = np.empty_like(frame)
    out[:, :2] = frame[:, :2] + k * (target[:, :2] - frame[:, :2])
    out[:, 2] = wrap_angle(frame[:, 2] + k * wrap_angle(target[:, 2] - frame[:, 2]))
    return out


def integrate(frame: np.ndarray, v_path: np.ndarray, yaw_rate: np.ndarray, dt: float) -> np.ndarray:
    """Advance ``frame`` by velocity ``v_path`` (N, 2) in path coordinates and ``yaw_rate`` (N,).

    Exact for constant velocities over dt (motion along a circular arc)."""
    yaw, turn = frame[:, 2], yaw_rate * dt
    mid = yaw + 0.5 * turn
    c, s = np.cos(mid), np.sin(mid)
    vx, vy = v_path[:, 0] * dt, v_path[:, 1] * dt
    out = np.empty_like(frame)
    out[:, 0] = frame[:, 0] + (c * vx - s * vy)
    out[:, 1] = frame[:, 1] + (s * vx + c * vy)
    out[:, 2] = wrap_angle(yaw + turn)
    return out


def project(frame: np.ndarray, torso_xy: np.ndarray, torso_yaw: np.ndarray,
            max_distance: float = MAX_DISTANCE, max_yaw: float = MAX_YAW_DEVIATION) -> np.ndarray:
    """Clamp the frame to within ``max_distance`` and ``max_yaw`` of the torso."""
    out = np.empty_like(frame)
    offset = frame[:, :2] - torso_xy
    dist = np.hypot(offset[:, 0], offset[:, 1])[:, None]
    scale = np.minimum(1.0, max_distance / np.maximum(dist, 1e-12))
    out[:, :2] = torso_xy + offset * scale
    yaw_offset = np.minimum(np.maximum(wrap_angle(frame[:, 2] - torso_yaw), -max_yaw), max_yaw)
    out[:, 2] = wrap_angle(torso_yaw + yaw_offset)
    return out


def to_path(frame: np.ndarray, world_xy: np.ndarray) -> np.ndarray:
    """World xy points (N, 2) in path coordinates."""
    dx, dy = world_xy[:, 0] - frame[:, 0], world_xy[:, 1] - frame[:, 1]
    c, s = np.cos(frame[:, 2]), np.sin(frame[:, 2])
    out = np.empty((dx.shape[0], 2))
    out[:, 0] = c * dx + s * dy
    out[:, 1] = c * dy - s * dx
    return out


def advance(kind: str, frame: np.ndarray, phase: np.ndarray, command: np.ndarray, dt: float, *,
            torso_xy: np.ndarray, torso_yaw: np.ndarray, feet: np.ndarray | None = None,
            phase_rate: np.ndarray | None = None, duration: float | None = None
            ) -> tuple[np.ndarray, np.ndarray]:
    """Path frame (N, 3) and phase (N,) over one policy period, for every motion type.

    The one implementation of the low-level controller's path-frame and phase
    propagation, called by the training environments and the onboard switcher:

    - perpetual: the frame converges to ``feet`` (N, 3), then is projected;
    - periodic: the phase advances at ``phase_rate`` (N,), the frame integrates the
      commanded path velocity (``command`` in WalkCommand order), then is projected;
    - episodic: the phase advances by dt / ``duration``; the frame stays the start frame.
    """
    if kind == "perpetual":
        return project(converge(frame, feet, dt), torso_xy, torso_yaw), phase
    if kind == "periodic":
        moved = integrate(frame, command[:, _VELOCITY], command[:, _YAW_RATE], dt)
        return project(moved, torso_xy, torso_yaw), ph.advance_periodic(phase, phase_rate, dt)
    if kind == "episodic":
        return frame, ph.advance_episodic(phase, duration, dt)
    raise ValueError(f"unknown policy kind {kind!r}; valid: perpetual, periodic, episodic")
