"""Remote control over Zenoh: a client API, the ``puppet remote`` CLI, and the engine-side source.

``Remote`` is a small client for any script: it connects to a running
system (the onboard process listens; see docs/protocol.md) and sends
operator inputs (``input`` messages carrying InputFrames) and high-level
cues (``cue`` messages), signed with the robot's pairing secret; it can also
read the robot's telemetry::

    with Remote("tiny") as r:
        r.stand()
        r.walk(vx=0.3, yaw_rate=0.5, duration=2.0)
        r.press("R4")                 # a mapped button: a short press
        r.axis("right_stick_x", -0.8, hold_s=1.0)
        print(r.state().policy)

``RemoteSource`` is the receiving end for an engine: an ``InputSource`` whose
frames are the latest remote ``input`` (stale after ``timeout_s``: then
``connected=False``, so the map forgets held buttons) and whose ``cues()``
are the remote ``cue`` messages as show cues for ``puppet.show.cues.CueDriver``.
The onboard process acts on the stand, walk, episodic, audio and motion-stop
cues itself; clip cues and input frames need an engine, which is what
``RemoteSource`` feeds.
"""

from __future__ import annotations

import argparse
import json
import logging
import threading
import time
from dataclasses import replace

from puppet.input.frame import AXES, BUTTONS, PADDLES, InputFrame
from puppet.input.mapping import TOUCH_INPUTS, load_mapping
from puppet.input.source import InputSource
from puppet.show.cues import cue_from_message
from puppet.show.model import Cue
from puppet.show.timeline import quadrant_touch
from puppet.transport.keys import KeySpace
from puppet.transport.link import Inbox, Receiver, ZenohPublisher
from puppet.transport.messages import CueMsg, InputMsg, Message, StateMsg
from puppet.transport.pairing import load_secret
from puppet.transport.session import ONBOARD_ENDPOINT, SessionConfig, open_session
from puppet.transport.keys import DEFAULT_ROBOT

log = logging.getLogger(__name__)

FRAME_PERIOD_S = 0.05  # a held input is re-sent at 20 Hz so the receiver never sees it go stale
STALE_S = 0.5  # RemoteSource: no input message for this long -> no device


def _frame(t: float, held: set[str], axes: dict[str, float]) -> InputFrame:
    return InputFrame(
        t=t, axes=dict(axes),
        buttons=frozenset(h for h in held if h in BUTTONS or h.startswith("key_")),
        paddles=frozenset(h for h in held if h in PADDLES),
        touches=tuple(quadrant_touch(h) for h in sorted(held) if h in TOUCH_INPUTS),
        source="remote")


