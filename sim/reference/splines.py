"""Keyframe curves: monotone cubic Hermite interpolation, with ballistic segments.

Monotone (Fritsch-Carlson) tangents never overshoot the keys, so a channel held
between two equal keys is exactly constant (a planted foot stays planted), and
the curve starts and ends with zero slope (the motion starts and ends at rest).
A ballistic segment replaces the cubic between two keys with free fall,
z(t) = z0 + v0 (t - t0) - g (t - t0)^2 / 2 through both keys, and hands its
take-off and landing velocities to the neighbouring cubics so the curve stays
smooth (C1).
"""

from __future__ import annotations

import numpy as np

GRAVITY = 9.81  # m/s^2


class Curve:
    """One channel: keys (times (K,) s, values (K,)) and optional ballistic key intervals."""

    def __init__(self, times: np.ndarray, values: np.ndarray,
                 ballistic: list[tuple[float, float]] = (), gravity: float = 0.0):
        t = np.asarray(times, dtype=float)
        y = np.asarray(values, dtype=float)
        if t.ndim != 1 or t.shape != y.shape or len(t) < 1:
            raise ValueError("a curve needs matching 1-D arrays of key times and values")
        if np.any(np.diff(t) <= 0):
            raise ValueError(f"key times must increase strictly, got {t.tolist()}")
        self.t, self.y = t, y
        self.slope = self._monotone_slopes(t, y)
        self.ballistic: list[tuple[int, float]] = []  # (segment index, take-off velocity)
        for t0, t1 in ballistic:
            i = int(np.searchsorted(t, t0))
            if i + 1 >= len(t) or not (np.isclose(t[i], t0) and np.isclose(t[i + 1], t1)):
                raise ValueError(f"ballistic interval [{t0}, {t1}] must span two adjacent keys")
            dt = t[i + 1] - t[i]
            v0 = (y[i + 1] - y[i]) / dt + 0.5 * gravity * dt
            self.slope[i], self.slope[i + 1] = v0, v0 - gravity * dt
            self.ballistic.append((i, v0))
        self.gravity = gravity

    @staticmethod
    def _monotone_slopes(t: np.ndarray, y: np.ndarray) -> np.ndarray:
        m = np.zeros_like(y)
        if len(t) < 3:
            return m
        h = np.diff(t)
        delta = np.diff(y) / h
        for k in range(1, len(t) - 1):
            if delta[k - 1] * delta[k] > 0:  # a weighted harmonic mean keeps it monotone
                w1, w2 = 2 * h[k] + h[k - 1], h[k] + 2 * h[k - 1]
                m[k] = (w1 + w2) / (w1 / delta[k - 1] + w2 / delta[k])
        return m  # zero at the ends and at local extrema

    def __call__(self, time: np.ndarray) -> np.ndarray:
        """Values at ``time`` (N,); held constant outside the keys."""
        x = np.clip(np.asarray(time, dtype=float), self.t[0], self.t[-1])
        if len(self.t) == 1:
            return np.full_like(x, self.y[0])
        i = np.clip(np.searchsorted(self.t, x, side="right") - 1, 0, len(self.t) - 2)
        h = self.t[i + 1] - self.t[i]
        s = (x - self.t[i]) / h
        h00, h10 = 2 * s ** 3 - 3 * s ** 2 + 1, s ** 3 - 2 * s ** 2 + s
        h01, h11 = -2 * s ** 3 + 3 * s ** 2, s ** 3 - s ** 2
        out = (h00 * self.y[i] + h10 * h * self.slope[i] + h01 * self.y[i + 1]
               + h11 * h * self.slope[i + 1])
        for seg, v0 in self.ballistic:
            tau = x - self.t[seg]
            out = np.where(i == seg, self.y[seg] + v0 * tau - 0.5 * self.gravity * tau ** 2, out)
        return out
