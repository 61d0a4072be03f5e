"""The policy switcher on the twin (fixed base, so untrained test policies cannot fall):
turn-side walk start, stop only at double support, episodic to its end then standing,
continuous action history, path frame carried over, commands clamped and held to the
trained rate."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from puppet.clock import SimClock
from puppet.control.commands import StandCommand, WalkCommand, sweep, sweep_step
from puppet.control.feet import FeetKinematics
from puppet.model import load_model
from puppet.onboard.loop import OnboardLoop
from puppet.onboard.ports import LocalPort
from puppet.onboard.switcher import clamp_command
from puppet.onboard.twin import MujocoTwin
from puppet.policy import PolicyLibrary
from puppet.robot import ROBOT
from puppet.transport.messages import CueMsg, PolicyMsg
from test_policy import make_policy

_FEET = None


def feet() -> FeetKinematics:
    global _FEET
    if _FEET is None:
        _FEET = FeetKinematics()
    return _FEET


@pytest.fixture(scope="module")
def policies(tmp_path_factory):
    d = tmp_path_factory.mktemp("switcher_policies")
    make_policy(d, "perpetual", seed=1)
    make_policy(d, "periodic", seed=2)
    make_policy(d, "episodic", "wave", seed=3, duration=0.5)
    return d


def make_loop(policies, fixed_base: bool = True):
    clock = SimClock()
    port = LocalPort(clock)
    twin = MujocoTwin(load_model(fixed_base=fixed_base), seed=0)
    loop = OnboardLoop(twin, PolicyLibrary.load(policies), port, clock, feet=feet())
    port.send(PolicyMsg(resume=True))
    loop.tick()
    return loop, port


def drive(loop, port, ticks: int, **msg) -> None:
    for _ in range(ticks):
        port.send(PolicyMsg(**msg))
        loop.tick()


@pytest.mark.parametrize("walk, start", [
    (WalkCommand(vx=0.2, yaw_rate=0.8), "left_step_phase"),
    (WalkCommand(vx=0.2, yaw_rate=-0.8), "right_step_phase"),
    (WalkCommand(vy=-0.2), "right_step_phase"),
    (WalkCommand(vx=0.3), "left_step_phase"),
])
def test_walk_starts_on_the_side_of_the_turn(policies, walk, start):
    loop, port = make_loop(policies)
    timing = loop.library.get("walk").metadata.walk
    drive(loop, port, 1, mode="walk", walk=walk)
    assert loop.switcher.switches[-1][:2] == ("stand", "walk")
    # The first walking observation saw the start phase; after one period it has advanced.
    rate = timing.phase_rate.evaluate(walk.to_array()[[4, 5, 6]][None])[0]
    assert loop.switcher.phase == pytest.approx(getattr(timing, start) + rate * 0.02)


def test_stop_waits_for_double_support(policies):
    loop, port = make_loop(policies)
    loop.switcher.settle_timeout = 0.0  # the paper's rule alone
    timing = loop.library.get("walk").metadata.walk
    walk = WalkCommand(vx=0.4)
    waits = []
    for delay in (3, 9, 15, 21):
        drive(loop, port, delay, mode="walk", walk=walk)
        assert loop.switcher.mode == "walk"
        waited = 0
        while loop.switcher.mode == "walk":
            in_ds = timing.in_double_support(loop.switcher.phase)
            drive(loop, port, 1, mode="stand", walk=walk)
            assert loop.switcher.mode == ("stand" if in_ds else "walk")
            waited += 1
            assert waited < 30
        waits.append(waited)
        frm, to, phase = loop.switcher.switches[-1]
        assert (frm, to) == ("walk", "stand")
        assert timing.in_double_support(phase), phase
        drive(loop, port, 2, mode="stand")
    # Requests that came mid-swing waited for the window.
    assert len(loop.switcher.switches) == 8 and max(waits) > 1


def leave_walk(loop, port, limit: int = 200, **msg) -> list[np.ndarray]:
    """Request standing until the switch; the walking commands seen meanwhile."""
    seen = []
    while loop.switcher.mode == "walk":
        drive(loop, port, 1, mode="stand", **msg)
        if loop.switcher.mode == "walk":
            seen.append(loop.switcher.command().copy())
        assert len(seen) < limit
    return seen


def test_leaving_a_walk_first_brings_it_to_a_stop(policies):
    loop, port = make_loop(policies)  # fixed base: the torso never moves, so only the feet decide
    sw = loop.switcher
    sw.settled_feet_offset = 1.0  # any stance is side by side: the stop itself is the wait
    timing = loop.library.get("walk").metadata.walk
    walk = WalkCommand(vx=0.6, vy=-0.2, yaw_rate=1.0, head_yaw=0.5)
    drive(loop, port, 30, mode="walk", walk=walk)
    seen = np.array(leave_walk(loop, port, walk=walk))
    names = WalkCommand.names()
    vx, vy, wz = (seen[:, names.index(k)] for k in ("vx", "vy", "yaw_rate"))
    step = sweep_step(WalkCommand.lower(), WalkCommand.upper(), 0.02)
    # The velocities sweep to zero at the trained rate while the head command is kept.
    assert vx[0] == pytest.approx(0.6 - step[names.index("vx")])
    assert (np.diff(vx) <= 0).all() and (np.diff(np.abs(wz)) <= 0).all()
    assert (seen[:, names.index("head_yaw")] == 0.5).all()
    frm, to, phase = sw.switches[-1]
    assert (frm, to) == ("walk", "stand") and timing.in_double_support(phase)
    # Settled: it waits for no more than the double-support window after the request.
    assert len(seen) < 0.5 / (timing.phase_rate.evaluate(np.zeros((1, 3)))[0] * 0.02)


def test_a_walk_that_does_not_settle_stops_after_the_timeout(policies):
    loop, port = make_loop(policies)
    sw = loop.switcher
    sw.settled_feet_offset = -1.0  # never side by side
    timing = loop.library.get("walk").metadata.walk
    drive(loop, port, 30, mode="walk", walk=WalkCommand(vx=0.4))
    seen = leave_walk(loop, port)
    assert sw.settle_timeout / 0.02 - 1 <= len(seen) <= sw.settle_timeout / 0.02 + 25
    assert timing.in_double_support(sw.switches[-1][2])
    assert (np.array(seen)[-10:, WalkCommand.names().index("vx")] == 0.0).all()


def test_asking_to_walk_again_while_the_walk_settles_resumes_it(policies):
    loop, port = make_loop(policies)
    sw = loop.switcher
    sw.settled_feet_offset = -1.0
    walk = WalkCommand(vx=0.5)
    drive(loop, port, 30, mode="walk", walk=walk)
    drive(loop, port, 20, mode="stand", walk=walk)
    assert sw.mode == "walk" and sw.leaving_walk
    slowed = sw.command()[WalkCommand.names().index("vx")]
    assert slowed < 0.5
    drive(loop, port, 1, mode="walk", walk=walk)
    assert not sw.leaving_walk
    assert sw.command()[WalkCommand.names().index("vx")] > slowed
    # The wait starts over with the next request.
    drive(loop, port, 20, mode="stand", walk=walk)
    assert sw.mode == "walk"


def test_feet_offset_is_fore_and_aft_along_the_feet_heading(policies):
    loop, _ = make_loop(policies)
    sw, kin = loop.switcher, feet()
    nominal = load_model().key("nominal").qpos
    names = list(ROBOT.joint_names)
    q = nominal[kin.index.qpos].copy()
    offsets = []
    for stride in (0.0, 0.3):
        q[names.index("left_hip_pitch")], q[names.index("right_hip_pitch")] = -stride, stride
        xy, _ = kin.feet(nominal[:3], nominal[3:7], q)
        for yaw in (0.0, 1.2, -2.5):
            quat = np.array([np.cos(yaw / 2), 0.0, 0.0, np.sin(yaw / 2)])
            offsets.append(sw.feet_offset(dataclasses.replace(loop.state, torso_pos=nominal[:3],
                                                              torso_quat=quat, q=q.copy())))
        # Whatever the heading, the offset is the distance along the feet (x at heading 0).
        assert offsets[-3:] == pytest.approx([abs(xy[0, 0] - xy[1, 0])] * 3, abs=1e-9)
    assert offsets[0] == pytest.approx(0.0, abs=1e-9) and offsets[-1] > 0.1


def test_episodic_runs_to_its_end_then_stands(policies):
    loop, port = make_loop(policies)
    drive(loop, port, 1, mode="episodic", motion="wave")
    assert loop.switcher.mode == "episodic:wave"
    ticks = 1
    while loop.switcher.mode == "episodic:wave":
        # Requests during the motion are ignored; the request stays held (no replay after).
        drive(loop, port, 1, mode="walk" if ticks < 10 and ticks % 2 else "episodic", motion="wave",
              walk=WalkCommand(vx=0.3))
        ticks += 1
        assert ticks < 40
    assert ticks == 26  # 0.5 s at 50 Hz, plus the tick that switched back
    assert loop.switcher.mode == "stand"
    drive(loop, port, 5, mode="episodic", motion="wave")
    assert loop.switcher.mode == "stand", "a held episodic request must not replay the motion"
    port.send(CueMsg(cue="episodic", name="wave"))
    loop.tick()
    assert loop.switcher.mode == "episodic:wave", "a cue starts the motion again"


def test_actions_stay_continuous_across_switches(policies):
    loop, port = make_loop(policies)
    sw = loop.switcher
    drive(loop, port, 5, mode="stand")
    last_stand = sw.action_prev1.copy()
    before = sw.action_prev2.copy()
    port.send(PolicyMsg(mode="walk", walk=WalkCommand(vx=0.3)))
    # Observation the walking policy sees on its first tick: the standing policy's actions.
    sw.set_commands(walk=WalkCommand(vx=0.3))
    sw.request("walk")
    sw.update(loop.state)
    obs = sw.observation(loop.state)
    layout = sw.policy.layout
    np.testing.assert_allclose(obs[layout.slice("action_prev1")], last_stand, rtol=1e-6, atol=1e-7)
    np.testing.assert_allclose(obs[layout.slice("action_prev2")], before, rtol=1e-6, atol=1e-7)
    assert sw.mode == "walk"


def test_leaving_a_walk_restarts_the_frame_on_the_feet_and_standing_converges_from_there(policies):
    loop, port = make_loop(policies)
    sw = loop.switcher
    drive(loop, port, 40, mode="walk", walk=WalkCommand(vx=0.5, yaw_rate=0.5))
    walked = sw.path_frame.copy()
    while sw.mode == "walk":
        drive(loop, port, 1, mode="stand")
    # The first standing tick's observation has the frame on the feet, not where walking left it.
    feet_at_switch = sw.feet_frame(loop.state)
    assert np.linalg.norm(walked[:2] - feet_at_switch[:2]) > 0.1  # the fixed-base robot stayed behind
    frame_after_one_tick = sw.path_frame.copy()
    drive(loop, port, 1, mode="stand")
    # Standing converges from there (1 s time constant): a small step per tick, no jump.
    assert np.linalg.norm(sw.path_frame[:2] - frame_after_one_tick[:2]) < 0.01
    assert np.linalg.norm(frame_after_one_tick[:2] - feet_at_switch[:2]) < 0.02
    assert sw.switches[-1][:2] == ("walk", "stand")


def test_leaving_an_episodic_motion_restarts_the_frame_on_the_feet(policies):
    loop, port = make_loop(policies)
    sw = loop.switcher
    drive(loop, port, 1, mode="episodic", motion="wave")
    assert sw.mode == "episodic:wave"
    # A motion keeps its start frame to the end; put it where a spin that ended short of its
    # heading leaves it: 0.3 rad and 5 cm from the feet.
    sw.path_frame = sw.feet_frame(loop.state) + np.array([0.05, 0.0, 0.3])
    off = sw.path_frame.copy()
    while sw.mode == "episodic:wave":
        drive(loop, port, 1, mode="episodic", motion="wave")
        if sw.mode == "episodic:wave":
            np.testing.assert_array_equal(sw.path_frame, off)  # the motion's frame, untouched
    assert sw.switches[-1][:2] == ("episodic:wave", "stand")
    feet_now = sw.feet_frame(loop.state)
    assert abs(sw.path_frame[2] - feet_now[2]) < 0.01  # restarted, then one tick of standing
    assert np.linalg.norm(sw.path_frame[:2] - feet_now[:2]) < 0.01


def test_commands_are_clamped_to_the_trained_ranges(policies):
    loop, port = make_loop(policies)
    drive(loop, port, 2, mode="walk", walk=WalkCommand(vx=5.0, yaw_rate=-9.0, head_yaw=3.0))
    cmd = loop.switcher.command()
    names = WalkCommand.names()
    assert cmd[names.index("vx")] == pytest.approx(0.7)
    assert cmd[names.index("yaw_rate")] == pytest.approx(-1.8)
    drive(loop, port, 60, mode="walk", walk=WalkCommand(vx=5.0, yaw_rate=-9.0, head_yaw=3.0))
    assert loop.switcher.command()[names.index("head_yaw")] == pytest.approx(1.2)  # swept from standing's
    stand = loop.library.get("stand")
    bad = StandCommand(torso_height=float("nan"), torso_pitch=2.0).to_array()
    out = clamp_command(stand, bad)
    assert out[StandCommand.names().index("torso_height")] == pytest.approx(0.34)
    assert out[StandCommand.names().index("torso_pitch")] == pytest.approx(0.35)


def test_commands_reach_the_policy_at_most_at_the_trained_rate(policies):
    loop, port = make_loop(policies)
    sw = loop.switcher
    names = StandCommand.names()
    step = sweep_step(StandCommand.lower(), StandCommand.upper(), 0.02)
    # A jump (what the engine's head kinematics can send at a joint limit) becomes a sweep.
    drive(loop, port, 1, mode="stand", stand=StandCommand(torso_height=0.34))
    start = sw.command().copy()
    jump = StandCommand(torso_height=0.25, head_yaw=1.2, head_roll=-0.4)
    seen = []
    for _ in range(60):
        drive(loop, port, 1, mode="stand", stand=jump)
        seen.append(sw.command().copy())
    seen = np.array(seen)
    steps = np.abs(np.diff(np.vstack([start, seen]), axis=0))
    assert (steps <= step * (1 + 1e-6)).all()
    assert steps[0, names.index("head_yaw")] == pytest.approx(step[names.index("head_yaw")])
    np.testing.assert_allclose(seen[-1], jump.to_array())  # a full sweep within 1 s
    # Commands that already sweep at the rate, as training's and the evaluation's do, pass
    # bit for bit.
    current, target = seen[-1], StandCommand(torso_height=0.36, head_pitch=0.7).to_array()
    for _ in range(40):
        current = sweep(current, target, step)
        drive(loop, port, 1, mode="stand", stand=StandCommand.from_array(current))
        assert np.array_equal(sw.command(), current)
    # A walk takes over with the velocities of the moment and sweeps on from the standing
    # head command (next test).
    while sw.mode != "walk":
        drive(loop, port, 1, mode="walk", walk=WalkCommand(vx=0.7, head_yaw=-1.2))
    walk_names = WalkCommand.names()
    assert sw.command()[walk_names.index("vx")] == 0.7
    drive(loop, port, 1, mode="walk", walk=WalkCommand(vx=-0.5, head_yaw=-1.2))
    vx_step = sweep_step(WalkCommand.lower(), WalkCommand.upper(), 0.02)[walk_names.index("vx")]
    assert sw.command()[walk_names.index("vx")] == pytest.approx(0.7 - vx_step)


HEAD = ("head_height", "head_roll", "head_pitch", "head_yaw")


def test_the_head_command_carries_over_between_standing_and_walking(policies):
    loop, port = make_loop(policies)
    sw = loop.switcher
    sw.settle_timeout = 0.0  # the paper's rule: the switch comes at the next double support
    stand = StandCommand(head_pitch=-0.6, head_yaw=0.8, head_height=-0.05)
    walk = WalkCommand(head_pitch=0.6, head_yaw=-0.8, vx=0.5)
    drive(loop, port, 60, mode="stand", stand=stand)  # swept to the standing head
    stand_head = [stand.to_array()[StandCommand.names().index(n)] for n in HEAD]
    walk_head = [walk.to_array()[WalkCommand.names().index(n)] for n in HEAD]
    step = sweep_step(WalkCommand.lower(), WalkCommand.upper(), 0.02)
    head = [WalkCommand.names().index(n) for n in HEAD]
    drive(loop, port, 1, mode="walk", stand=stand, walk=walk)
    assert sw.mode == "walk"
    cmd = sw.command()
    # One tick's sweep from the standing head towards the walk's; the velocity as requested.
    np.testing.assert_allclose(cmd[head], stand_head + np.sign(np.subtract(walk_head, stand_head)) * step[head])
    assert cmd[WalkCommand.names().index("vx")] == 0.5
    drive(loop, port, 60, mode="walk", stand=stand, walk=walk)
    np.testing.assert_allclose(sw.command()[head], walk_head)  # swept there within a second
    # Back to standing: the standing head starts from the walk's.
    while sw.mode == "walk":
        drive(loop, port, 1, mode="stand", stand=stand, walk=walk)
    cmd = sw.command()
    step = sweep_step(StandCommand.lower(), StandCommand.upper(), 0.02)
    head = [StandCommand.names().index(n) for n in HEAD]
    np.testing.assert_allclose(cmd[head], walk_head + np.sign(np.subtract(stand_head, walk_head)) * step[head])
    torso = [i for i, n in enumerate(StandCommand.names()) if n not in HEAD]
    np.testing.assert_array_equal(cmd[torso], stand.to_array()[torso])


def test_missing_mode_is_reported_and_ignored(tmp_path):
    make_policy(tmp_path, "perpetual")
    loop, port = make_loop(tmp_path)
    drive(loop, port, 3, mode="walk", walk=WalkCommand(vx=0.3))
    assert loop.switcher.mode == "stand"
    state = port.states()[-1]
    assert "no_policy:walk" in state.faults and state.policy == "stand"
