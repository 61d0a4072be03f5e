"""The training environment: runtime code path, resets, stepping, a training smoke run."""

import json

import numpy as np
import pytest

import puppet.control.lowlevel as lowlevel
import puppet.control.observation as observation
import sim.envs.env as env_module
from puppet.control.commands import StandCommand, WalkCommand
from puppet.control.rotations import rotate_inverse
from puppet.robot import ROBOT
from sim.envs.env import EnvConfig, PuppetEnv
from sim.envs.tasks import StandTask


@pytest.fixture(scope="module")
def standing_env():
    env = PuppetEnv(StandTask(), EnvConfig(num_envs=8, seed=1))
    yield env
    env.close()


def test_env_uses_the_runtime_functions():
    """One implementation: the environment calls the package's observation and action transform."""
    assert env_module.build_observation is observation.build_observation
    assert env_module.action_to_target is lowlevel.action_to_target
    assert env_module.LowLevelController is lowlevel.LowLevelController


def test_critic_observation_is_the_noise_free_runtime_observation(standing_env):
    env = standing_env
    actor, critic = env.observations()
    pos, quat, linvel, _ = env.torso()
    expected = observation.build_observation(
        env.layout, pos, quat, rotate_inverse(quat, linvel), env.physics.qvel[:, 3:6], env.q, env.qdot,
        env.action_prev1, env.action_prev2, env.path_frame, env.phase, env.command)
    n = expected.shape[1]
    np.testing.assert_allclose(critic[:, :n], expected)
    np.testing.assert_allclose(critic[:, n], env.friction)
    assert critic.shape[1] == n + 1 + 6 * len(env_module.WRENCH_BODIES)
    assert actor.shape == expected.shape and not np.allclose(actor, expected)  # sensor noise


def test_critic_sees_the_disturbance_wrenches_in_the_torso_frame():
    env = PuppetEnv(StandTask(), EnvConfig(num_envs=3, seed=4))
    d = env.disturbances
    d.scale = 0.5
    head = d.bodies.index("head")
    d.wrench[:] = 0.0
    d.wrench[1, [i for i, (_, b) in enumerate(d.slots) if b == "head"][0]] = [4.0, -2.0, 1.0, 0.2, 0.1, -0.3]
    _, critic = env.observations()
    wrenches = critic[:, env.layout.size + 1:].reshape(3, len(env_module.WRENCH_BODIES), 6)
    assert np.count_nonzero(wrenches[[0, 2]]) == 0
    quat = env.torso()[1][1]
    world = d.wrenches()[1, head]
    np.testing.assert_allclose(world, [2.0, -1.0, 0.5, 0.1, 0.05, -0.15])  # times the curriculum scale
    got = wrenches[1, env_module.WRENCH_BODIES.index("head")]
    np.testing.assert_allclose(got[:3], rotate_inverse(quat, world[:3]) * env_module.WRENCH_FORCE_SCALE, rtol=1e-6)
    np.testing.assert_allclose(got[3:], rotate_inverse(quat, world[3:]), rtol=1e-6)
    assert np.count_nonzero(np.delete(wrenches[1], env_module.WRENCH_BODIES.index("head"), axis=0)) == 0
    # Without disturbances the critic input keeps its size, with zeros.
    calm = PuppetEnv(StandTask(), EnvConfig(num_envs=2, seed=4, disturbances=False))
    assert calm.observations()[1].shape[1] == critic.shape[1]
    assert np.count_nonzero(calm.observations()[1][:, env.layout.size + 1:]) == 0
    env.close()
    calm.close()


def test_steps_without_nan_and_resets_fallen_robots(standing_env):
    env = standing_env
    for _ in range(40):
        (actor, critic), reward, terminated, timeout, info = env.step(np.random.default_rng(0).normal(0, 0.3, (8, 14)))
        assert np.isfinite(actor).all() and np.isfinite(reward).all()
        assert reward.shape == (8,) and np.all(reward >= 0)
    assert set(info["terms"]) >= {"survival", "neck_pos", "contact"}
    assert np.all(env.episode_length <= env.max_episode_length)


