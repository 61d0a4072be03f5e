"""Train a policy with PPO (rsl_rl) on the vectorised twin environments.

    python -m sim.train standing --budget-minutes 60        # start or resume
    python -m sim.train walking --iterations 2000
    python -m sim.train jump --fresh                        # ignore an existing checkpoint

Resumable: every ``--save-every`` iterations and at the end (budget reached,
Ctrl-C) the run writes ``runs/<task>/checkpoint.pt`` (networks, optimiser,
iteration, sample count, wall time) and appends progress to
``runs/<task>/log.jsonl``; the resolved configuration is saved beside them.
Start again with the same command to continue. ``--checkpoint-dir`` can point
at a committed folder (policies/checkpoints/) so the next session resumes.

PPO hyperparameters follow the paper's table (clip 0.2, entropy 0, gamma 0.99,
lambda 0.95, desired KL 0.01 with the adaptive learning rate, max grad norm
1.0, 5 epochs, 4 mini-batches); the batch (envs x steps) and network width
are sized for a 2-core CPU (see --help).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import logging
import signal
import subprocess
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch
import yaml
from tensordict import TensorDict

from puppet.control.disturbance import ALL, LONG_SMALL, SHORT_LARGE, SMALL
from sim.envs.env import EnvConfig, PuppetEnv
from sim.envs.tasks import EDGE_FRACTION, StandTask, WalkTask, make_task
from sim.symmetry import SYMMETRIC_KINDS, MirrorMaps, augment

log = logging.getLogger("sim.train")
REPO = Path(__file__).resolve().parents[1]


@dataclass
class TrainConfig:
    task: str = "standing"
    num_envs: int = 2048  # docs/training.md: smaller batches are too noisy for the KL target
    steps_per_env: int = 24
    hidden: tuple[int, ...] = (256, 256, 256)
    learning_rate: float = 1e-3
    init_std: float = 0.25
    iterations: int = 100_000
    budget_minutes: float = 0.0  # 0: no wall-clock budget
    save_every: int = 10
    curriculum_iterations: int = 1500  # disturbances ramp in linearly over these (paper)
    # Command curriculum: commands are drawn this fraction of the way out from their defaults,
    # widened while episodes run long and few steps score zero, narrowed when most do.
    command_scale_start: float = 0.1
    command_scale_step: float = 0.02
    seed: int = 0
    num_threads: int = 2
    checkpoint_dir: str = ""  # default runs/<task>
    # Warm start (sim/warmstart.py): a fresh run's actor starts from this cloned network, and
    # for the first critic_warmup_iterations only the critic learns, so that a random value
    # function does not steer the actor away from a policy that already balances.
    init_actor: str = ""
    critic_warmup_iterations: int = 0
    # The adaptive schedule sets one rate for actor and critic from the actor's KL; once the
    # action std is small that rate sits at rsl_rl's floor (1e-5) and the value function barely
    # learns. The critic steps at no less than this rate (0: the shared rate, as rsl_rl does).
    critic_min_learning_rate: float = 1e-4
    # Left-right symmetry (sim/symmetry.py) for standing and walking, as rsl_rl's mirror loss:
    # mirror_loss_coeff x the mean squared difference between the actor's mean action on each
    # sample's mirror image and the mirrored mean action. Episodic motions are not symmetric and
    # train without it; a resumed run keeps its own setting.
    symmetry: bool = True
    mirror_loss_coeff: float = 100.0
    # Survival reward on top of the paper's (sim.envs.env.EnvConfig.extra_survival says why);
    # 0 is the paper's formulation. A resumed run keeps its own unless the flag is given again.
    extra_survival: float = 30.0
    # The small disturbance categories' wrenches times this once ramped in. Above 1 the policy
    # trains on harder sustained pushes than the criterion's (the paper's table, 1.0): at 1.0
    # standing met the 10-16 N sustained pushes that fell it too rarely to learn from them.
    # A resumed run keeps its own unless the flag is given again.
    small_disturbance_gain: float = 1.0
    # Standing and walking: the probability that a drawn command keeps an entry at its default
    # (None: the task's own, sim.envs.tasks). At the standing task's 0.3 a draw moves all eight
    # entries at once in 6 % of holds; the criterion's random commands always do, and that is
    # where its falls come. A resumed run keeps its own unless the flag is given again.
    default_command_probability: float | None = None
    # Standing and walking: the probability that a drawn entry not kept at its default comes
    # from the outer quarter of its range at either end (sim.envs.tasks.EDGE_FRACTION) rather
    # than from all of it. The criterion's falls gather where several entries sit near their
    # limits at once, which a uniform draw rarely reaches. A resumed run keeps its own unless
    # the flag is given again.
    edge_command_probability: float = 0.0
    # Standing: the probability that an episode starts from the walking reference at a
    # double-support window (sim.envs.tasks.StandTask) instead of at rest. In an hour's soak
    # most standing falls came within 1.5 s of the switch from walking, which no episode that
    # starts at rest trains. A resumed run keeps its own unless the flag is given again.
    walk_start_probability: float = 0.0
    # Standing: a handover bank (sim.handover_bank) that those walk starts come from, states the
    # walking policy reached, instead of the walking reference's. Empty: the reference's.
    walk_start_bank: str = ""
    # Walking and the episodic motions: the probability that an episode starts from the
    # standing reference at rest, at the phase the motion starts at in use (the walk's start
    # phase, sim.envs.tasks.WalkTask; an episodic motion's 0), as every walk and motion starts in
    # use, instead of on its own reference along the way. A resumed run keeps its own unless
    # the flag is given again.
    stand_start_probability: float = 0.0
    # Walking and the episodic motions: a handover bank from standing (sim.handover_bank) that
    # those stand starts come from, states the standing policy reached with its action history,
    # instead of the standing reference at rest. Empty: the reference's.
    stand_start_bank: str = ""
    # Standing: the probability that an episode starts where an episodic motion ended, from a
    # state in ``episodic_start_bank`` (sim.handover_bank, recorded with the episodic
    # policies): the switcher hands standing over at a motion's end, with its end pose,
    # momentum and control, which no start at rest or from walking trains. A resumed run keeps
    # its own unless the flag is given again.
    episodic_start_probability: float = 0.0
    episodic_start_bank: str = ""
    # Episodic motions: end an episode when the torso's heading is this far from the motion's
    # (sim.envs.env.EnvConfig.max_heading_error; 0: never). A resumed run keeps its own unless
    # the flag is given again.
    max_heading_error: float = 0.0

    def run_dir(self) -> Path:
        return Path(self.checkpoint_dir) if self.checkpoint_dir else REPO / "runs" / self.task

    def checkpoint_path(self) -> Path:
        return self.run_dir() / "checkpoint.pt"


# Config fields a resumed run inherits from its checkpoint (unless given again), and their
# values for checkpoints saved before the field existed.
INHERITED = {"curriculum_iterations": None, "symmetry": False, "extra_survival": 30.0,
             "small_disturbance_gain": 1.0, "default_command_probability": None,
             "edge_command_probability": 0.0, "walk_start_probability": 0.0,
             "walk_start_bank": "", "stand_start_probability": 0.0, "stand_start_bank": "",
             "episodic_start_probability": 0.0, "episodic_start_bank": "",
             "max_heading_error": 0.0}
# Starts from another policy's states, by the mode handed over from: the task attribute that
# holds the bank, what the starts are from, the refusal for a task without them and what
# the bank is recorded with.
OTHER_STARTS = {
    "walk": ("walk_bank", "walking", "only standing starts from walking, not {task}", "the walking policy"),
    "stand": ("stand_bank", "standing", "{task} does not start from standing", "the standing policy"),
    "episodic": ("episodic_bank", "the end of an episodic motion",
                 "only standing starts from the end of an episodic motion, not {task}", "the episodic policies"),
}
# The iteration each disturbance category began at, for checkpoints saved before this was
# recorded: those never trained with the large torso push (a reset drew a whole off duration,
# 12-15 s, longer than an episode), so it begins where such a run resumes.
LEGACY_DISTURBANCE_STARTS = {"short_small": 0, "long_small": 0}
# How the run began: a resumed run always reports (and, within the warm-up, uses) its own.
STARTED_WITH = ("init_std", "init_actor", "critic_warmup_iterations")


def rsl_config(cfg: TrainConfig) -> dict:
    mlp = {"class_name": "rsl_rl.models.MLPModel", "hidden_dims": list(cfg.hidden), "activation": "elu",
           "obs_normalization": False}
    return {
        "num_steps_per_env": cfg.steps_per_env,
        "obs_groups": {"actor": ["policy"], "critic": ["critic"]},
        "algorithm": {
            "class_name": "rsl_rl.algorithms.PPO",
            "num_learning_epochs": 5, "num_mini_batches": 4, "clip_param": 0.2, "gamma": 0.99, "lam": 0.95,
            "value_loss_coef": 1.0, "entropy_coef": 0.0, "learning_rate": cfg.learning_rate,
            "max_grad_norm": 1.0, "schedule": "adaptive", "desired_kl": 0.01, "use_clipped_value_loss": True,
        },
        "actor": {**mlp, "distribution_cfg": {"class_name": "rsl_rl.modules.distribution.GaussianDistribution",
                                              "init_std": cfg.init_std}},
        "critic": dict(mlp),
        "multi_gpu": None,
    }


class RslEnv:
    """Adapts PuppetEnv (numpy) to rsl_rl's VecEnv (torch TensorDicts)."""

    def __init__(self, env: PuppetEnv):
        self.env = env
        self.num_envs = env.num_envs
        self.num_actions = env.num_actions
        self.max_episode_length = env.max_episode_length
        self.episode_length_buf = torch.zeros(env.num_envs, dtype=torch.long)
        self.device = "cpu"
        self.cfg = {}
        self._obs = self._pack(*env.observations())

    def _pack(self, actor: np.ndarray, critic: np.ndarray) -> TensorDict:
        return TensorDict({"policy": torch.from_numpy(actor), "critic": torch.from_numpy(critic)},
                          batch_size=[self.num_envs])

    def get_observations(self) -> TensorDict:
        return self._obs

    def step(self, actions: torch.Tensor):
        (actor, critic), reward, terminated, timeout, info = self.env.step(actions.numpy())
        self._obs = self._pack(actor, critic)
        self.episode_length_buf = torch.from_numpy(self.env.episode_length.copy())
        dones = torch.from_numpy(terminated | timeout)
        extras = {"time_outs": torch.from_numpy(timeout), "info": info}
        return self._obs, torch.from_numpy(reward.astype(np.float32)), dones, extras


