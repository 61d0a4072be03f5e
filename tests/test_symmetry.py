"""Left-right mirror maps (sim/symmetry.py) against the model, the observation and the references."""

import mujoco
import numpy as np
import pytest
import torch
from tensordict import TensorDict

from puppet.control.commands import StandCommand, WalkCommand
from puppet.control.observation import ObservationLayout, build_observation
from puppet.model import load_model
from puppet.robot import ROBOT
from sim.symmetry import (
    PSEUDO_VECTOR, VECTOR, MirrorMaps, augment, command_mirror, joint_mirror, mirror_name, observation_mirror,
)

MODEL = load_model()
JOINTS = joint_mirror(MODEL)


def mirror_quat(q):
    """The torso orientation M R M of quaternions (..., 4) wxyz."""
    return q * np.array([1.0, -1.0, 1.0, -1.0])


def mirror_q(q):
    return ROBOT.nominal + JOINTS(q - ROBOT.nominal)


def random_q(rng, n):
    return rng.uniform(ROBOT.lower, ROBOT.upper, (n, ROBOT.num_joints))


def test_joint_mirror_reflects_the_model_kinematics():
    """Mirrored joint angles put every body at the mirror image of its partner's pose."""
    rng = np.random.default_rng(0)
    data = mujoco.MjData(MODEL)
    for q in random_q(rng, 5):
        poses = []
        for joints in (q, mirror_q(q[None])[0]):
            data.qpos[:] = MODEL.qpos0
            data.qpos[[MODEL.jnt_qposadr[MODEL.joint(n).id] for n in ROBOT.joint_names]] = joints
            mujoco.mj_kinematics(MODEL, data)
            poses.append((data.xpos.copy(), data.xquat.copy()))
        (pos, quat), (pos_m, quat_m) = poses
        for b in range(1, MODEL.nbody):
            partner = MODEL.body(mirror_name(MODEL.body(b).name)).id
            np.testing.assert_allclose(pos_m[partner], VECTOR * pos[b], atol=1e-9)
            q_m = mirror_quat(quat[b])
            assert min(np.abs(quat_m[partner] - q_m).max(), np.abs(quat_m[partner] + q_m).max()) < 1e-9


@pytest.mark.parametrize("kind", ["perpetual", "periodic"])
def test_observation_mirror_is_the_observation_of_the_mirrored_state(kind):
    rng = np.random.default_rng(1)
    n = 16
    layout = ObservationLayout.for_kind(kind)
    ctype = StandCommand if kind == "perpetual" else WalkCommand
    quat = rng.normal(size=(n, 4))
    quat /= np.linalg.norm(quat, axis=1, keepdims=True)
    state = dict(torso_pos=rng.normal(size=(n, 3)), torso_quat=quat, linvel_body=rng.normal(size=(n, 3)),
                 angvel_body=rng.normal(size=(n, 3)), q=random_q(rng, n), qdot=rng.normal(size=(n, 14)),
                 action_prev1=rng.normal(size=(n, 14)), action_prev2=rng.normal(size=(n, 14)),
                 path_frame=rng.normal(size=(n, 3)), phase=rng.random(n),
                 command=rng.uniform(ctype.lower(), ctype.upper(), (n, len(ctype.names()))))
    sign = np.array([-1.0 if f in ("head_roll", "head_yaw", "torso_roll", "torso_yaw", "vy", "yaw_rate") else 1.0
                     for f in ctype.names()])
    mirrored = dict(
        torso_pos=VECTOR * state["torso_pos"], torso_quat=mirror_quat(quat),
        linvel_body=VECTOR * state["linvel_body"], angvel_body=PSEUDO_VECTOR * state["angvel_body"],
        q=mirror_q(state["q"]), qdot=JOINTS(state["qdot"]), action_prev1=JOINTS(state["action_prev1"]),
        action_prev2=JOINTS(state["action_prev2"]),
        path_frame=state["path_frame"] * np.array([1.0, -1.0, -1.0]),
        phase=(state["phase"] + 0.5) % 1.0 if kind == "periodic" else state["phase"],  # the other foot leads
        command=state["command"] * sign)
    mirror = observation_mirror(layout, JOINTS)
    np.testing.assert_allclose(build_observation(layout, **mirrored), mirror(build_observation(layout, **state)),
                               atol=1e-5)
    obs = build_observation(layout, **state)
    np.testing.assert_array_equal(mirror(mirror(obs)), obs)


