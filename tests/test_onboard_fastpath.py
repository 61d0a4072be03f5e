"""The onboard low-level fast path is bit-for-bit the shared vectorised controller."""

from __future__ import annotations

import numpy as np

from puppet.control.lowlevel import LowLevelController
from puppet.onboard.fastpath import SingleLowLevel
from puppet.robot import ROBOT, SUBSTEPS


def test_fast_path_is_identical_to_the_vectorised_controller():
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
        for _ in range(SUBSTEPS + (tick % 3 == 0)):  # also a late tick (hold beyond 1)
            a = ref.setpoint(q[None])
            b = fast.setpoint(q)
            np.testing.assert_array_equal(a, b)
            q = q + 0.3 * (a[0] - q) + rng.normal(0, 1e-3, q.shape)
        if tick == 100:
            ref.reset(q[None])
            fast.reset(q[None])
    np.testing.assert_array_equal(ref.filter.z1, fast.filter.z1)
    np.testing.assert_array_equal(ref.filter.z2, fast.filter.z2)
