"""A fall's context, read off a running onboard loop: shared by the soak and sim.evaluate.

``lean_xy`` is the horizontal part of the torso's up axis in path coordinates
(x forward, y left): the direction the robot leans, and so the direction of a fall.
"""

from __future__ import annotations

import numpy as np

from puppet.control.commands import StandCommand, WalkCommand
from puppet.control.disturbance import PushLog
from puppet.control.rotations import quat_from_yaw, rotate, rotate_inverse
from puppet.onboard.safety import tilt


def lean_xy(loop) -> np.ndarray:
    """The torso's up axis, horizontal part, in path coordinates (x forward, y left)."""
    up = rotate(loop.state.torso_quat, np.array([0.0, 0.0, 1.0]))
    return rotate_inverse(quat_from_yaw(loop.switcher.path_frame[2]), up)[:2]


def lean_direction(lean: list[float] | np.ndarray) -> str:
    """The larger component of ``lean``, named: "forward", "backward", "left" or "right"."""
    x, y = lean
    if abs(x) >= abs(y):
        return "forward" if x > 0 else "backward"
    return "left" if y > 0 else "right"


def posture(loop) -> dict:
    """How far the torso is from upright now: its tilt from vertical (rad) and ``lean_xy``."""
    return {"tilt_rad": round(tilt(loop.state.torso_quat), 3),
            "lean_xy": [round(float(v), 3) for v in lean_xy(loop)]}


def fall_context(loop, pushes: PushLog, t: float) -> dict:
    """What ended the trial, the mode and command of the moment, and the pushes around it.

    ``net_force_xy_n``: the summed force of the pushes still on, in path coordinates: what
    the feet had to resist.
    """
    sw, state = loop.switcher, loop.state
    recent = pushes.recent(t)
    on = [q["force_xyz"] for q in recent if q["still_on"]]
    force = rotate_inverse(quat_from_yaw(sw.path_frame[2]), np.sum(on, axis=0))[:2] if on else np.zeros(2)
    command = sw.walk_command if sw.mode == "walk" else sw.stand_command
    names = (WalkCommand if sw.mode == "walk" else StandCommand).names()
    return {"t": round(t, 2), "mode": sw.mode,
            "cause": "ground contact" if state.body_ground_contact else "tilt",
            **posture(loop),
            "command": {n: round(float(v), 3) for n, v in zip(names, command)},
            "pushes": recent,
            "net_force_xy_n": [round(float(v), 2) for v in force]}
