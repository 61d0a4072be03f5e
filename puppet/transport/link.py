"""Publisher and receiver seams over Zenoh, and ``Link`` which bundles them for one role.

``Publisher.put(msg)`` is the one-method seam to send: it stamps the header
(``seq``, ``t``, ``sender``, ``robot``), signs and publishes on the message's
key. ``Receiver`` subscribes to what the peer role sends, decodes, verifies
and validates each sample, keeps ``LinkStats`` and hands valid messages to a
handler. Nothing raises out of a Zenoh callback: a bad message is dropped
and counted by reason, a failing handler is logged and counted.
"""

from __future__ import annotations

import logging
import secrets as _secrets
import threading
import time
from dataclasses import replace
from typing import Callable, Protocol

import zenoh

from puppet.transport.codec import decode, encode
from puppet.transport.keys import SENDS, KeySpace, check_role, peer_of
from puppet.transport.messages import HeartbeatMsg, Message
from puppet.transport.presence import Presence
from puppet.transport.stats import LinkStats
from puppet.transport.validate import Rejected

log = logging.getLogger(__name__)

Clock = Callable[[], float]
Handler = Callable[[Message], None]


class Publisher(Protocol):
    """Anything that sends protocol messages (Zenoh, a recorder, a test double)."""

    def put(self, msg: Message) -> Message:
        """Send ``msg``; return it as sent (header stamped)."""


def new_sender_id(role: str) -> str:
    """A sender id unique to this process start, e.g. ``operator-3f9a1c2e``."""
    return f"{check_role(role)}-{_secrets.token_hex(4)}"


class ZenohPublisher:
    """Publishes the message types of ``role`` under ``keys``, signed with ``secret``.

    ``seq`` counts from 0 per message type; ``t`` is ``clock()`` in seconds
    (the wall clock by default, so the receiver can measure latency).
    """

    def __init__(self, session: zenoh.Session, keys: KeySpace, role: str, secret: bytes, *,
                 sender: str | None = None, clock: Clock = time.time) -> None:
        self.keys, self.role, self._secret, self._clock = keys, check_role(role), secret, clock
        self.sender = sender or new_sender_id(role)
        self._session = session
        self._pubs: dict[str, zenoh.Publisher] = {}
        self._seq: dict[str, int] = {}
        self._lock = threading.Lock()

    def put(self, msg: Message) -> Message:
        if msg.TYPE not in SENDS[self.role]:
            raise ValueError(f"role {self.role!r} does not send {msg.TYPE!r} messages; "
                             f"valid: {', '.join(SENDS[self.role])}")
        if isinstance(msg, HeartbeatMsg):
            msg = replace(msg, role=self.role)
        key = self.keys.key(msg.TYPE, role=self.role)
        with self._lock:
            seq = self._seq.get(msg.TYPE, 0)
            self._seq[msg.TYPE] = seq + 1
            msg = replace(msg, seq=seq, t=self._clock(), sender=self.sender,
                          robot=self.keys.robot, flags=())
            payload = encode(msg, self._secret)
            pub = self._pubs.get(key)
            if pub is None:
                pub = self._pubs[key] = self._session.declare_publisher(key)
            pub.put(payload)
        return msg

    def close(self) -> None:
        with self._lock:
            for pub in self._pubs.values():
                pub.undeclare()
            self._pubs.clear()


