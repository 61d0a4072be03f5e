"""The lossy link (puppet/transport/faults.py): seeded decisions, and real Zenoh on loopback
between two sessions, one of them lossy: drops, delays, duplicates and reordering reach the
real receiver, which drops stale copies and counts them. Ports 178xx."""

from __future__ import annotations

import time

import pytest

from puppet.transport.faults import (FAULTS_ENV, FaultModel, FaultSpec, FaultSpecError,
                                       LossySession, message_type, wrap_from_env)
from puppet.robot import ROBOT
from puppet.transport import (HeartbeatMsg, Inbox, KeySpace, Link, PolicyMsg, SessionConfig,
                              StateMsg, open_session)
from support import wait_for

SECRET = b"lossy-link-test-secret-000123"




def test_spec_parses_every_field_and_names_bad_ones():
    spec = FaultSpec.parse("drop=0.1, delay=0.03,jitter=0.01,dup=0.2,reorder=0.05,hold=0.1,"
                           "outage=2+1.5,types=policy|heartbeat,seed=7")
    assert spec == FaultSpec(drop=0.1, delay=0.03, jitter=0.01, duplicate=0.2, reorder=0.05,
                             hold=0.1, outage=(2.0, 1.5), types=("policy", "heartbeat"), seed=7)
    assert spec.active and not FaultSpec().active
    with pytest.raises(FaultSpecError, match="PUPPET_LINK_FAULTS.*'lose=0.1'.*valid:.*drop"):
        FaultSpec.parse("lose=0.1")
    with pytest.raises(FaultSpecError, match="field delay: cannot read 'soon'"):
        FaultSpec.parse("delay=soon")
    with pytest.raises(FaultSpecError, match="drop must be a probability"):
        FaultSpec.parse("drop=1.5")
    with pytest.raises(FaultSpecError, match="outage"):
        FaultSpec(outage=(1.0, 0.0))


def test_decisions_are_seeded_and_match_the_probabilities():
    spec = FaultSpec(drop=0.2, duplicate=0.1, reorder=0.1, delay=0.01, jitter=0.02, seed=3)
    a = [FaultModel(spec).decide(0.0)]
    m1, m2 = FaultModel(spec), FaultModel(spec)
    d1 = [m1.decide(0.0) for _ in range(4000)]
    d2 = [m2.decide(0.0) for _ in range(4000)]
    assert d1 == d2 and a[0] == d1[0]
    dropped = sum(d.dropped for d in d1) / len(d1)
    dup = sum(len(d.delays) == 2 for d in d1) / len(d1)
    assert dropped == pytest.approx(0.2, abs=0.03)
    assert dup == pytest.approx(0.8 * 0.1, abs=0.02)
    kept = [d for d in d1 if not d.dropped]
    normal = [d.delays[0] for d in kept if not d.reordered]
    held = [d.delays[0] for d in kept if d.reordered]
    assert min(normal) >= 0.01 and max(normal) <= 0.03
    assert min(held) >= 0.01 + 0.05 and max(held) <= 0.03 + 0.05
    assert m1.snapshot()["sent"] == 4000 and m1.snapshot()["dropped"] == sum(d.dropped for d in d1)
    # Turning one fault on does not change which messages another one hits.
    m3 = FaultModel(FaultSpec(drop=0.2, seed=3))
    assert [m3.decide(0.0).dropped for _ in range(4000)] == [d.dropped for d in d1]


def test_outage_drops_everything_inside_its_window_only():
    m = FaultModel(FaultSpec(outage=(1.0, 0.5)))
    assert not m.decide(0.99).dropped
    assert m.decide(1.0).dropped and m.decide(1.49).dropped
    assert not m.decide(1.5).dropped
    assert m.snapshot()["outage_dropped"] == 2


