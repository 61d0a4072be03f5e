"""The master audio level: full / half / mute, toggled by R3, with a smoothed gain.

The gain moves towards its target with a one-pole low-pass (time constant
``tau_s``), evaluated per sample, so a toggle never clicks.
"""

from __future__ import annotations

import math

import numpy as np

LEVELS: dict[str, float] = {"full": 1.0, "half": 0.5, "mute": 0.0}
CYCLE = ("full", "half", "mute")
_SNAP = 1e-4  # the smoothed gain lands on its target once this close (-80 dB)


class AudioLevel:
    """Master gain with a named level; ``render(n)`` gives the per-sample gains of one block."""

    def __init__(self, rate: int, level: str = "full", tau_s: float = 0.02) -> None:
        if tau_s <= 0:
            raise ValueError(f"tau_s must be > 0, got {tau_s}")
        self.level = self._check(level)
        self.gain = LEVELS[level]  # the present (smoothed) gain
        self._a = math.exp(-1.0 / (tau_s * rate))

    @staticmethod
    def _check(level: str) -> str:
        if level not in LEVELS:
            raise ValueError(f"unknown audio level {level!r}; valid: {', '.join(LEVELS)}, toggle")
        return level

    @property
    def target(self) -> float:
        return LEVELS[self.level]

    def set(self, level: str) -> None:
        """Set a named level, or ``"toggle"`` to advance full -> half -> mute -> full."""
        if level == "toggle":
            self.toggle()
        else:
            self.level = self._check(level)

    def toggle(self) -> str:
        self.level = CYCLE[(CYCLE.index(self.level) + 1) % len(CYCLE)]
        return self.level

    def render(self, n: int) -> np.ndarray:
        """float32 (n,) gains for the next ``n`` samples; advances the smoothed gain."""
        k = np.arange(1, n + 1)
        g = self.target + (self.gain - self.target) * self._a ** k
        g = np.where(np.abs(g - self.target) < _SNAP, self.target, g)  # mute is exactly 0
        self.gain = float(g[-1]) if n else self.gain
        return g.astype(np.float32)
