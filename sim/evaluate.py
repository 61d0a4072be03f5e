"""Evaluate the policies on the twin through the runtime's own code path.

    python -m sim.evaluate                       # every policy in policies/, 200 trials each
    python -m sim.evaluate --trials 20 --only standing walking --out out/eval
    python -m sim.evaluate --trials 20 --push-trials 5      # fewer push-survival trials
    python -m sim.evaluate --no-figures                     # the tracking table only
    python -m sim.evaluate --no-disturbances --no-figures   # control: the same trials without pushes
    python -m sim.evaluate --first-seed 200 --only walking  # confirm on seeds 200-399
    python -m sim.evaluate --only handover --no-figures     # walk-to-stand handovers

Each trial is the onboard loop (puppet.onboard.loop.OnboardLoop: switcher,
safety, the shared low-level path at 600 Hz) driving a seeded MujocoTwin with
the paper's small disturbances on (short/small and long/small categories),
commanded in-process the way the operator would:

- standing: 60 s under random StandCommands over the full ranges, a new target every 1-4 s;
- walking: 1 s standing, then 20 s of random WalkCommands over the full ranges (2-5 s each);
  commands sweep towards each new target at the rate training uses (the engine's output
  is blended, never a step);
- episodic <name>: 1 s standing, the motion, then 3 s standing again (``EPISODIC_TAIL``:
  the handover to standing is part of the motion's trial);
- handover (only when asked for with ``--only``; needs standing and walking): 60 s of
  standing and walking by turns, 2-5 s each under random commands as above, so that
  every trial hands a walk over to standing about ten times. Its target is standing's:
  surviving the handover is the standing policy's job. Not part of the policy criterion.

A trial fails when the robot falls (torso or head on the ground, or the
safety's tilt limit). Each fall is recorded with its context: what ended the
trial (ground contact or tilt), which way the torso leaned, the mode and
command of the moment, and the pushes that were on or had ended in the second
before (category, body, force and torque, how long they were held);
results.md sums them up under the table. Also measured: the mean absolute
joint error against the reference (the paper's tracking table), and for
walking the commanded versus measured path velocity. Writes results.json and
results.md (the table).

Then, unless ``--no-figures``, the parts in sim/evaluate_figures.py, through
the same loop: the commanded versus measured velocity of one walking trial
(velocity.png, velocity.csv), the drive torque against its velocity-dependent
limits during the jump (jump_torque.png), the action continuity across policy
switches (switching.png, each switch's largest action change against the
median per-tick change) and push survival: ``--push-trials`` (20) standing
trials of 30 s with every disturbance category, torso pushes of 90-150 N
included. Each part needs the standing policy and its own (walking, jump;
switching: walking or an episodic one); without them it is skipped with a line
naming the missing file. They go under "figures" and "push_survival" in
results.json and in sections of results.md.

``--only`` names tasks and sections ("figures", "push_survival"): named sections run and no
others; with tasks alone both run unless ``--no-figures``. results.json also records the
SHA-256 of the policy files each entry was measured with (``policies``); ``--only TASK
--update`` re-runs TASK (or a section) and keeps the rest of an earlier run's results where
those files are unchanged (sim/evaluate_update.py): after a new jump,
``--only jump figures --update``.
"""

from __future__ import annotations

import argparse
import functools
import json
import logging
import time
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from puppet.control.commands import StandCommand, WalkCommand, sweep, sweep_step
from puppet.control.disturbance import PushLog
from puppet.control.modes import episodic_name, is_episodic
from puppet.control.rotations import wrap_angle, yaw_of
from puppet.reliability.falls import fall_context, lean_direction
from puppet.robot import POLICY_DT

log = logging.getLogger("sim.evaluate")
REPO = Path(__file__).resolve().parents[1]
PAPER_MAE = {"standing": 0.035, "walking": 0.123, "excited": 0.029, "happy_dance": 0.027, "jump": 0.043,
             "tantrum": 0.032}
