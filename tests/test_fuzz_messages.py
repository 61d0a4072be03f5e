"""Fuzzing the wire protocol (puppet/transport, docs/protocol.md) with hypothesis.

Properties, for every message type:

* a valid message round-trips: ``decode(encode(m)) == m``, with no flags when every
  command value is inside its declared range, and exactly the out-of-range fields flagged
  otherwise (flagged messages are delivered, never dropped);
* ``decode`` of anything -- random bytes, any signed JSON, a valid message with fields
  removed, replaced or added, a tampered MAC -- either returns a message that itself
  round-trips, or raises ``Rejected`` with one of ``DROP_REASONS``; nothing else escapes;
* through real Zenoh on loopback, every payload sent is either delivered or counted
  under a drop reason, never ``internal_error`` or ``handler_error``, and the link lives on.
"""

from __future__ import annotations

import itertools
import json
import time
from dataclasses import replace

import pytest
from hypothesis import example, given
from hypothesis import strategies as st
from support import wait_for
from test_fuzz_common import (DEEP, FUZZ, FUZZ_FEW, HUGE_INT, deep_list, finite_json, json_values,
                              mutations, names)

from puppet.control.commands import ShowCommand, StandCommand, WalkCommand
from puppet.input.frame import AXES, BUTTONS, PADDLES, InputFrame, Touch
from puppet.robot import ROBOT
from puppet.transport import (DROP_REASONS, AudioMsg, CueMsg, HeartbeatMsg, Inbox, InputMsg,
                              KeySpace, Link, Message, PolicyMsg, Rejected, SessionConfig, ShowMsg,
                              StateMsg, open_session)
from puppet.transport.codec import decode, encode, mac
from puppet.transport.keys import ROLES
from puppet.transport.messages import AUDIO_ACTIONS, AUDIO_LEVELS, CUES, GAIN_RANGE, POLICY_MODES

SECRET = b"fuzz-pair-secret-000001"
PORT = 17291
_senders = itertools.count()

# -- valid messages ----------------------------------------------------------------------------
finite = st.floats(allow_nan=False, allow_infinity=False)
robots = st.from_regex(r"\A[A-Za-z0-9_][A-Za-z0-9_.-]{0,63}\Z")


def in_range(r) -> st.SearchStrategy[float]:
    return st.floats(r.lower, r.upper)


def vectors(cls, wide: bool = False) -> st.SearchStrategy:
    """Command dataclasses with every field in its range (``wide``: any finite value)."""
    return st.builds(cls, *[finite if wide else in_range(cls.RANGES[n]) for n in cls.names()])


def headers() -> dict:
    return dict(seq=st.integers(0, 2 ** 63), t=finite, sender=names, robot=robots)


@st.composite
def policy_msgs(draw, wide: bool = False) -> PolicyMsg:
    mode = draw(st.sampled_from(POLICY_MODES))
    motion = draw(names) if mode == "episodic" else draw(st.none() | names)
    return draw(st.builds(PolicyMsg, mode=st.just(mode), motion=st.just(motion),
                          stand=vectors(StandCommand, wide), walk=vectors(WalkCommand, wide),
                          motion_stop=st.booleans(), home=st.booleans(), resume=st.booleans(),
                          **headers()))


@st.composite
def audio_msgs(draw, wide: bool = False) -> AudioMsg:
    action = draw(st.sampled_from(AUDIO_ACTIONS))
    clip = draw(names) if action == "play" else draw(st.none() | names)
    level = draw(st.sampled_from(AUDIO_LEVELS)) if action == "level" else \
        draw(st.none() | st.sampled_from(AUDIO_LEVELS))
    gain = draw(finite if wide else in_range(GAIN_RANGE))
    return draw(st.builds(AudioMsg, action=st.just(action), clip=st.just(clip),
                          level=st.just(level), gain=st.just(gain), **headers()))