def test_reset_starts_on_the_reference_with_feet_on_the_ground():
    env = PuppetEnv(StandTask(), EnvConfig(num_envs=6, seed=2, init_joint_noise=0.0, randomize=False))
    ref, _ = env.task.reference(env.path_frame, env.phase, env.command)
    np.testing.assert_allclose(env.q, ref.q, atol=1e-9)
    feet_z = np.stack([env.physics.sensor("left_foot_pos")[:, 2], env.physics.sensor("right_foot_pos")[:, 2]])
    assert np.all(feet_z > 0.015) and np.all(feet_z < 0.06)
    np.testing.assert_allclose(env.action_prev1, lowlevel.target_to_action(ref.q), atol=1e-9)
    env.close()


def test_training_smoke_run_raises_the_reward(tmp_path):
    """A few PPO iterations on a small standing batch: the mean step reward goes up."""
    import torch

    from sim.train import TrainConfig, Trainer

    cfg = TrainConfig(task="standing", num_envs=64, steps_per_env=16, hidden=(64, 64), iterations=14,
                      save_every=100, checkpoint_dir=str(tmp_path), seed=3)
    trainer = Trainer(cfg)
    trainer.train()
    log = [json.loads(line) for line in (tmp_path / "log.jsonl").read_text().splitlines()]
    step_reward = [sum(r["terms"].values()) for r in log]
    assert np.mean(step_reward[-3:]) > np.mean(step_reward[:3])
    # Resumable: a new trainer continues from the checkpoint.
    again = Trainer(cfg)
    assert again.load() and again.iteration == 14 and again.samples == 14 * 64 * 16
    saved = trainer.alg.save()
    for name, value in again.alg.save()["critic_state_dict"].items():
        assert torch.equal(value, saved["critic_state_dict"][name])
    # After a reward change: the actor resumes, the critic starts afresh.
    fresh_critic = Trainer(cfg)
    assert fresh_critic.load(reset_critic=True)
    state = fresh_critic.alg.save()
    for name, value in state["actor_state_dict"].items():
        assert torch.equal(value, saved["actor_state_dict"][name])
    assert any(not torch.equal(v, saved["critic_state_dict"][k]) for k, v in state["critic_state_dict"].items())
    for t in (trainer, again, fresh_critic):
        t.env.close()


def test_the_critic_learns_at_its_floor_while_the_actor_follows_the_schedule(tmp_path):
    from sim.train import CriticFloorAdam, TrainConfig, Trainer

    cfg = TrainConfig(task="standing", num_envs=16, steps_per_env=4, hidden=(16,), iterations=1,
                      learning_rate=1e-5, critic_min_learning_rate=3e-4, checkpoint_dir=str(tmp_path))
    trainer = Trainer(cfg)
    assert isinstance(trainer.alg.optimizer, CriticFloorAdam)
    critic_before = [p.detach().clone() for p in trainer.alg.critic.parameters()]
    trainer.train()
    actor_group, critic_group = trainer.alg.optimizer.param_groups
    assert actor_group["lr"] == pytest.approx(trainer.alg.learning_rate) and actor_group["lr"] < 3e-4
    assert critic_group["lr"] == 3e-4
    assert any(not np.allclose(a.numpy(), b.detach().numpy()) for a, b in
               zip(critic_before, trainer.alg.critic.parameters()))
    record = json.loads((tmp_path / "log.jsonl").read_text().splitlines()[-1])
    assert record["critic_learning_rate"] == 3e-4
    trainer.env.close()


