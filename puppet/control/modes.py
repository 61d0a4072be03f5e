"""Names shared by the engine, the onboard side and the tools: mode requests, reported modes,
episodic motions.

The engine only *requests* a mode; the onboard policy switcher decides when
the switch happens (for example at double support) and reports the active
mode back on every tick.
"""

from __future__ import annotations

# The episodic motions, by trackpad quadrant order: the paper's four, then four more.
EPISODIC_MOTIONS: tuple[str, ...] = (
    "happy_dance", "excited", "jump", "tantrum", "wave", "spin", "stomp", "bow",
)

# Requests the engine emits (EngineOutput.requests); "episodic:<name>" for an episodic motion.
REQUEST_STAND = "stand"
REQUEST_WALK_START = "walk_start"
REQUEST_WALK_STOP = "walk_stop"
REQUEST_MOTION_STOP = "motion_stop"
REQUEST_HOMING = "homing"
EPISODIC_PREFIX = "episodic:"

# The onboard safety's frozen states, reported in telemetry's ``policy`` field in place of a
# policy mode (puppet.onboard.safety.SafetyState takes its values from here).
FROZEN_STARTUP = "startup"
FROZEN_MOTION_STOP = "motion_stop"
FROZEN_FALL = "fall"
FROZEN_STATES: tuple[str, ...] = (FROZEN_STARTUP, FROZEN_MOTION_STOP, FROZEN_FALL)

# Modes the onboard side reports as active.
REPORTED_MODES: tuple[str, ...] = ("startup", "homing", "stand", "walk", "episodic", "motion_stop")


def episodic_mode(name: str) -> str:
    """The mode (and request) string of episodic motion ``name``: "episodic:<name>"."""
    return EPISODIC_PREFIX + name


def is_episodic(mode: str) -> bool:
    return mode.startswith(EPISODIC_PREFIX)


def episodic_name(mode: str) -> str:
    """The motion id of an episodic mode string ("episodic:jump" -> "jump")."""
    return mode.removeprefix(EPISODIC_PREFIX)
