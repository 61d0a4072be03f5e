"""The handover banks: states the walking policy reaches at a double-support window and states
the standing policy holds, recorded once, and the other task's starts placed on its own path
frame from them."""

import json
import re
from dataclasses import fields
from pathlib import Path

import numpy as np
import pytest

from puppet.control.commands import StandCommand, WalkCommand
from puppet.control.lowlevel import LowPassFilter, action_to_target, target_to_action
from puppet.control.rotations import quat_from_yaw, quat_mul
from puppet.policy.policy import Policy
from puppet.robot import ROBOT
from sim.envs.env import EnvConfig, PuppetEnv
from sim.envs.tasks import EpisodicTask, StandTask, WalkTask
from sim.handover_bank import (HandoverBank, HandoverBankError, _feet_frame, from_frame, record, record_motion_ends, recording_env,
                               to_frame)
from sim.reference.state import RefState
from tests.test_env import train_then_resume

WALKING = Path(__file__).resolve().parents[1] / "policies" / "preliminary" / "walking.onnx"
STANDING = WALKING.with_name("standing.onnx")
MOTIONS = [WALKING.with_name("tantrum.onnx"), WALKING.with_name("jump.onnx")]


def _recorded(tmp_path_factory, policy: Path) -> Path:
    path = tmp_path_factory.mktemp("bank") / f"{policy.stem}_bank.npz"
    record(policy, 48, seed=2, num_envs=24, min_seconds=1.0).save(path)
    return path


@pytest.fixture(scope="module")
def bank_file(tmp_path_factory):
    return _recorded(tmp_path_factory, WALKING)


@pytest.fixture(scope="module")
def standing_bank_file(tmp_path_factory):
    return _recorded(tmp_path_factory, STANDING)


@pytest.fixture(scope="module")
def motion_end_bank_file(tmp_path_factory, standing_bank_file):
    path = tmp_path_factory.mktemp("bank") / "motion_end_bank.npz"
    record_motion_ends(MOTIONS, 48, seed=2, num_envs=24, stand_bank=standing_bank_file).save(path)
    return path


def _random_states(rng, n) -> RefState:
    J = ROBOT.num_joints
    quat = quat_mul(quat_from_yaw(rng.uniform(-np.pi, np.pi, n)),
                    np.column_stack([np.ones(n), rng.normal(0, 0.1, (n, 3))]))
    quat /= np.linalg.norm(quat, axis=1, keepdims=True)
    return RefState(rng.normal(0, 1, (n, 3)), quat, rng.normal(0, 1, (n, 3)), rng.normal(0, 1, (n, 3)),
                    rng.normal(0, 1, (n, J)), rng.normal(0, 1, (n, J)), rng.random((n, 2)) < 0.5)


def test_frame_change_round_trips_and_keeps_height_and_speed():
    rng = np.random.default_rng(0)
    world = _random_states(rng, 50)
    frame = np.column_stack([rng.normal(0, 2, (50, 2)), rng.uniform(-np.pi, np.pi, 50)])
    local = to_frame(world, frame)
    np.testing.assert_allclose(local.torso_pos[:, 2], world.torso_pos[:, 2])
    np.testing.assert_allclose(np.linalg.norm(local.torso_linvel, axis=1), np.linalg.norm(world.torso_linvel, axis=1))
    back = from_frame(local, frame)
    for f in fields(RefState):
        np.testing.assert_allclose(getattr(back, f.name), getattr(world, f.name), atol=1e-12)


def test_recorded_states_are_the_walking_policys_at_a_window_start_after_walking(bank_file):
    bank = HandoverBank.load(bank_file)
    assert len(bank) == 48
    timing = Policy(WALKING).metadata.walk
    assert bank.policy == str(WALKING) and bank.from_mode == "walk" and bank.meta["robot_hash"] == ROBOT.hash()
    speed = np.linalg.norm(bank.states.torso_linvel[:, :2], axis=1)
    assert np.median(speed) > 0.1  # the walk's momentum, not a standing start
    assert np.mean(bank.states.contact.all(axis=1)) > 0.8  # both feet down at a window's start
    # In the feet frame the torso stands over the feet, heading roughly along them.
    assert np.all(np.linalg.norm(bank.states.torso_pos[:, :2], axis=1) < 0.15)
    assert timing.double_support  # the windows the recorder watched
    # The velocity commands span the walking ranges, not only the default.
    vx = bank.command[:, WalkCommand.names().index("vx")]
    assert vx.min() < -0.1 and vx.max() > 0.3