class Receiver:
    """Receives what the peer of ``role`` sends on ``keys`` and hands valid messages to ``handler``.

    ``handler`` runs on a Zenoh thread; keep it short (``Inbox`` is a ready
    one). ``clock`` stamps arrivals for ``stats``; it must share the epoch of
    the senders' ``t`` for latency to mean anything.
    """

    def __init__(self, session: zenoh.Session, keys: KeySpace, role: str, secret: bytes,
                 handler: Handler, *, clock: Clock = time.time,
                 stats: LinkStats | None = None) -> None:
        self.keys, self.role, self._secret = keys, check_role(role), secret
        self._handler, self._clock = handler, clock
        self.stats = stats or LinkStats()
        self._last_seq: dict[tuple[str, str], int] = {}
        self._lock = threading.Lock()
        peer = peer_of(role)
        self._subs = [session.declare_subscriber(keys.key(t, role=peer), self._on_sample)
                      for t in SENDS[peer]]

    def _on_sample(self, sample: zenoh.Sample) -> None:
        arrival = self._clock()
        try:
            msg = self.accept(str(sample.key_expr), sample.payload.to_bytes())
        except Rejected as r:
            self.stats.drop(r.reason)
            log.debug("dropped message on %s: %s", sample.key_expr, r)
            return
        except Exception:  # a bug must not kill Zenoh's callback thread; logged and counted
            log.exception("unexpected error decoding a message on %s", sample.key_expr)
            self.stats.drop("internal_error")
            return
        self.stats.record(arrival, msg.t, msg.flags, msg.TYPE)
        try:
            self._handler(msg)
        except Exception:  # the handler is the caller's code; never let it kill the link
            log.exception("message handler failed on a %s message", msg.TYPE)
            self.stats.drop("handler_error")

    def accept(self, key: str, payload: bytes) -> Message:
        """Decode and check one payload that arrived on ``key``. Raises ``Rejected``."""
        msg = decode(payload, self._secret)
        if self.keys.type_of(key) != msg.TYPE:
            raise Rejected("wrong_key", f"{msg.TYPE!r} message on {key}")
        if msg.robot != self.keys.robot:
            raise Rejected("wrong_robot", f"{msg.robot!r}, this is {self.keys.robot!r}")
        if isinstance(msg, HeartbeatMsg) and not key.endswith("/" + msg.role):
            raise Rejected("wrong_key", f"heartbeat of role {msg.role!r} on {key}")
        stream = (msg.sender, msg.TYPE)
        with self._lock:
            last = self._last_seq.get(stream)
            if last is not None and msg.seq <= last:
                raise Rejected("stale_seq", f"seq {msg.seq} after {last} from {msg.sender}")
            self._last_seq[stream] = msg.seq
        return msg

    def close(self) -> None:
        for sub in self._subs:
            sub.undeclare()
        self._subs = []


class Inbox:
    """A thread-safe handler: the latest message per type, and a queue of all messages."""

    def __init__(self, maxlen: int = 1024) -> None:
        self._lock = threading.Lock()
        self._latest: dict[str, Message] = {}
        self._queue: list[Message] = []
        self._maxlen = maxlen
        self.overflowed = 0  # messages discarded because nobody drained the queue

    def __call__(self, msg: Message) -> None:
        with self._lock:
            self._latest[msg.TYPE] = msg
            if len(self._queue) >= self._maxlen:
                self._queue.pop(0)
                self.overflowed += 1
            self._queue.append(msg)

    def __len__(self) -> int:
        """Messages waiting to be drained."""
        with self._lock:
            return len(self._queue)

    def latest(self, msg_type: str) -> Message | None:
        with self._lock:
            return self._latest.get(msg_type)

    def drain(self) -> list[Message]:
        """All messages received since the last drain, oldest first."""
        with self._lock:
            out, self._queue = self._queue, []
            return out


class Link:
    """One side of a robot link: publisher, receiver, stats and presence on one session.

    >>> link = Link(open_session(SessionConfig.onboard()), KeySpace("tiny"), "onboard",
    ...             load_secret("tiny"), inbox)           # doctest: +SKIP
    >>> link.put(StateMsg(...))                           # doctest: +SKIP
    """

    def __init__(self, session: zenoh.Session, keys: KeySpace, role: str, secret: bytes,
                 handler: Handler, *, clock: Clock = time.time, sender: str | None = None) -> None:
        self.session, self.keys, self.role = session, keys, check_role(role)
        self.publisher = ZenohPublisher(session, keys, role, secret, sender=sender, clock=clock)
        self.receiver = Receiver(session, keys, role, secret, handler, clock=clock)
        self.presence = Presence(session, keys, role)
        self._clock = clock

    @property
    def stats(self) -> LinkStats:
        return self.receiver.stats

    def put(self, msg: Message) -> Message:
        return self.publisher.put(msg)

    def heartbeat(self) -> Message:
        return self.put(HeartbeatMsg())

    def close(self, *, session: bool = False) -> None:
        """Undeclare everything; also close the Zenoh session when ``session`` is true."""
        self.presence.close()
        self.receiver.close()
        self.publisher.close()
        if session:
            self.session.close()