@st.composite
def cue_msgs(draw, wide: bool = False) -> CueMsg:
    cue = draw(st.sampled_from(CUES))
    name = draw(names) if cue in ("clip", "episodic", "audio") else draw(st.none() | names)
    vel = {n: draw(finite if wide else in_range(WalkCommand.RANGES[n]))
           for n in ("vx", "vy", "yaw_rate")}
    duration = draw(st.none() | st.floats(1e-6, 1e6))
    gain = draw(finite if wide else in_range(GAIN_RANGE))
    return draw(st.builds(CueMsg, cue=st.just(cue), name=st.just(name), duration=st.just(duration),
                          gain=st.just(gain), **{k: st.just(x) for k, x in vel.items()},
                          **headers()))


def frames(wide: bool = False) -> st.SearchStrategy[InputFrame]:
    unit, pos = (finite, finite) if wide else (st.floats(-1, 1), st.floats(0, 1))
    axes = st.fixed_dictionaries({}, optional={
        a: (pos if a.endswith("trigger") else unit) for a in AXES})
    touch = st.builds(Touch, st.integers(0, 1), st.integers(0, 9), pos, pos, pos)
    return st.builds(InputFrame, t=finite, axes=axes,
                     buttons=st.frozensets(st.sampled_from(BUTTONS)),
                     paddles=st.frozensets(st.sampled_from(PADDLES)),
                     touches=st.lists(touch, max_size=3).map(tuple), connected=st.booleans(),
                     source=st.sampled_from(("gamepad", "keyboard", "remote", "")))


def joint_arrays() -> st.SearchStrategy:
    return st.lists(finite, min_size=ROBOT.num_joints, max_size=ROBOT.num_joints).map(tuple)


state_msgs = st.builds(StateMsg, policy=names, phase=st.none() | st.floats(0, 1),
                       path_frame=st.tuples(finite, finite, finite), q=joint_arrays(),
                       qdot=joint_arrays(), q_des=joint_arrays(), tau=joint_arrays(),
                       tau_limit=joint_arrays(), motor_temp=joint_arrays(), battery_v=finite,
                       link=st.dictionaries(names, finite_json, max_size=4),
                       faults=st.lists(names, max_size=3).map(tuple), **headers())


def messages(wide: bool = False) -> st.SearchStrategy[Message]:
    """Any protocol message; ``wide`` lets command values leave their declared ranges."""
    return st.one_of(
        policy_msgs(wide),
        st.builds(ShowMsg, show=vectors(ShowCommand, wide), **headers()),
        audio_msgs(wide),
        st.builds(InputMsg, frame=frames(wide).map(InputFrame.to_dict), **headers()),
        cue_msgs(wide),
        state_msgs,
        st.builds(HeartbeatMsg, role=st.sampled_from(ROLES), **headers()),
    )


def out_of_range(msg: Message) -> set[str]:
    """The dotted names of the command values of ``msg`` outside their declared ranges."""
    out: set[str] = set()

    def check(prefix: str, cmd) -> None:
        for n in cmd.names():
            r, x = cmd.RANGES[n], getattr(cmd, n)
            if not r.lower <= x <= r.upper:
                out.add(f"{prefix}{n}")

    if isinstance(msg, PolicyMsg):
        check("stand.", msg.stand)
        check("walk.", msg.walk)
    elif isinstance(msg, ShowMsg):
        check("show.", msg.show)
    elif isinstance(msg, (AudioMsg, CueMsg)):
        if not GAIN_RANGE.lower <= msg.gain <= GAIN_RANGE.upper:
            out.add("gain")
        if isinstance(msg, CueMsg):
            for n in ("vx", "vy", "yaw_rate"):
                r = WalkCommand.RANGES[n]
                if not r.lower <= getattr(msg, n) <= r.upper:
                    out.add(n)
    elif isinstance(msg, InputMsg):
        frame = msg.to_frame()
        for a, x in frame.axes.items():
            lo = 0.0 if a.endswith("trigger") else -1.0
            if not lo <= x <= 1.0:
                out.add(f"frame.axes.{a}")
        for i, tc in enumerate(frame.touches):
            out |= {f"frame.touches[{i}].{k}" for k in ("x", "y", "pressure")
                    if not 0.0 <= getattr(tc, k) <= 1.0}
    return out