def _started_from(task, mode: str, bank_file) -> tuple[PuppetEnv, HandoverBank, list[int]]:
    """An environment of ``task`` whose every episode started from the bank at ``bank_file``
    (the task's starts from ``mode``: walk, stand or episodic), the bank, and the bank row each
    robot started from (its joints, as the reset clips them)."""
    bank = HandoverBank.load(bank_file)
    setattr(task, f"{mode}_start_probability", 1.0)
    setattr(task, f"{mode}_bank", bank)
    env = PuppetEnv(task, EnvConfig(num_envs=16, seed=4, init_joint_noise=0.0, randomize=False,
                                    disturbances=False))
    bank_q = np.clip(bank.states.q, ROBOT.lower, ROBOT.upper)
    rows = [int(np.argmin(np.abs(bank_q - q).max(axis=1))) for q in env.q]
    np.testing.assert_allclose(bank_q[rows], env.q, atol=1e-9)
    return env, bank, rows


def test_walk_starts_from_a_bank_stand_on_the_standing_path_frame_with_the_walks_actions(bank_file):
    task = StandTask()
    env, bank, rows = _started_from(task, "walk", bank_file)
    # Every start is a bank state placed so that its feet frame is the episode's path frame:
    # exactly where the reset left the legs as recorded, within a few mm and mrad where it
    # clipped a leg joint to its range, which moves a foot.
    feet = env.feet_frame()
    off = np.column_stack([feet[:, :2] - env.path_frame[:, :2],
                           np.angle(np.exp(1j * (feet[:, 2] - env.path_frame[:, 2])))])
    legs = ROBOT.indices("leg")
    as_recorded = np.all(bank.states.q[rows][:, legs] == env.q[:, legs], axis=1)
    assert as_recorded.sum() >= 8
    np.testing.assert_allclose(off[as_recorded], 0.0, atol=1e-6)
    np.testing.assert_allclose(off, 0.0, atol=3e-3)
    # The walking policy's last actions are the history, and the low-level control goes on from
    # its last target with the filter where the walk left it.
    h = bank.history
    np.testing.assert_allclose(env.action_prev1, h.actions[rows, 0])
    np.testing.assert_allclose(env.action_prev2, h.actions[rows, 1])
    np.testing.assert_allclose(env.lowlevel.current, action_to_target(h.actions[rows, 0]))
    np.testing.assert_allclose(env.lowlevel.filter.z1, h.filter_state[rows, 0])
    np.testing.assert_allclose(env.lowlevel.filter.z2, h.filter_state[rows, 1])
    assert np.abs(env.action_prev1 - target_to_action(env.q)).max() > 0.1  # not a held pose
    # The filter is mid-motion: its next output is not its input settled.
    settled = LowPassFilter(env.lowlevel.current.shape)
    settled.reset(env.lowlevel.current)
    moving = env.lowlevel.filter
    assert np.abs(settled.z1 - moving.z1).max() > 1e-3
    _, _, linvel, _ = env.torso()
    assert np.median(np.linalg.norm(linvel[:, :2], axis=1)) > 0.1
    env.close()


def test_recorded_standing_states_are_the_standing_policys_on_its_path_frame(standing_bank_file):
    bank = HandoverBank.load(standing_bank_file)
    assert len(bank) == 48 and bank.from_mode == "stand" and bank.policy == str(STANDING)
    assert bank.command.shape == (48, len(StandCommand.names()))
    speed = np.linalg.norm(bank.states.torso_linvel[:, :2], axis=1)
    assert np.median(speed) < 0.05  # standing: at most a sway
    assert np.mean(bank.states.contact.all(axis=1)) > 0.95  # both feet down
    # On standing's path frame, which follows the feet: the torso stands near its origin.
    assert np.all(np.linalg.norm(bank.states.torso_pos[:, :2], axis=1) < 0.1)
    # The commands span the standing ranges: states under many commands, not the default's.
    pitch = bank.command[:, StandCommand.names().index("head_pitch")]
    assert pitch.min() < -0.2 and pitch.max() > 0.2
    # The history is the policy's own control, not a held pose.
    assert np.abs(bank.history.actions[:, 0] - target_to_action(bank.states.q)).max() > 0.02


