"""Audio sinks: where rendered blocks go. A sound card, a WAV file, or nowhere.

``open_device_sink`` returns a ``DeviceSink`` when PortAudio and an output
device exist; a missing library or device is a logged warning and the
result is a ``NullSink`` (the robot runs on without sound).
"""

from __future__ import annotations

import logging
import wave
from abc import ABC, abstractmethod
from pathlib import Path

import numpy as np

log = logging.getLogger(__name__)


class AudioSink(ABC):
    """Consumes stereo float32 blocks of shape (n, 2) in -1..1 at ``rate`` Hz."""

    rate: int

    @abstractmethod
    def write(self, block: np.ndarray) -> None:
        """Play or store one block (may block until the device has room)."""

    def close(self) -> None:
        """Flush and release the sink."""

    def __enter__(self) -> "AudioSink":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


class NullSink(AudioSink):
    """Discards audio; counts the frames it was given."""

    def __init__(self, rate: int) -> None:
        self.rate = rate
        self.frames = 0

    def write(self, block: np.ndarray) -> None:
        self.frames += block.shape[0]


class WavSink(AudioSink):
    """Writes 16-bit PCM stereo WAV at ``rate`` Hz to ``path`` (headless runs)."""

    def __init__(self, path: str | Path, rate: int) -> None:
        self.path, self.rate = Path(path), rate
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._w = wave.open(str(self.path), "wb")
        self._w.setnchannels(2)
        self._w.setsampwidth(2)
        self._w.setframerate(rate)
        self.frames = 0

    def write(self, block: np.ndarray) -> None:
        pcm = np.round(np.clip(block, -1.0, 1.0) * 32767.0).astype("<i2")
        self._w.writeframes(pcm.tobytes())
        self.frames += block.shape[0]

    def close(self) -> None:
        if self._w is not None:
            self._w.close()
            self._w = None


class DeviceSink(AudioSink):
    """Plays through a sounddevice output stream (blocking writes pace the caller)."""

    def __init__(self, stream, rate: int) -> None:
        self._stream, self.rate = stream, rate
        self.underflows = 0

    def write(self, block: np.ndarray) -> None:
        if self._stream.write(np.ascontiguousarray(block, dtype=np.float32)):
            self.underflows += 1

    def close(self) -> None:
        self._stream.stop()
        self._stream.close()


def open_device_sink(rate: int, block: int, device: int | str | None = None) -> AudioSink:
    """A ``DeviceSink`` on the default (or named) output, or a ``NullSink`` with a warning."""
    try:
        import sounddevice as sd
    except (ImportError, OSError) as e:  # OSError: the PortAudio library is missing
        log.warning("no audio output: sounddevice/PortAudio unavailable (%s); sound is muted", e)
        return NullSink(rate)
    try:
        sd.check_output_settings(device=device, channels=2, dtype="float32", samplerate=rate)
        stream = sd.OutputStream(samplerate=rate, blocksize=block, channels=2, dtype="float32",
                                 device=device)
        stream.start()
    except Exception as e:  # PortAudioError or ValueError (no such device); both mean "no sound"
        log.warning("no audio output device (%s); sound is muted", e)
        return NullSink(rate)
    log.info("audio output on %s at %d Hz", device if device is not None else "default", rate)
    return DeviceSink(stream, rate)
