"""Engine output -> wire messages: what the operator sends to the onboard process each tick.

The engine emits mode *requests* as events ("stand", "walk_start",
"walk_stop", "episodic:<name>", "motion_stop", "homing"); the protocol's
``policy`` message carries the requested mode as a level, sent every tick,
with request flags (``motion_stop``, ``home``, ``resume``). ``Outbox`` keeps
the requested mode between events and turns one tick's ``EngineOutput`` (plus
the screen's on/off buttons) into:

* one ``PolicyMsg`` (requested mode, episodic motion, g_perp, g_peri, flags),
* one ``ShowMsg`` (nu),
* one ``AudioMsg`` per audio cue of the tick.

Request semantics (docs/operator.md): ``walk_start`` -> mode walk;
``walk_stop`` and ``stand`` -> mode stand; ``episodic:<name>`` -> mode
episodic with that motion until the engine's episodic lock ends, then back to
stand; ``motion_stop`` -> the motion_stop flag on this message and mode
stand; ``homing`` -> the home flag.

Request flags survive a lossy link by repetition (``FLAG_HOLD_TICKS``
consecutive messages, 0.1 s): one dropped message must not lose a stop or a
"robot on". ``motion_stop`` is a level on the onboard side (each message with
it stops, a repeat is harmless), so it is held for ``FLAG_HOLD_TICKS`` after
the latest request. ``home`` and ``resume`` act on their false->true edge, so
each request becomes one ``HeldFlag`` pulse: high for at least
``FLAG_HOLD_TICKS`` messages, then low for at least ``FLAG_HOLD_TICKS``
before the next pulse, so two requests never merge into one edge. A motion
stop cancels home/resume pulses in progress, and none is sent while the stop
is (the onboard side ignores them in a motion-stop message).

The screen's buttons: "robot off" sends motion stop. "robot on" runs
``RobotOn``: from a fall it first sends ``resume`` (the onboard side then
holds in motion stop); in startup or motion stop it sends ``home`` (slow move
to the default pose) and, once telemetry shows the joints there (or after
``HOMING_TIMEOUT_S``), ``resume``, so the stand policy takes over from the
default pose. When a policy is already active it only requests standing.
Without any telemetry (no policy, no q: a caller that does not pass them) it
sends ``home`` and ``resume`` together.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass
from typing import Sequence

import numpy as np

from puppet.animation.engine import AudioCue, EngineOutput
from puppet.control.modes import (EPISODIC_PREFIX, REQUEST_HOMING, REQUEST_MOTION_STOP,
                                    REQUEST_STAND, REQUEST_WALK_START, REQUEST_WALK_STOP)
from puppet.control.modes import FROZEN_FALL, FROZEN_MOTION_STOP, FROZEN_STARTUP
from puppet.robot import ROBOT
from puppet.transport.messages import AudioMsg, Message, PolicyMsg, ShowMsg

log = logging.getLogger(__name__)

ROBOT_ON = "robot_on"
ROBOT_OFF = "robot_off"
BUTTON_REQUESTS = (ROBOT_ON, ROBOT_OFF)

HOMED_TOL_RAD = 0.08  # joints this close to the default pose count as homed
HOMING_TIMEOUT_S = 12.0  # resume anyway after this long (the onboard homes at 0.25 rad/s)
FROZEN_POLICIES = (FROZEN_STARTUP, FROZEN_MOTION_STOP)  # telemetry policies in which homing is allowed
FALL_POLICY = FROZEN_FALL
FLAG_HOLD_TICKS = 5  # request flags are repeated this many messages (0.1 s at 50 Hz)

# The engine's audio levels -> the protocol's.
AUDIO_LEVEL_NAMES = {"normal": "full", "low": "half"}


@dataclass(frozen=True)
class Sent:
    """One tick's messages (before the publisher stamps their headers)."""

    policy: PolicyMsg
    show: ShowMsg
    audio: tuple[AudioMsg, ...]

    def all(self) -> tuple[Message, ...]:
        return (self.policy, self.show, *self.audio)


def audio_message(cue: AudioCue) -> AudioMsg:
    """The protocol message for one engine audio cue."""
    if cue.kind == "level":
        return AudioMsg(action="level", level=AUDIO_LEVEL_NAMES.get(cue.name, "toggle"))
    return AudioMsg(action="play", clip=cue.name)


