"""Safety reactions, each on the twin: motion stop (and that it wins), homing, link loss on
the simulated clock, fall detection, failing policies, missing policy files."""

from __future__ import annotations

import numpy as np
import pytest

from puppet.clock import SimClock
from puppet.control.commands import WalkCommand
from puppet.control.disturbance import SMALL
from puppet.control.feet import FeetKinematics
from puppet.model import load_model
from puppet.onboard.loop import OnboardConfig, OnboardLoop
from puppet.onboard.ports import LocalPort
from puppet.onboard.safety import SafetyConfig, SafetyState, tilt
from puppet.onboard.twin import MujocoTwin
from puppet.policy import PolicyLibrary
from puppet.robot import ROBOT
from puppet.transport.messages import CueMsg, HeartbeatMsg, PolicyMsg
from test_policy import make_policy

_FEET = None


class RecordingTwin(MujocoTwin):
    """The twin, keeping every setpoint and gain written to it."""

    def __init__(self, *a, **kw):
        self.written: list[tuple[np.ndarray, float]] = []
        super().__init__(*a, **kw)

    def write_setpoints(self, setpoints, gain_scale=1.0):
        self.written.append((np.array(setpoints, dtype=float), float(gain_scale)))
        super().write_setpoints(setpoints, gain_scale)


@pytest.fixture(scope="module")
def policies(tmp_path_factory):
    d = tmp_path_factory.mktemp("safety_policies")
    make_policy(d, "perpetual", seed=1)
    make_policy(d, "periodic", seed=2)
    return d


def make_loop(folder, fixed_base=True, resume=True, **safety):
    global _FEET
    _FEET = _FEET or FeetKinematics()
    clock = SimClock()
    port = LocalPort(clock)
    twin = RecordingTwin(load_model(fixed_base=fixed_base), seed=0)
    loop = OnboardLoop(twin, PolicyLibrary.load(folder), port, clock, feet=_FEET,
                       config=OnboardConfig(safety=SafetyConfig(**safety)))
    if resume:
        port.send(PolicyMsg(resume=True))
        loop.tick()
    return loop, port, twin, clock


def drive(loop, port, ticks, **msg):
    for _ in range(ticks):
        port.send(PolicyMsg(**msg))
        loop.tick()


def test_startup_is_frozen_until_resume(policies):
    loop, port, twin, _ = make_loop(policies, resume=False)
    drive(loop, port, 10, mode="walk", walk=WalkCommand(vx=0.3))
    assert loop.safety.state == SafetyState.STARTUP
    assert port.states()[-1].policy == "startup"
    first = twin.written[0][0]
    assert all(np.array_equal(sp, first) and g == SafetyConfig().frozen_gain for sp, g in twin.written)
    drive(loop, port, 1, resume=True)
    assert loop.safety.state == SafetyState.ACTIVE and loop.switcher.mode == "stand"


def test_motion_stop_forces_stand_then_freezes_with_high_gains(policies):
    loop, port, twin, clock = make_loop(policies)
    drive(loop, port, 12, mode="walk", walk=WalkCommand(vx=0.4))
    assert loop.switcher.mode == "walk"
    t_stop = clock.now()
    drive(loop, port, 1, mode="walk", motion_stop=True, walk=WalkCommand(vx=0.4))
    # Forced at once, whatever the phase.
    assert loop.switcher.mode == "stand" and loop.safety.state == SafetyState.STOPPING
    n = len(twin.written)
    drive(loop, port, 24, mode="walk", walk=WalkCommand(vx=0.4), resume=False)
    assert loop.safety.state == SafetyState.STOPPING  # 0.48 s after the stop
    assert all(g == 1.0 for _, g in twin.written[n:])
    setpoints, q = loop.setpoints.copy(), loop.state.q.copy()  # what the freeze starts from
    drive(loop, port, 1, mode="walk", walk=WalkCommand(vx=0.4))
    assert loop.safety.state == SafetyState.STOPPED
    # The stiffness rises sixfold, the pull towards the setpoints does not jump.
    gain = SafetyConfig().frozen_gain
    np.testing.assert_allclose(gain * (loop.safety.frozen - q), setpoints - q, atol=1e-12)
    assert not np.allclose(loop.safety.frozen, setpoints)
    assert loop.safety.events[-1] == (pytest.approx(t_stop + 0.5), "stopping->motion_stop")
    n = len(twin.written)
    drive(loop, port, 20, mode="walk", walk=WalkCommand(vx=0.4))
    frozen = twin.written[n][0]
    assert all(np.array_equal(sp, frozen) and g == SafetyConfig().frozen_gain for sp, g in twin.written[n:])
    np.testing.assert_allclose(twin.actuators.gain_scale, SafetyConfig().frozen_gain)
    state = port.states()[-1]
    assert state.policy == "motion_stop" and "motion_stop" in state.faults


