"""Button maps: loading, validation errors (file, key, reason), gestures, modifiers."""

import pytest
import yaml

from puppet.input.frame import InputFrame
from puppet.input.gestures import Mapper
from puppet.input.mapping import MAPPINGS_DIR, MappingError, load_mapping

STEAMDECK_ACTIONS = {
    "motion_stop", "homing", "clip:scan", "audio_level", "stand", "tuck", "cancel", "background_on",
    "lamp_toggle", "walk_toggle", "velocity_gain_full", "clip:happy", "clip:angry", "clip:anxious",
    "clip:curious", "clip:yes", "clip:no", "audio:expressive",
    *(f"episodic:{m}" for m in ("happy_dance", "excited", "jump", "tantrum", "wave", "spin",
                                 "stomp", "bow")),
}
ALL_AXES = {"posture_pitch", "posture_yaw", "posture_roll", "gaze_pitch", "gaze_yaw",
            "head_height", "head_roll"}


@pytest.mark.parametrize("name", ["steamdeck", "xbox", "keyboard"])
def test_every_map_reaches_every_action_and_axis(name):
    m = load_mapping(name)
    assert m.actions() == STEAMDECK_ACTIONS
    assert {a.intent for a in m.axes} == ALL_AXES


def test_steamdeck_back_buttons_are_sdl_paddles():
    m = load_mapping("steamdeck")
    by_action = {b.action: b for b in m.bindings}
    assert by_action["clip:happy"].input == "paddle2"  # L4
    assert by_action["clip:anxious"].input == "paddle4"  # L5
    assert by_action["clip:yes"].input == "paddle1"  # R4
    assert by_action["audio:expressive"].input == "paddle3"  # R5
    assert by_action["clip:angry"].when == "long" and by_action["clip:happy"].when == "short"


def _write(tmp_path, data, name="bad.yaml"):
    base = yaml.safe_load((MAPPINGS_DIR / "steamdeck.yaml").read_text())
    base.update(data)
    p = tmp_path / name
    p.write_text(yaml.safe_dump(base))
    return p


@pytest.mark.parametrize("change, key, reason", [
    ({"format": "puppet-mapping/9"}, "format", "expected 'puppet-mapping/1'"),
    ({"device": "joystick"}, "device", "expected one of"),
    ({"long_press_s": -1}, "long_press_s", "seconds"),
    ({"bindings": [{"input": "A", "when": "press", "action": "fly"}]}, r"bindings\[0\]\.action",
     "unknown action 'fly'"),
    ({"bindings": [{"input": "Z9", "when": "press", "action": "stand"}]}, r"bindings\[0\]\.input",
     "unknown input 'Z9'"),
    ({"bindings": [{"input": "A", "when": "tap", "action": "stand"}]}, r"bindings\[0\]\.when",
     "unknown gesture 'tap'"),
    ({"bindings": [{"input": "A", "when": "hold", "action": "stand"}]}, r"bindings\[0\]\.action",
     "level action"),
    ({"bindings": [{"input": "A", "when": "press", "action": "episodic:moonwalk"}]},
     r"bindings\[0\]\.action", "unknown episodic motion"),
    ({"bindings": [{"input": "A", "when": "press", "action": "stand"},
                   {"input": "A", "when": "press", "action": "tuck"}]}, r"bindings\[1\]", "duplicates"),
    ({"bindings": [{"input": "A", "with": "guide", "when": "press", "action": "stand"}]},
     r"bindings\[0\]\.with", "not declared"),
    ({"axes": {"posture_pitch": {"input": "A"}}}, r"axes\.posture_pitch\.input", "not an axis"),
    ({"axes": {"warp": {"input": "leftx"}}}, r"axes\.warp", "unknown axis intent"),
])
def test_malformed_map_names_file_key_and_reason(tmp_path, change, key, reason):
    path = _write(tmp_path, change)
    with pytest.raises(MappingError, match=rf"bad\.yaml: {key}: .*{reason}"):
        load_mapping(path)


def test_bad_keyboard_key_is_rejected(tmp_path):
    base = yaml.safe_load((MAPPINGS_DIR / "keyboard.yaml").read_text())
    base["bindings"][0]["input"] = "key_notakey"
    p = tmp_path / "kb.yaml"
    p.write_text(yaml.safe_dump(base))
    with pytest.raises(MappingError, match=r"kb\.yaml: bindings\[0\]\.input: unknown key"):
        load_mapping(p)


