"""The show format's data types (format ``puppet-show/1``, documented in docs/shows.md).

A show is a cue list. Each cue has one action and an optional timing:
``at: T`` (seconds from the start of the enclosing block: the show, or one
pass of a ``repeat``) or ``after: D`` (seconds after the previous cue
*ends*; the default is ``after: 0``). Cues that last (a hold, a walk, an
axis curve, a wait) end after their duration; the others end when they start.

Operator actions name inputs of the show's button map (its labels, such as
``R4``, or SDL names such as ``paddle1``) and become InputFrames, so they take
the same path through the map and the engine as live puppeteering:
``press`` (a tap), ``long_press``, ``hold`` (``for`` seconds, or until a
``release``), ``release`` and ``axis`` curves (keyframes with ``step``,
``linear`` or ``cubic`` interpolation). High-level cues go to the engine and
the onboard side directly: ``clip``, ``walk``, ``episodic``, ``audio``,
``show`` (show-function override), ``stand``, ``motion_stop``; and ``wait``
and ``repeat`` blocks shape the timing.

This module holds the format's constants, one dataclass per cue kind, the
``Step``/``Scheduled``/``Show`` containers and the ``ShowIssue``/``ShowError``
errors; reading a file is ``puppet.show.parse``, timing is ``puppet.show.schedule``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Union

from puppet.input.mapping import ButtonMap
from puppet.robot import POLICY_RATE_HZ

FORMAT = "puppet-show/1"
SHOWS_DIR = Path(__file__).resolve().parents[2] / "shows"
TICK_S = 1.0 / POLICY_RATE_HZ  # the shortest press the 50 Hz engine is sure to see
TAP_S = 0.1  # s, how long a ``press`` holds its input down
LONG_MARGIN_S = 0.25  # s, a default ``long_press`` lasts the map's long-press time plus this
TAIL_S = 2.0  # s, a show without ``duration`` runs this long past its last cue
MAX_EVENTS = 100_000  # cues after unrolling every repeat (a typo such as repeat: 1000000000)
AXIS_INTERPOLATIONS = ("step", "linear", "cubic")
WALK_FIELDS = ("vx", "vy", "yaw_rate")
TOP_KEYS = ("format", "name", "description", "mapping", "duration", "cues")
TIMING_KEYS = ("at", "after", "note")
# Cue kind -> the extra keys it accepts.
CUE_PARAMS: dict[str, tuple[str, ...]] = {
    "press": ("for",), "long_press": ("for",), "hold": ("for",), "release": (),
    "axis": ("keys", "interp"), "clip": (), "episodic": (), "audio": ("gain",),
    "walk": ("for",), "show": ("for",), "stand": (), "motion_stop": (), "wait": (),
    "repeat": ("cues",),
}


# -- cues -------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Button:
    """``press``/``long_press``/``hold`` of ``input`` (SDL or key name); ``label`` as written.
    ``duration`` (s) is None for a hold that a later ``release`` ends."""

    gesture: str
    input: str
    label: str
    duration: float | None


@dataclass(frozen=True)
class Release:
    input: str
    label: str


@dataclass(frozen=True)
class Axis:
    """A keyframed curve for axis ``axis`` (SDL name): ``times`` (s from the cue) and
    ``values`` (sticks -1..1 with y up, triggers 0..1). After the last key the value holds."""

    axis: str
    label: str
    interp: str
    times: tuple[float, ...]
    values: tuple[float, ...]


@dataclass(frozen=True)
class ClipCue:
    name: str


@dataclass(frozen=True)
class EpisodicCue:
    """An episodic motion; it lasts ``duration`` s, the length of its show clip."""

    name: str
    duration: float = 0.0


@dataclass(frozen=True)
class AudioCue:
    name: str
    gain: float = 1.0


@dataclass(frozen=True)
class WalkCue:
    """Walk at path velocities (m/s, m/s, rad/s) for ``duration`` s (None: until the next
    walk, stand or motion-stop cue)."""

    vx: float
    vy: float
    yaw_rate: float
    duration: float | None


@dataclass(frozen=True)
class ShowOverride:
    """Show-function channels (ShowCommand names) forced to values for ``duration`` s
    (None: until the next ``show`` cue). An empty override ends the open-ended ones."""

    values: tuple[tuple[str, float], ...]
    duration: float | None


@dataclass(frozen=True)
class StandCue:
    pass


@dataclass(frozen=True)
class MotionStopCue:
    pass


@dataclass(frozen=True)
class Wait:
    seconds: float


@dataclass(frozen=True)
class Repeat:
    count: int
    steps: tuple["Step", ...]


Cue = Union[Button, Release, Axis, ClipCue, EpisodicCue, AudioCue, WalkCue, ShowOverride,
            StandCue, MotionStopCue, Wait, Repeat]


def cue_duration(cue: Cue) -> float:
    """How long a cue lasts (s); a ``repeat``'s length comes from its schedule."""
    if isinstance(cue, Button):
        return cue.duration or 0.0
    if isinstance(cue, Axis):
        return cue.times[-1]
    if isinstance(cue, (WalkCue, ShowOverride, EpisodicCue)):
        return cue.duration or 0.0
    if isinstance(cue, Wait):
        return cue.seconds
    return 0.0


@dataclass(frozen=True)
class Step:
    """One cue as written: its timing, and where it is (``field`` path, source ``line``)."""

    cue: Cue
    at: float | None
    after: float
    field: str
    line: int | None
    note: str = ""


@dataclass(frozen=True)
class Scheduled:
    """A cue at its absolute show time ``t`` (s), repeats unrolled; ``end`` = t + duration."""

    t: float
    end: float
    cue: Cue
    field: str
    line: int | None
    note: str = ""


@dataclass(frozen=True)
class Show:
    """A validated show. ``events``: every cue at its time, sorted by time (stable)."""

    name: str
    path: str
    description: str
    mapping: ButtonMap
    duration: float
    steps: tuple[Step, ...]
    events: tuple[Scheduled, ...] = field(repr=False)


# -- errors -----------------------------------------------------------------------------------
@dataclass(frozen=True)
class ShowIssue:
    """One problem: ``file``, 1-based ``line`` (None if unknown), ``field`` path, ``reason``."""

    file: str
    line: int | None
    field: str
    reason: str

    def __str__(self) -> str:
        where = f"{self.file}:{self.line}" if self.line else self.file
        return f"{where}: {self.field}: {self.reason}"


class ShowError(ValueError):
    """A show file is invalid; ``issues`` lists every problem found."""

    def __init__(self, issues: list[ShowIssue]) -> None:
        self.issues = tuple(issues)
        super().__init__("\n".join(str(i) for i in issues))

