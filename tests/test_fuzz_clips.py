"""Fuzzing animation clips (``puppet-clip/1``, puppet/animation/clip.py) with hypothesis.

Properties:

* every clip of shows/clips, after random structural edits (fields replaced by any YAML
  value, removed, or added) or random text edits, either loads into a clip that samples
  finite values over its whole duration, or is refused with ``ClipError`` reading
  ``<file>: <field>: <reason>``; no other exception escapes;
* hostile files (binary, nesting past the recursion limit, huge integers, YAML tags) are
  refused the same way;
* a library is all or nothing: a folder with one bad clip raises ClipError naming that
  file, and the library loaded before stays as it was.
"""

from __future__ import annotations

import math
from pathlib import Path

import pytest
import yaml
from hypothesis import given, settings
from hypothesis import strategies as st
from test_fuzz_common import (write, FUZZ, HOSTILE_TEXTS, assert_names_file_field_reason, dump,
                              mutations, text_edits)

from puppet.animation.clip import STATE_SIZE, Clip, ClipError, load_clip
from puppet.animation.library import CLIPS_DIR, ClipLibrary

CLIP_FILES = sorted(CLIPS_DIR.glob("*.yaml"))
ORIGINALS = {p.stem: p.read_text() for p in CLIP_FILES}
DOCS = {name: yaml.safe_load(text) for name, text in ORIGINALS.items()}


@pytest.fixture(scope="module")
def folder(tmp_path_factory) -> Path:
    return tmp_path_factory.mktemp("clips")


@pytest.fixture(scope="module")
def library_folder(tmp_path_factory) -> Path:
    return tmp_path_factory.mktemp("library")


def check_loaded(clip: Clip) -> None:
    """An accepted clip is usable: every track samples finite values of the right size."""
    for k in range(11):
        for track, value in clip.sample(clip.duration * k / 10):
            assert len(value) == len(track.target.channels)
            assert all(math.isfinite(x) for x in value), (track.name, value)
            assert all(0 <= ch < STATE_SIZE for ch in track.target.channels)
    for m in clip.markers_between(-1.0, 2 * clip.duration):
        assert isinstance(m.sound, str) and 0 <= m.t <= clip.duration


def load_or_refuse(path: Path) -> Clip | None:
    """The loaded clip (checked), or None after checking the refusal names file, field, reason."""
    try:
        clip = load_clip(path)
    except ClipError as e:
        assert_names_file_field_reason(e, path)
        return None
    check_loaded(clip)
    return clip



def test_every_shipped_clip_loads_and_samples():
    assert CLIP_FILES, "no clips in shows/clips"
    for path in CLIP_FILES:
        check_loaded(load_clip(path))


@FUZZ
@given(st.data())
def test_a_structurally_edited_clip_loads_or_names_its_field(folder, data):
    name = data.draw(st.sampled_from(sorted(DOCS)))
    doc = data.draw(mutations(DOCS[name]))
    load_or_refuse(write(folder, name, dump(doc)))


@FUZZ
@given(st.data())
def test_a_text_edited_clip_loads_or_names_its_field(folder, data):
    name = data.draw(st.sampled_from(sorted(ORIGINALS)))
    load_or_refuse(write(folder, name, data.draw(text_edits(ORIGINALS[name]))))


@pytest.mark.parametrize("text", HOSTILE_TEXTS, ids=range(len(HOSTILE_TEXTS)))
def test_hostile_files_are_refused_with_file_and_reason(folder, text):
    assert load_or_refuse(write(folder, "hostile", text)) is None


@pytest.mark.parametrize("field, value", [
    ("duration", 10 ** 400), ("audio", 5), ("audio", [{"t": 10 ** 400, "sound": "x"}]),
    ("tracks", {"lamp": {"keys": [[10 ** 400, 0.5]]}}),
    ("tracks", {"lamp": {"keys": [[0.0, 10 ** 400]]}}),
    ("tracks", {"lamp": {"interp": [], "keys": [[0.0, 0.5]]}}),
])
def test_awkward_values_are_refused_with_the_field(folder, field, value):
    doc = {**DOCS["happy"], field: value}
    assert load_or_refuse(write(folder, "happy", dump(doc))) is None


@settings(FUZZ, max_examples=10)  # each example loads two whole libraries
@given(st.data())
def test_a_library_with_one_bad_clip_is_refused_whole(library_folder, data):
    before = ClipLibrary.load()
    names_before = before.names()
    folder = library_folder
    for p in CLIP_FILES:
        write(folder, p.stem, ORIGINALS[p.stem])
    name = data.draw(st.sampled_from(sorted(ORIGINALS)))
    bad = data.draw(text_edits(ORIGINALS[name]))
    write(folder, name, bad)
    try:
        load_clip(folder / f"{name}.yaml")
    except ClipError:
        with pytest.raises(ClipError) as e:
            ClipLibrary.load(folder)
        assert str(e.value).startswith(str(folder / f"{name}.yaml"))
    else:
        assert name in ClipLibrary.load(folder)
    # What was loaded before is untouched.
    assert before.names() == names_before and all(before.get(n) for n in names_before)
