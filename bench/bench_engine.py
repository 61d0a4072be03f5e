"""Benchmark: the animation engine's tick cost (target: well under 50 us).

Run: python bench/bench_engine.py [--ticks N]. Prints the median, mean and 99th
percentile per scenario. Timing uses the wall clock here only; the engine
itself never reads it.
"""

from __future__ import annotations

import argparse
import statistics
import time

from puppet.robot import POLICY_DT
from puppet.animation.engine import AnimationEngine
from puppet.animation.library import ClipLibrary
from puppet.input.frame import InputFrame
from puppet.input.mapping import load_mapping

DT = POLICY_DT


def scenario(engine: AnimationEngine, mode: str, axes: dict[str, float], trigger: str | None,
             ticks: int, batch: int = 50) -> tuple[list[float], list[float]]:
    """Per-tick costs and per-batch mean costs (s). The best batch mean is the cost without
    preemption by other processes on a shared machine."""
    engine.reset()
    costs, batches = [], []
    frames = []
    for k in range(ticks):
        paddles = frozenset({trigger}) if trigger and k % 150 == 0 else frozenset()
        frames.append(InputFrame(k * DT, axes, frozenset(), paddles))
    for k0 in range(0, ticks, batch):
        start_batch = time.perf_counter()
        for frame in frames[k0:k0 + batch]:
            start = time.perf_counter()
            engine.tick(frame, frame.t, mode)
            costs.append(time.perf_counter() - start)
        batches.append((time.perf_counter() - start_batch) / batch)
    return costs[batch:], batches[1:]  # skip warm-up


STICKS = {"leftx": 0.4, "lefty": 0.6, "rightx": -0.8, "righty": 0.3, "lefttrigger": 0.2}
CASES = (  # name, mode, axes, paddle triggered every 150 ticks
    ("stand, idle (background only)", "stand", {}, None),
    ("stand, sticks + triggered clips", "stand", STICKS, "paddle1"),
    ("walk, sticks + triggered clips", "walk", STICKS, "paddle2"),
)


def measure(quick: bool = False) -> list:
    """Engine tick median and p99 per scenario (for bench/run.py); target median < 50 us."""
    from metric import Metric

    engine = AnimationEngine(load_mapping("steamdeck"), ClipLibrary.load())
    out = []
    for name, mode, axes, trigger in CASES:
        costs, batches = scenario(engine, mode, axes, trigger, 1000 if quick else 5000)
        us = sorted(c * 1e6 for c in costs)
        out += [Metric(f"engine tick p50, {name}", statistics.median(us), "us", target=50.0),
                Metric(f"engine tick p99, {name}", us[int(0.99 * (len(us) - 1))], "us",
                       note=f"best 50-tick mean {min(batches) * 1e6:.1f} us")]
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--ticks", type=int, default=5000)
    args = parser.parse_args()
    engine = AnimationEngine(load_mapping("steamdeck"), ClipLibrary.load())
    print(f"engine tick cost over {args.ticks} ticks (us): median / mean / p99 / best 50-tick mean")
    for name, mode, axes, trigger in CASES:
        costs, batches = scenario(engine, mode, axes, trigger, args.ticks)
        us = sorted(c * 1e6 for c in costs)
        p99 = us[int(0.99 * (len(us) - 1))]
        print(f"  {name:34s} {statistics.median(us):7.1f} / {statistics.fmean(us):7.1f} / "
              f"{p99:7.1f} / {min(batches) * 1e6:7.1f}")


if __name__ == "__main__":
    main()
