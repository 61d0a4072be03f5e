"""The MuJoCo twin: setpoint tracking, state estimate, show functions, rendering."""

import numpy as np
import pytest

from puppet.control.actuator import ActuatorRandomization
from puppet.control.commands import ShowCommand
from puppet.control.disturbance import SMALL
from puppet.model import load_model
from puppet.control.noise import StateNoise
from puppet.onboard.twin import MujocoTwin
from puppet.robot import ROBOT


def exact_twin(**kw):
    return MujocoTwin(actuator_randomization=ActuatorRandomization.off(), state_noise=StateNoise.off(), **kw)


def test_fixed_base_tracks_setpoints_to_within_static_friction():
    model = load_model(fixed_base=True)
    model.opt.gravity[:] = 0.0  # isolate the drives: only friction can hold an error
    twin = exact_twin(model=model)
    target = np.clip(ROBOT.nominal + 0.15, ROBOT.lower, ROBOT.upper)
    for _ in range(1800):  # 3 s at 600 Hz
        twin.write_setpoints(target)
        twin.step()
    error = np.abs(twin.true_joint_positions() - target)
    # Static friction mu_s can hold the joint off target by at most mu_s / kP.
    bound = ROBOT.actuator_param("mu_s") / ROBOT.actuator_param("kp")
    assert np.all(error <= bound * 1.05 + 1e-3), (error, bound)
    assert np.abs(twin.read_state().qdot).max() < 0.05


def test_fixed_base_gravity_sag_matches_the_gains():
    """With gravity, the soft head servo (kP 5) sags most; the legs hold within 0.1 rad."""
    twin = exact_twin(model=load_model(fixed_base=True))
    for _ in range(900):
        twin.write_setpoints(ROBOT.nominal)
        twin.step()
    error = np.abs(twin.true_joint_positions() - ROBOT.nominal)
    assert error[ROBOT.indices("leg")].max() < 0.1
    assert error[ROBOT.index("neck_pitch")] > error[ROBOT.indices("leg")].max()


def test_free_twin_starts_standing_and_reports_a_state():
    twin = exact_twin()
    s = twin.read_state()
    assert s.q.shape == s.qdot.shape == s.tau.shape == (ROBOT.num_joints,)
    assert s.foot_contact.all() and not s.body_ground_contact
    assert s.torso_pos[2] == pytest.approx(ROBOT.nominal_torso_height)
    np.testing.assert_allclose(s.q, ROBOT.nominal)


def test_reported_torque_lies_within_the_limits_it_was_held_to():
    """Setpoints far off saturate the drives; the state pairs each step's drive torque with the
    limits at that step's velocity (they ramp down with speed), so it never lies outside them."""
    twin = MujocoTwin(load_model(fixed_base=True), seed=1)
    rng = np.random.default_rng(0)
    at_limit = 0
    for k in range(600):
        if k % 60 == 0:
            setpoints = ROBOT.nominal + rng.choice([-1.0, 1.0], ROBOT.num_joints)
        twin.write_setpoints(setpoints)
        twin.step()
        s = twin.read_state()
        assert np.all(s.tau_lower <= s.tau) and np.all(s.tau <= s.tau_upper)
        at_limit += int(np.sum((s.tau == s.tau_upper) | (s.tau == s.tau_lower)))
    assert at_limit > 0


def test_pd_alone_cannot_hold_the_robot_up():
    """Without a policy the soft drives let the knees fold: the torso ends on the ground."""
    twin = exact_twin()
    for _ in range(1800):
        twin.write_setpoints(ROBOT.nominal)
        twin.step()
    state = twin.read_state()
    assert state.torso_pos[2] < 0.2
    assert state.body_ground_contact


def test_same_seed_same_trajectory_with_noise_and_disturbances():
    runs = []
    for _ in range(2):
        twin = MujocoTwin(seed=3, disturbances=SMALL)
        for _ in range(300):
            twin.write_setpoints(ROBOT.nominal)
            twin.step()
        runs.append(twin.read_state())
    np.testing.assert_array_equal(runs[0].q, runs[1].q)
    np.testing.assert_array_equal(runs[0].torso_linvel, runs[1].torso_linvel)


def test_velocities_are_reported_in_the_torso_frame():
    twin = exact_twin()
    twin.data.qvel[0:3] = [0.0, 0.5, 0.0]  # world +y
    twin.data.qpos[3:7] = [np.cos(np.pi / 4), 0, 0, np.sin(np.pi / 4)]  # yawed +90 deg
    s = twin.read_state()
    np.testing.assert_allclose(s.torso_linvel, [0.5, 0.0, 0.0], atol=1e-9)


def test_show_functions_change_the_model():
    twin = exact_twin(model=load_model(fixed_base=True))
    show = ShowCommand(left_antenna=-1.0, right_antenna=0.5, left_eye_r=1.0, left_eye_g=0.0, left_eye_b=0.0,
                       left_eye_radius=0.5, lamp=1.0)
    twin.apply_show(show)
    for _ in range(1200):
        twin.step()
    m = twin.model
    eye = m.geom(ROBOT.show.eye_geoms[0]).id
    np.testing.assert_allclose(m.geom_rgba[eye, :3], [1.0, 0.0, 0.0])
    assert m.geom_size[eye, 0] == pytest.approx(0.5 * ROBOT.show.eye_radius_max)
    assert m.light_active[m.light(ROBOT.show.lamp_light).id]
    antennas = twin.data.qpos[twin.index.antenna_qpos]
    np.testing.assert_allclose(antennas, [-1.0, 0.5], atol=0.05)
    twin.apply_show(ShowCommand(lamp=0.0))
    assert not m.light_active[m.light(ROBOT.show.lamp_light).id]


def test_antennas_do_not_disturb_the_dynamics():
    def torso_after(show):
        twin = exact_twin()
        twin.apply_show(show)
        for _ in range(300):
            twin.write_setpoints(ROBOT.nominal)
            twin.step()
        return twin.data.qpos[:3].copy()

    still = torso_after(ShowCommand())
    waving = torso_after(ShowCommand(left_antenna=-1.5, right_antenna=1.0))
    np.testing.assert_allclose(still, waving, atol=2e-3)


def test_offscreen_render_is_not_blank(tmp_path):
    from puppet.render import Renderer, save_still

    twin = exact_twin()
    renderer = Renderer(twin.model, 160, 120)
    image = renderer.frame(twin.data)
    renderer.close()
    assert image.shape == (120, 160, 3)
    assert image.std() > 10  # sky, floor and robot, not a flat fill
    # The robot is in the middle of the default camera's view: the centre differs from the corners.
    centre = image[40:80, 60:100].astype(float).mean(axis=(0, 1))
    corner = image[:20, :20].astype(float).mean(axis=(0, 1))
    assert np.abs(centre - corner).max() > 20
    assert save_still(image, tmp_path / "still.png").stat().st_size > 1000
