"""Jitter of the real-time 50 Hz loop: how late each tick starts (target p99 under 1 ms).

    python bench/bench_loop.py [--seconds 10]

Paces an empty 50 Hz loop the way the onboard and operator loops do, with
``RealClock.sleep_until(start + k * 20 ms)``, and records each tick's lateness
(wake time minus its due time). The baseline, in the same run, is the plain
``time.sleep(remaining)`` pacing without the final spin. Both run in this process
on the shared machine, so other load shows up as lateness, as it would on the robot.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from puppet.robot import POLICY_DT
from puppet.clock import RealClock

DT = POLICY_DT  # s, the 50 Hz policy period


def lateness_ms(seconds: float, spin: bool) -> np.ndarray:
    """Per-tick lateness (ms) of a ``seconds`` long 50 Hz loop."""
    clock = RealClock()
    start = clock.now()
    late = []
    for k in range(1, int(seconds / DT) + 1):
        due = start + k * DT
        if spin:
            clock.sleep_until(due)
        else:
            time.sleep(max(0.0, due - clock.now()))
        late.append(clock.now() - due)
    return np.array(late) * 1e3


def stats(late: np.ndarray) -> tuple[float, float, float]:
    return float(np.percentile(late, 50)), float(np.percentile(late, 99)), float(late.max())


def measure(quick: bool = False) -> list:
    """Lateness p50 / p99 / max of RealClock pacing against plain sleep (for bench/run.py)."""
    from metric import Metric

    seconds = 4.0 if quick else 10.0
    plain = stats(lateness_ms(seconds, spin=False))
    paced = stats(lateness_ms(seconds, spin=True))
    n = f"{int(seconds / DT)} ticks"
    return [Metric(f"50 Hz loop lateness {q}", v, "ms", baseline=b, baseline_name="time.sleep only",
                   target=1.0 if q == "p99" else None, note=n if q == "p50" else "")
            for q, v, b in zip(("p50", "p99", "max"), paced, plain)]


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--seconds", type=float, default=10.0)
    a = p.parse_args()
    for name, spin in (("time.sleep only (baseline)", False), ("RealClock.sleep_until", True)):
        p50, p99, worst = stats(lateness_ms(a.seconds, spin))
        print(f"{name:28s} lateness p50 {p50:.3f} ms, p99 {p99:.3f} ms, max {worst:.3f} ms")


if __name__ == "__main__":
    main()
