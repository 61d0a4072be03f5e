"""The animation engine: blend weights, layers, joystick mappings, mode requests, determinism."""


import mujoco
import numpy as np
import pytest

from puppet.animation import quat as Q
from puppet.animation.blend import T_ALPHA, T_BETA, Playback
from puppet.animation.engine import AnimationEngine
from puppet.animation.head import Configuration
from puppet.animation.library import ClipLibrary
from puppet.control.commands import StandCommand, WalkCommand
from puppet.input.frame import InputFrame, Touch
from puppet.input.mapping import load_mapping
from puppet.model import load_model
from puppet.robot import ROBOT

DT = 0.02


@pytest.fixture(scope="module")
def model():
    return load_model()


@pytest.fixture(scope="module")
def library():
    return ClipLibrary.load()


@pytest.fixture
def engine(model, library):
    return AnimationEngine(load_mapping("steamdeck"), library, model=model)


class Driver:
    """Ticks an engine at 50 Hz with held inputs."""

    def __init__(self, engine, mode="stand"):
        self.e, self.t, self.mode = engine, 0.0, mode
        self.buttons, self.paddles, self.axes, self.touches = set(), set(), {}, ()

    def frame(self):
        return InputFrame(self.t, dict(self.axes), frozenset(self.buttons), frozenset(self.paddles),
                          self.touches)

    def tick(self, n=1):
        out = None
        for _ in range(n):
            out = self.e.tick(self.frame(), self.t, self.mode)
            self.t = round(self.t + DT, 10)
        return out

    def tap(self, name, hold_s=0.1):
        group = self.paddles if name.startswith("paddle") else self.buttons
        group.add(name)
        outs = [self.tick() for _ in range(max(1, round(hold_s / DT)))]
        group.discard(name)
        outs.append(self.tick())
        return outs


def _requests(outs):
    return [r for o in outs for r in o.requests]


def _clip_status(out, name):
    return next((c for c in out.diagnostics.clips if c.name == name), None)


def test_blend_weights_at_exact_times(library):
    clip = library.get("yes")
    D = clip.duration
    pb = Playback(clip, start=10.0)
    for T, idx in ((T_ALPHA, 0), (T_BETA, 1)):
        assert pb.weights(10.0)[idx] == 0.0
        assert pb.weights(10.0 + T / 2)[idx] == pytest.approx(0.5)
        assert pb.weights(10.0 + T)[idx] == pytest.approx(1.0)
        assert pb.weights(10.0 + D - T)[idx] == pytest.approx(1.0)
        assert pb.weights(10.0 + D - T / 2)[idx] == pytest.approx(0.5)
        assert pb.weights(10.0 + D)[idx] == pytest.approx(0.0, abs=1e-9)
    assert pb.finished(10.0 + D) and not pb.finished(10.0 + D - 0.01)


def test_cancel_blends_out_from_the_current_weight(library):
    pb = Playback(library.get("scan"), start=0.0)
    pb.release(0.2)  # alpha = 0.2 / 0.35, beta = 1
    a0, b0 = 0.2 / T_ALPHA, 1.0
    assert pb.weights(0.2) == pytest.approx((a0, b0))
    assert pb.weights(0.25) == pytest.approx((a0 - 0.05 / T_ALPHA, b0 - 0.05 / T_BETA))
    assert pb.weights(0.2 + T_BETA)[1] == pytest.approx(0.0)
    assert pb.weights(0.2 + a0 * T_ALPHA)[0] == pytest.approx(0.0, abs=1e-12)
    assert pb.finished(0.2 + a0 * T_ALPHA + 1e-9)


def test_x_cancels_with_a_blend_out_not_a_jump(engine):
    d = Driver(engine)
    d.tick()
    d.tap("leftstick")  # scan
    outs = [d.tick() for _ in range(40)]  # 0.8 s into the scan: fully blended in
    assert _clip_status(outs[-1], "scan").alpha == pytest.approx(1.0)
    yaw_before = outs[-1].stand.head_yaw
    outs = d.tap("x", hold_s=DT)
    outs += [d.tick() for _ in range(30)]
    yaws = [o.stand.head_yaw for o in outs]
    steps = np.abs(np.diff([yaw_before] + yaws))
    assert steps.max() < 0.1  # no jump
    assert abs(yaws[-1]) < 0.05 and _clip_status(outs[-1], "scan") is None
    assert outs[-1].diagnostics.background == (0.0, 0.0)  # X also fades the background out
    d.tap("y")
    out = d.tick(20)
    assert out.diagnostics.background == (1.0, 1.0)


