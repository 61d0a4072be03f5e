"""Recording a live session as a show file that ``puppet play`` replays to the same commands.

The operator app calls ``Recorder.record(frame, t)`` once per engine tick with
the InputFrame it gave the engine, and ``Recorder.cue(cue, t)`` for every
high-level cue it applied (a remote client's, for example). ``save(path)``
writes a ``puppet-show/1`` file:

* every input the button map reads, held from the tick it went down to the
  tick it came up, as ``hold ... for`` cues (trackpad touches as their
  quadrant, which is all the map sees of them);
* every axis the map reads as one ``step`` curve with a key at each tick its
  value changed (values written exactly, so replay gives the same floats);
* the high-level cues at their times.

Times are relative to the first recorded tick and snapped to the 50 Hz tick
grid that ``puppet play`` ticks on; the engine is deterministic given the
same frames at the same times, so a session ticked on that grid replays to
the identical command stream (tests/test_record.py). Inputs the map does not
read are left out; a frame without a device (``connected=False``) counts as
nothing held.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

from puppet.input.frame import AXES, InputFrame
from puppet.input.mapping import MAPPINGS_DIR, ButtonMap
from puppet.robot import POLICY_DT, POLICY_RATE_HZ
from puppet.show.model import (FORMAT, AudioCue, ClipCue, Cue, EpisodicCue, MotionStopCue,
                               ShowOverride, StandCue, WalkCue)
from puppet.show.parse import _bound_inputs
from puppet.show.timeline import EPS

DT = POLICY_DT


def _held(frame: InputFrame) -> set[str]:
    held = set(frame.buttons) | set(frame.paddles)
    held |= {f"pad{tc.pad}_{tc.quadrant()}" for tc in frame.touches}
    return held


def _t(k: int) -> float:
    return round(k * DT, 6)


def cue_fields(cue: Cue) -> dict:
    """The show-file fields of a high-level cue (the inverse of the loader's parsing)."""
    if isinstance(cue, ClipCue):
        return {"clip": cue.name}
    if isinstance(cue, EpisodicCue):
        return {"episodic": cue.name}
    if isinstance(cue, AudioCue):
        return {"audio": cue.name, **({"gain": cue.gain} if cue.gain != 1.0 else {})}
    if isinstance(cue, WalkCue):
        out: dict = {"walk": {"vx": cue.vx, "vy": cue.vy, "yaw_rate": cue.yaw_rate}}
        if cue.duration is not None:
            out["for"] = cue.duration
        return out
    if isinstance(cue, ShowOverride):
        out = {"show": dict(cue.values)}
        if cue.duration is not None:
            out["for"] = cue.duration
        return out
    if isinstance(cue, StandCue):
        return {"stand": True}
    if isinstance(cue, MotionStopCue):
        return {"motion_stop": True}
    raise TypeError(f"{type(cue).__name__} is not a high-level cue")


@dataclass
class _Line:
    k: int  # tick, for ordering
    order: int
    fields: dict


def _num(x: float) -> str:
    """A float as YAML reads it back exactly (pyyaml needs a '.' in exponent notation)."""
    r = repr(float(x))
    if "e" in r and "." not in r:
        mantissa, exponent = r.split("e")
        r = f"{mantissa}.0e{exponent}"
    return r


def _yaml(v) -> str:
    """A value in YAML flow style: exact floats, quoted names (so "yes" stays a name)."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        return _num(v)
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_yaml(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{k}: {_yaml(x)}" for k, x in v.items()) + "}"
    raise TypeError(f"cannot write {type(v).__name__} to a show file")


class Recorder:
    """Records one session for ``mapping`` (see the module docstring)."""

    def __init__(self, mapping: ButtonMap, *, name: str = "recording",
                 description: str = "") -> None:
        self.mapping = mapping
        self.name, self.description = name, description
        self._reads = _bound_inputs(mapping)
        self._labels = {}
        for label, raw in mapping.labels.items():
            self._labels.setdefault(raw, label)
        self._t0: float | None = None
        self._last_k = -1
        self._down: dict[str, int] = {}  # input -> tick it went down
        self._lines: list[_Line] = []
        self._axes: dict[str, list[tuple[int, float]]] = {}
        self._axis_value: dict[str, float] = {}

    def _tick(self, t: float) -> int:
        if self._t0 is None:
            self._t0 = t
        k = int(round((t - self._t0) / DT + EPS))
        if k < self._last_k:
            raise ValueError(f"recorder: time went backwards ({t} s)")
        return k

    def _mapping_ref(self) -> str:
        """The map by name when it is one of mappings/, else by its path."""
        own = Path(self.mapping.path).resolve()
        if (MAPPINGS_DIR / f"{self.mapping.name}.yaml").resolve() == own:
            return self.mapping.name
        return str(own)

    def _label(self, raw: str) -> str:
        return self._labels.get(raw, raw)

    def record(self, frame: InputFrame, t: float) -> None:
        """The frame the engine got at tick time ``t`` (s, the session's clock)."""
        k = self._tick(t)
        self._last_k = k
        held = (_held(frame) if frame.connected else set()) & self._reads
        for name in sorted(held - set(self._down)):
            self._down[name] = k
        for name in sorted(set(self._down) - held):
            self._close(name, k)
        for axis in AXES:
            if axis not in self._reads:
                continue
            v = float(frame.axis(axis)) if frame.connected else 0.0
            if v != self._axis_value.get(axis, 0.0):
                self._axes.setdefault(axis, []).append((k, v))
                self._axis_value[axis] = v

    def _close(self, name: str, k: int) -> None:
        start = self._down.pop(name)
        self._lines.append(_Line(start, len(self._lines), {
            "at": _t(start), "hold": self._label(name), "for": round((k - start) * DT, 6)}))

    def cue(self, cue: Cue, t: float) -> None:
        """A high-level cue applied at ``t`` (s)."""
        k = self._tick(t)
        self._lines.append(_Line(k, len(self._lines), {"at": _t(k), **cue_fields(cue)}))

    def text(self) -> str:
        """The show file so far (inputs still held are written as open-ended holds)."""
        lines = list(self._lines)
        for name, start in sorted(self._down.items()):
            lines.append(_Line(start, len(lines), {"at": _t(start), "hold": self._label(name)}))
        for axis, keys in self._axes.items():
            k0 = keys[0][0]
            curve = [[round((k - k0) * DT, 6), v] for k, v in keys]
            lines.append(_Line(k0, len(lines), {"at": _t(k0), "axis": self._label(axis),
                                                "interp": "step", "keys": curve}))
        lines.sort(key=lambda ln: (ln.k, ln.order))
        length = _t(self._last_k + 1) if self._last_k >= 0 else DT
        out = [f"# Recorded session ({self._last_k + 1} ticks at {POLICY_RATE_HZ:g} Hz); "
               "replay with 'puppet play'.",
               f"format: {FORMAT}", f"name: {json.dumps(self.name)}",
               f"description: {json.dumps(self.description)}",
               f"mapping: {json.dumps(self._mapping_ref())}",
               f"duration: {max(length, max((_end(ln.fields) for ln in lines), default=0.0))}",
               "cues:" if lines else "cues: [{wait: 0}]"]
        out += [f"  - {_yaml(ln.fields)}" for ln in lines]
        return "\n".join(out) + "\n"

    def save(self, path: Path | str) -> Path:
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(self.text())
        return path


def _end(fields: dict) -> float:
    """When a written cue ends (s), for the show's duration."""
    end = fields["at"] + fields.get("for", 0.0)
    if "keys" in fields:
        end = fields["at"] + fields["keys"][-1][0]
    return round(end, 6)