TARGET_SURVIVAL = {"standing": 0.99, "walking": 0.95, "handover": 0.99}  # episodic: 0.95
TIMED = {"standing": 60.0, "walking": 21.0, "handover": 60.0}  # trials of a fixed length (s)
# Standing after an episodic motion (s). With 1 s, 4 of 200 spin trials that fell 1.2-1.5 s
# after the motion ended counted as completed; in a show such a fall is the motion's.
EPISODIC_TAIL = 3.0
# An episodic motion completes only if the torso faces where the motion ends, within this: the
# joint error cannot see the heading, and a spin stepped on the spot without turning tracks its
# joints as well as one that turns (docs/training.md, Session 47).
HEADING_TOLERANCE = 0.5  # rad, at the motion's last tick
DT = POLICY_DT
MAE_EVERY = 5  # ticks between tracking-error samples (the standing reference costs ~10 ms per call)


@dataclass
class Trial:
    task: str
    seed: int
    survived: bool
    completed: bool
    seconds: float
    mae: float
    velocity_error: float | None = None  # walking: mean |commanded - measured| path velocity (m/s)
    fall: dict | None = None  # the fall's context (see puppet.reliability.falls.fall_context)
    heading_error: float | None = None  # episodic: torso heading - the motion's end heading (rad)


def _loop(policies: Path, seed: int, disturbances=None, config=None):
    """A resumed onboard loop on a seeded twin (default disturbances: SMALL; ``config``: an
    OnboardConfig, default the runtime's)."""
    from puppet.clock import SimClock
    from puppet.control.disturbance import SMALL
    from puppet.onboard.loop import OnboardLoop
    from puppet.onboard.ports import LocalPort
    from puppet.onboard.twin import MujocoTwin
    from puppet.policy.library import PolicyLibrary
    from puppet.transport.messages import PolicyMsg

    clock = SimClock()
    port = LocalPort(clock)
    twin = MujocoTwin(seed=seed, disturbances=SMALL if disturbances is None else disturbances)
    loop = OnboardLoop(twin, PolicyLibrary.load(policies), port, clock, config=config)
    port.send(PolicyMsg(resume=True))
    loop.tick()
    return loop, port, twin


def _fallen(loop) -> bool:
    from puppet.onboard.safety import SafetyState

    return loop.safety.state == SafetyState.FALLEN