def test_a_checkpoint_with_a_narrower_critic_input_resumes_with_the_same_values(tmp_path):
    """Checkpoints from before the critic saw the wrenches (and before its own rate floor:
    one shared optimiser group) resume; the appended inputs start with zero weights."""
    import torch

    from sim.train import TrainConfig, Trainer

    old = Trainer(TrainConfig(task="standing", num_envs=8, steps_per_env=4, hidden=(16,), iterations=1,
                              critic_min_learning_rate=0.0, checkpoint_dir=str(tmp_path)))
    old.train()
    state = torch.load(old.checkpoint_path, weights_only=False)
    assert len(state["optimizer_state_dict"]["param_groups"]) == 1
    extra = 6 * len(env_module.WRENCH_BODIES)
    weight = state["critic_state_dict"]["mlp.0.weight"]
    state["critic_state_dict"]["mlp.0.weight"] = weight[:, :-extra]
    first = len(list(old.alg.actor.parameters()))  # the critic's first weight, in optimiser order
    for name in ("exp_avg", "exp_avg_sq"):
        state["optimizer_state_dict"]["state"][first][name] = state["optimizer_state_dict"]["state"][first][name][:, :-extra]
    torch.save(state, old.checkpoint_path)

    resumed = Trainer(TrainConfig(task="standing", num_envs=8, steps_per_env=4, hidden=(16,), iterations=2,
                                  checkpoint_dir=str(tmp_path)))
    assert resumed.load() and len(resumed.alg.optimizer.param_groups) == 2
    obs = torch.from_numpy(resumed.env.observations()[1])
    obs[:, -extra:] = torch.randn(obs.shape[0], extra)
    narrow = torch.nn.functional.linear(obs[:, :-extra], weight[:, :-extra], state["critic_state_dict"]["mlp.0.bias"])
    torch.testing.assert_close(resumed.alg.critic.mlp[0](obs), narrow)
    resumed.train()  # the padded optimiser moments step
    grown = Trainer(TrainConfig(task="standing", num_envs=8, steps_per_env=4, hidden=(16,),
                                critic_min_learning_rate=0.0, checkpoint_dir=str(tmp_path)))
    assert grown.load() and len(grown.alg.optimizer.param_groups) == 1  # and back to one group
    for t in (old, resumed, grown):
        t.env.close()


def test_resumed_run_keeps_its_disturbance_curriculum_and_how_it_began(tmp_path):
    from sim.train import Trainer, parse_args

    base = ["standing", "--num-envs", "4", "--steps-per-env", "4", "--hidden", "16",
            "--iterations", "1", "--checkpoint-dir", str(tmp_path)]
    cfg, flags = parse_args(base + ["--curriculum-iterations", "300", "--iterations", "2"])
    first = Trainer(cfg)
    first.train()
    assert first.env.disturbances.scale == pytest.approx(1 / 300)  # set at iteration 1
    cfg, flags = parse_args(base)  # resumed without the flag: the run's own 300
    assert cfg.curriculum_iterations == 1500
    resumed = Trainer(cfg)
    assert resumed.load(inherit=flags["inherit"]) and resumed.cfg.curriculum_iterations == 300
    cfg, flags = parse_args(base + ["--curriculum-iterations", "600"])  # given again: it wins
    changed = Trainer(cfg)
    assert changed.load(inherit=flags["inherit"]) and changed.cfg.curriculum_iterations == 600
    # The survival bonus likewise: the run's own until given again, and the environment's too.
    assert resumed.cfg.extra_survival == resumed.env.cfg.extra_survival == 30.0
    cfg, flags = parse_args(base + ["--extra-survival", "0", "--iterations", "3"])
    paper = Trainer(cfg)
    assert paper.load(inherit=flags["inherit"]) and paper.env.cfg.extra_survival == 0.0
    paper.train()  # saved with the run's new setting
    cfg, flags = parse_args(base)
    after = Trainer(cfg)
    assert after.load(inherit=flags["inherit"]) and after.env.cfg.extra_survival == 0.0
    # How the run began is the run's own, whatever the resuming command says.
    cfg, flags = parse_args(base + ["--init-std", "0.7", "--critic-warmup", "5"])
    again = Trainer(cfg)
    assert again.load(inherit=flags["inherit"])
    assert (again.cfg.init_std, again.cfg.critic_warmup_iterations) == (first.cfg.init_std, 0)
    with pytest.raises(SystemExit):
        parse_args(base + ["--curriculum-iterations", "0"])
    for t in (first, resumed, changed, again, paper, after):
        t.env.close()


@pytest.mark.parametrize("name", ["walking", "happy_dance", "excited", "jump", "tantrum", "wave", "spin",
                                  "stomp", "bow"])
def test_every_task_resets_and_steps_without_nan(name):
    from sim.envs.tasks import make_task

    env = PuppetEnv(make_task(name), EnvConfig(num_envs=4, seed=5))
    rng = np.random.default_rng(0)
    for _ in range(10):
        (actor, critic), reward, terminated, timeout, info = env.step(rng.normal(0, 0.2, (4, ROBOT.num_joints)))
        assert np.isfinite(actor).all() and np.isfinite(critic).all() and np.isfinite(reward).all()
    assert actor.shape[1] == env.layout.size
    if env.task.kind == "episodic":
        assert np.all((env.phase >= 0) & (env.phase <= 1))
    env.close()


