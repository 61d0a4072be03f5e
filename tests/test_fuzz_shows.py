"""Fuzzing show files (``puppet-show/1``, puppet/show/format.py) with hypothesis.

Properties:

* the demo show and a small show using every cue kind, after random structural or text
  edits, either load into a show whose timeline can be sampled from start to end (finite
  axis values, cues due in time order), or are refused with ``ShowError`` whose every
  issue names the file, a field and a reason (lines where known); nothing else escapes;
* hostile files are refused the same way, and a refusal never changes a show loaded before.
"""

from __future__ import annotations

import math
from pathlib import Path

import pytest
import yaml
from hypothesis import given
from hypothesis import strategies as st
from test_fuzz_common import write, FUZZ, HOSTILE_TEXTS, HUGE_INT, dump, mutations, text_edits

from puppet.show.format import SHOWS_DIR, Show, ShowError, clip_durations, load_show, sound_names
from puppet.show.timeline import ShowTimeline

CLIPS = clip_durations()
SOUNDS = sound_names()
DEMO = (SHOWS_DIR / "demo.yaml").read_text()
EVERY_CUE = dump({
    "format": "puppet-show/1", "name": "every_cue", "mapping": "steamdeck", "duration": 30.0,
    "cues": [
        {"at": 0.0, "press": "A"},
        {"long_press": "R4"},
        {"hold": "L4", "for": 0.5},
        {"hold": "R5"}, {"after": 0.2, "release": "R5"},
        {"axis": "left_stick_y", "interp": "cubic", "keys": [[0.0, 0.0], [1.0, 0.5], [2.0, 0.0]]},
        {"clip": sorted(CLIPS)[0]},
        {"episodic": "jump"},
        {"audio": sorted(SOUNDS)[0], "gain": 0.5},
        {"walk": {"vx": 0.2, "yaw_rate": 0.3}, "for": 1.0},
        {"show": {"lamp": 1.0}, "for": 0.5},
        {"stand": None}, {"wait": 0.5}, {"motion_stop": True},
        {"repeat": 2, "cues": [{"press": "B"}, {"wait": 0.2}]},
    ]})
ORIGINALS = {"demo": DEMO, "every_cue": EVERY_CUE}
DOCS = {name: yaml.safe_load(text) for name, text in ORIGINALS.items()}


@pytest.fixture(scope="module")
def folder(tmp_path_factory) -> Path:
    return tmp_path_factory.mktemp("shows")


def check_loaded(show: Show) -> None:
    """An accepted show plays: frames sampled over its length, every cue due once, in order."""
    assert math.isfinite(show.duration) and show.duration > 0
    timeline = ShowTimeline(show)
    due = []
    for k in range(41):
        t = show.duration * k / 40
        frame = timeline.poll(t)
        assert all(math.isfinite(v) for v in frame.axes.values()), frame.axes
        due += timeline.due(t)
    assert [e.t for e in due] == sorted(e.t for e in due)
    assert len(due) == len(timeline._cues)


def load_or_refuse(path: Path) -> Show | None:
    try:
        show = load_show(path, clips=CLIPS, sounds=SOUNDS)
    except ShowError as e:
        assert e.issues
        for issue in e.issues:
            assert issue.file == str(path) and issue.field and issue.reason, issue
            assert issue.line is None or issue.line >= 1
        return None
    check_loaded(show)
    return show



def test_the_seed_shows_load_and_play(folder):
    for name, text in ORIGINALS.items():
        assert load_or_refuse(write(folder, name, text)) is not None, name


@FUZZ
@given(st.data())
def test_a_structurally_edited_show_loads_or_lists_its_issues(folder, data):
    name = data.draw(st.sampled_from(sorted(DOCS)))
    load_or_refuse(write(folder, name, dump(data.draw(mutations(DOCS[name])))))


@FUZZ
@given(st.data())
def test_a_text_edited_show_loads_or_lists_its_issues(folder, data):
    name = data.draw(st.sampled_from(sorted(ORIGINALS)))
    load_or_refuse(write(folder, name, data.draw(text_edits(ORIGINALS[name]))))


@pytest.mark.parametrize("text", HOSTILE_TEXTS, ids=range(len(HOSTILE_TEXTS)))
def test_hostile_files_are_refused_with_file_and_reason(folder, text):
    assert load_or_refuse(write(folder, "hostile", text)) is None


@pytest.mark.timeout(30)
@pytest.mark.parametrize("cue", [
    {"at": HUGE_INT, "press": "A"}, {"wait": HUGE_INT}, {"press": "A", "for": HUGE_INT},
    {"axis": "left_stick_y", "keys": [[HUGE_INT, 0.0]]},
    {"axis": "left_stick_y", "keys": [[0.0, HUGE_INT]]},
    {"walk": {"vx": HUGE_INT}}, {"show": {"lamp": HUGE_INT}}, {"audio": "x", "gain": HUGE_INT},
    {"repeat": 10 ** 9, "cues": [{"press": "A"}]},
    {"repeat": HUGE_INT, "cues": [{"press": "A"}]},
])
def test_awkward_values_load_or_are_refused_quickly(folder, cue):
    doc = {**DOCS["every_cue"], "cues": [cue]}
    load_or_refuse(write(folder, "every_cue", dump(doc)))


def test_a_failed_load_leaves_the_loaded_show_in_place(folder):
    show = load_or_refuse(write(folder, "demo", DEMO))
    assert show is not None
    events = show.events
    assert load_or_refuse(write(folder, "demo", DEMO.replace("cues:", "cuse:"))) is None
    assert show.events is events and ShowTimeline(show).duration == show.duration
