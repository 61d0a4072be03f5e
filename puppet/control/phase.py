"""Phase signals and their policy features (paper, Policy Training appendix).

Periodic (walking): phase in [0, 1) cycles at the reference's phase rate;
features are the first two harmonics. Episodic: phase rises from 0 to 1 over
the motion's duration; features are N = 50 Gaussian bases with sigma = 1/N.
"""

from __future__ import annotations

import numpy as np

HARMONICS = (1, 2)
EPISODIC_BASES = 50


def advance_periodic(phase: np.ndarray, rate: np.ndarray, dt: float) -> np.ndarray:
    return (phase + rate * dt) % 1.0


def advance_episodic(phase: np.ndarray, duration: float | np.ndarray, dt: float) -> np.ndarray:
    return np.minimum(phase + dt / duration, 1.0)


def periodic_features(phase: np.ndarray) -> np.ndarray:
    """(N,) -> (N, 4): sin and cos of k 2 pi phase for k = 1, 2."""
    angles = 2 * np.pi * np.asarray(phase)[:, None] * np.array(HARMONICS)
    return np.concatenate([np.sin(angles), np.cos(angles)], axis=1)


def episodic_features(phase: np.ndarray, n: int = EPISODIC_BASES) -> np.ndarray:
    """(N,) -> (N, n): exp(-(phase - phase_i)^2 / (2 sigma^2)), phase_i evenly in [0, 1], sigma = 1/n."""
    centres = np.linspace(0.0, 1.0, n)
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