def test_training_and_runtime_advance_the_walk_phase_with_the_same_table():
    """The walking task's phase rate is the table the exported policy file carries."""
    from sim.envs.tasks import WalkTask
    from sim.export import reference_walk_timing

    task = WalkTask()
    shipped = reference_walk_timing().phase_rate
    cmd = np.random.default_rng(0).uniform(task.command_type.lower(), task.command_type.upper(), (64, 7))
    names = task.command_type.names()
    np.testing.assert_allclose(task.phase_rate(cmd),
                               shipped.evaluate(cmd[:, [names.index(a) for a in shipped.axes]]))


def test_commands_sweep_towards_new_targets_at_a_bounded_rate(standing_env):
    env = standing_env
    from puppet.control.commands import COMMAND_SWEEP_SECONDS, StandCommand

    env.command[:] = StandCommand.lower()
    env.command_target[:] = StandCommand.upper()
    env.command_timer[:] = 100.0
    env._advance_task()
    step = (StandCommand.upper() - StandCommand.lower()) / COMMAND_SWEEP_SECONDS * 0.02
    np.testing.assert_allclose(env.command, np.broadcast_to(StandCommand.lower() + step, env.command.shape))
    for _ in range(60):
        env._advance_task()
    # A full sweep within 1 s.
    np.testing.assert_allclose(env.command, np.broadcast_to(StandCommand.upper(), env.command.shape))


def test_command_curriculum_follows_the_termination_rate(tmp_path):
    from sim.train import TrainConfig, Trainer

    trainer = Trainer(TrainConfig(task="standing", num_envs=4, hidden=(16,), checkpoint_dir=str(tmp_path)))
    try:
        episode = trainer.env.max_episode_length  # 600 steps
        start = trainer.command_scale
        trainer._adapt_commands(termination_rate=1.0 / episode, zero_reward=0.0)  # survives ~100 %
        assert trainer.command_scale == pytest.approx(start + trainer.cfg.command_scale_step)
        trainer._adapt_commands(termination_rate=2.0 / episode, zero_reward=0.0)  # ~50 %: hold
        assert trainer.command_scale == pytest.approx(start + trainer.cfg.command_scale_step)
        trainer._adapt_commands(termination_rate=0.0, zero_reward=0.7)  # mostly zero reward: narrow
        assert trainer.command_scale == pytest.approx(start)
    finally:
        trainer.env.close()


def test_deviation_termination_measures_tilt_and_ignores_heading():
    from puppet.control.rotations import quat_from_yaw, quat_mul
    from sim.envs.env import tilt_between

    level = np.tile([1.0, 0.0, 0.0, 0.0], (3, 1))
    pitched = np.array([np.cos(0.25), 0.0, np.sin(0.25), 0.0])  # 0.5 rad about y
    turned = quat_from_yaw(np.array([0.7, -2.0, 0.7]))
    a = np.stack([turned[0], quat_mul(turned[1], pitched), pitched])
    np.testing.assert_allclose(tilt_between(a, level), [0.0, 0.5, 0.5], atol=1e-9)
    np.testing.assert_allclose(tilt_between(a, turned), [0.0, 0.5, 0.5], atol=1e-9)
    # The limit is the one the environment ends episodes with.
    strict = PuppetEnv(StandTask(), EnvConfig(num_envs=4, seed=1, max_tilt_error=0.0))
    lenient = PuppetEnv(StandTask(), EnvConfig(num_envs=4, seed=1, max_tilt_error=3.2))
    hold = np.zeros((4, ROBOT.num_joints))
    assert strict.step(hold)[4]["deviated"] == 1.0  # every torso tilts a little from its reference
    assert lenient.step(hold)[4]["deviated"] == 0.0
    strict.close()
    lenient.close()


