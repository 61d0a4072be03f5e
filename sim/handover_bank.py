"""States one policy hands the other over in, recorded once, for the other's training starts.

Between standing and walking the switcher (puppet.onboard.switcher) hands over from whatever
state the outgoing *policy* has reached, not from its reference:

- walk -> stand: when the walking phase enters a double-support window, with the walking
  policy's real foot placement, momentum and lean. The walking reference's double-support
  states (StandTask's other walk start) have the reference's momentum but its ideal feet.
  The recorder walks the walking policy file and keeps the state at each window's first tick
  after ``min_seconds`` of walking, in the coordinates of the feet frame there.
- stand -> walk: at once, with the standing policy's sway, action history and filter state
  and on standing's path frame. The standing reference at rest (WalkTask's other stand start)
  has none of them. The recorder stands the standing policy file and keeps states at random
  ticks (on average one per STAND_PICK_SECONDS per robot) after ``min_seconds`` of standing,
  in the coordinates of the standing path frame.
- episodic -> stand: when a motion reaches its end (phase 1), with the episodic policy's
  end pose, momentum and control, on the feet (the switcher restarts standing's path frame
  there when a motion ends). The recorder runs each episodic policy file from standing
  starts (a standing bank given with ``--stand-start-bank``, or else the standing reference
  at rest) and keeps the state at the first tick at phase 1 of every motion that got there,
  in the coordinates of the feet frame there; the bank holds equal shares of the motions.
  Its meta says ``"frame": "feet"``; a motion-end bank without it was recorded on the
  motion's frame, which standing carried on until session 49, and is refused.

All three run in the training environment of the recorded policy (its randomisation,
commands over their full ranges), without random pushes or, with ``--small-pushes``, under
the criterion's small ones (the paper's table at scale 1, no large push): the states the
runtime hands over in while the small pushes act. An episode of the other task then starts
from one of the states, placed on its own path frame.

    python -m sim.handover_bank policies/preliminary/walking.onnx --small-pushes --out policies/checkpoints/standing/handover_bank.npz
    python -m sim.handover_bank policies/preliminary/standing.onnx --out policies/checkpoints/walking/standing_bank.npz
    python -m sim.handover_bank policies/preliminary/{excited,happy_dance,jump,tantrum,wave,bow,stomp,spin}.onnx --small-pushes \
        --stand-start-bank policies/checkpoints/walking/standing_bank.npz --out policies/checkpoints/standing/motion_end_bank.npz

The file (numpy .npz) holds the RefState fields, the outgoing policy's two last actions (the
incoming policy's first observation holds them) and the low-level filter's state (the
runtime's control runs on through a switch, so the setpoints go on from the outgoing
policy's), the outgoing policy's command at each handover, and a JSON ``meta`` entry: format,
robot hash, the mode handed over from (``from_mode``: walk, stand or episodic; walk where
absent, as in the first banks), the policy file and its provenance (episodic: the files and
``motions``, their ids), seed, time before a handover (walking and standing; episodic: the
standing bank the motions started from) and whether the small pushes were on
(``small_pushes``; false where absent).
"""

from __future__ import annotations

import argparse
import json
import logging
import zipfile
from dataclasses import dataclass, fields
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from puppet.control.commands import MODE_COMMANDS
from puppet.control.rotations import quat_from_yaw, quat_mul, rotate
from puppet.robot import POLICY_DT, ROBOT
from sim.reference.state import RefState

if TYPE_CHECKING:
    from sim.envs.env import PuppetEnv

log = logging.getLogger("sim.handover_bank")
FORMAT_VERSION = 1
STAND_PICK_SECONDS = 2.0  # mean time between two recorded standing states of one robot


class HandoverBankError(ValueError):
    """A bank file that cannot be used: file, field and reason."""

    def __init__(self, path, field_name: str, reason: str):
        super().__init__(f"{path}: {field_name}: {reason}")


# The modes a bank hands over from: the outgoing policy of every switch to another.
FROM_MODES = (*MODE_COMMANDS, "episodic")