def test_the_small_pushes_record_under_the_criterions_table_without_the_large_push(standing_bank_file):
    from puppet.control.disturbance import ALL

    quiet = recording_env("walk", num_envs=4)
    assert quiet.disturbances is None
    env = recording_env("stand", num_envs=16, small_pushes=True)
    scales = {c.name: env.disturbances.category_scale(c.name) for c in ALL}
    assert scales == {"short_small": 1.0, "long_small": 1.0, "short_large": 0.0}
    for _ in range(100):  # 2 s: the small pushes come within it on most robots, the large never
        env.step(np.zeros((16, ROBOT.num_joints)))
        assert np.abs(env.disturbances.wrenches()).max() <= 5.0 + 1e-9  # the small table: 5 N a component
    assert env.disturbances.wrench.any()
    assert HandoverBank.load(standing_bank_file).meta["small_pushes"] is False
    pushed = record(STANDING, 8, seed=2, num_envs=8, min_seconds=0.5, small_pushes=True)
    assert len(pushed) == 8 and pushed.meta["small_pushes"] is True


def _assert_placed_with_history(env: PuppetEnv, bank: HandoverBank, rows: list[int]) -> None:
    """Each robot of ``env`` starts from its bank row, placed on the episode's path frame as
    the state stood on the outgoing policy's, and with that policy's control history."""
    local = to_frame(RefState(*env.torso(), env.q, env.qdot, env.foot_contact()), env.path_frame)
    np.testing.assert_allclose(local.torso_pos[:, :2], bank.states.torso_pos[rows, :2], atol=1e-6)
    # (to within a mm in height: the reset lifts the base until no sole penetrates the floor,
    # as a standing foot in contact does by a fraction of a mm)
    np.testing.assert_allclose(local.torso_pos[:, 2], bank.states.torso_pos[rows, 2], atol=1e-3)
    np.testing.assert_allclose(local.torso_quat, bank.states.torso_quat[rows], atol=1e-6)
    # The outgoing policy's last actions and filter state go on into the episode.
    h = bank.history
    np.testing.assert_allclose(env.action_prev1, h.actions[rows, 0])
    np.testing.assert_allclose(env.action_prev2, h.actions[rows, 1])
    np.testing.assert_allclose(env.lowlevel.filter.z1, h.filter_state[rows, 0])


def test_stand_starts_from_a_bank_walk_on_standings_path_frame_with_its_actions_and_head(standing_bank_file):
    task = WalkTask()
    env, bank, rows = _started_from(task, "stand", standing_bank_file)
    _assert_placed_with_history(env, bank, rows)
    # The walk's head command begins at the standing command's, the velocities as drawn.
    head = ["head_height", "head_roll", "head_pitch", "head_yaw"]
    walk_head = [WalkCommand.names().index(n) for n in head]
    stand_head = [StandCommand.names().index(n) for n in head]
    np.testing.assert_allclose(env.command[:, walk_head], bank.command[rows][:, stand_head], atol=1e-6)
    vel = [WalkCommand.names().index(n) for n in ("vx", "vy", "yaw_rate")]
    np.testing.assert_array_equal(env.command[:, vel], env.command_target[:, vel])
    env.close()


def test_stand_starts_from_a_bank_begin_an_episodic_motion_at_its_start_from_standings_state(standing_bank_file):
    task = EpisodicTask("tantrum")
    env, bank, rows = _started_from(task, "stand", standing_bank_file)
    _assert_placed_with_history(env, bank, rows)
    np.testing.assert_array_equal(env.phase, 0.0)  # where the switcher starts every motion
    env.close()
    # Without the flag the motion starts along its reference (mostly not at phase 0), off the bank.
    plain = PuppetEnv(EpisodicTask("tantrum"), EnvConfig(num_envs=16, seed=4, init_joint_noise=0.0,
                                                         randomize=False, disturbances=False))
    assert np.mean(plain.phase > 0.0) > 0.5
    ref, _ = plain.task.reference(plain.path_frame, plain.phase, plain.command)
    np.testing.assert_allclose(plain.q, np.clip(ref.q, ROBOT.lower, ROBOT.upper), atol=1e-9)
    plain.close()


