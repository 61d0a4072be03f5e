"""Shared control code: path frame, phase features, observation layout."""

import numpy as np
import pytest

from puppet.control import path_frame as pf
from puppet.control import phase
from puppet.control.observation import ObservationLayout, build_observation, normalise_command
from puppet.control.commands import StandCommand
from puppet.control.rotations import box_minus, quat_from_euler_zyx, quat_from_yaw, yaw_of
from puppet.robot import ROBOT


def test_integrate_follows_a_circle_exactly():
    frame = np.zeros((1, 3))
    v, w = np.array([[0.5, 0.0]]), np.array([1.0])
    for _ in range(int(2 * np.pi / 0.02)):
        frame = pf.integrate(frame, v, w, 0.02)
    # After ~one full turn at radius 0.5 the frame is back near the start.
    assert np.linalg.norm(frame[0, :2]) < 0.02


def test_standing_frame_converges_to_the_feet():
    feet = pf.feet_frame(np.array([[[0.1, 0.1], [0.1, -0.1]]]), np.array([[0.2, 0.4]]))
    np.testing.assert_allclose(feet[0], [0.1, 0.0, 0.3], atol=1e-12)
    frame = np.zeros((1, 3))
    for _ in range(250):  # 5 s = 5 time constants
        frame = pf.converge(frame, feet, 0.02)
    np.testing.assert_allclose(frame, feet, atol=0.01)


def test_projection_bounds_distance_and_heading():
    out = pf.project(np.array([[1.0, 0.0, 1.5]]), np.zeros((1, 2)), np.zeros(1))
    assert np.linalg.norm(out[0, :2]) == pytest.approx(pf.MAX_DISTANCE)
    assert out[0, 2] == pytest.approx(pf.MAX_YAW_DEVIATION)


def test_phase_features():
    f = phase.periodic_features(np.array([0.25]))
    np.testing.assert_allclose(f[0], [1.0, 0.0, 0.0, -1.0], atol=1e-12)
    g = phase.episodic_features(np.array([0.5]))
    assert g.shape == (1, 50)
    centres = np.linspace(0, 1, 50)
    np.testing.assert_allclose(g[0], np.exp(-((0.5 - centres) ** 2) / (2 * (1 / 50) ** 2)))
    assert phase.advance_episodic(np.array([0.99]), 2.0, 0.1)[0] == 1.0
    assert phase.advance_periodic(np.array([0.9]), np.array([2.0]), 0.1)[0] == pytest.approx(0.1)


def test_observation_layout_and_normalisation():
    layout = ObservationLayout.for_kind("perpetual")
    n = 3
    quat = quat_from_euler_zyx(np.zeros(n), np.full(n, 0.2), np.full(n, 0.5))
    obs = build_observation(
        layout, np.tile([0.1, 0.0, 0.34], (n, 1)), quat, np.zeros((n, 3)), np.zeros((n, 3)),
        np.tile(ROBOT.nominal, (n, 1)), np.zeros((n, ROBOT.num_joints)), np.zeros((n, ROBOT.num_joints)),
        np.zeros((n, ROBOT.num_joints)), np.tile([0.0, 0.0, 0.5], (n, 1)), np.zeros(n),
        np.tile(StandCommand().to_array(), (n, 1)))
    assert obs.shape == (n, layout.size) and obs.dtype == np.float32
    # Torso x of 0.1 m in a path frame yawed 0.5 rad.
    np.testing.assert_allclose(obs[0, layout.slice("torso_xy_path")], [0.1 * np.cos(0.5) / 0.2, -0.1 * np.sin(0.5) / 0.2], atol=1e-6)
    # Relative rotation: pure pitch of 0.2 once the path yaw is removed.
    rot = obs[0, layout.slice("torso_rot_path")]
    np.testing.assert_allclose(rot[:3], [np.cos(0.2), 0.0, -np.sin(0.2)], atol=1e-6)
    np.testing.assert_allclose(obs[:, layout.slice("joint_pos")], 0.0)
    assert np.all(np.abs(normalise_command("perpetual", np.array([StandCommand.upper()]))) == 1.0)
    with pytest.raises(ValueError, match="unknown policy kind"):
        ObservationLayout.for_kind("dancing")


def test_rotation_helpers():
    assert yaw_of(quat_from_yaw(np.array([1.2])))[0] == pytest.approx(1.2)
    err = box_minus(quat_from_yaw(np.array([0.3])), quat_from_yaw(np.array([0.1])))
    np.testing.assert_allclose(err[0], [0, 0, 0.2], atol=1e-9)
