"""The real SDL path: a virtual game controller attached to pygame's own SDL2, read by
GamepadSource, driving the engine through the Steam Deck map -- one test per row of the
paper's button-mapping table (press, long press, hold)."""

import pytest

from puppet.animation.engine import AnimationEngine
from puppet.animation.library import ClipLibrary
from puppet.input.gamepad import GamepadSource
from puppet.input.mapping import load_mapping
from puppet.input.virtual_gamepad import VirtualGamepad

DT = 0.02


@pytest.fixture(scope="module")
def library():
    return ClipLibrary.load()


@pytest.fixture
def pad():
    p = VirtualGamepad()
    yield p
    p.detach()


class Rig:
    def __init__(self, pad, library, mode="stand"):
        self.pad = pad
        self.src = GamepadSource()
        self.engine = AnimationEngine(load_mapping("steamdeck"), library)
        self.t = 0.0
        self.mode = mode

    def step(self, n=1):
        outs = []
        for _ in range(n):
            outs.append(self.engine.tick(self.src.poll(self.t), self.t, self.mode))
            self.t = round(self.t + DT, 10)
        return outs

    def hold(self, button, seconds):
        self.pad.press(button)
        outs = self.step(max(1, round(seconds / DT)))
        self.pad.release(button)
        return outs + self.step()

    def tap(self, button):
        return self.hold(button, 0.1)


@pytest.fixture
def rig(pad, library):
    r = Rig(pad, library)
    r.step()
    assert r.src.connected
    return r


def requests(outs):
    return [q for o in outs for q in o.requests]


def clips(out):
    return {c.name for c in out.diagnostics.clips if not c.released}


def test_gamepad_source_reads_buttons_paddles_axes_touch_and_hotplug(pad, library):
    src = GamepadSource()
    src.poll(0.0)
    pad.press("a")
    pad.press("paddle4")
    pad.set_axis("lefty", 1.0)
    pad.set_axis("rightx", -0.5)
    pad.set_axis("righttrigger", 1.0)
    pad.touch(1, 0.9, 0.1)
    f = src.poll(0.02)
    assert f.connected and "a" in f.buttons and f.paddles == frozenset({"paddle4"})
    assert f.axis("lefty") == pytest.approx(1.0, abs=1e-3)  # up is positive
    assert f.axis("rightx") < -0.4 and f.axis("righttrigger") == pytest.approx(1.0, abs=1e-3)
    assert [(t.pad, t.quadrant()) for t in f.touches] == [(1, "upper_right")]
    pad.lift(1)
    pad.release("a")
    pad.set_axis("lefty", 0.03)  # inside the deadzone
    f = src.poll(0.04)
    assert f.touches == () and "a" not in f.buttons and f.axis("lefty") == 0.0
    pad.detach()
    assert not src.poll(0.06).connected
    again = VirtualGamepad()
    try:
        f = src.poll(0.08)
        assert f.connected and src.connected
    finally:
        again.detach()


def test_menu_motion_stop(rig):
    assert requests(rig.tap("start")) == ["motion_stop"]


def test_view_homing_only_at_startup_or_motion_stop(rig):
    assert requests(rig.tap("back")) == []
    rig.mode = "motion_stop"
    assert requests(rig.tap("back")) == ["homing"]


def test_dpad_head_height_and_roll(rig):
    rig.pad.press("dpup")
    out = rig.step()[0]  # the neck is straight up at nominal: the torso lifts to its limit
    assert out.stand.head_height == pytest.approx(0.02) and out.stand.torso_height == pytest.approx(0.36)
    rig.pad.release("dpup")
    rig.pad.press("dpdown")
    assert rig.step()[0].stand.head_height < -0.03  # level head: the neck bends to its pitch limit
    rig.pad.release("dpdown")
    rig.pad.press("dpright")
    assert rig.step()[0].stand.head_roll > 0.3
    rig.pad.release("dpright")
    rig.mode = "walk"
    rig.pad.press("dpup")
    assert rig.step()[0].walk.head_height == pytest.approx(0.05)


def test_left_stick_standing_posture_and_walking_velocity(rig):
    rig.pad.set_axis("lefty", 1.0)
    out = rig.step()[0]
    assert out.stand.torso_pitch > 0.3 and abs(out.stand.head_pitch) < 0.05  # head held still
    rig.pad.set_axis("lefty", -1.0)
    assert rig.step()[0].stand.torso_height < 0.26
    rig.pad.set_axis("lefty", 0.0)
    rig.pad.set_axis("leftx", -1.0)
    out = rig.step()[0]
    assert out.stand.torso_yaw > 0.4 and abs(out.stand.head_yaw) < 0.01
    rig.mode = "walk"
    assert rig.step()[0].walk.yaw_rate == pytest.approx(0.9, abs=1e-3)  # 50 % gain
    rig.pad.set_axis("leftx", 0.0)
    rig.pad.set_axis("lefty", 1.0)
    assert rig.step()[0].walk.vx == pytest.approx(0.35, abs=1e-3)


