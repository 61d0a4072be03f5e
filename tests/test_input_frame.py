"""InputFrame serialisation, the scripted source and the deadzone maths."""

import json

import pytest

from puppet.input.frame import InputFrame, Touch
from puppet.input.gamepad import radial_deadzone, trigger_deadzone
from puppet.input.source import ScriptedSource


def _frame(t=1.25):
    return InputFrame(t=t, axes={"leftx": 0.5, "righttrigger": 1.0},
                      buttons=frozenset({"a", "dpup"}), paddles=frozenset({"paddle2"}),
                      touches=(Touch(0, 1, 0.2, 0.7, 0.9),), source="test")


def test_to_dict_is_json_and_round_trips():
    f = _frame()
    d = json.loads(json.dumps(f.to_dict()))
    assert InputFrame.from_dict(d) == f
    assert d["buttons"] == ["a", "dpup"]  # sorted: equal frames give equal dicts


@pytest.mark.parametrize("bad, field", [
    ({"axes": {}}, "'t'"),
    ({"t": 0, "axes": {"leftx": "x"}}, "'axes'"),
    ({"t": 0, "buttons": "a"}, "'buttons'"),
    ({"t": 0, "touches": [[0, 1]]}, "touches[0]"),
])
def test_from_dict_names_the_bad_field(bad, field):
    with pytest.raises(ValueError, match=field.replace("[", r"\[")):
        InputFrame.from_dict(bad)


def test_touch_quadrants_split_at_half():
    assert Touch(0, 0, 0.2, 0.2).quadrant() == "upper_left"
    assert Touch(0, 0, 0.8, 0.2).quadrant() == "upper_right"
    assert Touch(0, 0, 0.2, 0.8).quadrant() == "lower_left"
    assert Touch(0, 0, 0.8, 0.8).quadrant() == "lower_right"


def test_scripted_source_samples_and_holds():
    src = ScriptedSource([_frame(1.0), InputFrame(t=2.0, buttons=frozenset({"b"}))])
    assert src.poll(0.5).buttons == frozenset() and src.poll(0.5).t == 0.5
    assert src.poll(1.5).buttons == frozenset({"a", "dpup"}) and src.poll(1.5).t == 1.5
    assert src.poll(2.0).buttons == frozenset({"b"})


def test_radial_deadzone_zeroes_small_and_keeps_full_deflection():
    assert radial_deadzone(0.05, 0.05, 0.08) == (0.0, 0.0)
    x, y = radial_deadzone(1.0, 0.0, 0.08)
    assert x == pytest.approx(1.0) and y == 0.0
    x, y = radial_deadzone(0.54, 0.0, 0.08)  # halfway between deadzone and edge
    assert x == pytest.approx(0.5)
    assert trigger_deadzone(0.04, 0.05) == 0.0
    assert trigger_deadzone(1.0, 0.05) == pytest.approx(1.0)
