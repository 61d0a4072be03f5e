"""Small helpers shared by the tests that talk to live processes and Zenoh sessions."""

from __future__ import annotations

import socket
import time
from typing import Callable


def wait_for(cond: Callable[[], bool], timeout: float = 10.0, *,
             step: Callable[[], object] | None = None, interval: float = 0.01) -> bool:
    """Poll ``cond`` every ``interval`` s until it holds or ``timeout`` seconds pass; its last
    value. ``step``, when given, runs before each poll (an operator app's tick, say)."""
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if step is not None:
            step()
        if cond():
            return True
        time.sleep(interval)
    return cond()


def free_port() -> int:
    """A TCP port on loopback that nothing listens on right now."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]