def test_message_type_of_a_key_and_the_types_filter():
    keys = KeySpace("lossy")
    assert message_type(keys.key("policy")) == "policy"
    assert message_type(keys.key("heartbeat", role="onboard")) == "heartbeat"
    assert message_type("some/other/key") is None
    m = FaultModel(FaultSpec(drop=1.0, types=("policy",)))
    assert m.affects(keys.key("policy")) and not m.affects(keys.key("state"))


def test_environment_switches_it_on_and_off():
    inner = object()
    assert wrap_from_env(inner, {}) is inner
    assert wrap_from_env(inner, {FAULTS_ENV: "drop=0"}) is inner
    with pytest.raises(FaultSpecError):
        wrap_from_env(inner, {FAULTS_ENV: "drop=x"})


def valid_state() -> StateMsg:
    j = ROBOT.num_joints
    return StateMsg(policy="stand", q=tuple(ROBOT.nominal), qdot=(0.0,) * j,
                    q_des=tuple(ROBOT.nominal), tau=(0.0,) * j, tau_limit=(20.0,) * j,
                    motor_temp=(40.0,) * j, battery_v=38.0, link={})


class Pair:
    """An operator Link on a lossy session and an onboard Link on a plain one, on loopback."""

    def __init__(self, port: int, spec: FaultSpec, robot: str = "lossy") -> None:
        endpoint = f"tcp/127.0.0.1:{port}"
        self.inbox = Inbox(maxlen=100000)
        self.onboard = Link(open_session(SessionConfig.onboard(endpoint)), KeySpace(robot),
                            "onboard", SECRET, self.inbox)
        self.lossy = LossySession(open_session(SessionConfig.operator(endpoint)), spec)
        self.operator = Link(self.lossy, KeySpace(robot), "operator", SECRET, Inbox())
        assert wait_for(lambda: self.operator.presence.is_present("onboard"))
        # Connected both ways: a message sent now arrives.
        assert wait_for(lambda: self._probe())

    def _probe(self) -> bool:
        self.operator.put(HeartbeatMsg())
        time.sleep(0.02)
        return len(self.inbox.drain()) > 0

    def send(self, n: int, period: float = 0.002) -> list:
        sent = []
        for i in range(n):
            sent.append(self.operator.put(PolicyMsg(mode="stand")))
            time.sleep(period)
        return sent

    def close(self) -> None:
        self.operator.close(session=True)
        self.onboard.close(session=True)


def test_drops_duplicates_and_reordering_over_real_zenoh():
    spec = FaultSpec(drop=0.2, duplicate=0.2, reorder=0.1, hold=0.01, types=("policy",), seed=11)
    pair = Pair(17801, spec)
    try:
        base = pair.onboard.stats.snapshot(time.time()).received
        sent = pair.send(600)
        model = pair.lossy.model
        assert wait_for(lambda: pair.onboard.stats.snapshot(time.time()).received - base
                        + pair.onboard.stats.snapshot(time.time()).drops.get("stale_seq", 0)
                        >= model.snapshot()["passed"] + model.snapshot()["duplicated"] - 1)
        time.sleep(0.1)
        got = [m for m in pair.inbox.drain() if isinstance(m, PolicyMsg)]
        counts = model.snapshot()
        snap = pair.onboard.stats.snapshot(time.time())
    finally:
        pair.close()
    assert counts["sent"] == len(sent) == 600
    assert counts["dropped"] == pytest.approx(120, abs=35)
    # What arrived is strictly increasing in seq: copies and overtaken messages never reach
    # the handler; the receiver counts each as a stale_seq drop.
    seqs = [m.seq for m in got]
    assert seqs == sorted(set(seqs))
    stale = snap.drops.get("stale_seq", 0)
    assert stale >= counts["duplicated"]  # every second copy, and some overtaken originals
    assert len(got) + stale == counts["passed"] + counts["duplicated"]
    lost = {m.seq for m in sent} - set(seqs)
    assert len(lost) >= counts["dropped"]


