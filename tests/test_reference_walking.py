"""The walking reference f_peri: feet, limits, velocities, average speed, table accuracy."""

import numpy as np
import pytest

from puppet.control.commands import WalkCommand
from puppet.robot import ROBOT
from sim.reference.checks import measure
from sim.reference.gait import GaitFileError, GaitSamples
from puppet.control.rotations import quat_to_matrix, rotation_log, se2_exp
from sim.reference.walking import (LEFT_STEP_PHASE, RIGHT_STEP_PHASE, WalkingReference,
                                   generate_direct)

SLIDE_TOL = 1e-3  # m: a stance ankle moves less than this over its stance (generator)
SLIDE_TOL_TABLE = 4e-3  # m: the same through the interpolated table at off-grid commands
GROUND_TOL = 1e-3  # m: stance soles touch the floor
K = 200  # phase samples per cycle

EXTREMES = [(0, 0, 0), (0.7, 0, 0), (-0.3, 0, 0), (0, 0.4, 0), (0, -0.4, 0), (0, 0, 1.8),
            (0, 0, -1.8), (0.7, 0.4, 1.8), (0.7, -0.4, -1.8), (-0.3, 0.3, -1.2), (0.35, 0.2, 0.9)]
# Backwards, sideways and turning the other way all at their limits is the one corner where
# a hip roll reaches its range for part of the cycle (the clipped leg lets the foot move).
CORNERS = [(vx, vy, w) for vx in (-0.3, 0.7) for vy in (-0.4, 0.4) for w in (-1.8, 1.8)]
CORNER_SLIDE_TOL = 0.01  # m


@pytest.fixture(scope="module")
def walk():
    return WalkingReference()  # built once per machine (about 15 s), then cached


def _run(walk, v, direct, head=(0, 0, 0, 0), k=K, frame0=(0.3, -0.2, 0.4)):
    cmd = np.tile(np.array([*head, *v], dtype=float), (k + 1, 1))
    rate = walk.phase_rate(cmd[:1])[0]
    phase = np.arange(k + 1) / k
    t = phase / rate
    rel = se2_exp(cmd[:, 4:], t)
    c, s = np.cos(frame0[2]), np.sin(frame0[2])
    frame = np.stack([frame0[0] + c * rel[:, 0] - s * rel[:, 1],
                      frame0[1] + s * rel[:, 0] + c * rel[:, 1], frame0[2] + rel[:, 2]], -1)
    if direct:
        state, rates = generate_direct(walk.generator, frame, np.mod(phase, 1), cmd)
    else:
        state, rates = walk.evaluate(frame, np.mod(phase, 1), cmd)
    np.testing.assert_allclose(rates, rate)
    return state, rate, t, frame


def _stance_slide(state, got):
    worst = 0.0
    for side in (0, 1):
        c = state.contact[:, side]
        start = None
        for i in range(len(c) + 1):
            if i < len(c) and c[i]:
                start = i if start is None else start
            elif start is not None:
                seg = got.ankle[start:i, side, :2]
                worst = max(worst, np.linalg.norm(seg - seg[0], axis=1).max())
                start = None
    return worst


@pytest.mark.parametrize("v", EXTREMES)
def test_generator_feet_planted_limits_and_clearance(walk, v):
    state, rate, t, _ = _run(walk, v, direct=True)
    got = measure(walk.solver.kin.model, state)
    assert _stance_slide(state, got) < SLIDE_TOL
    stance = state.contact
    assert np.abs(got.sole_low[stance]).max() < GROUND_TOL
    assert got.sole_low[~stance].max() > 0.025  # the swing foot lifts clear
    assert stance.any(axis=1).all()  # never a flight phase while walking
    legs = ROBOT.indices("leg")
    assert np.all(state.q[:, legs] > ROBOT.lower[legs])
    assert np.all(state.q[:, legs] < ROBOT.upper[legs])


@pytest.mark.parametrize("v", CORNERS)
def test_velocity_corners_respect_limits(walk, v):
    state, *_ = _run(walk, v, direct=True)
    assert np.all(state.q >= ROBOT.lower) and np.all(state.q <= ROBOT.upper)
    got = measure(walk.solver.kin.model, state)
    assert _stance_slide(state, got) < CORNER_SLIDE_TOL


