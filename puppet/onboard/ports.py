"""How the onboard loop talks to its operator: a small port interface and its two adapters.

A port hands the loop the operator's messages (the typed messages of
``puppet.transport.messages``, already validated) and takes the loop's
telemetry. ``LocalPort`` is in-process (the show player runs engine + loop +
twin in one process, tests drive the loop directly); ``ZenohPort`` wraps a
transport ``Link`` (signed, validated Zenoh messages on the robot's keys).
"""

from __future__ import annotations

import threading
import time
from collections import deque
from typing import Callable, Protocol

from puppet.clock import Clock
from puppet.transport.link import Inbox, Link
from puppet.transport.messages import Message, StateMsg
from puppet.transport.stats import LinkStats


class Port(Protocol):
    """Three methods; the loop calls them once per 50 Hz tick."""

    def poll(self) -> list[Message]:
        """Operator messages that arrived since the last poll, oldest first."""

    def put(self, msg: Message) -> Message:
        """Send one onboard message (state telemetry, heartbeat)."""

    def link(self) -> dict:
        """Link statistics for telemetry (``LinkSnapshot.to_dict()``)."""


class LocalPort:
    """In-process port. ``send(msg)`` from the commanding side; telemetry lands in
    ``sent`` (the latest ``keep`` messages) and goes to ``on_put`` when given."""

    def __init__(self, clock: Clock, keep: int = 1000,
                 on_put: Callable[[Message], None] | None = None):
        self.clock = clock
        self.stats = LinkStats()
        self.sent: deque[Message] = deque(maxlen=keep)
        self.on_put = on_put
        self._queue: list[Message] = []
        self._lock = threading.Lock()
        self._seq = 0

    def send(self, msg: Message) -> None:
        """Deliver ``msg`` to the loop (it arrives at the loop's next poll)."""
        with self._lock:
            self._queue.append(msg)

    def poll(self) -> list[Message]:
        with self._lock:
            out, self._queue = self._queue, []
        now = self.clock.now()
        for msg in out:
            self.stats.record(now, now, msg.flags, msg.TYPE)
        return out

    def put(self, msg: Message) -> Message:
        self.sent.append(msg)
        if self.on_put is not None:
            self.on_put(msg)
        return msg

    def link(self) -> dict:
        return self.stats.snapshot(self.clock.now()).to_dict()

    def states(self) -> list[StateMsg]:
        return [m for m in self.sent if isinstance(m, StateMsg)]


class ZenohPort:
    """The loop's port over a transport Link (role ``onboard``) and its Inbox."""

    def __init__(self, link: Link, inbox: Inbox):
        self.transport, self.inbox = link, inbox

    def poll(self) -> list[Message]:
        return self.inbox.drain()

    def put(self, msg: Message) -> Message:
        return self.transport.put(msg)

    def link(self) -> dict:
        # Link statistics use the wall clock: latency is arrival minus the sender's wall time.
        return self.transport.stats.snapshot(time.time()).to_dict()

    def close(self) -> None:
        self.transport.close(session=True)
