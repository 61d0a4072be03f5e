"""Engine output -> wire messages: what the operator sends to the onboard process each tick.

The engine emits mode *requests* as events ("stand", "walk_start",
"walk_stop", "episodic:<name>", "motion_stop", "homing"); the protocol's
``policy`` message carries the requested mode as a level, sent every tick,
with one-shot flags (``motion_stop``, ``home``, ``resume``). ``Outbox`` keeps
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
from puppet.animation.modes import (EPISODIC_PREFIX, REQUEST_HOMING, REQUEST_MOTION_STOP,
                                    REQUEST_STAND, REQUEST_WALK_START, REQUEST_WALK_STOP)
from puppet.robot import ROBOT
from puppet.transport.messages import AudioMsg, Message, PolicyMsg, ShowMsg

log = logging.getLogger(__name__)

ROBOT_ON = "robot_on"
ROBOT_OFF = "robot_off"
BUTTON_REQUESTS = (ROBOT_ON, ROBOT_OFF)

HOMED_TOL_RAD = 0.08  # joints this close to the default pose count as homed
HOMING_TIMEOUT_S = 12.0  # resume anyway after this long (the onboard homes at 0.25 rad/s)
FROZEN_POLICIES = ("startup", "motion_stop")  # telemetry policies in which homing is allowed
FALL_POLICY = "fall"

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

    def step(self, out: EngineOutput, buttons: tuple[str, ...] = (), *, now: float | None = None,
             policy: str | None = None, q: Sequence[float] | None = None) -> Sent:
        """Messages for one engine tick; ``buttons`` are screen presses (ROBOT_ON, ROBOT_OFF);
        ``policy`` and ``q`` the live telemetry (None without) for the robot-on sequence."""
        motion_stop = False
        for b in buttons:
            if b == ROBOT_ON:
                self.robot_on.press()
                self.mode, self.motion = "stand", None
            elif b == ROBOT_OFF:
                motion_stop = True
                self.robot_on.cancel()
            else:
                raise ValueError(f"unknown screen button {b!r}; "
                                 f"valid: {', '.join(BUTTON_REQUESTS)}")
        home, resume = self.robot_on.step(out.t if now is None else now, policy, q)
        for r in out.requests:
            if r == REQUEST_MOTION_STOP:
                motion_stop = True
                self.robot_on.cancel()
            elif r == REQUEST_HOMING:
                home = True
            elif r in (REQUEST_STAND, REQUEST_WALK_STOP):
                self.mode, self.motion = "stand", None
            elif r == REQUEST_WALK_START:
                self.mode, self.motion = "walk", None
            elif r.startswith(EPISODIC_PREFIX):
                self.mode, self.motion = "episodic", r[len(EPISODIC_PREFIX):]
            else:
                log.warning("engine request %r has no policy-message form; ignored", r)
        if motion_stop:
            self.mode, self.motion = "stand", None
        elif self.mode == "episodic" and not out.diagnostics.episodic:
            self.mode, self.motion = "stand", None  # the engine's episodic lock has ended
        policy_msg = PolicyMsg(mode=self.mode, motion=self.motion, stand=out.stand, walk=out.walk,
                               motion_stop=motion_stop, home=home, resume=resume)
        return Sent(policy_msg, ShowMsg(show=out.show), tuple(audio_message(c) for c in out.audio))
