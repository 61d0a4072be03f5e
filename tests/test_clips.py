"""Clip format: interpolation, looping, validation errors, and the character's library."""

import math
from pathlib import Path

import pytest
import yaml

from puppet.animation import quat as Q
from puppet.animation.clip import ClipError, load_clip, parse_clip
from puppet.animation.library import CLIPS_DIR, ClipLibrary
from puppet.control.modes import EPISODIC_MOTIONS
from puppet.control import rotations


def _clip(tracks, duration=2.0, **kw):
    return parse_clip({"format": "puppet-clip/1", "name": "t", "duration": duration,
                       "tracks": tracks, **kw})


def _value(clip, name, tau):
    track = next(tr for tr in clip.tracks if tr.name == name)
    return track.evaluate(clip.local_time(tau))


def test_step_linear_and_cubic():
    keys = [[0.0, 0.0], [1.0, 0.5], [2.0, 0.1]]
    c = _clip({"left_antenna": {"interp": "step", "keys": keys},
               "right_antenna": {"interp": "linear", "keys": keys},
               "neck_pitch": {"interp": "cubic", "keys": keys}})
    assert _value(c, "left_antenna", 0.99) == (0.0,) and _value(c, "left_antenna", 1.0) == (0.5,)
    assert _value(c, "right_antenna", 0.5) == pytest.approx((0.25,))
    assert _value(c, "right_antenna", 1.5) == pytest.approx((0.3,))
    # Cubic passes through the keys, is smooth, and does not overshoot at the turning key.
    assert _value(c, "neck_pitch", 1.0) == pytest.approx((0.5,))
    assert _value(c, "neck_pitch", 0.5) == pytest.approx((0.25,))  # zero end tangents: symmetric
    assert max(_value(c, "neck_pitch", x / 100)[0] for x in range(201)) == pytest.approx(0.5)
    assert _value(c, "neck_pitch", 5.0) == pytest.approx((0.1,))  # clamps after the end


def test_slerp_orientation_matches_the_axis_angle_midpoint():
    c = _clip({"torso_orientation": {"interp": "slerp",
                                     "keys": [[0.0, [0, 0, 0]], [1.0, [0, 0.3, 0.4]]]}})
    mid = _value(c, "torso_orientation", 0.5)
    end = Q.from_zyx(0, 0.3, 0.4)
    assert Q.angle_between(Q.IDENTITY, mid) == pytest.approx(0.5 * Q.angle_between(Q.IDENTITY, end))
    assert Q.angle_between(mid, end) == pytest.approx(0.5 * Q.angle_between(Q.IDENTITY, end))
    # Scalar helpers agree with the batched ones in puppet/control/rotations.py.
    assert end == pytest.approx(tuple(rotations.quat_from_euler_zyx(0, 0.3, 0.4)))
    assert Q.to_zyx(end) == pytest.approx((0, 0.3, 0.4))


def test_loop_wraps_seamlessly():
    c = _clip({"left_antenna": {"interp": "linear", "keys": [[0.5, 0.0], [1.5, 1.0]]},
               "neck_yaw": {"interp": "cubic", "keys": [[0.0, 0.0], [1.0, 0.4]]}}, loop=True)
    # Linear wrap from the last key (1.5 s, 1.0) to the first (0.5 s + 2 s, 0.0): midpoint at 2.0.
    assert _value(c, "left_antenna", 0.0)[0] == pytest.approx(0.5)
    assert _value(c, "left_antenna", 1.999)[0] == pytest.approx(_value(c, "left_antenna", 2.0)[0], abs=1e-2)
    # Continuous across the wrap and periodic.
    for tau in (1.999, 3.999):
        assert _value(c, "neck_yaw", tau)[0] == pytest.approx(_value(c, "neck_yaw", tau + 0.002)[0], abs=1e-3)
    assert _value(c, "neck_yaw", 0.7) == pytest.approx(_value(c, "neck_yaw", 4.7))


def test_loop_markers_repeat_each_cycle():
    c = _clip({"lamp": {"keys": [[0.0, 0.0]]}}, loop=True, audio=[{"t": 0.5, "sound": "tick"}])
    hits = [m.sound for m in c.markers_between(0.0, 4.6)]
    assert hits == ["tick", "tick", "tick"]
    assert c.markers_between(0.5, 2.4) == []  # (tau0, tau1]: 0.5 already played


def _bad(tracks=None, **kw):
    base = {"format": "puppet-clip/1", "name": "bad", "duration": 1.0,
            "tracks": tracks if tracks is not None else {"lamp": {"keys": [[0, 0.5]]}}}
    base.update(kw)
    return base


