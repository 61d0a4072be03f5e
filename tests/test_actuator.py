"""Each actuator-model equation against hand-computed values."""

import numpy as np
import pytest

from puppet.control.actuator import ActuatorModel, ActuatorRandomization
from puppet.robot import ACTUATOR_CLASSES, ROBOT

KNEE = ROBOT.index("left_knee")  # A1
ANKLE = ROBOT.index("left_ankle")  # Go1
NECK_YAW = ROBOT.index("neck_yaw")  # XH540
J = ROBOT.num_joints


def exact():
    return ActuatorModel(1, np.random.default_rng(0), ActuatorRandomization.off())


def full_row(index, value, fill=0.0):
    row = np.full((1, J), fill)
    row[0, index] = value
    return row


@pytest.mark.parametrize("qdot, upper, lower", [
    (0.0, 34.0, -34.0),
    (7.4, 34.0, -34.0),
    (13.7, 34.0 * (20.0 - 13.7) / (20.0 - 7.4), -34.0),  # ramp half-way: 17 N m; braking full
    (20.0, 0.0, -34.0),
    (25.0, 0.0, -34.0),
    (-13.7, 34.0, -17.0),
])
def test_a1_torque_limits_across_the_torque_speed_curve(qdot, upper, lower):
    lo, hi = exact().torque_limits(full_row(KNEE, qdot))
    assert hi[0, KNEE] == pytest.approx(upper)
    assert lo[0, KNEE] == pytest.approx(lower)


def test_torque_is_clamped_then_friction_subtracted():
    m = exact()
    a1 = ACTUATOR_CLASSES["A1"]
    qdot = 13.7
    # Huge setpoint error: the motor torque saturates at the speed-dependent limit (17 N m).
    tau, tau_m = m.joint_torque(full_row(KNEE, 10.0), np.zeros((1, J)), full_row(KNEE, qdot), 1 / 600)
    assert tau_m[0, KNEE] == pytest.approx(a1.kp * 10.0 - a1.kd * qdot)
    friction = a1.mu_s * np.tanh(qdot / a1.qdot_s) + a1.mu_d * qdot
    assert tau[0, KNEE] == pytest.approx(17.0 - friction)


def test_friction_law():
    go1 = ACTUATOR_CLASSES["Go1"]
    f = exact().friction(full_row(ANKLE, 0.05))[0, ANKLE]
    assert f == pytest.approx(go1.mu_s * np.tanh(0.05 / go1.qdot_s) + go1.mu_d * 0.05)
    assert exact().friction(full_row(ANKLE, -0.05))[0, ANKLE] == pytest.approx(-f)


def test_quasi_direct_drive_pd_uses_encoder_offset_and_joint_velocity():
    m = exact()
    m.encoder_offset[0, ANKLE] = 0.01
    go1 = ACTUATOR_CLASSES["Go1"]
    tau_m = m.motor_torque(full_row(ANKLE, 0.3), full_row(ANKLE, 0.1), full_row(ANKLE, 2.0), 1 / 600)
    assert tau_m[0, ANKLE] == pytest.approx(go1.kp * (0.3 - 0.11) - go1.kd * 2.0)


def test_head_pd_differentiates_the_setpoint_error_not_the_velocity():
    m = exact()
    xh = ACTUATOR_CLASSES["XH540"]
    dt = 1 / 600
    m.motor_torque(full_row(NECK_YAW, 0.20), np.zeros((1, J)), full_row(NECK_YAW, 5.0), dt)
    tau_m = m.motor_torque(full_row(NECK_YAW, 0.21), full_row(NECK_YAW, 0.005), full_row(NECK_YAW, 5.0), dt)
    e0, e1 = 0.20, 0.21 - 0.005
    assert tau_m[0, NECK_YAW] == pytest.approx(xh.kp * e1 + xh.kd * (e1 - e0) / dt)


def test_backlash_moves_the_reading_towards_the_torque():
    m = exact()
    m.backlash[:] = 0.01
    q = np.zeros((1, J))
    push = m.measure(q, q, np.full((1, J), 50.0))
    pull = m.measure(q, q, np.full((1, J), -50.0))
    np.testing.assert_allclose(push, 0.005, atol=1e-9)
    np.testing.assert_allclose(pull, -0.005, atol=1e-9)


def test_position_noise_grows_with_speed():
    r = ActuatorRandomization(encoder_offset=False, backlash=False, armature=False, position_noise=True)
    m = ActuatorModel(4000, np.random.default_rng(1), r)
    a1 = ACTUATOR_CLASSES["A1"]
    q = np.zeros((4000, J))
    for speed in (0.0, 10.0):
        readings = m.measure(q, np.full((4000, J), speed), q)[:, KNEE]
        assert readings.std() == pytest.approx(a1.sigma_q0 + a1.sigma_q1 * speed, rel=0.08)


def test_per_episode_terms_are_seeded_and_within_the_table():
    a = ActuatorModel(256, np.random.default_rng(7))
    b = ActuatorModel(256, np.random.default_rng(7))
    np.testing.assert_array_equal(a.encoder_offset, b.encoder_offset)
    assert np.all(np.abs(a.encoder_offset) <= 0.02)
    assert np.all(a.backlash >= a.b_min) and np.all(a.backlash <= a.b_max)
    assert np.all(np.abs(a.armature / a.armature_nominal - 1) <= 0.2 + 1e-12)
    before = a.encoder_offset.copy()
    a.reset(np.array([3]))
    assert not np.allclose(a.encoder_offset[3], before[3])
    np.testing.assert_array_equal(a.encoder_offset[4:], before[4:])


def test_max_setpoint_deviation_allows_full_torque():
    m = exact()
    np.testing.assert_allclose(m.max_setpoint_deviation * m.kp, m.tau_max)
