"""Record a session, replay the show file: the command stream is identical, tick for tick."""

import random

import pytest

from puppet.animation.engine import AnimationEngine
from puppet.animation.library import ClipLibrary
from puppet.clock import SimClock
from puppet.input.frame import InputFrame, Touch
from puppet.input.mapping import load_mapping
from puppet.model import load_model
from puppet.operator.outbox import ROBOT_ON, Outbox
from puppet.operator.status import reported_mode
from puppet.policy.library import PolicyLibrary
from puppet.show.cues import CueDriver
from puppet.show.format import AudioCue, ClipCue, ShowOverride, WalkCue, load_show
from puppet.show.player import ShowOperator, play
from puppet.show.recorder import Recorder

DT = 0.02


@pytest.fixture(scope="module")
def model():
    return load_model()


@pytest.fixture(scope="module")
def clips():
    return ClipLibrary.load()


def session_frames(seconds: float, seed: int = 3) -> list[InputFrame]:
    """A puppeteer's controls: mapped taps and long presses, sticks, a trigger, a trackpad touch,
    and an unmapped key (which the recording leaves out)."""
    rng = random.Random(seed)
    n = int(round(seconds / DT))
    presses: list[tuple[int, int, str, str]] = []  # start, end, kind, name
    for start, name, kind in ((10, "a", "b"), (40, "paddle1", "p"), (90, "paddle2", "p"),
                              (150, "leftshoulder", "b"), (200, "dpup", "b")):
        presses.append((start, start + rng.choice((3, 5, 40)), kind, name))
    frames = []
    for k in range(n):
        buttons = {name for s, e, kind, name in presses if kind == "b" and s <= k < e}
        paddles = {name for s, e, kind, name in presses if kind == "p" and s <= k < e}
        axes = {}
        if 60 <= k < 140:
            axes["rightx"] = round(0.9 * rng.uniform(-1, 1), 3)
            axes["lefty"] = 0.5
        if 160 <= k < 180:
            axes["righttrigger"] = 0.7
        touches = (Touch(1, 0, 0.8, 0.2),) if 120 <= k < 123 else ()
        frames.append(InputFrame(t=k * DT, axes=axes, buttons=frozenset(buttons | {"key_q"}),
                                 paddles=frozenset(paddles), touches=touches, source="gamepad"))
    return frames


CUES = {30: ClipCue("scan"), 100: WalkCue(0.2, 0.0, 0.4, 1.0), 130: AudioCue("happy", 0.7),
        170: ShowOverride((("lamp", 0.5),), 0.6)}


def stream(sent, audio) -> tuple:
    """What goes to the onboard side in one tick, header-free (messages compare by value)."""
    return (sent.policy, sent.show, sent.audio, audio)


def test_record_then_replay_gives_the_same_commands_engine_only(tmp_path, model, clips):
    mapping = load_mapping("steamdeck")
    engine = AnimationEngine(mapping, clips, model=model)
    driver, outbox, recorder = CueDriver(engine), Outbox(), Recorder(mapping, name="rec")
    live = []
    for k, frame in enumerate(session_frames(5.0)):
        t = k * DT
        if k in CUES:
            driver.submit(CUES[k], t)
            recorder.cue(CUES[k], t)
        recorder.record(frame, t)
        tick = driver.tick(frame, t, "stand")
        live.append(stream(outbox.step(tick.output, (ROBOT_ON,) if k == 0 else ()), tick.audio))
    path = recorder.save(tmp_path / "rec.yaml")
    assert "key_q" not in path.read_text()

    show = load_show(path)
    operator = ShowOperator(show, clips, model)
    replay = []
    for k in range(len(live)):
        op = operator.step(k * DT, "stand")
        replay.append(stream(op.sent, op.driver.audio))
    assert replay == live
    # The session did things: clips, requests, a walk velocity, audio, the lamp override.
    assert any(s[0].walk.vx == 0.2 for s in live) and any(s[3] for s in live)
    assert any(s[1].show.lamp == 0.5 for s in live)
    assert len({s[0].stand for s in live}) > 50


def test_record_then_replay_through_the_onboard_loop_and_twin(tmp_path, model, clips):
    from puppet.onboard.loop import OnboardLoop
    from puppet.onboard.ports import LocalPort
    from puppet.onboard.twin import MujocoTwin

    mapping = load_mapping("steamdeck")
    clock = SimClock()
    port = LocalPort(clock, keep=2)
    policies = PolicyLibrary.load()
    loop = OnboardLoop(MujocoTwin(model, seed=0), policies, port, clock)
    engine = AnimationEngine(mapping, clips, model=model)
    driver, outbox, recorder = CueDriver(engine), Outbox(), Recorder(mapping)
    live, live_policies = [], []
    for k, frame in enumerate(session_frames(3.0, seed=5)):
        t = k * DT
        state = loop.last_state_msg
        if k in CUES:
            driver.submit(CUES[k], t)
            recorder.cue(CUES[k], t)
        recorder.record(frame, t)
        tick = driver.tick(frame, t, reported_mode(state.policy if state else None))
        sent = outbox.step(tick.output, (ROBOT_ON,) if k == 0 else ())
        for msg in (*sent.all(), *tick.audio):
            port.send(msg)
        loop.tick()
        live.append(stream(sent, tick.audio))
        live_policies.append(loop.last_state_msg.policy)
    path = recorder.save(tmp_path / "rec.yaml")

    replay, replay_policies = [], []

    def collect(op, state):
        replay.append(stream(op.sent, op.driver.audio))
        replay_policies.append(state.policy)

    report = play(load_show(path), policies=policies, seed=0, on_tick=collect)
    assert replay[:len(live)] == live
    assert replay_policies[:len(live)] == live_policies
    assert report["ticks"] >= len(live)