@pytest.mark.parametrize("v", [(0.63, 0.13, 1.1), (-0.21, -0.33, 0.5), (0.12, 0.37, -1.6)])
def test_table_feet_stay_planted_at_off_grid_commands(walk, v):
    state, *_ = _run(walk, v, direct=False)
    got = measure(walk.solver.kin.model, state)
    assert _stance_slide(state, got) < SLIDE_TOL_TABLE
    assert np.abs(got.sole_low[state.contact]).max() < 3e-3
    assert np.all(state.q >= ROBOT.lower) and np.all(state.q <= ROBOT.upper)


@pytest.mark.parametrize("v", EXTREMES + [(0.45, -0.15, 0.7)])
def test_average_velocity_over_a_cycle_matches_the_command(walk, v):
    state, rate, t, frame = _run(walk, v, direct=False)
    # Average of the torso velocity in path axes over one cycle (trapezoid over k+1 samples).
    yaw = frame[:, 2]
    vx = np.cos(yaw) * state.torso_linvel[:, 0] + np.sin(yaw) * state.torso_linvel[:, 1]
    vy = -np.sin(yaw) * state.torso_linvel[:, 0] + np.cos(yaw) * state.torso_linvel[:, 1]
    avg = np.array([np.trapezoid(vx, t), np.trapezoid(vy, t)]) / t[-1]
    w_avg = np.trapezoid(state.torso_angvel[:, 2], t) / t[-1]
    speed = np.hypot(v[0], v[1])
    # 5 % of the commanded speed; a 1.5 cm/s floor for turning on the spot, where the
    # torso's 6 mm offset from the path frame circles with the turn.
    assert np.linalg.norm(avg - v[:2]) <= max(0.05 * speed, 0.015)
    assert abs(w_avg - v[2]) <= max(0.05 * abs(v[2]), 0.01)
    # Positions agree too: after a cycle the torso is where it was relative to the path frame.
    def in_path(i):
        d = state.torso_pos[i, :2] - frame[i, :2]
        c, s = np.cos(frame[i, 2]), np.sin(frame[i, 2])
        return np.array([c * d[0] + s * d[1], -s * d[0] + c * d[1]])
    np.testing.assert_allclose(in_path(-1), in_path(0), atol=1e-6)


@pytest.mark.parametrize("direct", [True, False])
def test_velocities_agree_with_finite_differences_of_positions(walk, direct):
    # The generator's velocities are exact up to the finite-difference error; through the
    # table, positions are linear between phase samples (1/100 cycle) so their differences
    # lag the interpolated velocities where the swing leg accelerates hardest.
    q99, qmax = (0.05, 0.3) if direct else (0.8, 3.0)
    for v in [(0.7, 0.0, 0.0), (0.2, -0.3, 1.2), (0.0, 0.0, 0.0)]:
        state, rate, t, _ = _run(walk, v, direct=direct, k=400)
        dt = t[1] - t[0]
        mid = slice(1, -1)
        fd_pos = (state.torso_pos[2:] - state.torso_pos[:-2]) / (2 * dt)
        assert np.abs(fd_pos - state.torso_linvel[mid]).max() < 0.05  # m/s
        R = quat_to_matrix(state.torso_quat)
        fd_w = rotation_log(R[2:] @ np.swapaxes(R[:-2], -1, -2)) / (2 * dt)
        assert np.abs(fd_w - state.torso_angvel[mid]).max() < 0.1  # rad/s
        fd_q = (state.q[2:] - state.q[:-2]) / (2 * dt)
        err = np.abs(fd_q - state.qdot[mid])
        assert np.percentile(err, 99) < q99 and err.max() < qmax  # rad/s
        assert np.abs(state.qdot).max() < 25  # nothing wild


