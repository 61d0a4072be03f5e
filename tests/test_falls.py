"""The fall context's posture: tilt from vertical and the lean in the path frame."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from puppet.control.rotations import quat_from_euler_zyx
from puppet.reliability.falls import lean_direction, posture


def _loop(roll: float, pitch: float, yaw: float, path_yaw: float):
    """What posture() reads of an onboard loop: the torso's orientation and the path frame."""
    return SimpleNamespace(state=SimpleNamespace(torso_quat=quat_from_euler_zyx(roll, pitch, yaw)),
                           switcher=SimpleNamespace(path_frame=np.array([0.3, -0.2, path_yaw])))


@pytest.mark.parametrize("path_yaw", [0.0, 1.0, -2.5])
def test_a_torso_pitched_forward_leans_forward_in_any_heading(path_yaw):
    p = posture(_loop(0.0, 0.5, path_yaw, path_yaw))
    assert p["tilt_rad"] == pytest.approx(0.5, abs=1e-3)
    assert p["lean_xy"] == pytest.approx([np.sin(0.5), 0.0], abs=1e-3)
    assert lean_direction(p["lean_xy"]) == "forward"


def test_the_lean_is_read_in_the_path_frame_not_the_torso_heading():
    # Pitched forward but turned a quarter left of the path: it leans to the path's left.
    p = posture(_loop(0.0, 0.4, np.pi / 2, 0.0))
    assert lean_direction(p["lean_xy"]) == "left" and p["tilt_rad"] == pytest.approx(0.4, abs=1e-3)


def test_roll_and_pitch_directions():
    assert lean_direction(posture(_loop(0.0, -0.3, 0.0, 0.0))["lean_xy"]) == "backward"
    # Rolling about +x (right-hand rule) tips the up axis towards -y: the robot's right.
    assert lean_direction(posture(_loop(0.3, 0.0, 0.0, 0.0))["lean_xy"]) == "right"
    assert posture(_loop(0.0, 0.0, 0.7, 0.7))["tilt_rad"] == pytest.approx(0.0, abs=1e-6)
