"""A lossy link for the transport layer: drop, delay, duplicate and reorder Zenoh messages.

``LossySession`` wraps an open Zenoh session. Everything passes through
unchanged except the publishers it declares, whose ``put(payload)`` goes
through a ``FaultModel``: a seeded generator decides, message by message,
whether the payload is dropped, how long it is delayed, whether a second
copy follows and whether it is held back so that later messages overtake
it. The receiving side is the real one: duplicates and overtaken messages
are dropped there as ``stale_seq`` and counted, lost ones simply never come.

It works at the payload level, below signing and validation, so what it
simulates is the network, not the protocol. Two ways to use it:

* in code (tests, the soak): ``LossySession(open_session(cfg), FaultSpec(drop=0.2))``;
* for any process that opens its session with ``puppet.transport.open_session``
  (``puppet onboard``, ``puppet operator``, ``puppet play --live``,
  ``puppet remote``): the environment variable ``PUPPET_LINK_FAULTS``, e.g.
  ``PUPPET_LINK_FAULTS="drop=0.1,delay=0.03,jitter=0.02,dup=0.02,reorder=0.05,seed=7"``.
  It affects what that process *sends*; set it on both sides for both directions.

Spec fields (``FaultSpec``): ``drop``, ``dup`` and ``reorder`` are
probabilities in [0, 1]; ``delay`` and ``jitter`` seconds (each copy waits
``delay + U(0, jitter)``); ``hold`` the extra seconds a reordered message
waits (default 0.05 s: at 50 Hz two later messages overtake it);
``outage=START+LENGTH`` drops everything from START to START+LENGTH seconds
after the session opened; ``types=policy|heartbeat`` limits the faults to
those message types (by key); ``seed`` the generator seed.

Delays use the wall clock (``time.monotonic``): a lossy link only makes
sense against real time. Decisions depend only on the seed and the order
of messages (and, for outages, on time), so a seeded run drops the same
messages again.
"""

from __future__ import annotations

import heapq
import itertools
import logging
import os
import threading
import time
from dataclasses import dataclass, fields
from typing import Any, Callable

import numpy as np

from puppet.transport.keys import ROOT, KeySpace, check_name

log = logging.getLogger(__name__)

FAULTS_ENV = "PUPPET_LINK_FAULTS"
_ALIASES = {"dup": "duplicate"}


class FaultSpecError(ValueError):
    """A fault specification that cannot be used; the message names the field and why."""


@dataclass(frozen=True)
class FaultSpec:
    """What the lossy link does to each sent message. Probabilities 0..1, times in s."""

    drop: float = 0.0
    delay: float = 0.0
    jitter: float = 0.0
    duplicate: float = 0.0
    reorder: float = 0.0
    hold: float = 0.05
    outage: tuple[float, float] | None = None  # (start s after opening, length s)
    types: tuple[str, ...] = ()  # message types affected (empty: all)
    seed: int = 0

    def __post_init__(self) -> None:
        for name in ("drop", "duplicate", "reorder"):
            p = getattr(self, name)
            if not 0.0 <= p <= 1.0:
                raise FaultSpecError(f"link faults: {name} must be a probability in [0, 1], got {p}")
        for name in ("delay", "jitter", "hold"):
            if not getattr(self, name) >= 0.0:
                raise FaultSpecError(f"link faults: {name} must be >= 0 s, got {getattr(self, name)}")
        if self.outage is not None and not (self.outage[0] >= 0 and self.outage[1] > 0):
            raise FaultSpecError(f"link faults: outage must be START+LENGTH with START >= 0 and "
                                 f"LENGTH > 0, got {self.outage}")

    @property
    def active(self) -> bool:
        """Whether anything at all is done to messages."""
        return bool(self.drop or self.delay or self.jitter or self.duplicate or self.reorder
                    or self.outage)

    @classmethod
    def parse(cls, text: str, source: str = FAULTS_ENV) -> "FaultSpec":
        """``"drop=0.1,delay=0.03,outage=5+2,types=policy|state,seed=1"`` -> FaultSpec.

        Raises FaultSpecError naming ``source``, the field and the reason."""
        valid = {f.name for f in fields(cls)}
        values: dict[str, Any] = {}
        for item in (s.strip() for s in text.split(",")):
            if not item:
                continue
            name, eq, raw = item.partition("=")
            name = _ALIASES.get(name.strip(), name.strip())
            if not eq or name not in valid:
                raise FaultSpecError(f"{source}: {item!r} is not NAME=VALUE with a known name; "
                                     f"valid: {', '.join(sorted(valid | set(_ALIASES)))}")
            try:
                if name == "outage":
                    start, _, length = raw.partition("+")
                    values[name] = (float(start), float(length))
                elif name == "types":
                    values[name] = tuple(t for t in raw.split("|") if t)
                elif name == "seed":
                    values[name] = int(raw)
                else:
                    values[name] = float(raw)
            except ValueError:
                raise FaultSpecError(f"{source}: field {name}: cannot read {raw!r}") from None
        try:
            return cls(**values)
        except FaultSpecError as e:
            raise FaultSpecError(f"{source}: {e}") from None


def message_type(key: str) -> str | None:
    """The protocol message type published on ``key`` (any robot), None outside the protocol."""
    parts = key.split("/")
    if len(parts) < 4 or parts[0] + "/" + parts[1] != ROOT:
        return None
    return KeySpace(parts[2]).type_of(key) if _valid_robot(parts[2]) else None


def _valid_robot(name: str) -> bool:
    try:
        check_name("robot", name)
    except ValueError:
        return False
    return True


