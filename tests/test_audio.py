"""The onboard audio engine: mixer timing and gains, level toggle, gear sound, sinks, clips."""

from __future__ import annotations

import logging
import sys
import wave

import numpy as np
import pytest

from puppet.onboard.audio import (BLOCK, MIXER_RATE, SOUNDS_DIR, AudioEngine, Clip, ClipLibrary,
                                  GearSound, Mixer, NullSink, WavSink, load_wav,
                                  open_device_sink)
from puppet.onboard.audio import synth
from puppet.transport.messages import AudioMsg, CueMsg


def const_clip(value: float, n: int, name: str = "const") -> Clip:
    return Clip(name, np.full((n, 2), value, np.float32))


def render(mixer: Mixer, blocks: int) -> np.ndarray:
    return np.concatenate([mixer.render() for _ in range(blocks)])


def test_clip_scheduled_at_sample_k_starts_exactly_at_k():
    mixer = Mixer()
    k = 2 * BLOCK + 274  # inside the third block
    mixer.play(const_clip(0.5, 100), at_sample=k)
    out = render(mixer, 4)
    assert out.shape == (4 * BLOCK, 2) and out.dtype == np.float32
    assert np.all(out[:k] == 0.0)
    assert np.all(out[k:k + 100] == 0.5)
    assert np.all(out[k + 100:] == 0.0)
    assert mixer.voices == []  # finished voices are removed


def test_a_clip_crossing_a_block_boundary_is_contiguous():
    mixer = Mixer()
    ramp = np.linspace(0.0, 0.9, 700, dtype=np.float32)
    mixer.play(Clip("ramp", np.stack([ramp, -ramp], 1)), at_sample=BLOCK - 50)
    out = render(mixer, 3)
    np.testing.assert_array_equal(out[BLOCK - 50:BLOCK + 650, 0], ramp)
    np.testing.assert_array_equal(out[BLOCK - 50:BLOCK + 650, 1], -ramp)


def test_late_clip_skips_what_is_already_late_and_ends_on_time():
    mixer = Mixer()
    render(mixer, 2)  # now at sample 960
    clip = Clip("idx", (np.arange(1000, dtype=np.float32)[:, None] / 1000).repeat(2, 1))
    mixer.play(clip, at_sample=900)
    out = render(mixer, 2)
    np.testing.assert_allclose(out[0, 0], 60 / 1000)  # sample 960 plays clip sample 60
    assert out[900 + 1000 - 960 - 1, 0] == pytest.approx(0.999)
    assert np.all(out[900 + 1000 - 960:] == 0.0)


def test_gains_and_summing_and_limiting():
    mixer = Mixer()
    mixer.play(const_clip(0.4, 2000, "a"), gain=0.5)
    mixer.play(const_clip(0.3, 2000, "b"), gain=1.0)
    np.testing.assert_allclose(mixer.render(), 0.5, atol=1e-6)
    mixer.play(const_clip(0.9, 2000, "c"), gain=2.0)
    assert np.all(mixer.render() == 1.0)  # hard-limited


def test_stop_fades_out_without_a_click():
    mixer = Mixer(fade_s=0.005)
    mixer.play(const_clip(0.8, 10 * BLOCK, "long"))
    mixer.play(const_clip(0.1, 10 * BLOCK, "other"))
    mixer.render()
    assert mixer.stop("long") == 1
    out = mixer.render()[:, 0]
    fade = int(0.005 * MIXER_RATE)
    assert out[0] == pytest.approx(0.9)
    assert np.all(np.diff(out[:fade + 1]) <= 1e-7) and np.max(np.abs(np.diff(out))) < 0.01
    np.testing.assert_allclose(out[fade:], 0.1, atol=1e-6)
    assert [v.clip.name for v in mixer.voices] == ["other"]


def test_level_toggle_cycles_full_half_mute_with_smoothing():
    mixer = Mixer()
    mixer.play(const_clip(0.5, 100 * BLOCK))
    assert mixer.level.level == "full"
    np.testing.assert_allclose(mixer.render(), 0.5)
    assert mixer.level.toggle() == "half"
    first = render(mixer, 1)[:, 0]
    assert first[0] > 0.49  # no jump on the first sample
    assert np.all(np.diff(first) < 0)
    settled = render(mixer, 20)[-1, 0]  # 0.2 s = 10 time constants
    assert settled == 0.25
    mixer.level.set("toggle")
    assert mixer.level.level == "mute"
    assert np.all(render(mixer, 30)[-BLOCK:] == 0.0)
    assert mixer.level.toggle() == "full"
    assert np.all(render(mixer, 30)[-BLOCK:] == 0.5)
    with pytest.raises(ValueError, match="valid: full, half, mute"):
        mixer.level.set("loud")


def _gear_block(speed: float, blocks: int = 20) -> np.ndarray:
    gear = GearSound(MIXER_RATE, seed=1)
    gear.set_speeds(np.full(14, speed))
    return np.concatenate([gear.render(BLOCK) for _ in range(blocks)])[-8 * BLOCK:]


