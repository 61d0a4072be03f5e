"""``puppet soak --sim-hours H``: hours of random puppeteering on the twin, on the simulated clock.

One process, one ``SimClock``, the same parts as ``puppet play``: per 50 Hz
tick a ``RandomPuppeteer`` (puppet/reliability/puppeteer.py) makes the
operator's gamepad frame and screen presses, the animation engine and the
operator's ``Outbox`` turn them into protocol messages, and the onboard loop
(policies, switcher, safety, low-level control) receives them through a
``LocalPort`` and steps the MuJoCo twin, with the paper's disturbance table
(puppet/control/disturbance.py, all three categories; ``--disturbances small``
keeps the two small ones, the policy criterion's, and ``off`` none) pushing it.

A fall is counted, left on the ground for ``FALL_PAUSE_S``, then the robot is
"picked up": the twin is reset to the default pose and the onboard loop
restarts in its startup state, from which the puppeteer presses "robot on".

The report (JSON): falls (time, policy, safety state, activity, cause, the
torso's tilt and lean, the command, the pushes on or ended in the second
before; the last policy switch before it, how long before, and the torso's
tilt and lean on the tick of the switch, which tells a robot that was already
tipping when the switch came; how many came after a large torso push, how many within
``HANDOVER_S`` of a walk-to-stand switch and how many in motion stop), time per
reported policy, tracking error per policy (``puppet.show.report``), command
clamps (ticks on which the active policy's command was outside its trained
ranges, by field), requests never honoured, engine actions ignored, activity
counts, faults seen, and memory (resident set size, and Python allocations
with ``--tracemalloc``) sampled over the run. The target is one simulated hour
without a fall.
"""

from __future__ import annotations

import argparse
import json
import logging
import os
import time
import tracemalloc
from collections import Counter
from pathlib import Path
from typing import Callable

import numpy as np

from puppet.clock import SimClock
from puppet.control.commands import StandCommand, WalkCommand
from puppet.control.disturbance import ALL, SHORT_LARGE, SMALL, PushLog
from puppet.onboard.safety import SafetyState
from puppet.operator.outbox import Outbox
from puppet.operator.status import reported_mode
from puppet.reliability.falls import fall_context, posture
from puppet.reliability.puppeteer import RandomPuppeteer
from puppet.robot import POLICY_DT
from puppet.show.player import IgnoredActions, policy_summary
from puppet.show.report import ReportBuilder
from puppet.control.modes import FROZEN_FALL

log = logging.getLogger(__name__)

# --disturbances: the categories of the paper's table that push the twin.
DISTURBANCES = {"all": ALL, "small": SMALL, "off": ()}

DT = POLICY_DT
FALL_PAUSE_S = 2.0  # a fallen robot stays down this long before it is picked up
MOTION_STOP_STATES = (SafetyState.STOPPING.value, SafetyState.STOPPED.value)
HANDOVER_S = 2.0  # a fall this soon after a walk-to-stand switch is counted as the handover's
TARGET = "one simulated hour without a fall"


class ClampCounter:
    """Ticks on which the active policy's command lay outside its trained ranges, by field.

    The onboard switcher clamps such commands (``puppet.onboard.switcher.clamp_command``);
    this counts how often, from the commands it holds, without changing anything.
    """

    def __init__(self) -> None:
        self.ticks = 0  # ticks with a policy acting
        self.clamped_ticks = 0
        self.by_field: Counter[str] = Counter()

    def observe(self, loop) -> None:
        if not loop.safety.runs_policy:
            return
        sw = loop.switcher
        policy = loop.library.get(sw.mode)
        if policy is None or policy.kind not in ("perpetual", "periodic"):
            return
        self.ticks += 1
        raw, names = ((sw.stand_command, StandCommand.names()) if policy.kind == "perpetual"
                      else (sw.walk_command, WalkCommand.names()))
        lo, hi, _ = policy.metadata.command_bounds()
        out = ~np.isfinite(raw) | (raw < lo - 1e-9) | (raw > hi + 1e-9)
        if out.any():
            self.clamped_ticks += 1
            self.by_field.update(f"{policy.kind}.{n}" for n, o in zip(names, out) if o)

    def result(self) -> dict:
        return {"ticks_with_policy_command": self.ticks, "clamped_ticks": self.clamped_ticks,
                "fraction": round(self.clamped_ticks / self.ticks, 5) if self.ticks else 0.0,
                "by_field": dict(sorted(self.by_field.items()))}