def test_delay_shows_in_the_receivers_latency():
    pair = Pair(17802, FaultSpec(delay=0.04, jitter=0.01, types=("policy",)))
    try:
        time.sleep(1.0)  # the probe's messages leave the 1 s statistics window
        pair.send(40, period=0.01)
        time.sleep(0.15)
        snap = pair.onboard.stats.snapshot(time.time())
    finally:
        pair.close()
    assert snap.latency_ms_mean is not None
    assert 40.0 <= snap.latency_ms_mean <= 80.0  # 40-50 ms added, plus loopback
    assert snap.drops.get("stale_seq", 0) <= 5  # jitter of 10 ms at 100 Hz rarely reorders


def test_outage_then_recovery_over_real_zenoh():
    spec = FaultSpec(outage=(0.0, 0.3), types=("policy",))
    pair = Pair(17803, spec)
    try:
        # The pair's probe took some of the outage; send through the rest of it and after.
        t_open = pair.lossy.opened
        sent = []
        while time.monotonic() - t_open < 0.6:
            sent.append((time.monotonic() - t_open, pair.operator.put(PolicyMsg())))
            time.sleep(0.005)
        time.sleep(0.1)
        got = {m.seq for m in pair.inbox.drain() if isinstance(m, PolicyMsg)}
    finally:
        pair.close()
    inside = [m.seq for t, m in sent if t < 0.29]
    after = [m.seq for t, m in sent if t > 0.31]
    assert inside and after
    assert not got & set(inside)
    assert set(after) <= got


def test_state_telemetry_from_a_lossy_onboard_side():
    """The faults apply to whichever side's session is wrapped (here the onboard's)."""
    endpoint = "tcp/127.0.0.1:17804"
    lossy = LossySession(open_session(SessionConfig.onboard(endpoint)),
                         FaultSpec(drop=0.5, types=("state",), seed=2))
    onboard = Link(lossy, KeySpace("lossy"), "onboard", SECRET, Inbox())
    inbox = Inbox(maxlen=10000)
    op = Link(open_session(SessionConfig.operator(endpoint)), KeySpace("lossy"), "operator",
              SECRET, inbox)
    try:
        assert wait_for(lambda: op.presence.is_present("onboard"))
        time.sleep(0.3)
        for _ in range(300):
            onboard.put(valid_state())
            time.sleep(0.002)
        time.sleep(0.2)
        n = len([m for m in inbox.drain() if isinstance(m, StateMsg)])
    finally:
        op.close(session=True)
        onboard.close(session=True)
    assert n == lossy.model.snapshot()["passed"]
    assert n == pytest.approx(150, abs=35)


def _delivered_flags(button: str, flag: str, presses: int = 200) -> float:
    """Fraction of screen presses whose one-shot flags all cross a link dropping 20 %."""
    from puppet.animation.engine import AnimationEngine
    from puppet.animation.library import ClipLibrary
    from puppet.input.frame import InputFrame
    from puppet.input.mapping import load_mapping
    from puppet.operator.outbox import Outbox

    engine = AnimationEngine(load_mapping("steamdeck"), ClipLibrary.load())
    link = FaultModel(FaultSpec(drop=0.2, seed=1))
    ok, t = 0, 0.0
    for _ in range(presses):
        outbox, got, wanted = Outbox(), set(), set()
        for k in range(10):
            out = engine.tick(InputFrame(t), t, "startup")
            sent = outbox.step(out, (button,) if k == 0 else (), now=t, policy="motion_stop",
                               q=tuple(ROBOT.nominal))
            t += 0.02
            msg = sent.policy
            for f in flag.split("+"):
                if getattr(msg, f):
                    wanted.add(f)
                    if not link.decide(t).dropped:
                        got.add(f)
        ok += wanted == got == set(flag.split("+"))
    return ok / presses


@pytest.mark.parametrize("button,flags", [("robot_off", "motion_stop"),
                                          ("robot_on", "home+resume")])
def test_screen_requests_survive_a_lossy_link(button, flags):
    assert _delivered_flags(button, flags) >= 0.99
