"""How hard a held push a standing or walking checkpoint withstands, against how hard the criterion pushes.

Two numbers that a 200-trial evaluation (sim.evaluate, about 20 minutes of both
cores for standing) only shows together, each in a minute or two:

- ``held_push_survival``: robots of the training environment (its randomisation,
  zero commands, no random disturbances) get one steady horizontal force on the
  torso, forward, backward, left or right of their heading, from ``onset`` on;
  the share of robots per force and direction that are still up ``seconds``
  later. "Up" is the training environment's own test: no torso or head ground
  contact, torso tilt within 0.8 rad of the reference, torso height within 12 cm.
- ``criterion_push_share``: how many 60 s trials of the criterion's small
  disturbances (the paper's table at scale 1) sum, at some moment, to a push at
  least that hard, held for ``hold`` seconds. The pushes on every body count by
  their moment about the ground, as a force on the torso of the same moment
  (force times height plus torque, over the torso's height).

    python -m sim.push_limit policies/checkpoints/standing/checkpoint.pt
    python -m sim.push_limit policies/checkpoints/standing/checkpoint.pt --command head_pitch=-0.6
"""

from __future__ import annotations

import argparse
import logging
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from puppet.robot import POLICY_DT

log = logging.getLogger("sim.push_limit")
DIRECTIONS = {"forward": (1.0, 0.0), "backward": (-1.0, 0.0), "left": (0.0, 1.0), "right": (0.0, -1.0)}
FORCES = (10.0, 12.0, 14.0, 16.0, 18.0, 20.0, 24.0, 28.0)  # N
TASKS = ("standing", "walking")


@dataclass(frozen=True)
class PushTable:
    """``share[direction]``: one value per force in ``forces``. ``com_ahead_mm``: the held-push
    probe's robots' centre of mass ahead of the middle of their soles just before the push
    (heading frame, mean over robots; a standing reference puts it at 0), else None."""

    forces: tuple[float, ...]
    share: dict[str, list[float]]
    com_ahead_mm: float | None = None

    def lines(self, label: str) -> list[str]:
        head = f"{label:<12}" + "".join(f"{f:>7.0f}" for f in self.forces)
        return [head] + [f"{d:<12}" + "".join(f"{v:>7.2f}" for v in values) for d, values in self.share.items()]


