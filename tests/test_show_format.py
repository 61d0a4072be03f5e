"""Show files: timing (at / after / repeat), names through the map, every error with its line."""

import textwrap

import pytest

from puppet.show.format import (TAP_S, AudioCue, Axis, Button, ClipCue, EpisodicCue, Release,
                                ShowError, WalkCue, load_show)

CLIPS = {"yes": 1.6, "no": 1.8, "scan": 4.0, "jump": 2.5, "happy_dance": 4.0}
SOUNDS = {"happy", "chirp"}


def write(tmp_path, body: str, name: str = "s.yaml"):
    path = tmp_path / name
    path.write_text(textwrap.dedent(body))
    return path


def load(tmp_path, body: str):
    return load_show(write(tmp_path, body), clips=CLIPS, sounds=SOUNDS)


def test_demo_show_loads_and_covers_the_issue():
    show = load_show("demo")
    kinds = {type(e.cue).__name__ for e in show.events}
    assert {"Button", "Axis", "ClipCue", "WalkCue", "EpisodicCue", "AudioCue"} <= kinds
    assert show.duration > show.events[-1].end
    assert [e.t for e in show.events] == sorted(e.t for e in show.events)


def test_after_counts_from_the_end_of_the_previous_cue_and_at_is_absolute(tmp_path):
    show = load(tmp_path, """
        format: puppet-show/1
        cues:
          - {press: A}
          - {after: 0.5, hold: R1, for: 2.0}
          - {clip: scan}
          - {at: 1.0, audio: happy, gain: 0.5}
          - {wait: 1.0}
          - {long_press: R4}
        """)
    by_type = {type(e.cue): e for e in show.events}
    assert by_type[AudioCue].t == 1.0 and by_type[AudioCue].cue.gain == 0.5
    hold = [e for e in show.events if isinstance(e.cue, Button) and e.cue.gesture == "hold"][0]
    assert hold.t == pytest.approx(TAP_S + 0.5) and hold.end == pytest.approx(TAP_S + 2.5)
    assert by_type[ClipCue].t == pytest.approx(hold.end)
    long = [e for e in show.events
            if isinstance(e.cue, Button) and e.cue.gesture == "long_press"][0]
    # After the wait, which follows the (instantaneous) audio cue at 1.0 s.
    assert long.t == pytest.approx(2.0)
    # The map's long-press time for R4 is 0.5 s; a default long press is held a bit longer.
    assert long.cue.duration > 0.5 and long.cue.input == "paddle1"
    assert show.duration == pytest.approx(long.end + 2.0)


def test_repeat_blocks_unroll_and_episodic_cues_last_their_clip(tmp_path):
    show = load(tmp_path, """
        format: puppet-show/1
        duration: 20
        cues:
          - repeat: 3
            cues:
              - {press: R4}
              - {wait: 1.0}
          - {episodic: jump}
          - {press: A}
        """)
    presses = [e.t for e in show.events if isinstance(e.cue, Button) and e.cue.input == "paddle1"]
    assert presses == pytest.approx([0.0, 1.1, 2.2])
    jump = [e for e in show.events if isinstance(e.cue, EpisodicCue)][0]
    assert jump.t == pytest.approx(3.3) and jump.end == pytest.approx(3.3 + 2.5)
    a = [e for e in show.events if isinstance(e.cue, Button) and e.cue.input == "a"][0]
    assert a.t == pytest.approx(jump.end)
    assert show.duration == 20


def test_labels_resolve_to_sdl_inputs_and_axes(tmp_path):
    show = load(tmp_path, """
        format: puppet-show/1
        cues:
          - {hold: L4}
          - {axis: right_stick_x, interp: cubic, keys: [[0, 0], [1, 0.5]]}
          - {axis: L2, keys: [[0, 0], [1, 1.0]]}
          - {release: L4}
          - {press: pad1_upper_right}
        """)
    cues = [e.cue for e in show.events]
    assert cues[0] == Button("hold", "paddle2", "L4", None)
    axes = [c for c in cues if isinstance(c, Axis)]
    assert [a.axis for a in axes] == ["rightx", "lefttrigger"]
    assert any(isinstance(c, Release) and c.input == "paddle2" for c in cues)


def test_every_problem_is_reported_with_line_and_field(tmp_path):
    path = write(tmp_path, """\
        format: puppet-show/1
        mapping: steamdeck
        cues:
          - {press: Q}
          - {clip: yes}
          - {walk: {vx: 2.0, spin: 1}, for: 2}
          - {episodic: moonwalk}
          - {release: R1}
          - {long_press: R4, for: 0.2}
          - {axis: left_stick_y, keys: [[0, 0], [0, 2.0]]}
          - {show: {lamp: 3, glow: 1}}
          - {press: A, clip: scan}
          - {after: -1, stand:}
          - {audio: trumpet}
          - {press: L2}
        colour: red
        """)
    with pytest.raises(ShowError) as err:
        load_show(path, clips=CLIPS, sounds=SOUNDS)
    found = {(i.line, i.field) for i in err.value.issues}
    expected = {
        (4, "cues[0].press"), (5, "cues[1].clip"), (6, "cues[2].walk.vx"), (6, "cues[2].walk.spin"),
        (7, "cues[3].episodic"), (8, "cues[4]"), (9, "cues[5].for"),
        (10, "cues[6].keys[1]"), (11, "cues[7].show.lamp"), (11, "cues[7].show.glow"),
        (12, "cues[8]"), (13, "cues[9].after"), (14, "cues[10].audio"), (15, "cues[11].press"),
        (16, "colour"),
    }
    assert expected <= found, sorted(found)
    text = str(err.value)
    assert f"{path}:5: cues[1].clip:" in text and "quote" in text  # bare yes is a boolean
    assert "outside the walk command range" in text and "moonwalk" in text
    assert "no open hold" in text and "shorter than the map's long-press time" in text
    assert all(i.file == str(path) and i.reason for i in err.value.issues)


def test_unknown_map_and_format_are_reported(tmp_path):
    with pytest.raises(ShowError) as err:
        load(tmp_path, """
            format: puppet-show/9
            mapping: nosuchmap
            cues:
              - {wait: 1}
            """)
    fields = [i.field for i in err.value.issues]
    assert "format" in fields and "mapping" in fields


def test_syntax_errors_carry_their_line(tmp_path):
    path = write(tmp_path, "format: puppet-show/1\ncues:\n  - {press: A\n  - {wait: 1}\n")
    with pytest.raises(ShowError) as err:
        load_show(path)
    (issue,) = err.value.issues
    assert issue.field == "<yaml>" and issue.line is not None and issue.line >= 3


def test_walk_cue_values(tmp_path):
    show = load(tmp_path, """
        format: puppet-show/1
        cues:
          - {walk: {vx: 0.3, yaw_rate: -0.5}, for: 2.5}
          - {walk: {vy: 0.1}}
        """)
    w1, w2 = (e.cue for e in show.events)
    assert w1 == WalkCue(0.3, 0.0, -0.5, 2.5) and w2 == WalkCue(0.0, 0.1, 0.0, None)