def _command_width(from_mode: str) -> int:
    """Entries of the outgoing policy's command (an episodic motion has none)."""
    return len(MODE_COMMANDS[from_mode].names()) if from_mode in MODE_COMMANDS else 0


def _field_widths() -> dict[str, int]:
    J = ROBOT.num_joints
    return {"torso_pos": 3, "torso_quat": 4, "torso_linvel": 3, "torso_angvel": 3, "q": J, "qdot": J,
            "contact": 2}


def _feet_frame(env: PuppetEnv, ids: np.ndarray) -> np.ndarray:
    """The feet frame of the state ``env`` holds now, for robots ``ids``. A step's sensors are
    those of the state before its last physics step, so a foot still turning at a window's
    start would put the bank's frame a few mrad off the feet of the state it stores; the
    sensors are recomputed for the stored state and put back, so the recording runs on as
    it would."""
    stepped = env.physics.sensordata[ids].copy()
    env.physics.forward_sensors(ids)
    frame = env.feet_frame()[ids]
    env.physics.sensordata[ids] = stepped
    return frame


def to_frame(state: RefState, frame: np.ndarray) -> RefState:
    """``state`` (world coordinates) expressed in ``frame`` (N, 3) = (x, y, yaw)."""
    undo = quat_from_yaw(-frame[:, 2])
    pos = state.torso_pos.copy()
    pos[:, :2] -= frame[:, :2]
    return RefState(rotate(undo, pos), quat_mul(undo, state.torso_quat), rotate(undo, state.torso_linvel),
                    rotate(undo, state.torso_angvel), state.q, state.qdot, state.contact)


def from_frame(local: RefState, frame: np.ndarray) -> RefState:
    """The inverse of ``to_frame``: ``local`` placed on ``frame`` (N, 3)."""
    turn = quat_from_yaw(frame[:, 2])
    pos = rotate(turn, local.torso_pos)
    pos[:, :2] += frame[:, :2]
    return RefState(pos, quat_mul(turn, local.torso_quat), rotate(turn, local.torso_linvel),
                    rotate(turn, local.torso_angvel), local.q, local.qdot, local.contact)


@dataclass
class ControlHistory:
    """Where another policy's control left off, per row: its last and second-last action
    (N, 2, J) and the low-level filter's state (z1, z2) (N, 2, J) at the end of its last tick.
    A row of NaN: none (the start pose counts as held)."""

    actions: np.ndarray
    filter_state: np.ndarray

    @classmethod
    def unset(cls, n: int) -> "ControlHistory":
        J = ROBOT.num_joints
        return cls(np.full((n, 2, J), np.nan), np.full((n, 2, J), np.nan))

    def given(self) -> np.ndarray:
        """(N,) bool, the rows that hold a history."""
        return np.isfinite(self.actions[:, 0, 0])

    def take(self, idx) -> "ControlHistory":
        return ControlHistory(self.actions[idx], self.filter_state[idx])

    def put(self, mask: np.ndarray, other: "ControlHistory") -> None:
        """Rows at boolean ``mask`` replaced, in order, by ``other``'s (in place)."""
        self.actions[mask] = other.actions
        self.filter_state[mask] = other.filter_state


