"""The onboard low-level fast path equals the shared vectorised controller to rounding."""

from __future__ import annotations

import numpy as np

from puppet.control.lowlevel import LowLevelController
from puppet.onboard.fastpath import SingleLowLevel
from puppet.robot import ROBOT, SUBSTEPS


def test_fast_path_equals_the_vectorised_controller():
    rng = np.random.default_rng(0)
    ref, fast = LowLevelController(1), SingleLowLevel()
    start = ROBOT.nominal + rng.normal(0, 0.1, ROBOT.num_joints)
    ref.reset(start[None])
    fast.reset(start[None])
    q = start.copy()
    for tick in range(200):
        target = ROBOT.nominal + rng.normal(0, 0.5, ROBOT.num_joints)
        if tick % 50 == 7:  # a big jump: clipping around the measured position is active
            target = target + 3.0
        ref.set_target(target[None])
        fast.set_target(target[None])
        for substep in range(SUBSTEPS + (tick % 3 == 0)):  # also a late tick (hold beyond 1)
            a = ref.setpoint(q[None])
            b = fast.setpoint(q)
            np.testing.assert_allclose(b, a, rtol=0, atol=1e-12)
            q = q + 0.3 * (a[0] - q) + rng.normal(0, 1e-3, q.shape)
            if (tick, substep) in ((100, SUBSTEPS - 1), (150, 4)):  # after a period, within one
                ref.reset(q[None])
                fast.reset(q[None])
    np.testing.assert_allclose(fast.filter.z1, ref.filter.z1, rtol=0, atol=1e-12)
    np.testing.assert_allclose(fast.filter.z2, ref.filter.z2, rtol=0, atol=1e-12)


def test_period_map_reproduces_the_filter_recursion():
    """One period from an unsettled filter state, value by value, against LowPassFilter."""
    from puppet.control.lowlevel import LowPassFilter
    from puppet.onboard.fastpath import period_map

    rng = np.random.default_rng(1)
    f = LowPassFilter((3,))
    f.z1, f.z2 = rng.normal(size=3), rng.normal(size=3)
    previous, current = rng.normal(size=3), rng.normal(size=3)
    start = np.stack([f.z1, f.z2, previous, current])
    expected = []
    for k in range(1, SUBSTEPS + 1):
        y = f(previous + k / SUBSTEPS * (current - previous))
        expected.append((y, f.z1, f.z2))
    got = period_map(f.b, f.a) @ start
    np.testing.assert_allclose(got, np.array(expected).transpose(1, 0, 2), rtol=0, atol=1e-12)
