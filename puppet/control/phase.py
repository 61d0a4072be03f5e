"""Phase signals and their policy features (paper, Policy Training appendix).

Periodic (walking): phase in [0, 1) cycles at the reference's phase rate;
features are the first two harmonics. Episodic: phase rises from 0 to 1 over
the motion's duration; features are N = 50 Gaussian bases with sigma = 1/N.
"""

from __future__ import annotations

import bisect
import itertools

import numpy as np

HARMONICS = (1, 2)
EPISODIC_BASES = 50
# Built once: the features are computed every 50 Hz tick.
_HARMONIC_RATES = 2 * np.pi * np.array(HARMONICS, dtype=float)  # rad per cycle
_EPISODIC_CENTRES = np.linspace(0.0, 1.0, EPISODIC_BASES)


def walk_start_phase(vy: np.ndarray, yaw_rate: np.ndarray, left_step: float, right_step: float) -> np.ndarray:
    """The phase a walk starts at (paper, Policy Transitions): the step on the side of the
    turn, else of the lateral command, else the left step. Vectorised over commands."""
    side = np.where(np.abs(yaw_rate) > 1e-6, np.sign(yaw_rate), np.sign(vy))
    return np.where(side < 0, right_step, left_step)


def advance_periodic(phase: np.ndarray, rate: np.ndarray, dt: float) -> np.ndarray:
    return (phase + rate * dt) % 1.0


def advance_episodic(phase: np.ndarray, duration: float | np.ndarray, dt: float) -> np.ndarray:
    return np.minimum(phase + dt / duration, 1.0)


def periodic_features(phase: np.ndarray) -> np.ndarray:
    """(N,) -> (N, 4): sin and cos of k 2 pi phase for k = 1, 2."""
    angles = np.asarray(phase)[:, None] * _HARMONIC_RATES
    return np.concatenate([np.sin(angles), np.cos(angles)], axis=1)


def episodic_features(phase: np.ndarray, n: int = EPISODIC_BASES) -> np.ndarray:
    """(N,) -> (N, n): exp(-(phase - phase_i)^2 / (2 sigma^2)), phase_i evenly in [0, 1], sigma = 1/n."""
    centres = _EPISODIC_CENTRES if n == EPISODIC_BASES else np.linspace(0.0, 1.0, n)
    sigma = 1.0 / n
    return np.exp(-((np.asarray(phase)[:, None] - centres) ** 2) / (2 * sigma**2))


def features(kind: str, phase: np.ndarray) -> np.ndarray:
    """Phase features for a policy kind: "perpetual" (none), "periodic" or "episodic"."""
    if kind == "periodic":
        return periodic_features(phase)
    if kind == "episodic":
        return episodic_features(phase)
    if kind == "perpetual":
        return np.zeros((np.asarray(phase).shape[0], 0))
    raise ValueError(f"unknown policy kind {kind!r}; valid: perpetual, periodic, episodic")


FEATURE_SIZES = {"perpetual": 0, "periodic": 2 * len(HARMONICS), "episodic": EPISODIC_BASES}


