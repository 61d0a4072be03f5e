"""High-level cues (from a show or a remote client) applied to the animation engine.

Shows and ``cue`` messages carry cues that are not button presses: trigger a
clip, an episodic motion, stand, motion stop, walk at a velocity for a
duration, play a sound, override show functions. ``CueDriver`` wraps an
``AnimationEngine`` and applies them each tick:

* ``clip``, ``episodic``, ``stand`` and ``motion_stop`` become engine actions
  on the tick they fall due -- the actions a mapped button would fire -- so the
  engine's rules (episodic lock, mode checks, blending) apply to them as to
  live puppeteering. They enter through the engine's mapper (a wrapper adds
  them to the map's intents for that tick).
* ``walk`` requests walking (``walk_start``), replaces the velocity part of
  g_peri with the cue's velocity while it lasts, then requests ``walk_stop``.
* ``show`` overrides show-function channels of nu while it lasts.
* ``audio`` becomes an ``AudioMsg`` for the onboard audio engine.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

from puppet.animation.engine import AnimationEngine, EngineOutput
from puppet.control.modes import REQUEST_WALK_START, REQUEST_WALK_STOP, episodic_mode
from puppet.control.commands import ShowCommand
from puppet.input.frame import InputFrame
from puppet.input.gestures import Intents, Mapper
from puppet.show.model import (AudioCue, ClipCue, Cue, EpisodicCue, MotionStopCue,
                               ShowOverride, StandCue, WalkCue)
from puppet.transport.messages import AudioMsg, CueMsg

HIGH_LEVEL = (ClipCue, EpisodicCue, AudioCue, WalkCue, ShowOverride, StandCue, MotionStopCue)


class _InjectingMapper:
    """The engine's mapper, plus extra actions for the next ``update``."""

    def __init__(self, inner: Mapper) -> None:
        self.inner = inner
        self.map = inner.map
        self.pending: list[str] = []

    def reset(self) -> None:
        self.inner.reset()
        self.pending.clear()

    def update(self, frame: InputFrame, t: float) -> Intents:
        intents = self.inner.update(frame, t)
        if not self.pending:
            return intents
        extra, self.pending = tuple(self.pending), []
        return intents._replace(actions=intents.actions + extra)


@dataclass(frozen=True)
class DriverTick:
    """One tick: the engine's output with the cues applied, and audio messages from cues."""

    output: EngineOutput
    audio: tuple[AudioMsg, ...]


@dataclass
class _Walk:
    cue: WalkCue
    end: float


@dataclass
class _Override:
    values: tuple[tuple[str, float], ...]
    end: float
    open: bool


