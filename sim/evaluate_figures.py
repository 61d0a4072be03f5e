"""The figures and the push-survival trial of ``python -m sim.evaluate``.

Every part runs through the onboard loop on a seeded twin, as the tracking
trials do (sim.evaluate.run_trial, or the same loop for the scripted switching
sequence), and each needs the standing policy plus its own:

- ``velocity``: one walking trial (seed 0, the walking protocol of sim.evaluate):
  commanded path velocity (vx, vy, yaw rate, as clamped by the switcher) against
  the measured one (the twin's true torso velocity in path coordinates, world yaw
  rate); ``velocity.png`` and ``velocity.csv``;
- ``jump_torque``: one trial of the episodic "jump": the drive torque of neck_pitch
  and left_knee against the velocity-dependent limits the twin's state reports
  (50 Hz samples, the last low-level step of each tick); ``jump_torque.png`` and
  ``.csv``, the fraction of motion samples at a limit;
- ``switching``: stand -> walk -> stand -> an episodic motion -> stand with the
  policies there are; every tick's action (the switcher's ``action_prev1``) and the
  active policy; ``switching.png`` and ``.csv``; per switch, the largest joint change
  |a_t - a_{t-1}| at the switch tick against the median per-tick change elsewhere;
- ``push survival``: N standing trials with the full disturbance table (ALL, so
  torso pushes of 90-150 N every 12-15 s) under random StandCommands; survival and
  the large pushes survived (no fall within PUSH_RECOVERY_S of the push).

A part whose policy is missing is skipped with a line naming the file.
"""

from __future__ import annotations

import csv
import importlib.util
import logging
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

from puppet.control.modes import episodic_mode, is_episodic
from puppet.robot import ROBOT
from sim.evaluate import DT, _fallen, _loop, _sweep, run_trial
from sim.evaluate_update import SECTION_MODES

log = logging.getLogger("sim.evaluate")
FILES = {"stand": "standing.onnx", "walk": "walking.onnx"}  # episodic:<name> -> <name>.onnx
TORQUE_JOINTS = ("neck_pitch", "left_knee")
NECK = ("neck_forward", "neck_pitch", "neck_yaw", "neck_roll")
LEFT_LEG = ("left_hip_yaw", "left_hip_roll", "left_hip_pitch", "left_knee", "left_ankle")
PUSH_SECONDS = 30.0  # long enough for one or two large pushes (the first comes after 12-15 s)
PUSH_RECOVERY_S = 2.0  # a large push is survived when no fall follows within this time
AT_LIMIT_ATOL = 1e-6  # N m
COLOURS = {"stand": "tab:green", "walk": "tab:red", "episodic": "tab:blue"}
SWITCH_SCRIPT = (("stand", 2.0), ("walk", 4.0), ("stand", 2.0), ("episodic", None), ("stand", 2.0))


def missing(library, mode: str) -> str | None:
    """None when ``mode`` has a policy, else a line naming the policy file that is missing."""
    if mode in library:
        return None
    name = FILES.get(mode, mode.removeprefix("episodic:") + ".onnx")
    refused = [r for f, r in library.refused.items() if Path(f).name == name]
    return f"{Path(library.folder or '.') / name} is missing" + (f" (refused: {refused[0]})" if refused else "")


def _skip(part: str, *reasons: str | None) -> dict | None:
    reasons = [r for r in reasons if r]
    if not reasons:
        return None
    line = f"{part} skipped: " + "; ".join(reasons)
    log.warning("%s", line)
    return {"skipped": line}


def _write_csv(path: Path, header: list[str], rows) -> None:
    with path.open("w", newline="") as f:
        w = csv.writer(f)
        w.writerow(header)
        for row in rows:
            w.writerow([f"{v:.6g}" if isinstance(v, float) else v for v in row])


