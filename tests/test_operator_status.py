"""Operator screen logic without a window: status model, link loss, outbox, twin view, layout."""

import numpy as np
import pytest

from puppet.animation.engine import AnimationEngine
from puppet.animation.library import ClipLibrary
from puppet.control.commands import ShowCommand, StandCommand
from puppet.input.frame import InputFrame
from puppet.input.mapping import load_mapping
from puppet.operator.layout import Layout
from puppet.operator.outbox import (FLAG_HOLD_TICKS, HOMING_TIMEOUT_S, ROBOT_OFF, ROBOT_ON,
                                    HeldFlag, Outbox)
from puppet.operator.status import (LINK_LOST_S, TelemetryMonitor, build_status, link_status,
                                    reported_mode, temp_level)
from puppet.operator.twin_view import TwinView, hull, project
from puppet.robot import ROBOT
from puppet.transport.messages import StateMsg

J = ROBOT.num_joints


def _state(**kw) -> StateMsg:
    base = dict(policy="walk", phase=0.25, path_frame=(1.0, -0.5, 0.3), q=tuple(ROBOT.nominal),
                qdot=(0.0,) * J, q_des=tuple(ROBOT.nominal), tau=(0.0,) * J,
                tau_limit=(20.0,) * J, motor_temp=tuple(30.0 + 5 * i for i in range(J)),
                battery_v=23.7, link={"rate_hz": 49.0, "drops": {"unauthenticated": 3,
                                                                 "stale_seq": 1}},
                faults=("fall",))
    base.update(kw)
    return StateMsg(**base)


@pytest.fixture(scope="module")
def engine():
    return AnimationEngine(load_mapping("keyboard"), ClipLibrary.load())


def _monitor(times):
    m = TelemetryMonitor()
    for t in times:
        m.observe(t)
    return m


def test_status_model_shows_the_telemetry_numbers(engine):
    state = _state()
    out = engine.tick(InputFrame(t=0.0, buttons=frozenset({"key_c"})), 0.0, "walk")
    link = link_status(_monitor(np.arange(0.0, 1.0, 0.02)), 1.0, latency_ms=2.5, dropped=4,
                       state=state)
    m = build_status(state, link, out.diagnostics, requested_mode="walk", onboard_present=True,
                     input_source="keyboard")
    assert m.battery_v == 23.7
    assert m.policy == "walk" and m.mode == "walk" and m.phase == 0.25
    assert [t.joint for t in m.motor_temps] == list(ROBOT.joint_names)
    assert m.motor_temps[3].celsius == 45.0
    assert m.hottest.joint == "neck_roll" and m.hottest.celsius == 30.0 + 5 * (J - 1)
    assert [t.level for t in m.motor_temps][-4:] == ["warn", "hot", "hot", "hot"]  # 80..95 C
    assert m.faults == ("fall",)
    assert link.state == "good" and link.telemetry_hz == pytest.approx(50.0, abs=1.0)
    assert link.latency_ms == 2.5 and link.dropped == 4
    assert link.onboard_hz == 49.0 and link.onboard_dropped == 4
    # Engine diagnostics: the "scan" clip started by key_c, gain, layers.
    assert [c.name for c in m.clips] == ["scan"]
    assert m.walking_gain == engine.joystick.cfg.gain_low
    assert m.joystick == "peri" and m.background == (1.0, 1.0)


def test_temperature_levels():
    assert temp_level(40.0) == "ok"
    assert temp_level(75.0) == "warn"
    assert temp_level(90.0) == "hot"
    assert temp_level(float("nan")) == "hot"


def test_link_loss_when_telemetry_stops():
    mon = _monitor(np.arange(0.0, 2.0, 0.02))
    assert link_status(mon, 2.0).state == "good"
    assert link_status(mon, 2.0 + LINK_LOST_S / 2).state in ("good", "poor")
    lost = link_status(mon, 2.0 + LINK_LOST_S + 0.1)
    assert lost.state == "lost"
    assert lost.since_last_s == pytest.approx(LINK_LOST_S + 0.1 + 0.02, abs=1e-9)
    assert link_status(mon, 5.0).telemetry_hz == 0.0 and link_status(mon, 5.0).stability == 0.0
    m = build_status(_state(), lost, None)
    assert "telemetry_lost" in m.faults
    assert m.mode == "startup"  # no live telemetry: the engine assumes nothing is running
    assert m.battery_v == 23.7  # the last known value stays on screen


def test_waiting_and_poor_links():
    assert link_status(TelemetryMonitor(), 1.0).state == "waiting"
    slow = _monitor(np.arange(0.0, 1.0, 0.1))  # 10 Hz telemetry
    assert link_status(slow, 1.0).state == "poor"
    assert link_status(_monitor(np.arange(0.0, 1.0, 0.02)), 1.0, latency_ms=250.0).state == "poor"


def test_reported_mode_from_the_policy_string():
    assert reported_mode(None) == "startup"
    assert reported_mode("stand") == "stand"
    assert reported_mode("episodic:jump") == "episodic"
    assert reported_mode("link_loss") == "motion_stop"
    assert reported_mode("something_new") == "startup"