class CueDriver:
    """Runs ``engine`` with high-level cues applied (see the module docstring)."""

    def __init__(self, engine: AnimationEngine) -> None:
        self.engine = engine
        if not isinstance(engine.mapper, _InjectingMapper):
            engine.mapper = _InjectingMapper(engine.mapper)  # type: ignore[assignment]
        self._mapper: _InjectingMapper = engine.mapper  # type: ignore[assignment]
        self._pending: list[tuple[Cue, float]] = []
        self._walk: _Walk | None = None
        self._overrides: list[_Override] = []

    def submit(self, cue: Cue, t: float) -> None:
        """Queue a high-level cue that fell due at ``t`` (s); it acts on the next tick."""
        if not isinstance(cue, HIGH_LEVEL):
            raise TypeError(f"{type(cue).__name__} is not a high-level cue; valid: "
                            f"{', '.join(c.__name__ for c in HIGH_LEVEL)}")
        self._pending.append((cue, t))

    @property
    def walking(self) -> WalkCue | None:
        return self._walk.cue if self._walk else None

    def tick(self, frame: InputFrame, t: float, reported_mode: str) -> DriverTick:
        """One engine tick at ``t`` (s) with the onboard side's reported mode."""
        requests: list[str] = []
        audio: list[AudioMsg] = []
        for cue, at in self._pending:
            if isinstance(cue, ClipCue):
                self._mapper.pending.append(f"clip:{cue.name}")
            elif isinstance(cue, EpisodicCue):
                self._mapper.pending.append(episodic_mode(cue.name))
            elif isinstance(cue, StandCue):
                self._walk = None
                self._mapper.pending.append("stand")
            elif isinstance(cue, MotionStopCue):
                self._walk = None
                self._mapper.pending.append("motion_stop")
            elif isinstance(cue, AudioCue):
                audio.append(AudioMsg(action="play", clip=cue.name, gain=cue.gain))
            elif isinstance(cue, WalkCue):
                if self._walk is None and reported_mode != "walk":
                    requests.append(REQUEST_WALK_START)
                end = at + cue.duration if cue.duration is not None else math.inf
                self._walk = _Walk(cue, end)
            elif isinstance(cue, ShowOverride):
                for o in self._overrides:
                    if o.open:
                        o.end = min(o.end, at)
                if cue.values:
                    end = at + cue.duration if cue.duration is not None else math.inf
                    self._overrides.append(_Override(cue.values, end, cue.duration is None))
        self._pending.clear()
        if self._walk is not None and t >= self._walk.end - 1e-9:
            self._walk = None
            requests.append(REQUEST_WALK_STOP)

        out = self.engine.tick(frame, t, reported_mode)
        changes: dict = {}
        if requests:
            changes["requests"] = out.requests + tuple(requests)
        if self._walk is not None:
            c = self._walk.cue
            changes["walk"] = replace(out.walk, vx=c.vx, vy=c.vy, yaw_rate=c.yaw_rate).clamped()
        self._overrides = [o for o in self._overrides if t < o.end - 1e-9]
        if self._overrides:
            values = dict(zip(ShowCommand.names(), out.show.to_array()))
            for o in self._overrides:
                values.update(o.values)
            changes["show"] = ShowCommand(**values).clamped()
        if changes:
            out = replace(out, **changes)
        return DriverTick(out, tuple(audio))


def cue_from_message(msg: CueMsg) -> Cue:
    """The cue a remote ``cue`` message asks for (docs/protocol.md, section 4.7)."""
    if msg.cue == "stand":
        return StandCue()
    if msg.cue == "motion_stop":
        return MotionStopCue()
    if msg.cue == "walk":
        return WalkCue(msg.vx, msg.vy, msg.yaw_rate, msg.duration)
    if msg.cue == "clip":
        return ClipCue(str(msg.name))
    if msg.cue == "episodic":
        return EpisodicCue(str(msg.name))
    if msg.cue == "audio":
        return AudioCue(str(msg.name), msg.gain)
    raise ValueError(f"cue message {msg.cue!r} has no cue form")


def message_from_cue(cue: Cue) -> CueMsg:
    """The ``cue`` message for a high-level cue; a show override has none (raises ValueError)."""
    if isinstance(cue, StandCue):
        return CueMsg(cue="stand")
    if isinstance(cue, MotionStopCue):
        return CueMsg(cue="motion_stop")
    if isinstance(cue, WalkCue):
        return CueMsg(cue="walk", vx=cue.vx, vy=cue.vy, yaw_rate=cue.yaw_rate,
                      duration=cue.duration)
    if isinstance(cue, ClipCue):
        return CueMsg(cue="clip", name=cue.name)
    if isinstance(cue, EpisodicCue):
        return CueMsg(cue="episodic", name=cue.name)
    if isinstance(cue, AudioCue):
        return CueMsg(cue="audio", name=cue.name, gain=cue.gain)
    raise ValueError(f"{type(cue).__name__} has no cue message; the protocol's cues are "
                     "stand, walk, clip, episodic, audio, motion_stop")


__all__ = ["CueDriver", "DriverTick", "cue_from_message", "message_from_cue"]
