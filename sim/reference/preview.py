"""Preview a reference kinematically on the twin: a video, plots, or the viewer.

    python -m sim.reference.preview standing --out standing.mp4 --plot standing.png
    python -m sim.reference.preview walking --vx 0.5 --yaw-rate 0.6 --cycles 4 --out walk.mp4
    python -m sim.reference.preview jump --out jump.mp4 --plot jump.png
    python -m sim.reference.preview happy_dance --view      # needs a display

Each frame sets qpos from the reference and calls mj_forward (no physics).
``standing`` sweeps every StandCommand input from its lower to its upper limit
in turn, the way the paper's figure shows the extremes.
"""

from __future__ import annotations

import argparse
import logging
import os
import sys
import time
from pathlib import Path

import numpy as np

from puppet.control.commands import StandCommand
from puppet.robot import ROBOT
from puppet.control.rotations import se2_exp
from sim.reference.state import RefState

log = logging.getLogger(__name__)


def standing_timeline(rate: float, seconds_per_input: float = 2.0) -> tuple[np.ndarray, RefState]:
    """Sweep each StandCommand input default -> lower -> upper -> default."""
    from sim.reference.standing import StandingReference
    ref = StandingReference()
    lo, hi, default = StandCommand.lower(), StandCommand.upper(), StandCommand().to_array()
    n = int(seconds_per_input * rate)
    s = np.linspace(0, 1, n, endpoint=False)
    wave = np.interp(s, [0, 0.25, 0.75, 1.0], [0.0, -1.0, 1.0, 0.0])  # -1 lower, +1 upper
    cmds = []
    for i in range(len(default)):
        c = np.tile(default, (n, 1))
        c[:, i] = np.where(wave < 0, default[i] + wave * (default[i] - lo[i]),
                           default[i] + wave * (hi[i] - default[i]))
        cmds.append(c)
    cmd = np.concatenate(cmds)
    t = np.arange(len(cmd)) / rate
    return t, ref.evaluate(np.zeros((len(cmd), 3)), cmd)


def walking_timeline(rate: float, v: tuple[float, float, float], cycles: float
                     ) -> tuple[np.ndarray, RefState]:
    """Walk with a constant command; the path frame integrates the command."""
    from sim.reference.walking import WalkingReference
    walk = WalkingReference()
    cmd1 = np.array([[0, 0, 0, 0, *v]], dtype=float)
    f = walk.phase_rate(cmd1)[0]
    t = np.arange(int(cycles / f * rate)) / rate
    cmd = np.repeat(cmd1, len(t), axis=0)
    frame = se2_exp(cmd[:, 4:], t)
    state, _ = walk.evaluate(frame, np.mod(t * f, 1.0), cmd)
    return t, state


def motion_timeline(name: str, rate: float) -> tuple[np.ndarray, RefState]:
    from sim.reference.episodic import EpisodicMotion
    m = EpisodicMotion.load(name)
    t = np.arange(int(m.duration * rate) + 1) / rate
    return t, m.evaluate(np.zeros((len(t), 3)), np.clip(t / m.duration, 0, 1))


