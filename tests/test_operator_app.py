"""The operator app end to end: real pygame (dummy video driver), real Zenoh on loopback.

A test peer plays the onboard side: it listens on a fixed port, receives the
app's signed messages and publishes telemetry. The app ticks on a SimClock so
the tests are quick; Zenoh delivery is real, so each check waits for arrival.
"""

import os
import time

import pygame
import pytest

from puppet.clock import SimClock
from puppet.input.virtual_gamepad import VirtualGamepad
from puppet.operator.app import DT, OperatorApp, OperatorConfig
from puppet.operator.outbox import FLAG_HOLD_TICKS, ROBOT_OFF, ROBOT_ON
from puppet.operator.status import LINK_LOST_S
from puppet.robot import ROBOT
from puppet.transport import (AudioMsg, Inbox, KeySpace, Link, PolicyMsg, SessionConfig, ShowMsg,
                              StateMsg, open_session)

SECRET = b"operator-app-test-secret-0123456789"
ROBOT_NAME = "optest"
J = ROBOT.num_joints


class Peer:
    """The onboard side of the link, for the test."""

    def __init__(self, port: int) -> None:
        self.endpoint = f"tcp/127.0.0.1:{port}"
        self.inbox = Inbox()
        self.link = Link(open_session(SessionConfig.onboard(self.endpoint)), KeySpace(ROBOT_NAME),
                         "onboard", SECRET, self.inbox)
        self.received: list = []

    def take(self) -> list:
        self.received += self.inbox.drain()
        return self.received

    def of_type(self, cls) -> list:
        return [m for m in self.take() if isinstance(m, cls)]

    def state(self, **kw) -> None:
        fields = dict(policy="stand", phase=None, path_frame=(0.0, 0.0, 0.0),
                      q=tuple(ROBOT.nominal), qdot=(0.0,) * J, q_des=tuple(ROBOT.nominal),
                      tau=(1.0,) * J, tau_limit=(20.0,) * J, motor_temp=(41.5,) * J,
                      battery_v=38.2, link={"rate_hz": 50.0, "drops": {}})
        fields.update(kw)
        self.link.put(StateMsg(**fields))

    def close(self) -> None:
        self.link.close(session=True)


def make_app(endpoint: str) -> OperatorApp:
    cfg = OperatorConfig(robot=ROBOT_NAME, endpoint=endpoint, with_twin=False, size=(1280, 800))
    return OperatorApp(cfg, clock=SimClock(), secret=SECRET)


def tick(app: OperatorApp, n: int = 1, pause: float = 0.002) -> None:
    for _ in range(n):
        app.clock.sleep_until(app.clock.now() + DT)
        app.step()
        time.sleep(pause)


def wait_for(app: OperatorApp, cond, timeout: float = 5.0):
    """Tick until ``cond()`` is truthy (real time passes for Zenoh); return its value."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        tick(app)
        value = cond()
        if value:
            return value
        time.sleep(0.01)
    raise AssertionError("condition not met in time")


@pytest.fixture
def running(request):
    """(app, peer) connected: the peer has received the app's first policy messages."""
    port = 17600 + getattr(request, "param", 0)
    peer = Peer(port)
    app = make_app(peer.endpoint)
    try:
        wait_for(app, lambda: peer.of_type(PolicyMsg))
        yield app, peer
    finally:
        app.close()
        peer.close()


def _click(pos) -> None:
    pygame.event.post(pygame.event.Event(pygame.MOUSEBUTTONDOWN, pos=pos, button=1))
    pygame.event.post(pygame.event.Event(pygame.MOUSEBUTTONUP, pos=pos, button=1))


def _key(kind, name) -> None:
    pygame.event.post(pygame.event.Event(kind, key=pygame.key.key_code(name), mod=0, unicode="",
                                         scancode=0))