def rss_mb() -> float | None:
    """This process's resident set size (MB), from /proc; None where there is none."""
    try:
        with open("/proc/self/statm") as f:
            return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE") / 2**20
    except (OSError, ValueError, IndexError):
        return None


class MemoryProbe:
    """RSS (and, when tracing, Python's allocated bytes) sampled at simulated times."""

    def __init__(self, trace: bool) -> None:
        self.trace = trace
        self.samples: list[dict] = []
        if trace and not tracemalloc.is_tracing():
            tracemalloc.start()
        self._baseline = tracemalloc.take_snapshot() if trace else None

    def sample(self, t: float) -> dict:
        s = {"t_min": round(t / 60.0, 2), "rss_mb": _r(rss_mb())}
        if self.trace:
            s["traced_mb"] = round(tracemalloc.get_traced_memory()[0] / 2**20, 3)
        self.samples.append(s)
        return s

    def result(self, hours: float) -> dict:
        """Growth from the first sample after warm-up (a tenth of the run) to the last."""
        out: dict = {"samples": self.samples[:: max(1, len(self.samples) // 60)] + self.samples[-1:]}
        if len(self.samples) >= 2:
            warm = self.samples[min(len(self.samples) - 2, max(1, len(self.samples) // 10))]
            last = self.samples[-1]
            span_h = max((last["t_min"] - warm["t_min"]) / 60.0, 1e-9)
            for k in ("rss_mb", "traced_mb"):
                if warm.get(k) is not None and last.get(k) is not None:
                    grow = last[k] - warm[k]
                    out[f"{k}_growth"] = round(grow, 3)
                    out[f"{k}_growth_per_hour"] = round(grow / span_h, 3)
            out["measured_from_min"] = warm["t_min"]
        if self.trace and self._baseline is not None:
            top = tracemalloc.take_snapshot().compare_to(self._baseline, "lineno")[:5]
            out["top_growth"] = [{"where": str(s.traceback[0]), "kb": round(s.size_diff / 1024, 1)}
                                 for s in top]
        return out


def _r(x: float | None) -> float | None:
    return None if x is None else round(x, 2)


def soak(hours: float, *, seed: int = 0, policies=None, mapping: str = "steamdeck",
         disturbances: str = "all", fixed_base: bool = False, progress: Callable[[str], None] | None = None,
         progress_every_s: float = 60.0, memory_every_s: float = 60.0,
         trace_memory: bool = False) -> dict:
    """Run the soak for ``hours`` of simulated time; returns the report (module docstring).

    ``policies``: a PolicyLibrary (default: policies/). ``disturbances``: a key of
    DISTURBANCES (all three categories, the two small ones, or none). ``fixed_base`` hangs
    the torso in the air (a check of the harness: nothing can fall). ``progress`` gets one
    line every ``progress_every_s`` simulated seconds and one per fall.
    """
    from puppet.animation.engine import AnimationEngine
    from puppet.animation.library import ClipLibrary
    from puppet.control.feet import FeetKinematics
    from puppet.input.mapping import load_mapping
    from puppet.model import load_model
    from puppet.onboard.loop import OnboardLoop
    from puppet.onboard.ports import LocalPort
    from puppet.onboard.twin import MujocoTwin
    from puppet.policy.library import PolicyLibrary

    if not hours > 0:
        raise ValueError(f"--sim-hours must be > 0, got {hours}")
    if disturbances not in DISTURBANCES:
        raise ValueError(f"--disturbances must be one of {', '.join(DISTURBANCES)}, got {disturbances!r}")
    say = progress or (lambda line: None)
    library = policies if policies is not None else PolicyLibrary.load()
    button_map = load_mapping(mapping)
    model = load_model()  # the engine's and the feet's kinematics need the free base
    feet = FeetKinematics(model)
    clock = SimClock()
    port = LocalPort(clock, keep=2)
    cats = DISTURBANCES[disturbances]
    twin = MujocoTwin(load_model(fixed_base=True) if fixed_base else model, seed=seed,
                      disturbances=cats)

    def new_loop() -> OnboardLoop:
        return OnboardLoop(twin, library, port, clock, feet=feet)

    loop = new_loop()
    pushes = PushLog(twin.disturbances)
    engine = AnimationEngine(button_map, ClipLibrary.load(), model=model)
    outbox = Outbox()
    puppeteer = RandomPuppeteer(button_map, np.random.default_rng(seed))
    builder, ignored, clamps = ReportBuilder(), IgnoredActions(), ClampCounter()
    memory = MemoryProbe(trace_memory)
    per_policy: Counter[str] = Counter()
    falls: list[dict] = []
    fallen_at: float | None = None
    last_switch: dict | None = None  # time, from, to, and the posture just after the switch
    walk_to_stand = 0
    ticks = int(round(hours * 3600.0 / DT))
    wall0 = time.perf_counter()
    next_progress, next_memory = progress_every_s, 0.0
    try:
        for k in range(ticks):
            t = k * DT
            state = loop.last_state_msg
            policy = state.policy if state is not None else None
            frame, buttons = puppeteer.step(t, policy)
            out = engine.tick(frame, t, reported_mode(policy))
            sent = outbox.step(out, buttons, now=t, policy=policy,
                               q=state.q if state is not None else None)
            for msg in sent.all():  # policy, show and audio messages
                port.send(msg)
            ignored.add(t, out.diagnostics.ignored)
            mode, safety = loop.switcher.mode, loop.safety.state
            loop.tick()
            if loop.switcher.mode != mode:
                last_switch = {"t": t, "from": mode, "to": loop.switcher.mode, **posture(loop)}
                walk_to_stand += (mode, loop.switcher.mode) == ("walk", "stand")
            pushes.sample(t + DT)
            state = loop.last_state_msg
            builder.observe(t, state, out.requests)
            per_policy[state.policy] += 1
            clamps.observe(loop)
            if state.policy == FROZEN_FALL and fallen_at is None:
                fallen_at = t
                was = loop.switcher.mode  # the policy acting when it fell
                context = fall_context(loop, pushes, t + DT)
                del context["t"], context["mode"]  # the fall's own t_s and policy
                switch = None if last_switch is None else {
                    "s_before": round(t - last_switch["t"], 2),
                    **{k: v for k, v in last_switch.items() if k != "t"}}
                falls.append({"t_s": round(t, 2), "policy": was, "safety": safety.value,
                              "activity": puppeteer.activity, **context, "last_switch": switch})
                large = [q for q in context["pushes"] if q["category"] == SHORT_LARGE.name]
                say(f"{t / 60:8.2f} min  FALL during {was} ({puppeteer.activity}, {safety.value})"
                    + (f" after a {large[0]['force_n']:.0f} N torso push" if large else "")
                    + (f", {switch['s_before']:.2f} s after {switch['from']} -> {switch['to']}"
                       f" (torso tilt {switch['tilt_rad']:.2f} rad then)" if switch else ""))
            elif fallen_at is not None and t - fallen_at >= FALL_PAUSE_S:
                fallen_at = None  # pick the robot up: default pose, onboard restarted
                twin.reset()
                loop.close()
                loop = new_loop()
                last_switch = None
            if t >= next_memory:
                memory.sample(t)
                next_memory += memory_every_s
            if t >= next_progress:
                next_progress += progress_every_s
                wall = time.perf_counter() - wall0
                say(f"{t / 60:8.2f} / {hours * 60:.1f} min  {t / max(wall, 1e-9):5.1f}x real time  "
                    f"falls {len(falls)}  policy {state.policy}  "
                    f"rss {memory.samples[-1]['rss_mb']} MB")
        memory.sample(ticks * DT)
    finally:
        loop.close()
    wall = time.perf_counter() - wall0
    sim = ticks * DT
    telemetry = builder.result()
    return {
        "sim_hours": round(sim / 3600.0, 4), "seed": seed, "mapping": button_map.name,
        "disturbances": [c.name for c in cats], "fixed_base": fixed_base, "wall_s": round(wall, 2),
        "speed_sim_per_wall": round(sim / max(wall, 1e-9), 2), "ticks": ticks,
        "policies": policy_summary(library),
        "target": TARGET,
        "target_met": not falls and sim >= 3600.0 - 1e-6,
        "falls": falls,
        "falls_per_hour": round(len(falls) / (sim / 3600.0), 3),
        # Falls with a large (90-150 N) torso push on or ended within PushLog.RECENT_S before.
        "falls_after_large_push": sum(any(q["category"] == SHORT_LARGE.name for q in f["pushes"])
                                      for f in falls),
        # Falls whose last policy switch was from walking to standing, within HANDOVER_S.
        "falls_after_walk_to_stand": sum(_after_handover(f) for f in falls),
        "walk_to_stand_switches": walk_to_stand,
        # Falls of a robot in motion stop: standing for it, or frozen with high gains.
        "falls_in_motion_stop": sum(f["safety"] in MOTION_STOP_STATES for f in falls),
        "time_per_policy_s": {p: round(n * DT, 2) for p, n in per_policy.most_common()},
        "tracking_error_rad": telemetry["tracking_error_rad"],
        "command_clamps": clamps.result(),
        "command_latency_s": telemetry["command_latency_s"],
        "unhonoured_requests": {"count": len(telemetry["unhonoured_requests"]),
                                "first": telemetry["unhonoured_requests"][:20]},
        "engine_ignored_actions": ignored.result(),
        "activities": dict(puppeteer.activities.most_common()),
        "policy_switches": len(telemetry["policy_timeline"]),
        "faults_seen": telemetry["faults_seen"],
        "memory": memory.result(hours),
    }


def _after_handover(fall: dict) -> bool:
    switch = fall["last_switch"]
    return (switch is not None and (switch["from"], switch["to"]) == ("walk", "stand")
            and switch["s_before"] <= HANDOVER_S)


# -- CLI ------------------------------------------------------------------------------------
def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--sim-hours", type=float, default=1.0,
                   help="simulated hours to run (default 1)")
    p.add_argument("--seed", type=int, default=0, help="seed of the puppeteer, twin and pushes")
    p.add_argument("--policies", type=Path, help="policy folder (default policies/)")
    p.add_argument("--mapping", "--map", dest="map", default="steamdeck", help="gamepad button map (default steamdeck)")
    p.add_argument("--disturbances", choices=list(DISTURBANCES), default="all",
                   help="the paper's disturbance table: all three categories (default), the two "
                        "small ones (the policy criterion's) or off")
    p.add_argument("--no-disturbances", dest="disturbances", action="store_const", const="off",
                   help="the same as --disturbances off")
    p.add_argument("--fixed-base", action="store_true",
                   help="hang the twin's torso in the air (checks the harness; nothing falls)")
    p.add_argument("--out", type=Path, default=Path("out") / "soak",
                   help="folder for report.json (default out/soak)")
    p.add_argument("--report", type=Path, help="report path (default OUT/report.json)")
    p.add_argument("--progress-every", type=float, default=1.0, metavar="MIN",
                   help="simulated minutes between progress lines (default 1)")
    p.add_argument("--tracemalloc", action="store_true",
                   help="also trace Python allocations (slower) and list the top growth")
    p.add_argument("--fail-on-fall", action="store_true", help="exit with 3 if the robot fell")


def run(args: argparse.Namespace) -> int:
    from puppet.policy.library import PolicyLibrary

    library = PolicyLibrary.load(args.policies) if args.policies else PolicyLibrary.load()
    say = lambda line: print(line, flush=True)  # noqa: E731 - progress goes to stdout
    say(f"soak: {args.sim_hours} simulated hours, seed {args.seed}, map {args.map}, "
        f"policies {', '.join(library.modes) or 'none'}, disturbances {args.disturbances}")
    try:
        report = soak(args.sim_hours, seed=args.seed, policies=library, mapping=args.map,
                      disturbances=args.disturbances, fixed_base=args.fixed_base,
                      progress=say,
                      progress_every_s=60.0 * args.progress_every,
                      trace_memory=args.tracemalloc)
    except ValueError as e:
        log.error("%s", e)
        return 2
    path = args.report or args.out / "report.json"
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(report, indent=2) + "\n")
    mem = report["memory"]
    say(f"done: {report['sim_hours']} h simulated in {report['wall_s']} s wall "
        f"({report['speed_sim_per_wall']}x), falls {len(report['falls'])} "
        f"({report['falls_after_large_push']} after a large push, {report['falls_after_walk_to_stand']} "
        f"within {HANDOVER_S:.0f} s of a walk-to-stand switch, "
        f"{report['falls_in_motion_stop']} in motion stop), clamped ticks "
        f"{report['command_clamps']['clamped_ticks']}, rss growth "
        f"{mem.get('rss_mb_growth')} MB; report {path}")
    if report["policies"]["missing"]:
        say(f"missing policies: {', '.join(report['policies']['missing'])}")
    return 3 if args.fail_on_fall and report["falls"] else 0
