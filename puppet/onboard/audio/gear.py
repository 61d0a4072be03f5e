"""Gear sounds synthesised from actuator speeds: a continuous whine that follows |qdot|.

Fed once per control tick with the joint velocities (rad/s); the speed
measure is the mean absolute joint velocity. Pitch rises linearly with
speed and loudness saturates smoothly with it; below ``deadband`` rad/s the
voice is silent. Frequency and amplitude are ramped linearly across each
block and the oscillator phase runs continuously, so there are no clicks
between ticks. The tone is a few harmonics of the whine plus a little
band-limited noise (the rattle of the gear train).
"""

from __future__ import annotations

import math

import numpy as np

_NOISE_TAPS = 6


class GearSound:
    """A continuous voice; ``set_speeds(qdot)`` each tick, ``render(n)`` each audio block."""

    def __init__(self, rate: int, *, gain: float = 0.25, f0: float = 180.0,
                 hz_per_rad_s: float = 160.0, f_max: float = 1800.0, speed_ref: float = 2.0,
                 deadband: float = 0.05, seed: int = 0) -> None:
        self.rate, self.gain = rate, gain
        self.f0, self.hz_per_rad_s, self.f_max = f0, hz_per_rad_s, f_max
        self.speed_ref, self.deadband = speed_ref, deadband
        self.speed = 0.0  # rad/s, the present speed measure
        self._phase = 0.0
        self._freq = f0
        self._amp = 0.0
        self._noise_tail = np.zeros(_NOISE_TAPS - 1)
        self._rng = np.random.default_rng(seed)

    def set_speeds(self, qdot: np.ndarray) -> None:
        """Joint velocities (rad/s), any shape; non-finite entries are ignored."""
        q = np.abs(np.asarray(qdot, dtype=float).reshape(-1))
        q = q[np.isfinite(q)]
        self.speed = float(q.mean()) if q.size else 0.0

    def target(self) -> tuple[float, float]:
        """(frequency Hz, amplitude) for the present speed."""
        s = max(0.0, self.speed - self.deadband)
        freq = min(self.f_max, self.f0 + self.hz_per_rad_s * s)
        amp = self.gain * (1.0 - math.exp(-s / self.speed_ref))
        return freq, amp

    def render(self, n: int) -> np.ndarray:
        """float32 (n,) mono samples; ramps from the last block's pitch and loudness."""
        freq, amp = self.target()
        ramp = np.arange(1, n + 1) / n
        f = self._freq + (freq - self._freq) * ramp
        a = self._amp + (amp - self._amp) * ramp
        self._freq, self._amp = freq, amp
        if amp == 0.0 and not np.any(a):
            return np.zeros(n, np.float32)
        phase = self._phase + np.cumsum(2.0 * math.pi * f / self.rate)
        self._phase = float(phase[-1] % (2.0 * math.pi))
        tone = 0.6 * np.sin(phase) + 0.25 * np.sin(2 * phase) + 0.15 * np.sin(3 * phase + 0.5)
        # Moving-average (low-passed) noise for the rattle, continuous across blocks.
        white = np.concatenate([self._noise_tail, self._rng.standard_normal(n)])
        noise = np.convolve(white, np.full(_NOISE_TAPS, 1.0 / _NOISE_TAPS), mode="valid")
        self._noise_tail = white[-(_NOISE_TAPS - 1):]
        return (a * (tone + 0.3 * noise)).astype(np.float32)