class PhaseRateTable:
    """The walking phase rate (cycles/s) sampled on a grid over velocity commands.

    ``axes`` names the command fields of the grid (normally vx, vy, yaw_rate),
    ``points`` holds each axis' increasing sample points and ``values`` the rates
    on the full grid (shape = the axes' lengths). ``evaluate`` interpolates
    multilinearly and clamps to the grid's edges. It travels inside walking policy
    files (``to_metadata`` / ``from_metadata``) so that the runtime drives the phase
    exactly as the reference did in training, without the reference tables.
    """

    def __init__(self, axes: tuple[str, ...], points: tuple[np.ndarray, ...], values: np.ndarray):
        self.axes = tuple(axes)
        self.points = tuple(np.asarray(p, dtype=float) for p in points)
        self.values = np.asarray(values, dtype=float)
        if len(self.axes) != len(self.points):
            raise ValueError(f"phase-rate table: {len(self.axes)} axis names for {len(self.points)} axes")
        shape = tuple(len(p) for p in self.points)
        if self.values.shape != shape:
            raise ValueError(f"phase-rate table: values have shape {self.values.shape}, the axes {shape}")
        for name, p in zip(self.axes, self.points):
            if p.ndim != 1 or len(p) < 2 or np.any(np.diff(p) <= 0):
                raise ValueError(f"phase-rate table: axis {name!r} needs >= 2 increasing points")
        if not np.all(np.isfinite(self.values)) or np.any(self.values <= 0):
            raise ValueError("phase-rate table: every rate must be finite and > 0")
        self._lists = [p.tolist() for p in self.points]
        self._flat = self.values.reshape(-1).tolist()  # row-major: index = sum(i_k * stride_k)
        self._strides = [int(np.prod(shape[k + 1:])) for k in range(len(shape))]

    def evaluate(self, x: np.ndarray) -> np.ndarray:
        """Rates (N,) at the points ``x`` (N, len(axes)) given in the order of ``axes``."""
        x = np.atleast_2d(np.asarray(x, dtype=float))
        if x.shape[0] == 1:
            return np.array([self._evaluate_one(x[0].tolist())])
        d = len(self.axes)
        lower = np.empty(x.shape, dtype=int)
        frac = np.empty(x.shape)
        for k, p in enumerate(self.points):
            xk = np.clip(x[:, k], p[0], p[-1])
            i = np.clip(np.searchsorted(p, xk, side="right") - 1, 0, len(p) - 2)
            lower[:, k] = i
            frac[:, k] = (xk - p[i]) / (p[i + 1] - p[i])
        # All 2^d corners of each point's grid cell at once: (N, 2^d, d) indices and weights.
        bits = self._corners(d)
        idx = lower[:, None, :] + bits[None]
        w = np.where(bits[None], frac[:, None, :], 1.0 - frac[:, None, :]).prod(axis=2)
        return (w * self.values[tuple(idx[..., k] for k in range(d))]).sum(axis=1)

    def _evaluate_one(self, x: list[float]) -> float:
        """One point in plain Python (the 50 Hz runtime case; numpy overhead dominates there)."""
        base, frac = 0, []
        for xk, p, stride in zip(x, self._lists, self._strides):
            xk = min(max(xk, p[0]), p[-1])
            i = min(max(bisect.bisect_right(p, xk) - 1, 0), len(p) - 2)
            base += i * stride
            frac.append((xk - p[i]) / (p[i + 1] - p[i]))
        out = 0.0
        for corner in itertools.product((0, 1), repeat=len(frac)):
            w, index = 1.0, base
            for b, f, stride in zip(corner, frac, self._strides):
                if b:
                    w, index = w * f, index + stride
                else:
                    w *= 1.0 - f
            if w:
                out += w * self._flat[index]
        return out

    @staticmethod
    def _corners(d: int) -> np.ndarray:
        return (np.arange(1 << d)[:, None] >> np.arange(d)[None]) & 1

    def to_metadata(self) -> dict:
        return {"axes": list(self.axes), "points": [p.tolist() for p in self.points],
                "values": self.values.reshape(-1).tolist()}

    @classmethod
    def from_metadata(cls, d: dict) -> "PhaseRateTable":
        """Inverse of :meth:`to_metadata`; raises ValueError naming what is wrong."""
        try:
            axes, points, values = d["axes"], d["points"], d["values"]
        except (KeyError, TypeError):
            raise ValueError("phase-rate table needs 'axes', 'points' and 'values'") from None
        points = tuple(np.asarray(p, dtype=float) for p in points)
        shape = tuple(len(p) for p in points)
        values = np.asarray(values, dtype=float)
        if values.size != int(np.prod(shape)):
            raise ValueError(f"phase-rate table: {values.size} values for a grid of shape {shape}")
        return cls(tuple(axes), points, values.reshape(shape))
