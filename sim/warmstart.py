"""Behaviour-cloning warm start of the standing actor from a simple balance controller.

    python -m sim.warmstart standing --out policies/checkpoints/standing/warmstart.pt
    python -m sim.train standing --fresh --init-actor policies/checkpoints/standing/warmstart.pt
    python -m sim.warmstart jump --out policies/checkpoints/jump/warmstart.pt   # any task

Why: at the paper's PD gains (knee kP = 15 N m/rad) the knees sag by half a
radian under the robot's weight and the two ankles together (2 x 10 N m/rad)
are softer than the toppling stiffness of the body (about 45 N m/rad), so a
robot that merely holds its reference pose sits down and tips over its toes
within 0.6 s. PPO from a random actor spends most of a 2-core budget
discovering that; the first session's 15M samples did not get past it.

The controller here is the textbook answer: gravity feed-forward (the static
joint torques at the standing pose, divided by kP, added to the setpoints),
a proportional correction towards the reference, and a PD on torso pitch at
both ankles. It keeps the twin standing for seconds under the paper's small
disturbances. The actor is cloned from it with DAgger (the cloned policy
drives, the controller labels the states it visits), then PPO trains that
actor with the paper's rewards exactly as before: the warm start only
chooses where the optimisation begins.

Walking needs one thing more: on one foot the stance knee carries more than
twice its standing load and the stance hip roll 12 N m where standing needs
none, so its controller takes the exact statics of each reference pose on its
support feet as feed-forward (sim/statics.py). So does the bow, whose hips carry the
torso leaning forward (``STATICS_GAINS``).
"""

from __future__ import annotations

import argparse
import logging
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from puppet.control.lowlevel import target_to_action
from puppet.control.rotations import box_minus
from puppet.robot import ROBOT
from sim.envs.tasks import make_task
from sim.statics import SupportStatics

log = logging.getLogger("sim.warmstart")
LEGS = (ROBOT.indices("leg")[:5], ROBOT.indices("leg")[5:])  # left, right
ANKLES = np.array([ROBOT.index("left_ankle"), ROBOT.index("right_ankle")])
HIP_ROLLS = np.array([ROBOT.index("left_hip_roll"), ROBOT.index("right_hip_roll")])
FIT_EPOCHS = 30  # epochs of the first DAgger round


@dataclass(frozen=True)
class ControllerGains:
    posture: float = 0.7  # setpoint correction per rad of joint error
    pitch: float = 2.0  # stance ankle setpoint per rad of torso pitch error
    pitch_rate: float = 0.4  # stance ankle setpoint per rad/s of torso pitch rate
    # Stance hip roll setpoint per rad of torso roll error and per rad/s of roll rate. At
    # -1.5 / -0.2 the roll loop rocks the robot from foot to foot within 1.3 s of a happy
    # dance, and falls twice as often standing under full-range commands.
    roll: float = -0.5
    roll_rate: float = -0.1
    swing_feedforward: float = 0.3  # fraction of the gravity feed-forward kept on a swing leg
    stiff_gain_scale: float = 8.0  # PD gain multiple used to find the static torques
    lead: float = 0.0  # s: the reference is read this far ahead, for the lag of the soft PD


# Walking, with the support statics as its feed-forward. Chosen by mean episode length of
# 64 randomised environments stepping in place and at half the command ranges: the roll
# loop wants the opposite sign once the stance hip carries its single-support torque, and
# a 30 ms lead lifts the feet in time. In place it then survives 4.2 s on average (the
# standing feed-forward: 2.7 s, with 11 % single support against the reference's 76 %);
# at half the ranges 2.0 s (1.7 s).
WALKING_GAINS = ControllerGains(pitch=4.0, pitch_rate=0.4, roll=3.0, roll_rate=0.4, lead=0.03)


def gravity_feedforward(task, gains: ControllerGains = ControllerGains(), seconds: float = 2.0) -> np.ndarray:
    """Setpoint offsets (J,) that make the PD torques hold the standing pose against gravity:
    the mean joint torques of the twin held stiffly (``stiff_gain_scale`` x kP) at the
    standing task's zero-command reference, divided by the nominal kP."""
    from sim.envs.env import EnvConfig, PuppetEnv

    env = PuppetEnv(task, EnvConfig(num_envs=1, randomize=False, disturbances=False, init_joint_noise=0.0))
    try:
        env.command_scale = 0.0
        env.reset(np.arange(1))
        env.actuators.gain_scale[:] = gains.stiff_gain_scale
        ref, _ = task.reference(env.path_frame, env.phase, env.command)
        steps = int(seconds / 0.02)
        torques = []
        for t in range(steps):
            env.step(target_to_action(ref.q))
            if t >= steps // 2:
                torques.append(env.tau[0].copy())
        return np.mean(torques, axis=0) / ROBOT.actuator_param("kp")
    finally:
        env.close()