def test_motion_stop_wins_over_any_other_request(policies):
    loop, port, twin, _ = make_loop(policies)
    drive(loop, port, 1, mode="walk", walk=WalkCommand(vx=0.3), resume=False,
          motion_stop=True, home=True)
    assert loop.safety.state == SafetyState.STOPPING
    for _ in range(40):  # everything else asked at once, and again and again
        port.send(PolicyMsg(mode="walk", walk=WalkCommand(vx=0.3), motion_stop=True, resume=True))
        port.send(CueMsg(cue="walk", vx=0.3))
        port.send(PolicyMsg(mode="walk", walk=WalkCommand(vx=0.3), motion_stop=True, home=True))
        loop.tick()
        assert loop.switcher.mode == "stand"
        assert loop.safety.state in (SafetyState.STOPPING, SafetyState.STOPPED)
        assert not loop.safety.homing
    # Only an explicit resume (a rising edge without a stop in the same message) leaves it.
    drive(loop, port, 1, mode="stand")
    drive(loop, port, 1, mode="stand", resume=True)
    assert loop.safety.state == SafetyState.ACTIVE


def test_resume_from_motion_stop_is_continuous(policies):
    loop, port, twin, _ = make_loop(policies)
    drive(loop, port, 1, motion_stop=True)
    drive(loop, port, 30)
    assert loop.safety.state == SafetyState.STOPPED
    # Frozen setpoints a little off the pose, as they are when they hold it against gravity.
    gain, q = SafetyConfig().frozen_gain, loop.state.q.copy()
    loop.safety.frozen = q + 0.005
    n = len(twin.written)
    drive(loop, port, 1, resume=True)
    first_setpoint, first_gain = twin.written[n]
    # The gains fall back to 1 and the setpoints move out by the same factor: the pull
    # kP g (s - q) carries on, and the policy's first low-level step moves it little.
    assert first_gain == 1.0
    np.testing.assert_allclose(first_setpoint - q, gain * 0.005, atol=0.003)


def test_homing_only_in_motion_stop_and_slowly(policies):
    cfg = SafetyConfig()
    loop, port, twin, _ = make_loop(policies)
    drive(loop, port, 1, home=True)
    assert not loop.safety.homing  # refused while active
    drive(loop, port, 1, home=False, motion_stop=True)
    drive(loop, port, 30)
    # Put the frozen pose away from home, by different amounts per joint, to see the motion.
    start = ROBOT.nominal + np.linspace(-0.3, 0.3, ROBOT.num_joints)
    loop.safety.frozen = start.copy()
    n = len(twin.written)
    drive(loop, port, 1, home=True)
    assert loop.safety.homing
    drive(loop, port, 100)
    sps = np.array([sp for sp, _ in twin.written[n:]])
    steps = np.abs(np.diff(sps, axis=0))
    assert steps.max() <= cfg.homing_speed / 600 + 1e-12
    np.testing.assert_allclose(sps[-1], ROBOT.nominal, atol=1e-9)
    # A straight line in joint space: every pose on the way lies between the two, and the
    # joints arrive together.
    travelled = (sps - start) / (ROBOT.nominal - start)
    np.testing.assert_allclose(travelled, travelled[:, :1] * np.ones(ROBOT.num_joints), atol=1e-9)
    arrived = np.argmax(np.isclose(sps, ROBOT.nominal, atol=1e-12, rtol=0), axis=0)
    assert arrived.min() == arrived.max() > 0
    assert not loop.safety.homing
    assert all(g == cfg.frozen_gain for _, g in twin.written[n:])