def plot(t: np.ndarray, state: RefState, path: Path | str, title: str) -> Path:
    """Joint trajectories (left leg, right leg, neck), torso position and contacts."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    names = ROBOT.joint_names
    fig, axes = plt.subplots(5, 1, figsize=(9, 11), sharex=True)
    groups = [("left leg", [i for i, n in enumerate(names) if n.startswith("left_")]),
              ("right leg", [i for i, n in enumerate(names) if n.startswith("right_")]),
              ("neck", list(ROBOT.indices("neck")))]
    for ax, (label, cols) in zip(axes, groups):
        for c in cols:
            ax.plot(t, state.q[:, c], label=names[c].replace("left_", "").replace("right_", ""))
        ax.set_ylabel(f"{label} [rad]")
        ax.legend(fontsize=7, ncol=5, loc="upper right")
        ax.grid(alpha=0.3)
    ax = axes[3]
    rel = state.torso_pos - state.torso_pos[:1]
    for k, lab in enumerate("xyz"):
        ax.plot(t, rel[:, k], label=f"torso {lab} - start")
    ax.set_ylabel("torso [m]")
    ax.legend(fontsize=7, ncol=3, loc="upper right")
    ax.grid(alpha=0.3)
    ax = axes[4]
    ax.fill_between(t, 1.1, 1.9, where=state.contact[:, 0], step="mid", color="tab:blue",
                    label="left contact")
    ax.fill_between(t, 0.1, 0.9, where=state.contact[:, 1], step="mid", color="tab:orange",
                    label="right contact")
    ax.set_yticks([0.5, 1.5], ["right", "left"])
    ax.set_xlabel("time [s]")
    ax.grid(alpha=0.3)
    fig.suptitle(title)
    fig.tight_layout()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return path


def plot_gait_speeds(speeds: list[float], path: Path | str, rate: float = 200.0) -> Path:
    """One figure comparing the walk at several forward speeds over two cycles: top view of
    the ankles and torso, left-leg joints, torso height and sway, contacts."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from puppet.model import load_model
    from sim.reference.checks import measure
    model = load_model()
    fig, axes = plt.subplots(len(speeds), 3, figsize=(14, 3.4 * len(speeds)))
    axes = np.atleast_2d(axes)
    names = ROBOT.joint_names
    for row, vx in zip(axes, speeds):
        t, state = walking_timeline(rate, (vx, 0.0, 0.0), 2.0)
        got = measure(model, state)
        ax = row[0]
        for side, colour in ((0, "tab:blue"), (1, "tab:orange")):
            c = state.contact[:, side]
            ax.plot(got.ankle[:, side, 0], got.ankle[:, side, 1], color=colour, lw=0.8)
            ax.plot(got.ankle[c, side, 0], got.ankle[c, side, 1], ".", color=colour, ms=3)
        ax.plot(state.torso_pos[:, 0], state.torso_pos[:, 1], "k", lw=1.2, label="torso")
        ax.plot(got.com[:, 0], got.com[:, 1], "g--", lw=1, label="CoM")
        ax.set_aspect("equal")
        ax.set_title(f"vx = {vx:.2f} m/s: top view (dots: stance)")
        ax.set_xlabel("x [m]")
        ax.set_ylabel("y [m]")
        ax.legend(fontsize=7)
        ax = row[1]
        for c in [i for i, n in enumerate(names) if n.startswith("left_")]:
            ax.plot(t, state.q[:, c], label=names[c][5:])
        ax.fill_between(t, -2.5, -2.3, where=~state.contact[:, 0], color="tab:blue", alpha=0.4,
                        step="mid", label="left swing")
        ax.set_title("left leg joints [rad]")
        ax.set_xlabel("time [s]")
        ax.legend(fontsize=7, ncol=3)
        ax = row[2]
        ax.plot(t, state.torso_pos[:, 2] - state.torso_pos[:, 2].mean(), label="torso bob z")
        ax.plot(t, got.com[:, 1], label="CoM y (sway)")
        ax.plot(t, got.head[:, 2] - got.head[:, 2].mean(), label="head bob z")
        ax.set_title("torso bob, CoM sway, head bob [m]")
        ax.set_xlabel("time [s]")
        ax.legend(fontsize=7)
    fig.tight_layout()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=80)
    plt.close(fig)
    return path


def _qpos(model, state: RefState) -> np.ndarray:
    from puppet.model import ModelIndex
    return state.qpos(model.qpos0, ModelIndex.of(model).qpos)


def render_video(t: np.ndarray, state: RefState, path: Path | str, fps: float = 30.0,
                 width: int = 640, height: int = 480) -> Path:
    """Kinematic playback into an MP4 with the project's renderer and video writer."""
    import mujoco

    from puppet.model import load_model
    from puppet.render import Renderer, VideoWriter
    model = load_model()
    data = mujoco.MjData(model)
    qpos = _qpos(model, state)
    frame_times = np.arange(0, t[-1] + 1e-9, 1.0 / fps)
    rows = np.clip(np.searchsorted(t, frame_times), 0, len(t) - 1)
    renderer = Renderer(model, width, height)
    try:
        with VideoWriter(path, fps) as video:
            for i in rows:
                data.qpos[:] = qpos[i]
                mujoco.mj_forward(model, data)
                video.append(renderer.frame(data))
    finally:
        renderer.close()
    return Path(path)