@pytest.mark.parametrize("running", [1], indirect=True)
def test_robot_off_and_on_buttons_send_the_requests(running):
    app, peer = running
    assert not any(m.motion_stop for m in peer.of_type(PolicyMsg))
    _click(app.layout.buttons[ROBOT_OFF].center)

    def stops() -> list:
        return [m for m in peer.of_type(PolicyMsg) if m.motion_stop]

    wait_for(app, lambda: len(stops()) >= FLAG_HOLD_TICKS)
    tick(app, 3)
    time.sleep(0.05)
    # One request, repeated for FLAG_HOLD_TICKS messages (a lossy link keeps it), then off.
    assert len(stops()) == FLAG_HOLD_TICKS and all(m.mode == "stand" for m in stops())
    # Robot on, with the robot frozen away from the default pose: home first ...
    away = tuple(ROBOT.nominal + 0.3)
    peer.state(policy="motion_stop", q=away)
    wait_for(app, lambda: app.state is not None)
    _click(app.layout.buttons[ROBOT_ON].center)
    wait_for(app, lambda: [m for m in peer.of_type(PolicyMsg) if m.home])
    assert not [m for m in peer.of_type(PolicyMsg) if m.resume]
    # ... then resume once telemetry shows the joints at the default pose.
    peer.state(policy="motion_stop", q=tuple(ROBOT.nominal))
    resumed = wait_for(app, lambda: [m for m in peer.of_type(PolicyMsg) if m.resume])
    assert resumed[0].mode == "stand"
    # A touch (normalised finger position) on ROBOT OFF counts like a click.
    off = app.layout.buttons[ROBOT_OFF]
    pygame.event.post(pygame.event.Event(pygame.FINGERDOWN, x=off.centerx / 1280,
                                         y=off.centery / 800, touch_id=0, finger_id=0,
                                         pressure=1.0, dx=0.0, dy=0.0))
    wait_for(app, lambda: len(stops()) == 2 * FLAG_HOLD_TICKS)


@pytest.mark.parametrize("running", [2], indirect=True)
def test_status_shows_telemetry_then_link_loss(running):
    app, peer = running
    for k in range(5):
        peer.state(policy="walk", phase=0.1 * k, battery_v=37.9, motor_temp=(50.0 + k,) * J,
                   faults=())
    wait_for(app, lambda: app.monitor.received == 5)
    tick(app)
    s = app.status
    assert s.battery_v == 37.9 and s.policy == "walk" and s.mode == "walk"
    assert s.phase == pytest.approx(0.4) and s.hottest.celsius == 54.0
    assert s.link.state in ("good", "poor") and s.link.telemetry_hz > 0
    assert s.onboard_present  # the peer's liveliness token
    assert s.input_source.startswith("keyboard")
    # Telemetry stops: after the loss limit the screen says so and keeps the last values.
    app.clock.sleep_until(app.clock.now() + LINK_LOST_S + 0.2)
    tick(app)
    s = app.status
    assert s.link.state == "lost" and "telemetry_lost" in s.faults
    assert s.mode == "startup" and s.battery_v == 37.9
    # Policy messages keep going out while the link is down (the onboard side decides).
    n = len(peer.of_type(PolicyMsg))
    wait_for(app, lambda: len(peer.of_type(PolicyMsg)) > n)


@pytest.mark.parametrize("running", [3], indirect=True)
def test_keyboard_fallback_without_a_gamepad(running):
    app, peer = running
    assert app.device == "keyboard" and not app.gamepad.connected
    _key(pygame.KEYDOWN, "space")  # keyboard map: motion stop
    tick(app)
    _key(pygame.KEYUP, "space")
    wait_for(app, lambda: [m for m in peer.of_type(PolicyMsg) if m.motion_stop])
    _key(pygame.KEYDOWN, "f")  # lamp toggle: the show command's lamp fades in
    tick(app, 20)
    _key(pygame.KEYUP, "f")
    assert wait_for(app, lambda: peer.of_type(ShowMsg)
                    and peer.of_type(ShowMsg)[-1].show.lamp > 0.9)


@pytest.mark.parametrize("running", [4], indirect=True)
def test_virtual_gamepad_press_reaches_the_engine_and_goes_out(running):
    app, peer = running
    pad = VirtualGamepad()
    try:
        wait_for(app, lambda: app.device == "gamepad")
        assert app.status.input_source.startswith("gamepad")
        # The window loses focus: gamepad input keeps working (SDL background-events hint).
        assert os.environ["SDL_JOYSTICK_ALLOW_BACKGROUND_EVENTS"] == "1"
        pygame.event.post(pygame.event.Event(pygame.WINDOWFOCUSLOST))
        tick(app)
        pad.press("paddle3")  # R5 on the Steam Deck map: an expressive sound
        tick(app, 2)
        pad.release("paddle3")
        audio = wait_for(app, lambda: peer.of_type(AudioMsg))
        assert (audio[0].action, audio[0].clip) == ("play", "expressive")
        pad.press("start")  # menu: motion stop
        assert "motion_stop" in wait_for(app, lambda: app.last_output.requests)
        pad.release("start")
        wait_for(app, lambda: [m for m in peer.of_type(PolicyMsg) if m.motion_stop])
        # Walking with the left stick: telemetry reports walk, the engine runs J_peri.
        peer.state(policy="walk")
        pad.set_axis("lefty", 1.0)
        walk = wait_for(app, lambda: [m for m in peer.of_type(PolicyMsg) if m.walk.vx > 0.1])
        assert walk[-1].walk.vx <= 0.7
        assert app.status.joystick == "peri"
    finally:
        pad.detach()
    wait_for(app, lambda: app.device == "keyboard")