def _tick(engine, t, keys=(), mode="stand"):
    return engine.tick(InputFrame(t=t, buttons=frozenset(keys)), t, mode)


def test_outbox_turns_requests_into_policy_messages():
    engine = AnimationEngine(load_mapping("keyboard"), ClipLibrary.load())
    box = Outbox()
    sent = box.step(_tick(engine, 0.0))
    assert sent.policy.mode == "stand" and not sent.policy.motion_stop
    assert isinstance(sent.policy.stand, StandCommand) and sent.show.show.lamp == 0.0
    box.step(_tick(engine, 0.02, ["key_r"]))  # short press: walk_toggle fires on release
    sent = box.step(_tick(engine, 0.04))
    assert sent.policy.mode == "walk"
    sent = box.step(_tick(engine, 0.06, ["key_3"], mode="walk"))
    assert (sent.policy.mode, sent.policy.motion) == ("episodic", "jump")
    sent = box.step(_tick(engine, 0.08, mode="episodic"))
    assert sent.policy.mode == "episodic"  # held while the motion runs
    sent = box.step(_tick(engine, 0.10, mode="stand"))  # the onboard side reports it ended
    assert (sent.policy.mode, sent.policy.motion) == ("stand", None)
    sent = box.step(_tick(engine, 0.12, ["key_space"]))
    assert sent.policy.motion_stop and sent.policy.mode == "stand"
    # Repeated for FLAG_HOLD_TICKS messages in all (a lossy link keeps it), then off.
    stops = [box.step(_tick(engine, 0.14 + 0.02 * k, mode="motion_stop")).policy.motion_stop
             for k in range(FLAG_HOLD_TICKS)]
    assert stops == [True] * (FLAG_HOLD_TICKS - 1) + [False]
    homes = [box.step(_tick(engine, 0.30 + 0.02 * k, ["key_h"] if k == 0 else [],
                            mode="motion_stop")).policy.home for k in range(FLAG_HOLD_TICKS + 2)]
    assert homes == [True] * FLAG_HOLD_TICKS + [False, False]


def test_outbox_screen_buttons_and_audio():
    engine = AnimationEngine(load_mapping("keyboard"), ClipLibrary.load())
    box = Outbox()
    off = box.step(_tick(engine, 0.0), (ROBOT_OFF,)).policy
    assert off.motion_stop and not off.home and not off.resume
    with pytest.raises(ValueError, match="robot_on"):
        box.step(_tick(engine, 0.02), ("dance",))
    sent = box.step(_tick(engine, 0.06, ["key_m"]))  # audio level toggle
    assert [(a.action, a.level) for a in sent.audio] == [("level", "half")]
    sent = box.step(_tick(engine, 0.08, ["key_u"]))
    assert [(a.action, a.clip) for a in sent.audio] == [("play", "expressive")]


def test_robot_on_homes_then_resumes():
    engine = AnimationEngine(load_mapping("keyboard"), ClipLibrary.load())
    box = Outbox()
    away = ROBOT.nominal + 0.3
    telemetry = [("fall", away)] * 2 + [("motion_stop", away)] * 2 + \
        [("motion_stop", ROBOT.nominal + 0.01)] * 14 + [("stand", ROBOT.nominal)] * 4
    home, resume = [], []
    for k, (policy, q) in enumerate(telemetry):
        t = 0.02 * k
        msg = box.step(_tick(engine, t), (ROBOT_ON,) if k == 0 else (), now=t, policy=policy,
                       q=q).policy
        home.append(msg.home)
        resume.append(msg.resume)
    # fall: resume (-> motion stop); motion stop: home, wait until homed, resume once more.
    # Each is a pulse of FLAG_HOLD_TICKS messages; the two resume pulses (the second asked for
    # while the first was still held) are kept apart by as many low messages: two edges.
    h, n = FLAG_HOLD_TICKS, len(telemetry)
    assert home == [False] * 2 + [True] * h + [False] * (n - 2 - h)
    assert resume == [True] * h + [False] * h + [True] * h + [False] * (n - 3 * h)
    # Already running a policy: "robot on" only asks to stand.
    msg = box.step(_tick(engine, 1.0), (ROBOT_ON,), now=1.0, policy="walk", q=away).policy
    assert (msg.home, msg.resume, msg.mode) == (False, False, "stand")
    # Homing that never arrives resumes after the timeout.
    box.step(_tick(engine, 2.0), (ROBOT_ON,), now=2.0, policy="startup", q=away)
    late = box.step(_tick(engine, 2.0 + HOMING_TIMEOUT_S), now=2.0 + HOMING_TIMEOUT_S,
                    policy="startup", q=away).policy
    assert late.resume
    blind = Outbox().step(_tick(engine, 10.0), (ROBOT_ON,), now=10.0).policy  # no telemetry
    assert blind.home and blind.resume
    # "robot off" cancels the sequence: the home pulse stops, no resume follows, and nothing
    # of it is sent after the stop either.
    box = Outbox()
    assert box.step(_tick(engine, 20.0), (ROBOT_ON,), now=20.0, policy="startup", q=away).policy.home
    off = box.step(_tick(engine, 20.02), (ROBOT_OFF,), now=20.02, policy="startup", q=away).policy
    assert off.motion_stop and not off.home and not off.resume
    for k in range(3 * FLAG_HOLD_TICKS):
        t = 20.04 + 0.02 * k
        msg = box.step(_tick(engine, t), now=t, policy="startup", q=ROBOT.nominal).policy
        assert not msg.resume and not msg.home
        assert msg.motion_stop == (k < FLAG_HOLD_TICKS - 1)


