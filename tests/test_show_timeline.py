"""Show timeline and cue driver: frames through the real button map and engine, cues on time."""

import textwrap

import pytest

from puppet.animation.engine import AnimationEngine
from puppet.animation.library import ClipLibrary
from puppet.model import load_model
from puppet.show.cues import CueDriver, cue_from_message, message_from_cue
from puppet.show.format import ClipCue, StandCue, WalkCue, load_show
from puppet.show.timeline import ShowTimeline

DT = 0.02


@pytest.fixture(scope="module")
def model():
    return load_model()


@pytest.fixture(scope="module")
def library():
    return ClipLibrary.load()


def show_from(tmp_path, body):
    path = tmp_path / "t.yaml"
    path.write_text(textwrap.dedent(body))
    return load_show(path)


def run(show, model, library, mode="stand", seconds=None):
    """Tick engine + cue driver over the show at 50 Hz with a fixed reported mode."""
    engine = AnimationEngine(show.mapping, library, model=model)
    driver, timeline = CueDriver(engine), ShowTimeline(show)
    outs = []
    for k in range(int(round((seconds or show.duration) / DT)) + 1):
        t = k * DT
        for e in timeline.due(t):
            driver.submit(e.cue, e.t)
        outs.append(driver.tick(timeline.poll(t), t, mode))
    return outs


def test_buttons_paddles_touches_and_axes_in_frames(tmp_path):
    show = show_from(tmp_path, """
        format: puppet-show/1
        cues:
          - {at: 0.2, press: A}
          - {at: 0.2, hold: R4, for: 0.5}
          - {at: 1.0, press: pad0_lower_right}
          - {at: 0.0, axis: right_stick_x, interp: linear, keys: [[0, 0], [1, 1.0], [2, 0.5]]}
          - {at: 3.0, axis: L2, interp: step, keys: [[0, 0.3], [0.5, 0.0]]}
        """)
    tl = ShowTimeline(show)
    assert tl.frame(0.18).buttons == frozenset()
    assert tl.frame(0.2).buttons == {"a"} and tl.frame(0.28).buttons == {"a"}
    assert tl.frame(0.3).buttons == frozenset()  # a tap lasts 0.1 s
    assert tl.frame(0.5).paddles == {"paddle1"} and tl.frame(0.7).paddles == frozenset()
    (touch,) = tl.frame(1.02).touches
    assert (touch.pad, touch.quadrant()) == (0, "lower_right")
    assert tl.frame(0.5).axes["rightx"] == pytest.approx(0.5)
    assert tl.frame(1.5).axes["rightx"] == pytest.approx(0.75)
    assert tl.frame(2.5).axes["rightx"] == pytest.approx(0.5)  # the last key holds
    assert tl.frame(3.2).axes["lefttrigger"] == pytest.approx(0.3)
    assert "lefttrigger" not in tl.frame(3.6).axes


def test_due_returns_each_cue_once_in_show_order(tmp_path):
    show = show_from(tmp_path, """
        format: puppet-show/1
        cues:
          - {at: 0.0, stand:}
          - {at: 0.0, clip: scan}
          - {at: 1.0, walk: {vx: 0.2}, for: 1}
        """)
    tl = ShowTimeline(show)
    assert [type(e.cue) for e in tl.due(0.0)] == [StandCue, ClipCue]
    assert tl.due(0.5) == []
    assert [type(e.cue) for e in tl.due(1.0)] == [WalkCue]
    assert tl.due(5.0) == []


def test_mapped_presses_drive_the_engine_like_a_gamepad(tmp_path, model, library):
    show = show_from(tmp_path, """
        format: puppet-show/1
        duration: 4
        cues:
          - {at: 0.1, press: R4}
          - {at: 1.0, long_press: L4}
          - {at: 2.0, press: A}
          - {at: 2.5, press: pad0_lower_left}
        """)
    outs = run(show, model, library)
    clips = [{c.name for c in o.output.diagnostics.clips} for o in outs]
    assert "yes" in clips[10] and "angry" in clips[int(1.8 / DT)]  # R4 short = yes, L4 long = angry
    assert "happy" not in set().union(*clips)  # the long press did not also count as short
    requests = [(round(o.output.t, 2), r) for o in outs for r in o.output.requests]
    assert (2.0, "stand") in requests and (2.5, "episodic:jump") in requests


def test_gaze_curve_turns_the_head(tmp_path, model, library):
    show = show_from(tmp_path, """
        format: puppet-show/1
        duration: 2
        cues:
          - {axis: right_stick_x, interp: linear, keys: [[0, 0], [1, -1.0]]}
        """)
    outs = run(show, model, library)
    assert outs[0].output.stand.head_yaw == pytest.approx(0.0, abs=1e-9)
    assert outs[-1].output.stand.head_yaw > 0.5  # stick left (x < 0) = look left (positive yaw)


HIGH_LEVEL = """
    format: puppet-show/1
    duration: 7
    cues:
      - {at: 0.0, clip: scan}
      - {at: 0.5, walk: {vx: 0.3, yaw_rate: 0.5}, for: 1.0}
      - {at: 2.0, show: {lamp: 0.8, left_antenna: -1.0}, for: 0.5}
      - {at: 3.0, audio: happy, gain: 0.5}
      - {at: 3.5, episodic: wave}
      - {at: 4.0, motion_stop:}
    """


def test_high_level_cues_become_requests_and_overrides(tmp_path, model, library):
    outs = run(show_from(tmp_path, HIGH_LEVEL), model, library)
    plain = run(show_from(tmp_path, HIGH_LEVEL.replace("{lamp: 0.8, left_antenna: -1.0}", "{}")),
                model, library)
    at = {round(o.output.t, 2): o for o in outs}
    base = {round(o.output.t, 2): o for o in plain}
    assert "scan" in {c.name for c in at[0.1].output.diagnostics.clips}
    assert "walk_start" in at[0.5].output.requests
    assert (at[1.0].output.walk.vx, at[1.0].output.walk.yaw_rate) == (0.3, 0.5)
    assert "walk_stop" in at[1.5].output.requests and at[1.6].output.walk.vx == 0.0
    assert at[2.2].output.show.lamp == 0.8 and at[2.2].output.show.left_antenna == -1.0
    assert base[2.2].output.show.lamp != 0.8
    assert at[2.6].output.show == base[2.6].output.show  # the override has ended
    assert [(a.clip, a.gain) for a in at[3.0].audio] == [("happy", 0.5)]
    assert "episodic:wave" in at[3.5].output.requests
    assert "motion_stop" in at[4.0].output.requests


def test_the_engine_is_deterministic_under_a_show(model, library):
    show = load_show("demo")
    a = [o.output for o in run(show, model, library, seconds=12)]
    b = [o.output for o in run(show, model, library, seconds=12)]
    assert [(x.stand, x.walk, x.show, x.requests) for x in a] == \
        [(x.stand, x.walk, x.show, x.requests) for x in b]


def test_cue_messages_round_trip():
    for cue in (StandCue(), ClipCue("yes"), WalkCue(0.2, 0.0, 0.3, 2.0)):
        assert cue_from_message(message_from_cue(cue)) == cue
