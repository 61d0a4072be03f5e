"""The standing reference f_perp: command extremes, feet planted, CoM over the support polygon."""

import itertools

import numpy as np
import pytest

from puppet.control.commands import StandCommand
from puppet.robot import ROBOT
from sim.reference.checks import measure, sole_outline, support_margin
from puppet.control.rotations import euler_zyx, quat_to_matrix, rot_axis
from sim.reference.standing import StandingReference

FOOT_TOL = 0.5e-3  # m: planted feet stay within this of the nominal stance and of the floor
COM_TOL = 3e-3  # m: CoM projection from the middle of the support polygon
# Where several inputs sit at their limits together (48 of the 256 corners: torso roll,
# pitch and yaw all extreme) the hip roll reaches its range and the clipped leg moves the
# foot: by at most this much.
CORNER_FOOT_TOL = 0.025  # m


@pytest.fixture(scope="module")
def standing():
    return StandingReference()


def _corners():
    lo, hi = StandCommand.lower(), StandCommand.upper()
    return np.array(list(itertools.product(*zip(lo, hi))))  # all 256 corners


def _extremes():
    """Each input at its limits with the others at default, and a random 80 % box."""
    lo, hi = StandCommand.lower(), StandCommand.upper()
    singles = []
    for i in range(len(lo)):  # each input at its limits, the others at default
        for v in (lo[i], hi[i]):
            c = StandCommand().to_array()
            c[i] = v
            singles.append(c)
    mid, half = (lo + hi) / 2, 0.8 * (hi - lo) / 2
    inner = np.random.default_rng(5).uniform(mid - half, mid + half, (300, len(lo)))
    return np.concatenate([np.array(singles), inner])


def test_default_command_is_the_nominal_pose(standing):
    ref = standing.evaluate(np.zeros((1, 3)), StandCommand().to_array()[None])
    assert ref.torso_pos[0, 2] == pytest.approx(0.34)
    np.testing.assert_allclose(ref.q[0], ROBOT.nominal, atol=0.05)
    np.testing.assert_allclose(ref.q[0, ROBOT.indices("neck")], 0.0, atol=1e-6)
    assert ref.contact.all() and not ref.qdot.any() and not ref.torso_linvel.any()


def test_command_extremes_keep_feet_planted_limits_and_balance(standing):
    cmds = _extremes()
    n = len(cmds)
    rng = np.random.default_rng(0)
    frame = np.stack([rng.uniform(-1, 1, n), rng.uniform(-1, 1, n), rng.uniform(-3, 3, n)], -1)
    ref = standing.evaluate(frame, cmds)
    assert np.all(ref.q >= ROBOT.lower) and np.all(ref.q <= ROBOT.upper)
    # Leg joints are never clipped: the IK solution itself is inside the ranges.
    legs = ROBOT.indices("leg")
    assert np.all(ref.q[:, legs] > ROBOT.lower[legs]) and np.all(ref.q[:, legs] < ROBOT.upper[legs])
    got = measure(standing.kin.model, ref)
    Rz = rot_axis(2, frame[:, 2])[:, :2, :2]
    for side in (0, 1):
        stance = frame[:, :2] + Rz @ standing.stance[side]
        assert np.abs(got.ankle[:, side, :2] - stance).max() < FOOT_TOL
        assert np.abs(got.sole_low[:, side]).max() < FOOT_TOL
        # Foot heading follows the path frame (no twist on the floor).
        heading = np.arctan2(got.foot_R[:, side, 1, 0], got.foot_R[:, side, 0, 0])
        assert np.abs(np.angle(np.exp(1j * (heading - frame[:, 2])))).max() < 1e-6
    centre = standing.support_centre_world(frame)
    assert np.abs(got.com[:, :2] - centre).max() < COM_TOL
    outline = sole_outline(standing.kin.model)
    margins = [support_margin(got.com[i, :2], got.ankle[i], got.foot_R[i], ref.contact[i], outline)
               for i in range(n)]
    assert min(margins) > 0.03  # well inside: the polygon is 14 cm x 23 cm


def test_all_corners_respect_limits_and_keep_the_com_inside_the_support_polygon(standing):
    cmds = _corners()
    ref = standing.evaluate(np.zeros((len(cmds), 3)), cmds)
    assert np.all(ref.q >= ROBOT.lower) and np.all(ref.q <= ROBOT.upper)
    got = measure(standing.kin.model, ref)
    outline = sole_outline(standing.kin.model)
    margins = [support_margin(got.com[i, :2], got.ankle[i], got.foot_R[i], ref.contact[i], outline)
               for i in range(len(cmds))]
    assert min(margins) > 0.03
    assert np.abs(got.com[:, :2] - standing.support_centre).max() < COM_TOL
    for side in (0, 1):
        assert np.abs(got.ankle[:, side, :2] - standing.stance[side]).max() < CORNER_FOOT_TOL
        assert np.abs(got.sole_low[:, side]).max() < 0.005


def test_torso_follows_the_command_in_path_coordinates(standing):
    rng = np.random.default_rng(1)
    cmds = rng.uniform(StandCommand.lower(), StandCommand.upper(), (100, 8))
    frame = rng.uniform(-2, 2, (100, 3))
    ref = standing.evaluate(frame, cmds)
    np.testing.assert_allclose(ref.torso_pos[:, 2], cmds[:, 4], atol=1e-12)
    R = rot_axis(2, frame[:, 2]) @ euler_zyx(cmds[:, 5], cmds[:, 6], cmds[:, 7])
    np.testing.assert_allclose(quat_to_matrix(ref.torso_quat), R, atol=1e-9)


def test_head_meets_reachable_commands(standing):
    # Head lowered and turned within the neck's reach: height and orientation are exact.
    cmd = np.array([[-0.03, 0.2, 0.3, 0.5, 0.33, 0.05, 0.1, -0.2]])
    frame = np.array([[0.3, -0.2, 0.7]])
    ref = standing.evaluate(frame, cmd)
    got = measure(standing.kin.model, ref)
    assert got.head[0, 2] == pytest.approx(standing.nominal_head_z - 0.03, abs=1e-9)
    xpos, xmat = standing.kin.forward(ref.torso_pos, quat_to_matrix(ref.torso_quat), ref.q)
    want = rot_axis(2, frame[:, 2]) @ euler_zyx(0.2, 0.3, 0.5)
    np.testing.assert_allclose(xmat[0, standing.kin.head], want[0], atol=1e-9)


def test_path_frame_moves_the_whole_pose_rigidly(standing):
    cmd = np.array([[0.0, 0.1, -0.2, 0.3, 0.3, 0.1, 0.2, 0.3]])
    a = standing.evaluate(np.zeros((1, 3)), cmd)
    b = standing.evaluate(np.array([[1.0, 2.0, 1.2]]), cmd)
    np.testing.assert_allclose(b.q, a.q, atol=1e-6)
    moved = rot_axis(2, np.array(1.2)) @ a.torso_pos[0] + [1.0, 2.0, 0.0]
    np.testing.assert_allclose(b.torso_pos[0], moved, atol=1e-6)


def test_commands_outside_the_ranges_are_clamped(standing):
    wild = np.array([[1.0, 2.0, -3.0, 4.0, 0.9, 1.0, -1.0, 2.0]])
    a = standing.evaluate(np.zeros((1, 3)), wild)
    clamped = np.clip(wild, StandCommand.lower(), StandCommand.upper())
    b = standing.evaluate(np.zeros((1, 3)), clamped)
    np.testing.assert_allclose(a.q, b.q)
    with pytest.raises(ValueError, match="rows"):
        standing.evaluate(np.zeros((2, 3)), wild)