class Remote:
    """A remote-control client for robot ``robot`` (see the module docstring).

    ``endpoint``: where the onboard process listens (default loopback, or
    ``PUPPET_ZENOH_CONNECT``); ``secret``: the pairing secret (default: looked up as
    docs/protocol.md says); ``mapping``: button map whose labels ``press`` accepts.
    """

    def __init__(self, robot: str = DEFAULT_ROBOT, endpoint: str | None = None,
                 secret: bytes | None = None, mapping: str = "steamdeck") -> None:
        self.keys = KeySpace(robot)
        config = SessionConfig.operator(endpoint or ONBOARD_ENDPOINT)
        self.session = open_session(config if endpoint else config.with_env())
        secret = secret if secret is not None else load_secret(robot)
        self.publisher = ZenohPublisher(self.session, self.keys, "operator", secret)
        self.inbox = Inbox(maxlen=64)
        self.receiver = Receiver(self.session, self.keys, "operator", secret, self.inbox)
        self.mapping = load_mapping(mapping)
        self._t0 = time.monotonic()

    # -- sending -------------------------------------------------------------------------------
    def send(self, msg: Message) -> Message:
        """Publish any operator message; returns it as sent (header stamped)."""
        return self.publisher.put(msg)

    def cue(self, cue: str, name: str | None = None, **fields) -> CueMsg:
        """A ``cue`` message (docs/protocol.md 4.7): ``cue("walk", vx=0.3, duration=2)``."""
        return self.send(CueMsg(cue=cue, name=name, **fields))  # type: ignore[return-value]

    def stand(self) -> CueMsg:
        return self.cue("stand")

    def motion_stop(self) -> CueMsg:
        return self.cue("motion_stop")

    def walk(self, vx: float = 0.0, vy: float = 0.0, yaw_rate: float = 0.0,
             duration: float | None = None) -> CueMsg:
        """Walk at path velocities (m/s, m/s, rad/s) for ``duration`` s (None: until a cue)."""
        return self.cue("walk", vx=vx, vy=vy, yaw_rate=yaw_rate, duration=duration)

    def clip(self, name: str) -> CueMsg:
        return self.cue("clip", name)

    def episodic(self, name: str) -> CueMsg:
        return self.cue("episodic", name)

    def audio(self, name: str, gain: float = 1.0) -> CueMsg:
        return self.cue("audio", name, gain=gain)

    def input(self, frame: InputFrame) -> InputMsg:
        """Send one InputFrame (the controls as they are now)."""
        return self.send(InputMsg(frame=frame.to_dict()))  # type: ignore[return-value]

    def resolve(self, label: str) -> str:
        """A map label (``R4``) or SDL/key name (``paddle1``) -> the SDL/key name."""
        raw = self.mapping.labels.get(label, label)
        if raw not in BUTTONS and raw not in PADDLES and raw not in TOUCH_INPUTS \
                and raw not in AXES and not raw.startswith("key_"):
            raise ValueError(f"unknown input {label!r}; labels of map {self.mapping.name}: "
                             f"{', '.join(sorted(self.mapping.labels))}, or SDL names")
        return raw

    def hold(self, held: set[str], axes: dict[str, float], seconds: float) -> None:
        """Frames holding ``held`` inputs and ``axes`` for ``seconds``, then a released one."""
        end = time.monotonic() + seconds
        while True:
            self.input(_frame(time.monotonic() - self._t0, held, axes))
            left = end - time.monotonic()
            if left <= 0:
                break
            time.sleep(min(FRAME_PERIOD_S, left))
        self.input(_frame(time.monotonic() - self._t0, set(), {}))

    def press(self, label: str, hold_s: float = 0.1) -> None:
        """Press a button (map label or SDL name) for ``hold_s`` seconds, then release it."""
        raw = self.resolve(label)
        if raw in AXES:
            raise ValueError(f"{label!r} is an axis; use axis()")
        self.hold({raw}, {}, hold_s)

    def axis(self, label: str, value: float, hold_s: float = 0.5) -> None:
        """Hold axis ``label`` at ``value`` (sticks -1..1, y up; triggers 0..1) for ``hold_s``."""
        raw = self.resolve(label)
        if raw not in AXES:
            raise ValueError(f"{label!r} is not an axis; valid: {', '.join(AXES)}")
        self.hold(set(), {raw: float(value)}, hold_s)

    # -- receiving -----------------------------------------------------------------------------
    def state(self, timeout_s: float = 2.0) -> StateMsg | None:
        """The latest telemetry, waiting up to ``timeout_s`` for the first; None if none came."""
        end = time.monotonic() + timeout_s
        while True:
            msg = self.inbox.latest("state")
            if msg is not None or time.monotonic() >= end:
                return msg  # type: ignore[return-value]
            time.sleep(0.02)

    def close(self) -> None:
        self.receiver.close()
        self.publisher.close()
        self.session.close()

    def __enter__(self) -> "Remote":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


class RemoteSource(InputSource):
    """Remote inputs and cues for an engine (see the module docstring).

    It subscribes on ``session`` to what operators send for ``keys``' robot;
    ``clock`` stamps arrivals (seconds, the engine's clock) to tell when input went stale.
    """

    def __init__(self, session, keys: KeySpace, secret: bytes, clock=time.monotonic,
                 timeout_s: float = STALE_S) -> None:
        self._clock, self.timeout_s = clock, timeout_s
        self._lock = threading.Lock()
        self._frame: InputFrame | None = None
        self._arrived = 0.0
        self._cues: list[Cue] = []
        self.receiver = Receiver(session, keys, "onboard", secret, self._on_message)

    def _on_message(self, msg: Message) -> None:
        if isinstance(msg, InputMsg):
            frame = msg.to_frame()
            with self._lock:
                self._frame, self._arrived = frame, self._clock()
        elif isinstance(msg, CueMsg):
            cue = cue_from_message(msg)
            with self._lock:
                self._cues.append(cue)

    def poll(self, now: float) -> InputFrame:
        with self._lock:
            frame, arrived = self._frame, self._arrived
        if frame is None or self._clock() - arrived > self.timeout_s:
            return InputFrame(t=now, connected=False, source="remote")
        return replace(frame, t=now)

    def cues(self) -> list[Cue]:
        """Cues received since the last call, oldest first."""
        with self._lock:
            out, self._cues = self._cues, []
        return out

    def close(self) -> None:
        self.receiver.close()