def test_episodic_observations_and_asymmetric_ranges_are_refused():
    with pytest.raises(ValueError, match="not left-right symmetric"):
        observation_mirror(ObservationLayout.for_kind("episodic"), JOINTS)
    assert command_mirror("episodic").perm.size == 0


def test_the_standing_reference_is_mirror_symmetric():
    from sim.reference.standing import StandingReference

    rng = np.random.default_rng(2)
    n = 8
    frame = rng.normal(size=(n, 3))
    cmd = rng.uniform(StandCommand.lower(), StandCommand.upper(), (n, 8))
    ref = StandingReference()
    a = ref.evaluate(frame, cmd)
    b = ref.evaluate(frame * [1, -1, -1], command_mirror("perpetual")(cmd))
    np.testing.assert_allclose(b.q, mirror_q(a.q), atol=1e-6)
    np.testing.assert_allclose(b.torso_pos, VECTOR * a.torso_pos, atol=1e-6)
    np.testing.assert_array_equal(b.contact, a.contact[:, ::-1])


def test_the_walking_reference_half_a_cycle_later_is_the_mirror_image():
    from sim.reference.walking import WalkingReference

    rng = np.random.default_rng(3)
    n = 8
    frame = rng.normal(size=(n, 3))
    phase = rng.random(n)
    cmd = rng.uniform(WalkCommand.lower(), WalkCommand.upper(), (n, 7))
    ref = WalkingReference()
    a, _ = ref.evaluate(frame, phase, cmd)
    b, _ = ref.evaluate(frame * [1, -1, -1], (phase + 0.5) % 1.0, command_mirror("periodic")(cmd))
    np.testing.assert_allclose(b.q, mirror_q(a.q), atol=1e-3)
    np.testing.assert_allclose(b.torso_pos, VECTOR * a.torso_pos, atol=1e-3)
    np.testing.assert_array_equal(b.contact, a.contact[:, ::-1])


def test_augment_appends_the_mirror_images_of_a_training_batch():
    from sim.envs.env import EnvConfig, PuppetEnv
    from sim.envs.tasks import StandTask

    env = PuppetEnv(StandTask(), EnvConfig(num_envs=4, seed=5))
    env.disturbances.scale = 1.0
    env.disturbances.wrench[:] = np.random.default_rng(5).normal(size=env.disturbances.wrench.shape)
    holder = type("Vec", (), {"mirror": MirrorMaps.for_env(env)})()
    actor, critic = env.observations()
    obs = TensorDict({"policy": torch.from_numpy(actor), "critic": torch.from_numpy(critic)}, batch_size=[4])
    actions = torch.randn(4, 14)
    obs2, actions2 = augment(holder, obs, actions)
    assert obs2.batch_size[0] == 8 and actions2.shape == (8, 14)
    torch.testing.assert_close(obs2[:4]["critic"], obs["critic"])
    again, _ = augment(holder, obs2[4:], None)
    torch.testing.assert_close(again[4:]["critic"], obs["critic"])
    torch.testing.assert_close(augment(holder, None, actions2[4:])[1][4:], actions)
    # The wrench on the left foot appears, mirrored, on the right foot.
    from sim.envs.env import WRENCH_BODIES

    layout_end = env.layout.size + 1
    w = critic[:, layout_end:].reshape(4, -1, 6)
    w_m = obs2[4:]["critic"][:, layout_end:].numpy().reshape(4, -1, 6)
    left, right = WRENCH_BODIES.index("left_foot"), WRENCH_BODIES.index("right_foot")
    np.testing.assert_allclose(w_m[:, right], w[:, left] * np.r_[VECTOR, PSEUDO_VECTOR])
    assert np.count_nonzero(w[:, left]) == 4 * 6
    env.close()