@pytest.mark.parametrize("data, where, reason", [
    (_bad(format="puppet-clip/0"), "format", "expected 'puppet-clip/1'"),
    (_bad(duration=0), "duration", "positive"),
    (_bad({"tail": {"keys": [[0, 1]]}}), "tracks.tail", "unknown track"),
    (_bad({"lamp": {"interp": "bezier", "keys": [[0, 1]]}}), "tracks.lamp.interp", "unknown interpolation"),
    (_bad({"torso_orientation": {"interp": "linear", "keys": [[0, [0, 0, 0]]]}}),
     "tracks.torso_orientation.interp", "slerp"),
    (_bad({"lamp": {"interp": "slerp", "keys": [[0, 1]]}}), "tracks.lamp.interp", "torso_orientation only"),
    (_bad({"lamp": {"keys": [[0.5, 0.1], [0.2, 0.3]]}}), r"tracks.lamp.keys\[1\]", "does not increase"),
    (_bad({"lamp": {"keys": [[2.0, 0.1]]}}), r"tracks.lamp.keys\[0\]", "outside"),
    (_bad({"lamp": {"keys": [[0.0, 1.5]]}}), r"tracks.lamp.keys\[0\]", "outside"),
    (_bad({"neck_yaw": {"keys": [[0.0, 2.0]]}}), r"tracks.neck_yaw.keys\[0\]", "joint range"),
    (_bad({"eyes_rgb": {"keys": [[0.0, [1, 0]]]}}), r"tracks.eyes_rgb.keys\[0\]", "3 numbers"),
    (_bad({"eyes_rgb": {"keys": [[0, [1, 0, 0]]]}, "left_eye_r": {"keys": [[0, 1]]}}),
     "tracks.left_eye_r", "already does"),
    (_bad(loop=True, sustain=True), "sustain", "both"),
    (_bad(audio=[{"t": 3.0, "sound": "x"}]), r"audio\[0\].t", "time in"),
    (_bad(loop=True, tracks={"lamp": {"keys": [[1.0, 0.1]]}}), r"tracks.lamp.keys\[0\]", "duration"),
])
def test_invalid_clip_names_file_track_and_reason(tmp_path, data, where, reason):
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump(data))
    with pytest.raises(ClipError, match=rf"bad\.yaml: {where}: .*{reason}"):
        load_clip(path)


def test_clip_name_must_match_file(tmp_path):
    path = tmp_path / "other.yaml"
    path.write_text(yaml.safe_dump(_bad()))
    with pytest.raises(ClipError, match="must match the file name"):
        load_clip(path)


def test_the_character_library_is_complete():
    lib = ClipLibrary.load(CLIPS_DIR)
    needed = {"background", "yes", "no", "happy", "angry", "anxious", "curious", "scan", "tuck",
              *EPISODIC_MOTIONS}
    assert needed <= set(lib.names())
    assert lib.get("background").loop and lib.get("tuck").sustain
    for name in EPISODIC_MOTIONS:  # show functions only: the policy drives the body
        kinds = {tr.target.kind for tr in lib.get(name).tracks}
        assert kinds == {"show"}, name
        assert lib.get(name).audio, name
    # The background blinks: eye radius dips well below 1 at least twice per loop.
    bg = lib.get("background")
    radius = [_value(bg, "eye_radius", k / 100)[0] for k in range(int(bg.duration * 100))]
    dips = sum(1 for a, b in zip(radius, radius[1:]) if a >= 0.5 > b)
    assert dips >= 2
    with pytest.raises(KeyError, match="available: angry"):
        lib.get("moonwalk")


def test_a_bare_yes_as_a_sound_says_to_quote_it(tmp_path):
    doc = yaml.safe_load(Path(CLIPS_DIR, "yes.yaml").read_text())
    doc["audio"] = yaml.safe_load("[{t: 0.1, sound: yes}]")
    with pytest.raises(ClipError, match=r"audio\[0\]\.sound: expected a sound name, got True .*quote it"):
        parse_clip(doc, tmp_path / "yes.yaml")


def test_every_sound_a_shipped_clip_plays_is_shipped():
    from puppet.onboard.audio.clips import ClipLibrary as SoundLibrary

    sounds = SoundLibrary()
    lib = ClipLibrary.load(CLIPS_DIR)
    missing = {(name, m.sound) for name in lib.names() for m in lib.get(name).audio if m.sound not in sounds}
    assert not missing, f"clips play sounds that shows/sounds lacks: {sorted(missing)}"


def test_every_clip_stays_inside_the_show_ranges_when_sampled():
    from puppet.control.commands import ShowCommand
    from puppet.animation.clip import SHOW_CHANNELS

    lib = ClipLibrary.load()
    for name in lib.names():
        clip = lib.get(name)
        for k in range(int(clip.duration * 50) + 1):
            for tr in clip.tracks:
                if tr.target.kind != "show":
                    continue
                for ch, v in zip(tr.target.channels, tr.evaluate(clip.local_time(k / 50))):
                    r = ShowCommand.RANGES[SHOW_CHANNELS[ch]]
                    assert r.lower - 1e-9 <= v <= r.upper + 1e-9, (name, tr.name, k)
                    assert math.isfinite(v)
