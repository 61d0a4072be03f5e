"""Kinematics, rotations, tables and keyframe curves of sim/reference, against MuJoCo and maths."""

import mujoco
import numpy as np
import pytest

from puppet.model import ModelIndex
from puppet.robot import ROBOT
from puppet.control.robot_kinematics import Kinematics
from puppet.control.rotations import (euler_zyx, matrix_to_euler_zyx, matrix_to_quat,
                                   quat_to_matrix, rotation_exp, rotation_log, se2_compose,
                                   se2_exp)
from sim.reference.splines import GRAVITY, Curve
from sim.reference.tables import Axis, GridTable


@pytest.fixture(scope="module")
def kin():
    return Kinematics()


def _random_poses(n, seed=0):
    rng = np.random.default_rng(seed)
    q = ROBOT.nominal + rng.uniform(-0.3, 0.3, (n, ROBOT.num_joints))
    pos = rng.normal(size=(n, 3)) * 0.1 + [0, 0, 0.34]
    R = euler_zyx(*rng.uniform(-0.3, 0.3, (3, n)))
    return pos, R, q


def test_forward_kinematics_and_com_match_mujoco(kin):
    m = kin.model
    idx = ModelIndex.of(m)
    d = mujoco.MjData(m)
    pos, R, q = _random_poses(20)
    xpos, xmat = kin.forward(pos, R, q)
    com = kin.com(pos, R, q)
    for i in range(20):
        d.qpos[:] = m.qpos0
        d.qpos[:3], d.qpos[3:7], d.qpos[idx.qpos] = pos[i], matrix_to_quat(R[i]), q[i]
        mujoco.mj_kinematics(m, d)
        mujoco.mj_comPos(m, d)
        np.testing.assert_allclose(xpos[i, 1:], d.xpos[1:], atol=1e-12)
        np.testing.assert_allclose(xmat[i, 1:].reshape(-1, 9), d.xmat[1:], atol=1e-12)
        np.testing.assert_allclose(com[i], d.subtree_com[idx.torso], atol=1e-12)


def test_model_geometry_read_by_the_kinematics(kin):
    # The brief's numbers, read back from the MJCF.
    for side, sign in ((0, 1), (1, -1)):
        np.testing.assert_allclose(kin.legs[side].hip, [0, sign * 0.08, -0.06])
        assert kin.legs[side].thigh == pytest.approx(0.15)
        assert kin.legs[side].shin == pytest.approx(0.15)
    assert kin.sole.x_range == pytest.approx((-0.06, 0.08))
    assert kin.neck_length == pytest.approx(0.10)
    assert kin.total_mass == pytest.approx(15.4)


def test_leg_ik_inverts_forward_kinematics(kin):
    pos, R, q = _random_poses(50, seed=1)
    xpos, xmat = kin.forward(pos, R, q)
    for side in (0, 1):
        foot = kin.feet[side]
        angles, foot_R = kin.leg_ik(side, pos, R, xpos[:, foot], xmat[:, foot, :, 0])
        np.testing.assert_allclose(angles, q[:, kin.leg_columns[side]], atol=1e-10)
        np.testing.assert_allclose(foot_R, xmat[:, foot], atol=1e-10)


def test_neck_ik_inverts_forward_kinematics_on_the_forward_branch(kin):
    pos, R, q = _random_poses(200, seed=2)
    xpos, xmat = kin.forward(pos, R, q)
    angles = kin.neck_ik(pos, R, xpos[:, kin.head, 2], xmat[:, kin.head])
    forward_branch = q[:, kin.neck_columns[0]] >= np.arctan2(R[:, 2, 0], R[:, 2, 2])
    assert forward_branch.sum() > 50
    np.testing.assert_allclose(angles[forward_branch], q[forward_branch][:, kin.neck_columns],
                               atol=1e-9)


def test_rotation_helpers_round_trip():
    rng = np.random.default_rng(3)
    rpy = rng.uniform(-1, 1, (100, 3))
    R = euler_zyx(*rpy.T)
    np.testing.assert_allclose(matrix_to_euler_zyx(R), rpy, atol=1e-12)
    np.testing.assert_allclose(quat_to_matrix(matrix_to_quat(R)), R, atol=1e-12)
    v = rng.uniform(-2, 2, (100, 3))
    np.testing.assert_allclose(rotation_log(rotation_exp(v)), v, atol=1e-9)
    # MuJoCo agrees on the quaternion convention.
    m = np.empty(9)
    mujoco.mju_quat2Mat(m, matrix_to_quat(R[0]))
    np.testing.assert_allclose(m.reshape(3, 3), R[0], atol=1e-12)