class BalanceController:
    """Joint setpoints from the true (privileged) state of a PuppetEnv, for any task: the
    task's reference pose plus a feed-forward, posture and pitch corrections.

    The feed-forward is the standing one (``feedforward``, most of it dropped on a swing
    leg) or, given ``statics``, the exact static torques of the reference pose on its
    planned support feet (sim/statics.py), which a step needs.
    With the standing feed-forward and without disturbances, from the start of the motion,
    it completes every happy dance and 88 % of excited motions (64 randomised environments
    each), 22 % of tantrums and no jump; walking it survives for a second or two and
    shuffles. Enough for a start. With the statics and WALKING_GAINS it steps (65 % single
    support in place, 67 % at half the command ranges) and survives 2-4 s."""

    def __init__(self, feedforward: np.ndarray | None, gains: ControllerGains = ControllerGains(),
                 statics: SupportStatics | None = None):
        if (feedforward is None) == (statics is None):
            raise ValueError("a BalanceController takes either the standing feed-forward or the support statics")
        self.feedforward = feedforward
        self.gains = gains
        self.statics = statics

    def __call__(self, env) -> np.ndarray:
        """(N, J) policy actions for the environments' current state."""
        g = self.gains
        ref, _ = env.task.reference(env.path_frame, env.phase, env.command)
        ahead = ref
        if g.lead > 0.0 and env.task.kind == "periodic":
            phase = env.phase + g.lead * env.task.phase_rate(env.command)
            ahead, _ = env.task.reference(env.path_frame, phase, env.command)
        _, quat, _, _ = env.torso()
        error = box_minus(quat, ref.torso_quat)  # body frame: +y tips the torso forward
        rate = env.physics.qvel[:, 3:6]  # free joint angular velocity is in the body frame
        setpoint = ahead.q + g.posture * (ahead.q - env.q_measured)
        if self.statics is not None:
            setpoint += self.statics.torques(ahead) / ROBOT.actuator_param("kp")
        else:
            setpoint[:, ROBOT.indices("neck")] += self.feedforward[ROBOT.indices("neck")]
        stance = ref.contact.astype(float)  # (N, 2): the reference's feet on the ground
        pitch = g.pitch * error[:, 1] + g.pitch_rate * rate[:, 1]
        roll = g.roll * error[:, 0] + g.roll_rate * rate[:, 0]
        for side, leg in enumerate(LEGS):
            on = stance[:, side]
            if self.statics is None:
                # A swing leg carries no weight: most of the feed-forward would only lift it.
                setpoint[:, leg] += (on + (1 - on) * g.swing_feedforward)[:, None] * self.feedforward[leg]
            setpoint[:, ANKLES[side]] += on * pitch
            setpoint[:, HIP_ROLLS[side]] += on * roll
        return target_to_action(setpoint)


# The tasks whose controller takes the support statics as feed-forward, with its gains:
# walking's steps, and the bow, whose hips carry the torso leaning 0.3 rad forward. Of 32
# motions from random phases without disturbances, carried to their end: bow 38 % on the
# standing feed-forward and 84 % on the statics; stomp 47 % and 50 % (early ends sooner on
# the statics); spin 31 % and 25 %; wave 100 % on both. So the others keep the standing one.
STATICS_GAINS = {"walking": WALKING_GAINS, "bow": ControllerGains()}


def controller_for(task_name: str) -> BalanceController:
    """The warm-start controller of a task: those of ``STATICS_GAINS`` on the support
    statics, every other task on the standing feed-forward (the episodic motions start and
    end at the standing pose, and most keep their legs loaded as standing does)."""
    if task_name in STATICS_GAINS:
        return BalanceController(None, STATICS_GAINS[task_name], SupportStatics())
    return BalanceController(gravity_feedforward(make_task("standing")))


def collect(env, controller: BalanceController, policy=None, steps: int = 150,
            action_noise: float = 0.05, rng: np.random.Generator | None = None):
    """Roll out ``policy`` (or the controller when None) with exploration noise and return
    (actor observations, controller actions, mean episode length in steps)."""
    import torch

    rng = rng if rng is not None else np.random.default_rng(0)
    obs, _ = env.observations()
    xs, ys, lengths = [], [], []
    for _ in range(steps):
        label = controller(env)
        if policy is None:
            act = label
        else:
            with torch.no_grad():
                act = policy(torch.from_numpy(obs)).numpy()
        act = act + rng.normal(0.0, action_noise, act.shape)
        xs.append(obs.copy())
        ys.append(label.astype(np.float32))
        before = env.episode_length.copy()
        (obs, _), _, terminated, timeout, _ = env.step(act)
        lengths.extend((before[terminated | timeout] + 1).tolist())
    lengths.extend(env.episode_length.tolist())  # episodes still running count with their length so far
    return np.concatenate(xs), np.concatenate(ys), float(np.mean(lengths))


