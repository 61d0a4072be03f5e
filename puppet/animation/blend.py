"""Blend weights of the layers and the blending of a clip into the engine state.

Triggered clips blend the show functions with beta and the configuration with
alpha (paper, Runtime section): each ramps linearly 0 -> 1 over T at the start
of the clip and 1 -> 0 over T before its end, with T_beta = 0.1 s and
T_alpha = 0.35 s. A cancelled (released) playback ramps from its current
weight to 0 at the same slope. Positions and joint angles blend linearly, the
torso orientation by slerp. A clip's missing tracks leave the layer below
untouched.

State vector layout: see puppet/animation/clip.py (SHOW_CHANNELS, POS, QUAT, NECK).
"""

from __future__ import annotations

from dataclasses import dataclass

from puppet.animation import quat as Q
from puppet.animation.clip import QUAT, Clip

T_BETA = 0.1  # s, show-function blend time
T_ALPHA = 0.35  # s, configuration blend time


def ramp(tau: float, duration: float, T: float, sustain: bool = False) -> float:
    """Weight at playback time ``tau`` (s) of a clip of ``duration`` with ramp time ``T``."""
    if tau <= 0.0:
        return 0.0
    w = tau / T
    if not sustain:
        out = (duration - tau) / T
        w = out if out < w else w  # min(w, out); conditionals beat the builtins per tick
    return 0.0 if w <= 0.0 else 1.0 if w >= 1.0 else w


class Fader:
    """A weight that moves linearly towards 0 or 1 at 1/T per second; time is passed in."""

    def __init__(self, T: float, on: bool, t: float = 0.0) -> None:
        self.T = T
        self._t0, self._v0, self._target = t, 1.0 if on else 0.0, 1.0 if on else 0.0

    def set(self, on: bool, t: float) -> None:
        target = 1.0 if on else 0.0
        if target != self._target:
            self._v0, self._t0, self._target = self.value(t), t, target

    @property
    def on(self) -> bool:
        return self._target == 1.0

    def value(self, t: float) -> float:
        step = (t - self._t0) / self.T
        # min(1.0, v) and max(0.0, v) as conditionals: the builtins cost more than the rest.
        if self._target == 1.0:
            v = self._v0 + step
            return v if v < 1.0 else 1.0
        v = self._v0 - step
        return v if v > 0.0 else 0.0


@dataclass
class Playback:
    """One playing clip: started at ``start``; ``released`` is the time it was cancelled, if it was."""

    clip: Clip
    start: float
    released: float | None = None
    alpha_at_release: float = 0.0
    beta_at_release: float = 0.0
    last_tau: float = float("-inf")  # playback time of the previous tick (audio markers)

    def _weight(self, tau: float, T: float, at_release: float) -> float:
        w = ramp(tau, self.clip.duration, T, self.clip.sustain)
        if self.released is not None:  # w = min(w, max(0.0, fade)), as conditionals
            fade = at_release - (self.start + tau - self.released) / T
            fade = fade if fade > 0.0 else 0.0
            w = fade if fade < w else w
        return w

    def weights(self, t: float) -> tuple[float, float]:
        """(alpha, beta) at time ``t``."""
        tau = t - self.start
        return (self._weight(tau, T_ALPHA, self.alpha_at_release),
                self._weight(tau, T_BETA, self.beta_at_release))

    def release(self, t: float) -> None:
        """Start the blend-out from the current weights (idempotent)."""
        if self.released is None:
            self.alpha_at_release, self.beta_at_release = self.weights(t)
            self.released = t

    def finished(self, t: float) -> bool:
        tau = t - self.start
        if self.released is not None:
            return t - self.released >= max(self.alpha_at_release * T_ALPHA,
                                            self.beta_at_release * T_BETA)
        return not self.clip.sustain and not self.clip.loop and tau >= self.clip.duration - 1e-9


def blend_clip(state: list[float], clip: Clip, tau: float, alpha: float, beta: float) -> None:
    """Blend ``clip`` at playback time ``tau`` into ``state`` in place (nu with beta, c with alpha)."""
    if alpha <= 0.0 and beta <= 0.0:
        return
    lt = clip.local_time(tau)
    for track in clip.tracks:
        target = track.target
        kind = target.kind
        if kind == "orientation":
            if alpha > 0.0:
                value = track.evaluate(lt)
                cur = (state[QUAT], state[QUAT + 1], state[QUAT + 2], state[QUAT + 3])
                state[QUAT:QUAT + 4] = Q.slerp(cur, value, alpha)  # type: ignore[arg-type]
            continue
        w = beta if kind == "show" else alpha
        if w <= 0.0:  # weight 0: this layer leaves the track's channels as they are
            continue
        for ch, v in zip(target.channels, track.evaluate(lt)):
            state[ch] += w * (v - state[ch])