def run_trial(task: str, seed: int, policies: Path = REPO / "policies", *, seconds: float | None = None,
              lead_in: float | None = None, disturbances=None, track: bool = True, observe=None) -> Trial:
    """One seeded trial of ``task`` ("standing", "walking" or an episodic motion id).

    ``seconds``: length of a standing, walking or handover trial (default TIMED); ``lead_in``: standing
    before the walk or the motion (default 1 s); ``disturbances``: the twin's categories (default
    SMALL); ``track``: sample the tracking error; ``observe(loop, twin, t)``: called after every
    tick (sim.evaluate_figures). It must read ``loop.state``, never ``twin.read_state()``, which
    draws from the twin's seeded random stream and would change the trial.
    """
    from puppet.control.rotations import quat_from_yaw, rotate_inverse
    from puppet.transport.messages import PolicyMsg

    rng = np.random.default_rng(seed)
    loop, port, twin = _loop(policies, seed, disturbances)
    pushes = PushLog(twin.disturbances)
    errors: list[float] = []
    vel_errors: list[float] = []
    reference = _reference(task) if track else (lambda sw: None)
    t, hold, stand, walk = 0.0, 0.0, StandCommand(), WalkCommand()
    stand_target, walk_target = stand.to_array(), walk.to_array()
    lead_in = 0.0 if task in ("standing", "handover") else (1.0 if lead_in is None else lead_in)
    duration = None  # episodic: set when the motion has ended
    heading_error, motion_frame = None, None  # episodic: at the motion's last tick, in its start frame
    if task in TIMED:
        duration = seconds if seconds is not None else TIMED[task]
    started = finished = False
    walking = True  # handover: which of the two the trial is in (it begins standing)
    while True:
        if duration is not None and t >= duration:
            break
        if t >= hold and t >= lead_in:
            if task == "standing":
                stand_target = rng.uniform(StandCommand.lower(), StandCommand.upper())
                hold = t + rng.uniform(1.0, 4.0)
            elif task == "walking":
                walk_target = rng.uniform(WalkCommand.lower(), WalkCommand.upper())
                hold = t + rng.uniform(2.0, 5.0)
            elif task == "handover":
                walking = not walking
                stand_target = rng.uniform(StandCommand.lower(), StandCommand.upper())
                walk_target = rng.uniform(WalkCommand.lower(), WalkCommand.upper())
                hold = t + rng.uniform(2.0, 5.0)
        if task == "handover":
            mode, motion = ("walk" if walking else "stand"), None
        elif task in TIMED:
            mode, motion = ("walk" if task == "walking" and t >= lead_in else "stand"), None
        else:
            mode, motion = ("episodic", task) if t >= lead_in and not started else ("stand", None)
        # Commands sweep towards their targets as the engine's blended output (and training) do.
        stand = StandCommand.from_array(_sweep(stand.to_array(), stand_target, StandCommand))
        walk = WalkCommand.from_array(_sweep(walk.to_array(), walk_target, WalkCommand))
        port.send(PolicyMsg(mode=mode, motion=motion, stand=stand, walk=walk))
        loop.tick()
        t += DT
        pushes.sample(t)
        if observe is not None:
            observe(loop, twin, t)
        sw = loop.switcher
        if task not in TIMED:
            started = started or is_episodic(sw.mode)
            if is_episodic(sw.mode):
                motion_frame, motion_yaw = sw.path_frame.copy(), float(yaw_of(twin.data.qpos[3:7]))
            if started and sw.mode == "stand" and not finished:
                finished, duration = True, t + EPISODIC_TAIL
                heading_error = end_heading_error(task, motion_frame, motion_yaw)
            if t > 30.0:  # never started or never ended
                break
        if _fallen(loop):
            break
        expected = reference(sw) if loop.ticks % MAE_EVERY == 0 else None
        if expected is not None:
            errors.append(float(np.mean(np.abs(twin.true_joint_positions() - expected))))
        if task == "walking" and sw.mode == "walk":
            # Torso velocity in path coordinates against the commanded path velocity.
            v_path = rotate_inverse(quat_from_yaw(sw.path_frame[2]), twin.data.qvel[:3])[:2]
            vel_errors.append(float(np.linalg.norm(v_path - walk.to_array()[4:6])))
    survived = not _fallen(loop)
    completed = survived and (task in TIMED or (finished and abs(heading_error) <= HEADING_TOLERANCE))
    fall = None if survived else fall_context(loop, pushes, t)
    loop.close()
    return Trial(task, seed, survived, completed, t, float(np.mean(errors)) if errors else float("nan"),
                 float(np.mean(vel_errors)) if vel_errors else None, fall, heading_error)


@functools.lru_cache(maxsize=None)
def _motion(task: str):
    from sim.reference.episodic import EpisodicMotion

    return EpisodicMotion.load(task)


def end_heading_error(task: str, frame: np.ndarray, torso_yaw: float) -> float:
    """Torso heading minus the heading motion ``task`` ends at from start frame ``frame`` (rad)."""
    end = _motion(task).evaluate(frame[None], np.ones(1)).torso_quat[0]
    return float(wrap_angle(torso_yaw - yaw_of(end)))


def _sweep(current: np.ndarray, target: np.ndarray, ctype) -> np.ndarray:
    """One policy period of a command moving towards ``target`` at the training sweep rate."""
    return sweep(current, target, sweep_step(ctype.lower(), ctype.upper(), DT))


