"""Seeded trials of motion stop under pushes: how often a frozen robot falls, per frozen gain.

    python -m sim.frozen_trials --gains 6 80 --trials 30 --hold 60

Each trial runs the evaluation's onboard loop (sim.evaluate) on the free-standing twin with
the chosen disturbances: the stand policy for ``--stand`` seconds, then motion stop held for
``--hold`` seconds (the 0.5 s of forced standing, then setpoints frozen at the gain under
test); with ``--resume``,
then "robot on" and ``--after`` seconds of standing again. A trial fails when the safety
detects a fall. Trial k uses seed ``first_seed + k`` for the twin and its pushes, so two
gains meet the same pushes. This measured the choice of ``SafetyConfig.frozen_gain``
(docs/reliability.md).
"""

from __future__ import annotations

import argparse
import logging
from dataclasses import dataclass
from pathlib import Path

from puppet.control.disturbance import SMALL
from puppet.onboard.loop import OnboardConfig
from puppet.onboard.safety import SafetyConfig
from puppet.reliability.falls import lean_direction, lean_xy
from puppet.robot import POLICY_DT
from puppet.transport.messages import PolicyMsg
from sim.evaluate import REPO, _fallen, _loop


@dataclass(frozen=True)
class Fall:
    seed: int
    t_s: float  # since the trial's start
    safety: str  # the state it fell from
    direction: str  # "forward", "backward", "left" or "right" of the path frame


def trial(policies: Path, seed: int, gain: float, *, stand_s: float = 3.0, hold_s: float = 60.0,
          after_s: float = 0.0, disturbances=SMALL) -> Fall | None:
    """One trial (see the module docstring); the fall, or None when the robot stood it out."""
    loop, port, _ = _loop(policies, seed, disturbances,
                          OnboardConfig(safety=SafetyConfig(frozen_gain=gain)))
    stop_at, resume_at = round(stand_s / POLICY_DT), round((stand_s + hold_s) / POLICY_DT)
    end = resume_at + (round(after_s / POLICY_DT) + 1 if after_s > 0 else 0)
    try:
        for k in range(end):
            # "robot on" is a rising edge: released during the stop, pressed once after it.
            port.send(PolicyMsg(mode="stand", motion_stop=stop_at <= k < resume_at, resume=k == resume_at))
            was = loop.safety.state
            loop.tick()
            if _fallen(loop):
                return Fall(seed, round((k + 1) * POLICY_DT, 2), was.value,
                            lean_direction(lean_xy(loop)))
        return None
    finally:
        loop.close()


def main(argv=None) -> None:
    p = argparse.ArgumentParser(prog="python -m sim.frozen_trials", description=__doc__.split("\n\n")[0])
    p.add_argument("--policies", type=Path, default=REPO / "policies",
                   help="policy folder with a stand policy (default policies/)")
    p.add_argument("--gains", type=float, nargs="+", default=[SafetyConfig().frozen_gain],
                   help="frozen gains to try (default: the safety's)")
    p.add_argument("--trials", type=int, default=30)
    p.add_argument("--first-seed", type=int, default=0)
    p.add_argument("--stand", type=float, default=3.0, help="seconds of standing before the stop")
    p.add_argument("--hold", type=float, default=60.0, help="seconds in motion stop")
    p.add_argument("--resume", type=float, default=0.0, metavar="AFTER",
                   help="then resume and stand this many seconds (default 0: no resume)")
    p.add_argument("--no-disturbances", action="store_true", help="no pushes (the default: the small ones)")
    a = p.parse_args(argv)
    if a.trials < 1 or a.stand < 0 or a.hold <= 0 or a.resume < 0 or min(a.gains) <= 0:
        p.error("--trials at least 1, --hold and --gains above 0, --stand and --resume at least 0")
    logging.getLogger("puppet").setLevel(logging.ERROR)  # not each trial's loading and transitions
    from puppet.policy import PolicyLibrary

    if "stand" not in PolicyLibrary.load(a.policies):
        p.error(f"{a.policies}: no stand policy")
    directions = ("backward", "forward", "left", "right")
    print("| frozen gain | trials | falls | falls by direction | seeds that fell |")
    print("| --- | --- | --- | --- | --- |")
    for gain in a.gains:
        falls = [f for seed in range(a.first_seed, a.first_seed + a.trials)
                 if (f := trial(a.policies, seed, gain, stand_s=a.stand, hold_s=a.hold, after_s=a.resume,
                                disturbances=() if a.no_disturbances else SMALL)) is not None]
        ways = ", ".join(f"{d} {sum(f.direction == d for f in falls)}" for d in directions)
        print(f"| {gain:g}x | {a.trials} | {len(falls)} | {ways} | "
              f"{' '.join(str(f.seed) for f in falls) or '-'} |", flush=True)


if __name__ == "__main__":
    main()