def test_gear_sound_gets_louder_and_higher_with_speed():
    speeds = [0.0, 0.3, 1.0, 3.0, 8.0]
    blocks = [_gear_block(s) for s in speeds]
    rms = [float(np.sqrt(np.mean(b ** 2))) for b in blocks]
    assert rms[0] == 0.0  # at rest: silent
    assert all(a < b for a, b in zip(rms, rms[1:])), rms
    peaks = []
    for b in blocks[1:]:
        spectrum = np.abs(np.fft.rfft(b * np.hanning(b.size)))
        peaks.append(np.argmax(spectrum) * MIXER_RATE / b.size)
    assert all(a < b for a, b in zip(peaks, peaks[1:])), peaks


def test_gear_sound_is_continuous_across_ticks():
    gear = GearSound(MIXER_RATE, seed=2)
    out = []
    for speed in np.linspace(0.5, 4.0, 30):
        gear.set_speeds(np.array([speed, -speed, np.nan]))  # sign and NaN do not matter
        out.append(gear.render(BLOCK))
    x = np.concatenate(out)
    assert np.all(np.isfinite(x))
    assert np.max(np.abs(np.diff(x))) < 0.1  # no jumps at block edges


def test_wav_sink_writes_a_readable_file(tmp_path):
    path = tmp_path / "show" / "audio.wav"
    engine = AudioEngine(ClipLibrary(), WavSink(path, MIXER_RATE))
    engine.play("happy", at=0.25)
    engine.set_speeds(np.full(14, 2.0))
    assert engine.run_until(1.0) == MIXER_RATE // BLOCK
    engine.close()
    with wave.open(str(path), "rb") as w:
        assert (w.getnchannels(), w.getsampwidth(), w.getframerate()) == (2, 2, MIXER_RATE)
        assert w.getnframes() == MIXER_RATE
    back = load_wav(path)
    assert back.samples.shape == (MIXER_RATE, 2)
    loud = np.abs(back.samples[:, 0]) > 0.3
    assert not loud[:int(0.25 * MIXER_RATE)].any() and loud.any()  # the clip starts at 0.25 s


def test_no_audio_device_is_a_warning_not_a_crash(caplog):
    with caplog.at_level(logging.WARNING, logger="puppet.onboard.audio.sinks"):
        sink = open_device_sink(MIXER_RATE, BLOCK, device="no-such-output-device-xyz")
    assert isinstance(sink, NullSink)
    assert "no audio output device" in caplog.text
    sink.write(np.zeros((BLOCK, 2), np.float32))
    assert sink.frames == BLOCK


def test_missing_portaudio_library_is_a_warning_not_a_crash(caplog, monkeypatch):
    monkeypatch.setitem(sys.modules, "sounddevice", None)  # import now fails like a missing lib
    with caplog.at_level(logging.WARNING, logger="puppet.onboard.audio.sinks"):
        sink = open_device_sink(MIXER_RATE, BLOCK)
    assert isinstance(sink, NullSink) and "PortAudio unavailable" in caplog.text


def test_library_loads_by_name_and_lists_valid_names():
    lib = ClipLibrary()
    assert set(synth.VOCALISATIONS) <= set(lib.names)
    clip = lib.get("chirp")
    assert clip.samples.shape[1] == 2 and clip.rate == MIXER_RATE
    assert clip.duration == pytest.approx(0.14, abs=1e-3)  # 24 kHz file resampled to 48 kHz
    with pytest.raises(KeyError, match="valid: .*beep_short.*chirp"):
        lib.get("sneeze")
    with pytest.raises(FileNotFoundError, match="synth"):
        ClipLibrary("/nonexistent/sounds")


def test_shipped_sounds_are_what_the_generator_writes(tmp_path):
    for path in synth.generate(tmp_path):
        shipped = SOUNDS_DIR / path.name
        assert shipped.read_bytes() == path.read_bytes(), path.name
        with wave.open(str(shipped), "rb") as w:
            assert (w.getnchannels(), w.getsampwidth(), w.getframerate()) == (1, 2, synth.RATE)
            assert w.getnframes() < 2 * synth.RATE  # short clips


def test_engine_handles_audio_messages_and_cues():
    sink = NullSink(MIXER_RATE)
    engine = AudioEngine(ClipLibrary(), sink, start_time=100.0)
    engine.handle(AudioMsg(action="play", clip="yes", gain=0.5))
    assert [(v.clip.name, v.gain, v.start) for v in engine.mixer.voices] == [("yes", 0.5, 0)]
    engine.handle(CueMsg(cue="audio", name="no", gain=5.0))
    assert engine.mixer.voices[-1].gain == 2.0  # clamped to the protocol range
    engine.handle(AudioMsg(action="stop"))
    assert all(v.stop_at is not None for v in engine.mixer.voices)
    engine.handle(AudioMsg(action="level", level="toggle"))
    assert engine.mixer.level.level == "half"
    engine.handle(AudioMsg(action="play", clip="does-not-exist"))
    assert engine.unknown_clips == 1
    engine.handle(CueMsg(cue="walk", vx=0.2))  # not an audio cue: ignored
    # Caller time 100.5 is mixer sample 24000; rendering to it is 50 blocks.
    voice = engine.play("chirp", at=100.5)
    assert voice.start == MIXER_RATE // 2
    assert engine.run_until(100.5) == 50 and engine.time == pytest.approx(100.5)
    assert sink.frames == MIXER_RATE // 2


def test_protocol_page_lists_the_shipped_clip_names():
    doc = open("docs/protocol.md", encoding="utf-8").read()
    section = doc[doc.index("### 4.5"):doc.index("### 4.6")]
    for name in synth.VOCALISATIONS:
        assert f"`{name}`" in section, name
