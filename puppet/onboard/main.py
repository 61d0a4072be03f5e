"""``puppet onboard``: the onboard process on the MuJoCo twin, commanded over Zenoh.

    puppet onboard --robot tiny                         # real time, policies/ , loopback
    puppet onboard --robot tiny --fast --seconds 30     # simulated clock, as fast as possible
    PUPPET_ZENOH_LISTEN=tcp/0.0.0.0:7447 puppet onboard --robot tiny

It loads every policy in ``--policies`` (refusing files that do not match the
robot, with the reason), listens for its paired operator (see
docs/protocol.md for pairing), and starts in the safe ``startup`` state:
setpoints frozen until the operator sends ``resume``. See docs/onboard.md.
"""

from __future__ import annotations

import argparse
import json
import logging
import signal
import sys
import time

from puppet.clock import RealClock, SimClock
from puppet.realtime import freeze_startup_heap
from puppet.transport.keys import DEFAULT_ROBOT

log = logging.getLogger(__name__)


def add_arguments(p: argparse.ArgumentParser) -> None:
    from puppet.policy.library import DEFAULT_DIR
    from puppet.transport.session import ONBOARD_ENDPOINT

    p.add_argument("--robot", default=DEFAULT_ROBOT, help=f"robot name: the key namespace (default {DEFAULT_ROBOT})")
    p.add_argument("--policies", default=str(DEFAULT_DIR), help="folder of .onnx policy files")
    p.add_argument("--listen", default=ONBOARD_ENDPOINT,
                   help=f"zenoh listen endpoint (default {ONBOARD_ENDPOINT}; "
                        "PUPPET_ZENOH_LISTEN overrides)")
    p.add_argument("--seconds", type=float, default=None, help="stop after this much loop time")
    p.add_argument("--fast", action="store_true", help="simulated clock: run as fast as possible")
    p.add_argument("--fixed-base", action="store_true", help="hang the twin's torso in the air")
    p.add_argument("--audio", default="auto",
                   help="auto (sound card if any), none, or a .wav file to write")
    p.add_argument("--link-timeout", type=float, default=0.25,
                   help="seconds without operator messages before the link-loss reaction")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--ready", action="store_true",
                   help='print {"ready": true} on stdout once listening (for scripts)')


def open_audio(spec: str, start_time: float):
    """The audio engine for ``--audio``; None for 'none'. A missing device is a warning."""
    if spec == "none":
        return None
    from puppet.onboard.audio import AudioEngine, BLOCK, ClipLibrary, WavSink, open_device_sink

    library = ClipLibrary()
    sink = WavSink(spec, library.rate) if spec.endswith(".wav") else open_device_sink(
        library.rate, BLOCK)
    return AudioEngine(library, sink, start_time=start_time)


def _interrupt(signum, frame) -> None:
    raise KeyboardInterrupt


def run(args: argparse.Namespace) -> int:
    from puppet.control.feet import FeetKinematics
    from puppet.model import load_model
    from puppet.onboard.loop import OnboardConfig, OnboardLoop
    from puppet.onboard.ports import ZenohPort
    from puppet.onboard.safety import SafetyConfig
    from puppet.onboard.switcher import DT
    from puppet.onboard.twin import MujocoTwin
    from puppet.policy.library import PolicyLibrary
    from puppet.transport import Inbox, KeySpace, Link, PairingError, SessionConfig, load_secret
    from puppet.transport import open_session

    try:
        secret = load_secret(args.robot)
        keys = KeySpace(args.robot)
    except (PairingError, ValueError) as e:
        log.error("%s", e)
        return 2
    library = PolicyLibrary.load(args.policies)
    twin = MujocoTwin(load_model(fixed_base=args.fixed_base), seed=args.seed)
    clock = SimClock() if args.fast else RealClock()
    inbox = Inbox()
    session = open_session(SessionConfig.onboard(args.listen).with_env())
    port = ZenohPort(Link(session, keys, "onboard", secret, inbox), inbox)
    config = OnboardConfig(safety=SafetyConfig(link_timeout_s=args.link_timeout))
    audio = open_audio(args.audio, clock.now())
    loop = OnboardLoop(twin, library, port, clock, audio=audio, config=config, feet=FeetKinematics())
    log.info("onboard %s: listening on %s, policies %s, %s clock", args.robot, args.listen,
             ", ".join(library.modes) or "none", "simulated" if args.fast else "real-time")
    freeze_startup_heap()
    if args.ready:
        print(json.dumps({"ready": True}), flush=True)
    # SIGTERM (service stop, a test's terminate) ends the loop like Ctrl-C: audio and
    # Zenoh are closed cleanly.
    signal.signal(signal.SIGTERM, _interrupt)
    wall = time.perf_counter()
    try:
        loop.run(args.seconds)
    except KeyboardInterrupt:
        log.info("interrupted")
    finally:
        loop.close()
        port.close()
    sim_s = loop.ticks * DT
    log.info("ran %.1f s of loop time in %.1f s wall; final state %s, faults %s", sim_s,
             time.perf_counter() - wall, loop.policy_name, sorted(loop.safety.faults))
    return 0


if __name__ == "__main__":
    from puppet.cli import main

    sys.exit(main(["onboard", *sys.argv[1:]]))