def test_link_loss_timed_on_the_simulated_clock(policies):
    loop, port, twin, clock = make_loop(policies)
    drive(loop, port, 20, mode="walk", walk=WalkCommand(vx=0.4))
    t_last = clock.now() - 0.02  # the last message arrived at the previous tick's poll
    while loop.safety.state == SafetyState.ACTIVE:
        loop.tick()  # silence
    lost = [t for t, e in loop.safety.events if e == "active->link_loss"][0]
    assert lost - t_last > 0.25 and lost - t_last <= 0.25 + 0.02 + 1e-9
    assert "link_loss" in port.states()[-1].faults
    # The walk ends at double support, then standing, then motion stop.
    while loop.switcher.mode == "walk":
        loop.tick()
    assert loop.library.get("walk").metadata.walk.in_double_support(loop.switcher.switches[-1][2])
    for _ in range(40):
        loop.tick()
    assert loop.safety.state == SafetyState.STOPPED
    # Messages alone do not recover (heartbeat, commands); an explicit resume does.
    port.send(HeartbeatMsg())
    drive(loop, port, 10, mode="walk", walk=WalkCommand(vx=0.3))
    assert loop.safety.state == SafetyState.STOPPED and loop.switcher.mode == "stand"
    drive(loop, port, 1, mode="stand", resume=True)
    assert loop.safety.state == SafetyState.ACTIVE
    assert "link_loss" not in port.states()[-1].faults


def test_link_loss_timeout_is_configurable(policies):
    loop, port, _, clock = make_loop(policies, link_timeout_s=1.0)
    t0 = clock.now()
    while loop.safety.state == SafetyState.ACTIVE:
        loop.tick()
    assert loop.safety.events[-1][0] - t0 == pytest.approx(1.0, abs=0.03)


def test_fall_is_detected_and_reported(policies):
    # Free-standing, the untrained test policy cannot balance: the twin falls over.
    loop, port, twin, _ = make_loop(policies, fixed_base=False)
    for _ in range(200):
        port.send(PolicyMsg(mode="stand"))
        loop.tick()
        if loop.safety.state == SafetyState.FALLEN:
            break
    assert loop.safety.state == SafetyState.FALLEN
    s = loop.state
    assert s.body_ground_contact or tilt(s.torso_quat) > SafetyConfig().tilt_limit
    n = len(twin.written)
    drive(loop, port, 5, mode="walk", walk=WalkCommand(vx=0.3))
    frozen = twin.written[n][0]
    assert all(np.array_equal(sp, frozen) and g == SafetyConfig().fall_gain
               for sp, g in twin.written[n:])
    state = port.states()[-1]
    assert state.policy == "fall" and "fall" in state.faults
    # Resume leads to motion stop (frozen, high gains), never straight back to a policy.
    drive(loop, port, 1, resume=True)
    assert loop.safety.state in (SafetyState.STOPPED, SafetyState.FALLEN)
    assert not loop.safety.runs_policy


def test_tilt():
    assert tilt(np.array([1.0, 0, 0, 0])) == pytest.approx(0.0)
    a = 0.9
    assert tilt(np.array([np.cos(a / 2), np.sin(a / 2), 0, 0])) == pytest.approx(a)


