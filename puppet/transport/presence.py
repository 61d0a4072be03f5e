"""Presence through Zenoh liveliness tokens: ``puppet/@v1/<robot>/alive/<role>``.

Each side declares its token while its session is open; Zenoh withdraws it
when the session closes or the peer becomes unreachable. Presence is
informational (the operator screen shows it; tokens are not signed): the
safety decision on link loss uses the time since the last valid command.
"""

from __future__ import annotations

import logging
import threading

import zenoh

from puppet.transport.keys import KeySpace, check_role

log = logging.getLogger(__name__)


class Presence:
    """Declares this side's token and tracks which roles' tokens are alive on this robot."""

    def __init__(self, session: zenoh.Session, keys: KeySpace, role: str) -> None:
        self.keys, self.role = keys, check_role(role)
        self._lock = threading.Lock()
        self._alive: dict[str, int] = {}  # role -> number of live tokens (other sessions)
        liveliness = session.liveliness()
        self._sub = liveliness.declare_subscriber(keys.alive_all, self._on_sample, history=True)
        self._token = liveliness.declare_token(keys.alive(role))

    def _on_sample(self, sample: zenoh.Sample) -> None:
        role = str(sample.key_expr).rsplit("/", 1)[-1]
        with self._lock:
            n = self._alive.get(role, 0)
            n = n + 1 if sample.kind == zenoh.SampleKind.PUT else max(0, n - 1)
            self._alive[role] = n
        log.info("presence %s: %s %s", self.keys.robot, role,
                 "up" if sample.kind == zenoh.SampleKind.PUT else "down")

    def is_present(self, role: str) -> bool:
        """Whether a token of ``role`` is alive (this side's own token counts as well)."""
        with self._lock:
            return self._alive.get(check_role(role), 0) > 0

    def close(self) -> None:
        self._token.undeclare()
        self._sub.undeclare()
