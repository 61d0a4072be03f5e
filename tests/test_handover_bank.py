"""The handover bank: states the walking policy reaches at a double-support window, recorded
once, and standing's walk starts placed on the standing path frame from them."""

import json
import re
from dataclasses import fields
from pathlib import Path

import numpy as np
import pytest

from puppet.control.commands import WalkCommand
from puppet.control.lowlevel import LowPassFilter, action_to_target, target_to_action
from puppet.control.rotations import quat_from_yaw, quat_mul
from puppet.policy.policy import Policy
from puppet.robot import ROBOT
from sim.envs.env import EnvConfig, PuppetEnv
from sim.envs.tasks import StandTask
from sim.handover_bank import HandoverBank, HandoverBankError, from_frame, record, to_frame
from sim.reference.state import RefState
from tests.test_env import train_then_resume

WALKING = Path(__file__).resolve().parents[1] / "policies" / "preliminary" / "walking.onnx"


@pytest.fixture(scope="module")
def bank_file(tmp_path_factory):
    bank = record(WALKING, 48, seed=2, num_envs=24, min_walk_seconds=1.0)
    path = tmp_path_factory.mktemp("bank") / "bank.npz"
    bank.save(path)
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
    assert bank.meta["walking_policy"] == str(WALKING) and bank.meta["robot_hash"] == ROBOT.hash()
    speed = np.linalg.norm(bank.states.torso_linvel[:, :2], axis=1)
    assert np.median(speed) > 0.1  # the walk's momentum, not a standing start
    assert np.mean(bank.states.contact.all(axis=1)) > 0.8  # both feet down at a window's start
    # In the feet frame the torso stands over the feet, heading roughly along them.
    assert np.all(np.linalg.norm(bank.states.torso_pos[:, :2], axis=1) < 0.15)
    assert timing.double_support  # the windows the recorder watched
    # The velocity commands span the walking ranges, not only the default.
    vx = bank.command[:, WalkCommand.names().index("vx")]
    assert vx.min() < -0.1 and vx.max() > 0.3


def test_walk_starts_from_a_bank_stand_on_the_standing_path_frame_with_the_walks_actions(bank_file):
    task = StandTask()
    task.walk_start_probability = 1.0
    task.walk_bank = HandoverBank.load(bank_file)
    env = PuppetEnv(task, EnvConfig(num_envs=16, seed=4, init_joint_noise=0.0, randomize=False,
                                    disturbances=False))
    # Every start is a bank state placed so that its feet frame is the episode's path frame (to
    # within a few mm and mrad: the reset clips the joints to their ranges, which moves a foot).
    feet = env.feet_frame()
    np.testing.assert_allclose(feet[:, :2], env.path_frame[:, :2], atol=3e-3)
    np.testing.assert_allclose(np.angle(np.exp(1j * (feet[:, 2] - env.path_frame[:, 2]))), 0.0, atol=3e-3)
    bank = task.walk_bank
    bank_q = np.clip(bank.states.q, ROBOT.lower, ROBOT.upper)  # as the reset clips
    rows = [int(np.argmin(np.abs(bank_q - q).max(axis=1))) for q in env.q]
    np.testing.assert_allclose(bank_q[rows], env.q, atol=1e-9)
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


def test_training_takes_the_bank_keeps_it_on_resume_and_refuses_it_where_unused(bank_file, tmp_path):
    from sim.train import Trainer, parse_args

    base = ["standing", "--num-envs", "4", "--steps-per-env", "4", "--hidden", "16",
            "--checkpoint-dir", str(tmp_path / "standing")]
    first, resumed = train_then_resume(base, "--walk-start-probability", "0.5", "--walk-start-bank",
                                       str(bank_file))
    assert len(first.env.task.walk_bank) == 48
    assert resumed.cfg.walk_start_bank == str(bank_file) and len(resumed.env.task.walk_bank) == 48
    with pytest.raises(SystemExit, match="walk-start-probability above 0"):
        Trainer(parse_args(base[:-1] + [str(tmp_path / "fresh"), "--walk-start-bank", str(bank_file)])[0]).train()
    with pytest.raises(SystemExit, match="only standing"):
        Trainer(parse_args(["walking", "--num-envs", "4", "--hidden", "16", "--checkpoint-dir",
                            str(tmp_path / "walking"), "--walk-start-bank", str(bank_file)])[0])
    with pytest.raises(SystemExit, match="absent.npz: file: not found"):
        Trainer(parse_args(base[:-1] + [str(tmp_path / "other"), "--walk-start-probability", "0.5",
                                         "--walk-start-bank", str(tmp_path / "absent.npz")])[0])
