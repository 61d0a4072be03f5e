"""Injected time. Nothing in the engine, the onboard loop or the twin reads the wall clock
directly: they are handed a Clock, so headless runs are deterministic and can run faster
than real time."""

from __future__ import annotations

import time
from typing import Protocol


class Clock(Protocol):
    def now(self) -> float:
        """Seconds since the clock started."""

    def sleep_until(self, t: float) -> None:
        """Return once ``now() >= t`` (immediately for a simulated clock, which jumps to t)."""


class RealClock:
    """Wall time from a monotonic source."""

    def __init__(self) -> None:
        self._start = time.monotonic()

    def now(self) -> float:
        return time.monotonic() - self._start

    def sleep_until(self, t: float) -> None:
        # Sleep most of the way, then spin briefly: time.sleep alone overshoots by ~0.1-1 ms.
        while True:
            remaining = t - self.now()
            if remaining <= 0:
                return
            if remaining > 0.002:
                time.sleep(remaining - 0.0015)


class SimClock:
    """Simulated time that advances only when asked: as fast as possible."""

    def __init__(self, start: float = 0.0) -> None:
        self._t = start

    def now(self) -> float:
        return self._t

    def sleep_until(self, t: float) -> None:
        self._t = max(self._t, t)
