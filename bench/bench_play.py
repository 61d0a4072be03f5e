"""Benchmark: ``puppet play`` speed (simulated seconds per wall second) on a show.

    python bench/bench_play.py [SHOW] [--policies DIR] [--repeat N] [--video]

Plays the show headless in-process (engine + onboard loop + twin on a
SimClock, telemetry log on, as ``puppet play`` runs it) and prints one JSON
line: simulated duration, wall time and speed per run, and the best speed.
The policies are the README main command's (policies/preliminary): with
policies/ alone there is no standing policy and the robot stays frozen, which
would time a show that never moves.
"""

from __future__ import annotations

import argparse
import json
import logging
import platform
import tempfile
from pathlib import Path

from puppet.policy import PolicyLibrary
from puppet.policy.library import DEFAULT_DIR
from puppet.show.format import load_show
from puppet.show.player import play

MAIN_POLICIES = DEFAULT_DIR / "preliminary"


def measure(quick: bool = False) -> list:
    """`puppet play` speed on the demo show, simulated seconds per wall second (bench/run.py)."""
    from metric import Metric

    logging.basicConfig(level=logging.ERROR)
    show = load_show("demo")
    with tempfile.TemporaryDirectory() as tmp:
        report = play(show, policies=PolicyLibrary.load(MAIN_POLICIES), telemetry=Path(tmp) / "t.jsonl")
    return [Metric("play speed, demo show (headless, telemetry on)", report["speed_sim_per_wall"],
                   "x real time", better="higher",
                   note=f"{report['duration_s']:.0f} s show in {report['wall_s']:.1f} s; "
                        f"policies: {', '.join(report['policies']['available']) or 'none'}")]


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("show", nargs="?", default="demo")
    p.add_argument("--policies", type=Path, default=MAIN_POLICIES)
    p.add_argument("--repeat", type=int, default=1)
    p.add_argument("--video", action="store_true", help="also render a 640x480 MP4 at 25 fps")
    args = p.parse_args()
    logging.basicConfig(level=logging.ERROR)
    show = load_show(args.show)
    runs = []
    with tempfile.TemporaryDirectory() as tmp:
        for i in range(args.repeat):
            report = play(show, policies=PolicyLibrary.load(args.policies), telemetry=Path(tmp) / "t.jsonl",
                          video=Path(tmp) / "v.mp4" if args.video else None)
            runs.append({"sim_s": report["duration_s"], "wall_s": report["wall_s"],
                         "speed": report["speed_sim_per_wall"]})
    print(json.dumps({"bench": "play", "show": show.name, "video": args.video,
                      "policies": report["policies"]["available"], "runs": runs,
                      "best_speed": max(r["speed"] for r in runs),
                      "machine": platform.processor() or platform.machine()}))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
