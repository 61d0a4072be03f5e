"""Droid vocalisations made by this code: ``python -m puppet.onboard.audio.synth shows/sounds/``.

Every sound is a short sequence of *notes*: a pitch glide (exponential
between two frequencies) with optional vibrato, a frequency-modulation
"metallic" timbre, an amplitude envelope, and silences between notes. The
output is deterministic (fixed seeds), mono, 24 kHz, 16-bit PCM; the mixer
resamples to 48 kHz on load. ``VOCALISATIONS`` is the registry of names.
"""

from __future__ import annotations

import logging
import math
import sys
import wave
from pathlib import Path
from typing import Callable

import numpy as np

log = logging.getLogger(__name__)

RATE = 24_000  # Hz of the written files
PEAK = 0.8  # normalised peak amplitude


def note(f0: float, f1: float, dur: float, *, vibrato: tuple[float, float] = (0.0, 0.0),
         fm: tuple[float, float] = (2.0, 0.8), attack: float = 0.008, release: float = 0.03,
         square: float = 0.0, gain: float = 1.0) -> np.ndarray:
    """One note gliding from ``f0`` to ``f1`` Hz over ``dur`` s.

    ``vibrato``: (rate Hz, depth as a frequency fraction). ``fm``: (modulator
    ratio, index). ``square``: 0..1 mix towards a soft square wave (buzzier).
    """
    n = max(1, int(round(dur * RATE)))
    t = np.arange(n) / RATE
    f = f0 * (f1 / f0) ** (t / dur)
    if vibrato[1]:
        f = f * (1.0 + vibrato[1] * np.sin(2 * math.pi * vibrato[0] * t))
    phase = 2 * math.pi * np.cumsum(f) / RATE
    ratio, index = fm
    x = np.sin(phase + index * np.sin(ratio * phase))
    if square:
        x = (1 - square) * x + square * np.tanh(4.0 * x)
    env = np.ones(n)
    a, r = min(n, int(attack * RATE)), min(n, int(release * RATE))
    if a:
        env[:a] = np.linspace(0.0, 1.0, a, endpoint=False)
    if r:
        env[n - r:] *= np.linspace(1.0, 0.0, r)
    return gain * x * env


def rest(dur: float) -> np.ndarray:
    return np.zeros(int(round(dur * RATE)))


def _seq(*parts: np.ndarray) -> np.ndarray:
    return np.concatenate(parts)


def chirp() -> np.ndarray:
    return note(900, 2600, 0.14, fm=(3.0, 0.5))


def happy() -> np.ndarray:
    return _seq(note(1050, 1250, 0.09), rest(0.02), note(1320, 1600, 0.09), rest(0.02),
                note(1570, 2300, 0.16, vibrato=(18, 0.04)))


def sad() -> np.ndarray:
    return _seq(note(880, 620, 0.35, vibrato=(6, 0.03), fm=(1.0, 0.4)), rest(0.04),
                note(640, 360, 0.5, vibrato=(5, 0.04), fm=(1.0, 0.4), release=0.15))


def angry() -> np.ndarray:
    rng = np.random.default_rng(3)
    buzz = note(210, 150, 0.45, vibrato=(28, 0.12), fm=(0.5, 2.5), square=0.8)
    grit = 0.15 * rng.standard_normal(buzz.shape[0]) * np.abs(buzz)
    return _seq(note(260, 230, 0.08, square=0.8, fm=(0.5, 2.0)), rest(0.03), buzz + grit)


def curious() -> np.ndarray:
    return _seq(note(700, 650, 0.15, fm=(2.0, 0.6)), rest(0.03),
                note(600, 1800, 0.28, vibrato=(9, 0.02), release=0.06))


def yes() -> np.ndarray:
    return _seq(note(900, 1100, 0.08), rest(0.05), note(1200, 1700, 0.12))


def no() -> np.ndarray:
    return _seq(note(1100, 900, 0.1, fm=(1.5, 1.2)), rest(0.06),
                note(800, 480, 0.16, fm=(1.5, 1.2)))


def alert() -> np.ndarray:
    parts = []
    for _ in range(3):
        parts += [note(1500, 1500, 0.07, fm=(1.0, 0.2)), note(1000, 1000, 0.07, fm=(1.0, 0.2))]
    return _seq(*parts)


def beep_short() -> np.ndarray:
    return note(1000, 1000, 0.08, fm=(1.0, 0.0), attack=0.004, release=0.015)


def anxious() -> np.ndarray:
    return _seq(*(np.concatenate([note(f, f * 1.08, 0.07, vibrato=(30, 0.05)), rest(0.025)])
                  for f in (1300, 1150, 1380, 1220, 1450)))


def scan() -> np.ndarray:
    return _seq(note(500, 1400, 0.45, vibrato=(12, 0.05), fm=(2.0, 0.4)),
                note(1400, 600, 0.45, vibrato=(12, 0.05), fm=(2.0, 0.4)), rest(0.05),
                beep_short())


VOCALISATIONS: dict[str, Callable[[], np.ndarray]] = {
    f.__name__: f for f in (chirp, happy, sad, angry, curious, yes, no, alert, beep_short,
                            anxious, scan)
}


def render(name: str) -> np.ndarray:
    """The named vocalisation as float mono samples at ``RATE``, peak-normalised."""
    try:
        x = VOCALISATIONS[name]()
    except KeyError:
        valid = ", ".join(VOCALISATIONS)
        raise KeyError(f"unknown vocalisation {name!r}; valid: {valid}") from None
    return PEAK * x / max(1e-9, float(np.max(np.abs(x))))


def write_wav(path: Path, x: np.ndarray, rate: int = RATE) -> None:
    """Mono 16-bit PCM."""
    pcm = np.round(np.clip(x, -1.0, 1.0) * 32767.0).astype("<i2")
    with wave.open(str(path), "wb") as w:
        w.setnchannels(1)
        w.setsampwidth(2)
        w.setframerate(rate)
        w.writeframes(pcm.tobytes())


def generate(folder: str | Path) -> list[Path]:
    """Write every vocalisation to ``folder/<name>.wav``; returns the paths."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    paths = []
    for name in VOCALISATIONS:
        path = folder / f"{name}.wav"
        write_wav(path, render(name))
        paths.append(path)
        log.info("wrote %s", path)
    return paths


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if len(argv) != 1:
        print("usage: python -m puppet.onboard.audio.synth OUT_FOLDER", file=sys.stderr)
        return 2
    for p in generate(argv[0]):
        print(p)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
