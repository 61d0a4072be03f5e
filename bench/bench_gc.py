"""Garbage-collection pauses in the onboard process: a full collection before and after
``puppet.realtime.freeze_startup_heap``.

    python bench/bench_gc.py

A fresh interpreter builds what ``puppet onboard`` builds (the twin, the policies in
policies/preliminary, the loop; no torch), runs 2 s of loop time on the simulated clock,
and times ``gc.collect()`` (best of 5) over that heap, then again once the heap is
frozen. The unfrozen time is the baseline: the pause the 50 Hz loop would take whenever
the collector decided on a full collection.
"""

from __future__ import annotations

import argparse
import gc
import json
import logging
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
POLICIES = ROOT / "policies" / "preliminary"


def _collection_ms(repeats: int = 5) -> float:
    best = float("inf")
    for _ in range(repeats):
        start = time.perf_counter()
        gc.collect()
        best = min(best, time.perf_counter() - start)
    return best * 1e3


def probe() -> dict:
    """In this interpreter: build the onboard heap, time full collections unfrozen and frozen."""
    logging.disable(logging.WARNING)  # the library names the modes it lacks; not news here
    from puppet.clock import SimClock
    from puppet.control.feet import FeetKinematics
    from puppet.model import load_model
    from puppet.onboard.loop import OnboardLoop
    from puppet.onboard.ports import LocalPort
    from puppet.onboard.twin import MujocoTwin
    from puppet.policy.library import PolicyLibrary
    from puppet.realtime import freeze_startup_heap

    clock = SimClock()
    loop = OnboardLoop(MujocoTwin(load_model(), seed=0), PolicyLibrary.load(POLICIES),
                       LocalPort(clock), clock, feet=FeetKinematics())
    loop.run(2.0)
    objects = len(gc.get_objects())
    whole = _collection_ms()
    freeze_startup_heap()
    return {"objects": objects, "unfrozen_ms": whole, "frozen_ms": _collection_ms()}


def run_probe() -> dict:
    out = subprocess.run([sys.executable, __file__, "--probe"], capture_output=True, text=True,
                         check=True, cwd=ROOT)
    return json.loads(out.stdout.strip().splitlines()[-1])


def measure(quick: bool = False) -> list:
    """A full collection over the onboard heap, frozen against not (for bench/run.py)."""
    from metric import Metric

    r = run_probe()
    return [Metric("full garbage collection, onboard heap frozen", r["frozen_ms"], "ms",
                   baseline=r["unfrozen_ms"], baseline_name="startup heap not frozen",
                   note=f"{r['objects']} objects, best of 5")]


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--probe", action="store_true", help=argparse.SUPPRESS)
    a = p.parse_args()
    if a.probe:
        print(json.dumps(probe()))
        return
    r = run_probe()
    print(f"full collection over the onboard heap ({r['objects']} objects): "
          f"{r['unfrozen_ms']:.2f} ms, frozen {r['frozen_ms']:.3f} ms")


if __name__ == "__main__":
    main()