def held_push_survival(checkpoint: Path | str, forces=FORCES, repeats: int = 8, seconds: float = 8.0,
                       onset: float = 1.0, threads: int = 1, seed: int = 3,
                       command: dict[str, float] | None = None) -> PushTable:
    """The share of robots still up ``seconds`` into a steady torso push, per direction and force.

    ``command``: fields of the task's command to hold instead of their defaults (the others stay
    at theirs); the robots sweep to it at the trained rate, and the push comes ``onset`` seconds
    after the sweep's end."""
    import torch

    from puppet.control.commands import COMMAND_SWEEP_SECONDS
    from sim.envs.env import EnvConfig, PuppetEnv
    from sim.envs.tasks import make_task
    from sim.export import checkpoint_actor, load_checkpoint

    state = load_checkpoint(checkpoint)
    task = state["config"].get("task")
    if task not in TASKS:
        raise SystemExit(f"{checkpoint}: field 'config.task' is {task!r}; the probe holds zero commands, "
                         f"which only {' and '.join(TASKS)} have")
    probe_task = make_task(task)
    ctype = probe_task.command_type
    fields = _command_fields(ctype, command or {}, checkpoint)
    torch.set_num_threads(max(1, threads))
    actor = checkpoint_actor(state).as_onnx().eval()
    forces = tuple(float(f) for f in forces)
    # One robot per (direction, force, repeat), in that order.
    unit = np.repeat(np.array(list(DIRECTIONS.values())), len(forces) * repeats, axis=0)
    magnitude = np.tile(np.repeat(forces, repeats), len(DIRECTIONS))
    n = magnitude.size
    env = PuppetEnv(probe_task, EnvConfig(num_envs=n, seed=seed, num_threads=threads, disturbances=False))
    env.command_scale = 0.0  # every command at its default
    env.reset(np.arange(n))
    if fields:
        env.command_timer[:] = np.inf  # hold the posture: no new command is drawn
        for i, value in fields.items():
            env.command_target[:, i] = value
        onset += COMMAND_SWEEP_SECONDS
    steps, onset_steps = int(round((onset + seconds) / POLICY_DT)), int(round(onset / POLICY_DT))
    env.max_episode_length = steps + 1  # no timeout inside the probe
    torso = env.model.body("torso").id
    up = np.ones(n, dtype=bool)
    obs, _ = env.observations()
    log.info("%s, %s: %d robots, a steady torso push from %.1f s for %.1f s%s", checkpoint, task, n, onset, seconds,
             "".join(f", {ctype.names()[i]} {v:g}" for i, v in fields.items()))
    com_ahead = None
    for k in range(steps):
        if k == onset_steps:
            com_ahead = _com_ahead_of_soles(env)
        if k >= onset_steps:
            # The heading is the path frame's: the reference's forward, which each reset draws at random.
            c, s = np.cos(env.path_frame[:, 2]), np.sin(env.path_frame[:, 2])
            fx, fy = unit[:, 0] * c - unit[:, 1] * s, unit[:, 0] * s + unit[:, 1] * c
            env.physics.xfrc[:, torso, 0] = magnitude * fx
            env.physics.xfrc[:, torso, 1] = magnitude * fy
        with torch.no_grad():
            action = actor(torch.from_numpy(obs).float()).numpy()
        (obs, _), _, terminated, _, _ = env.step(action)
        up &= ~terminated  # a robot that ended is reset by the environment; it stays counted as down
    share = {d: [float(up[(unit == u).all(1) & (magnitude == f)].mean()) for f in forces]
             for d, u in DIRECTIONS.items()}
    return PushTable(forces, share, 1000.0 * float(np.mean(com_ahead)))


def _command_fields(ctype, command: dict[str, float], source) -> dict[int, float]:
    """{field index: value} for ``command``; refuses an unknown field or a value outside its range."""
    out = {}
    for name, value in command.items():
        if name not in ctype.RANGES:
            raise SystemExit(f"{source}: no command field {name!r} in {ctype.__name__} "
                             f"(fields: {', '.join(ctype.names())})")
        r = ctype.RANGES[name]
        if not r.lower <= value <= r.upper:
            raise SystemExit(f"{source}: command {name}={value:g} is outside its range [{r.lower:g}, {r.upper:g}]")
        out[ctype.names().index(name)] = float(value)
    return out


def _parse_command(text: str) -> tuple[str, float]:
    name, sep, value = text.partition("=")
    try:
        if not sep:
            raise ValueError
        return name.strip(), float(value)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected NAME=VALUE (for example head_pitch=-0.6), got {text!r}") from None


def _com_ahead_of_soles(env) -> np.ndarray:
    """(N,) m: each robot's centre of mass ahead of the middle of its four sole capsules, along its heading."""
    import mujoco

    model, data = env.model, mujoco.MjData(env.model)
    out = np.zeros(env.num_envs)
    for i in range(env.num_envs):
        data.qpos[:] = env.physics.qpos[i]
        mujoco.mj_kinematics(model, data)
        mujoco.mj_comPos(model, data)
        heading = np.array([np.cos(env.path_frame[i, 2]), np.sin(env.path_frame[i, 2])])
        out[i] = (data.subtree_com[0, :2] - data.geom_xpos[env.sole_geoms, :2].mean(0)) @ heading
    return out