def test_background_is_visible_without_input(engine):
    d = Driver(engine)
    radii = [d.tick().show.left_eye_radius for _ in range(int(6.0 / DT))]
    assert min(radii) < 0.3 and max(radii) == pytest.approx(1.0)  # a blink in each loop


def _head_world(model, data, config: Configuration):
    data.qpos[:] = model.qpos0
    data.qpos[:3] = config.torso_pos
    data.qpos[3:7] = config.torso_quat
    for i, v in zip(ROBOT.indices("neck"), config.neck):
        data.qpos[model.joint(ROBOT.joint_names[i]).qposadr[0]] = v
    mujoco.mj_kinematics(model, data)
    head = model.body(ROBOT.head_body).id
    return data.xpos[head].copy(), tuple(data.xquat[head])


GAZE_TOL = 1e-6  # rad: head world orientation under posture control


@pytest.mark.parametrize("axes", [
    {"lefty": 1.0}, {"leftx": 1.0}, {"leftx": -0.7, "lefty": 0.6}, {"lefttrigger": 1.0},
    {"lefty": -1.0, "leftx": 0.4, "righttrigger": 0.5},
])
def test_posture_control_keeps_the_gaze(engine, model, axes):
    """Left stick / L2-R2 move the torso; MuJoCo FK of c_t shows the head orientation unchanged."""
    data = mujoco.MjData(model)
    d = Driver(engine)
    d.axes = {"rightx": -0.3, "righty": 0.2}  # some gaze offset already
    ref = d.tick()
    d.axes = {**d.axes, **axes}
    moved = d.e.tick(d.frame(), ref.t, "stand")  # same time: same background pose
    _, q0 = _head_world(model, data, ref.config)
    _, q1 = _head_world(model, data, moved.config)
    assert Q.angle_between(q0, q1) < GAZE_TOL
    torso_change = Q.angle_between(ref.config.torso_quat, moved.config.torso_quat)
    assert torso_change > 0.05 or moved.stand.torso_height < ref.stand.torso_height - 0.05
    # The extracted head command says the same.
    for f in ("head_roll", "head_pitch", "head_yaw"):
        assert getattr(moved.stand, f) == pytest.approx(getattr(ref.stand, f), abs=1e-6)


def test_gaze_yaw_adds_torso_past_the_neck_knee(engine):
    d = Driver(engine)
    cfg = engine.joystick.cfg
    results = []
    for x in np.linspace(0, 1, 11):
        d.axes = {"rightx": -x}  # stick left = look left (+yaw)
        out = d.e.tick(d.frame(), 0.0, "stand")
        results.append((x, out.stand.head_yaw, out.stand.torso_yaw))
    knee_x = cfg.yaw_knee / cfg.gaze_yaw
    for x, head_yaw, torso_yaw in results:
        gaze = x * cfg.gaze_yaw
        assert head_yaw == pytest.approx(gaze, abs=1e-6)  # gaze = torso + local head offset
        expected_torso = max(0.0, gaze - cfg.yaw_knee)
        assert torso_yaw == pytest.approx(expected_torso, abs=1e-6)
        if x <= knee_x:
            assert torso_yaw == pytest.approx(0.0, abs=1e-9)
    assert results[-1][2] > 0.3


def test_gaze_pitch_down_adds_torso_pitch_at_the_end_of_the_range(engine):
    d = Driver(engine)
    d.axes = {"righty": -1.0}  # stick down: look down
    out = d.e.tick(d.frame(), 0.0, "stand")
    cfg = engine.joystick.cfg
    assert out.stand.torso_pitch == pytest.approx(cfg.gaze_down - cfg.pitch_knee_down, abs=1e-6)
    assert out.stand.head_pitch == pytest.approx(cfg.gaze_down, abs=1e-3)