def test_heading_termination_ends_episodic_episodes_turned_away_from_the_motion():
    from puppet.control.rotations import quat_from_yaw, quat_mul
    from sim.envs.tasks import make_task

    def deviated(task: str, limit: float) -> float:
        env = PuppetEnv(make_task(task), EnvConfig(num_envs=4, seed=2, randomize=False, disturbances=False,
                                                   init_joint_noise=0.0, max_heading_error=limit))
        ph = env.physics
        qpos, qvel = ph.qpos.copy(), ph.qvel.copy()
        qpos[:, 3:7] = quat_mul(quat_from_yaw(np.full(4, 0.4)), qpos[:, 3:7])  # the whole robot turned
        ph.set_state(np.arange(4), qpos, qvel)
        out = env.step(env.action_prev1.copy())[4]["deviated"]
        env.close()
        return out

    assert deviated("spin", 0.3) == 1.0  # 0.4 rad off the motion's heading
    assert deviated("spin", 0.6) == 0.0
    assert deviated("spin", 0.0) == 0.0  # 0: never
    # Standing's path frame follows the torso's heading (clamped to 0.6 rad): no heading to keep.
    assert deviated("standing", 0.3) == 0.0


def test_the_heading_limit_reaches_the_environment_and_is_kept_on_resume(tmp_path):
    from sim.train import Trainer, parse_args

    base = ["spin", "--num-envs", "4", "--steps-per-env", "4", "--hidden", "16", "--checkpoint-dir", str(tmp_path)]
    first = Trainer(parse_args(base + ["--iterations", "1", "--max-heading-error", "0.5"])[0])
    assert first.env.cfg.max_heading_error == 0.5
    first.train()
    cfg, flags = parse_args(base + ["--iterations", "2"])  # resumed without the flag: the run's own
    resumed = Trainer(cfg)
    assert resumed.load(inherit=flags["inherit"]) and resumed.env.cfg.max_heading_error == 0.5
    with pytest.raises(SystemExit):
        parse_args(base + ["--max-heading-error", "-0.1"])


def test_the_small_disturbance_gain_scales_only_the_small_pushes_and_is_kept_on_resume(tmp_path):
    from sim.train import Trainer, parse_args

    base = ["standing", "--num-envs", "4", "--steps-per-env", "4", "--hidden", "16",
            "--checkpoint-dir", str(tmp_path), "--curriculum-iterations", "4"]
    first = Trainer(parse_args(base + ["--iterations", "2", "--small-disturbance-gain", "1.5"])[0])
    first.train()
    d = first.env.disturbances
    assert d.scale == 0.25  # the ramp at iteration 1 of 4
    assert d.category_scale("short_small") == d.category_scale("long_small") == pytest.approx(0.25 * 1.5)
    assert d.category_scale("short_large") == 0.25
    cfg, flags = parse_args(base + ["--iterations", "3"])  # resumed without the flag: the run's own
    resumed = Trainer(cfg)
    assert resumed.load(inherit=flags["inherit"]) and resumed.cfg.small_disturbance_gain == 1.5
    resumed.train()
    assert resumed.env.disturbances.category_scale("long_small") == pytest.approx(0.5 * 1.5)
    log = [json.loads(line) for line in (tmp_path / "log.jsonl").read_text().splitlines()]
    assert log[-1]["disturbance_category_scales"] == pytest.approx(
        {"short_small": 0.75, "long_small": 0.75, "short_large": 0.5})
    with pytest.raises(SystemExit):
        parse_args(base + ["--small-disturbance-gain", "-1"])
    for t in (first, resumed):
        t.env.close()


def test_action_std_raises_a_resumed_runs_noise_and_is_refused_for_a_fresh_one(tmp_path, monkeypatch):
    import sim.train
    from sim.train import main

    base = ["standing", "--num-envs", "4", "--steps-per-env", "4", "--hidden", "16",
            "--checkpoint-dir", str(tmp_path), "--init-std", "0.05"]
    with monkeypatch.context() as m:  # refused before a trainer (and its environment) is built
        m.setattr(sim.train, "Trainer", lambda cfg: pytest.fail("built a trainer to refuse"))
        with pytest.raises(SystemExit, match="not resumed"):
            main(base + ["--iterations", "1", "--action-std", "0.2"])
        with pytest.raises(SystemExit, match="not resumed"):
            main(base + ["--iterations", "1", "--action-std", "0.2", "--fresh"])
    assert not (tmp_path / "checkpoint.pt").exists()
    main(base + ["--iterations", "1"])
    main(base + ["--iterations", "2", "--action-std", "0.2"])
    log = [json.loads(line) for line in (tmp_path / "log.jsonl").read_text().splitlines()]
    assert log[0]["action_std"] == pytest.approx(0.05, abs=0.01)
    assert log[1]["action_std"] == pytest.approx(0.2, abs=0.02)  # one update on from 0.2