def criterion_push_share(forces=FORCES, trials: int = 2000, seconds: float = 60.0, hold: float = 0.5,
                         seed: int = 1) -> PushTable:
    """The share of ``seconds``-long trials of the criterion's small disturbances in which the
    pushes sum to a torso-equivalent push of at least each force, held ``hold`` seconds, per direction."""
    import mujoco

    from puppet.control.disturbance import SMALL, DisturbanceProcess
    from puppet.model import load_model

    model = load_model()
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, 0)  # the nominal standing pose
    mujoco.mj_forward(model, data)
    process = DisturbanceProcess(trials, SMALL, np.random.default_rng(seed), scale=1.0)
    height = np.array([data.xipos[model.body(b).id][2] for b in process.bodies])
    torso_height = data.xipos[model.body("torso").id][2]
    window = max(1, int(round(hold / POLICY_DT)))
    # The running minimum over the last `window` ticks of the equivalent push along each
    # direction: the push held that long. Its maximum over the trial is the trial's hardest.
    recent = np.full((window, trials, len(DIRECTIONS)), -np.inf)
    hardest = np.full((trials, len(DIRECTIONS)), -np.inf)
    unit = np.array(list(DIRECTIONS.values()))
    for k in range(int(round(seconds / POLICY_DT))):
        process.step(POLICY_DT)
        w = process.wrenches()  # (trials, bodies, 6), world frame = heading frame here
        # Moments about the ground that tip forward (about +y) and left (about -x).
        tip_forward = (w[:, :, 0] * height).sum(1) + w[:, :, 4].sum(1)
        tip_left = (w[:, :, 1] * height).sum(1) - w[:, :, 3].sum(1)
        equivalent = np.stack([tip_forward, tip_left], 1) @ unit.T / torso_height  # (trials, directions)
        recent[k % window] = equivalent
        hardest = np.maximum(hardest, recent.min(axis=0))
    forces = tuple(float(f) for f in forces)
    share = {d: [float((hardest[:, i] >= f).mean()) for f in forces] for i, d in enumerate(DIRECTIONS)}
    return PushTable(forces, share)


def main(argv=None) -> None:
    logging.basicConfig(level=logging.INFO, format="%(asctime)s %(message)s", datefmt="%H:%M:%S")
    p = argparse.ArgumentParser(prog="python -m sim.push_limit", description=__doc__.splitlines()[0])
    p.add_argument("checkpoint", type=Path, help="a sim.train checkpoint of standing or walking")
    p.add_argument("--forces", type=float, nargs="+", default=list(FORCES), help="push forces to try [N]")
    p.add_argument("--repeats", type=int, default=8, help="robots per force and direction")
    p.add_argument("--seconds", type=float, default=8.0, help="how long each push is held")
    p.add_argument("--threads", type=int, default=1)
    p.add_argument("--command", type=_parse_command, action="append", default=[], metavar="NAME=VALUE",
                   help="hold this command field instead of its default (repeatable), e.g. head_pitch=-0.6")
    a = p.parse_args(argv)
    if a.repeats < 1 or a.seconds <= 0 or min(a.forces) < 0:
        p.error("--repeats must be at least 1, --seconds positive and every force at least 0")
    command = dict(a.command)
    held = held_push_survival(a.checkpoint, a.forces, a.repeats, a.seconds, threads=a.threads, command=command)
    share = criterion_push_share(a.forces)
    posture = ", ".join(f"{k} {v:g}" for k, v in command.items()) or "zero commands"
    print(f"Still up after a steady torso push of {a.seconds:g} s ({a.repeats} robots each, {posture}):")
    print("\n".join(held.lines("force [N]")))
    where = "ahead of" if held.com_ahead_mm >= 0 else "behind"
    print(f"Before the push their centre of mass stood {abs(held.com_ahead_mm):.1f} mm {where} the middle of the "
          "soles, on average (the standing reference puts it on the middle).")
    print("60 s trials of the criterion's small pushes whose torso-equivalent push reaches the force, held 0.5 s:")
    print("\n".join(share.lines("force [N]")))


if __name__ == "__main__":
    main()