@pytest.mark.parametrize("hold, gain", [(False, 0.5), (True, 1.0)])
def test_walking_velocity_gain(engine, hold, gain):
    d = Driver(engine, mode="walk")
    d.axes = {"lefty": 1.0, "leftx": -1.0, "lefttrigger": 1.0}
    if hold:
        d.buttons.add("rightshoulder")
    out = d.tick(3)
    assert out.walk.vx == pytest.approx(WalkCommand.RANGES["vx"].upper * gain)
    assert out.walk.yaw_rate == pytest.approx(1.8 * gain)
    assert out.walk.vy == pytest.approx(0.4 * gain)
    assert out.diagnostics.velocity_gain == gain
    assert out.diagnostics.joystick == "peri"


def test_speed_modulation_ducks_antennas_and_narrows_eyes(engine):
    d = Driver(engine, mode="walk")
    d.axes = {"lefty": 1.0}
    slow = d.tick()
    d.buttons.add("rightshoulder")
    fast = d.e.tick(d.frame(), slow.t, "walk")
    assert slow.diagnostics.speed_modulation == 0.0
    assert fast.diagnostics.speed_modulation == pytest.approx(1.0)
    cfg = engine.joystick.cfg
    assert fast.show.left_antenna == pytest.approx(cfg.antenna_duck)
    assert fast.show.left_eye_radius == pytest.approx(slow.show.left_eye_radius * cfg.eye_radius_top_speed)


def test_standing_posture_axes_do_not_walk(engine):
    d = Driver(engine)
    d.axes = {"lefty": 1.0}
    out = d.tick()
    assert (out.walk.vx, out.walk.vy, out.walk.yaw_rate) == (0.0, 0.0, 0.0)
    assert out.stand.torso_pitch == pytest.approx(StandCommand.RANGES["torso_pitch"].upper, abs=0.02)


def test_commands_stay_in_range_under_extreme_input(engine):
    d = Driver(engine)
    d.axes = {"lefty": -1.0, "leftx": 1.0, "righty": -1.0, "rightx": 1.0, "righttrigger": 1.0}
    d.buttons = {"dpdown", "dpleft"}
    for mode in ("stand", "walk"):
        d.mode = mode
        out = d.tick(5)
        assert out.stand.is_within_ranges() and out.walk.is_within_ranges()
        assert out.show.is_within_ranges()


def test_mode_requests_follow_the_reported_mode(engine):
    d = Driver(engine)
    assert _requests(d.tap("rightshoulder")) == ["walk_start"]
    d.mode = "walk"
    assert _requests(d.tap("rightshoulder")) == ["walk_stop"]
    assert _requests(d.tap("a")) == ["stand"]
    assert _requests(d.tap("start")) == ["motion_stop"]
    d.mode = "stand"
    outs = d.tap("back")
    assert _requests(outs) == [] and "homing" in outs[0].diagnostics.ignored[0]
    d.mode = "motion_stop"
    assert _requests(d.tap("back")) == ["homing"]
    d.mode = "startup"
    assert _requests(d.tap("back")) == ["homing"]


def test_episodic_motion_locks_input_until_it_ends(engine, library):
    d = Driver(engine)
    d.touches = (Touch(0, 0, 0.8, 0.8),)  # left pad, lower right: tantrum
    out = d.tick()
    d.touches = ()
    assert out.requests == ("episodic:tantrum",) and _clip_status(out, "tantrum")
    d.mode = "episodic"
    d.axes = {"rightx": 1.0}
    outs = d.tap("a") + d.tap("paddle1")
    assert _requests(outs) == []
    assert outs[-1].diagnostics.joystick == "off" and outs[-1].stand.head_yaw == pytest.approx(0.0, abs=0.05)
    assert _requests(d.tap("start")) == ["motion_stop"]  # safety always passes
    d.mode = "stand"
    out = d.tick()
    assert out.diagnostics.episodic == "" and out.diagnostics.joystick == "perp"
    assert _requests(d.tap("a")) == ["stand"]