@pytest.mark.parametrize("running", [5], indirect=True)
def test_screenshot_of_the_status_panel(running, tmp_path):
    app, peer = running
    peer.state(policy="stand", battery_v=38.6)
    wait_for(app, lambda: app.state is not None)
    tick(app)
    path = app.save_screenshot(tmp_path / "operator.png")
    img = pygame.image.load(str(path))
    assert img.get_size() == (1280, 800)
    panel = app.layout.status
    colours = {tuple(img.get_at((x, y)))[:3] for x in range(panel.x, panel.right, 3)
               for y in range(panel.y, panel.y + 120, 2)}
    assert len(colours) > 20  # text and bars, not an empty panel


@pytest.mark.slow
def test_default_on_one_machine_starts_the_twin_and_stops_it_on_exit():
    """Nothing answers on a loopback endpoint: the app starts `puppet onboard` as a child,
    gets its telemetry, and stops it on close."""
    cfg = OperatorConfig(robot=ROBOT_NAME, endpoint="tcp/127.0.0.1:17620", with_twin=None,
                         probe_s=0.5, size=(1280, 800))
    app = OperatorApp(cfg, clock=SimClock(), secret=SECRET)
    try:
        assert not app.probe_onboard()
        child = app.child
        assert child is not None and child.alive()
        wait_for(app, lambda: app.monitor.received > 10, timeout=60.0)
        assert app.status.link.state in ("good", "poor")
        assert app.status.policy in ("startup", "fall", "motion_stop", "stand")
        assert len(app.state.motor_temp) == J and app.state.battery_v > 30.0
    finally:
        app.close()
    assert not child.alive() and child.returncode is not None


def test_record_then_replay_gives_the_same_commands(tmp_path):
    """`--record`: the app writes the session as a show; replaying the show through the same
    engine and outbox (with the modes the onboard side reported) gives the app's commands."""
    from puppet.animation.engine import AnimationEngine
    from puppet.animation.library import ClipLibrary
    from puppet.operator.outbox import Outbox
    from puppet.show.format import load_show
    from puppet.show.timeline import ShowTimeline

    peer = Peer(17607)
    path = tmp_path / "session.yaml"
    cfg = OperatorConfig(robot=ROBOT_NAME, endpoint=peer.endpoint, with_twin=False, record=path)
    app = OperatorApp(cfg, clock=SimClock(), secret=SECRET)
    keys = {20: ("down", "w"), 30: ("down", "c"), 32: ("up", "c"), 60: ("up", "w"),
            70: ("down", "f"), 71: ("up", "f"), 90: ("down", "z"), 93: ("up", "z"),
            100: ("down", "y"), 140: ("up", "y"), 150: ("down", "r"), 152: ("up", "r"),
            160: ("down", "a"), 200: ("up", "a")}
    log = []
    try:
        for k in range(230):
            if k in keys:
                kind, name = keys[k]
                _key(pygame.KEYDOWN if kind == "down" else pygame.KEYUP, name)
            if k >= 10:
                peer.state(policy="stand" if k < 170 else "walk")
            app.step(k * DT)
            log.append((k * DT, app.last_reported, app.last_sent))
            time.sleep(0.003)
    finally:
        app.close()
        peer.close()
    assert {rep for _, rep, _ in log} >= {"startup", "stand", "walk"}
    sent = [s for _, _, s in log]
    assert any(s.policy.mode == "walk" for s in sent) and any(s.show.show.lamp > 0.5 for s in sent)
    show = load_show(path)
    timeline = ShowTimeline(show)
    engine = AnimationEngine(show.mapping, ClipLibrary.load())
    outbox = Outbox()
    for t, rep, s in log:
        replay = outbox.step(engine.tick(timeline.poll(t), t, rep), now=t)
        assert replay == s, f"tick at {t:.2f} s differs"


def test_policies_folder_is_passed_to_the_twin_it_starts(tmp_path):
    import argparse

    from puppet.operator.app import _twin_args, add_arguments
    from puppet.operator.onboard_child import onboard_command

    p = argparse.ArgumentParser()
    add_arguments(p)
    args = p.parse_args(["--policies", str(tmp_path)])
    extra = _twin_args(args.policies)
    assert onboard_command("r1", extra)[-2:] == ["--policies", str(tmp_path)]
    assert _twin_args(p.parse_args([]).policies) == ()
    with pytest.raises(SystemExit, match="is not a folder"):
        _twin_args(tmp_path / "missing")
