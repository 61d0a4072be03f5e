"""The low-level path for one robot without numpy's per-call overhead on (1, J) arrays.

``SingleLowLevel`` is ``LowLevelController`` with ``num_envs = 1`` and a
``setpoint`` that does the very same arithmetic, in the same order, on (J,)
rows: it is bit-for-bit identical (tests/test_onboard_fastpath.py checks it
against the vectorised controller) and about three times cheaper, which is
most of the 50 Hz tick's cost without physics. State stays in the base
class's (1, J) arrays, so ``reset`` and ``set_target`` are shared.
"""

from __future__ import annotations

import numpy as np

from puppet.control.lowlevel import LowLevelController
from puppet.robot import SUBSTEPS


class SingleLowLevel(LowLevelController):
    """One robot. ``setpoint(q_measured (J,) or (1, J)) -> (1, J)``, like the base class."""

    def __init__(self, max_deviation: np.ndarray | None = None, **kw):
        super().__init__(1, max_deviation, **kw)
        b, a = self.filter.b, self.filter.a
        self._b = (float(b[0]), float(b[1]), float(b[2]))
        self._a = (float(a[1]), float(a[2]))

    def setpoint(self, q_measured: np.ndarray) -> np.ndarray:
        self.substep += 1
        w = min(int(self.substep[0]), SUBSTEPS) / SUBSTEPS
        prev, cur = self.previous[0], self.current[0]
        held = prev + w * (cur - prev)
        f = self.filter
        b0, b1, b2 = self._b
        a1, a2 = self._a
        z1, z2 = f.z1[0], f.z2[0]
        y = b0 * held + z1
        f.z1 = (b1 * held - a1 * y + z2)[None]
        f.z2 = (b2 * held - a2 * y)[None]
        q = np.asarray(q_measured, dtype=float).reshape(-1)
        m = self.max_deviation
        return np.minimum(np.maximum(y, q - m), q + m)[None]
