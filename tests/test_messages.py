"""Wire messages and the signed JSON codec, without a network."""

from __future__ import annotations

import json
import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from puppet.control.commands import ShowCommand, StandCommand, WalkCommand
from puppet.input.frame import InputFrame, Touch
from puppet.robot import ROBOT
from puppet.transport.codec import decode, encode, mac
from puppet.transport.keys import KeySpace
from puppet.transport.messages import (MESSAGE_TYPES, AudioMsg, CueMsg, HeartbeatMsg, InputMsg,
                                       PolicyMsg, ShowMsg, StateMsg)
from puppet.transport.validate import DROP_REASONS, Rejected

SECRET = b"test-secret-0123456789"
HEADER = dict(seq=3, t=1700000000.25, sender="operator-abc", robot="tiny")


def _state() -> StateMsg:
    n = ROBOT.num_joints
    return StateMsg(**HEADER, policy="walk", phase=0.25, path_frame=(0.1, -0.2, 0.3),
                    q=tuple(ROBOT.nominal), qdot=(0.5,) * n, q_des=tuple(ROBOT.nominal),
                    tau=(1.0,) * n, tau_limit=tuple(ROBOT.actuator_param("tau_max")),
                    motor_temp=(35.0,) * n, battery_v=24.8,
                    link={"rate_hz": 50.0, "drops": {"stale_seq": 1}}, faults=("fall",))


EXAMPLES = [
    PolicyMsg(**HEADER, mode="walk", walk=WalkCommand(vx=0.3, yaw_rate=-0.5),
              stand=StandCommand(torso_height=0.3)),
    PolicyMsg(**HEADER, mode="episodic", motion="jump", motion_stop=True),
    ShowMsg(**HEADER, show=ShowCommand(lamp=0.5, left_antenna=-1.0)),
    AudioMsg(**HEADER, action="play", clip="happy", gain=0.8),
    AudioMsg(**HEADER, action="level", level="toggle"),
    AudioMsg(**HEADER, action="stop"),
    InputMsg(**HEADER, frame=InputFrame(t=1.5, axes={"leftx": 0.5, "lefttrigger": 0.2},
                                        buttons=frozenset({"a"}), paddles=frozenset({"paddle3"}),
                                        touches=(Touch(0, 1, 0.2, 0.7, 0.9),)).to_dict()),
    CueMsg(**HEADER, cue="walk", vx=0.4, duration=2.0),
    CueMsg(**HEADER, cue="clip", name="scan"),
    _state(),
    HeartbeatMsg(**HEADER, role="operator"),
]


def _raw(d: dict, secret: bytes = SECRET) -> bytes:
    """Sign a hand-made message dict exactly as the protocol says."""
    text = json.dumps(d)
    return json.dumps({"msg": text, "mac": mac(secret, text)}).encode()


@pytest.mark.parametrize("msg", EXAMPLES, ids=lambda m: m.TYPE)
def test_round_trip(msg):
    back = decode(encode(msg, SECRET), SECRET)
    assert back == msg
    assert back.flags == ()


def test_every_type_has_an_example_and_a_key():
    assert {m.TYPE for m in EXAMPLES} == set(MESSAGE_TYPES)
    keys = KeySpace("tiny")
    for t in MESSAGE_TYPES:
        k = keys.key(t, role="operator")
        assert k.startswith("puppet/@v1/tiny/") and keys.type_of(k) == t


def _reject(payload: bytes, secret: bytes = SECRET) -> str:
    with pytest.raises(Rejected) as e:
        decode(payload, secret)
    return e.value.reason


def _good() -> dict:
    return EXAMPLES[0].to_dict()


def test_garbage_is_not_json():
    assert _reject(b"\xff\xfe\x00binary") == "not_json"
    assert _reject(b"{not json") == "not_json"
    assert _reject(_raw({**_good(), "t": math.nan})) == "non_finite"  # signed, but NaN
    assert _reject(b'{"msg": "x", "mac": NaN}') == "non_finite"
    assert _reject(b'{"msg": "\\ud800", "mac": "00"}') == "not_json"  # lone surrogate


def test_envelope_and_mac():
    assert _reject(b'{"mac": "00"}') == "bad_envelope"
    assert _reject(b"[1, 2]") == "bad_envelope"
    assert _reject(_raw(_good(), secret=b"another-secret-9876543")) == "unauthenticated"
    unsigned = json.dumps({"msg": json.dumps(_good())}).encode()
    assert _reject(unsigned) == "unauthenticated"
    non_ascii = json.dumps({"msg": json.dumps(_good()), "mac": "é" * 64}).encode()
    assert _reject(non_ascii) == "unauthenticated"
    # A valid MAC over a tampered text does not verify.
    text = json.dumps(_good())
    tampered = json.dumps({"msg": text.replace('"walk"', '"stand"', 1), "mac": mac(SECRET, text)})
    assert _reject(tampered.encode()) == "unauthenticated"


@pytest.mark.parametrize("change, reason", [
    ({"version": 2}, "wrong_version"),
    ({"version": True}, "wrong_version"),
    ({"type": "teleport"}, "unknown_type"),
    ({"seq": -1}, "bad_field"),
    ({"seq": 1.5}, "bad_field"),
    ({"t": "now"}, "bad_field"),
    ({"t": 1e999}, "non_finite"),
    ({"robot": "a/b"}, "bad_field"),
    ({"mode": "fly"}, "bad_field"),
    ({"mode": "episodic"}, "missing_field"),
    ({"colour": 1}, "bad_field"),
    ({"motion_stop": 1}, "bad_field"),
])
def test_bad_fields(change, reason):
    d = {**_good(), **change}
    assert _reject(_raw(d)) == reason