def test_training_pulls_standing_towards_its_mirror_image_but_not_episodic_motions(tmp_path):
    import json

    from sim.export import actor_from_checkpoint
    from sim.symmetrize import mirror_error
    from sim.train import TrainConfig, Trainer

    small = dict(num_envs=8, steps_per_env=4, hidden=(32, 32), iterations=10, num_threads=1)
    errors = {}
    for symmetry in (True, False):
        trainer = Trainer(TrainConfig(task="standing", symmetry=symmetry,
                                      checkpoint_dir=str(tmp_path / str(symmetry)), **small))
        sym = trainer.alg.symmetry
        assert (sym is not None and sym.use_mirror_loss and not sym.use_data_augmentation) == symmetry
        with torch.no_grad():  # the same planted asymmetry in both runs: a bias on one hip
            trainer.alg.actor.mlp[-1].bias[ROBOT.index("left_hip_roll")] += 0.3
        trainer.train()
        obs = torch.from_numpy(trainer.env.observations()[0])
        state = torch.load(trainer.checkpoint_path, weights_only=False)
        errors[symmetry] = mirror_error(actor_from_checkpoint(state), MirrorMaps.for_env(trainer.env), obs)
        trainer.env.close()
    record = json.loads((tmp_path / "True" / "log.jsonl").read_text().splitlines()[-1])
    assert np.isfinite(record["losses"]["symmetry"])
    # Ten small iterations: the mirror loss halves the asymmetry, PPO alone keeps it.
    assert errors[True] < 0.7 * errors[False]
    jump = Trainer(TrainConfig(task="jump", checkpoint_dir=str(tmp_path / "j"), **small))
    assert jump.alg.symmetry is None
    jump.env.close()


def test_a_resumed_run_keeps_the_symmetry_setting_it_was_trained_with(tmp_path):
    import torch

    from sim.train import Trainer, parse_args

    base = ["standing", "--num-envs", "4", "--steps-per-env", "4", "--hidden", "16", "--iterations", "1",
            "--checkpoint-dir", str(tmp_path)]
    cfg, flags = parse_args(base + ["--no-symmetry"])
    first = Trainer(cfg)
    first.train()
    cfg, flags = parse_args(base)
    assert cfg.symmetry  # the default for fresh runs
    resumed = Trainer(cfg)
    assert resumed.load(inherit=flags["inherit"]) and not resumed.cfg.symmetry and resumed.alg.symmetry is None
    # A checkpoint from before the setting existed trained without it.
    state = torch.load(first.checkpoint_path, weights_only=False)
    del state["config"]["symmetry"]
    torch.save(state, first.checkpoint_path)
    legacy = Trainer(parse_args(base)[0])
    assert legacy.load(inherit=flags["inherit"]) and legacy.alg.symmetry is None
    cfg, flags = parse_args(base + ["--symmetry"])  # given again: it wins
    switched = Trainer(cfg)
    assert switched.load(inherit=flags["inherit"]) and switched.alg.symmetry is not None
    for t in (first, resumed, legacy, switched):
        t.env.close()


def test_symmetrize_makes_the_actor_its_own_mirror_image_and_turns_mirroring_on(tmp_path):
    from sim.export import actor_from_checkpoint
    from sim.symmetrize import main as symmetrize_main
    from sim.symmetrize import mirror_error
    from sim.train import TrainConfig, Trainer

    cfg = TrainConfig(task="standing", num_envs=8, steps_per_env=4, hidden=(32, 32), iterations=1,
                      symmetry=False, checkpoint_dir=str(tmp_path))
    trainer = Trainer(cfg)
    # An asymmetric actor: a bias on one hip's output.
    with torch.no_grad():
        trainer.alg.actor.mlp[-1].bias[ROBOT.index("left_hip_roll")] += 0.3
    trainer.train()
    maps = MirrorMaps.for_env(trainer.env)
    obs = torch.from_numpy(trainer.env.observations()[0])
    before = torch.load(trainer.checkpoint_path, weights_only=False)
    assert mirror_error(actor_from_checkpoint(before), maps, obs) > 0.1
    out = tmp_path / "sym.pt"
    symmetrize_main([str(trainer.checkpoint_path), "--out", str(out), "--num-envs", "16", "--rounds", "2",
                     "--steps", "20", "--epochs", "60", "--threads", "1"])
    after = torch.load(out, weights_only=False)
    assert mirror_error(actor_from_checkpoint(after), maps, obs) < 0.05
    assert after["config"]["symmetry"] and after["iteration"] == before["iteration"]
    torch.testing.assert_close(after["critic_state_dict"], before["critic_state_dict"])
    torch.testing.assert_close(after["actor_state_dict"]["distribution.std_param"],
                               before["actor_state_dict"]["distribution.std_param"])
    rounds = after["symmetrized"]["rounds"]
    assert rounds[-1]["mirror_rms_after"] < rounds[0]["mirror_rms_before"]
    trainer.env.close()