def _reference(task: str):
    """A function switcher -> reference joint positions (J,) for the active mode, or None."""
    from sim.reference.standing import StandingReference
    from sim.reference.walking import WalkingReference

    standing = StandingReference()
    walking = WalkingReference() if task in ("walking", "handover") else None
    motion = _motion(task) if task not in TIMED else None

    # The standing pose is a function of the command alone (the path frame places the torso,
    # not the joints), and a command is held for seconds once its sweep ends: solve it once
    # per command. The solve is most of a standing trial's tracking cost.
    @functools.lru_cache(maxsize=1)
    def standing_pose(command: bytes) -> np.ndarray:
        return standing.evaluate(np.zeros((1, 3)), np.frombuffer(command)[None]).q[0]

    def expected(sw):
        frame = sw.path_frame[None]
        if sw.mode == "stand":
            return standing_pose(np.asarray(sw.stand_command, dtype=float).tobytes())
        if sw.mode == "walk" and walking is not None:
            return walking.evaluate(frame, np.array([sw.phase]), sw.walk_command[None])[0].q[0]
        if is_episodic(sw.mode) and motion is not None:
            return motion.evaluate(frame, np.array([sw.phase])).q[0]
        return None

    return expected


def evaluate(tasks: list[str], trials: int, workers: int, policies: Path, disturbances=None,
             first_seed: int = 0) -> dict:
    """Seeds ``first_seed`` to ``first_seed + trials - 1`` per task. ``disturbances``: the twin's
    categories (default: SMALL, the criterion's; () for none)."""
    results: dict[str, dict] = {}
    for task in tasks:
        start = time.time()
        with ProcessPoolExecutor(max_workers=workers) as pool:
            trial = functools.partial(run_trial, policies=policies, disturbances=disturbances)
            runs = list(pool.map(trial, [task] * trials, range(first_seed, first_seed + trials)))
        survived = np.mean([r.survived for r in runs])
        completed = np.mean([r.completed for r in runs])
        mae = float(np.nanmean([r.mae for r in runs]))
        vel = [r.velocity_error for r in runs if r.velocity_error is not None]
        target = TARGET_SURVIVAL.get(task, 0.95)
        results[task] = {
            "trials": trials, "first_seed": first_seed, "survival": float(survived), "completed": float(completed),
            "target": target, "passed": bool(completed >= target), "mae_rad": mae,
            "paper_mae_rad": PAPER_MAE.get(task), "mean_velocity_error": float(np.mean(vel)) if vel else None,
            "mean_seconds": float(np.mean([r.seconds for r in runs])), "wall_s": round(time.time() - start, 1),
            # Each seed's outcome, so that a failed trial can be rerun alone: run_trial(task, seed).
            "per_seed": [{"seed": r.seed, "completed": r.completed, "seconds": round(r.seconds, 2),
                          **({"heading_error": round(r.heading_error, 3)} if r.heading_error is not None else {}),
                          **({"fall": r.fall} if r.fall else {})} for r in runs],
        }
        log.info("%s: %d trials, completed %.1f %% (target %.0f %%), MAE %.3f rad, %.0f s wall",
                 task, trials, 100 * completed, 100 * target, mae, time.time() - start)
    return results


def _failures(r: dict) -> str:
    """When the trials that did not complete ended (s into the trial): median (range)."""
    ends = sorted(p["seconds"] for p in r.get("per_seed", ()) if not p["completed"])
    if not ends:
        return "-"
    return f"{np.median(ends):.1f} ({ends[0]:.1f}-{ends[-1]:.1f})"