def test_missing_map_lists_the_available_ones():
    with pytest.raises(MappingError, match="steamdeck"):
        load_mapping("no_such_map")


def _run(mapper, script):
    """script: list of (t, held inputs) -> list of (t, actions, holds)."""
    out = []
    for t, held in script:
        it = mapper.update(InputFrame(t, buttons=frozenset(held)), t)
        out.append((t, it.actions, it.holds))
    return out


def test_short_press_fires_on_release_long_press_fires_at_threshold():
    m = Mapper(load_mapping("xbox"))
    # Short press of guide + RB: R4 "yes" on release.
    res = _run(m, [(0.0, {"guide"}), (0.1, {"guide", "rightshoulder"}), (0.3, {"guide"})])
    assert res[1][1] == () and res[2][1] == ("clip:yes",)
    # Long press: "no" exactly once at 0.5 s of holding, nothing on release.
    m.reset()
    res = _run(m, [(1.0, {"guide"}), (1.1, {"guide", "rightshoulder"}),
                   (1.58, {"guide", "rightshoulder"}), (1.6, {"guide", "rightshoulder"}),
                   (1.7, {"guide", "rightshoulder"}), (1.9, {"guide"})])
    fired = [(t, a) for t, a, _ in res if a]
    assert fired == [(1.6, ("clip:no",))]


def test_hold_is_a_level_and_short_toggle_is_an_edge():
    m = Mapper(load_mapping("steamdeck"))
    res = _run(m, [(0.0, {"rightshoulder"}), (0.2, {"rightshoulder"}), (0.3, set()),
                   (1.0, {"rightshoulder"}), (2.0, {"rightshoulder"}), (2.1, set())])
    assert [bool(h) for _, _, h in res] == [True, True, False, True, True, False]
    assert [a for _, a, _ in res] == [(), (), ("walk_toggle",), (), (), ()]  # long hold: no toggle


def test_press_fires_once_per_edge():
    m = Mapper(load_mapping("steamdeck"))
    res = _run(m, [(0.0, {"a"}), (0.02, {"a"}), (0.04, set()), (0.06, {"a"})])
    assert [a for _, a, _ in res] == [("stand",), (), (), ("stand",)]


def test_modifier_suppresses_the_plain_binding_and_is_taken_at_press_time():
    m = Mapper(load_mapping("xbox"))
    res = _run(m, [(0.0, {"guide"}), (0.02, {"guide", "a"}), (0.04, {"a"}), (0.06, set()),
                   (0.08, {"a"})])
    assert [a for _, a, _ in res] == [(), ("episodic:happy_dance",), (), (), ("stand",)]


def test_axes_from_sticks_and_button_pairs():
    m = Mapper(load_mapping("steamdeck"))
    it = m.update(InputFrame(0.0, axes={"leftx": 0.5, "lefty": -0.25, "lefttrigger": 0.8},
                             buttons=frozenset({"dpup", "dpleft"})), 0.0)
    assert it.axes["posture_yaw"] == -0.5  # stick right = turn right (negative yaw)
    assert it.axes["posture_pitch"] == -0.25
    assert it.axes["posture_roll"] == pytest.approx(0.8)  # L2 = to the left
    assert it.axes["head_height"] == 1.0 and it.axes["head_roll"] == -1.0
    kb = Mapper(load_mapping("keyboard"))
    it = kb.update(InputFrame(0.0, buttons=frozenset({"key_w", "key_j"})), 0.0)
    assert it.axes["posture_pitch"] == 1.0 and it.axes["gaze_yaw"] == 1.0


def test_disconnect_forgets_presses_without_firing_them():
    m = Mapper(load_mapping("steamdeck"))
    m.update(InputFrame(0.0, buttons=frozenset({"rightshoulder"})), 0.0)
    it = m.update(InputFrame(0.1, buttons=frozenset({"rightshoulder"}), connected=False), 0.1)
    assert it.holds == frozenset() and it.actions == ()
    it = m.update(InputFrame(0.2), 0.2)  # reconnected, button up: no stale release
    assert it.actions == ()