def signed(obj_or_text) -> bytes:
    """An envelope with a correct MAC around a message object (or raw message text)."""
    text = obj_or_text if isinstance(obj_or_text, str) else json.dumps(obj_or_text)
    return json.dumps({"msg": text, "mac": mac(SECRET, text)}).encode()


def decode_or_reason(payload: bytes, *, again: bool = True) -> Message | str:
    """The decoded message, or the drop reason. Any other exception fails the test.
    ``again``: also check that an accepted message encodes and decodes to itself."""
    try:
        msg = decode(payload, SECRET)
    except Rejected as r:
        assert r.reason in DROP_REASONS
        return r.reason
    if again:
        assert decode(encode(msg, SECRET), SECRET) == msg
    return msg


# -- properties --------------------------------------------------------------------------------
@FUZZ
@given(messages())
def test_a_valid_message_round_trips_unflagged(msg):
    got = decode(encode(msg, SECRET), SECRET)
    assert got == msg and type(got) is type(msg)
    assert got.flags == ()


@FUZZ
@given(messages(wide=True))
def test_out_of_range_values_are_flagged_not_dropped(msg):
    got = decode(encode(msg, SECRET), SECRET)
    assert got == msg
    assert set(got.flags) == out_of_range(msg)


@FUZZ
@given(st.binary(max_size=200))
@example(b"")
@example(b"\xff\xfe")
@example(deep_list().encode())
def test_random_bytes_are_a_drop_reason(payload):
    assert decode_or_reason(payload) in DROP_REASONS


@FUZZ
@given(json_values)
@example({"type": "heartbeat", "version": 1, "robot": "r", "sender": "s", "seq": 0,
          "t": HUGE_INT, "role": "operator"})
@example({"type": "input", "version": 1, "robot": "r", "sender": "s", "seq": 0, "t": 0.0,
          "frame": {"t": HUGE_INT}})
@example({"type": "input", "version": 1, "robot": "r", "sender": "s", "seq": 0, "t": 0.0,
          "frame": {"t": 0.0, "axes": {"leftx": HUGE_INT}}})
@example({"type": "state", "version": 1, "robot": "r", "sender": "s", "seq": 0, "t": 0.0,
          "link": {"x": HUGE_INT}})
def test_any_signed_json_decodes_or_is_a_drop_reason(obj):
    decode_or_reason(signed(obj))


@pytest.mark.parametrize("depth", [500, 990, DEEP])
def test_deeply_nested_messages_never_escape_decode(depth):
    """Nesting at the top is refused; inside ``frame`` (whose other members are ignored)
    a message may be accepted; past the recursion limit it is a drop, not a RecursionError."""
    base = {"type": "input", "version": 1, "robot": "r", "sender": "s", "seq": 0, "t": 0.0}
    nest = "[" * depth + "]" * depth
    for text in (nest, json.dumps({**base, "frame": {"t": 0.0}})[:-1] + f', "x": {nest}}}',
                 json.dumps({**base, "frame": {"t": 0.0}})[:-2] + f', "x": {nest}}}}}'):
        got = decode_or_reason(signed(text), again=False)
        assert isinstance(got, InputMsg) or got in DROP_REASONS
    assert decode_or_reason(signed(nest), again=False) in DROP_REASONS


@FUZZ
@given(st.data())
def test_a_mutated_message_decodes_or_is_a_drop_reason(data):
    msg = data.draw(messages(wide=True))
    doc = data.draw(mutations(msg.to_dict(), values=json_values))
    got = decode_or_reason(signed(doc))
    if isinstance(got, Message):
        assert got.TYPE == doc["type"]


@FUZZ
@given(messages(), st.data())
def test_a_required_header_field_missing_is_missing_field(msg, data):
    doc = msg.to_dict()
    name = data.draw(st.sampled_from(("robot", "sender", "seq", "t")))
    del doc[name]
    assert decode_or_reason(signed(doc)) == "missing_field"


