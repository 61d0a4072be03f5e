"""The standing warm start: the balance controller, the cloning, and PPO starting from it."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from puppet.control.lowlevel import target_to_action
from puppet.robot import ROBOT
from sim.envs.env import EnvConfig, PuppetEnv
from sim.envs.tasks import make_task
from sim.warmstart import BalanceController, build_actor_mlp, collect, fit, gravity_feedforward, warm_start


@pytest.fixture(scope="module")
def feedforward():
    return gravity_feedforward(make_task("standing"))


def test_feedforward_holds_the_knees_against_the_robots_weight(feedforward):
    knee = feedforward[ROBOT.index("left_knee")]
    # About 7.5 N m on each knee at kP = 15: half a radian of setpoint offset, the same on both sides.
    assert 0.35 < knee < 0.65
    assert feedforward[ROBOT.index("right_knee")] == pytest.approx(knee, abs=1e-3)
    assert np.all(np.abs(feedforward[ROBOT.indices("neck")[2:]]) < 0.02)  # yaw, roll carry no load


def _steps_survived(env, act, steps: int) -> np.ndarray:
    first_end = np.full(env.num_envs, steps)
    for t in range(steps):
        _, _, terminated, _, _ = env.step(act(env))
        first_end = np.where(terminated & (first_end == steps), t, first_end)
    return first_end


def test_controller_stands_where_holding_the_reference_falls(feedforward):
    cfg = EnvConfig(num_envs=8, seed=2, disturbances=False)
    env = PuppetEnv(make_task("standing"), cfg)
    env.command_scale = 0.0
    try:
        env.reset(np.arange(8))
        hold = _steps_survived(
            env, lambda e: target_to_action(e.task.reference(e.path_frame, e.phase, e.command)[0].q), 150)
        env.reset(np.arange(8))
        balanced = _steps_survived(env, BalanceController(feedforward), 150)
    finally:
        env.close()
    assert hold.max() < 60  # sits down and tips over within 1.2 s
    assert np.all(balanced == 150)  # 3 s, every environment


def test_controller_completes_a_happy_dance_from_its_start(feedforward):
    # The roll loop once rocked the robot off its feet 1.3 s into the dance (gains too high).
    task = make_task("happy_dance")
    task.initial_phase = lambda rng, n: np.zeros(n)
    env = PuppetEnv(task, EnvConfig(num_envs=8, seed=3, disturbances=False, randomize=False))
    try:
        env.reset(np.arange(8))
        steps = env.max_episode_length - 1
        survived = _steps_survived(env, BalanceController(feedforward), steps)
        assert np.all(env.phase > 0.95)  # the dance really ran to its end
    finally:
        env.close()
    assert np.all(survived == steps)


def test_cloning_fits_the_controller_and_trains_from_it(tmp_path):
    from sim.train import TrainConfig, Trainer

    hidden = (32, 32)
    env = PuppetEnv(make_task("standing"), EnvConfig(num_envs=8, seed=5, disturbances=False))
    try:
        x, y, _ = collect(env, BalanceController(gravity_feedforward(env.task)), steps=30)
    finally:
        env.close()
    fresh = build_actor_mlp("standing", hidden)
    with torch.no_grad():
        untrained = float(torch.mean((fresh(torch.from_numpy(x)) - torch.from_numpy(y)) ** 2))
    assert fit(fresh, x, y, epochs=200, batch=64) < 0.1 * untrained

    mlp, report = warm_start("standing", num_envs=8, rounds=2, steps=20, hidden=hidden, num_threads=1)
    assert [r["driver"] for r in report] == ["controller", "actor"]
    assert report[1]["samples"] == 2 * 8 * 20

    path = tmp_path / "warmstart.pt"
    torch.save({"task": "standing", "hidden": list(hidden), "mlp_state_dict": mlp.state_dict()}, path)
    cfg = TrainConfig(task="standing", num_envs=16, steps_per_env=8, hidden=hidden, iterations=1,
                      critic_warmup_iterations=1, save_every=100, checkpoint_dir=str(tmp_path / "run"))
    trainer = Trainer(cfg)
    try:
        trainer.init_actor(path)
        start = {k: v.clone() for k, v in trainer.alg.actor.mlp.state_dict().items()}
        for name, value in mlp.state_dict().items():
            assert torch.equal(start[name], value)
        trainer.train()  # the one iteration is a critic warm-up: the actor must not move
        for name, value in trainer.alg.actor.mlp.state_dict().items():
            assert torch.equal(value, start[name])
        trainer.cfg.iterations = 2  # now the actor learns, from the schedule's floor
        trainer.train()
        assert any(not torch.equal(v, start[k]) for k, v in trainer.alg.actor.mlp.state_dict().items())
    finally:
        trainer.env.close()

    wrong = Trainer(TrainConfig(task="standing", num_envs=4, hidden=(16,), checkpoint_dir=str(tmp_path / "w")))
    try:
        with pytest.raises(SystemExit, match="does not match"):
            wrong.init_actor(path)
    finally:
        wrong.env.close()
