"""The disturbance process follows the paper's table."""

import numpy as np
import pytest

from puppet.control.disturbance import ALL, SHORT_LARGE, SMALL, DisturbanceProcess, PushLog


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


def test_every_category_strikes_within_a_training_episode():
    """From a reset, each slot starts part-way through an off duration: the large torso push
    (off 12-15 s) comes within a 12 s episode in most episodes, not never."""
    n, dt = 400, 1 / 50
    p = DisturbanceProcess(n, ALL, np.random.default_rng(3))
    struck = np.zeros((n, len(p.slots)), dtype=bool)
    first_on = np.full((n, len(p.slots)), np.inf)
    for k in range(600):  # 12 s
        p.step(dt)
        first_on[p.active & ~struck] = (k + 1) * dt
        struck |= p.active
    large = [i for i, (c, _) in enumerate(p.slots) if c is SHORT_LARGE][0]
    # P(u * off < 12 s), u ~ U(0, 1), off ~ U(12, 15) s: 12 ln(15 / 12) / 3 = 0.89.
    assert 0.85 < struck[:, large].mean() < 0.94
    assert struck.mean(axis=0).min() > 0.7  # and the small slots too
    assert first_on.min() < 0.5  # pushes no longer wait for the shortest off duration (1 s)
    p.reset()
    assert not p.active.any() and np.all(p.timer >= 0) and np.all(p.timer <= 15.0)


def test_one_category_ramps_on_top_of_the_curriculum():
    p = DisturbanceProcess(2, ALL, np.random.default_rng(4), scale=0.5)
    p.wrench[:] = 1.0
    p.set_category_scale(SHORT_LARGE.name, 0.2)
    torso = p.bodies.index("torso")  # long/small and short/large
    np.testing.assert_allclose(p.wrenches()[:, torso], 0.5 * (1.0 + 0.2))
    np.testing.assert_allclose(p.wrenches()[:, p.bodies.index("head")], 0.5)  # long/small only
    assert p.category_scale(SHORT_LARGE.name) == 0.5 * 0.2 and p.category_scale("long_small") == 0.5
    with pytest.raises(ValueError, match="no disturbance category 'gust'.*short_small"):
        p.set_category_scale("gust", 1.0)


def test_the_push_log_keeps_pushes_that_are_on_or_ended_within_a_second():
    process = DisturbanceProcess(1, SMALL, np.random.default_rng(0))
    process.active[:] = False
    log = PushLog(process)
    slot = 4  # long_small on the torso
    assert log.names[slot] == ("long_small", "torso")
    log.sample(0.0)
    assert log.recent(0.0) == []
    process.active[0, slot], process.wrench[0, slot] = True, [3.0, 4.0, 0.0, 0.0, 0.0, 0.2]
    for t in (0.5, 1.0, 2.5):
        log.sample(t)
    on = log.recent(2.5)
    assert on == [{"category": "long_small", "body": "torso", "force_n": 5.0, "torque_nm": 0.2,
                   "force_xyz": [3.0, 4.0, 0.0], "held_s": 2.0, "still_on": True}]
    process.active[0, slot], process.wrench[0, slot] = False, 0.0
    log.sample(3.0)
    assert log.recent(3.5)[0]["held_s"] == 2.5 and not log.recent(3.5)[0]["still_on"]
    assert log.recent(4.5) == []  # ended more than a second before
    process.set_category_scale("long_small", 0.5)  # a new push is logged at its effective size
    process.active[0, slot], process.wrench[0, slot] = True, [3.0, 4.0, 0.0, 0.0, 0.0, 0.0]
    log.sample(5.0)
    assert log.recent(5.0)[0]["force_n"] == 2.5 and log.recent(5.0)[0]["held_s"] == 0.0
    assert PushLog(None).recent(1.0) == []
