"""Episodic references: every motion starts and ends standing, feet, flight, limits, boosts."""

import numpy as np
import pytest

from puppet.robot import ROBOT
from sim.reference.checks import measure, sole_outline, support_margin
from sim.reference.episodic import (MOTION_IDS, EpisodicMotion, MotionFileError, available)
from puppet.control.rotations import quat_to_matrix, rot_axis, rotation_log
from sim.reference.splines import GRAVITY
from sim.reference.standing import StandingReference

SLIDE_TOL = 1e-3  # m: a foot in contact moves less than this over the contact
GROUND_TOL = 1e-3  # m: a foot in contact touches the floor


@pytest.fixture(scope="module")
def standing():
    return StandingReference()


@pytest.fixture(scope="module")
def motions(standing):
    return {name: EpisodicMotion.load(name, standing) for name in MOTION_IDS}


def _play(motion, n=None, frame=(0.4, -0.3, 0.8)):
    n = n or int(motion.duration * 100) + 1
    phase = np.linspace(0, 1, n)
    state = motion.evaluate(np.tile(frame, (n, 1)), phase)
    return state, phase * motion.duration


def test_all_trackpad_motions_exist_with_plausible_durations(motions):
    assert set(MOTION_IDS) <= set(available())
    for m in motions.values():
        assert 2.0 <= m.duration <= 5.0
        assert m.phase_rate == pytest.approx(1 / m.duration)


@pytest.mark.parametrize("name", MOTION_IDS)
def test_starts_and_ends_in_the_standing_pose(motions, standing, name):
    m = motions[name]
    frame = np.array([0.4, -0.3, 0.8])
    ends = m.evaluate(np.tile(frame, (2, 1)), np.array([0.0, 1.0]))
    end_frame = np.array([*(frame[:2] + rot_axis(2, frame[2])[:2, :2] @ m.end_frame[:2]),
                          frame[2] + m.end_frame[2]])
    for i, f in enumerate((frame, end_frame)):
        stand = standing.evaluate(f[None], np.array([[0, 0, 0, 0, 0.34, 0, 0, 0]]))
        np.testing.assert_allclose(ends.q[i], stand.q[0], atol=1e-6)
        np.testing.assert_allclose(ends.torso_pos[i], stand.torso_pos[0], atol=1e-6)
        np.testing.assert_allclose(quat_to_matrix(ends.torso_quat[i]),
                                   quat_to_matrix(stand.torso_quat[0]), atol=1e-6)
        assert np.abs(ends.qdot[i]).max() < 1e-3 and np.abs(ends.torso_linvel[i]).max() < 1e-3
        assert ends.contact[i].all()
    np.testing.assert_allclose(ends.q[0], ROBOT.nominal, atol=0.05)  # close to the nominal pose


@pytest.mark.parametrize("name", MOTION_IDS)
def test_feet_limits_and_balance(motions, standing, name):
    m = motions[name]
    state, t = _play(m)
    # Leg joints inside their ranges without clipping; the neck within its ranges.
    legs = ROBOT.indices("leg")
    assert np.all(state.q[:, legs] > ROBOT.lower[legs])
    assert np.all(state.q[:, legs] < ROBOT.upper[legs])
    assert np.all(state.q >= ROBOT.lower) and np.all(state.q <= ROBOT.upper)
    got = measure(standing.kin.model, state)
    for side in (0, 1):
        c = state.contact[:, side]
        assert np.abs(got.sole_low[c, side]).max() < GROUND_TOL
        assert (got.sole_low[~c, side] > -1e-9).all()  # a lifted foot is above the floor
        start = None
        for i in range(len(c) + 1):  # contiguous contacts: the ankle does not slide
            if i < len(c) and c[i]:
                start = i if start is None else start
            elif start is not None:
                seg = got.ankle[start:i, side, :2]
                assert np.linalg.norm(seg - seg[0], axis=1).max() < SLIDE_TOL
                start = None
    # While both feet are down the CoM projects inside the support polygon.
    outline = sole_outline(standing.kin.model)
    both = np.flatnonzero(state.contact.all(axis=1))
    margins = [support_margin(got.com[i, :2], got.ankle[i], got.foot_R[i], state.contact[i],
                              outline) for i in both]
    assert min(margins) > 0.0


