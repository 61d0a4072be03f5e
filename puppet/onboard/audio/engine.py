"""The onboard audio engine: clip library + mixer + sink, driven by messages and the control tick.

Time: the engine maps the caller's clock onto the mixer's sample clock, with
``start_time`` (caller seconds) at sample 0. ``play(name, at=t)`` starts a
clip exactly at caller time ``t`` (to the sample), which is how a clip is
synchronised with an animation or episodic motion that starts at ``t``.
``run_until(t)`` renders every block up to caller time ``t`` into the sink;
call it once per control tick (with a real-time clock and a device sink the
blocking writes pace it; headless it runs as fast as the caller).
"""

from __future__ import annotations

import logging

import numpy as np

from puppet.onboard.audio.clips import ClipLibrary
from puppet.onboard.audio.mixer import Mixer, Voice
from puppet.onboard.audio.sinks import AudioSink
from puppet.transport.messages import AudioMsg, CueMsg

log = logging.getLogger(__name__)


class AudioEngine:
    """Plays clips by name, follows actuator speeds with gear sounds, toggles the level."""

    def __init__(self, library: ClipLibrary, sink: AudioSink, mixer: Mixer | None = None, *,
                 start_time: float = 0.0) -> None:
        self.library, self.sink = library, sink
        self.mixer = mixer if mixer is not None else Mixer(rate=library.rate)
        if self.mixer.rate != sink.rate or self.mixer.rate != library.rate:
            raise ValueError(f"rates differ: library {library.rate}, mixer {self.mixer.rate}, "
                             f"sink {sink.rate} Hz")
        self.start_time = start_time
        self.unknown_clips = 0  # play requests for names the library lacks

    def sample_at(self, t: float) -> int:
        """The mixer sample of caller time ``t`` (seconds)."""
        return int(round((t - self.start_time) * self.mixer.rate))

    @property
    def time(self) -> float:
        """Caller time up to which audio has been rendered."""
        return self.start_time + self.mixer.time

    def play(self, name: str, gain: float = 1.0, at: float | None = None) -> Voice | None:
        """Start clip ``name`` now or at caller time ``at``; an unknown name is logged, not raised.

        ``gain`` is clamped to 0..2 (the protocol's range).
        """
        try:
            clip = self.library.get(name)
        except KeyError as e:
            self.unknown_clips += 1
            log.warning("%s", e.args[0])
            return None
        gain = float(np.clip(gain, 0.0, 2.0)) if np.isfinite(gain) else 1.0
        return self.mixer.play(clip, gain, None if at is None else self.sample_at(at))

    def stop(self, name: str | None = None) -> int:
        return self.mixer.stop(name)

    def set_level(self, level: str) -> None:
        """``full``, ``half``, ``mute`` or ``toggle`` (R3)."""
        self.mixer.level.set(level)

    def set_speeds(self, qdot: np.ndarray) -> None:
        """Joint velocities (rad/s), once per control tick, for the gear sound."""
        self.mixer.gear.set_speeds(qdot)

    def handle(self, msg: AudioMsg | CueMsg) -> None:
        """Act on an ``audio`` message or an ``audio`` cue (other cues are ignored)."""
        if isinstance(msg, CueMsg):
            if msg.cue == "audio" and msg.name is not None:
                self.play(msg.name, msg.gain)
            return
        if msg.action == "play" and msg.clip is not None:
            self.play(msg.clip, msg.gain)
        elif msg.action == "stop":
            self.stop(msg.clip)
        elif msg.action == "level" and msg.level is not None:
            self.set_level(msg.level)

    def run_until(self, t: float) -> int:
        """Render and write blocks until the audio reaches caller time ``t``; returns blocks."""
        target, n = self.sample_at(t), 0
        while self.mixer.sample < target:
            self.sink.write(self.mixer.render())
            n += 1
        return n

    def close(self) -> None:
        self.sink.close()