def test_a_run_from_before_the_large_push_ramps_it_in_from_where_it_resumes(tmp_path):
    import torch

    from sim.train import Trainer, parse_args

    base = ["standing", "--num-envs", "4", "--steps-per-env", "4", "--hidden", "16",
            "--checkpoint-dir", str(tmp_path), "--curriculum-iterations", "4"]
    first = Trainer(parse_args(base + ["--iterations", "2"])[0])
    first.train()
    d = first.env.disturbances
    assert d.category_scale("short_large") == d.category_scale("short_small") == d.scale == 0.25
    state = torch.load(first.checkpoint_path, weights_only=False)
    assert state["disturbance_starts"] == {"short_small": 0, "long_small": 0, "short_large": 0}
    del state["disturbance_starts"]  # as saved before the large push could strike
    torch.save(state, first.checkpoint_path)
    cfg, flags = parse_args(base + ["--iterations", "4"])
    legacy = Trainer(cfg)
    assert legacy.load(inherit=flags["inherit"])
    assert legacy.disturbance_starts == {"short_small": 0, "long_small": 0, "short_large": 2}
    legacy.train()  # iterations 2 and 3: the small ones at 2/4 and 3/4, the push at 0 and 1/4
    d = legacy.env.disturbances
    assert d.scale == 0.75 and d.category_scale("short_large") == pytest.approx(0.75 * 0.25)
    log = [json.loads(line) for line in (tmp_path / "log.jsonl").read_text().splitlines()]
    assert log[-1]["disturbance_category_scales"]["short_large"] == pytest.approx(0.188, abs=1e-3)
    for t in (first, legacy):
        t.env.close()


def test_a_run_cut_off_between_checkpoints_resumes_with_each_iteration_logged_once(tmp_path):
    from sim.train import TrainConfig, Trainer

    def config(iterations):
        return TrainConfig(task="standing", num_envs=4, steps_per_env=4, hidden=(16,), iterations=iterations,
                           save_every=2, checkpoint_dir=str(tmp_path))

    Trainer(config(2)).train()
    log = tmp_path / "log.jsonl"
    # The iteration a cut-off run logged after its last checkpoint, and will train again.
    lines = log.read_text().splitlines()
    log.write_text("\n".join(lines + [lines[-1].replace('"iteration": 2', '"iteration": 3')]) + "\n")
    resumed = Trainer(config(4))
    assert resumed.load() and resumed.iteration == 2
    resumed.train()
    assert [json.loads(line)["iteration"] for line in log.read_text().splitlines()] == [1, 2, 3, 4]


def test_the_default_command_probability_sets_how_often_a_drawn_entry_stays_default_and_is_kept_on_resume(tmp_path):
    from puppet.control.commands import StandCommand
    from sim.train import Trainer, parse_args

    def default_fraction(trainer) -> float:
        cmd = trainer.env.task.sample_commands(np.random.default_rng(0), 4000)
        return float(np.mean(cmd == StandCommand.default().to_array()))

    base = ["standing", "--num-envs", "4", "--steps-per-env", "4", "--hidden", "16",
            "--checkpoint-dir", str(tmp_path)]
    own = Trainer(parse_args(base + ["--iterations", "1"])[0])
    assert default_fraction(own) == pytest.approx(0.3, abs=0.02)  # the task's own
    first = Trainer(parse_args(base + ["--iterations", "1", "--default-command-probability", "0.05"])[0])
    assert default_fraction(first) == pytest.approx(0.05, abs=0.01)
    first.train()
    cfg, flags = parse_args(base + ["--iterations", "2"])  # resumed without the flag: the run's own
    resumed = Trainer(cfg)
    assert resumed.load(inherit=flags["inherit"]) and resumed.cfg.default_command_probability == 0.05
    assert default_fraction(resumed) == pytest.approx(0.05, abs=0.01)
    always = Trainer(parse_args(base + ["--fresh", "--default-command-probability", "1.0"])[0])
    assert np.all(always.env.command_target == StandCommand.default().to_array())  # the first draws too
    with pytest.raises(SystemExit):
        parse_args(base + ["--default-command-probability", "1.5"])
    with pytest.raises(SystemExit, match="no commands"):
        Trainer(parse_args(["jump", "--num-envs", "4", "--hidden", "16", "--checkpoint-dir",
                            str(tmp_path / "jump"), "--default-command-probability", "0.1"])[0])