def fit(mlp, x: np.ndarray, y: np.ndarray, epochs: int = FIT_EPOCHS, batch: int = 1024, lr: float = 1e-3) -> float:
    """Least-squares regression of ``mlp`` on (x, y); returns the final mean squared error."""
    import torch

    opt = torch.optim.Adam(mlp.parameters(), lr=lr)
    xt, yt = torch.from_numpy(x), torch.from_numpy(y)
    n = xt.shape[0]
    loss = torch.tensor(0.0)
    for _ in range(epochs):
        perm = torch.randperm(n)
        for i in range(0, n, batch):
            idx = perm[i:i + batch]
            loss = torch.mean((mlp(xt[idx]) - yt[idx]) ** 2)
            opt.zero_grad()
            loss.backward()
            opt.step()
    with torch.no_grad():
        return float(torch.mean((mlp(xt) - yt) ** 2))


def build_actor_mlp(task_name: str, hidden: tuple[int, ...]):
    """The actor network exactly as sim.train builds it (its ``mlp`` is what we clone into)."""
    from sim.export import build_actor
    from sim.train import TrainConfig

    return build_actor(TrainConfig(task=task_name, hidden=hidden)).mlp


def warm_start(task_name: str = "standing", *, num_envs: int = 256, rounds: int = 4, steps: int = 150,
               hidden: tuple[int, ...] = (256, 256, 256), command_scale: float = 0.5,
               disturbance_scale: float = 0.5, seed: int = 0, num_threads: int = 2):
    """DAgger: round 0 the controller drives, later rounds the cloned actor does; every
    visited state is labelled by the controller and the actor is refitted on all of them.
    The refit continues from the previous round's weights, so each round takes about as
    many gradient steps as the first (fewer epochs over more data).
    Returns (mlp, per-round report)."""
    import torch

    from sim.envs.env import EnvConfig, PuppetEnv

    torch.manual_seed(seed)
    task = make_task(task_name)
    controller = controller_for(task_name)
    if controller.feedforward is not None:
        log.info("gravity feed-forward (rad): %s", np.round(controller.feedforward, 3).tolist())
    env = PuppetEnv(task, EnvConfig(num_envs=num_envs, seed=seed, num_threads=num_threads))
    env.command_scale = command_scale
    if env.disturbances:
        env.disturbances.scale = disturbance_scale
    mlp = build_actor_mlp(task_name, hidden)
    rng = np.random.default_rng(seed)
    xs, ys, report = [], [], []
    try:
        for r in range(rounds):
            t0 = time.time()
            env.reset(np.arange(num_envs))
            x, y, length = collect(env, controller, None if r == 0 else mlp, steps, rng=rng)
            xs.append(x)
            ys.append(y)
            mse = fit(mlp, np.concatenate(xs), np.concatenate(ys), epochs=max(1, round(FIT_EPOCHS / (r + 1))))
            driver = "controller" if r == 0 else "actor"
            report.append({"round": r, "driver": driver, "episode_length": length, "mse": mse,
                           "samples": int(sum(a.shape[0] for a in xs))})
            log.info("round %d: %s drove, mean episode %.0f steps; fit on %d samples, mse %.4f (%.0f s)",
                     r, driver, length, report[-1]["samples"], mse, time.time() - t0)
    finally:
        env.close()
    return mlp, report


def main(argv=None) -> int:
    import torch

    logging.basicConfig(level=logging.INFO, format="%(asctime)s %(message)s", datefmt="%H:%M:%S")
    p = argparse.ArgumentParser(prog="python -m sim.warmstart", description=__doc__.splitlines()[0])
    p.add_argument("task", help="standing, walking or an episodic motion id")
    p.add_argument("--out", type=Path, required=True, help="file for sim.train --init-actor")
    p.add_argument("--num-envs", type=int, default=256)
    p.add_argument("--rounds", type=int, default=4)
    p.add_argument("--steps", type=int, default=150, help="policy steps per round")
    p.add_argument("--hidden", type=int, nargs="+", default=[256, 256, 256])
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--threads", type=int, default=2, help="simulation threads")
    a = p.parse_args(argv)
    mlp, report = warm_start(a.task, num_envs=a.num_envs, rounds=a.rounds, steps=a.steps,
                             hidden=tuple(a.hidden), seed=a.seed, num_threads=a.threads)
    a.out.parent.mkdir(parents=True, exist_ok=True)
    torch.save({"task": a.task, "hidden": list(a.hidden), "mlp_state_dict": mlp.state_dict(),
                "report": report}, a.out)
    log.info("wrote %s", a.out)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