@dataclass
class HandoverBank:
    """N handover states in the coordinates of the frame the incoming policy takes over on
    (walk -> stand: the feet frame at the handover; stand -> walk: standing's path frame;
    episodic -> stand: the feet frame at the motion's end)."""

    states: RefState
    history: ControlHistory  # the outgoing policy's last actions and the low-level filter's state
    command: np.ndarray  # (N, C) the outgoing policy's command at each handover
    meta: dict

    def __len__(self) -> int:
        return len(self.states)

    @property
    def policy(self) -> str:
        """The policy file the states were recorded with."""
        return self.meta.get("policy", self.meta.get("walking_policy", "?"))

    @property
    def from_mode(self) -> str:
        """The mode handed over from: walk, stand or episodic."""
        return self.meta.get("from_mode", "walk")

    def sample(self, rng: np.random.Generator, frame: np.ndarray) -> tuple[RefState, np.ndarray, ControlHistory]:
        """One state per row of ``frame`` (N, 3), drawn uniformly, placed on that frame, the
        outgoing policy's command there and its control history."""
        idx = rng.integers(0, len(self), len(frame))
        return from_frame(self.states.take(idx), frame), self.command[idx], self.history.take(idx)

    def save(self, path: Path | str) -> None:
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        # float32: the file is committed beside the checkpoint, and the states start episodes
        # that add joint noise of 0.03 rad anyway.
        arrays = {f.name: getattr(self.states, f.name).astype(bool if f.name == "contact" else np.float32)
                  for f in fields(RefState)}
        tmp = path.with_name(path.name + ".tmp.npz")
        h = self.history
        arrays |= {name: a.astype(np.float32) for name, a in (
            ("action_prev1", h.actions[:, 0]), ("action_prev2", h.actions[:, 1]),
            ("filter_z1", h.filter_state[:, 0]), ("filter_z2", h.filter_state[:, 1]))}
        np.savez_compressed(tmp, **arrays, command=self.command.astype(np.float32),
                            meta=np.array(json.dumps(self.meta)))
        tmp.replace(path)  # a reader never sees half a file

    @classmethod
    def load(cls, path: Path | str) -> "HandoverBank":
        """Read and check a bank file; raises HandoverBankError (file, field, reason)."""
        path = Path(path)
        if not path.is_file():
            raise HandoverBankError(path, "file", "not found")
        try:
            data = np.load(path, allow_pickle=False)
            if not isinstance(data, np.lib.npyio.NpzFile):  # a bare .npy array
                raise ValueError("one array, not an archive of fields")
            with data:
                arrays = {k: data[k] for k in data.files}
        except (OSError, ValueError, zipfile.BadZipFile) as e:
            raise HandoverBankError(path, "file", f"not a handover bank (.npz): {e}") from None
        try:
            meta = json.loads(str(arrays.pop("meta")))
        except KeyError:
            raise HandoverBankError(path, "meta", "missing") from None
        except json.JSONDecodeError as e:
            raise HandoverBankError(path, "meta", f"not JSON: {e}") from None
        if not isinstance(meta, dict):
            raise HandoverBankError(path, "meta", "must be a JSON object")
        if meta.get("format_version") != FORMAT_VERSION:
            raise HandoverBankError(path, "meta.format_version",
                                    f"{meta.get('format_version')!r}, this code reads {FORMAT_VERSION}")
        if meta.get("robot_hash") != ROBOT.hash():
            raise HandoverBankError(path, "meta.robot_hash", f"{meta.get('robot_hash')!r}, this robot is "
                                    f"{ROBOT.hash()!r} (record the bank again for this robot)")
        from_mode = meta.get("from_mode", "walk")
        if from_mode not in FROM_MODES:
            raise HandoverBankError(path, "meta.from_mode", f"{from_mode!r}; valid: {', '.join(FROM_MODES)}")
        if from_mode == "episodic" and meta.get("frame") != "feet":
            raise HandoverBankError(path, "meta.frame", f"{meta.get('frame')!r}: motion ends on the motion's "
                                    "frame, where standing no longer starts (record the bank again)")
        J = ROBOT.num_joints
        widths = {**_field_widths(), "action_prev1": J, "action_prev2": J, "filter_z1": J, "filter_z2": J,
                  "command": _command_width(from_mode)}
        n = None
        for name, width in widths.items():
            if name not in arrays:
                raise HandoverBankError(path, name, "missing")
            a = arrays[name]
            if a.ndim != 2 or a.shape[1] != width or a.shape[0] == 0:
                raise HandoverBankError(path, name, f"shape {a.shape}, expected (N, {width}) with N > 0")
            n = a.shape[0] if n is None else n
            if a.shape[0] != n:
                raise HandoverBankError(path, name, f"{a.shape[0]} rows, the other fields {n}")
            kinds = "b" if name == "contact" else "fi"
            if a.dtype.kind not in kinds:
                raise HandoverBankError(path, name, f"dtype {a.dtype}, expected "
                                        f"{'bool' if name == 'contact' else 'numbers'}")
            if name != "contact" and not np.isfinite(a).all():
                raise HandoverBankError(path, name, "non-finite values")
        norm = np.linalg.norm(arrays["torso_quat"], axis=1)
        if np.abs(norm - 1.0).max() > 1e-3:
            raise HandoverBankError(path, "torso_quat", f"not unit quaternions (norms {norm.min():.3g} to "
                                    f"{norm.max():.3g})")
        states = RefState(**{k: arrays[k].astype(bool if k == "contact" else float) for k in _field_widths()})
        history = ControlHistory(*(np.stack([arrays[a], arrays[b]], axis=1).astype(float) for a, b in
                                   (("action_prev1", "action_prev2"), ("filter_z1", "filter_z2"))))
        return cls(states, history, arrays["command"].astype(float), meta)