def test_non_finite_walk_policy_never_reaches_the_drives(tmp_path):
    make_policy(tmp_path, "perpetual", seed=1)
    make_policy(tmp_path, "periodic", nan=True)
    loop, port, twin, _ = make_loop(tmp_path)
    drive(loop, port, 10, mode="walk", walk=WalkCommand(vx=0.3))
    assert all(np.all(np.isfinite(sp)) for sp, _ in twin.written)
    assert loop.switcher.mode == "stand" and loop.safety.state == SafetyState.ACTIVE
    assert "walk" not in loop.library  # taken out of service
    faults = port.states()[-1].faults
    assert "policy_error" in faults and "no_policy:walk" in faults


def test_non_finite_stand_policy_leads_to_motion_stop(tmp_path):
    make_policy(tmp_path, "perpetual", nan=True)
    loop, port, twin, _ = make_loop(tmp_path)
    drive(loop, port, 5, mode="stand")
    assert all(np.all(np.isfinite(sp)) for sp, _ in twin.written)
    assert loop.safety.state == SafetyState.STOPPED
    state = port.states()[-1]
    assert state.policy == "motion_stop" and "policy_error" in state.faults
    drive(loop, port, 1, resume=True)  # nothing to hand over to
    assert loop.safety.state == SafetyState.STOPPED


def test_no_policy_files_stays_safe(tmp_path):
    loop, port, twin, _ = make_loop(tmp_path / "empty")
    drive(loop, port, 10, mode="walk", walk=WalkCommand(vx=0.3), resume=True)
    assert loop.safety.state == SafetyState.STARTUP
    state = port.states()[-1]
    assert state.policy == "startup" and "no_policy:stand" in state.faults
    first = twin.written[0][0]
    assert all(np.array_equal(sp, first) for sp, _ in twin.written)


def test_frozen_startup_holds_the_free_standing_twin_upright():
    """Startup and motion stop freeze with high gains: stiff enough that the twin stands as a statue."""
    twin = MujocoTwin(seed=0)
    for _ in range(3 * 600):
        twin.write_setpoints(ROBOT.nominal, SafetyConfig().frozen_gain)
        twin.step()
    state = twin.read_state()
    assert not state.body_ground_contact
    assert state.torso_pos[2] > 0.3


def test_a_frozen_twin_mostly_stands_through_the_small_pushes():
    """A statue cannot lean into a push, and its centre of mass is 4 cm ahead of the heels: the
    small pushes of head and pelvis together can tip it. Stiff joints keep it from sagging
    towards that edge first: at the old 6x gains (kD scaled as kP) 4 of these 8 seeds fell
    within 30 s, 1 at 80x."""
    falls = 0
    for seed in range(8):
        twin = MujocoTwin(seed=seed, disturbances=SMALL)
        for k in range(30 * 600):
            twin.write_setpoints(ROBOT.nominal, SafetyConfig().frozen_gain)
            twin.step()
            if k % 60 == 0 and twin.read_state().body_ground_contact:
                falls += 1
                break
    assert falls <= 2


def test_a_non_finite_state_estimate_holds_one_tick_and_keeps_the_policy(policies):
    loop, port, twin, _ = make_loop(policies)
    drive(loop, port, 3)
    held = loop.lowlevel.current[0].copy()
    real_read = twin.read_state

    def broken_state():
        s = real_read()
        s.torso_linvel[:] = np.nan
        return s

    loop.state = broken_state()
    drive(loop, port, 1)
    assert "non_finite_observation" in loop.safety.faults
    np.testing.assert_array_equal(loop.lowlevel.current[0], held)
    assert "stand" in loop.library and loop.safety.state == SafetyState.ACTIVE
    drive(loop, port, 2)  # the next good estimate is acted on again
    assert loop.switcher.mode == "stand" and "stand" in loop.library


def test_a_message_that_fails_to_apply_is_counted_not_fatal(policies, monkeypatch):
    loop, port, _, _ = make_loop(policies)

    def boom(msg, now):
        raise RuntimeError("handler bug")

    monkeypatch.setattr(loop, "_policy_msg", boom)
    drive(loop, port, 2)
    assert "message_error" in loop.safety.faults
    assert loop.ticks >= 3
