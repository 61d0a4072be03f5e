"""Timing of the reference look-ups that training calls every policy step.

    python bench/bench_reference.py [--n 1024]

Prints milliseconds per call (best of several repeats) for a batch of N environments:
standing (evaluated directly), walking (table look-up + neck IK), episodic (table
look-up), and the direct walking generator for comparison.
"""

from __future__ import annotations

import argparse
import timeit

import numpy as np

from puppet.control.commands import StandCommand, WalkCommand
from sim.reference.episodic import EpisodicMotion
from sim.reference.standing import StandingReference
from sim.reference.walking import WalkingReference, generate_direct


def best_ms(fn, number: int = 10, repeat: int = 5) -> float:
    return min(timeit.repeat(fn, number=number, repeat=repeat)) / number * 1e3


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__)
    p.add_argument("--n", type=int, default=1024, help="batch size (environments)")
    n = p.parse_args().n
    rng = np.random.default_rng(0)
    frame = rng.uniform(-1, 1, (n, 3))
    phase = rng.uniform(0, 1, n)
    stand = StandingReference()
    scmd = rng.uniform(StandCommand.lower(), StandCommand.upper(), (n, 8))
    walk = WalkingReference()
    wcmd = rng.uniform(WalkCommand.lower(), WalkCommand.upper(), (n, 7))
    jump = EpisodicMotion.load("jump", stand)
    print(f"batch N = {n}")
    print(f"standing.evaluate          {best_ms(lambda: stand.evaluate(frame, scmd)):8.2f} ms")
    walk_ms = best_ms(lambda: walk.evaluate(frame, phase, wcmd))
    print(f"walking.evaluate (table)   {walk_ms:8.2f} ms")
    print(f"episodic.evaluate (jump)   {best_ms(lambda: jump.evaluate(frame, phase)):8.2f} ms")
    direct = best_ms(lambda: generate_direct(walk.generator, frame, phase, wcmd), 1, 3)
    print(f"walking generator (direct) {direct:8.2f} ms")
    print(f"walking table: {walk.table.values.shape} = {walk.table.values.nbytes / 1e6:.0f} MB "
          "in memory")


if __name__ == "__main__":
    main()