def recording_env(from_mode: str, *, seed: int = 0, num_envs: int = 128, num_threads: int = 2,
                  small_pushes: bool = False, motion: str | None = None, stand_bank: "HandoverBank | None" = None):
    """The training environment the ``from_mode`` policy is recorded in: no random pushes, or
    the small categories at full scale and the large push off. For an episodic ``motion``
    every episode starts from standing: ``stand_bank``'s states, or else standing's reference."""
    from puppet.control.disturbance import SHORT_LARGE
    from sim.envs.env import EnvConfig, PuppetEnv
    from sim.envs.tasks import EpisodicTask, StandTask, WalkTask

    if from_mode == "episodic":
        task = EpisodicTask(motion)
        task.stand_start_probability, task.stand_bank = 1.0, stand_bank
    else:
        task = WalkTask() if from_mode == "walk" else StandTask()
    env = PuppetEnv(task, EnvConfig(num_envs=num_envs, seed=seed, num_threads=num_threads,
                                    disturbances=small_pushes))
    if small_pushes:
        env.disturbances.scale = 1.0
        env.disturbances.set_category_scale(SHORT_LARGE.name, 0.0)
    return env


@dataclass
class _Recording:
    """Handover states as a recorder collects them, in the incoming policy's frame."""

    local: list
    history: list
    commands: list
    got: int = 0

    def add(self, env: PuppetEnv, ids: np.ndarray, frame: np.ndarray) -> None:
        """The state ``env`` holds now for robots ``ids``, in ``frame`` (len(ids), 3)."""
        pos, quat, linvel, angvel = (x[ids] for x in env.torso())
        world = RefState(pos, quat, linvel, angvel, env.q[ids].copy(), env.qdot[ids].copy(),
                         env.foot_contact()[ids])
        self.local.append(to_frame(world, frame))
        f = env.lowlevel.filter
        self.history.append(ControlHistory(np.stack([env.action_prev1[ids], env.action_prev2[ids]], axis=1),
                                           np.stack([f.z1[ids], f.z2[ids]], axis=1)))
        self.commands.append(env.command[ids].copy())
        self.got += ids.size

    def bank(self, states: int, meta: dict) -> HandoverBank:
        return HandoverBank(RefState.concatenate(self.local).take(slice(0, states)),
                            ControlHistory(*(np.concatenate([getattr(h, k) for h in self.history])[:states]
                                             for k in ("actions", "filter_state"))),
                            np.concatenate(self.commands)[:states], meta)


def _rollout(policy, env: PuppetEnv):
    """Step ``env`` under ``policy`` (a puppet Policy) for ever; yields after each step."""
    session, name = policy.session, policy.session.get_inputs()[0].name
    obs = env.observations()[0]
    while True:
        a = session.run(None, {name: obs.astype(np.float32)})[0].astype(float)
        (obs, _), _, _, _, _ = env.step(np.clip(a, -policy.action_clip, policy.action_clip))
        yield


