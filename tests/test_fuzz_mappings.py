"""Fuzzing button maps (``puppet-mapping/1``, puppet/input/mapping.py) with hypothesis.

Properties:

* every map of mappings/, after random structural or text edits, either loads into a map
  that a ``Mapper`` can run -- every bound input pressed, held and released, every axis
  swept -- with finite axis intents in [-1, 1], or is refused with ``MappingError``
  reading ``<file>: <field>: <reason>``; no other exception escapes;
* hostile files are refused the same way;
* a failed load leaves the map loaded before untouched (maps are frozen values).
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import pytest
import yaml
from hypothesis import given
from hypothesis import strategies as st
from test_fuzz_common import (write, FUZZ, HOSTILE_TEXTS, HUGE_INT, assert_names_file_field_reason, dump,
                              mutations, text_edits)

from puppet.input.frame import AXES, InputFrame, Touch
from puppet.input.gestures import Mapper
from puppet.input.mapping import MAPPINGS_DIR, ButtonMap, MappingError, load_mapping

MAP_FILES = sorted(MAPPINGS_DIR.glob("*.yaml"))
ORIGINALS = {p.stem: p.read_text() for p in MAP_FILES}
DOCS = {name: yaml.safe_load(text) for name, text in ORIGINALS.items()}
PADS = {f"pad{p}_{q}": (p, x, y) for p in (0, 1)
        for q, x, y in (("upper_left", 0.2, 0.2), ("upper_right", 0.8, 0.2),
                        ("lower_left", 0.2, 0.8), ("lower_right", 0.8, 0.8))}


@pytest.fixture(scope="module")
def folder(tmp_path_factory) -> Path:
    return tmp_path_factory.mktemp("mappings")


def frame(t: float, inputs: set[str], axes: dict[str, float]) -> InputFrame:
    """A frame with ``inputs`` held (buttons, keys, paddles, trackpad quadrants)."""
    touches = tuple(Touch(PADS[i][0], 0, PADS[i][1], PADS[i][2]) for i in inputs if i in PADS)
    paddles = frozenset(i for i in inputs if i.startswith("paddle"))
    buttons = frozenset(inputs) - paddles - set(PADS)
    return InputFrame(t, axes, buttons, paddles, touches)


def check_loaded(bm: ButtonMap) -> None:
    """An accepted map runs: presses, long holds and releases of every input, axis sweeps."""
    mapper = Mapper(bm)
    inputs = {b.input for b in bm.bindings} | set(bm.modifiers)
    inputs |= {x for a in bm.axes for x in (a.positive, a.negative) if x and x not in AXES}
    t = 0.0
    for held, axis in ((set(), 0.0), (inputs, 1.0), (inputs, -1.0), (set(), 0.5), (inputs, 0.0)):
        for _ in range(3):
            t += 0.4
            intents = mapper.update(frame(t, held, dict.fromkeys(AXES, axis)), t)
            for name, v in intents.axes.items():
                assert math.isfinite(v) and -1.0 <= v <= 1.0, (name, v)
            assert all(isinstance(a, str) for a in intents.actions)


def load_or_refuse(path: Path) -> ButtonMap | None:
    try:
        bm = load_mapping(path)
    except MappingError as e:
        assert_names_file_field_reason(e, path)
        return None
    check_loaded(bm)
    return bm



def test_every_shipped_map_loads_and_runs():
    assert MAP_FILES
    for path in MAP_FILES:
        check_loaded(load_mapping(path))


@FUZZ
@given(st.data())
def test_a_structurally_edited_map_loads_or_names_its_field(folder, data):
    name = data.draw(st.sampled_from(sorted(DOCS)))
    load_or_refuse(write(folder, name, dump(data.draw(mutations(DOCS[name])))))


@FUZZ
@given(st.data())
def test_a_text_edited_map_loads_or_names_its_field(folder, data):
    name = data.draw(st.sampled_from(sorted(ORIGINALS)))
    load_or_refuse(write(folder, name, data.draw(text_edits(ORIGINALS[name]))))


@pytest.mark.parametrize("text", HOSTILE_TEXTS, ids=range(len(HOSTILE_TEXTS)))
def test_hostile_files_are_refused_with_file_and_reason(folder, text):
    assert load_or_refuse(write(folder, "hostile", text)) is None


@pytest.mark.parametrize("edit", [
    {"long_press_s": HUGE_INT}, {"long_press_s": True}, {"long_press_s": float("nan")},
    {"axes": {"gaze_yaw": {"input": "rightx", "scale": float("nan")}}},
    {"axes": {"gaze_yaw": {"input": "rightx", "scale": float("inf")}}},
    {"axes": {"gaze_yaw": {"input": "rightx", "scale": HUGE_INT}}},
    {"axes": {"gaze_yaw": {"input": "rightx", "scale": True}}},
    {"bindings": [{"input": "a", "when": "long", "action": "stand", "long_s": HUGE_INT}]},
    {"labels": {"A": ["a"]}}, {"modifiers": "guide"},
])
def test_awkward_values_are_refused_with_the_field(folder, edit):
    doc = {**DOCS["xbox"], **edit}
    assert load_or_refuse(write(folder, "xbox", dump(doc))) is None


def test_a_failed_load_leaves_the_loaded_map_in_place(folder):
    bm = load_mapping("steamdeck")
    snapshot = dataclasses.astuple(bm)
    bad = write(folder, "steamdeck", ORIGINALS["steamdeck"].replace("format:", "formt:"))
    with pytest.raises(MappingError):
        load_mapping(bad)
    assert dataclasses.astuple(bm) == snapshot
    with pytest.raises(dataclasses.FrozenInstanceError):
        bm.bindings = ()  # type: ignore[misc]
