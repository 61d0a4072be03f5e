"""The Zenoh transport with real sessions on loopback (one process; see also
test_transport_process.py and test_transport_client.py). Ports 171xx, one per test."""

from __future__ import annotations

import json
import time

import pytest
from puppet.control.commands import WalkCommand
from puppet.transport import (Inbox, KeySpace, Link, LinkStats, PolicyMsg, SessionConfig,
                              ShowMsg, StateMsg, open_session)
from puppet.transport.codec import encode
from puppet.transport.echo import state_message
from puppet.transport.pairing import PairingError, load_secret, write_secret
from puppet.transport.validate import Rejected
from support import wait_for

SECRET = b"pair-secret-for-tests-0001"




class Pair:
    """An onboard and an operator link of one robot, connected on ``port``."""

    def __init__(self, port: int, robot: str = "tiny", secret: bytes = SECRET,
                 operator_secret: bytes | None = None, also_connect: tuple[str, ...] = ()) -> None:
        ep = f"tcp/127.0.0.1:{port}"
        self.keys = KeySpace(robot)
        self.onboard_in, self.operator_in = Inbox(), Inbox()
        self.onboard = Link(open_session(SessionConfig.onboard(ep)), self.keys, "onboard",
                            secret, self.onboard_in)
        self.operator = Link(open_session(SessionConfig(connect=(ep, *also_connect))), self.keys,
                             "operator",
                             operator_secret or secret, self.operator_in)
        assert wait_for(lambda: self.onboard.presence.is_present("operator")
                        and self.operator.presence.is_present("onboard"))

    def close(self) -> None:
        self.operator.close(session=True)
        self.onboard.close(session=True)


@pytest.fixture
def pair(request):
    p = Pair(request.param if hasattr(request, "param") else 17101)
    yield p
    p.close()


@pytest.mark.parametrize("pair", [17101], indirect=True)
def test_commands_in_telemetry_out(pair):
    sent = pair.operator.put(PolicyMsg(mode="walk", walk=WalkCommand(vx=0.4, yaw_rate=0.5)))
    assert sent.seq == 0 and sent.sender.startswith("operator-") and sent.robot == "tiny"
    pair.operator.put(ShowMsg())
    assert wait_for(lambda: len(pair.onboard_in) >= 2)
    got = pair.onboard_in.drain()
    policy = next(m for m in got if isinstance(m, PolicyMsg))
    assert policy == sent
    assert policy.walk.vx == 0.4 and policy.mode == "walk"

    pair.onboard.put(state_message("walk", pair.onboard.stats.snapshot(time.time()).to_dict()))
    assert wait_for(lambda: pair.operator_in.latest("state") is not None)
    state = pair.operator_in.latest("state")
    assert isinstance(state, StateMsg) and state.policy == "walk"
    assert state.link["received"] >= 2
    snap = pair.operator.stats.snapshot(time.time())
    assert snap.received >= 1 and snap.latency_ms_mean is not None and snap.dropped == 0


@pytest.mark.parametrize("pair", [17102], indirect=True)
def test_malformed_messages_are_dropped_and_counted(pair):
    raw = pair.operator.session
    key = pair.keys.key("policy")
    good = PolicyMsg(seq=0, t=time.time(), sender="raw-1", robot="tiny")
    bad_payloads = {
        "not_json": [b"\x00\x01\x02binary", b"{truncated"],
        "bad_envelope": [b'{"hello": 1}'],
        "unauthenticated": [encode(good, b"some-other-secret-xyz")],
        "wrong_key": [encode(ShowMsg(seq=0, t=time.time(), sender="raw-1", robot="tiny"),
                             SECRET)],
        "wrong_robot": [encode(PolicyMsg(seq=1, t=time.time(), sender="raw-1", robot="other"),
                               SECRET)],
    }
    for payloads in bad_payloads.values():
        for p in payloads:
            raw.put(key, p)
    # A duplicate: the same signed message twice -> the second is stale.
    dup = encode(PolicyMsg(seq=7, t=time.time(), sender="raw-2", robot="tiny"), SECRET)
    raw.put(key, dup)
    raw.put(key, dup)
    expected = {k: len(v) for k, v in bad_payloads.items()} | {"stale_seq": 1}
    assert wait_for(lambda: pair.onboard.stats.snapshot(time.time()).drops == expected), \
        pair.onboard.stats.snapshot(time.time()).drops
    accepted = pair.onboard_in.drain()
    assert [(m.sender, m.seq) for m in accepted] == [("raw-2", 7)]
    # The link still works after all that.
    pair.operator.put(PolicyMsg(mode="stand"))
    mine = pair.operator.publisher.sender
    assert wait_for(lambda: pair.onboard_in.latest("policy").sender == mine)