def _figure(rows: int, height: float = 2.2):
    """A matplotlib Figure on the Agg canvas (no pyplot, no display), ``rows`` stacked axes."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(9, height * rows), layout="constrained")
    FigureCanvasAgg(fig)
    return fig, fig.subplots(rows, 1, sharex=True, squeeze=False)[:, 0]


def _shade_modes(ax, t: np.ndarray, modes: list[str]) -> None:
    """Background colour per active policy: green standing, red walking, blue episodic."""
    start = 0
    for i in range(1, len(modes) + 1):
        if i == len(modes) or modes[i] != modes[start]:
            kind = "episodic" if is_episodic(modes[start]) else modes[start]
            ax.axvspan(t[start] - DT, t[i - 1], color=COLOURS.get(kind, "0.8"), alpha=0.15, lw=0)
            start = i


# -- commanded vs measured velocity ---------------------------------------------------------
def velocity(library, policies: Path, out: Path, seed: int = 0, lead_in: float | None = None) -> dict:
    skipped = _skip("velocity figure", missing(library, "stand"), missing(library, "walk"))
    if skipped:
        return skipped
    from puppet.control.commands import WalkCommand
    from puppet.control.rotations import quat_from_yaw, rotate, rotate_inverse

    columns = [WalkCommand.names().index(n) for n in ("vx", "vy", "yaw_rate")]
    rows = []

    def observe(loop, twin, t):
        sw, d = loop.switcher, twin.data
        walking = sw.mode == "walk"
        cmd = sw.command()[columns] if walking else np.zeros(3)
        v = rotate_inverse(quat_from_yaw(sw.path_frame[2]), d.qvel[:3])[:2]
        yaw_rate = rotate(d.qpos[3:7], d.qvel[3:6])[2]  # free joint: angular velocity in the body frame
        rows.append((t, sw.mode, *cmd, *v, yaw_rate))

    trial = run_trial("walking", seed, policies, lead_in=lead_in, track=False, observe=observe)
    header = ["t", "mode", "cmd_vx", "cmd_vy", "cmd_yaw_rate", "vx", "vy", "yaw_rate"]
    _write_csv(out / "velocity.csv", header, rows)
    t = np.array([r[0] for r in rows])
    data = np.array([r[2:] for r in rows], dtype=float).reshape(-1, 6)
    walking = np.array([r[1] == "walk" for r in rows], dtype=bool)
    fig, axes = _figure(3)
    for k, (ax, label) in enumerate(zip(axes, ("vx [m/s]", "vy [m/s]", "yaw rate [rad/s]"))):
        ax.plot(t, data[:, k], "k--", lw=1.2, label="commanded")
        ax.plot(t, data[:, 3 + k], "tab:red", lw=1.0, label="measured")
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    axes[0].legend(loc="upper right")
    axes[0].set_title(f"walking, seed {seed}: commanded vs measured path velocity")
    axes[-1].set_xlabel("time [s]")
    fig.savefig(out / "velocity.png", dpi=110)
    err = np.abs(data[walking, :3] - data[walking, 3:]).mean(axis=0) if walking.any() else [None] * 3
    result = {"file": "velocity.png", "csv": "velocity.csv", "seed": seed, "seconds": round(trial.seconds, 2),
              "fell": not trial.survived, "walking_samples": int(walking.sum()),
              "mean_abs_error": dict(zip(("vx", "vy", "yaw_rate"),
                                         (None if e is None else float(e) for e in err)))}
    log.info("velocity figure: %d walking samples over %.1f s%s", walking.sum(), trial.seconds,
             ", fell" if not trial.survived else "")
    return result


# -- jump torque vs velocity-dependent limits ----------------------------------------------
def jump_torque(library, policies: Path, out: Path, seed: int = 0, lead_in: float | None = None) -> dict:
    skipped = _skip("jump torque figure", missing(library, "stand"), missing(library, episodic_mode("jump")))
    if skipped:
        return skipped
    joints = [ROBOT.index(n) for n in TORQUE_JOINTS]
    rows = []

    def observe(loop, twin, t):
        s, sw = loop.state, loop.switcher
        rows.append((t, sw.mode, sw.phase, s.tau[joints], s.tau_lower[joints], s.tau_upper[joints]))

    trial = run_trial("jump", seed, policies, lead_in=lead_in, track=False, observe=observe)
    t = np.array([r[0] for r in rows])
    modes = [r[1] for r in rows]
    tau, lower, upper = (np.array([r[k] for r in rows]).reshape(-1, len(joints)) for k in (3, 4, 5))
    header = ["t", "mode", "phase"] + [f"{n}_{q}" for n in TORQUE_JOINTS for q in ("tau", "lower", "upper")]
    _write_csv(out / "jump_torque.csv", header,
               ([r[0], r[1], r[2]] + [float(v) for j in range(len(joints)) for v in (r[3][j], r[4][j], r[5][j])]
                for r in rows))
    in_motion = np.array([is_episodic(m) for m in modes], dtype=bool)
    at_limit = np.isclose(tau, upper, atol=AT_LIMIT_ATOL) | np.isclose(tau, lower, atol=AT_LIMIT_ATOL)
    fig, axes = _figure(2, 2.8)
    for j, (ax, name) in enumerate(zip(axes, TORQUE_JOINTS)):
        if in_motion.any():
            ax.axvspan(t[in_motion][0] - DT, t[in_motion][-1], color=COLOURS["episodic"], alpha=0.1, lw=0)
        ax.plot(t, tau[:, j], "k-", lw=1.2, label="torque")
        ax.plot(t, upper[:, j], "tab:red", ls="--", lw=1.0, label="velocity-dependent limits")
        ax.plot(t, lower[:, j], "tab:red", ls="--", lw=1.0)
        ax.set_ylabel(f"{name.replace('_', ' ')} [N m]")
        ax.grid(alpha=0.3)
    axes[0].legend(loc="upper right")
    axes[0].set_title(f"jump, seed {seed}: drive torque and its limits (shaded: the motion)")
    axes[-1].set_xlabel("time [s]")
    fig.savefig(out / "jump_torque.png", dpi=110)
    sel = at_limit[in_motion]
    excess = max(np.max(tau - upper, initial=0.0), np.max(lower - tau, initial=0.0))
    result = {"file": "jump_torque.png", "csv": "jump_torque.csv", "seed": seed,
              "seconds": round(trial.seconds, 2), "fell": not trial.survived, "completed": trial.completed,
              "motion_samples": int(in_motion.sum()),
              "at_limit": {n: float(sel[:, j].mean()) if sel.size else None
                           for j, n in enumerate(TORQUE_JOINTS)},
              "max_limit_excess": float(excess)}
    log.info("jump torque figure: %d motion samples, at the limit %s", in_motion.sum(), result["at_limit"])
    return result


# -- action continuity across policy switches ----------------------------------------------
def switch_metric(actions: np.ndarray, modes: list[str]) -> dict:
    """Per switch tick t (the active policy differs from tick t-1's): max_j |a_t - a_{t-1}|
    against the median of the same change over all other ticks."""
    change = np.abs(np.diff(actions, axis=0)).max(axis=1)  # change[i]: tick i+1 against tick i
    ticks = [i for i in range(1, len(modes)) if modes[i] != modes[i - 1]]
    others = np.delete(change, [i - 1 for i in ticks])
    median = float(np.median(others)) if others.size else float("nan")
    switches = []
    for i in ticks:
        jump = float(change[i - 1])
        switches.append({"tick": i, "from": modes[i - 1], "to": modes[i], "max_change": jump,
                         "ratio": jump / median if median > 0 else float("nan")})
    return {"median_change": median, "switches": switches,
            "max_ratio": max((s["ratio"] for s in switches), default=None)}


def switching(library, policies: Path, out: Path, seed: int = 0, script=SWITCH_SCRIPT) -> dict:
    """``script``: (mode, seconds) segments; mode "episodic" runs the motion to its end
    (seconds ignored); segments whose policy is missing are left out."""
    skipped = _skip("switching figure", missing(library, "stand"))
    if skipped:
        return skipped
    episodic = "episodic:jump" if "episodic:jump" in library else next(
        (m for m in library.modes if is_episodic(m)), None)
    have = {"stand": True, "walk": "walk" in library, "episodic": episodic is not None}
    steps = [(m, s) for m, s in script if have[m]]
    steps = [seg for k, seg in enumerate(steps) if k == 0 or seg[0] != steps[k - 1][0]]
    if len(steps) < 2:
        return _skip("switching figure", "no policy switch is possible with the standing policy alone ("
                     f"{missing(library, 'walk')}, and no episodic policy)")
    from puppet.control.commands import StandCommand, WalkCommand
    from puppet.transport.messages import PolicyMsg

    loop, port, twin = _loop(policies, seed)
    sw = loop.switcher
    n_before = len(sw.switches)
    t, ts, actions, modes, phases = 0.0, [0.0], [sw.action_prev1.copy()], [sw.mode], [sw.phase]
    walk, walking = WalkCommand().to_array(), WalkCommand(vx=0.2).to_array()
    for mode, seconds in steps:
        begin, end, started = t, t + (seconds or 0.0), False
        while not _fallen(loop):
            if mode == "episodic":
                started = started or sw.mode == episodic
                if started and sw.mode == "stand":
                    break
                if t > begin + 60.0:
                    log.warning("switching: %s did not start or end; sequence stopped", episodic)
                    break
            elif t >= end - 1e-9:
                break
            motion = episodic.removeprefix("episodic:") if mode == "episodic" else None
            # 0.2 m/s forward while walking, swept as the engine's blended output is.
            walk = _sweep(walk, walking if mode == "walk" else WalkCommand().to_array(), WalkCommand)
            port.send(PolicyMsg(mode=mode, motion=motion, stand=StandCommand(),
                                walk=WalkCommand.from_array(walk)))
            loop.tick()
            t += DT
            if not loop.safety.runs_policy:
                break  # a fall: no more actions
            ts.append(t)
            actions.append(sw.action_prev1.copy())
            modes.append(sw.mode)
            phases.append(sw.phase)
    fell = _fallen(loop)
    switches_logged = len(sw.switches) - n_before
    loop.close()
    actions_arr = np.array(actions)
    metric = switch_metric(actions_arr, modes)
    if len(metric["switches"]) != switches_logged:
        log.warning("switching: %d switches in the actions, the switcher logged %d",
                    len(metric["switches"]), switches_logged)
    t_arr = np.array(ts)
    header = ["t", "mode", "phase"] + [f"a_{n}" for n in ROBOT.joint_names]
    _write_csv(out / "switching.csv", header,
               ([float(t_arr[i]), modes[i], float(phases[i])] + [float(v) for v in actions_arr[i]]
                for i in range(len(modes))))
    fig, axes = _figure(3, 2.6)
    for ax, names, title in ((axes[0], NECK, "neck"), (axes[1], LEFT_LEG, "left leg")):
        _shade_modes(ax, t_arr, modes)
        for n in names:
            ax.plot(t_arr, actions_arr[:, ROBOT.index(n)], lw=1.0, label=n)
        ax.set_ylabel(f"{title} action")
        ax.legend(loc="upper right", fontsize=7, ncol=len(names))
        ax.grid(alpha=0.3)
    _shade_modes(axes[2], t_arr, modes)
    axes[2].plot(t_arr, np.where([m == "stand" for m in modes], np.nan, phases), "k-", lw=1.0)
    axes[2].set_ylabel("phase")
    axes[2].set_ylim(-0.05, 1.05)
    axes[2].set_xlabel("time [s] (green: standing, red: walking, blue: episodic)")
    axes[0].set_title(f"policy switches, seed {seed}: actions a_t")
    fig.savefig(out / "switching.png", dpi=110)
    for s in metric["switches"]:
        s["t"] = round(float(t_arr[s["tick"]]), 3)
    result = {"file": "switching.png", "csv": "switching.csv", "seed": seed, "fell": fell,
              "sequence": [episodic if m == "episodic" else m for m, _ in steps],
              "switches_logged": switches_logged, **metric}
    log.info("switching figure: %d switches, median per-tick change %.4f, largest switch ratio %s",
             len(metric["switches"]), metric["median_change"], metric["max_ratio"])
    return result


# -- push survival ---------------------------------------------------------------------------
def push_trial(seed: int, policies: Path, seconds: float = PUSH_SECONDS, categories=None) -> dict:
    """One standing trial with every disturbance category (``categories``, default ALL); counts
    the onsets of the large pushes (the category named "short_large")."""
    from puppet.control.disturbance import ALL, SHORT_LARGE

    onsets: list[float] = []
    state = {"prev": False}

    def observe(loop, twin, t):
        proc = twin.disturbances
        large = [k for k, (c, _) in enumerate(proc.slots) if c.name == SHORT_LARGE.name]
        on = bool(proc.active[0, large].any())
        if on and not state["prev"]:
            onsets.append(t)
        state["prev"] = on

    trial = run_trial("standing", seed, policies, seconds=seconds, disturbances=categories or ALL,
                      track=False, observe=observe)
    survived = [trial.survived or trial.seconds > t0 + PUSH_RECOVERY_S for t0 in onsets]
    return {"seed": seed, "survived": trial.survived, "seconds": trial.seconds,
            "large_pushes": len(onsets), "large_pushes_survived": int(sum(survived))}


def push_survival(library, policies: Path, trials: int, workers: int, seconds: float = PUSH_SECONDS) -> dict:
    skipped = _skip("push survival", missing(library, "stand"))
    if skipped:
        return skipped
    with ProcessPoolExecutor(max_workers=workers) as pool:
        runs = list(pool.map(push_trial, range(trials), [policies] * trials, [seconds] * trials))
    result = {"trials": trials, "seconds": seconds, "survival": float(np.mean([r["survived"] for r in runs])),
              "mean_seconds": float(np.mean([r["seconds"] for r in runs])),
              "large_pushes": sum(r["large_pushes"] for r in runs),
              "large_pushes_survived": sum(r["large_pushes_survived"] for r in runs), "runs": runs}
    log.info("push survival: %d trials of %.0f s, %.1f %% survive; %d of %d large pushes survived",
             trials, seconds, 100 * result["survival"], result["large_pushes_survived"], result["large_pushes"])
    return result


# -- all of it -------------------------------------------------------------------------------
def run(policies: Path, out: Path, push_trials: int = 20, workers: int = 2,
        push_seconds: float = PUSH_SECONDS, sections=tuple(SECTION_MODES)) -> dict:
    """The ``sections`` asked for: {"figures": {part: result}, "push_survival":
    result}. Files go to ``out``."""
    from puppet.policy.library import PolicyLibrary

    out.mkdir(parents=True, exist_ok=True)
    library = PolicyLibrary.load(policies)
    results = {}
    if "figures" in sections:
        if importlib.util.find_spec("matplotlib") is None:
            line = "figures skipped: matplotlib is not installed (pip install -e '.[train]')"
            log.warning("%s", line)
            results["figures"] = {part: {"skipped": line} for part in ("velocity", "jump_torque", "switching")}
        else:
            results["figures"] = {"velocity": velocity(library, policies, out),
                                  "jump_torque": jump_torque(library, policies, out),
                                  "switching": switching(library, policies, out)}
    if "push_survival" in sections:
        results["push_survival"] = (push_survival(library, policies, push_trials, workers, push_seconds)
                                    if push_trials > 0 else {"skipped": "push survival skipped: --push-trials 0"})
    return results


def markdown(extra: dict) -> str:
    """The figures and push-survival sections of results.md (those in ``extra``)."""
    parts = []
    if "figures" in extra:
        parts.append("\n".join(["## Figures", "", *_figure_lines(extra["figures"])]))
    if "push_survival" in extra:
        parts.append("\n".join(["## Push survival", "", *_push_lines(extra["push_survival"])]))
    return "\n\n".join(parts) + "\n"


def _figure_lines(figures: dict) -> list[str]:
    lines = []
    for part, r in figures.items():
        if "skipped" in r:
            lines.append(f"- {part}: {r['skipped']}")
        elif part == "velocity":
            e = r["mean_abs_error"]
            err = ", ".join(f"{k} {v:.3f}" for k, v in e.items() if v is not None) or "no walking samples"
            lines.append(f"- velocity: `{r['file']}`, `{r['csv']}`; mean |commanded - measured| while "
                         f"walking: {err} ({r['seconds']} s{', fell' if r['fell'] else ''})")
        elif part == "jump_torque":
            lim = ", ".join(f"{k} {100 * v:.1f} %" for k, v in r["at_limit"].items() if v is not None)
            lines.append(f"- jump torque: `{r['file']}`, `{r['csv']}`; samples of the motion at a torque "
                         f"limit: {lim or 'the motion did not run'}{' (fell)' if r['fell'] else ''}")
        elif part == "switching":
            lines.append(f"- switching: `{r['file']}`, `{r['csv']}`; sequence {' -> '.join(r['sequence'])}, "
                         f"median per-tick action change {r['median_change']:.4f}"
                         f"{' (fell)' if r['fell'] else ''}")
            lines += [f"  - t = {s['t']:.2f} s, {s['from']} -> {s['to']}: max |a_t - a_(t-1)| "
                      f"{s['max_change']:.4f}, {s['ratio']:.1f} x the median" for s in r["switches"]]
    return lines


def _push_lines(p: dict) -> list[str]:
    if "skipped" in p:
        return [p["skipped"]]
    return ["| trials | seconds | survived | mean seconds | large pushes (90-150 N) | survived |",
            "| --- | --- | --- | --- | --- | --- |",
            f"| {p['trials']} | {p['seconds']:.0f} | {100 * p['survival']:.1f} % | "
            f"{p['mean_seconds']:.1f} | {p['large_pushes']} | {p['large_pushes_survived']} |", "",
            "Standing under random StandCommands with every disturbance category (sim.evaluate_figures); "
            f"a large push counts as survived when no fall follows within {PUSH_RECOVERY_S:.0f} s."]
