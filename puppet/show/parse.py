"""Reading and validating show files (format ``puppet-show/1``, documented in docs/shows.md).

``load_show`` validates everything it can -- structure, names against the
button map, the clip library, the episodic motions and the sound library,
command values against their declared ranges -- and raises ``ShowError``
holding *every* problem found, each with file, line, field and reason.
The cue types it builds are in ``puppet.show.model``; the timing of the
result comes from ``puppet.show.schedule``.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import yaml

from puppet.control.modes import EPISODIC_MOTIONS
from puppet.control.commands import ShowCommand, WalkCommand
from puppet.input.frame import AXES, BUTTONS, KEY_PREFIX, PADDLES
from puppet.input.mapping import TOUCH_INPUTS, ButtonMap, MappingError, load_mapping
from puppet.show.model import (AXIS_INTERPOLATIONS, CUE_PARAMS, FORMAT, LONG_MARGIN_S, MAX_EVENTS,
                               SHOWS_DIR, TAIL_S, TAP_S, TICK_S, TIMING_KEYS, TOP_KEYS,
                               WALK_FIELDS, AudioCue, Axis, Button, ClipCue, Cue, EpisodicCue,
                               MotionStopCue, Release, Repeat, Show, ShowError, ShowIssue,
                               ShowOverride, StandCue, Step, Wait, WalkCue)
from puppet.show.schedule import _check_holds, schedule, unrolled_size
from puppet.show.yamlpos import LineMap, load_with_lines, yaml_error_line


def _number(x: Any) -> bool:
    try:
        return isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x)
    except OverflowError:  # an integer too large for a float
        return False


def sound_names() -> set[str]:
    """Sound clips the onboard audio engine has (shows/sounds/*.wav)."""
    from puppet.onboard.audio.clips import SOUNDS_DIR

    return {p.stem for p in SOUNDS_DIR.glob("*.wav")}


def clip_durations() -> dict[str, float]:
    """Animation clips of the engine's library (shows/clips/*.yaml): name -> duration (s)."""
    from puppet.animation.library import ClipLibrary

    library = ClipLibrary.load()
    return {n: library.get(n).duration for n in library.names()}


def _bound_inputs(bm: ButtonMap) -> set[str]:
    """Every raw input the map reads: bound inputs, modifiers, axis inputs and pairs."""
    out = {b.input for b in bm.bindings} | set(bm.modifiers)
    for a in bm.axes:
        out |= {x for x in (a.input, a.positive, a.negative) if x}
    return out


def long_press_time(bm: ButtonMap, name: str) -> float:
    """Seconds ``name`` must be held for the map to see a long press (the longest binding)."""
    times = [b.long_s for b in bm.bindings if b.input == name and b.when in ("long", "short")]
    return max(times, default=bm.long_press_s)


class _Parser:
    def __init__(self, path: str, lines: LineMap, bm: ButtonMap | None, clips: dict[str, float],
                 sounds: set[str]) -> None:
        self.path, self.lines, self.map = path, lines, bm
        self.clips, self.sounds = clips, sounds
        self.issues: list[ShowIssue] = []
        self.bound = _bound_inputs(bm) if bm else set()

    def issue(self, where: str, reason: str) -> None:
        self.issues.append(ShowIssue(self.path, self.lines.line(where), where, reason))

    def seconds(self, value: Any, where: str, *, positive: bool = False) -> float | None:
        if not _number(value) or value < 0 or (positive and value == 0):
            self.issue(where, f"expected {'a positive' if positive else 'a non-negative'} number "
                              f"of seconds, got {value!r}")
            return None
        return float(value)

    def name(self, value: Any, where: str, valid: set[str] | tuple[str, ...],
             what: str) -> str | None:
        if isinstance(value, bool):
            self.issue(where, f"expected a {what} name, got {value!r}; YAML reads bare "
                              "yes/no/on/off as true/false, so quote the name (\"yes\")")
            return None
        if not isinstance(value, str) or not value:
            self.issue(where, f"expected a {what} name, got {value!r}")
            return None
        if valid and value not in valid:
            self.issue(where, f"unknown {what} {value!r}; valid: {', '.join(sorted(valid))}")
            return None
        return value

    # -- operator actions --------------------------------------------------------------------
    def resolve(self, label: Any, where: str, *, axis: bool) -> str | None:
        if self.map is None:
            return None  # the map failed to load; that is reported once already
        if not isinstance(label, str) or not label:
            self.issue(where, f"expected an input name, got {label!r}")
            return None
        raw = self.map.labels.get(label, label)
        is_axis = raw in AXES
        known = is_axis or raw in BUTTONS or raw in PADDLES or raw in TOUCH_INPUTS or \
            raw.startswith(KEY_PREFIX)
        if not known:
            names = sorted(set(self.map.labels) | self.bound)
            self.issue(where, f"unknown input {label!r} for map {self.map.name}; "
                              f"valid: {', '.join(names)}")
            return None
        if axis and not is_axis:
            self.issue(where, f"{label!r} is a button, not an axis; use press/hold/release")
            return None
        if not axis and is_axis:
            self.issue(where, f"{label!r} is an axis; use an 'axis' curve")
            return None
        if raw not in self.bound:
            self.issue(where, f"input {label!r} is not used by map {self.map.name}")
            return None
        return raw

    def button(self, gesture: str, d: dict, where: str) -> Button | None:
        raw = self.resolve(d[gesture], f"{where}.{gesture}", axis=False)
        duration: float | None
        if "for" in d:
            duration = self.seconds(d["for"], f"{where}.for", positive=True)
            if duration is None:
                return None
            if duration < TICK_S:
                self.issue(f"{where}.for", f"{duration} s is shorter than one engine tick "
                                           f"({TICK_S} s) and could be missed")
        else:
            duration = None if gesture == "hold" else TAP_S
            if gesture == "long_press" and raw and self.map:
                duration = long_press_time(self.map, raw) + LONG_MARGIN_S
        if raw is None:
            return None
        if self.map and duration is not None:
            long_s = long_press_time(self.map, raw)
            if gesture == "long_press" and duration < long_s:
                self.issue(f"{where}.for", f"a long press of {duration} s is shorter than the "
                                           f"map's long-press time {long_s} s for {d[gesture]!r}")
            if gesture == "press" and duration >= long_s and any(
                    b.input == raw and b.when in ("short", "long") for b in self.map.bindings):
                self.issue(f"{where}.for", f"a press of {duration} s counts as a long press "
                                           f"(map long-press time {long_s} s); use long_press")
        return Button(gesture, raw, d[gesture], duration)

    def axis(self, d: dict, where: str) -> Axis | None:
        raw = self.resolve(d["axis"], f"{where}.axis", axis=True)
        interp = d.get("interp", "linear")
        if interp not in AXIS_INTERPOLATIONS:
            self.issue(f"{where}.interp", f"unknown interpolation {interp!r}; valid: "
                                          f"{', '.join(AXIS_INTERPOLATIONS)}")
        keys = d.get("keys")
        if not isinstance(keys, list) or not keys:
            self.issue(f"{where}.keys", "expected a non-empty list of [time, value]")
            return None
        lo = 0.0 if raw in ("lefttrigger", "righttrigger") else -1.0
        times: list[float] = []
        values: list[float] = []
        ok = True
        for i, kv in enumerate(keys):
            k = f"{where}.keys[{i}]"
            if not isinstance(kv, list) or len(kv) != 2 or not _number(kv[0]) or not _number(kv[1]):
                self.issue(k, f"expected [time, value], got {kv!r}")
                ok = False
                continue
            t, v = float(kv[0]), float(kv[1])
            if t < 0 or (times and t <= times[-1]):
                self.issue(k, f"time {t} must be >= 0 and increase (previous "
                              f"{times[-1] if times else None})")
                ok = False
            if not lo <= v <= 1.0:
                self.issue(k, f"value {v} outside [{lo}, 1] for axis {d['axis']!r}")
                ok = False
            times.append(t)
            values.append(v)
        if not ok or raw is None or interp not in AXIS_INTERPOLATIONS:
            return None
        return Axis(raw, d["axis"], interp, tuple(times), tuple(values))

    # -- high-level cues ---------------------------------------------------------------------
    def walk(self, d: dict, where: str) -> WalkCue | None:
        spec = d["walk"]
        if not isinstance(spec, dict):
            self.issue(f"{where}.walk", f"expected a mapping of {', '.join(WALK_FIELDS)}")
            return None
        out = {}
        for k, v in spec.items():
            kw = f"{where}.walk.{k}"
            if k not in WALK_FIELDS:
                self.issue(kw, f"unknown field; valid: {', '.join(WALK_FIELDS)}")
            elif not _number(v):
                self.issue(kw, f"expected a number, got {v!r}")
            else:
                r = WalkCommand.RANGES[k]
                if not r.lower <= v <= r.upper:
                    self.issue(kw, f"{v} outside the walk command range [{r.lower}, {r.upper}]")
                out[k] = float(v)
        duration = self.seconds(d["for"], f"{where}.for", positive=True) if "for" in d else None
        return WalkCue(out.get("vx", 0.0), out.get("vy", 0.0), out.get("yaw_rate", 0.0), duration)

    def show(self, d: dict, where: str) -> ShowOverride | None:
        spec = d["show"] if d["show"] is not None else {}
        if not isinstance(spec, dict):
            self.issue(f"{where}.show", "expected a mapping of show-function channel -> value")
            return None
        values = []
        for k, v in spec.items():
            kw = f"{where}.show.{k}"
            if k not in ShowCommand.RANGES:
                self.issue(kw, "unknown show-function channel; valid: "
                               f"{', '.join(ShowCommand.names())}")
            elif not _number(v):
                self.issue(kw, f"expected a number, got {v!r}")
            else:
                r = ShowCommand.RANGES[k]
                if not r.lower <= v <= r.upper:
                    self.issue(kw, f"{v} outside [{r.lower}, {r.upper}]")
                values.append((k, float(v)))
        duration = self.seconds(d["for"], f"{where}.for", positive=True) if "for" in d else None
        return ShowOverride(tuple(values), duration)

    def flag(self, d: dict, kind: str, where: str) -> bool:
        if d[kind] not in (None, True, {}):
            self.issue(f"{where}.{kind}", f"takes no value (write '{kind}:' or '{kind}: true'), "
                                          f"got {d[kind]!r}")
            return False
        return True

    # -- structure ---------------------------------------------------------------------------
    def cue(self, d: dict, kind: str, where: str) -> Cue | None:
        if kind in ("press", "long_press", "hold"):
            return self.button(kind, d, where)
        if kind == "release":
            raw = self.resolve(d["release"], f"{where}.release", axis=False)
            return Release(raw, d["release"]) if raw else None
        if kind == "axis":
            return self.axis(d, where)
        if kind == "clip":
            name = self.name(d["clip"], f"{where}.clip", set(self.clips), "clip")
            return ClipCue(name) if name else None
        if kind == "episodic":
            name = self.name(d["episodic"], f"{where}.episodic", EPISODIC_MOTIONS,
                             "episodic motion")
            return EpisodicCue(name, self.clips.get(name, 0.0)) if name else None
        if kind == "audio":
            name = self.name(d["audio"], f"{where}.audio", self.sounds, "sound")
            gain = d.get("gain", 1.0)
            if not _number(gain) or not 0.0 <= gain <= 2.0:
                self.issue(f"{where}.gain", f"expected a linear gain in [0, 2], got {gain!r}")
                return None
            return AudioCue(name, float(gain)) if name else None
        if kind == "walk":
            return self.walk(d, where)
        if kind == "show":
            return self.show(d, where)
        if kind == "stand":
            return StandCue() if self.flag(d, kind, where) else None
        if kind == "motion_stop":
            return MotionStopCue() if self.flag(d, kind, where) else None
        if kind == "wait":
            s = self.seconds(d["wait"], f"{where}.wait")
            return Wait(s) if s is not None else None
        count = d["repeat"]
        if isinstance(count, bool) or not isinstance(count, int) or count < 1:
            self.issue(f"{where}.repeat",
                       f"expected a positive whole number of passes, got {count!r}")
            count = 1
        if "cues" not in d:
            self.issue(f"{where}.cues", "a repeat block needs a 'cues' list")
            return None
        steps = self.steps(d["cues"], f"{where}.cues")
        return Repeat(count, steps) if steps else None

    def step(self, d: Any, where: str) -> Step | None:
        if not isinstance(d, dict):
            self.issue(where, f"expected a cue mapping such as {{at: 1.0, press: A}}, got {d!r}")
            return None
        kinds = [k for k in d if k in CUE_PARAMS]
        if len(kinds) != 1:
            found = f"found {', '.join(map(str, kinds))}" if kinds else "found none"
            self.issue(where, f"a cue needs exactly one action ({found}); "
                              f"valid: {', '.join(CUE_PARAMS)}")
            return None
        kind = kinds[0]
        allowed = set(TIMING_KEYS) | {kind} | set(CUE_PARAMS[kind])
        for k in d:
            if k not in allowed:
                self.issue(f"{where}.{k}", f"unknown key for a {kind!r} cue; valid: "
                                           f"{', '.join(sorted(allowed))}")
        if "at" in d and "after" in d:
            self.issue(where, "give 'at' or 'after', not both")
        at = self.seconds(d["at"], f"{where}.at") if "at" in d else None
        after = self.seconds(d["after"], f"{where}.after") if "after" in d else 0.0
        note = d.get("note", "")
        if not isinstance(note, str):
            self.issue(f"{where}.note", "expected text")
            note = ""
        cue = self.cue(d, kind, where)
        if cue is None:
            return None
        return Step(cue, at, after or 0.0, where, self.lines.line(where), note)

    def steps(self, raw: Any, where: str) -> tuple[Step, ...]:
        if not isinstance(raw, list) or not raw:
            self.issue(where, "expected a non-empty list of cues")
            return ()
        out = [self.step(d, f"{where}[{i}]") for i, d in enumerate(raw)]
        return tuple(s for s in out if s is not None)



def parse_show(data: Any, lines: LineMap, path: str, *, mapping: ButtonMap | str | None = None,
               clips: dict[str, float] | None = None, sounds: set[str] | None = None) -> Show:
    """Validate a parsed show. ``mapping`` overrides the show's own ``mapping`` entry;
    ``clips`` (name -> duration, s) and ``sounds`` default to the libraries in shows/."""
    issues: list[ShowIssue] = []

    def top(where: str, reason: str) -> None:
        issues.append(ShowIssue(path, lines.line(where), where, reason))

    if not isinstance(data, dict):
        raise ShowError([ShowIssue(path, 1, "<top>", "expected a mapping with format and cues")])
    for k in data:
        if k not in TOP_KEYS:
            top(str(k), f"unknown key; valid: {', '.join(TOP_KEYS)}")
    if data.get("format") != FORMAT:
        top("format", f"expected {FORMAT!r}, got {data.get('format')!r}")
    name = data.get("name", Path(path).stem)
    if not isinstance(name, str) or not name:
        top("name", "expected text")
    description = data.get("description", "")
    bm: ButtonMap | None = mapping if isinstance(mapping, ButtonMap) else None
    if bm is None:
        ref = mapping or data.get("mapping", "steamdeck")
        if not isinstance(ref, str):
            top("mapping", f"expected a button map name or path, got {ref!r}")
        else:
            candidate = Path(path).parent / ref
            try:
                bm = load_mapping(candidate if candidate.suffix and candidate.is_file() else ref)
            except MappingError as e:
                top("mapping", f"cannot load button map: {e}")
    parser = _Parser(path, lines, bm, clip_durations() if clips is None else clips,
                     sound_names() if sounds is None else sounds)
    steps = parser.steps(data.get("cues"), "cues")
    issues += parser.issues
    if unrolled_size(steps) > MAX_EVENTS:
        top("cues", f"the repeat blocks unroll to {unrolled_size(steps)} cues; "
                    f"at most {MAX_EVENTS}")
        raise ShowError(issues)
    events, end = schedule(steps)
    events.sort(key=lambda e: e.t)
    _check_holds(events, lambda e, r: issues.append(ShowIssue(path, e.line, e.field, r)))
    duration = end + TAIL_S
    if "duration" in data:
        d = data["duration"]
        if not _number(d) or d <= 0:
            top("duration", f"expected a positive number of seconds, got {d!r}")
        elif d < end:
            top("duration", f"{d} s ends before the last cue does ({end:.2f} s)")
        else:
            duration = float(d)
    if issues:
        raise ShowError(issues)
    assert bm is not None
    return Show(name, path, str(description), bm, duration, steps, tuple(events))


def resolve_show_path(path: Path | str) -> Path:
    """``demo`` -> shows/demo.yaml; any existing path is returned as is."""
    p = Path(path)
    if p.is_file() or p.suffix:
        return p
    return SHOWS_DIR / f"{p}.yaml"


def load_show(path: Path | str, **kwargs: Any) -> Show:
    """Load and validate a show file; raises ShowError listing every problem (``parse_show``)."""
    path = resolve_show_path(path)
    try:
        text = path.read_text()
    except OSError as e:
        raise ShowError([ShowIssue(str(path), None, "<file>", e.strerror or str(e))]) from None
    except UnicodeDecodeError as e:
        raise ShowError([ShowIssue(str(path), None, "<file>", f"not UTF-8 text ({e.reason} at "
                                                              f"byte {e.start})")]) from None
    try:
        data, lines = load_with_lines(text)
    except yaml.YAMLError as e:
        reason = " ".join(str(e).split())
        raise ShowError([ShowIssue(str(path), yaml_error_line(e), "<yaml>", reason)]) from None
    except RecursionError:
        raise ShowError([ShowIssue(str(path), None, "<yaml>", "nested too deeply")]) from None
    return parse_show(data, lines, str(path), **kwargs)