@pytest.mark.parametrize("field", ["type", "seq", "t", "sender", "robot", "mode", "stand"])
def test_missing_field(field):
    d = _good()
    del d[field]
    expected = {"type": "unknown_type"}.get(field, "missing_field")
    assert _reject(_raw(d)) == expected


def test_missing_command_component_and_non_finite_command():
    d = _good()
    del d["walk"]["vx"]
    assert _reject(_raw(d)) == "missing_field"
    d = _good()
    d["walk"]["vx"] = 1e400  # json.dumps writes Infinity; the parser refuses it
    assert _reject(_raw(d)) == "non_finite"


def test_out_of_range_commands_are_flagged_not_dropped():
    d = _good()
    d["walk"]["vx"] = 5.0
    d["stand"]["torso_height"] = 0.1
    msg = decode(_raw(d), SECRET)
    assert set(msg.flags) == {"walk.vx", "stand.torso_height"}
    assert msg.walk.vx == 5.0  # delivered as sent; the onboard side clamps
    assert msg.walk.clamped().vx == WalkCommand.RANGES["vx"].upper


def test_input_frame_checks():
    base = EXAMPLES[6].to_dict()
    frame = base["frame"]
    msg = decode(_raw(base), SECRET)
    assert msg.to_frame().pressed("paddle3")
    assert msg.to_frame().touches[0].quadrant() == "lower_left"
    flagged = decode(_raw({**base, "frame": {**frame, "axes": {"leftx": 1.5, "lefttrigger": -0.1},
                                             "touches": [[0, 0, 1.2, 0.5, 1.0]]}}), SECRET)
    assert set(flagged.flags) == {"frame.axes.leftx", "frame.axes.lefttrigger",
                                  "frame.touches[0].x"}
    for bad in ({"buttons": "a"}, {"buttons": [1]}, {"axes": {"leftx": "left"}},
                {"axes": {"leftx": True}}, {"touches": [[0, 0, 0.5]]}, {"t": "soon"}):
        assert _reject(_raw({**base, "frame": {**frame, **bad}})) == "bad_field", bad
    no_t = {k: x for k, x in frame.items() if k != "t"}
    assert _reject(_raw({**base, "frame": no_t})) == "bad_field"
    assert _reject(_raw({**base, "frame": []})) == "bad_field"
    assert _reject(_raw({**base, "frame": {**frame, "axes": {"leftx": math.inf}}})) == "non_finite"


def test_state_arrays_have_the_robot_length():
    d = _state().to_dict()
    d["q"] = d["q"][:-1]
    assert _reject(_raw(d)) == "bad_field"


def test_audio_and_cue_requirements():
    a = EXAMPLES[3].to_dict()
    assert _reject(_raw({**a, "clip": None})) == "missing_field"
    assert _reject(_raw({**a, "action": "level", "level": None})) == "missing_field"
    assert decode(_raw({**a, "gain": 3.0}), SECRET).flags == ("gain",)
    c = EXAMPLES[7].to_dict()
    assert _reject(_raw({**c, "cue": "episodic", "name": None})) == "missing_field"
    assert _reject(_raw({**c, "duration": 0})) == "bad_field"
    assert decode(_raw({**c, "vx": 2.0}), SECRET).flags == ("vx",)


def test_minimal_cue_uses_defaults():
    d = {"type": "cue", "version": 1, "robot": "tiny", "sender": "me", "seq": 0, "t": 0.0,
         "cue": "motion_stop"}
    msg = decode(_raw(d), SECRET)
    assert isinstance(msg, CueMsg) and msg.cue == "motion_stop" and msg.duration is None


def test_encode_refuses_non_finite():
    with pytest.raises(ValueError):
        encode(PolicyMsg(**HEADER, walk=WalkCommand(vx=math.nan)), SECRET)


def test_drop_reasons_are_documented():
    doc = open("docs/protocol.md", encoding="utf-8").read()
    for reason in DROP_REASONS:
        assert f"`{reason}`" in doc, reason


@settings(max_examples=300, deadline=None)
@given(st.one_of(st.binary(max_size=200),
                 st.recursive(st.none() | st.booleans() | st.floats() | st.text(max_size=8),
                              lambda c: st.lists(c, max_size=4)
                              | st.dictionaries(st.text(max_size=6), c, max_size=4),
                              max_leaves=12).map(lambda x: _raw(x) if isinstance(x, dict)
                                                 else json.dumps(x).encode())))
def test_anything_either_decodes_or_is_rejected_with_a_known_reason(payload):
    try:
        decode(payload, SECRET)
    except Rejected as r:
        assert r.reason in DROP_REASONS


@settings(max_examples=200, deadline=None)
@given(st.sampled_from(EXAMPLES), st.sampled_from(sorted(_good())), st.one_of(
    st.none(), st.booleans(), st.integers(), st.floats(), st.text(max_size=5),
    st.lists(st.floats(), max_size=3)))
def test_mutated_fields_never_escape_as_other_errors(msg, field, value):
    d = msg.to_dict()
    d[field] = value
    try:
        decode(_raw(d), SECRET)
    except Rejected as r:
        assert r.reason in DROP_REASONS


@pytest.mark.parametrize("prefix, cls", [("stand", StandCommand), ("walk", WalkCommand),
                                         ("show", ShowCommand)])
def test_documented_ranges_match_the_command_types(prefix, cls):
    rows = {}
    for line in open("docs/protocol.md", encoding="utf-8"):
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if len(cells) == 5 and cells[0].startswith(prefix + "."):
            rows[cells[0]] = tuple(float(c) for c in cells[2:])
    assert set(rows) == {f"{prefix}.{n}" for n in cls.names()}
    for n in cls.names():
        r = cls.RANGES[n]
        assert rows[f"{prefix}.{n}"] == (r.lower, r.upper, r.default), n