class HeldFlag:
    """An edge-triggered request flag (``home``, ``resume``) as pulses that a lossy link keeps.

    ``step(request)`` once per message gives the flag to send. A rising edge of ``request``
    starts a pulse: high for at least ``ticks`` messages and while ``request`` stays high,
    then low for at least ``ticks`` messages; an edge during a pulse or its low time starts
    the next pulse after them. ``blocked`` keeps the flag low (the request waits).
    """

    def __init__(self, ticks: int = FLAG_HOLD_TICKS) -> None:
        if ticks < 1:
            raise ValueError(f"HeldFlag: ticks must be >= 1, got {ticks}")
        self.ticks = ticks
        self.out = False
        self._count = ticks  # messages sent with the present ``out``
        self._pending = False  # a requested pulse not started yet
        self._prev = False

    def cancel(self) -> None:
        """Drop the pulse in progress and any waiting one (the flag goes low now)."""
        if self.out:
            self.out, self._count = False, 0
        self._pending = False

    def step(self, request: bool, blocked: bool = False) -> bool:
        if request and not self._prev:
            self._pending = True
        self._prev = request
        if self.out:
            if blocked or (self._count >= self.ticks and (self._pending or not request)):
                self.out, self._count = False, 0
        elif self._pending and not blocked and self._count >= self.ticks:
            self.out, self._count, self._pending = True, 0, False
        self._count += 1
        return self.out


class RobotOn:
    """The "robot on" sequence (module docstring): per tick, which of home/resume to send.

    ``policy``: the telemetry's active policy (None: no live telemetry); ``q``: its joint
    positions (J,) rad; ``now``: s on the operator's clock.
    """

    def __init__(self) -> None:
        self.phase = "idle"  # idle, start, homing
        self._home_t = 0.0

    def press(self) -> None:
        self.phase = "start"

    def cancel(self) -> None:
        self.phase = "idle"

    def step(self, now: float, policy: str | None, q: Sequence[float] | None) -> tuple[bool, bool]:
        """(home, resume) flags for this tick's policy message."""
        if self.phase == "idle":
            return False, False
        if policy == FALL_POLICY:
            return False, self.phase == "start"  # one resume edge: fall -> motion stop
        if self.phase == "start":
            if policy is None and q is None:  # nothing known of the robot: ask for both at once
                self.phase = "idle"
                return True, True
            if policy is None or policy in FROZEN_POLICIES:
                self.phase, self._home_t = "homing", now
                return True, False
            self.phase = "idle"  # a policy is already running
            return False, False
        homed = q is not None and len(q) == ROBOT.num_joints and \
            float(np.max(np.abs(np.asarray(q) - ROBOT.nominal))) < HOMED_TOL_RAD
        if homed or now - self._home_t >= HOMING_TIMEOUT_S:
            self.phase = "idle"
            return False, True
        return False, False


class Outbox:
    """Keeps the requested mode and builds each tick's messages (see the module docstring)."""

    def __init__(self) -> None:
        self.mode = "stand"
        self.motion: str | None = None
        self.robot_on = RobotOn()
        self._stop_left = 0  # messages that still carry motion_stop
        self._home = HeldFlag()
        self._resume = HeldFlag()

    def step(self, out: EngineOutput, buttons: tuple[str, ...] = (), *, now: float | None = None,
             policy: str | None = None, q: Sequence[float] | None = None) -> Sent:
        """Messages for one engine tick; ``buttons`` are screen presses (ROBOT_ON, ROBOT_OFF);
        ``policy`` and ``q`` the live telemetry (None without) for the robot-on sequence."""
        stop = False  # a motion stop requested this tick
        for b in buttons:
            if b == ROBOT_ON:
                self.robot_on.press()
                self.mode, self.motion = "stand", None
            elif b == ROBOT_OFF:
                stop = True
                self.robot_on.cancel()
            else:
                raise ValueError(f"unknown screen button {b!r}; "
                                 f"valid: {', '.join(BUTTON_REQUESTS)}")
        home_request = False
        for r in out.requests:
            if r == REQUEST_MOTION_STOP:
                stop = True
                self.robot_on.cancel()
            elif r == REQUEST_HOMING:
                home_request = True
            elif r in (REQUEST_STAND, REQUEST_WALK_STOP):
                self.mode, self.motion = "stand", None
            elif r == REQUEST_WALK_START:
                self.mode, self.motion = "walk", None
            elif r.startswith(EPISODIC_PREFIX):
                self.mode, self.motion = "episodic", r[len(EPISODIC_PREFIX):]
            else:
                log.warning("engine request %r has no policy-message form; ignored", r)
        if stop:
            self.mode, self.motion = "stand", None
            self._stop_left = FLAG_HOLD_TICKS
            self._home.cancel()
            self._resume.cancel()
        elif self.mode == "episodic" and not out.diagnostics.episodic:
            self.mode, self.motion = "stand", None  # the engine's episodic lock has ended
        on_home, on_resume = self.robot_on.step(out.t if now is None else now, policy, q)
        motion_stop = self._stop_left > 0
        self._stop_left = max(self._stop_left - 1, 0)
        home = self._home.step(home_request or on_home, blocked=motion_stop)
        resume = self._resume.step(on_resume, blocked=motion_stop)
        policy_msg = PolicyMsg(mode=self.mode, motion=self.motion, stand=out.stand, walk=out.walk,
                               motion_stop=motion_stop, home=home, resume=resume)
        return Sent(policy_msg, ShowMsg(show=out.show), tuple(audio_message(c) for c in out.audio))
