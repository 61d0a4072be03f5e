"""sim.export on a real sim.train-format checkpoint: the rebuilt actor, the CLI, the file's
metadata and numerical agreement between torch and onnxruntime."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import torch
from rsl_rl.utils import resolve_class
from tensordict import TensorDict

from puppet.control.observation import ObservationLayout
from puppet.policy import Policy
from puppet.robot import ROBOT
from sim.export import export_checkpoint, main
from sim.train import TrainConfig, rsl_config
from test_policy import gait_timing


def make_checkpoint(path, task="standing", hidden=(32, 16), seed=0):
    """A checkpoint as sim.train.Trainer.save writes it, with an untrained rsl_rl actor."""
    torch.manual_seed(seed)
    cfg = TrainConfig(task=task, hidden=hidden)
    kind = {"standing": "perpetual", "walking": "periodic"}.get(task, "episodic")
    size = ObservationLayout.for_kind(kind).size
    obs = TensorDict({"policy": torch.zeros(1, size), "critic": torch.zeros(1, size + 1)},
                     batch_size=[1])
    rsl = rsl_config(cfg)
    actor_cls, actor_cfg = resolve_class(rsl["actor"])
    critic_cls, critic_cfg = resolve_class(rsl["critic"])
    actor = actor_cls(obs, {"actor": ["policy"]}, "actor", ROBOT.num_joints, **actor_cfg)
    critic = critic_cls(obs, {"critic": ["critic"]}, "critic", 1, **critic_cfg)
    state = {"actor_state_dict": actor.state_dict(), "critic_state_dict": critic.state_dict(),
             "optimizer_state_dict": {}, "iteration": 7, "samples": 1234, "wall_seconds": 5.5,
             "config": dataclasses.asdict(cfg), "commit": "abc1234"}
    torch.save(state, path)
    return actor, size


def test_cli_exports_a_standing_checkpoint(tmp_path):
    actor, size = make_checkpoint(tmp_path / "checkpoint.pt")
    out = tmp_path / "policies" / "standing.onnx"
    assert main([str(tmp_path / "checkpoint.pt"), "--task", "standing", "--out", str(out)]) == 0
    policy = Policy(out)
    m = policy.metadata
    assert m.kind == "perpetual" and m.name == "standing"
    assert m.provenance == {"task": "standing", "checkpoint": "checkpoint.pt", "iterations": 7,
                            "samples": 1234, "wall_seconds": 5.5, "commit": "abc1234"}
    obs = np.random.default_rng(0).normal(size=(1, size)).astype(np.float32)
    with torch.no_grad():
        expected = actor(TensorDict({"policy": torch.from_numpy(obs)}, batch_size=[1]))[0].numpy()
    np.testing.assert_allclose(policy.act(obs), np.clip(expected, -4, 4), rtol=1e-5, atol=1e-6)
    # Weights are inside the one file.
    assert [p.name for p in out.parent.iterdir()] == ["standing.onnx"]


def test_walking_export_carries_the_walk_timing(tmp_path):
    make_checkpoint(tmp_path / "walk.pt", task="walking")
    out = export_checkpoint(tmp_path / "walk.pt", "walking", tmp_path / "walking.onnx",
                            walk=gait_timing())
    walk = Policy(out).metadata.walk
    assert walk.double_support and walk.left_step_phase == 0.0 and walk.right_step_phase == 0.5
    assert walk.phase_rate.evaluate(np.zeros((1, 3)))[0] == pytest.approx(1.6)  # gait file


def test_episodic_export_reads_the_motions_duration(tmp_path):
    from sim.reference.episodic import EpisodicMotion

    make_checkpoint(tmp_path / "wave.pt", task="wave")
    p = Policy(export_checkpoint(tmp_path / "wave.pt", "wave", tmp_path / "wave.onnx"))
    assert p.mode == "episodic:wave"
    assert p.metadata.duration == EpisodicMotion.load("wave").duration
    p = Policy(export_checkpoint(tmp_path / "wave.pt", "wave", tmp_path / "w2.onnx", duration=2.5))
    assert p.metadata.duration == 2.5
    make_checkpoint(tmp_path / "nope.pt", task="no_such_motion")
    with pytest.raises(SystemExit, match="--duration"):
        export_checkpoint(tmp_path / "nope.pt", "no_such_motion", tmp_path / "nope.onnx")


def test_task_mismatch_and_bad_checkpoint_are_refused(tmp_path):
    make_checkpoint(tmp_path / "c.pt")
    with pytest.raises(SystemExit, match="config.task"):
        export_checkpoint(tmp_path / "c.pt", "walking", tmp_path / "x.onnx")
    torch.save({"iteration": 1}, tmp_path / "bad.pt")
    with pytest.raises(SystemExit, match="actor_state_dict"):
        export_checkpoint(tmp_path / "bad.pt", "standing", tmp_path / "x.onnx")
    with pytest.raises(SystemExit, match="no such checkpoint"):
        export_checkpoint(tmp_path / "none.pt", "standing", tmp_path / "x.onnx")


@pytest.mark.slow
def test_walking_cli_reads_the_reference(tmp_path):
    """Builds (or loads the cached) walking reference table: about a minute when not cached."""
    make_checkpoint(tmp_path / "walk.pt", task="walking")
    out = tmp_path / "walking.onnx"
    assert main([str(tmp_path / "walk.pt"), "--task", "walking", "--out", str(out)]) == 0
    assert Policy(out).metadata.walk.double_support