def record(policy_path: Path | str, states: int = 4096, *, seed: int = 0, num_envs: int = 128,
           min_seconds: float = 2.0, num_threads: int = 2, small_pushes: bool = False) -> HandoverBank:
    """Run the walking or standing policy at ``policy_path`` in its training environment and
    record ``states`` handover states to the other (see the module docstring)."""
    from puppet.policy.policy import Policy

    policy = Policy(policy_path)  # checks the file and its robot
    from_mode = {"periodic": "walk", "perpetual": "stand"}.get(policy.kind)
    if from_mode is None:
        raise ValueError(f"{policy_path}: a {policy.kind} policy; record episodic policies with record_motion_ends")
    walking = from_mode == "walk"
    env = recording_env(from_mode, seed=seed, num_envs=num_envs, num_threads=num_threads,
                        small_pushes=small_pushes)
    pick_rng = np.random.default_rng([seed, 1])  # standing's random ticks, apart from the env's draws
    # At least one tick: a robot reset in this tick starts at the reference, not the policy's.
    min_steps = max(1, int(round(min_seconds / POLICY_DT)))
    max_ticks = min_steps + int(round(600.0 / POLICY_DT))
    timing = policy.metadata.walk
    was_in = timing.in_double_support(env.phase) if walking else None
    recording, ticks = _Recording([], [], []), 0
    for _ in _rollout(policy, env):
        if recording.got >= states:
            break
        if ticks >= max_ticks:
            raise RuntimeError(f"{policy_path}: {recording.got} of {states} handover states after "
                               f"{ticks * POLICY_DT:.0f} s; does the policy {from_mode} {min_seconds} s?")
        ticks += 1
        if walking:  # the first tick of a double-support window
            now_in = timing.in_double_support(env.phase)
            picked, was_in = now_in & ~was_in, now_in
        else:
            picked = pick_rng.random(num_envs) < POLICY_DT / STAND_PICK_SECONDS
        ids = np.nonzero(picked & (env.episode_length >= min_steps))[0]
        if ids.size:
            recording.add(env, ids, _feet_frame(env, ids) if walking else env.path_frame[ids])
        if ticks % 250 == 0:
            log.info("%.0f s per robot, %d of %d handover states", ticks * POLICY_DT, recording.got, states)
    env.close()
    meta = {"format_version": FORMAT_VERSION, "robot_hash": ROBOT.hash(), "from_mode": from_mode,
            "policy": str(policy_path), "provenance": policy.metadata.provenance, "seed": seed,
            "num_envs": num_envs, "min_seconds": min_seconds, "small_pushes": small_pushes}
    return recording.bank(states, meta)


def record_motion_ends(policy_paths: list[Path | str], states: int = 4096, *, seed: int = 0,
                       num_envs: int = 128, num_threads: int = 2, small_pushes: bool = False,
                       stand_bank: Path | str | None = None) -> HandoverBank:
    """Run each episodic policy at ``policy_paths`` from standing starts in its training
    environment and record the state at the end of every motion that gets there: ``states``
    in all, in equal shares (see the module docstring)."""
    from puppet.policy.policy import Policy

    policies = [Policy(path) for path in policy_paths]  # checks each file and its robot
    for path, policy in zip(policy_paths, policies):
        if policy.kind != "episodic":
            raise ValueError(f"{path}: a {policy.kind} policy; give only episodic policies, or one walking "
                             f"or standing policy")
    stands = HandoverBank.load(stand_bank) if stand_bank else None
    if stands is not None and stands.from_mode != "stand":
        raise HandoverBankError(stand_bank, "meta.from_mode", f"{stands.from_mode!r}; the motions start "
                                "from a bank recorded with the standing policy")
    recording = _Recording([], [], [])
    for k, (path, policy) in enumerate(zip(policy_paths, policies)):
        share = states * (k + 1) // len(policies) - recording.got
        env = recording_env("episodic", seed=seed + k, num_envs=num_envs, num_threads=num_threads,
                            small_pushes=small_pushes, motion=policy.metadata.name, stand_bank=stands)
        if abs(env.task.duration - policy.metadata.duration) > 1e-9:  # the runtime's phase runs on the file's
            env.close()
            raise ValueError(f"{path}: duration {policy.metadata.duration} s, the motion file "
                             f"{env.task.duration} s; export the policy again for the motion as it is")
        # Every episode ends at the motion's end plus half a second, so a motion that gets
        # there at all does so within this many ticks of its start.
        max_ticks = int(round(100 * env.task.episode_seconds / POLICY_DT))
        before, got, ticks = env.phase.copy(), 0, 0
        for _ in _rollout(policy, env):
            if got >= share:
                break
            if ticks >= max_ticks:
                raise RuntimeError(f"{path}: {got} of {share} motion ends after {ticks * POLICY_DT:.0f} s; "
                                   "does the motion run to its end?")
            ticks += 1
            # The first tick at phase 1, where the switcher hands over to standing.
            ids = np.nonzero((env.phase >= 1.0) & (before < 1.0))[0][:share - got]
            before = env.phase.copy()
            if ids.size:
                recording.add(env, ids, _feet_frame(env, ids))
                got += ids.size
            if ticks % 250 == 0:
                log.info("%s: %.0f s per robot, %d of %d motion ends", policy.metadata.name,
                         ticks * POLICY_DT, got, share)
        env.close()
    meta = {"format_version": FORMAT_VERSION, "robot_hash": ROBOT.hash(), "from_mode": "episodic",
            "policy": ", ".join(str(p) for p in policy_paths),
            "motions": [p.metadata.name for p in policies],
            "provenance": {p.metadata.name: p.metadata.provenance for p in policies}, "seed": seed,
            "num_envs": num_envs, "stand_bank": str(stand_bank or ""), "small_pushes": small_pushes,
            "frame": "feet"}
    return recording.bank(states, meta)


