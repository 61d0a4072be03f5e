"""Make a trained standing or walking actor left-right symmetric, in its checkpoint.

    python -m sim.symmetrize policies/checkpoints/standing/checkpoint.pt
    python -m sim.train standing --checkpoint-dir policies/checkpoints/standing   # mirror loss on

A run trained without symmetry drifts away from its mirror image (standing,
iteration 1250: pi(M s) and M pi(s) differ by 0.14 rad RMS at an action std of
0.04). The mirror loss of sim.train pulls it back, slowly, at the pace the
adaptive learning rate allows; this does it at once. The symmetrised policy

    pi_sym(s) = (pi(s) + M pi(M s)) / 2

is symmetric by construction. This distils it into the actor network: DAgger
rounds in the training environment (the teacher drives first, then the
student; every visited state and its mirror image are labelled by pi_sym) and a
least-squares refit from the current weights. The checkpoint keeps its critic,
optimiser, iteration count and action std; its config switches ``symmetry`` on,
so the resumed run trains with the mirror loss.
"""

from __future__ import annotations

import argparse
import logging
import time
from pathlib import Path

import numpy as np

from puppet.robot import POLICY_DT

log = logging.getLogger("sim.symmetrize")


def mirror_error(policy, maps, obs) -> float:
    """RMS of pi(M s) - M pi(s) over observations ``obs`` (a torch tensor)."""
    import torch

    with torch.no_grad():
        d = policy(maps.actor(obs)) - maps.action(policy(obs))
    return float(d.pow(2).mean().sqrt())


def symmetrize(checkpoint: Path, out: Path, *, num_envs: int = 256, rounds: int = 3, steps: int = 100,
               epochs: int = 20, seed: int = 0, num_threads: int = 2) -> dict:
    """Distil the symmetrised actor of ``checkpoint`` into it; write the result to ``out``."""
    import torch

    from sim.envs.env import EnvConfig, PuppetEnv
    from sim.envs.tasks import make_task
    from sim.export import actor_from_checkpoint, checkpoint_actor, checkpoint_config
    from sim.symmetry import SYMMETRIC_KINDS, MirrorMaps
    from sim.warmstart import fit

    torch.manual_seed(seed)
    torch.set_num_threads(max(1, num_threads))
    state = torch.load(checkpoint, weights_only=False)
    cfg = checkpoint_config(state)
    env = PuppetEnv(make_task(cfg.task), EnvConfig(num_envs=num_envs, seed=seed, num_threads=num_threads))
    if env.layout.kind not in SYMMETRIC_KINDS:
        env.close()
        raise SystemExit(f"{checkpoint}: {cfg.task} is an episodic motion; those are not left-right symmetric")
    maps = MirrorMaps.for_env(env)
    teacher = actor_from_checkpoint(state)
    for p in teacher.parameters():
        p.requires_grad_(False)

    def label(obs):
        with torch.no_grad():
            return 0.5 * (teacher(obs) + maps.action(teacher(maps.actor(obs))))

    actor = checkpoint_actor(state)
    student = actor.mlp
    env.command_scale = state.get("command_scale", 1.0)
    if env.disturbances:
        env.disturbances.scale = min(1.0, state["iteration"] / max(1, cfg.curriculum_iterations))
    rng = np.random.default_rng(seed)
    xs, ys, report = [], [], {"rounds": []}
    try:
        for r in range(rounds):
            t0 = time.time()
            env.reset(np.arange(num_envs))
            obs, _ = env.observations()
            ends = 0
            for _ in range(steps):
                o = torch.from_numpy(obs)
                target = label(o)
                xs += [o, maps.actor(o)]
                ys += [target, maps.action(target)]
                with torch.no_grad():
                    act = (target if r == 0 else student(o)).numpy()
                (obs, _), _, terminated, _, _ = env.step(act + rng.normal(0.0, 0.02, act.shape))
                ends += int(terminated.sum())
            x, y = torch.cat(xs).numpy(), torch.cat(ys).numpy()
            mse = fit(student, x, y, epochs=max(1, round(epochs / (r + 1))))
            probe = torch.from_numpy(x[-num_envs * 10:])
            entry = {"round": r, "driver": "pi_sym" if r == 0 else "student", "samples": int(x.shape[0]),
                     "terminations_per_s": ends / (num_envs * steps * POLICY_DT), "fit_mse": mse,
                     "mirror_rms_before": mirror_error(teacher, maps, probe),
                     "mirror_rms_after": mirror_error(student, maps, probe)}
            report["rounds"].append(entry)
            log.info("round %d: %s drove, %.3f terminations/s; fit on %d samples, mse %.5f; mirror error "
                     "%.3f -> %.3f rad RMS (%.0f s)", r, entry["driver"], entry["terminations_per_s"],
                     entry["samples"], mse, entry["mirror_rms_before"], entry["mirror_rms_after"],
                     time.time() - t0)
    finally:
        env.close()
    state["actor_state_dict"] = actor.state_dict()
    state["config"] = {**state["config"], "symmetry": True}
    state["symmetrized"] = report
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_suffix(".tmp")
    torch.save(state, tmp)
    tmp.replace(out)  # never a half-written checkpoint
    log.info("wrote %s (iteration %d, symmetry on for the resumed run)", out, state["iteration"])
    return report


def main(argv=None) -> int:
    logging.basicConfig(level=logging.INFO, format="%(asctime)s %(message)s", datefmt="%H:%M:%S")
    p = argparse.ArgumentParser(prog="python -m sim.symmetrize", description=__doc__.splitlines()[0])
    p.add_argument("checkpoint", type=Path, help="a sim.train checkpoint of standing or walking")
    p.add_argument("--out", type=Path, help="where to write the result (default: in place)")
    p.add_argument("--num-envs", type=int, default=256)
    p.add_argument("--rounds", type=int, default=3, help="DAgger rounds")
    p.add_argument("--steps", type=int, default=100, help="policy steps per round")
    p.add_argument("--epochs", type=int, default=20, help="fit epochs of the first round")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--threads", type=int, default=2)
    a = p.parse_args(argv)
    if not a.checkpoint.is_file():
        raise SystemExit(f"{a.checkpoint}: no such checkpoint")
    symmetrize(a.checkpoint, a.out or a.checkpoint, num_envs=a.num_envs, rounds=a.rounds, steps=a.steps,
               epochs=a.epochs, seed=a.seed, num_threads=a.threads)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