@pytest.mark.parametrize("pair", [17103], indirect=True)
def test_a_failing_handler_is_counted_not_fatal(pair):
    calls = []

    def handler(msg):
        calls.append(msg)
        raise RuntimeError("consumer bug")

    pair.onboard.receiver._handler = handler
    for _ in range(3):
        pair.operator.put(PolicyMsg())
    # The drop is counted after the handler raises, so wait on the count itself.
    assert wait_for(lambda: pair.onboard.stats.snapshot(time.time()).drops.get("handler_error") == 3)
    assert len(calls) == 3
    assert pair.onboard.stats.snapshot(time.time()).drops == {"handler_error": 3}


def test_unpaired_operator_is_ignored():
    p = Pair(17104, operator_secret=b"not-the-robots-secret-42")
    try:
        for _ in range(5):
            p.operator.put(PolicyMsg(mode="walk"))
        p.onboard.put(state_message("stand", {}))
        assert wait_for(lambda: p.onboard.stats.snapshot(time.time()).drops.get(
            "unauthenticated") == 5)
        assert wait_for(lambda: p.operator.stats.snapshot(time.time()).drops.get(
            "unauthenticated") == 1)
        assert p.onboard_in.drain() == [] and p.operator_in.drain() == []
    finally:
        p.close()


def test_two_robots_side_by_side_without_cross_talk():
    """Two robots with their own operators, every operator connected to both robots.

    Both robots share one secret here (a misconfiguration): the namespaced keys
    alone keep the traffic apart, and a message copied onto the other robot's
    key is dropped as wrong_robot.
    """
    secret = b"shared-by-mistake-0123456789"
    a = Pair(17105, robot="alpha", secret=secret, also_connect=("tcp/127.0.0.1:17106",))
    b = Pair(17106, robot="beta", secret=secret, also_connect=("tcp/127.0.0.1:17105",))
    try:
        seen = []  # everything alpha's operator session can hear about any robot's state
        a.operator.session.declare_subscriber("puppet/@v1/*/state",
                                              lambda s: seen.append(str(s.key_expr)))

        def publish_states() -> bool:
            """Both robots publish state until the new subscriber hears both: its declaration
            takes a moment to reach beta's session, longer on a busy machine."""
            a.onboard.put(state_message("walk", {}))
            b.onboard.put(state_message("stand", {}))
            return {"puppet/@v1/alpha/state", "puppet/@v1/beta/state"} <= set(seen)

        assert wait_for(publish_states)
        for _ in range(5):
            a.operator.put(PolicyMsg(mode="walk"))
            b.operator.put(PolicyMsg(mode="stand"))
            a.onboard.put(state_message("walk", {}))
            b.onboard.put(state_message("stand", {}))
        assert wait_for(lambda: a.onboard.stats.snapshot(time.time()).received >= 5)
        assert wait_for(lambda: b.onboard.stats.snapshot(time.time()).received >= 5)
        assert wait_for(lambda: a.operator.stats.snapshot(time.time()).received >= 5)
        time.sleep(0.2)
        assert {m.mode for m in a.onboard_in.drain()} == {"walk"}
        assert {m.mode for m in b.onboard_in.drain()} == {"stand"}
        assert {m.policy for m in a.operator_in.drain() if isinstance(m, StateMsg)} == {"walk"}
        assert {m.policy for m in b.operator_in.drain() if isinstance(m, StateMsg)} == {"stand"}
        # Replay beta's signed command onto alpha's key.
        a.operator.session.put(a.keys.key("policy"), encode(
            PolicyMsg(seq=99, t=time.time(), sender="x", robot="beta"), secret))
        assert wait_for(lambda: a.onboard.stats.snapshot(time.time()).drops == {"wrong_robot": 1})
        assert b.onboard.stats.snapshot(time.time()).drops == {}
        assert a.onboard_in.drain() == []
    finally:
        a.close()
        b.close()


