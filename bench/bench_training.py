"""Training throughput: environment steps per second and the PPO update cost.

    python bench/bench_training.py [--num-envs 256] [--steps 20]

The vectorised environment (sim/envs/env.py: mujoco.rollout over all
environments, numpy actuator model and low-level path) is compared with the
baseline of a plain per-environment Python loop on the same model: one
MjData per environment stepped with mj_step, the same actuator model and
low-level controller applied one environment at a time. The PPO update is
timed for the configured network on one batch (envs x 24 steps).
"""

from __future__ import annotations

import argparse
import time

import mujoco
import numpy as np

from puppet.control.actuator import ActuatorModel
from puppet.control.lowlevel import LowLevelController, action_to_target
from puppet.model import ModelIndex, load_model
from puppet.robot import ROBOT, SUBSTEPS


def vectorised_steps_per_second(num_envs: int, steps: int) -> float:
    from sim.envs.env import EnvConfig, PuppetEnv
    from sim.envs.tasks import StandTask

    env = PuppetEnv(StandTask(), EnvConfig(num_envs=num_envs, seed=0))
    actions = np.zeros((num_envs, ROBOT.num_joints))
    env.step(actions)
    start = time.perf_counter()
    for _ in range(steps):
        env.step(actions)
    rate = num_envs * steps / (time.perf_counter() - start)
    env.close()
    return rate


def python_loop_steps_per_second(num_envs: int, steps: int) -> float:
    """Baseline: the same physics and actuator code, one environment at a time."""
    model = load_model()
    index = ModelIndex.of(model)
    datas = [mujoco.MjData(model) for _ in range(num_envs)]
    for d in datas:
        mujoco.mj_resetDataKeyframe(model, d, model.key("nominal").id)
    actuators = [ActuatorModel(1, np.random.default_rng(i)) for i in range(num_envs)]
    lowlevels = [LowLevelController(1) for _ in range(num_envs)]
    target = action_to_target(np.zeros((1, ROBOT.num_joints)))
    dt = model.opt.timestep
    start = time.perf_counter()
    for _ in range(steps):
        for d, act, ll in zip(datas, actuators, lowlevels):
            ll.set_target(target)
            for _ in range(SUBSTEPS):
                q, qdot = d.qpos[index.qpos][None], d.qvel[index.qvel][None]
                tau, tau_m = act.joint_torque(ll.setpoint(act.measure(q, qdot, np.zeros_like(q))), q, qdot, dt)
                d.ctrl[index.ctrl] = tau[0]
                mujoco.mj_step(model, d)
    return num_envs * steps / (time.perf_counter() - start)


def ppo_update_seconds(num_envs: int, hidden: tuple[int, ...]) -> float:
    """Wall time of one PPO update (5 epochs x 4 mini-batches) on a num_envs x 24 batch."""
    import torch
    from rsl_rl.algorithms import PPO

    from tensordict import TensorDict

    from sim.train import TrainConfig, rsl_config

    class FakeEnv:  # the real observation sizes without stepping physics
        def __init__(self):
            from puppet.control.observation import ObservationLayout

            size = ObservationLayout.for_kind("perpetual").size
            self.num_envs, self.num_actions = num_envs, ROBOT.num_joints
            self.max_episode_length, self.device, self.cfg = 600, "cpu", {}
            self.episode_length_buf = torch.zeros(num_envs, dtype=torch.long)
            self._obs = TensorDict({"policy": torch.zeros(num_envs, size),
                                    "critic": torch.zeros(num_envs, size + 1)}, batch_size=[num_envs])

        def get_observations(self):
            return self._obs

    env = FakeEnv()
    cfg = rsl_config(TrainConfig(num_envs=num_envs, hidden=hidden))
    alg = PPO.construct_algorithm(env.get_observations(), env, cfg, "cpu")
    obs = env.get_observations()
    with torch.inference_mode():
        for _ in range(cfg["num_steps_per_env"]):
            alg.act(obs)
            alg.process_env_step(obs, torch.rand(num_envs), torch.zeros(num_envs, dtype=torch.bool),
                                 {"time_outs": torch.zeros(num_envs, dtype=torch.bool)})
        alg.compute_returns(obs)
    start = time.perf_counter()
    alg.update()
    return time.perf_counter() - start


def measure(quick: bool = False) -> list:
    from metric import Metric

    n, steps = (64, 5) if quick else (256, 20)
    vec = vectorised_steps_per_second(n, steps)
    loop = python_loop_steps_per_second(min(n, 32), max(2, steps // 4))
    out = [Metric(f"training environment steps/s ({n} envs, 12 physics steps each)", vec, "steps/s",
                  baseline=loop, baseline_name="plain per-environment Python loop", better="higher")]
    for hidden in ((256, 256, 256), (512, 512, 512)):
        out.append(Metric(f"PPO update, {'x'.join(map(str, hidden))} network, 512x24 batch",
                          ppo_update_seconds(512, hidden), "s"))
    return out


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--num-envs", type=int, default=256)
    p.add_argument("--steps", type=int, default=20)
    a = p.parse_args()
    vec = vectorised_steps_per_second(a.num_envs, a.steps)
    loop = python_loop_steps_per_second(min(a.num_envs, 32), max(2, a.steps // 4))
    print(f"vectorised environment ({a.num_envs} envs): {vec:8.0f} steps/s")
    print(f"plain per-environment loop (baseline)    : {loop:8.0f} steps/s  -> {vec / loop:.1f}x")
    for hidden in ((256, 256, 256), (512, 512, 512)):
        print(f"PPO update {'x'.join(map(str, hidden))}, 512x24 batch: {ppo_update_seconds(512, hidden):.2f} s")


if __name__ == "__main__":
    main()