@pytest.mark.parametrize("name", MOTION_IDS)
def test_velocities_agree_with_finite_differences(motions, name):
    m = motions[name]
    state, t = _play(m, n=m.table.axes[0].n)  # at the table's samples (200 Hz)
    dt = t[1] - t[0]
    mid = slice(1, -1)
    fd = (state.torso_pos[2:] - state.torso_pos[:-2]) / (2 * dt)
    assert np.abs(fd - state.torso_linvel[mid]).max() < 0.03
    R = quat_to_matrix(state.torso_quat)
    fd_w = rotation_log(R[2:] @ np.swapaxes(R[:-2], -1, -2)) / (2 * dt)
    assert np.abs(fd_w - state.torso_angvel[mid]).max() < 0.1
    fd_q = (state.q[2:] - state.q[:-2]) / (2 * dt)
    # Curves are C1: where the acceleration jumps (the jump's take-off) a central difference
    # over 10 ms is off by about that jump times h / 4.
    err = np.abs(fd_q - state.qdot[mid])
    assert err.max() < 1.0 and np.percentile(err, 99) < 0.2


def test_jump_has_a_ballistic_flight_phase(motions):
    m = motions["jump"]
    state, t = _play(m, n=m.table.axes[0].n)  # at the table's samples (200 Hz)
    flight = ~state.contact.any(axis=1)
    assert 0.15 < flight.sum() * (t[1] - t[0]) < 0.25  # s, both feet off the ground
    z = state.torso_pos[flight, 2]
    dt = t[1] - t[0]
    acc = (z[2:] - 2 * z[1:-1] + z[:-2]) / dt ** 2
    np.testing.assert_allclose(acc, -GRAVITY, rtol=1e-6)
    assert z.max() - z[0] > 0.03  # it really rises
    vz = state.torso_linvel[flight, 2]
    np.testing.assert_allclose(np.diff(vz) / dt, -GRAVITY, rtol=0.05)


def test_reward_boost_windows(motions):
    ex = motions["excited"].extra_weights(np.array([0.1, 0.4, 0.9]))
    assert ex["angvel_xy"].tolist() == [0.0, 1.5, 0.0]
    assert set(ex) == {"angvel_xy", "angvel_z"}
    jump = motions["jump"]
    w = jump.extra_weights(np.array([0.2, 0.43, 0.8]))
    assert set(w) == {"torso_height", "torso_orientation", "contact"}
    assert w["contact"][1] > 0 and w["contact"][0] == 0 and w["torso_height"][2] == 0
    # The contact boost covers the flight phase.
    state, t = _play(jump, n=1201)
    flight_phase = np.linspace(0, 1, 1201)[~state.contact.any(axis=1)]
    on = jump.extra_weights(flight_phase)["contact"]
    assert (on > 0).all()


def test_spin_ends_turned_around(motions):
    assert motions["spin"].end_frame == pytest.approx([0, 0, np.pi], abs=1e-6)


def test_unknown_motion_lists_the_valid_ones():
    with pytest.raises(FileNotFoundError, match="happy_dance"):
        EpisodicMotion.load("moonwalk")


@pytest.mark.parametrize("text, field", [
    ("duration: 3\nkeys:\n  - {t: 1, torso: {z: -0.02}}\n", "torso.z"),  # does not end at 0
    ("duration: 3\nkeys:\n  - {t: 1, torso: {zz: 0.1}}\n", "zz"),
    ("duration: 3\nkeys:\n  - {t: 1, arm: {x: 0.1}}\n", "arm"),
    ("duration: 3\nkeys:\n  - {t: 3, torso: {yaw: 1.0}}\n", "yaw"),  # feet disagree
    ("duration: 3\nkeys:\n  - {t: 3}\nreward_boosts:\n  - {phi_start: 0, phi_end: 1, "
     "terms: [speed], extra_weight: 1}\n", "speed"),
])
def test_bad_motion_files_name_the_field(tmp_path, standing, text, field):
    (tmp_path / "bad.yaml").write_text(text)
    with pytest.raises(MotionFileError, match=field):
        EpisodicMotion.load("bad", standing, motions_dir=tmp_path)
