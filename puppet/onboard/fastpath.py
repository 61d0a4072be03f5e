"""The low-level path for one robot without numpy's per-call overhead on (1, J) arrays.

``SingleLowLevel`` is ``LowLevelController`` with ``num_envs = 1``. Within one
policy period nothing the filter sees depends on the measurement: its input is
the first-order hold from the previous to the current target. So the period's
filter outputs and states are one linear map of (z1, z2, previous, current) at
its start, computed in a single matrix product on the period's first
setpoint; each 600 Hz setpoint is then a row lookup and the clip around the
measured position. The result equals the vectorised controller to rounding
(tests/test_onboard_fastpath.py) at a fraction of the cost, which is most of
the 50 Hz tick's without physics. State stays in the base class's (1, J)
arrays, so ``reset`` and ``set_target`` are shared.
"""

from __future__ import annotations

import numpy as np

from puppet.control.lowlevel import LowLevelController, LowPassFilter
from puppet.robot import SUBSTEPS


def period_map(b: np.ndarray, a: np.ndarray, steps: int = SUBSTEPS) -> np.ndarray:
    """(3, steps, 4): filter output y_k and state z1_k, z2_k after hold step k = 1..steps,
    as coefficients of (z1, z2, previous, current) at the period's start.

    ``LowPassFilter`` itself, run on coefficient vectors instead of values.
    """
    f = LowPassFilter((4,))
    f.b, f.a = b, a
    f.z1, f.z2, previous, current = np.eye(4)
    out = np.zeros((3, steps, 4))
    for k in range(steps):
        w = (k + 1) / steps
        out[:, k] = f(previous + w * (current - previous)), f.z1, f.z2
    return out


class SingleLowLevel(LowLevelController):
    """One robot. ``setpoint(q_measured (J,) or (1, J)) -> (1, J)``, like the base class."""

    def __init__(self, max_deviation: np.ndarray | None = None, **kw):
        super().__init__(1, max_deviation, **kw)
        self._map = period_map(self.filter.b, self.filter.a).reshape(3 * SUBSTEPS, 4)
        self._period = np.zeros((3, SUBSTEPS, 1, self.robot.num_joints))

    def setpoint(self, q_measured: np.ndarray) -> np.ndarray:
        k = int(self.substep[0])
        self.substep[0] = k + 1  # item assignment: no ufunc call on the (1,) array
        f = self.filter
        if k == 0:
            start = np.concatenate([f.z1, f.z2, self.previous, self.current])
            self._period = (self._map @ start).reshape(3, SUBSTEPS, 1, -1)
        if k < SUBSTEPS:
            # Views, not copies: each period is a new array, and a filter reset (which writes
            # into the state) restarts the period, so these rows are not read again.
            y, f.z1, f.z2 = self._period[:, k]
        else:  # a late tick: the hold stays at the current target
            y = f(self.current)
        m = self.max_deviation
        out = q_measured - m  # the clip's lower bound, then the setpoint, in place
        np.maximum(y[0], out, out=out)  # (J,) rows: numpy's broadcasting path costs more
        return np.minimum(out, q_measured + m, out=out).reshape(1, -1)