def train_then_resume(base: list[str], *flag: str):
    """A one-iteration run of ``base`` with ``flag`` given, and the same run resumed without it
    (so keeping the run's own setting)."""
    from sim.train import Trainer, parse_args

    first = Trainer(parse_args(base + ["--iterations", "1", *flag])[0])
    first.train()
    cfg, flags = parse_args(base + ["--iterations", "2"])
    resumed = Trainer(cfg)
    assert resumed.load(inherit=flags["inherit"])
    return first, resumed


def test_edge_draws_land_in_the_outer_quarter_of_each_range_and_are_kept_on_resume(tmp_path):
    from puppet.control.commands import StandCommand
    from sim.envs.tasks import EDGE_FRACTION
    from sim.train import Trainer, parse_args

    lo, hi = StandCommand.lower(), StandCommand.upper()

    def edge_fraction(trainer) -> float:
        cmd = trainer.env.task.sample_commands(np.random.default_rng(0), 4000)
        moved = cmd != StandCommand.default().to_array()
        outer = np.minimum(cmd - lo, hi - cmd) <= EDGE_FRACTION * (hi - lo)
        assert np.all((cmd >= lo) & (cmd <= hi))  # still within the declared ranges
        return float(np.mean(outer[moved]))

    base = ["standing", "--num-envs", "4", "--steps-per-env", "4", "--hidden", "16",
            "--checkpoint-dir", str(tmp_path)]
    uniform = Trainer(parse_args(base + ["--iterations", "1"])[0])
    assert edge_fraction(uniform) == pytest.approx(2 * EDGE_FRACTION, abs=0.02)
    first, resumed = train_then_resume(base, "--edge-command-probability", "0.6")
    # 60 % edge draws, and the other 40 % land in the outer half as often as a uniform draw does
    assert edge_fraction(first) == pytest.approx(0.6 + 0.4 * 2 * EDGE_FRACTION, abs=0.02)
    assert resumed.cfg.edge_command_probability == 0.6 and resumed.env.task.edge_command_probability == 0.6
    with pytest.raises(SystemExit):
        parse_args(base + ["--edge-command-probability", "-0.1"])
    with pytest.raises(SystemExit, match="no commands"):
        Trainer(parse_args(["jump", "--num-envs", "4", "--hidden", "16", "--checkpoint-dir",
                            str(tmp_path / "jump"), "--edge-command-probability", "0.3"])[0])


def test_walk_starts_begin_standing_at_a_walks_double_support_with_its_momentum():
    task = StandTask()
    task.walk_start_probability = 0.5
    env = PuppetEnv(task, EnvConfig(num_envs=64, seed=3, init_joint_noise=0.0, randomize=False,
                                    disturbances=False))
    standing, _ = task.reference(env.path_frame, env.phase, env.command)
    at_rest = np.all(np.abs(env.q - standing.q) < 1e-9, axis=1)
    assert 20 <= (~at_rest).sum() <= 44  # about half start from walking
    _, _, linvel, _ = env.torso()
    assert np.all(np.linalg.norm(linvel[at_rest], axis=1) < 1e-9)
    assert np.median(np.linalg.norm(linvel[~at_rest, :2], axis=1)) > 0.1  # moving, as a walk ends
    feet_z = np.stack([env.physics.sensor("left_foot_pos")[:, 2], env.physics.sensor("right_foot_pos")[:, 2]])
    assert np.all(feet_z > 0.015) and np.all(feet_z < 0.06)  # both feet down in every start
    # The standing command's head begins at the walk's, the other fields as drawn.
    head = [StandCommand.names().index(n) for n in ("head_height", "head_roll", "head_pitch", "head_yaw")]
    np.testing.assert_array_equal(env.command[at_rest], env.command_target[at_rest])
    assert np.all(np.any(env.command[~at_rest][:, head] != env.command_target[~at_rest][:, head], axis=1))
    np.testing.assert_array_equal(np.delete(env.command, head, axis=1), np.delete(env.command_target, head, axis=1))
    env.close()

    # The handover states lie in double support, a fifth of a gait cycle (the tabulated contact
    # flag is interpolated, so a few right at a window's start read as not yet down).
    ref, walk_command, history = task.walk_handover(np.random.default_rng(0), np.zeros((500, 3)))
    assert history is None  # the reference has no actions: the start pose counts as held
    assert np.mean(ref.contact.all(axis=1)) > 0.95
    assert walk_command.shape == (500, len(WalkCommand.names()))