def fall_summary(task: str, r: dict) -> str | None:
    """One line on the falls of ``task``: causes, and which pushes were around them."""
    falls = [p["fall"] for p in r.get("per_seed", ()) if p.get("fall")]
    if not falls:
        return None
    causes = {c: sum(f["cause"] == c for f in falls) for c in ("ground contact", "tilt")}
    by_slot: dict[str, list[float]] = {}
    for f in falls:
        for slot in dict.fromkeys(f"{q['body']} ({q['category']})" for q in f["pushes"]):
            held = max(q["held_s"] for q in f["pushes"] if f"{q['body']} ({q['category']})" == slot)
            by_slot.setdefault(slot, []).append(held)
    slots = sorted(by_slot.items(), key=lambda kv: -len(kv[1]))
    pushed = "; ".join(f"{slot} in {len(h)}, held {np.median(h):.1f} s median" for slot, h in slots)
    none = sum(not f["pushes"] for f in falls)
    leans = [lean_direction(f["lean_xy"]) for f in falls if "lean_xy" in f]
    lean = ", ".join(f"{d} {leans.count(d)}" for d in ("forward", "backward", "left", "right") if d in leans)
    return (f"- {task}: {len(falls)} falls ({causes['ground contact']} ground contact, {causes['tilt']} tilt"
            f"{'; leaning ' + lean if lean else ''}). "
            f"Pushes on at the fall or ended in the {PushLog.RECENT_S:.0f} s before: {pushed or 'none'}. "
            f"Falls with no push around them: {none}.")


def heading_summary(task: str, r: dict) -> str | None:
    """One line on where an episodic motion's torso faced at its end, against the motion's heading."""
    errors = [abs(p["heading_error"]) for p in r.get("per_seed", ()) if "heading_error" in p]
    if not errors:
        return None
    off = sum(e > HEADING_TOLERANCE for e in errors)
    return (f"- {task}: {len(errors)} motions ended, heading error at the end {np.median(errors):.2f} rad "
            f"median, {max(errors):.2f} max; {off} more than {HEADING_TOLERANCE} rad off (not completed).")


def markdown(results: dict, note: str = "") -> str:
    lines = ["| policy | trials | completed | target | MAE [rad] | paper MAE [rad] | velocity error [m/s] "
             "| failed trials end at [s], median (range) |",
             "| --- | --- | --- | --- | --- | --- | --- | --- |"]
    for task, r in results.items():
        paper = f"{r['paper_mae_rad']:.3f}" if r["paper_mae_rad"] is not None else "-"
        vel = f"{r['mean_velocity_error']:.3f}" if r["mean_velocity_error"] is not None else "-"
        lines.append(f"| {task} | {r['trials']} | {100 * r['completed']:.1f} % | {100 * r['target']:.0f} % | "
                     f"{r['mae_rad']:.3f} | {paper} | {vel} | {_failures(r)} |")
    ranges = dict.fromkeys(f"{r.get('first_seed', 0)}-{r.get('first_seed', 0) + r['trials'] - 1}"
                           for r in results.values())
    lines += ["", f"Seeds {', '.join(ranges)} (`--first-seed` draws another set of commands and pushes)."]
    falls = [line for task, r in results.items() if (line := fall_summary(task, r))]
    if falls:
        lines += ["", "Falls (per_seed in results.json has each one's command and pushes):", *falls]
    headings = [line for task, r in results.items() if (line := heading_summary(task, r))]
    if headings:
        lines += ["", "Heading at the motion's end (the torso's against the motion's):", *headings]
    return "\n".join(lines) + ("\n\n" + note if note else "") + "\n"


