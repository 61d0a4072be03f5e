"""The onboard loop: the same observation and path frame as training, telemetry that passes
the protocol's validation with real numbers, show functions on the twin, audio from messages
and actuator speeds, and the in-process port."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from puppet.clock import SimClock
from puppet.control import path_frame as pf
from puppet.control.commands import ShowCommand, StandCommand
from puppet.control.feet import FeetKinematics
from puppet.control.rotations import rotate_inverse, yaw_of
from puppet.model import load_model
from puppet.onboard.audio import AudioEngine, ClipLibrary, NullSink
from puppet.onboard.backend import RobotState
from puppet.onboard.loop import OnboardLoop
from puppet.onboard.ports import LocalPort
from puppet.onboard.switcher import DT, Switcher
from puppet.onboard.thermal import Battery, MotorThermal
from puppet.onboard.twin import MujocoTwin
from puppet.policy import PolicyLibrary
from puppet.robot import ROBOT
from puppet.transport.codec import decode, encode
from puppet.transport.messages import AudioMsg, HeartbeatMsg, PolicyMsg, ShowMsg, StateMsg
from test_policy import make_policy

J = ROBOT.num_joints


@pytest.fixture(scope="module")
def policies(tmp_path_factory):
    d = tmp_path_factory.mktemp("onboard_policies")
    make_policy(d, "perpetual", seed=1)
    return d


@pytest.fixture(scope="module")
def feet():
    return FeetKinematics()


def test_runtime_builds_the_training_observation_and_path_frame(policies, feet):
    from sim.envs.env import EnvConfig, PuppetEnv
    from sim.envs.tasks import StandTask

    env = PuppetEnv(StandTask(), EnvConfig(num_envs=1, randomize=False, disturbances=False,
                                           num_threads=1))
    ph = env.physics

    def sensed_feet():
        xy = np.stack([ph.sensor("left_foot_pos")[:, :2], ph.sensor("right_foot_pos")[:, :2]], 1)
        yaw = np.stack([yaw_of(ph.sensor("left_foot_quat")), yaw_of(ph.sensor("right_foot_quat"))], 1)
        return pf.feet_frame(xy, yaw)

    # Feet from the state estimate's kinematics = the training sensors (exact after a reset,
    # where the sensors are computed for the present state).
    pos, quat, _, _ = env.torso()
    np.testing.assert_allclose(feet.frame(pos[0], quat[0], env.q[0]), sensed_feet()[0], atol=1e-9)
    rng = np.random.default_rng(0)
    for _ in range(5):
        env.step(rng.normal(0, 0.1, (1, J)))
    pos, quat, linvel, angvel_world = env.torso()
    state = RobotState(
        t=0.0, q=env.q[0], qdot=env.qdot[0], torso_pos=pos[0], torso_quat=quat[0],
        torso_linvel=rotate_inverse(quat, linvel)[0], torso_angvel=env.physics.qvel[0, 3:6],
        tau=np.zeros(J), tau_lower=np.zeros(J), tau_upper=np.zeros(J),
        foot_contact=np.zeros(2, bool), body_ground_contact=False, self_collision=False)
    sw = Switcher(PolicyLibrary.load(policies), feet)
    sw.path_frame = env.path_frame[0].copy()
    sw.action_prev1, sw.action_prev2 = env.action_prev1[0].copy(), env.action_prev2[0].copy()
    sw.set_commands(stand=StandCommand.from_array(env.command[0]))
    _, critic = env.observations()
    np.testing.assert_array_equal(sw.observation(state), critic[0, :env.layout.size])

    # One standing period of path-frame dynamics, as the training task does it. (After a
    # step the training sensors are those of the step's start, 1/600 s old: hence atol.)
    target = sensed_feet()
    expected = pf.project(pf.converge(env.path_frame, target, DT), pos[:, :2], yaw_of(quat))
    sw.advance(state)
    np.testing.assert_allclose(sw.path_frame, expected[0], atol=1e-4)
    env.close()


def run_loop(policies, feet, ticks=100, audio=None, **msg):
    clock = SimClock()
    port = LocalPort(clock)
    twin = MujocoTwin(load_model(fixed_base=True), seed=0)
    loop = OnboardLoop(twin, PolicyLibrary.load(policies), port, clock, audio=audio, feet=feet)
    port.send(PolicyMsg(resume=True))
    for _ in range(ticks):
        port.send(PolicyMsg(mode="stand", **msg))
        loop.tick()
    return loop, port, twin


def test_telemetry_every_tick_passes_protocol_validation(policies, feet):
    loop, port, _ = run_loop(policies, feet, ticks=60)
    states = port.states()
    assert len(states) == 60
    beats = [m for m in port.sent if isinstance(m, HeartbeatMsg)]
    assert len(beats) == 12  # 10 Hz
    secret = b"telemetry-test-secret-000"
    s = replace(states[-1], robot="tiny", sender="onboard-1")  # the publisher stamps these
    back = decode(encode(s, secret), secret)  # the full wire check: JSON, ranges, lengths
    assert isinstance(back, StateMsg)
    assert back.policy == "stand" and back.phase is None
    for name in ("q", "qdot", "q_des", "tau", "tau_limit", "motor_temp"):
        assert len(getattr(back, name)) == J
    assert np.all(np.array(back.tau_limit) > 0)
    assert back.link["received"] == 61 and back.link["rate_hz"] > 0
    np.testing.assert_allclose(back.q_des, loop.setpoints)
    assert 30.0 < back.battery_v < 42.0


def test_motor_temperatures_rise_with_torque_and_the_battery_sags():
    thermal = MotorThermal()
    tau = np.full(J, 10.0)
    for _ in range(50 * 60):
        thermal.update(tau, DT)
    assert np.all(thermal.temperature > 25.5)
    a1 = [i for i, j in enumerate(ROBOT.joints) if j.actuator == "A1"]
    steady = 25 + 0.3 * (10 / 1.1) ** 2 * 1.5
    assert thermal.temperature[a1[0]] < steady
    thermal.update(tau, 1e6)
    assert thermal.temperature[a1[0]] == pytest.approx(steady)
    idle, loaded = Battery(), Battery()
    for _ in range(100):
        idle.update(0.0, DT)
        loaded.update(400.0, DT)
    assert loaded.voltage < idle.voltage < idle.cells * 4.2
    assert loaded.soc < idle.soc < 1.0


def test_show_functions_reach_the_twin(policies, feet):
    clock = SimClock()
    port = LocalPort(clock)
    twin = MujocoTwin(load_model(fixed_base=True), seed=0)
    loop = OnboardLoop(twin, PolicyLibrary.load(policies), port, clock, feet=feet)
    show = ShowCommand(left_antenna=0.8, right_antenna=-2.0, left_eye_r=1.0, left_eye_g=0.0,
                       left_eye_b=0.0, lamp=0.7, right_eye_radius=0.2)
    port.send(ShowMsg(show=show))
    for _ in range(50):
        loop.tick()
    assert twin.show == show.clamped()  # applied in any safety state; clamped
    lamp = twin.model.light(ROBOT.show.lamp_light).id
    assert twin.model.light_diffuse[lamp][0] == pytest.approx(1.5 * 0.7)
    eye = twin.model.geom(ROBOT.show.eye_geoms[0]).id
    np.testing.assert_allclose(twin.model.geom_rgba[eye, :3], [1.0, 0.0, 0.0])
    ant = twin.model.joint(ROBOT.show.antenna_joints[1]).qposadr[0]
    assert twin.data.qpos[ant] < -1.0  # the antenna moved towards its clamped -1.5 rad


def test_audio_follows_messages_and_actuator_speeds(policies, feet):
    library = ClipLibrary()
    audio = AudioEngine(library, NullSink(library.rate))
    clock = SimClock()
    port = LocalPort(clock)
    twin = MujocoTwin(load_model(fixed_base=True), seed=0)
    loop = OnboardLoop(twin, PolicyLibrary.load(policies), port, clock, audio=audio, feet=feet)
    port.send(AudioMsg(action="play", clip="chirp"))
    port.send(AudioMsg(action="level", level="toggle"))
    loop.tick()
    assert [v.clip.name for v in audio.mixer.voices] == ["chirp"]
    assert audio.mixer.level.level == "half"
    for _ in range(24):
        loop.tick()
    assert audio.time == pytest.approx(clock.now(), abs=0.011)  # rendered up to the loop time
    assert audio.sink.frames > 0.45 * library.rate
    assert audio.mixer.gear.speed == pytest.approx(np.abs(loop.state.qdot).mean())