def main(argv=None) -> None:
    logging.basicConfig(level=logging.INFO, format="%(asctime)s %(message)s", datefmt="%H:%M:%S")
    p = argparse.ArgumentParser(prog="python -m sim.handover_bank", description=__doc__.split("\n\n")[0])
    p.add_argument("policy", nargs="+",
                   help="the policy file(s) (.onnx) of the mode handed over from: the walking or the standing "
                        "policy, or one or more episodic policies")
    p.add_argument("--out", required=True, help="the bank file to write (.npz)")
    p.add_argument("--states", type=int, default=4096, help="handover states to record (default 4096)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--num-envs", type=int, default=128)
    p.add_argument("--min-seconds", type=float, default=2.0,
                   help="walking or standing: time walked or stood before a state counts as a handover (default 2)")
    p.add_argument("--stand-start-bank", metavar="FILE",
                   help="episodic: start the motions from this bank's standing states (default: the standing "
                        "reference at rest)")
    p.add_argument("--threads", type=int, default=2)
    p.add_argument("--small-pushes", action="store_true",
                   help="record under the criterion's small pushes (default: no random pushes)")
    a = p.parse_args(argv)
    if a.states < 1 or a.num_envs < 1 or a.min_seconds < 0:
        p.error("--states and --num-envs must be at least 1, --min-seconds at least 0")
    from puppet.policy.metadata import PolicyFileError
    from puppet.policy.policy import Policy

    try:
        kinds = [Policy(path).kind for path in a.policy]
    except PolicyFileError as e:
        p.error(str(e))
    episodic = kinds[0] == "episodic"
    if episodic != all(k == "episodic" for k in kinds) or (not episodic and len(a.policy) > 1):
        p.error(f"one walking or standing policy, or episodic policies only; got {', '.join(kinds)}")
    if a.stand_start_bank and not episodic:
        p.error("--stand-start-bank: only episodic motions start from standing here")
    try:
        if episodic:
            bank = record_motion_ends(a.policy, a.states, seed=a.seed, num_envs=a.num_envs,
                                      num_threads=a.threads, small_pushes=a.small_pushes,
                                      stand_bank=a.stand_start_bank)
        else:
            bank = record(a.policy[0], a.states, seed=a.seed, num_envs=a.num_envs, min_seconds=a.min_seconds,
                          num_threads=a.threads, small_pushes=a.small_pushes)
    except HandoverBankError as e:
        p.error(f"--stand-start-bank: {e}")
    bank.save(a.out)
    speed = np.linalg.norm(bank.states.torso_linvel[:, :2], axis=1)
    log.info("wrote %s: %d states, torso speed median %.2f m/s (90th percentile %.2f)", a.out, len(bank),
             np.median(speed), np.percentile(speed, 90))

if __name__ == "__main__":
    main()
