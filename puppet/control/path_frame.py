"""Path frame dynamics (paper, Animation Input section), vectorised over N robots.

The path frame (x, y, yaw) in world coordinates anchors every reference
motion. Standing: it slowly converges to the mean position and heading of
the feet. Walking: it integrates the commanded path velocity. Either way it
is then projected to lie within a maximum distance from the torso.
Identical in training and at runtime.
"""

from __future__ import annotations

import numpy as np

from puppet.control.rotations import wrap_angle

STANDING_TIME_CONSTANT = 1.0  # s
MAX_DISTANCE = 0.25  # m, from the torso's ground projection
MAX_YAW_DEVIATION = 0.6  # rad, from the torso heading


def feet_frame(feet_xy: np.ndarray, feet_yaw: np.ndarray) -> np.ndarray:
    """(N, 3) frame at the mean of the two feet: feet_xy (N, 2, 2), feet_yaw (N, 2)."""
    xy = feet_xy.mean(axis=1)
    yaw = np.arctan2(np.sin(feet_yaw).sum(axis=1), np.cos(feet_yaw).sum(axis=1))
    return np.concatenate([xy, yaw[:, None]], axis=1)


def converge(frame: np.ndarray, target: np.ndarray, dt: float,
             time_constant: float = STANDING_TIME_CONSTANT) -> np.ndarray:
    """First-order convergence of ``frame`` towards ``target`` (both (N, 3))."""
    k = 1.0 - np.exp(-dt / time_constant)
    out = frame.copy()
    out[:, :2] += k * (target[:, :2] - frame[:, :2])
    out[:, 2] = wrap_angle(frame[:, 2] + k * wrap_angle(target[:, 2] - frame[:, 2]))
    return out


def integrate(frame: np.ndarray, v_path: np.ndarray, yaw_rate: np.ndarray, dt: float) -> np.ndarray:
    """Advance ``frame`` by velocity ``v_path`` (N, 2) in path coordinates and ``yaw_rate`` (N,).

    Exact for constant velocities over dt (motion along a circular arc)."""
    yaw = frame[:, 2]
    mid = yaw + 0.5 * yaw_rate * dt
    c, s = np.cos(mid), np.sin(mid)
    out = frame.copy()
    out[:, 0] += (c * v_path[:, 0] - s * v_path[:, 1]) * dt
    out[:, 1] += (s * v_path[:, 0] + c * v_path[:, 1]) * dt
    out[:, 2] = wrap_angle(yaw + yaw_rate * dt)
    return out


def project(frame: np.ndarray, torso_xy: np.ndarray, torso_yaw: np.ndarray,
            max_distance: float = MAX_DISTANCE, max_yaw: float = MAX_YAW_DEVIATION) -> np.ndarray:
    """Clamp the frame to within ``max_distance`` and ``max_yaw`` of the torso."""
    out = frame.copy()
    offset = frame[:, :2] - torso_xy
    dist = np.linalg.norm(offset, axis=1, keepdims=True)
    scale = np.minimum(1.0, max_distance / np.maximum(dist, 1e-12))
    out[:, :2] = torso_xy + offset * scale
    yaw_offset = np.minimum(np.maximum(wrap_angle(frame[:, 2] - torso_yaw), -max_yaw), max_yaw)
    out[:, 2] = wrap_angle(torso_yaw + yaw_offset)
    return out


def to_path(frame: np.ndarray, world_xy: np.ndarray) -> np.ndarray:
    """World xy points (N, 2) in path coordinates."""
    d = world_xy - frame[:, :2]
    c, s = np.cos(frame[:, 2]), np.sin(frame[:, 2])
    return np.stack([c * d[:, 0] + s * d[:, 1], -s * d[:, 0] + c * d[:, 1]], axis=1)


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
    from puppet.control import phase as ph
    from puppet.control.commands import WalkCommand

    if kind == "perpetual":
        return project(converge(frame, feet, dt), torso_xy, torso_yaw), phase
    if kind == "periodic":
        names = WalkCommand.names()
        v = command[:, [names.index("vx"), names.index("vy")]]
        w = command[:, names.index("yaw_rate")]
        moved = integrate(frame, v, w, dt)
        return project(moved, torso_xy, torso_yaw), ph.advance_periodic(phase, phase_rate, dt)
    if kind == "episodic":
        return frame, ph.advance_episodic(phase, duration, dt)
    raise ValueError(f"unknown policy kind {kind!r}; valid: perpetual, periodic, episodic")
