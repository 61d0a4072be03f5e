"""The mixer: renders blocks of stereo float32 samples from the active voices.

It keeps its own sample clock (``sample``: index of the next sample to
render). A clip scheduled at sample k starts exactly at output sample k,
whichever block that falls in, so clips stay in sync with the animations
that scheduled them. A clip scheduled in the past starts at once, skipping
the part that is already late, so it still ends on time. ``stop`` fades a
voice out over ``fade_s`` instead of cutting it (no click).

Signal chain per block: sum of clip voices (each x its gain) + gear sound,
then x the smoothed master level, then hard-limited to -1..1.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from puppet.onboard.audio.clips import MIXER_RATE, Clip
from puppet.onboard.audio.gear import GearSound
from puppet.onboard.audio.level import AudioLevel

BLOCK = 480  # samples, 10 ms at 48 kHz
CHANNELS = 2


@dataclass
class Voice:
    """One scheduled clip: starts at absolute sample ``start``."""

    clip: Clip
    start: int
    gain: float
    stop_at: int | None = None  # absolute sample where the fade-out begins

    @property
    def end(self) -> int:
        return self.start + self.clip.samples.shape[0]


class Mixer:
    """Stereo mixer at ``rate`` Hz rendering ``block`` samples per ``render()``."""

    def __init__(self, rate: int = MIXER_RATE, block: int = BLOCK, *, fade_s: float = 0.005,
                 gear: GearSound | None = None, level: AudioLevel | None = None) -> None:
        if block <= 0:
            raise ValueError(f"block must be > 0 samples, got {block}")
        self.rate, self.block = rate, block
        self.sample = 0
        self.voices: list[Voice] = []
        self.gear = gear if gear is not None else GearSound(rate)
        self.level = level if level is not None else AudioLevel(rate)
        self._fade = max(1, int(round(fade_s * rate)))

    @property
    def time(self) -> float:
        """Seconds of audio rendered so far (the mixer clock)."""
        return self.sample / self.rate

    def play(self, clip: Clip, gain: float = 1.0, at_sample: int | None = None) -> Voice:
        """Schedule ``clip`` to start at ``at_sample`` (default: the next rendered sample)."""
        if clip.rate != self.rate:
            raise ValueError(f"clip {clip.name!r} is at {clip.rate} Hz, the mixer at {self.rate}")
        voice = Voice(clip, self.sample if at_sample is None else int(at_sample), float(gain))
        self.voices.append(voice)
        return voice

    def stop(self, name: str | None = None) -> int:
        """Fade out the voices playing clip ``name`` (all when None); returns how many."""
        n = 0
        for v in self.voices:
            if (name is None or v.clip.name == name) and v.stop_at is None:
                v.stop_at = max(self.sample, v.start)
                n += 1
        return n

    def render(self) -> np.ndarray:
        """The next block: float32 (block, 2) in -1..1. Advances the sample clock."""
        s0, n = self.sample, self.block
        out = np.zeros((n, CHANNELS), np.float32)
        for v in self.voices:
            lo, hi = max(s0, v.start), min(s0 + n, v.end)
            if v.stop_at is not None:
                hi = min(hi, v.stop_at + self._fade)
            if hi <= lo:
                continue
            seg = v.clip.samples[lo - v.start:hi - v.start] * v.gain
            if v.stop_at is not None:
                env = 1.0 - (np.arange(lo, hi) - v.stop_at) / self._fade
                seg = seg * np.clip(env, 0.0, 1.0)[:, None]
            out[lo - s0:hi - s0] += seg
        self.voices = [v for v in self.voices if v.end > s0 + n
                       and (v.stop_at is None or v.stop_at + self._fade > s0 + n)]
        out += self.gear.render(n)[:, None]
        out *= self.level.render(n)[:, None]
        np.clip(out, -1.0, 1.0, out=out)
        self.sample += n
        return out