def test_refused_episodic_motion_unlocks_after_a_timeout(engine):
    d = Driver(engine)
    d.touches = (Touch(1, 0, 0.2, 0.2),)
    assert d.tick().requests == ("episodic:wave",)
    d.touches = ()
    out = d.tick(30)  # onboard keeps reporting "stand"
    assert out.diagnostics.episodic == ""
    assert _requests(d.tap("a")) == ["stand"]


def test_tuck_holds_until_pressed_again(engine):
    d = Driver(engine)
    d.tap("b")
    out = d.tick(60)
    assert out.show.left_eye_radius == pytest.approx(0.0, abs=1e-6)
    assert out.show.left_antenna == pytest.approx(-1.5, abs=1e-6)
    assert out.stand.torso_height == pytest.approx(0.27, abs=1e-3)
    d.tap("b")
    out = d.tick(30)
    assert _clip_status(out, "tuck") is None and out.stand.torso_height == pytest.approx(0.34, abs=1e-3)


def test_lamp_toggle_and_audio(engine):
    d = Driver(engine)
    d.tap("leftshoulder")
    assert d.tick(10).show.lamp == pytest.approx(1.0)
    d.tap("leftshoulder")
    assert d.tick(10).show.lamp == pytest.approx(0.0)
    outs = d.tap("rightstick")
    cues = [c for o in outs for c in o.audio]
    assert [(c.kind, c.name) for c in cues] == [("level", "low")]
    outs = d.tap("paddle3")  # R5
    assert [(c.kind, c.name) for o in outs for c in o.audio] == [("play", "expressive")]
    outs = d.tap("paddle1") + [d.tick() for _ in range(10)]  # R4 short: yes, with its marker
    assert ("play", "yes", "yes") in [(c.kind, c.name, c.clip) for o in outs for c in o.audio]


def test_deterministic_replay(model, library):
    rng = np.random.default_rng(3)
    frames = []
    names = ["a", "b", "x", "y", "leftstick", "leftshoulder", "rightshoulder", "dpup", "dpleft"]
    for k in range(400):
        t = k * DT
        held = {n for n in names if rng.random() < 0.08}
        paddles = {p for p in ("paddle1", "paddle2", "paddle4") if rng.random() < 0.1}
        axes = {a: float(rng.uniform(-1, 1)) for a in ("leftx", "lefty", "rightx", "righty")}
        frames.append(InputFrame(t, axes, frozenset(held), frozenset(paddles)))
    modes = ["stand" if (k // 100) % 2 == 0 else "walk" for k in range(400)]

    def run():
        e = AnimationEngine(load_mapping("steamdeck"), library, model=model)
        return [e.tick(f, f.t, m) for f, m in zip(frames, modes)]

    a, b = run(), run()
    assert a == b
    assert any(o.diagnostics.clips for o in a)  # the run did something


def test_engine_refuses_a_library_without_the_needed_clips(model, tmp_path):
    import shutil

    from puppet.animation.clip import ClipError
    from puppet.animation.library import CLIPS_DIR

    shutil.copy(CLIPS_DIR / "background.yaml", tmp_path)
    with pytest.raises(ClipError, match="missing: angry"):
        AnimationEngine(load_mapping("steamdeck"), ClipLibrary.load(tmp_path), model=model)


def test_head_chain_matches_mujoco_and_inverts(engine, model):
    data = mujoco.MjData(model)
    chain = engine.chain
    rng = np.random.default_rng(7)
    for _ in range(20):
        pos = tuple(rng.uniform(-0.2, 0.2, 2)) + (float(rng.uniform(0.25, 0.36)),)
        roll, pitch, yaw = rng.uniform(-0.3, 0.3, 3)
        quat = Q.from_zyx(roll, pitch, yaw)
        # The inverse takes the forward-leaning branch: the neck leans forward of vertical.
        neck = (float(-pitch + rng.uniform(0.1, 0.6)), *(float(v) for v in rng.uniform(-0.5, 0.5, 3)))
        head = chain.forward(pos, quat, neck)
        xpos, xquat = _head_world(model, data, Configuration(pos, quat, neck))
        assert head.height == pytest.approx(xpos[2], abs=1e-12)
        assert Q.angle_between(head.quat, xquat) < 1e-7
        assert chain.inverse(pos, quat, head) == pytest.approx(neck, abs=1e-6)