def test_held_flag_pulses():
    flag = HeldFlag(3)
    # One request: 3 high; a request held longer keeps it high while it lasts.
    assert [flag.step(r) for r in [1, 0, 0, 0, 0, 0]] == [1, 1, 1, 0, 0, 0]
    assert [flag.step(r) for r in [1, 1, 1, 1, 1, 0, 0]] == [1, 1, 1, 1, 1, 0, 0]
    # A request in the low time waits for it to end; blocked: it waits for the block to end.
    assert [flag.step(r) for r in [1, 0, 0, 0, 0, 0]] == [0, 1, 1, 1, 0, 0]
    flag = HeldFlag(3)
    assert [flag.step(r, blocked=b) for r, b in [(1, 1), (0, 1), (0, 0), (0, 0), (0, 0), (0, 0)]] \
        == [0, 0, 1, 1, 1, 0]
    flag.cancel()
    assert [flag.step(False) for _ in range(5)] == [0] * 5
    with pytest.raises(ValueError, match="ticks"):
        HeldFlag(0)


@pytest.fixture(scope="module")
def view():
    return TwinView()


def test_twin_view_stands_on_the_ground_and_follows_the_path_frame(view):
    shapes = view.shapes(ROBOT.nominal)
    pts = np.concatenate([s.points for s in shapes])
    assert pts[:, 2].min() == pytest.approx(0.016, abs=0.01)  # soles at the ground
    assert 0.65 < pts[:, 2].max() < 0.85  # head and antennas
    assert view.torso_position()[2] == pytest.approx(ROBOT.nominal_torso_height, abs=1e-6)
    moved = view.shapes(ROBOT.nominal, (2.0, 1.0, np.pi / 2))
    torso = view.torso_position()
    assert torso[:2] == pytest.approx([2.0, 1.0])
    # Turned left by 90 degrees: the head (in front of the torso) is now at +y in the top view.
    head = next(s for s in moved if s.role == "eye").points[0]
    assert head[1] > torso[1] + 0.1 and abs(head[0] - torso[0]) < 0.05  # eye 3.5 cm off centre
    # The side view is robot-centric: the eyes stay in front whatever the yaw.
    assert project(head[None], "side", (2.0, 1.0, np.pi / 2))[0, 0] > 0.1


def test_twin_view_bends_the_knees_and_lifts_the_torso_to_the_ground(view):
    q = ROBOT.nominal.copy()
    for side in ("left", "right"):
        q[ROBOT.index(f"{side}_hip_pitch")] += 0.4
        q[ROBOT.index(f"{side}_knee")] -= 0.8
        q[ROBOT.index(f"{side}_ankle")] += 0.4
    shapes = view.shapes(q)
    assert view.torso_position()[2] < ROBOT.nominal_torso_height - 0.02  # crouched
    assert np.concatenate([s.points for s in shapes])[:, 2].min() == pytest.approx(0.016, abs=0.01)
    with pytest.raises(ValueError, match="14 joints"):
        view.shapes(q[:5])


def test_twin_view_colours_eyes_from_the_show_command(view):
    show = ShowCommand(left_eye_r=1.0, left_eye_g=0.0, left_eye_b=0.0, left_eye_radius=0.5)
    eyes = [s for s in view.shapes(ROBOT.nominal, show=show) if s.role == "eye"]
    assert eyes[0].color == (1.0, 0.0, 0.0) and eyes[1].color == (0.3, 0.8, 1.0)
    assert eyes[0].radius == pytest.approx(0.5 * eyes[1].radius)


def test_hull_of_a_square_with_an_inner_point():
    h = hull(np.array([[0, 0], [1, 0], [1, 1], [0, 1], [0.5, 0.5]]))
    assert len(h) == 4 and {tuple(p) for p in h} == {(0, 0), (1, 0), (1, 1), (0, 1)}


def test_layout_hits_the_buttons():
    layout = Layout.for_size((1280, 800))
    on, off = layout.buttons[ROBOT_ON], layout.buttons[ROBOT_OFF]
    assert layout.hit(on.center) == ROBOT_ON and layout.hit(off.center) == ROBOT_OFF
    assert layout.hit((5, 400)) is None
    assert layout.hit_normalised(off.centerx / 1280, off.centery / 800) == ROBOT_OFF
    assert not on.colliderect(off)
    for r in (layout.status, layout.side_view, layout.top_view, layout.animation):
        assert not r.colliderect(on) and not r.colliderect(off)
