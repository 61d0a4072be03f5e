"""A show over time: InputFrames for the engine and high-level cues as they fall due.

``ShowTimeline`` is an ``InputSource``: ``poll(now)`` gives the operator's
controls at show time ``now`` (seconds on the injected clock) -- buttons,
paddles and trackpad touches held by press/long-press/hold cues, axis values
from the curves -- so the show drives the engine through the button map like
a gamepad would. ``due(now)`` returns the high-level cues whose time came
since the previous call (clip, episodic, audio, walk, show override, stand,
motion stop), in show order, for ``puppet.show.cues.CueDriver``.

Sampling: an input is down at ``t`` when ``start <= t < end`` (with a 1 us
tolerance, so cues written on the 50 Hz tick grid land on their tick).
"""

from __future__ import annotations

import bisect
import math
from dataclasses import dataclass

from puppet.animation.clip import Track, TrackTarget
from puppet.input.frame import AXES, BUTTONS, KEY_PREFIX, PADDLES, QUADRANTS, InputFrame, Touch
from puppet.input.source import InputSource
from puppet.show.model import Axis, Button, Release, Scheduled, Show, Wait

EPS = 1e-6  # s
_AXIS_TARGET = TrackTarget((0,), 1, "show")


@dataclass(frozen=True)
class _Span:
    start: float
    end: float  # math.inf for a hold no release ends


@dataclass(frozen=True)
class _Curve:
    start: float
    track: Track


def quadrant_touch(name: str) -> Touch:
    """A finger in the middle of trackpad quadrant ``pad<p>_<quadrant>``."""
    pad, quadrant = name[3], name[5:]
    q = QUADRANTS.index(quadrant)
    x = 0.75 if quadrant.endswith("right") else 0.25
    y = 0.75 if quadrant.startswith("lower") else 0.25
    return Touch(pad=int(pad), finger=q, x=x, y=y)


class ShowTimeline(InputSource):
    """The input frames and cue events of one validated show (see the module docstring)."""

    def __init__(self, show: Show, source: str = "show") -> None:
        self.show = show
        self.source = source
        self._spans: dict[str, list[_Span]] = {}
        self._curves: dict[str, list[_Curve]] = {}
        open_holds: dict[str, float] = {}
        cues: list[Scheduled] = []
        for e in show.events:
            c = e.cue
            if isinstance(c, Button):
                if c.duration is None:
                    open_holds[c.input] = e.t
                else:
                    self._spans.setdefault(c.input, []).append(_Span(e.t, e.t + c.duration))
            elif isinstance(c, Release):
                start = open_holds.pop(c.input)
                self._spans.setdefault(c.input, []).append(_Span(start, e.t))
            elif isinstance(c, Axis):
                track = Track(c.label, _AXIS_TARGET, c.interp, list(c.times),
                              [(v,) for v in c.values], c.times[-1], False)
                self._curves.setdefault(c.axis, []).append(_Curve(e.t, track))
            elif not isinstance(c, Wait):
                cues.append(e)
        for name, start in open_holds.items():
            self._spans.setdefault(name, []).append(_Span(start, math.inf))
        for curves in self._curves.values():
            curves.sort(key=lambda cv: cv.start)
        self._cues = cues  # sorted by time, stable: show order within one instant
        self._cue_times = [e.t for e in cues]
        self._next_cue = 0

    @property
    def duration(self) -> float:
        return self.show.duration

    def held(self, t: float) -> set[str]:
        """Raw input names (buttons, keys, paddles, trackpad quadrants) down at ``t``."""
        s = t + EPS
        return {name for name, spans in self._spans.items()
                if any(sp.start <= s < sp.end for sp in spans)}

    def axes(self, t: float) -> dict[str, float]:
        """Axis values at ``t``: the latest curve that has started on each axis (0 before any)."""
        s = t + EPS
        out: dict[str, float] = {}
        for axis, curves in self._curves.items():
            starts = [cv.start for cv in curves]
            i = bisect.bisect_right(starts, s) - 1
            if i >= 0:
                cv = curves[i]
                # Step keys written on the tick grid must switch on their tick: sample with EPS.
                tau = (s if cv.track.interp == "step" else t) - cv.start
                out[axis] = float(cv.track.evaluate(max(0.0, tau))[0])
        return {a: out[a] for a in AXES if a in out and out[a] != 0.0}

    def frame(self, t: float) -> InputFrame:
        """The controls at show time ``t`` (s)."""
        held = self.held(t)
        buttons = frozenset(n for n in held if n in BUTTONS or n.startswith(KEY_PREFIX))
        paddles = frozenset(n for n in held if n in PADDLES)
        touches = tuple(quadrant_touch(n) for n in sorted(held)
                        if n.startswith("pad") and n not in PADDLES)
        return InputFrame(t=t, axes=self.axes(t), buttons=buttons, paddles=paddles,
                          touches=touches, source=self.source)

    def poll(self, now: float) -> InputFrame:
        return self.frame(now)

    def due(self, now: float) -> list[Scheduled]:
        """High-level cues with time <= ``now`` not returned before, in show order."""
        j = bisect.bisect_right(self._cue_times, now + EPS)
        out = self._cues[self._next_cue:j]
        self._next_cue = max(self._next_cue, j)
        return out

    def finished(self, now: float) -> bool:
        return now + EPS >= self.show.duration
