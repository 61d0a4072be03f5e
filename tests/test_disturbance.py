"""The disturbance process follows the paper's table."""

import numpy as np

from puppet.control.disturbance import ALL, SHORT_LARGE, SMALL, DisturbanceProcess


def test_wrenches_and_durations_stay_inside_the_table():
    p = DisturbanceProcess(64, ALL, np.random.default_rng(0))
    dt = 1 / 50
    on_time = np.zeros((64, len(p.slots)))
    for _ in range(3000):  # 60 s
        p.step(dt)
        on_time += p.active * dt
        for s, (cat, _) in enumerate(p.slots):
            w = np.abs(p.wrench[:, s][p.active[:, s]])
            if w.size:
                assert np.all(w[:, :2] >= cat.force_xy[0]) and np.all(w[:, :2] <= cat.force_xy[1])
                assert np.all(w[:, 2] <= cat.force_z[1]) and np.all(w[:, 3:5] <= cat.torque_xy[1])
        assert np.all(p.wrench[~p.active] == 0)
    large = [i for i, (c, _) in enumerate(p.slots) if c is SHORT_LARGE][0]
    # A 0.1 s push every 12-15 s: about 0.4-0.5 s of the minute.
    assert np.all(on_time[:, large] < 1.0) and on_time[:, large].mean() > 0.2


def test_wrenches_sum_per_body_and_scale_with_the_curriculum():
    p = DisturbanceProcess(2, SMALL, np.random.default_rng(1), scale=0.5)
    p.wrench[:] = 1.0
    w = p.wrenches()
    torso = p.bodies.index("torso")
    foot = p.bodies.index("left_foot")
    np.testing.assert_allclose(w[:, torso], 0.5)  # one slot on the torso (long/small)
    np.testing.assert_allclose(w[:, foot], 0.5)
    assert w.shape == (2, len(p.bodies), 6)


def test_step_reports_exactly_the_steps_that_change_the_wrenches():
    p = DisturbanceProcess(3, ALL, np.random.default_rng(2))
    before = p.wrenches()
    switches = 0
    for _ in range(6000):  # 10 s at 600 Hz
        changed = p.step(1 / 600)
        after = p.wrenches()
        assert changed == (not np.array_equal(before, after))
        switches += changed
        before = after
    assert switches > 10
