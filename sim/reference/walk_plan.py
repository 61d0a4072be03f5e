"""Task-space plan of the walk: gait timing, footsteps and the centre-of-mass plan.

Everything is in path coordinates (the path frame at the origin) for a
constant velocity command v = (vx, vy, yaw_rate), so the plan is periodic in
the phase. Under a constant command the path frame moves along an arc,
``se2_exp(v, t)``. A stance foot is planted in the world where the path frame
was at its mid-stance (at the nominal stance offset), so in path coordinates
it moves as the inverse of the path motion; the walk's average velocity is
the command's by construction. A swing foot moves from its lift-off pose to
its touch-down pose with a minimum-jerk profile and a lift bump.

Timing (fractions of the cycle, d = double support): the left foot swings in
[0, 0.5 - d), both feet stand in [0.5 - d, 0.5), the right foot swings in
[0.5, 1 - d), both stand in [1 - d, 1).

CoM plan: the zero-moment point runs over the stance foot and shifts linearly
between the feet in double support; the CoM is the periodic solution of the
linear inverted pendulum c'' = (g / z_c) (c - p), which is what LIPM preview
control converges to for a periodic footstep pattern. It is solved exactly
per Fourier harmonic, c_k = p_k / (1 + (2 pi k f)^2 z_c / g). The path frame's
rotation (turning) is neglected in the pendulum dynamics.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from sim.reference.gait import GaitParams
from puppet.control.rotations import se2_compose, se2_exp, se2_inverse

GRAVITY = 9.81  # m/s^2
LEFT_STEP_PHASE = 0.0  # the left foot lifts off here
RIGHT_STEP_PHASE = 0.5  # the right foot lifts off here
_LIFT = np.array([LEFT_STEP_PHASE, RIGHT_STEP_PHASE])


@dataclass
class Feet:
    """Foot targets at N phases: ankle (N, 2, 3) path coords, yaw (N, 2), contact (N, 2) bool,
    stance_age (N, 2) cycle fraction since touch-down (meaningful in stance)."""

    ankle: np.ndarray
    yaw: np.ndarray
    contact: np.ndarray
    stance_age: np.ndarray


def swing_fraction(p: GaitParams) -> np.ndarray:
    return 0.5 - p.double_support


def double_support(phase: np.ndarray, p: GaitParams) -> np.ndarray:
    """(N,) True where both feet are on the ground."""
    phase = np.mod(phase, 1.0)
    d = p.double_support
    return ((phase >= 0.5 - d) & (phase < 0.5)) | (phase >= 1.0 - d)


def min_jerk(u: np.ndarray) -> np.ndarray:
    return u ** 3 * (10 - 15 * u + 6 * u ** 2)


def _bump(u: np.ndarray) -> np.ndarray:
    """0 -> 1 -> 0 over u in [0, 1], with zero slope and curvature at both ends."""
    return 64 * u ** 3 * (1 - u) ** 3


def feet(phase: np.ndarray, v: np.ndarray, p: GaitParams, width: np.ndarray,
         ankle_height: float) -> Feet:
    """Foot targets at ``phase`` (N,) for commands v (N, 3) with ankle spacing ``width`` (N,)."""
    T = 1.0 / p.step_frequency
    swing = swing_fraction(p)
    stance = 1.0 - swing  # cycle fraction
    n = phase.shape[0]
    ankle = np.zeros((n, 2, 3))
    yaw = np.zeros((n, 2))
    contact = np.zeros((n, 2), bool)
    age = np.zeros((n, 2))
    for side in (0, 1):
        nominal = np.stack([np.zeros(n), (0.5 - side) * width, np.zeros(n)], axis=-1)
        u = np.mod(phase - _LIFT[side], 1.0)  # cycle fraction since this foot's lift-off
        in_stance = u >= swing
        # Planted pose in path coordinates, tau seconds after its mid-stance.
        def planted(tau: np.ndarray) -> np.ndarray:
            return se2_compose(se2_inverse(se2_exp(v, tau)), nominal)
        tau_now = (u - swing - 0.5 * stance) * T
        lift = planted((u + 0.5 * stance) * T)  # the previous stance, now behind us
        land = planted((u - swing - 0.5 * stance) * T)  # the coming stance
        s = np.clip(u / swing, 0.0, 1.0)
        m = min_jerk(s)[:, None]
        swing_pose = (1 - m) * lift + m * land
        pose = np.where(in_stance[:, None], planted(tau_now), swing_pose)
        ankle[:, side, :2] = pose[:, :2]
        ankle[:, side, 2] = ankle_height + np.where(in_stance, 0.0, p.step_height * _bump(s))
        yaw[:, side] = pose[:, 2]
        contact[:, side] = in_stance
        age[:, side] = np.where(in_stance, u - swing, 0.0)
    return Feet(ankle, yaw, contact, age)


def zmp(f: Feet, p: GaitParams, sole_centre: float) -> np.ndarray:
    """(N, 2) zero-moment point reference: the stance foot's sole centre, shifting linearly from
    the old to the new stance foot through double support."""
    centre = f.ankle[:, :, :2] + sole_centre * np.stack([np.cos(f.yaw), np.sin(f.yaw)], axis=-1)
    d = np.maximum(p.double_support, 1e-6)
    both = f.contact.all(axis=1)
    left_newer = f.stance_age[:, 0] < f.stance_age[:, 1]
    w_left = np.where(both, np.where(left_newer, f.stance_age[:, 0] / d,
                                     1.0 - f.stance_age[:, 1] / d), f.contact[:, 0])
    w_left = np.clip(w_left, 0.0, 1.0)[:, None]
    return w_left * centre[:, 0] + (1 - w_left) * centre[:, 1]


class ComPlan:
    """Periodic LIPM CoM trajectories for N commands, as Fourier series over the phase."""

    def __init__(self, v: np.ndarray, p: GaitParams, width: np.ndarray, com_height: np.ndarray,
                 ankle_height: float, sole_centre: float, samples: int = 128):
        n = v.shape[0]
        grid = np.arange(samples) / samples
        rep = lambda a: np.repeat(a, samples, axis=0)  # noqa: E731
        pr = GaitParams(*(rep(getattr(p, k)) for k in p.__dataclass_fields__))
        f = feet(np.tile(grid, n), rep(v), pr, rep(width), ankle_height)
        z = zmp(f, pr, sole_centre).reshape(n, samples, 2)
        coeff = np.fft.rfft(z, axis=1) / samples  # (N, K/2 + 1, 2)
        k = np.arange(coeff.shape[1])
        omega = 2 * np.pi * k[None, :] * p.step_frequency[:, None]
        gain = 1.0 / (1.0 + omega ** 2 * com_height[:, None] / GRAVITY)
        coeff = coeff * gain[..., None]
        coeff[:, 1:, 1] *= p.torso_sway[:, None]  # the artist's sway gain (lateral only)
        coeff[:, -1] = 0.0  # drop the Nyquist term so the series is real everywhere
        self.coeff = coeff
        self.k = k

    def at(self, phase: np.ndarray, rows: np.ndarray | None = None) -> np.ndarray:
        """(M, 2) CoM xy at ``phase`` (M,) for plan rows ``rows`` (M,) (default: one each)."""
        c = self.coeff if rows is None else self.coeff[rows]
        e = np.exp(2j * np.pi * phase[:, None] * self.k[None, :])  # (M, K)
        series = c[:, 0].real + 2 * np.einsum("mk,mkd->md", e[:, 1:], c[:, 1:]).real
        return series