@FUZZ
@given(messages(), st.binary(min_size=1, max_size=8))
def test_a_tampered_message_is_unauthenticated(msg, noise):
    payload = json.loads(encode(msg, SECRET))
    text = payload["msg"]
    cut = len(noise) % len(text)
    payload["msg"] = text[:cut] + noise.hex() + text[cut:]
    assert decode_or_reason(json.dumps(payload).encode()) == "unauthenticated"
    assert decode_or_reason(encode(msg, b"another-secret-00000")) == "unauthenticated"


# -- through Zenoh -----------------------------------------------------------------------------
@pytest.fixture(scope="module")
def link():
    """An onboard Link listening on loopback and a raw Zenoh session connected to it."""
    ep = f"tcp/127.0.0.1:{PORT}"
    inbox = Inbox()
    onboard = Link(open_session(SessionConfig.onboard(ep)), KeySpace("fuzz"), "onboard", SECRET,
                   inbox)
    raw = open_session(SessionConfig.operator(ep))
    probe = KeySpace("fuzz").key("heartbeat", role="operator")
    deadline = time.monotonic() + 10
    while onboard.stats.snapshot(time.time()).dropped == 0:  # wait until samples flow
        raw.put(probe, b"warm-up")
        assert time.monotonic() < deadline, "Zenoh loopback did not connect"
        time.sleep(0.02)
    # Probes sent just before the first one landed are still on their way: let them land, or
    # the first example counts them as its own.
    dropped = onboard.stats.snapshot(time.time()).dropped
    while True:
        time.sleep(0.1)
        now = onboard.stats.snapshot(time.time()).dropped
        if now == dropped:
            break
        dropped = now
    yield onboard, inbox, raw
    raw.close()
    onboard.close(session=True)


def counted(stats) -> tuple[int, dict[str, int]]:
    snap = stats.snapshot(time.time())
    return snap.received, snap.drops


@FUZZ_FEW
@given(st.lists(st.one_of(
    messages(wide=True).map(lambda m: ("valid", m)),
    st.binary(max_size=64).map(lambda b: ("bytes", b)),
    json_values.map(lambda v: ("json", v)),
    messages(wide=True).flatmap(lambda m: mutations(m.to_dict(), values=json_values))
    .map(lambda d: ("json", d)),
), min_size=1, max_size=8), st.data())
def test_every_payload_over_zenoh_is_delivered_or_counted(link, items, data):
    onboard, inbox, raw = link
    keys = onboard.keys
    inbox.drain()
    received0, drops0 = counted(onboard.stats)
    sent_valid = []
    for kind, item in items:
        if kind == "valid":  # stamped like a fresh sender would, on its own key
            msg = replace(item, robot="fuzz", sender=f"fuzz-{next(_senders)}", seq=0,
                          **({"role": "operator"} if isinstance(item, HeartbeatMsg) else {}))
            if msg.TYPE == "state":
                payload, key = encode(msg, SECRET), keys.key("policy")  # wrong key: dropped
            else:
                payload, key = encode(msg, SECRET), keys.key(msg.TYPE, role="operator")
                sent_valid.append(msg)
        else:
            payload = item if kind == "bytes" else signed(item)
            key = keys.key(data.draw(st.sampled_from(("policy", "show", "audio", "input", "cue"))))
        raw.put(key, payload)
    deadline = time.monotonic() + 5
    while True:
        received, drops = counted(onboard.stats)
        delta = received - received0 + sum(drops.values()) - sum(drops0.values())
        if delta >= len(items) or time.monotonic() > deadline:
            break
        time.sleep(0.005)
    assert delta == len(items)
    assert drops.get("internal_error", 0) == drops.get("handler_error", 0) == 0
    # The receiver counts a message before its handler runs: wait for the inbox as well.
    got: list = []

    def undelivered() -> list:
        got.extend(inbox.drain())
        return [m for m in sent_valid if not any(g == m for g in got)]

    wait_for(lambda: not undelivered(), timeout=max(0.0, deadline - time.monotonic()))
    missing = undelivered()
    assert not missing, f"valid {missing[0].TYPE} message not delivered"