def test_motion_end_states_are_each_motions_end_pose_on_the_feet_in_equal_shares(motion_end_bank_file):
    from sim.reference.episodic import EpisodicMotion

    bank = HandoverBank.load(motion_end_bank_file)
    assert len(bank) == 48 and bank.from_mode == "episodic" and bank.command.shape == (48, 0)
    assert bank.meta["motions"] == ["tantrum", "jump"]
    for k, name in enumerate(bank.meta["motions"]):
        share = bank.states.take(slice(24 * k, 24 * (k + 1)))
        end = EpisodicMotion.load(name).evaluate(np.zeros((1, 3)), np.ones(1))
        # The pose at the motion's end (which tick: the test below), the torso over the feet.
        end_error = np.abs(share.q - end.q).mean(axis=1)
        assert np.all(end_error < 0.15), (name, end_error.max())
        assert np.all(np.linalg.norm(share.torso_pos[:, :2], axis=1) < 0.15)
    # The episodic policies' own control: their last actions, not a held pose.
    held = target_to_action(np.clip(bank.states.q, ROBOT.lower, ROBOT.upper))
    assert np.abs(bank.history.actions[:, 0] - held).mean() > 1e-3
    assert np.isfinite(bank.history.filter_state).all()


def test_a_motion_end_is_the_state_after_the_tick_that_takes_the_phase_to_1(standing_bank_file):
    from puppet.control.phase import advance_episodic
    from puppet.robot import POLICY_DT

    policy, n = Policy(MOTIONS[1]), 6  # the jump, the shortest motion
    bank = record_motion_ends([MOTIONS[1]], n, seed=5, num_envs=n, stand_bank=standing_bank_file)
    # The runtime's phase from 0 (the switcher's start) to 1: the ticks a motion takes.
    ticks, phase = 0, np.zeros(1)
    while phase[0] < 1.0:
        phase, ticks = advance_episodic(phase, policy.metadata.duration, POLICY_DT), ticks + 1
    # Replay the recorder's rollout; a robot is at its motion's end after that many ticks of
    # its episode (one that fell in between has started again).
    env = recording_env("episodic", seed=5, num_envs=n, motion="jump", stand_bank=HandoverBank.load(standing_bank_file))
    name, obs, ends = policy.session.get_inputs()[0].name, env.observations()[0], []
    while len(ends) < n:
        a = policy.session.run(None, {name: obs.astype(np.float32)})[0].astype(float)
        (obs, _), _, _, _, _ = env.step(np.clip(a, -policy.action_clip, policy.action_clip))
        for i in np.nonzero(env.episode_length == ticks)[0]:
            world = RefState(*(x[[i]] for x in env.torso()), env.q[[i]], env.qdot[[i]], env.foot_contact()[[i]])
            ends.append((to_frame(world, _feet_frame(env, np.array([i]))), env.action_prev1[i].copy()))
    env.close()
    for row, (state, action) in enumerate(ends[:n]):
        np.testing.assert_allclose(bank.states.q[row], state.q[0], atol=1e-5)
        np.testing.assert_allclose(bank.states.torso_pos[row], state.torso_pos[0], atol=1e-5)
        np.testing.assert_allclose(bank.history.actions[row, 0], action, atol=1e-5)


def test_standing_starts_from_a_motions_end_on_its_frame_with_its_control_and_its_own_command(motion_end_bank_file):
    task = StandTask()
    env, bank, rows = _started_from(task, "episodic", motion_end_bank_file)
    _assert_placed_with_history(env, bank, rows)
    # The switcher gives standing the command of the moment: the episode's, as drawn.
    np.testing.assert_array_equal(env.command, env.command_target)
    env.close()
    # Beside walk starts, each start is one or the other.
    task.walk_start_probability, task.episodic_start_probability = 0.5, 0.5
    rng = np.random.default_rng(3)
    frame = np.zeros((200, 3))
    ref, history = task.start_state(rng, frame, np.zeros(200), task.sample_commands(rng, 200))
    from_bank = history.given()
    assert 20 < from_bank.sum() < 80  # half the half not taken by the walk starts (reference walks hold none)
    bank_q = np.clip(bank.states.q, ROBOT.lower, ROBOT.upper)
    matched = [np.abs(bank_q - q).max(axis=1).min() < 1e-9 for q in np.clip(ref.q, ROBOT.lower, ROBOT.upper)]
    np.testing.assert_array_equal(matched, from_bank)