# -- CLI ------------------------------------------------------------------------------------
def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--robot", default=DEFAULT_ROBOT, help=f"robot name (default {DEFAULT_ROBOT})")
    p.add_argument("--connect", help=f"onboard endpoint (default {ONBOARD_ENDPOINT} or "
                                     "$PUPPET_ZENOH_CONNECT)")
    p.add_argument("--mapping", default="steamdeck", help="button map for input labels")
    p.add_argument("--wait", type=float, default=3.0,
                   help="seconds to wait for the robot's telemetry before sending (default 3)")
    sub = p.add_subparsers(dest="action", metavar="ACTION", required=True)
    sub.add_parser("stand", help="stand (ends a walk)")
    sub.add_parser("stop", help="motion stop")
    w = sub.add_parser("walk", help="walk at a velocity")
    w.add_argument("--vx", type=float, default=0.0, help="forward m/s")
    w.add_argument("--vy", type=float, default=0.0, help="left m/s")
    w.add_argument("--yaw-rate", type=float, default=0.0, help="turn left rad/s")
    w.add_argument("--for", dest="duration", type=float, help="seconds, then stand")
    for name, what in (("clip", "animation clip"), ("episodic", "episodic motion"),
                       ("audio", "sound clip")):
        c = sub.add_parser(name, help=f"trigger an {what}" if what[0] in "ae" else f"play a {what}")
        c.add_argument("name")
        if name == "audio":
            c.add_argument("--gain", type=float, default=1.0)
    b = sub.add_parser("press", help="press a mapped button (label like R4, or SDL name)")
    b.add_argument("button")
    b.add_argument("--hold", type=float, default=0.1, help="seconds held (default 0.1)")
    a = sub.add_parser("axis", help="hold a stick or trigger at a value")
    a.add_argument("axis")
    a.add_argument("value", type=float)
    a.add_argument("--hold", type=float, default=0.5, help="seconds held (default 0.5)")
    s = sub.add_parser("state", help="print the robot's telemetry (JSON lines)")
    s.add_argument("--count", type=int, default=1, help="messages to print (default 1)")


def run(args: argparse.Namespace) -> int:
    with Remote(args.robot, args.connect, mapping=args.mapping) as r:
        if args.action == "state":
            printed, last_seq = 0, None
            deadline = time.monotonic() + 2.0 + args.count
            while printed < args.count and time.monotonic() < deadline:
                msg = r.state(timeout_s=max(0.0, deadline - time.monotonic()))
                if msg is not None and msg.seq != last_seq:
                    print(json.dumps(msg.to_dict()), flush=True)
                    printed, last_seq = printed + 1, msg.seq
                time.sleep(0.01)
            if printed < args.count:
                log.error("no telemetry from robot %s (is 'puppet onboard' running and paired?)",
                          args.robot)
                return 1
            return 0
        if r.state(timeout_s=args.wait) is None:  # telemetry shows the link is up
            log.warning("no telemetry from robot %s yet; sending anyway", args.robot)
        if args.action == "stand":
            r.stand()
        elif args.action == "stop":
            r.motion_stop()
        elif args.action == "walk":
            r.walk(args.vx, args.vy, args.yaw_rate, args.duration)
        elif args.action in ("clip", "episodic"):
            getattr(r, args.action)(args.name)
        elif args.action == "audio":
            r.audio(args.name, args.gain)
        elif args.action == "press":
            r.press(args.button, args.hold)
        elif args.action == "axis":
            r.axis(args.axis, args.value, args.hold)
        time.sleep(0.1)  # let the last message leave before the session closes
    return 0
