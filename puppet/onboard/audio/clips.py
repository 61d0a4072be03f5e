"""Sound clips: loading WAV files, resampling to the mixer rate, a library by name.

A ``Clip`` holds float32 samples of shape (n, 2) in -1..1 at the mixer rate
(48 kHz by default). Files may be mono or stereo, 8/16/24/32-bit PCM, at any
rate: they are converted on load. Clips are looked up by file stem
(``shows/sounds/happy.wav`` is ``"happy"``); an unknown name raises a
KeyError that lists the valid names.
"""

from __future__ import annotations

import logging
import wave
from dataclasses import dataclass
from pathlib import Path

import numpy as np

log = logging.getLogger(__name__)

MIXER_RATE = 48_000
SOUNDS_DIR = Path(__file__).resolve().parents[3] / "shows" / "sounds"


@dataclass(frozen=True)
class Clip:
    """``samples``: float32 (n, 2) at ``rate`` Hz."""

    name: str
    samples: np.ndarray
    rate: int = MIXER_RATE

    @property
    def duration(self) -> float:
        """Seconds."""
        return self.samples.shape[0] / self.rate


def resample(x: np.ndarray, src_rate: int, dst_rate: int) -> np.ndarray:
    """Linear-interpolation resampling along axis 0 of a (n, channels) array."""
    if src_rate == dst_rate or x.shape[0] == 0:
        return x.astype(np.float32)
    n_out = int(round(x.shape[0] * dst_rate / src_rate))
    t_out = np.arange(n_out) * (src_rate / dst_rate)
    t_in = np.arange(x.shape[0])
    return np.stack([np.interp(t_out, t_in, x[:, c]) for c in range(x.shape[1])],
                    axis=1).astype(np.float32)


def _pcm_to_float(raw: bytes, width: int) -> np.ndarray:
    if width == 1:
        return (np.frombuffer(raw, np.uint8).astype(np.float32) - 128.0) / 128.0
    if width == 2:
        return np.frombuffer(raw, "<i2").astype(np.float32) / 32768.0
    if width == 3:
        b = np.frombuffer(raw, np.uint8).reshape(-1, 3).astype(np.int32)
        v = b[:, 0] | (b[:, 1] << 8) | (b[:, 2] << 16)
        v = np.where(v >= 1 << 23, v - (1 << 24), v)
        return v.astype(np.float32) / float(1 << 23)
    if width == 4:
        return np.frombuffer(raw, "<i4").astype(np.float32) / float(1 << 31)
    raise ValueError(f"unsupported sample width {width} bytes")


def load_wav(path: str | Path, rate: int = MIXER_RATE) -> Clip:
    """Read a PCM WAV file as a stereo clip at ``rate``. Errors name the file."""
    path = Path(path)
    try:
        with wave.open(str(path), "rb") as w:
            channels, width, src_rate = w.getnchannels(), w.getsampwidth(), w.getframerate()
            raw = w.readframes(w.getnframes())
        x = _pcm_to_float(raw, width).reshape(-1, channels)
    except (OSError, EOFError, wave.Error, ValueError) as e:
        raise ValueError(f"{path}: not a readable PCM WAV file ({e})") from None
    if channels == 1:
        x = np.repeat(x, 2, axis=1)
    elif channels != 2:
        x = x[:, :2]
        log.warning("%s: %d channels, keeping the first two", path, channels)
    return Clip(path.stem, resample(x, src_rate, rate), rate)


class ClipLibrary:
    """The clips of one folder, loaded lazily by name and cached."""

    def __init__(self, folder: str | Path = SOUNDS_DIR, rate: int = MIXER_RATE) -> None:
        self.folder, self.rate = Path(folder), rate
        if not self.folder.is_dir():
            raise FileNotFoundError(
                f"{self.folder}: sound folder missing; generate it with "
                f"`python -m puppet.onboard.audio.synth {self.folder}`")
        self._cache: dict[str, Clip] = {}

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(sorted(p.stem for p in self.folder.glob("*.wav")))

    def __contains__(self, name: str) -> bool:
        return (self.folder / f"{name}.wav").is_file()

    def get(self, name: str) -> Clip:
        if name not in self._cache:
            if name not in self:
                raise KeyError(f"unknown sound clip {name!r} in {self.folder}; "
                               f"valid: {', '.join(self.names) or '(none)'}")
            self._cache[name] = load_wav(self.folder / f"{name}.wav", self.rate)
        return self._cache[name]