def test_motion_end_recording_refuses_other_policies_and_a_walking_bank(bank_file, tmp_path, capsys):
    from sim.handover_bank import main

    with pytest.raises(ValueError, match="give only episodic policies"):
        record_motion_ends([MOTIONS[0], STANDING], 8, num_envs=4)
    with pytest.raises(HandoverBankError, match="meta.from_mode: 'walk'"):
        record_motion_ends(MOTIONS, 8, num_envs=4, stand_bank=bank_file)
    with pytest.raises(SystemExit):
        main([str(MOTIONS[0]), str(WALKING), "--out", str(tmp_path / "x.npz")])
    assert "episodic policies only; got episodic, periodic" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        main([str(WALKING), "--stand-start-bank", str(bank_file), "--out", str(tmp_path / "x.npz")])
    assert "only episodic motions start from standing" in capsys.readouterr().err
    assert not (tmp_path / "x.npz").exists()


def _broken(bank_file, tmp_path, **change):
    with np.load(bank_file) as data:
        arrays = {k: data[k] for k in data.files}
    for k, v in change.items():
        if v is None:
            del arrays[k]
        else:
            arrays[k] = v
    path = tmp_path / "broken.npz"
    np.savez(path, **arrays)
    return path


def test_a_motion_end_bank_on_the_motions_frame_is_refused(motion_end_bank_file, tmp_path):
    """Before session 49 motion ends were stored on the motion's frame; standing now starts on
    the feet, so such a bank would train it for a handover the switcher no longer makes."""
    meta = HandoverBank.load(motion_end_bank_file).meta
    assert meta["frame"] == "feet"
    old = {k: v for k, v in meta.items() if k != "frame"}
    with pytest.raises(HandoverBankError, match=r"broken.npz: meta.frame: None: motion ends on the"):
        HandoverBank.load(_broken(motion_end_bank_file, tmp_path, meta=np.array(json.dumps(old))))


def test_a_bank_that_cannot_be_used_is_refused_with_file_field_and_reason(bank_file, tmp_path):
    meta = json.loads(str(np.load(bank_file)["meta"]))
    q = HandoverBank.load(bank_file).states.q
    cases = {
        "q: missing": dict(q=None),
        "qdot: shape (48, 3)": dict(qdot=np.zeros((48, 3))),
        "qdot: 5 rows, the other fields 48": dict(qdot=np.zeros((5, ROBOT.num_joints))),
        "q: non-finite": dict(q=np.where(np.arange(q.size).reshape(q.shape) == 7, np.nan, q)),
        "meta.robot_hash": dict(meta=np.array(json.dumps({**meta, "robot_hash": "0" * 16}))),
        "meta: not JSON": dict(meta=np.array("{")),
        "filter_z1: missing": dict(filter_z1=None),
        "command: dtype <U1, expected numbers": dict(command=np.full((48, 7), "x")),
        "contact: dtype float64, expected bool": dict(contact=np.zeros((48, 2))),
        "torso_quat: not unit quaternions": dict(torso_quat=np.zeros((48, 4))),
        "meta.from_mode: 'run'; valid: walk, stand": dict(meta=np.array(json.dumps({**meta, "from_mode": "run"}))),
        # A bank from standing carries standing's command, not walking's.
        "command: shape (48, 7), expected (N, 8)": dict(meta=np.array(json.dumps({**meta, "from_mode": "stand"}))),
    }
    for expected, change in cases.items():
        with pytest.raises(HandoverBankError, match=re.escape(expected)) as e:
            HandoverBank.load(_broken(bank_file, tmp_path, **change))
        assert "broken.npz" in str(e.value)
    np.save(tmp_path / "array.npy", np.zeros(3))
    (tmp_path / "array.npy").rename(tmp_path / "array.npz")
    with pytest.raises(HandoverBankError, match="array.npz: file: not a handover bank"):
        HandoverBank.load(tmp_path / "array.npz")
    (tmp_path / "junk.npz").write_text("not a zip")
    with pytest.raises(HandoverBankError, match="junk.npz: file: not a handover bank"):
        HandoverBank.load(tmp_path / "junk.npz")
    with pytest.raises(HandoverBankError, match="file: not found"):
        HandoverBank.load(tmp_path / "absent.npz")