def test_presence_follows_the_peer_session():
    p = Pair(17107)
    try:
        assert p.onboard.presence.is_present("operator")
        p.operator.close(session=True)
        assert wait_for(lambda: not p.onboard.presence.is_present("operator"))
    finally:
        p.onboard.close(session=True)


def test_link_stats_on_an_injected_clock():
    stats = LinkStats(window_s=1.0)
    assert stats.snapshot(0.0).since_last_s is None
    for i in range(50):  # 50 Hz with 5 ms latency
        stats.record(10.0 + i * 0.02, 10.0 + i * 0.02 - 0.005, msg_type="policy")
    stats.record(10.99, 10.98, ("walk.vx",), msg_type="heartbeat")
    stats.drop("not_json")
    snap = stats.snapshot(10.99)
    assert snap.rate_hz == pytest.approx(50.0, abs=1.0)
    assert snap.latency_ms_max == pytest.approx(10.0)
    assert snap.since_last_s == pytest.approx(0.0)
    assert stats.since_last(11.23, "policy") == pytest.approx(11.23 - 10.98)
    assert snap.drops == {"not_json": 1} and snap.flags == {"walk.vx": 1}
    later = stats.snapshot(20.0)
    assert later.rate_hz == 0.0 and later.latency_ms_mean is None
    assert later.since_last_s == pytest.approx(20.0 - 10.99)
    json.dumps(later.to_dict())


def test_session_config(monkeypatch):
    cfg = SessionConfig.onboard("tcp/127.0.0.1:7447").with_env(
        {"PUPPET_ZENOH_LISTEN": "tcp/0.0.0.0:7447, tcp/[::]:7448"})
    assert cfg.listen == ("tcp/0.0.0.0:7447", "tcp/[::]:7448") and not cfg.multicast
    z = SessionConfig.operator().to_zenoh()
    assert json.loads(z.get_json("scouting/multicast/enabled")) is False
    assert json.loads(z.get_json("connect/endpoints")) == ["tcp/127.0.0.1:7447"]
    assert json.loads(z.get_json("mode")) == "peer"
    with pytest.raises(ValueError, match="endpoint"):
        SessionConfig(listen=("localhost",))


def test_keyspace_rejects_bad_robot_names():
    for bad in ("", "a/b", "*", "@v2", "-x", "a b"):
        with pytest.raises(ValueError, match="robot"):
            KeySpace(bad)


def test_a_role_publishes_only_its_own_types():
    session = open_session(SessionConfig())
    try:
        link = Link(session, KeySpace("solo"), "onboard", SECRET, Inbox())
        with pytest.raises(ValueError, match="does not send 'policy'"):
            link.put(PolicyMsg())
        link.close()
    finally:
        session.close()


def test_pairing_secret_sources(tmp_path):
    path = write_secret(tmp_path / "tiny.secret")
    assert (path.stat().st_mode & 0o777) == 0o600
    from_file = load_secret("tiny", {"PUPPET_SECRET_FILE": str(path)})
    assert len(from_file) == 64
    assert load_secret("tiny", {"PUPPET_SECRET": "  sixteen-chars-or-more \n"}) \
        == b"sixteen-chars-or-more"
    with pytest.raises(PairingError, match="at least 16"):
        load_secret("tiny", {"PUPPET_SECRET": "short"})
    with pytest.raises(PairingError, match="already exists"):
        write_secret(path)
    with pytest.raises(PairingError, match="cannot read"):
        load_secret("tiny", {"PUPPET_SECRET_FILE": str(tmp_path / "missing")})


def test_receiver_accept_reports_reasons_directly():
    session = open_session(SessionConfig())
    try:
        link = Link(session, KeySpace("tiny"), "onboard", SECRET, Inbox())
        with pytest.raises(Rejected) as e:
            link.receiver.accept("puppet/@v1/tiny/cmd/policy", b"nope")
        assert e.value.reason == "not_json"
        link.close()
    finally:
        session.close()


def test_zenoh_delete_sample_is_dropped():
    p = Pair(17108)
    try:
        p.operator.session.delete(p.keys.key("policy"))
        assert wait_for(lambda: p.onboard.stats.snapshot(time.time()).drops == {"not_json": 1})
    finally:
        p.close()
