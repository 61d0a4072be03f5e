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
stand; ``homing`` -> the home flag. The screen's "robot on" asks for homing,
resume and stand; "robot off" for motion stop.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass

from puppet.animation.engine import AudioCue, EngineOutput
from puppet.animation.modes import (EPISODIC_PREFIX, REQUEST_HOMING, REQUEST_MOTION_STOP,
                                    REQUEST_STAND, REQUEST_WALK_START, REQUEST_WALK_STOP)
from puppet.transport.messages import AudioMsg, Message, PolicyMsg, ShowMsg

log = logging.getLogger(__name__)

ROBOT_ON = "robot_on"
ROBOT_OFF = "robot_off"
BUTTON_REQUESTS = (ROBOT_ON, ROBOT_OFF)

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


class Outbox:
    """Keeps the requested mode and builds each tick's messages (see the module docstring)."""

    def __init__(self) -> None:
        self.mode = "stand"
        self.motion: str | None = None

    def step(self, out: EngineOutput, buttons: tuple[str, ...] = ()) -> Sent:
        """Messages for one engine tick; ``buttons`` are screen presses (ROBOT_ON, ROBOT_OFF)."""
        motion_stop = home = resume = False
        for b in buttons:
            if b == ROBOT_ON:
                home = resume = True
                self.mode, self.motion = "stand", None
            elif b == ROBOT_OFF:
                motion_stop = True
            else:
                raise ValueError(f"unknown screen button {b!r}; valid: {', '.join(BUTTON_REQUESTS)}")
        for r in out.requests:
            if r == REQUEST_MOTION_STOP:
                motion_stop = True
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
        elif self.mode == "episodic" and not out.diagnostics.episodic and \
                not any(r.startswith(EPISODIC_PREFIX) for r in out.requests):
            self.mode, self.motion = "stand", None  # the engine's episodic lock has ended
        policy = PolicyMsg(mode=self.mode, motion=self.motion, stand=out.stand, walk=out.walk,
                           motion_stop=motion_stop, home=home, resume=resume)
        return Sent(policy, ShowMsg(show=out.show), tuple(audio_message(c) for c in out.audio))
