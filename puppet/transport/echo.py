"""A minimal onboard endpoint for protocol checks: ``python -m puppet.transport.echo``.

It listens like the onboard process, accepts the operator's messages through
the real receiver (pairing, validation, drop counting) and publishes a
``state`` message at ``--rate`` Hz whose ``policy`` is the last requested
mode and whose ``link`` holds its live LinkStats. It runs no robot; it is
what a client author (or the transport tests and benchmark) talks to when
checking the wire protocol. On exit it prints one JSON line: counts, drops
and the one-way latency percentiles of the policy commands it received.
"""

from __future__ import annotations

import argparse
import json
import logging
import signal
import threading
import time

import numpy as np

from puppet.robot import ROBOT
from puppet.transport.keys import KeySpace
from puppet.transport.link import Link
from puppet.transport.messages import Message, PolicyMsg, StateMsg
from puppet.transport.pairing import load_secret
from puppet.transport.session import ONBOARD_ENDPOINT, SessionConfig, open_session
from puppet.transport.keys import DEFAULT_ROBOT

log = logging.getLogger(__name__)


class EchoState:
    """What the echo endpoint remembers from the messages it accepted (thread-safe)."""

    def __init__(self) -> None:
        self.lock = threading.Lock()
        self.mode = "stand"
        self.latencies_s: list[float] = []
        self.counts: dict[str, int] = {}

    def __call__(self, msg: Message) -> None:
        arrival = time.time()
        with self.lock:
            self.counts[msg.TYPE] = self.counts.get(msg.TYPE, 0) + 1
            if isinstance(msg, PolicyMsg):
                self.mode = msg.mode
                self.latencies_s.append(arrival - msg.t)


def state_message(mode: str, link: dict) -> StateMsg:
    """A telemetry message at the nominal pose carrying ``mode`` and ``link``."""
    q = tuple(float(x) for x in ROBOT.nominal)
    zeros = (0.0,) * ROBOT.num_joints
    return StateMsg(policy=mode, q=q, qdot=zeros, q_des=q, tau=zeros,
                    tau_limit=tuple(float(x) for x in ROBOT.actuator_param("tau_max")),
                    motor_temp=(25.0,) * ROBOT.num_joints, battery_v=25.2, link=link)


def latency_ms(latencies_s) -> dict:
    """Count, p50, p99 and max (ms) of one-way latencies in seconds; just the count when none."""
    ms = np.asarray(latencies_s, dtype=float) * 1e3
    if not ms.size:
        return {"n": 0}
    return {"n": int(ms.size), "p50": float(np.percentile(ms, 50)),
            "p99": float(np.percentile(ms, 99)), "max": float(ms.max())}


def summary(state: EchoState, link: Link) -> dict:
    snap = link.stats.snapshot(time.time())
    out = {"counts": state.counts, "drops": snap.drops, "flags": snap.flags, "mode": state.mode}
    if state.latencies_s:
        out["latency_ms"] = latency_ms(state.latencies_s)
    return out


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--robot", default=DEFAULT_ROBOT)
    p.add_argument("--listen", default=ONBOARD_ENDPOINT)
    p.add_argument("--rate", type=float, default=50.0, help="state messages per second")
    p.add_argument("--duration", type=float, default=float("inf"), help="seconds, then exit")
    args = p.parse_args(argv)
    logging.basicConfig(level=logging.WARNING)

    keys = KeySpace(args.robot)
    secret = load_secret(args.robot)
    session = open_session(SessionConfig.onboard(args.listen))
    state = EchoState()
    link = Link(session, keys, "onboard", secret, state)
    # The handlers only set a flag, read once per tick. Event.set() there deadlocked now and
    # then: a signal arriving inside Event.wait() runs the handler in the main thread while it
    # holds the Event's lock, which set() then waits for forever.
    stop = []
    signal.signal(signal.SIGTERM, lambda *_: stop.append(True))
    signal.signal(signal.SIGINT, lambda *_: stop.append(True))
    print(json.dumps({"ready": True}), flush=True)

    period, t_end = 1.0 / args.rate, time.monotonic() + args.duration
    next_tick, tick, beat_every = time.monotonic(), 0, max(1, round(args.rate / 10))
    while not stop and time.monotonic() < t_end:
        with state.lock:
            mode = state.mode
        link.put(state_message(mode, link.stats.snapshot(time.time()).to_dict()))
        if tick % beat_every == 0:
            link.heartbeat()  # about 10 Hz
        tick += 1
        next_tick += period
        time.sleep(max(0.0, next_tick - time.monotonic()))
    print(json.dumps(summary(state, link)), flush=True)
    link.close(session=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
