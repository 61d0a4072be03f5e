"""Link statistics of one receiver: rate, latency, drops by reason, time since the last message.

Pure bookkeeping on times handed in by the caller (nothing reads a clock
here), safe to call from Zenoh's callback threads. Latency is the arrival
time minus the sender's ``t``; it is meaningful only when both clocks share
an epoch (same machine, or NTP-synchronised machines).
"""

from __future__ import annotations

import threading
from collections import Counter, deque
from dataclasses import dataclass, field


@dataclass(frozen=True)
class LinkSnapshot:
    """LinkStats at one instant. Times in seconds, latencies in milliseconds."""

    received: int  # valid messages, all time
    rate_hz: float  # valid messages per second over the window
    latency_ms_mean: float | None  # over the window (None when empty)
    latency_ms_max: float | None
    since_last_s: float | None  # time since the last valid message (None: never)
    drops: dict[str, int] = field(default_factory=dict)  # reason -> count, all time
    flags: dict[str, int] = field(default_factory=dict)  # flagged field -> count, all time

    @property
    def dropped(self) -> int:
        return sum(self.drops.values())

    def to_dict(self) -> dict:
        """The JSON form used in telemetry (``state.link``)."""
        return {"received": self.received, "rate_hz": self.rate_hz,
                "latency_ms_mean": self.latency_ms_mean, "latency_ms_max": self.latency_ms_max,
                "since_last_s": self.since_last_s, "drops": dict(self.drops),
                "flags": dict(self.flags)}


class LinkStats:
    """Counts valid and dropped messages; ``window_s`` is the rate/latency averaging window."""

    def __init__(self, window_s: float = 1.0) -> None:
        if window_s <= 0:
            raise ValueError(f"window_s must be > 0, got {window_s}")
        self.window_s = window_s
        self._lock = threading.Lock()
        self._recent: deque[tuple[float, float]] = deque()  # (arrival, latency_s)
        self._received = 0
        self._last: float | None = None
        self._last_by_type: dict[str, float] = {}
        self._drops: Counter[str] = Counter()
        self._flags: Counter[str] = Counter()

    def record(self, arrival: float, sent: float, flags: tuple[str, ...] = (),
               msg_type: str = "") -> None:
        """A valid message of ``msg_type`` that arrived at ``arrival``, stamped ``sent``."""
        with self._lock:
            self._received += 1
            self._last = arrival if self._last is None else max(self._last, arrival)
            prev = self._last_by_type.get(msg_type)
            self._last_by_type[msg_type] = arrival if prev is None else max(prev, arrival)
            self._recent.append((arrival, arrival - sent))
            self._flags.update(flags)
            self._trim(arrival)

    def drop(self, reason: str) -> None:
        with self._lock:
            self._drops[reason] += 1

    def since_last(self, now: float, *msg_types: str) -> float | None:
        """Seconds since the last valid message of any of ``msg_types`` (all types when none
        given); None when there has been none."""
        with self._lock:
            if msg_types:
                times = [self._last_by_type[t] for t in msg_types if t in self._last_by_type]
                last = max(times) if times else None
            else:
                last = self._last
        return None if last is None else max(0.0, now - last)

    def _trim(self, now: float) -> None:
        while self._recent and self._recent[0][0] <= now - self.window_s:
            self._recent.popleft()

    def snapshot(self, now: float) -> LinkSnapshot:
        with self._lock:
            self._trim(now)
            lat = [x for _, x in self._recent]
            return LinkSnapshot(
                received=self._received,
                rate_hz=len(lat) / self.window_s,
                latency_ms_mean=1e3 * sum(lat) / len(lat) if lat else None,
                latency_ms_max=1e3 * max(lat) if lat else None,
                since_last_s=None if self._last is None else max(0.0, now - self._last),
                drops=dict(self._drops), flags=dict(self._flags))