class CriticFloorAdam(torch.optim.Adam):
    """Adam over two parameter groups, the actor's and the critic's, whose critic group never
    steps at a rate below ``critic_min_lr`` (rsl_rl writes its scheduled rate into every group
    before each step)."""

    def __init__(self, actor_params, critic_params, lr: float, critic_min_lr: float):
        super().__init__([{"params": list(actor_params)}, {"params": list(critic_params)}], lr=lr)
        self.critic_min_lr = critic_min_lr

    def step(self, closure=None):
        critic = self.param_groups[1]
        critic["lr"] = max(critic["lr"], self.critic_min_lr)
        return super().step(closure)


def git_commit() -> str:
    try:
        return subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=REPO, capture_output=True,
                              text=True, check=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return "unknown"


class Trainer:
    def __init__(self, cfg: TrainConfig):
        from rsl_rl.algorithms import PPO

        torch.manual_seed(cfg.seed)
        torch.set_num_threads(max(1, cfg.num_threads))
        torch.set_flush_denormal(True)  # subnormal floats make CPU arithmetic many times slower
        self.cfg = cfg
        task = make_task(cfg.task)
        self._set_task_draws(task)  # before the environment draws its first commands and starts
        self.env = PuppetEnv(task, EnvConfig(num_envs=cfg.num_envs, seed=cfg.seed,
                                             num_threads=cfg.num_threads,
                                             extra_survival=cfg.extra_survival,
                                             max_heading_error=cfg.max_heading_error))
        self.vec = RslEnv(self.env)
        if self.env.layout.kind in SYMMETRIC_KINDS:
            self.vec.mirror = MirrorMaps.for_env(self.env)  # read by sim.symmetry.augment
        self.rsl_cfg = rsl_config(cfg)
        self.alg = PPO.construct_algorithm(self.vec.get_observations(), self.vec, self.rsl_cfg, "cpu")
        if cfg.critic_min_learning_rate > 0:
            self.alg.optimizer = CriticFloorAdam(self.alg.actor.parameters(), self.alg.critic.parameters(),
                                                 cfg.learning_rate, cfg.critic_min_learning_rate)
        self._set_symmetry()
        self.iteration = 0
        self.samples = 0
        # Each category ramps in over curriculum_iterations from the iteration it began at.
        self.disturbance_starts = {c.name: 0 for c in ALL}
        self.command_scale = cfg.command_scale_start
        self.wall_seconds = 0.0
        self.dir = cfg.run_dir()
        self.dir.mkdir(parents=True, exist_ok=True)
        self._stop = False

    def _adapt_commands(self, termination_rate: float, zero_reward: float) -> None:
        """Widen the command ranges while the policy copes (at its current termination rate
        an episode would run at least 80 % of its length, and few steps score zero), narrow
        them when most steps score zero; between 10 % and 100 %. The rate per step is used
        rather than the mean length of finished episodes, which short episodes dominate."""
        long_enough = termination_rate * 0.8 * self.env.max_episode_length < 1.0
        step = self.cfg.command_scale_step
        if long_enough and zero_reward < 0.3:
            self.command_scale = min(1.0, self.command_scale + step)
        elif zero_reward > 0.6:
            self.command_scale = max(self.cfg.command_scale_start, self.command_scale - step)

    # -- checkpoints ----------------------------------------------------------------------
    @property
    def checkpoint_path(self) -> Path:
        return self.cfg.checkpoint_path()

    def save(self) -> None:
        state = self.alg.save()
        state.update(iteration=self.iteration, samples=self.samples, wall_seconds=self.wall_seconds,
                     command_scale=self.command_scale, disturbance_starts=self.disturbance_starts,
                     config=dataclasses.asdict(self.cfg), commit=git_commit())
        tmp = self.checkpoint_path.with_suffix(".tmp")
        torch.save(state, tmp)
        tmp.replace(self.checkpoint_path)  # never leave a half-written checkpoint

    def load(self, reset_critic: bool = False, inherit: tuple[str, ...] = ()) -> bool:
        """Resume from the checkpoint; ``reset_critic`` keeps the actor but starts a fresh critic
        and optimiser (after a change of reward scale the old value function is useless).
        ``inherit``: config fields taken from the checkpoint's run instead of ``self.cfg``."""
        if not self.checkpoint_path.is_file():
            return False
        state = torch.load(self.checkpoint_path, weights_only=False)
        saved = state.get("config", {})
        for key in ("task", "hidden"):
            if key in saved and tuple(np.atleast_1d(saved[key])) != tuple(np.atleast_1d(getattr(self.cfg, key))):
                raise SystemExit(f"{self.checkpoint_path}: saved {key}={saved[key]!r} does not match "
                                 f"{getattr(self.cfg, key)!r}; use --fresh or another --checkpoint-dir")
        for key in inherit:
            value = saved.get(key, INHERITED[key])
            if key.endswith("_bank"):
                value = self._moved_bank(value)
            if value is not None:
                setattr(self.cfg, key, value)
        for key in STARTED_WITH:
            if key in saved:
                setattr(self.cfg, key, saved[key])
        self.env.cfg.extra_survival = self.cfg.extra_survival
        self.env.cfg.max_heading_error = self.cfg.max_heading_error
        self._set_task_draws(self.env.task)
        self._set_symmetry()
        if not reset_critic:
            self._adapt_saved_critic(state)
        load_cfg = {"actor": True, "critic": not reset_critic, "optimizer": not reset_critic,
                    "iteration": True, "rnd": False}
        self.alg.load(state, load_cfg, True)
        self.iteration = state["iteration"]
        self.samples = state["samples"]
        self.wall_seconds = state["wall_seconds"]
        self.command_scale = state.get("command_scale", self.cfg.command_scale_start)
        saved_starts = state.get("disturbance_starts", LEGACY_DISTURBANCE_STARTS)
        self.disturbance_starts = {c.name: saved_starts.get(c.name, self.iteration) for c in ALL}
        return True

    def _moved_bank(self, path: str) -> str:
        """A resumed run's own handover bank: at the path the run was given, or else the file
        of that name in this run's directory (a run directory copied or cloned carries its
        bank along with the checkpoint, while the saved path names where the run trained)."""
        if not path or Path(path).is_file():
            return path
        here = self.dir / Path(path).name
        if here.is_file():
            log.info("the run's bank %s is not there; using %s from the run's directory", path, here)
            return str(here)
        return path  # refused with the file and the reason when the bank is loaded

    def set_action_std(self, std: float) -> None:
        """Set the actor's action noise (every joint) to ``std``. With the paper's entropy
        weight of 0 the noise only shrinks; once it is small, a mean step that keeps the KL at
        its target is tiny and the adaptive rate sits at its floor. Raising it lets the rate,
        and so the policy, move again."""
        with torch.no_grad():
            self.alg.actor.distribution.std_param.fill_(std)

    def _ramp_disturbances(self) -> None:
        """The paper's linear ramp over curriculum_iterations, from the run's start; a category
        a run began later (the large push, for runs from before it could strike) ramps in over
        as many iterations from its own start, on top; the small categories times
        small_disturbance_gain."""
        def ramp(start: int) -> float:
            return min(1.0, max(0, self.iteration - start) / max(1, self.cfg.curriculum_iterations))

        d = self.env.disturbances
        d.scale = ramp(0)
        small = {c.name for c in SMALL}
        for name, start in self.disturbance_starts.items():
            gain = self.cfg.small_disturbance_gain if name in small else 1.0
            d.set_category_scale(name, gain * (ramp(start) if start > 0 else 1.0))

    def _set_task_draws(self, task) -> None:
        """The task's command draws and its share of starts from another policy (standing's
        from walking and from the episodic motions' ends, walking's and the motions' from
        standing)."""
        p_default, p_edge = self.cfg.default_command_probability, self.cfg.edge_command_probability
        for mode, (bank_attr, _, refusal, _) in OTHER_STARTS.items():
            p, bank = getattr(self.cfg, f"{mode}_start_probability"), getattr(self.cfg, f"{mode}_start_bank")
            if not hasattr(task, f"{mode}_start_probability"):
                for flag, given in ((f"--{mode}-start-probability", p > 0.0), (f"--{mode}-start-bank", bool(bank))):
                    if given:
                        raise SystemExit(f"{flag}: {refusal.format(task=self.cfg.task)}")
            else:
                bank = self._start_bank(mode, bank)
                # Episodic starts have no reference to fall back on. Until a resumed run's own
                # bank is loaded there are none; train() refuses a run that still has no bank.
                setattr(task, f"{mode}_start_probability", 0.0 if mode == "episodic" and bank is None else p)
                setattr(task, bank_attr, bank)
        if task.command_type is None:
            for flag, given in (("--default-command-probability", p_default is not None),
                                ("--edge-command-probability", p_edge > 0.0)):
                if given:
                    raise SystemExit(f"{flag}: the {self.cfg.task} task has no commands")
            return
        if p_default is not None:
            task.default_command_probability = p_default
        task.edge_command_probability = p_edge

    def _start_bank(self, from_mode: str, path: str):
        """The run's handover bank from ``from_mode`` (walk, stand or episodic) at ``path``, or None for
        none (a run given one without such starts is refused when it starts training: a resumed
        run's probability is only known once it is loaded)."""
        from sim.handover_bank import HandoverBank, HandoverBankError

        if not path:
            return None
        flag = f"--{from_mode}-start-bank"
        try:
            bank = HandoverBank.load(path)
        except HandoverBankError as e:
            raise SystemExit(f"{flag}: {e}") from None
        if bank.from_mode != from_mode:
            raise SystemExit(f"{flag}: {path}: meta.from_mode: {bank.from_mode!r}, this run starts from "
                             f"{from_mode!r} (record the bank with {OTHER_STARTS[from_mode][3]})")
        log.info("%s starts from %s: %d states of %s", from_mode, path, len(bank), bank.policy)
        return bank

    def _set_symmetry(self) -> None:
        """rsl_rl's Symmetry extension (the mirror loss) on or off, per cfg and task.

        Not its data augmentation: a mirrored sample keeps the log-probability of the action
        actually taken, so unless the policy is exactly symmetric it is off-policy. At an action
        std of 0.04 a mirror error of a quarter of that put most mirrored PPO ratios outside the
        clip range: the surrogate loss rose from -0.002 to +0.07 and the KL held the adaptive
        rate at its floor. The loss makes the policy symmetric without such samples."""
        from rsl_rl.extensions import Symmetry

        on = self.cfg.symmetry and hasattr(self.vec, "mirror")
        self.alg.symmetry = Symmetry(self.vec, augment, use_mirror_loss=True,
                                     mirror_loss_coeff=self.cfg.mirror_loss_coeff) if on else None

    def _adapt_saved_critic(self, state: dict) -> None:
        """Fit a checkpoint's critic and optimiser state to this run, in place.

        - Parameter groups: one shared group (rsl_rl's, or critic_min_learning_rate 0) and the
          actor/critic pair of CriticFloorAdam convert into each other.
        - A critic input that has grown since (inputs are only ever appended: the disturbance
          wrenches were) gets zero weights for the new inputs, with zero optimiser moments, so
          the value function is unchanged until it learns to use them.
        """
        opt = state["optimizer_state_dict"]
        groups = opt["param_groups"]
        ids = [i for g in groups for i in g["params"]]
        now = self.alg.optimizer.param_groups
        if len(groups) != len(now):
            n_actor = len(now[0]["params"])
            opt["param_groups"] = ([dict(groups[0], params=ids[:n_actor]), dict(groups[0], params=ids[n_actor:])]
                                   if len(now) == 2 else [dict(groups[0], params=ids)])
        first = self.alg.critic.mlp[0]
        key = "mlp.0.weight"
        saved = state["critic_state_dict"][key]
        grow = first.in_features - saved.shape[1]
        if grow < 0:
            raise SystemExit(f"{self.checkpoint_path}: its critic takes {saved.shape[1]} inputs, more than this "
                             f"run's {first.in_features}; use --fresh or --reset-critic")
        if grow == 0:
            return
        log.info("critic input grew from %d to %d: the new inputs start with zero weights",
                 saved.shape[1], first.in_features)
        pad = lambda t: torch.cat([t, t.new_zeros(t.shape[0], grow)], dim=1)  # noqa: E731
        state["critic_state_dict"][key] = pad(saved)
        params = [p for g in now for p in g["params"]]
        moments = opt["state"].get(ids[next(i for i, p in enumerate(params) if p is first.weight)], {})
        for name in ("exp_avg", "exp_avg_sq"):
            if name in moments:
                moments[name] = pad(moments[name])

    def init_actor(self, path: Path | str) -> None:
        """Start the actor's mean network from a sim.warmstart file."""
        state = torch.load(path, weights_only=False)
        if state.get("task") != self.cfg.task or tuple(state.get("hidden", ())) != tuple(self.cfg.hidden):
            raise SystemExit(f"{path}: warm start for task={state.get('task')!r} hidden={state.get('hidden')!r} "
                             f"does not match task={self.cfg.task!r} hidden={list(self.cfg.hidden)!r}")
        self.alg.actor.mlp.load_state_dict(state["mlp_state_dict"])

    def _set_actor_frozen(self, frozen: bool) -> None:
        was_frozen = not next(self.alg.actor.parameters()).requires_grad
        for p in self.alg.actor.parameters():
            p.requires_grad_(not frozen)
        # While frozen the KL is 0, which would drive the adaptive rate to its maximum: hold the
        # configured rate for the critic. When the actor starts learning, start from the
        # schedule's floor and let the KL rule raise it, so the first steps cannot wreck it.
        rate = self.cfg.learning_rate if frozen else (1e-5 if was_frozen else None)
        if rate is not None:
            self.alg.learning_rate = rate
            for group in self.alg.optimizer.param_groups:
                group["lr"] = rate

    def _open_log(self):
        """A fresh run starts a new log; a resumed one keeps the lines up to its checkpoint.

        A run cut off between checkpoints has logged iterations that it will now train
        again: drop those, so the log holds each iteration once.
        """
        path = self.dir / "log.jsonl"
        if self.iteration == 0 or not path.exists():
            return path.open("w")
        kept = [line for line in path.read_text().splitlines(keepends=True)
                if line.strip() and json.loads(line)["iteration"] <= self.iteration]
        path.write_text("".join(kept))
        return path.open("a")

    # -- loop -----------------------------------------------------------------------------
    def train(self) -> None:
        cfg = self.cfg
        for mode, (_, source, _, _) in OTHER_STARTS.items():
            p, bank = getattr(cfg, f"{mode}_start_probability"), getattr(cfg, f"{mode}_start_bank")
            if bank and p <= 0.0:
                raise SystemExit(f"--{mode}-start-bank {bank}: no episode starts from {source}; give "
                                 f"--{mode}-start-probability above 0, or --{mode}-start-bank '' to drop the bank")
        if cfg.episodic_start_probability > 0.0 and not cfg.episodic_start_bank:
            raise SystemExit("--episodic-start-probability: the starts come from a bank; give --episodic-start-bank "
                             "(python -m sim.handover_bank with the episodic policies)")
        (self.dir / "config.yaml").write_text(yaml.safe_dump(dataclasses.asdict(cfg), sort_keys=False))
        signal.signal(signal.SIGTERM, lambda *_: setattr(self, "_stop", True))
        start_wall = time.time()
        budget = cfg.budget_minutes * 60 if cfg.budget_minutes > 0 else float("inf")
        obs = self.vec.get_observations()
        self.alg.train_mode()
        episode_reward = np.zeros(self.env.num_envs)
        finished_rewards: list[float] = []
        finished_lengths: list[int] = []
        logf = self._open_log()
        try:
            while self.iteration < cfg.iterations and not self._stop:
                t0 = time.time()
                if self.env.disturbances:
                    self._ramp_disturbances()
                self.env.command_scale = self.command_scale
                terms: dict[str, float] = {}
                fell = zero_reward = terminations = 0.0
                with torch.inference_mode():
                    for _ in range(cfg.steps_per_env):
                        lengths_before = self.env.episode_length.copy()
                        actions = self.alg.act(obs)
                        obs, rewards, dones, extras = self.vec.step(actions)
                        self.alg.process_env_step(obs, rewards, dones, extras)
                        episode_reward += rewards.numpy()
                        done = dones.numpy()
                        finished_rewards.extend(episode_reward[done].tolist())
                        finished_lengths.extend((lengths_before[done] + 1).tolist())
                        episode_reward[done] = 0.0
                        info = extras["info"]
                        fell += info["fell"] / cfg.steps_per_env
                        ended = dones & ~extras["time_outs"]
                        terminations += float(ended.float().mean()) / cfg.steps_per_env
                        zero_reward += info["zero_reward"] / cfg.steps_per_env
                        for k, v in info["terms"].items():
                            terms[k] = terms.get(k, 0.0) + v / cfg.steps_per_env
                    self.alg.compute_returns(obs)
                collect = time.time() - t0
                warming_up = self.iteration < cfg.critic_warmup_iterations
                self._set_actor_frozen(warming_up)
                losses, _ = self.alg.update()
                self.iteration += 1
                self.samples += cfg.num_envs * cfg.steps_per_env
                elapsed = time.time() - t0
                self.wall_seconds += elapsed
                finished_rewards, finished_lengths = finished_rewards[-200:], finished_lengths[-200:]
                self._adapt_commands(terminations, zero_reward)
                record = {
                    "iteration": self.iteration, "samples": self.samples, "wall_s": round(self.wall_seconds, 1),
                    "steps_per_s": round(cfg.num_envs * cfg.steps_per_env / elapsed),
                    "collect_s": round(collect, 2), "update_s": round(elapsed - collect, 2),
                    "episode_reward": float(np.mean(finished_rewards)) if finished_rewards else None,
                    "episode_length": float(np.mean(finished_lengths)) if finished_lengths else None,
                    "fall_rate_per_step": fell, "termination_rate_per_step": round(terminations, 5),
                    "zero_reward_fraction": round(zero_reward, 3),
                    "command_scale": round(self.command_scale, 3),
                    "disturbance_scale": round(self.env.disturbances.scale, 3) if self.env.disturbances else 0.0,
                    "disturbance_category_scales": {
                        c.name: round(self.env.disturbances.category_scale(c.name), 3) for c in ALL}
                    if self.env.disturbances else {},
                    "learning_rate": float(self.alg.learning_rate),
                    "critic_learning_rate": float(self.alg.optimizer.param_groups[-1]["lr"]),
                    "action_std": float(self.alg.get_policy().distribution.std.mean().detach()) if hasattr(
                        self.alg.get_policy().distribution, "std") else None,
                    "losses": {k: float(v) for k, v in losses.items()},
                    "terms": {k: round(v, 4) for k, v in terms.items()},
                }
                logf.write(json.dumps(record) + "\n")
                logf.flush()
                log.info("it %d  samples %.2fM  %d steps/s  reward/step %.2f  ep_len %s  zero %.2f  "
                         "cmd %.2f  dist small %.2f large %.2f  term/step %.1e  std %.3f  lr %.1e",
                         self.iteration, self.samples / 1e6, record["steps_per_s"], sum(terms.values()),
                         record["episode_length"] and round(record["episode_length"]), zero_reward,
                         self.command_scale, record["disturbance_category_scales"].get(LONG_SMALL.name, 0.0),
                         record["disturbance_category_scales"].get(SHORT_LARGE.name, 0.0),
                         terminations,
                         record["action_std"] or 0.0, record["learning_rate"])
                if self.iteration % cfg.save_every == 0:
                    self.save()
                if time.time() - start_wall > budget:
                    log.info("wall-clock budget reached")
                    break
        except KeyboardInterrupt:
            log.info("interrupted")
        finally:
            self.save()
            logf.close()
            log.info("saved %s at iteration %d (%.1fM samples, %.1f h)", self.checkpoint_path,
                     self.iteration, self.samples / 1e6, self.wall_seconds / 3600)