@dataclass(frozen=True)
class Decision:
    """What happens to one message: the delay (s) of each copy sent; no copies = dropped."""

    delays: tuple[float, ...]
    reordered: bool = False

    @property
    def dropped(self) -> bool:
        return not self.delays


class FaultModel:
    """The seeded decisions of a ``FaultSpec``, one ``decide`` per message, plus counters."""

    def __init__(self, spec: FaultSpec) -> None:
        self.spec = spec
        self._rng = np.random.default_rng(spec.seed)
        self._lock = threading.Lock()
        self.counts = {"sent": 0, "dropped": 0, "outage_dropped": 0, "duplicated": 0,
                       "delayed": 0, "reordered": 0, "passed": 0}

    def affects(self, key: str) -> bool:
        """Whether messages on ``key`` are subject to faults (``types`` filter)."""
        return not self.spec.types or message_type(key) in self.spec.types

    def decide(self, elapsed_s: float) -> Decision:
        """The fate of the next message, sent ``elapsed_s`` after the link opened."""
        s = self.spec
        with self._lock:
            self.counts["sent"] += 1
            # Always draw the same numbers per message, so one fault's setting does not
            # change the draws of another: a seeded run drops the same messages.
            u_drop, u_dup, u_reo, j1, j2 = self._rng.random(5)
            if s.outage is not None and s.outage[0] <= elapsed_s < s.outage[0] + s.outage[1]:
                self.counts["outage_dropped"] += 1
                return Decision(())
            if u_drop < s.drop:
                self.counts["dropped"] += 1
                return Decision(())
            reordered = u_reo < s.reorder
            first = s.delay + j1 * s.jitter + (s.hold if reordered else 0.0)
            delays = (first,)
            if u_dup < s.duplicate:
                delays = (first, s.delay + j2 * s.jitter)
                self.counts["duplicated"] += 1
            if first > 0:
                self.counts["delayed"] += 1
            if reordered:
                self.counts["reordered"] += 1
            self.counts["passed"] += 1
            return Decision(delays, reordered)

    def snapshot(self) -> dict[str, int]:
        with self._lock:
            return dict(self.counts)


class _Scheduler:
    """One thread that calls ``send()`` callables at their due times (monotonic clock)."""

    def __init__(self) -> None:
        self._heap: list[tuple[float, int, Callable[[], None]]] = []
        self._counter = itertools.count()
        self._cv = threading.Condition()
        self._closed = False
        self._thread = threading.Thread(target=self._run, name="lossy-link", daemon=True)
        self._thread.start()

    def at(self, due: float, send: Callable[[], None]) -> None:
        with self._cv:
            heapq.heappush(self._heap, (due, next(self._counter), send))
            self._cv.notify()

    def _run(self) -> None:
        while True:
            with self._cv:
                while not self._closed and (not self._heap or self._heap[0][0] > time.monotonic()):
                    timeout = None if not self._heap else self._heap[0][0] - time.monotonic()
                    self._cv.wait(timeout)
                if self._closed:
                    return
                _, _, send = heapq.heappop(self._heap)
            try:
                send()
            except Exception:  # a publisher undeclared meanwhile: the message is lost, as on a wire
                log.debug("a delayed message could not be sent", exc_info=True)

    def close(self) -> None:
        """Stop; messages still in flight are lost."""
        with self._cv:
            self._closed = True
            self._heap.clear()
            self._cv.notify()
        self._thread.join(timeout=1.0)


class LossyPublisher:
    """A Zenoh publisher whose ``put`` goes through the fault model (same interface)."""

    def __init__(self, inner: Any, key: str, session: "LossySession") -> None:
        self._inner, self.key, self._session = inner, key, session
        self._faulty = session.model.affects(key)

    def put(self, payload: Any, **kwargs: Any) -> None:
        if not self._faulty:
            self._inner.put(payload, **kwargs)
            return
        decision = self._session.model.decide(time.monotonic() - self._session.opened)
        for delay in decision.delays:
            if delay <= 0.0:
                self._inner.put(payload, **kwargs)
            else:
                self._session.scheduler.at(time.monotonic() + delay,
                                           lambda: self._inner.put(payload, **kwargs))

    def __getattr__(self, name: str) -> Any:
        return getattr(self._inner, name)


class LossySession:
    """A Zenoh session whose publishers are lossy (see the module docstring).

    ``model.snapshot()`` counts what was done; ``close()`` closes the inner session.
    """

    def __init__(self, session: Any, spec: FaultSpec | FaultModel) -> None:
        self._inner = session
        self.model = spec if isinstance(spec, FaultModel) else FaultModel(spec)
        self.opened = time.monotonic()
        self.scheduler = _Scheduler()
        log.warning("lossy link active: %s", self.model.spec)

    @property
    def inner(self) -> Any:
        return self._inner

    def declare_publisher(self, key: Any, **kwargs: Any) -> LossyPublisher:
        return LossyPublisher(self._inner.declare_publisher(key, **kwargs), str(key), self)

    def close(self) -> None:
        self.scheduler.close()
        log.info("lossy link closed: %s", self.model.snapshot())
        self._inner.close()

    def __getattr__(self, name: str) -> Any:
        return getattr(self._inner, name)


def wrap_from_env(session: Any, env: dict[str, str] | None = None) -> Any:
    """``session`` wrapped in a LossySession when ``PUPPET_LINK_FAULTS`` asks for faults,
    else ``session`` itself. Raises FaultSpecError for an unreadable specification."""
    env = os.environ if env is None else env
    text = env.get(FAULTS_ENV, "").strip()
    if not text:
        return session
    spec = FaultSpec.parse(text)
    return LossySession(session, spec) if spec.active else session