def view(t: np.ndarray, state: RefState) -> None:
    """Play in the interactive viewer in real time (needs a display)."""
    import mujoco
    import mujoco.viewer

    from puppet.model import load_model
    model = load_model()
    data = mujoco.MjData(model)
    qpos = _qpos(model, state)
    with mujoco.viewer.launch_passive(model, data) as v:
        start = time.monotonic()  # the viewer is a live tool, wall time is what it shows
        while v.is_running():
            i = min(np.searchsorted(t, (time.monotonic() - start) % t[-1]), len(t) - 1)
            data.qpos[:] = qpos[i]
            mujoco.mj_forward(model, data)
            v.sync()
            time.sleep(1 / 60)


def main(argv: list[str] | None = None) -> int:
    from sim.reference.episodic import available
    p = argparse.ArgumentParser(prog="python -m sim.reference.preview", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("reference", help="standing, walking or a motion id: " + ", ".join(available()))
    p.add_argument("--out", type=Path, help="write an MP4 video here")
    p.add_argument("--plot", type=Path, help="write a PNG of joint trajectories and contacts")
    p.add_argument("--view", action="store_true", help="open the interactive viewer")
    p.add_argument("--size", default="640x480", help="video size WIDTHxHEIGHT (default 640x480)")
    p.add_argument("--fps", type=float, default=30.0, help="video frames per second")
    p.add_argument("--vx", type=float, default=0.35, help="walking: forward speed, m/s")
    p.add_argument("--vy", type=float, default=0.0, help="walking: lateral speed, m/s")
    p.add_argument("--yaw-rate", type=float, default=0.0, help="walking: turning rate, rad/s")
    p.add_argument("--cycles", type=float, default=3.0, help="walking: gait cycles to show")
    p.add_argument("--rate", type=float, default=100.0, help="reference samples per second")
    p.add_argument("--speeds", type=str, help="walking: comma-separated forward speeds for a "
                   "comparison figure written to --plot (e.g. 0.2,0.45,0.7)")
    args = p.parse_args(argv)
    logging.basicConfig(level=logging.INFO, format="%(name)s: %(message)s")
    if args.reference == "standing":
        t, state = standing_timeline(args.rate)
        title = "standing: each input swept over its range"
    elif args.reference == "walking":
        v = (args.vx, args.vy, args.yaw_rate)
        t, state = walking_timeline(args.rate, v, args.cycles)
        title = f"walking: vx {v[0]:.2f} m/s, vy {v[1]:.2f} m/s, yaw rate {v[2]:.2f} rad/s"
    elif args.reference in available():
        t, state = motion_timeline(args.reference, args.rate)
        title = f"episodic: {args.reference}"
    else:
        p.error(f"unknown reference {args.reference!r}; valid: standing, walking, "
                + ", ".join(available()))
    if not (args.out or args.plot or args.view):
        p.error("nothing to do: give --out, --plot or --view")
    if args.plot and args.speeds and args.reference == "walking":
        speeds = [float(x) for x in args.speeds.split(",")]
        log.info("plot: %s", plot_gait_speeds(speeds, args.plot))
    elif args.plot:
        log.info("plot: %s", plot(t, state, args.plot, title))
    if args.out:
        try:
            width, height = (int(x) for x in args.size.lower().split("x"))
        except ValueError:
            p.error(f"--size {args.size!r}: expected WIDTHxHEIGHT, e.g. 640x480")
        log.info("video: %s", render_video(t, state, args.out, args.fps, width, height))
    if args.view:
        if not os.environ.get("DISPLAY") and sys.platform.startswith("linux"):
            p.error("--view needs a display (DISPLAY is not set)")
        view(t, state)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
