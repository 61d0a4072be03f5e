"""The 50 Hz -> 600 Hz low-level path: hold, filter, clipping, action transform."""

import numpy as np
import pytest

from puppet.control.lowlevel import (LowLevelController, LowPassFilter, action_to_target,
                                     target_to_action)
from puppet.robot import FILTER_CUTOFF_HZ, LOWLEVEL_RATE_HZ, ROBOT, SUBSTEPS


def gain_at(freq_hz: float) -> float:
    """Steady-state amplitude gain of the filter for a sinusoid, measured by simulation."""
    f = LowPassFilter((1,))
    t = np.arange(int(LOWLEVEL_RATE_HZ * 2)) / LOWLEVEL_RATE_HZ
    y = np.array([f(np.array([np.sin(2 * np.pi * freq_hz * ti)]))[0] for ti in t])
    tail = y[len(y) // 2:]
    return (tail.max() - tail.min()) / 2


def test_filter_minus_3db_point_is_37_5_hz():
    lo, hi = 10.0, 100.0
    for _ in range(30):  # bisection on the measured gain
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if gain_at(mid) > 1 / np.sqrt(2) else (lo, mid)
    assert 0.5 * (lo + hi) == pytest.approx(FILTER_CUTOFF_HZ, rel=0.05)
    assert gain_at(2.0) == pytest.approx(1.0, abs=0.01)


def test_filter_reset_is_steady_state():
    f = LowPassFilter((2,))
    f.reset(np.array([0.3, -1.2]))
    for _ in range(5):
        np.testing.assert_allclose(f(np.array([0.3, -1.2])), [0.3, -1.2])


def test_first_order_hold_ramps_and_settles_on_the_new_target():
    ll = LowLevelController(1, max_deviation=np.full(ROBOT.num_joints, 10.0))
    ll.reset(ROBOT.nominal)
    target = ROBOT.nominal + 0.1
    ll.set_target(target[None])
    out = [ll.setpoint(ROBOT.nominal[None])[0, 0] for _ in range(SUBSTEPS)]
    assert np.all(np.diff(out) > 0)  # monotone rise inside one policy period
    assert out[-1] < target[0]  # filtered: lags behind the held value
    for _ in range(5):
        ll.set_target(target[None])
        last = [ll.setpoint(ROBOT.nominal[None]) for _ in range(SUBSTEPS)][-1]
    np.testing.assert_allclose(last[0], target, atol=1e-4)


def test_setpoints_are_clipped_around_the_measured_position():
    dev = np.full(ROBOT.num_joints, 0.2)
    ll = LowLevelController(1, max_deviation=dev)
    ll.reset(ROBOT.nominal + 1.0)
    measured = ROBOT.nominal[None]
    sp = ll.setpoint(measured)
    np.testing.assert_allclose(sp, measured + 0.2)


def test_default_deviation_is_tau_max_over_kp():
    ll = LowLevelController(1)
    np.testing.assert_allclose(ll.max_deviation, ROBOT.actuator_param("tau_max") / ROBOT.actuator_param("kp"))


def test_action_transform_maps_zero_to_nominal_and_one_to_the_range():
    np.testing.assert_allclose(action_to_target(np.zeros(ROBOT.num_joints)), ROBOT.nominal)
    np.testing.assert_allclose(action_to_target(np.ones(ROBOT.num_joints)) - ROBOT.nominal, ROBOT.action_scale)
    a = np.linspace(-1, 1, ROBOT.num_joints)
    np.testing.assert_allclose(target_to_action(action_to_target(a)), a)



def test_a_restored_controller_goes_on_exactly_as_the_one_it_was_taken_from():
    rng = np.random.default_rng(5)
    J, q = ROBOT.num_joints, np.zeros((3, ROBOT.num_joints))
    running = LowLevelController(3)
    for _ in range(4):  # a few ticks of moving targets: the filter is mid-motion
        running.set_target(action_to_target(rng.normal(0, 0.5, (3, J))))
        for _ in range(SUBSTEPS):
            running.setpoint(q)
    restored, settled = LowLevelController(5), LowLevelController(3)
    ids = np.array([4, 1, 2])
    restored.restore(ids, running.current, running.filter.z1, running.filter.z2)
    settled.reset(running.current)  # what a reset there would do instead
    nxt = action_to_target(rng.normal(0, 0.5, (3, J)))
    for c in (running, settled):
        c.set_target(nxt)
    targets = restored.current.copy()
    targets[ids] = nxt
    restored.set_target(targets)
    gap = 0.0
    for _ in range(SUBSTEPS):
        expected = running.setpoint(q)
        np.testing.assert_allclose(restored.setpoint(np.zeros((5, J)))[ids], expected, atol=1e-12)
        gap = max(gap, np.abs(settled.setpoint(q) - expected).max())
    assert gap > 1e-3  # the filter state matters