def test_stand_starts_begin_walking_at_rest_at_the_switchers_start_phase():
    from sim.envs.tasks import WalkTask

    task = WalkTask()
    task.stand_start_probability = 0.5
    env = PuppetEnv(task, EnvConfig(num_envs=64, seed=4, init_joint_noise=0.0, randomize=False,
                                    disturbances=False))
    _, _, linvel, _ = env.torso()
    at_rest = np.linalg.norm(linvel, axis=1) < 1e-9
    assert 20 <= at_rest.sum() <= 44  # about half start from standing
    walking, _ = task.reference(env.path_frame, env.phase, env.command)
    assert not np.any(np.all(np.abs(env.q[at_rest] - walking.q[at_rest]) < 1e-6, axis=1))
    # Each stand start's phase is the one the switcher starts that command's walk at.
    names = WalkCommand.names()
    vy, wz = env.command[:, names.index("vy")], env.command[:, names.index("yaw_rate")]
    side = np.where(np.abs(wz) > 1e-6, np.sign(wz), np.sign(vy))
    expected = np.where(side < 0, task.timing.right_step_phase, task.timing.left_step_phase)
    np.testing.assert_array_equal(env.phase[at_rest], expected[at_rest])
    assert len(set(np.round(env.phase[~at_rest], 6))) > 10  # the others start anywhere in the cycle
    feet_z = np.stack([env.physics.sensor("left_foot_pos")[:, 2], env.physics.sensor("right_foot_pos")[:, 2]])
    assert np.all(feet_z[:, at_rest] > 0.015) and np.all(feet_z[:, at_rest] < 0.06)  # standing: both down
    # As the switcher does, a stand start's head command begins at the standing command's and
    # the rate limit sweeps it on to the episode's; the other fields begin as drawn.
    head = [names.index(n) for n in ("head_height", "head_roll", "head_pitch", "head_yaw")]
    rest = [i for i in range(len(names)) if i not in head]
    np.testing.assert_array_equal(env.command[:, rest], env.command_target[:, rest])
    np.testing.assert_array_equal(env.command[~at_rest], env.command_target[~at_rest])
    assert np.all(np.any(env.command[at_rest][:, head] != env.command_target[at_rest][:, head], axis=1))
    before = np.abs(env.command - env.command_target)[:, head].max()
    env.step(np.zeros((env.num_envs, ROBOT.num_joints)))
    assert 0 < np.abs(env.command - env.command_target)[:, head].max() < before
    env.close()
    stand, stand_command, history = task.stand_handover(np.random.default_rng(1), np.zeros((50, 3)))
    assert history is None  # the reference has no actions: the start pose counts as held
    np.testing.assert_array_equal(stand.q, task._standing.evaluate(np.zeros((50, 3)), stand_command).q)


@pytest.mark.parametrize("task, flag, field, other, refusal", [
    ("standing", "--walk-start-probability", "walk_start_probability", "walking", "only standing"),
    ("walking", "--stand-start-probability", "stand_start_probability", "standing", "does not start from standing"),
    ("tantrum", "--stand-start-probability", "stand_start_probability", "standing", "does not start from standing"),
])
def test_start_probabilities_are_kept_on_resume_and_refused_for_the_other_task(tmp_path, task, flag, field,
                                                                                 other, refusal):
    from sim.train import Trainer, parse_args

    base = [task, "--num-envs", "4", "--steps-per-env", "4", "--hidden", "16", "--checkpoint-dir", str(tmp_path)]
    first, resumed = train_then_resume(base, flag, "0.4")
    assert getattr(first.env.task, field) == 0.4
    assert getattr(resumed.cfg, field) == 0.4 and getattr(resumed.env.task, field) == 0.4
    with pytest.raises(SystemExit):
        parse_args(base + [flag, "1.5"])
    with pytest.raises(SystemExit, match=refusal):
        Trainer(parse_args([other, "--num-envs", "4", "--hidden", "16", "--checkpoint-dir",
                            str(tmp_path / other), flag, "0.3"])[0])