def test_l3_scan(rig):
    assert "scan" in clips(rig.tap("leftstick")[-1])


def test_right_stick_head_pitch_and_yaw_with_torso_at_the_end(rig):
    rig.pad.set_axis("righty", 1.0)
    out = rig.step()[0]
    assert out.stand.head_pitch < -0.6  # looks up
    rig.pad.set_axis("righty", 0.0)
    rig.pad.set_axis("rightx", -0.4)
    out = rig.step()[0]
    assert out.stand.head_yaw > 0.4 and out.stand.torso_yaw == pytest.approx(0.0, abs=1e-6)
    rig.pad.set_axis("rightx", -1.0)
    out = rig.step()[0]
    assert out.stand.head_yaw > 1.1 and out.stand.torso_yaw > 0.3


def test_r3_audio_level(rig):
    cues = [c for o in rig.tap("rightstick") for c in o.audio]
    assert [(c.kind, c.name) for c in cues] == [("level", "low")]


def test_a_stand(rig):
    rig.mode = "walk"
    assert requests(rig.tap("a")) == ["stand"]


def test_b_tuck(rig):
    rig.tap("b")
    out = rig.step(40)[-1]
    assert out.show.left_eye_radius == 0.0 and out.show.right_antenna == -1.5
    assert out.stand.torso_height < 0.28 and out.stand.head_height < -0.05


def test_x_cancel_and_y_background(rig):
    rig.tap("leftstick")
    rig.step(10)
    out = rig.tap("x")[-1]
    assert all(c.released for c in out.diagnostics.clips)
    out = rig.step(20)[-1]
    assert out.diagnostics.clips == () and out.diagnostics.background == (0.0, 0.0)
    rig.tap("y")
    assert rig.step(20)[-1].diagnostics.background == (1.0, 1.0)


@pytest.mark.parametrize("pad_id, x, y, motion", [
    (0, 0.2, 0.2, "happy_dance"), (0, 0.8, 0.2, "excited"), (0, 0.2, 0.8, "jump"),
    (0, 0.8, 0.8, "tantrum"), (1, 0.2, 0.2, "wave"), (1, 0.8, 0.2, "spin"),
    (1, 0.2, 0.8, "stomp"), (1, 0.8, 0.8, "bow"),
])
def test_trackpad_quadrants_episodic(rig, pad_id, x, y, motion):
    rig.pad.touch(pad_id, x, y)
    out = rig.step()[0]
    rig.pad.lift(pad_id)
    assert out.requests == (f"episodic:{motion}",) and motion in clips(out)


def test_l1_head_lamp(rig):
    rig.tap("leftshoulder")
    assert rig.step(10)[-1].show.lamp == pytest.approx(1.0)


def test_r1_press_toggles_walking_hold_gives_full_gain(rig):
    assert requests(rig.tap("rightshoulder")) == ["walk_start"]
    rig.mode = "walk"
    rig.pad.set_axis("lefty", 1.0)
    assert rig.step()[0].walk.vx == pytest.approx(0.35, abs=1e-3)
    outs = rig.hold("rightshoulder", 1.0)
    assert outs[-2].walk.vx == pytest.approx(0.7, abs=1e-3) and requests(outs) == []
    assert rig.step()[0].walk.vx == pytest.approx(0.35, abs=1e-3)
    assert requests(rig.tap("rightshoulder")) == ["walk_stop"]


def test_l2_r2_lateral_velocity_and_torso_roll(rig):
    rig.pad.set_axis("lefttrigger", 1.0)
    out = rig.step()[0]
    assert out.stand.torso_roll < -0.15 and abs(out.stand.head_roll) < 0.01  # leans left
    rig.mode = "walk"
    assert rig.step()[0].walk.vy == pytest.approx(0.2, abs=1e-3)
    rig.pad.set_axis("lefttrigger", 0.0)
    rig.pad.set_axis("righttrigger", 1.0)
    assert rig.step()[0].walk.vy == pytest.approx(-0.2, abs=1e-3)


@pytest.mark.parametrize("paddle, short, long", [
    ("paddle2", "happy", "angry"),  # L4
    ("paddle4", "anxious", "curious"),  # L5
    ("paddle1", "yes", "no"),  # R4
])
def test_back_buttons_short_and_long(rig, paddle, short, long):
    assert short in clips(rig.hold(paddle, 0.1)[-1])
    outs = rig.hold(paddle, 0.8)
    started = [o for o in outs if long in clips(o)]
    assert started and started[0].t == pytest.approx(rig.t - 0.04 - 0.8 + 0.5, abs=DT + 1e-9)


def test_r5_expressive_audio(rig):
    cues = [c for o in rig.tap("paddle3") for c in o.audio]
    assert [(c.kind, c.name) for c in cues] == [("play", "expressive")]
