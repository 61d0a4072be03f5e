"""``puppet twin``: the digital twin on its own, without policies.

The drives hold a target pose through the real low-level path (first-order
hold, 37.5 Hz filter, setpoint clipping, actuator model at 600 Hz) while the
show functions cycle. With ``--fixed-base`` the torso hangs in the air and
every joint sweeps through part of its range; free-standing, PD alone holds
the nominal pose (without a policy the robot sags and sits down; see README).
"""

from __future__ import annotations

import argparse
import logging
import os
import time

import numpy as np

from puppet.clock import RealClock, SimClock
from puppet.control.commands import ShowCommand
from puppet.control.lowlevel import LowLevelController
from puppet.model import load_model
from puppet.robot import POLICY_RATE_HZ, ROBOT, SUBSTEPS

log = logging.getLogger(__name__)


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--render", metavar="OUT.mp4", help="render offscreen to this video instead of the viewer")
    p.add_argument("--still", metavar="OUT.png", help="render one image (the last frame) to this file")
    p.add_argument("--seconds", type=float, default=5.0, help="simulated duration (default 5)")
    p.add_argument("--fixed-base", action="store_true", help="hang the torso in the air and sweep the joints")
    p.add_argument("--fps", type=float, default=30.0)
    p.add_argument("--width", type=int, default=640)
    p.add_argument("--height", type=int, default=480)
    p.add_argument("--seed", type=int, default=0)


def demo_target(t: float, fixed_base: bool) -> np.ndarray:
    """Joint targets at time t: nominal, plus (fixed base) a sweep of every joint."""
    target = ROBOT.nominal.copy()
    if fixed_base:
        span = 0.5 * (ROBOT.upper - ROBOT.lower)
        centre = 0.5 * (ROBOT.upper + ROBOT.lower)
        phase = 2 * np.pi * (0.25 * t + np.arange(ROBOT.num_joints) / ROBOT.num_joints)
        blend = min(t / 1.0, 1.0)  # ease in from nominal over the first second
        sweep = centre + 0.6 * span * np.sin(phase)
        target = (1 - blend) * target + blend * sweep
    return target


def demo_show(t: float) -> ShowCommand:
    """Antennas swaying, eyes blinking every 3 s and changing colour, the lamp pulsing."""
    blink = 0.0 if (t % 3.0) < 0.12 else 1.0
    hue = 0.5 + 0.5 * np.sin(0.7 * t)
    return ShowCommand(
        left_antenna=0.5 * np.sin(1.3 * t), right_antenna=0.5 * np.sin(1.3 * t + 1.0),
        left_eye_r=hue, left_eye_g=0.8, left_eye_b=1 - hue,
        right_eye_r=hue, right_eye_g=0.8, right_eye_b=1 - hue,
        left_eye_radius=blink, right_eye_radius=blink, lamp=0.5 + 0.5 * np.sin(2.0 * t))


class TwinDemo:
    """Steps the twin at the policy rate with the demo's targets."""

    def __init__(self, fixed_base: bool = False, seed: int = 0):
        from puppet.onboard.twin import MujocoTwin

        self.fixed_base = fixed_base
        self.twin = MujocoTwin(load_model(fixed_base=fixed_base), seed=seed)
        self.lowlevel = LowLevelController(1)
        self.lowlevel.reset(self.twin.read_state().q)

    def tick(self) -> None:
        t = self.twin.time
        self.lowlevel.set_target(demo_target(t, self.fixed_base)[None])
        self.twin.apply_show(demo_show(t))
        for _ in range(SUBSTEPS):
            q = self.twin.read_joint_positions()
            self.twin.write_setpoints(self.lowlevel.setpoint(q[None])[0])
            self.twin.step()


def run(args: argparse.Namespace) -> int:
    demo = TwinDemo(args.fixed_base, args.seed)
    if args.render or args.still:
        return _render(demo, args)
    if not os.environ.get("DISPLAY") and not os.environ.get("WAYLAND_DISPLAY"):
        log.error("no display: use --render OUT.mp4 (and --seconds S) or --still OUT.png")
        return 2
    import mujoco.viewer

    clock = RealClock()
    with mujoco.viewer.launch_passive(demo.twin.model, demo.twin.data) as viewer:
        while viewer.is_running() and demo.twin.time < args.seconds:
            demo.tick()
            viewer.sync()
            clock.sleep_until(demo.twin.time)
    return 0


def _render(demo: TwinDemo, args: argparse.Namespace) -> int:
    from puppet.render import Renderer, VideoWriter, save_still

    renderer = Renderer(demo.twin.model, args.width, args.height)
    clock = SimClock()
    ticks = int(round(args.seconds * POLICY_RATE_HZ))
    every = max(1, int(round(POLICY_RATE_HZ / args.fps)))
    writer = VideoWriter(args.render, POLICY_RATE_HZ / every) if args.render else None
    start = time.perf_counter()
    frame = renderer.frame(demo.twin.data)
    for i in range(ticks):
        demo.tick()
        clock.sleep_until(demo.twin.time)
        if writer and i % every == 0:
            frame = renderer.frame(demo.twin.data)
            writer.append(frame)
        if (i + 1) % int(POLICY_RATE_HZ) == 0:
            log.info("simulated %.0f / %.0f s", (i + 1) / POLICY_RATE_HZ, args.seconds)
    if writer:
        writer.close()
        log.info("wrote %s (%d frames, %.1f s wall)", writer.path, writer.frames, time.perf_counter() - start)
    if args.still:
        save_still(renderer.frame(demo.twin.data), args.still)
        log.info("wrote %s", args.still)
    renderer.close()
    return 0