def test_se2_exp_integrates_a_constant_twist():
    twist = np.array([[0.5, -0.2, 1.3]])
    pose = np.zeros((1, 3))
    dt = 1e-4
    for _ in range(10000):  # 1 s of small steps in the moving frame
        pose = se2_compose(pose, se2_exp(twist, np.array([dt])))
    np.testing.assert_allclose(se2_exp(twist, np.array([1.0])), pose, atol=1e-9)
    fine = np.zeros((1, 3))
    for _ in range(10000):  # forward Euler of the body-frame twist
        c, s = np.cos(fine[0, 2]), np.sin(fine[0, 2])
        fine = fine + dt * np.array([[c * 0.5 + s * 0.2, s * 0.5 - c * 0.2, 1.3]])
    np.testing.assert_allclose(pose, fine, atol=1e-4)


def test_multilinear_table_is_exact_for_linear_functions_and_wraps():
    axes = (Axis("a", -1.0, 2.0, 7), Axis("p", 0.0, 1.0, 10, periodic=True))
    empty = GridTable(axes, np.zeros((7, 10, 1)))
    pts = empty.grid_points()
    values = np.stack([3 * pts[:, 0] + 1, np.sin(2 * np.pi * pts[:, 1])], -1)
    table = GridTable(axes, values.reshape(7, 10, 2))
    x = np.random.default_rng(4).uniform([-1, 0], [2, 1], (500, 2))
    np.testing.assert_allclose(table.lookup(x)[:, 0], 3 * x[:, 0] + 1, atol=1e-12)
    # Periodic: phase 1.03 looks up like 0.03; the clamped axis holds its edge.
    np.testing.assert_allclose(table.lookup(np.array([[0.0, 1.03]])),
                               table.lookup(np.array([[0.0, 0.03]])), atol=1e-12)
    np.testing.assert_allclose(table.lookup(np.array([[5.0, 0.0]]))[:, 0], [7.0])
    # Between phase samples the error is the interpolation error of a sine with 10 samples.
    err = np.abs(table.lookup(x)[:, 1] - np.sin(2 * np.pi * x[:, 1])).max()
    assert err < (2 * np.pi / 10) ** 2 / 8 + 1e-9


def test_monotone_curve_holds_between_equal_keys_and_rests_at_the_ends():
    c = Curve(np.array([0, 1, 2, 3.0]), np.array([0, 0.5, 0.5, 0.0]))
    t = np.linspace(0, 3, 301)
    y = c(t)
    assert y.max() <= 0.5 + 1e-12 and y.min() >= -1e-12  # no overshoot
    np.testing.assert_allclose(y[(t >= 1) & (t <= 2)], 0.5, atol=1e-12)
    h = 1e-6
    assert abs(c(np.array([h]))[0] - c(np.array([0.0]))[0]) / h < 1e-4  # zero end slope


def test_ballistic_segment_is_free_fall_and_smooth():
    c = Curve(np.array([0, 0.5, 0.7, 1.2]), np.array([0, 0.03, 0.03, 0.0]),
              ballistic=[(0.5, 0.7)], gravity=GRAVITY)
    t = np.linspace(0.51, 0.69, 50)
    h = 1e-4
    acc = (c(t + h) - 2 * c(t) + c(t - h)) / h ** 2
    np.testing.assert_allclose(acc, -GRAVITY, rtol=1e-4)
    for knot in (0.5, 0.7):  # C1 at take-off and landing
        left = (c(np.array([knot])) - c(np.array([knot - h]))) / h
        right = (c(np.array([knot + h])) - c(np.array([knot]))) / h
        assert abs(left[0] - right[0]) < 2e-3
    # Take-off speed of 0.2 s of flight between equal heights: g * 0.2 / 2.
    assert (c(np.array([0.5 + h])) - c(np.array([0.5])))[0] / h == pytest.approx(GRAVITY * 0.1,
                                                                                 rel=1e-3)