def main(argv=None) -> None:
    logging.basicConfig(level=logging.INFO, format="%(asctime)s %(message)s", datefmt="%H:%M:%S")
    p = argparse.ArgumentParser(prog="python -m sim.evaluate", description=__doc__.splitlines()[0])
    p.add_argument("--policies", type=Path, default=REPO / "policies")
    p.add_argument("--only", nargs="+",
                   help="tasks to evaluate (default: every policy file's task; handover on request) and "
                        "sections to run (figures, push_survival; default: both, unless --no-figures)")
    p.add_argument("--trials", type=int, default=200)
    p.add_argument("--first-seed", type=int, default=0,
                   help="trials use seeds from this one on (another set confirms a result on new draws)")
    p.add_argument("--workers", type=int, default=2)
    p.add_argument("--out", type=Path, default=REPO / "out" / "evaluation")
    p.add_argument("--no-figures", action="store_true",
                   help="only the tracking table: no figures, no push-survival trials")
    p.add_argument("--push-trials", type=int, default=20,
                   help="standing trials with every disturbance category (0: none)")
    p.add_argument("--push-seconds", type=float, default=30.0, help="length of each push-survival trial")
    p.add_argument("--no-disturbances", action="store_true",
                   help="run the trials without disturbances (a control; the criterion has the small ones)")
    p.add_argument("--update", action="store_true",
                   help="with --only: re-run those tasks (and sections) and keep every other entry of the "
                        "results in --out; refused where one was measured with another policy file "
                        "(sim/evaluate_update.py)")
    a = p.parse_args(argv)
    if a.update and not a.only:
        p.error("--update re-runs the tasks given with --only; without it, run the whole evaluation")
    from puppet.policy.library import PolicyLibrary
    from sim import evaluate_figures, evaluate_update

    named = [t for t in a.only or () if t in evaluate_update.SECTION_MODES]
    if named and a.no_figures:
        p.error(f"--only {' '.join(named)} runs what --no-figures leaves out; give one of them")
    # Sections named run and no others; tasks alone run both, except in an update.
    to_run = named or ([] if a.no_figures or a.update else list(evaluate_update.SECTION_MODES))
    library = PolicyLibrary.load(a.policies)
    available = [{"stand": "standing", "walk": "walking"}.get(m, episodic_name(m))
                 for m in library.modes]
    tasks = [t for t in a.only if t not in named] if a.only else available
    if "handover" in tasks:  # asked for by name; it takes both policies
        available += ["handover"] if {"standing", "walking"} <= set(available) else []
    missing = [t for t in tasks if t not in available]
    if missing:
        raise SystemExit(f"{a.policies}: no policy file for {', '.join(missing)}; have {', '.join(available) or 'none'}"
                         + (" (handover needs standing and walking)" if "handover" in missing else ""))
    hashes = evaluate_update.policy_hashes(library)
    disturbances = "none" if a.no_disturbances else "small"
    try:
        if a.update:  # refused before any trial runs where the kept entries are stale
            evaluate_update.merged(a.out / "results.json", dict.fromkeys(tasks + to_run), hashes, disturbances)
        results = evaluate(tasks, a.trials, a.workers, a.policies, () if a.no_disturbances else None,
                           a.first_seed)
        if to_run:
            results |= evaluate_figures.run(a.policies, a.out, a.push_trials, a.workers, a.push_seconds,
                                            to_run)
        if a.update:
            results = evaluate_update.merged(a.out / "results.json", results, hashes, disturbances)
    except evaluate_update.UpdateRefused as e:
        raise SystemExit(f"--update: {e}") from None
    a.out.mkdir(parents=True, exist_ok=True)
    if not a.update:
        results |= {"policies": evaluate_update.provenance(results, hashes), "disturbances": disturbances}
    sections = {k: results[k] for k in evaluate_update.SECTION_MODES if k in results}
    trials = {k: r for k, r in results.items() if k not in sections and k not in evaluate_update.META}
    table = markdown(trials, "Disturbances: none (a control run; the criterion has the small ones)."
                     if a.no_disturbances else "Disturbances: short/small and long/small (the paper's table).") \
        if trials else ""
    if sections:
        table += ("\n" if table else "") + evaluate_figures.markdown(sections)
    (a.out / "results.json").write_text(json.dumps(results, indent=2))
    (a.out / "results.md").write_text(table)
    print(table)


if __name__ == "__main__":
    main()