def parse_args(argv=None) -> tuple[TrainConfig, dict]:
    d = TrainConfig()
    p = argparse.ArgumentParser(prog="python -m sim.train", description=__doc__.splitlines()[0])
    p.add_argument("task", help="standing, walking, or an episodic motion id")
    p.add_argument("--num-envs", type=int, default=d.num_envs)
    p.add_argument("--steps-per-env", type=int, default=d.steps_per_env)
    p.add_argument("--hidden", type=int, nargs="+", default=list(d.hidden), help="hidden layer widths")
    p.add_argument("--learning-rate", type=float, default=d.learning_rate)
    p.add_argument("--iterations", type=int, default=d.iterations, help="stop at this total iteration count")
    p.add_argument("--budget-minutes", type=float, default=d.budget_minutes, help="wall-clock budget (0: none)")
    p.add_argument("--save-every", type=int, default=d.save_every)
    p.add_argument("--seed", type=int, default=d.seed)
    p.add_argument("--threads", type=int, default=d.num_threads, dest="num_threads")
    p.add_argument("--checkpoint-dir", default="", help="default runs/<task>")
    p.add_argument("--fresh", action="store_true", help="do not resume from an existing checkpoint")
    p.add_argument("--init-std", type=float, default=d.init_std, help="initial action noise of a fresh actor")
    p.add_argument("--init-actor", default="", help="fresh runs: start the actor from a sim.warmstart file")
    p.add_argument("--critic-min-learning-rate", type=float, default=d.critic_min_learning_rate,
                   help="the critic's learning-rate floor under the adaptive schedule (0: shared rate)")
    p.add_argument("--symmetry", action=argparse.BooleanOptionalAction, default=None,
                   help="left-right mirror loss for standing and walking (fresh runs: on; "
                        "resumed runs: the run's own)")
    p.add_argument("--mirror-loss-coeff", type=float, default=d.mirror_loss_coeff,
                   help="weight of the mirror loss")
    p.add_argument("--critic-warmup", type=int, default=d.critic_warmup_iterations,
                   dest="critic_warmup_iterations", help="iterations at the start that train the critic only")
    p.add_argument("--reset-critic", action="store_true",
                   help="resume the actor only: fresh critic and optimiser (after a reward change)")
    p.add_argument("--action-std", type=float, default=None,
                   help="resumed runs: set the actor's action noise to this standard deviation once")
    p.add_argument("--extra-survival", type=float, default=None,
                   help=f"survival reward added to the paper's 20 (fresh runs: {d.extra_survival}; "
                        f"0: the paper's; resumed runs: the run's own)")
    p.add_argument("--curriculum-iterations", type=int, default=None,
                   help=f"iterations over which the disturbances ramp in (fresh runs: "
                        f"{d.curriculum_iterations}, the paper's; resumed runs: the run's own)")
    p.add_argument("--small-disturbance-gain", type=float, default=None,
                   help=f"the small disturbances' wrenches times this once ramped in (fresh runs: "
                        f"{d.small_disturbance_gain}, the paper's; resumed runs: the run's own)")
    p.add_argument("--default-command-probability", type=float, default=None,
                   help="standing and walking: the probability that a drawn command keeps an entry at "
                        f"its default (fresh runs: the task's own, {StandTask.default_command_probability} "
                        f"standing and {WalkTask.default_command_probability} walking; resumed runs: "
                        "the run's own)")
    p.add_argument("--edge-command-probability", type=float, default=None,
                   help="standing and walking: the probability that a drawn entry not kept at its default "
                        f"comes from the outer {EDGE_FRACTION * 100:.0f} %% of its range at either end (fresh runs: "
                        f"{d.edge_command_probability}, uniform; resumed runs: the run's own)")
    p.add_argument("--walk-start-probability", type=float, default=None,
                   help="standing: the probability that an episode starts from the walking reference at a "
                        f"double-support window, as after a walk (fresh runs: {d.walk_start_probability}; "
                        "resumed runs: the run's own)")
    p.add_argument("--walk-start-bank", default=None, metavar="FILE",
                   help="standing: start those walk starts from this handover bank (python -m "
                        "sim.handover_bank), states the walking policy reached, instead of the walking "
                        "reference's; '' for the reference's (fresh runs: the reference's; resumed runs: "
                        "the run's own)")
    p.add_argument("--stand-start-probability", type=float, default=None,
                   help="walking and the episodic motions: the probability that an episode starts from "
                        "the standing reference at rest, at the phase the walk or motion starts at in use "
                        "(a walk's start phase, a motion's 0), instead of along the way (fresh runs: "
                        f"{d.stand_start_probability}; resumed runs: the run's own)")
    p.add_argument("--stand-start-bank", default=None, metavar="FILE",
                   help="walking and the episodic motions: start those stand starts from this handover "
                        "bank recorded with the "
                        "standing policy (python -m sim.handover_bank), states it reached with its action "
                        "history, instead of the standing reference at rest; '' for the reference's "
                        "(fresh runs: the reference's; resumed runs: the run's own)")
    p.add_argument("--episodic-start-probability", type=float, default=None,
                   help="standing: the probability that an episode starts where an episodic motion ended, "
                        "from a state in --episodic-start-bank (fresh runs: "
                        f"{d.episodic_start_probability}; resumed runs: the run's own)")
    p.add_argument("--episodic-start-bank", default=None, metavar="FILE",
                   help="standing: the handover bank those starts come from, recorded with the episodic "
                        "policies (python -m sim.handover_bank); '' for none (resumed runs: the run's own)")
    p.add_argument("--max-heading-error", type=float, default=None, metavar="RAD",
                   help="episodic motions: end an episode when the torso's heading is this far from the "
                        f"motion's (fresh runs: {d.max_heading_error}, never; resumed runs: the run's own)")
    a = p.parse_args(argv)
    if a.action_std is not None and not a.action_std > 0.0:
        p.error(f"--action-std must be positive, got {a.action_std}")
    # A resumed run keeps its own curriculum, symmetry, survival bonus, small-push gain,
    # command-draw and start probabilities and banks (INHERITED) unless the flag is given again.
    flags = {"fresh": a.fresh, "reset_critic": a.reset_critic, "action_std": a.action_std,
             "inherit": tuple(k for k in INHERITED if getattr(a, k) is None)}
    for key in flags["inherit"]:
        setattr(a, key, getattr(d, key))
    if a.curriculum_iterations < 1:
        p.error(f"--curriculum-iterations must be at least 1, got {a.curriculum_iterations}")
    if not 0.0 <= a.small_disturbance_gain <= 3.0:
        p.error(f"--small-disturbance-gain must be between 0 and 3, got {a.small_disturbance_gain}")
    if a.default_command_probability is not None and not 0.0 <= a.default_command_probability <= 1.0:
        p.error(f"--default-command-probability must be between 0 and 1, got {a.default_command_probability}")
    if not 0.0 <= a.edge_command_probability <= 1.0:
        p.error(f"--edge-command-probability must be between 0 and 1, got {a.edge_command_probability}")
    for mode in OTHER_STARTS:
        value = getattr(a, f"{mode}_start_probability")
        if not 0.0 <= value <= 1.0:
            p.error(f"--{mode}-start-probability must be between 0 and 1, got {value}")
    if not 0.0 <= a.max_heading_error <= np.pi:
        p.error(f"--max-heading-error must be between 0 (never) and pi, got {a.max_heading_error}")
    del a.fresh, a.reset_critic, a.action_std
    cfg = TrainConfig(**{**vars(a), "hidden": tuple(a.hidden)})
    return cfg, flags


def main(argv=None) -> None:
    logging.basicConfig(level=logging.INFO, format="%(asctime)s %(message)s", datefmt="%H:%M:%S")
    cfg, flags = parse_args(argv)
    resumes = not flags["fresh"] and cfg.checkpoint_path().is_file()
    if flags["action_std"] is not None and not resumes:  # refused before the environment is built
        raise SystemExit(f"--action-std sets a resumed run's noise, and {cfg.checkpoint_path()} is not "
                         "resumed; a fresh run takes --init-std")
    trainer = Trainer(cfg)
    if resumes and trainer.load(reset_critic=flags["reset_critic"], inherit=flags["inherit"]):
        log.info("resumed %s at iteration %d (%.1fM samples)", trainer.checkpoint_path, trainer.iteration,
                 trainer.samples / 1e6)
        if flags["action_std"] is not None:
            trainer.set_action_std(flags["action_std"])
            log.info("action noise set to a standard deviation of %g", flags["action_std"])
    elif cfg.init_actor:
        trainer.init_actor(cfg.init_actor)
        log.info("actor warm-started from %s", cfg.init_actor)
    trainer.train()


if __name__ == "__main__":
    main()