def test_table_lookup_matches_the_generator(walk):
    rng = np.random.default_rng(7)
    n = 600
    cmd = rng.uniform(WalkCommand.lower(), WalkCommand.upper(), (n, 7))
    phase = rng.uniform(0, 1, n)
    frame = rng.uniform(-1, 1, (n, 3))
    a, _ = walk.evaluate(frame, phase, cmd)
    b, _ = generate_direct(walk.generator, frame, phase, cmd)
    assert np.abs(a.torso_pos - b.torso_pos).max() < 3e-3  # m
    assert np.abs(a.torso_linvel - b.torso_linvel).max() < 0.05  # m/s
    assert np.abs(a.q - b.q).max() < 0.05  # rad
    assert np.abs(a.q - b.q).mean() < 0.003
    assert np.percentile(np.abs(a.qdot - b.qdot), 99) < 0.5  # rad/s
    assert (a.contact != b.contact).mean() < 0.02  # only at contact switches


def test_zero_command_steps_in_place(walk):
    state, *_ = _run(walk, (0, 0, 0), direct=False)
    got = measure(walk.solver.kin.model, state)
    assert (~state.contact).any(axis=0).all()  # both feet take a step
    assert got.sole_low.max() > 0.02
    assert np.ptp(got.ankle[:, :, :2], axis=0).max() < 1e-3  # and put it back where it was


def test_step_phases_and_double_support_windows(walk):
    for v in [(0, 0, 0), (0.7, 0.2, -1.0)]:
        cmd = np.tile(np.array([0, 0, 0, 0, *v], dtype=float), (K, 1))
        phase = np.arange(K) / K
        state, _ = walk.evaluate(np.zeros((K, 3)), phase, cmd)
        ds = walk.double_support(phase, cmd)
        interior = np.ones(K, bool)  # away from the switches the table's flags are exact
        windows = walk.double_support_windows(cmd[:1])[0]
        for lo, hi in windows:
            interior &= np.abs(phase - lo) > 0.015
            interior &= np.abs(phase - hi) > 0.015
        interior &= np.abs(phase - 0.0) > 0.015
        np.testing.assert_array_equal(ds[interior], state.contact.all(axis=1)[interior])
        just_after = lambda p: int(round((p + 0.02) * K)) % K  # noqa: E731
        assert not state.contact[just_after(LEFT_STEP_PHASE), 0]
        assert state.contact[just_after(LEFT_STEP_PHASE), 1]
        assert not state.contact[just_after(RIGHT_STEP_PHASE), 1]
        assert state.contact[just_after(RIGHT_STEP_PHASE), 0]
        assert windows[0, 1] == RIGHT_STEP_PHASE and windows[1, 1] == 1.0


def test_phase_rate_is_the_gait_samples_step_frequency(walk):
    gait = walk.gait
    for speed, row in zip(gait.speeds, gait.table):
        cmd = np.array([[0, 0, 0, 0, speed, 0, 0]])
        assert walk.phase_rate(cmd)[0] == pytest.approx(row[0])


def test_head_commands_offset_the_walks_head(walk):
    cmd = np.array([[-0.02, 0.1, 0.2, 0.4, 0.3, 0.0, 0.0]])
    base = cmd.copy()
    base[0, :4] = 0
    a, _ = walk.evaluate(np.zeros((1, 3)), np.array([0.3]), cmd)
    b, _ = walk.evaluate(np.zeros((1, 3)), np.array([0.3]), base)
    ga, gb = measure(walk.solver.kin.model, a), measure(walk.solver.kin.model, b)
    # Lower by the offset, less a few mm where the walk's head sits near the neck's reach.
    assert -0.022 < ga.head[0, 2] - gb.head[0, 2] < -0.014
    xpos, xmat = walk.solver.kin.forward(a.torso_pos, quat_to_matrix(a.torso_quat), a.q)
    from puppet.control.rotations import euler_zyx
    np.testing.assert_allclose(xmat[0, walk.solver.kin.head], euler_zyx(0.1, 0.2, 0.4), atol=1e-6)
    np.testing.assert_allclose(a.q[:, ROBOT.indices("leg")], b.q[:, ROBOT.indices("leg")])


def test_bad_gait_file_names_the_field(tmp_path):
    bad = tmp_path / "walk.yaml"
    bad.write_text("samples:\n  - {speed: 0.0, step_frequency: 9.0}\n")
    with pytest.raises(GaitFileError, match="step_frequency"):
        GaitSamples.load(bad)
    bad.write_text("samples: 3\n")
    with pytest.raises(GaitFileError, match=str(bad)):
        GaitSamples.load(bad)