@pytest.mark.parametrize("task, mode, other, refusal", [
    ("standing", "walk", "walking", "only standing starts from walking, not walking"),
    ("walking", "stand", "standing", "standing does not start from standing"),
    ("tantrum", "stand", "standing", "standing does not start from standing"),
    ("standing", "episodic", "tantrum", "only standing starts from the end of an episodic motion, not tantrum"),
])
def test_training_takes_a_bank_keeps_it_on_resume_and_refuses_it_where_unused(task, mode, other, refusal, bank_file,
                                                                               standing_bank_file, motion_end_bank_file,
                                                                               tmp_path):
    from sim.train import Trainer, parse_args

    banks = {"walk": bank_file, "stand": standing_bank_file, "episodic": motion_end_bank_file}
    right, wrong_mode = banks[mode], "stand" if mode == "walk" else "walk"
    wrong = banks[wrong_mode]
    probability, bank = (f"--{mode}-start-probability", "0.5"), f"--{mode}-start-bank"

    def trainer(name: str, *flags: str, task: str = task) -> Trainer:
        return Trainer(parse_args([task, "--num-envs", "4", "--steps-per-env", "4", "--hidden", "16",
                                   "--checkpoint-dir", str(tmp_path / name), *flags])[0])

    base = [task, "--num-envs", "4", "--steps-per-env", "4", "--hidden", "16", "--checkpoint-dir",
            str(tmp_path / task)]
    first, resumed = train_then_resume(base, *probability, bank, str(right))
    assert len(getattr(first.env.task, f"{mode}_bank")) == 48
    assert getattr(resumed.cfg, f"{mode}_start_bank") == str(right)
    assert len(getattr(resumed.env.task, f"{mode}_bank")) == 48
    with pytest.raises(SystemExit, match=f"{mode}-start-probability above 0"):
        trainer("fresh", bank, str(right)).train()
    with pytest.raises(SystemExit, match=refusal):
        trainer("other", bank, str(right), task=other)
    with pytest.raises(SystemExit, match=f"meta.from_mode: '{wrong_mode}', this run starts from '{mode}'"):
        trainer("wrong", *probability, bank, str(wrong))
    with pytest.raises(SystemExit, match="absent.npz: file: not found"):
        trainer("absent", *probability, bank, str(tmp_path / "absent.npz"))
    if mode == "episodic":  # no reference to fall back on: the starts need their bank
        with pytest.raises(SystemExit, match="give --episodic-start-bank"):
            trainer("bankless", *probability).train()
        # A resumed run given only a new probability keeps its own bank.
        cfg, flags = parse_args(base + ["--iterations", "3", probability[0], "0.7"])
        again = Trainer(cfg)
        assert again.load(inherit=flags["inherit"])
        assert again.env.task.episodic_start_probability == 0.7
        assert len(again.env.task.episodic_bank) == 48
        again.train()  # the run's bank counts: no refusal
        assert again.iteration == 3


def test_a_moved_run_resumes_with_the_bank_in_its_own_directory(bank_file, tmp_path):
    import shutil

    from sim.train import Trainer, parse_args

    def run(directory: Path, *flags: str) -> Trainer:
        cfg, parsed = parse_args(["standing", "--num-envs", "4", "--steps-per-env", "4", "--hidden", "16",
                                  "--checkpoint-dir", str(directory), *flags])
        trainer = Trainer(cfg)
        trainer.load(inherit=parsed["inherit"])
        return trainer

    trained = tmp_path / "trained"
    trained.mkdir()
    shutil.copy(bank_file, trained / "bank.npz")
    run(trained, "--iterations", "1", "--walk-start-probability", "0.5",
        "--walk-start-bank", str(trained / "bank.npz")).train()
    moved = tmp_path / "moved"
    trained.rename(moved)
    resumed = run(moved, "--iterations", "2")
    assert resumed.cfg.walk_start_bank == str(moved / "bank.npz")
    assert len(resumed.env.task.walk_bank) == 48
    (moved / "bank.npz").unlink()
    with pytest.raises(SystemExit, match=r"trained/bank.npz: file: not found"):
        run(moved, "--iterations", "2")
