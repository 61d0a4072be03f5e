"""The onboard audio engine: clips by name, a block mixer, gear sounds, level toggle, sinks.

    library = ClipLibrary()                       # shows/sounds/*.wav
    engine = AudioEngine(library, open_device_sink(48_000, 480))   # or WavSink / NullSink
    engine.play("happy", at=t_motion_start)       # sample-accurate on the engine's clock
    engine.set_speeds(qdot); engine.run_until(now)  # once per control tick
"""

from puppet.onboard.audio.clips import MIXER_RATE, SOUNDS_DIR, Clip, ClipLibrary, load_wav
from puppet.onboard.audio.engine import AudioEngine
from puppet.onboard.audio.gear import GearSound
from puppet.onboard.audio.level import LEVELS, AudioLevel
from puppet.onboard.audio.mixer import BLOCK, Mixer, Voice
from puppet.onboard.audio.sinks import AudioSink, DeviceSink, NullSink, WavSink, open_device_sink

__all__ = [
    "MIXER_RATE", "SOUNDS_DIR", "BLOCK", "Clip", "ClipLibrary", "load_wav", "AudioEngine",
    "GearSound", "AudioLevel", "LEVELS", "Mixer", "Voice", "AudioSink", "DeviceSink",
    "NullSink", "WavSink", "open_device_sink",
]
