"""Animation clips: keyframed tracks for the configuration and the show functions.

A clip (format ``puppet-clip/1``, documented in docs/clips.md) has a
duration, optional looping or sustain, tracks and audio markers. Each track
animates one or more channels of the engine's state vector:

* show functions, by ShowCommand field name (``left_antenna`` ... ``lamp``), or
  the groups ``antennas``, ``eyes_rgb``, ``left_eye_rgb``, ``right_eye_rgb``,
  ``eye_radius`` that set several channels with one key value;
* ``torso_position`` (x, y, z in path coordinates, m);
* ``torso_orientation`` (keys as ZYX (roll, pitch, yaw), rad; stored as quaternions);
* the neck and head joints by ROBOT joint name (rad, absolute).

Interpolation per track: ``step``, ``linear``, ``cubic`` (Hermite with
Catmull-Rom tangents; zero tangents at a flat or turning key and at the ends
of a non-looping clip, so holds do not overshoot) and ``slerp`` (orientation
only). A looping clip wraps seamlessly from its last key back to
its first. Loading validates everything and raises ``ClipError`` naming the
file, the track and the reason.
"""

from __future__ import annotations

import bisect
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

from puppet.animation import quat as Q
from puppet.control.commands import ShowCommand
from puppet.robot import ROBOT

FORMAT = "puppet-clip/1"
INTERPOLATIONS = ("step", "linear", "cubic", "slerp")

# The engine's flat state vector y = (nu, c): show functions, torso position, torso
# orientation (wxyz), neck joints in ROBOT order.
SHOW_CHANNELS: tuple[str, ...] = ShowCommand.names()
NECK_JOINTS: tuple[str, ...] = tuple(ROBOT.joint_names[i] for i in ROBOT.indices("neck"))
N_SHOW = len(SHOW_CHANNELS)
POS = N_SHOW  # 3 channels
QUAT = POS + 3  # 4 channels
NECK = QUAT + 4  # len(NECK_JOINTS) channels
STATE_SIZE = NECK + len(NECK_JOINTS)

_GROUPS: dict[str, tuple[str, ...]] = {
    "antennas": ("left_antenna", "right_antenna"),
    "eyes_rgb": tuple(f"{s}_eye_{c}" for s in ("left", "right") for c in "rgb"),
    "left_eye_rgb": tuple(f"left_eye_{c}" for c in "rgb"),
    "right_eye_rgb": tuple(f"right_eye_{c}" for c in "rgb"),
    "eye_radius": ("left_eye_radius", "right_eye_radius"),
}


@dataclass(frozen=True)
class TrackTarget:
    """Where a track writes: channel indices, key dimension, and the layer it blends with."""

    channels: tuple[int, ...]
    dim: int  # values per key (a group repeats its value over its channels)
    kind: str  # "show" (beta), "body" (alpha, linear), "orientation" (alpha, slerp)


def track_targets() -> dict[str, TrackTarget]:
    """Every valid track name and what it animates."""
    out: dict[str, TrackTarget] = {}
    for i, name in enumerate(SHOW_CHANNELS):
        out[name] = TrackTarget((i,), 1, "show")
    for group, names in _GROUPS.items():
        idx = tuple(SHOW_CHANNELS.index(n) for n in names)
        out[group] = TrackTarget(idx, 3 if group.endswith("rgb") else 1, "show")
    out["torso_position"] = TrackTarget((POS, POS + 1, POS + 2), 3, "body")
    out["torso_orientation"] = TrackTarget(tuple(range(QUAT, QUAT + 4)), 3, "orientation")
    for i, name in enumerate(NECK_JOINTS):
        out[name] = TrackTarget((NECK + i,), 1, "body")
    return out


TRACKS = track_targets()


class ClipError(ValueError):
    """A clip file is malformed: the message names the file, the track and the reason."""


@dataclass(frozen=True)
class AudioMarker:
    """Play ``sound`` when playback reaches ``t`` (s from the clip start)."""

    t: float
    sound: str


class Track:
    """One keyframed track, precompiled for fast evaluation.

    ``values`` are tuples (quaternions for orientation tracks). For a looping clip the
    key arrays are padded with wrapped copies so evaluation never needs to wrap.
    """

    def __init__(self, name: str, target: TrackTarget, interp: str, times: list[float],
                 values: list[tuple[float, ...]], duration: float, loop: bool) -> None:
        self.name = name
        self.target = target
        self.interp = interp
        self.first_time, self.last_time = times[0], times[-1]
        if target.kind == "orientation":
            # Same hemisphere as the previous key: slerp takes the short way round.
            fixed = [values[0]]
            for v in values[1:]:
                p = fixed[-1]
                fixed.append(v if sum(a * b for a, b in zip(p, v)) >= 0 else tuple(-c for c in v))
            values = fixed
        if loop and len(times) > 1:
            times = [times[-2] - duration, times[-1] - duration, *times,
                     times[0] + duration, times[1] + duration]
            values = [values[-2], values[-1], *values, values[0], values[1]]
            if target.kind == "orientation":
                values = self._rehemisphere(values)
        self.times = times
        self.values = values
        self.loop = loop
        self.tangents = self._tangents() if interp == "cubic" else None

    @staticmethod
    def _rehemisphere(values: list[tuple[float, ...]]) -> list[tuple[float, ...]]:
        out = [values[0]]
        for v in values[1:]:
            out.append(v if sum(a * b for a, b in zip(out[-1], v)) >= 0 else tuple(-c for c in v))
        return out

    def _tangents(self) -> list[tuple[float, ...]]:
        t, v = self.times, self.values
        n = len(t)
        out = []
        for k in range(n):
            if k == 0 or k == n - 1:
                out.append(tuple(0.0 for _ in v[k]))  # clamped ends (padded ends for loops)
            else:
                m = []
                for a, b, c in zip(v[k - 1], v[k], v[k + 1]):
                    s0, s1 = (b - a) / (t[k] - t[k - 1]), (c - b) / (t[k + 1] - t[k])
                    # Flat or turning key: zero tangent, so holds and extremes do not overshoot.
                    m.append(0.0 if s0 * s1 <= 0.0 else (c - a) / (t[k + 1] - t[k - 1]))
                out.append(tuple(m))
        return out

    def evaluate(self, tau: float) -> tuple[float, ...]:
        """The track's value at clip time ``tau`` (s); already wrapped into [0, duration) for loops."""
        times, values = self.times, self.values
        if len(times) == 1:
            return values[0]
        if not self.loop:
            if tau <= times[0]:
                return values[0]
            if tau >= times[-1]:
                return values[-1]
        k = bisect.bisect_right(times, tau) - 1
        t0, t1 = times[k], times[k + 1]
        a, b = values[k], values[k + 1]
        interp = self.interp
        if interp == "step":
            return a
        u = (tau - t0) / (t1 - t0)
        if interp == "linear":
            if len(a) == 1:
                return (a[0] + u * (b[0] - a[0]),)
            return tuple([x + u * (y - x) for x, y in zip(a, b)])
        if interp == "slerp":
            return Q.slerp(a, b, u)  # type: ignore[arg-type]
        # Cubic Hermite with Catmull-Rom tangents (float literals: mixed int/float arithmetic is
        # slower in CPython, and gives the same results).
        h = t1 - t0
        u2 = u * u
        u3 = u2 * u
        h00, h01 = 2.0 * u3 - 3.0 * u2 + 1.0, -2.0 * u3 + 3.0 * u2
        h10, h11 = h * (u3 - 2.0 * u2 + u), h * (u3 - u2)
        ma, mb = self.tangents[k], self.tangents[k + 1]  # type: ignore[index]
        if len(a) == 1:
            return (h00 * a[0] + h10 * ma[0] + h01 * b[0] + h11 * mb[0],)
        return tuple([h00 * x + h10 * p + h01 * y + h11 * q for x, y, p, q in zip(a, b, ma, mb)])


@dataclass(frozen=True)
class Clip:
    """A validated clip. ``sustain``: hold the last frame (no blend-out) until released."""

    name: str
    duration: float
    loop: bool
    sustain: bool
    tracks: tuple[Track, ...]
    audio: tuple[AudioMarker, ...]
    description: str = ""
    path: str = ""

    def local_time(self, tau: float) -> float:
        """Clip time for playback time ``tau``: wrapped for loops, clamped otherwise."""
        if self.loop:
            return tau % self.duration
        # min(max(tau, 0.0), duration) as conditionals: cheaper than the builtins per tick.
        tau = 0.0 if 0.0 > tau else tau
        return self.duration if self.duration < tau else tau

    def sample(self, tau: float) -> list[tuple[Track, tuple[float, ...]]]:
        """(track, value) for every track at playback time ``tau`` (s)."""
        lt = self.local_time(tau)
        return [(track, track.evaluate(lt)) for track in self.tracks]

    def markers_between(self, tau0: float, tau1: float) -> list[AudioMarker]:
        """Markers reached in the playback interval (tau0, tau1]; loops repeat their markers."""
        if tau1 <= tau0 or not self.audio:
            return []
        out = []
        if self.loop:
            d = self.duration
            start = math.floor(tau0 / d) if tau0 >= 0 else -1
            for cycle in range(start, math.floor(tau1 / d) + 1):
                out += [m for m in self.audio if tau0 < cycle * d + m.t <= tau1]
        else:
            out = [m for m in self.audio if tau0 < m.t <= tau1]
        return out


def _number(x: Any) -> bool:
    """A finite number that fits a float (not a bool, not an integer past the float range)."""
    try:
        return isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x)
    except OverflowError:
        return False


def _parse_track(fail, name: str, spec: Any, duration: float, loop: bool) -> Track:
    key = f"tracks.{name}"
    target = TRACKS.get(name)
    if target is None:
        raise fail(key, f"unknown track; valid: {', '.join(TRACKS)}")
    if not isinstance(spec, dict):
        raise fail(key, "expected a mapping with 'interp' and 'keys'")
    for k in spec:
        if k not in ("interp", "keys"):
            raise fail(f"{key}.{k}", "unknown key; valid: interp, keys")
    interp = spec.get("interp", "linear")
    if interp not in INTERPOLATIONS:
        raise fail(f"{key}.interp", f"unknown interpolation {interp!r}; valid: {', '.join(INTERPOLATIONS)}")
    if target.kind == "orientation" and interp not in ("slerp", "step"):
        raise fail(f"{key}.interp", f"an orientation track needs 'slerp' or 'step', got {interp!r}")
    if target.kind != "orientation" and interp == "slerp":
        raise fail(f"{key}.interp", "'slerp' is for torso_orientation only")
    keys = spec.get("keys")
    if not isinstance(keys, list) or not keys:
        raise fail(f"{key}.keys", "expected a non-empty list of [time, value]")
    times: list[float] = []
    values: list[tuple[float, ...]] = []
    for i, kv in enumerate(keys):
        where = f"{key}.keys[{i}]"
        if not isinstance(kv, list) or len(kv) != 2 or not _number(kv[0]):
            raise fail(where, "expected [time, value]")
        t, v = float(kv[0]), kv[1]
        if times and t <= times[-1]:
            raise fail(where, f"time {t} does not increase (previous {times[-1]})")
        if t < 0 or t > duration or (loop and t >= duration):
            bound = "[0, duration)" if loop else "[0, duration]"
            raise fail(where, f"time {t} outside {bound}, duration {duration}")
        if target.dim == 1:
            if not _number(v):
                raise fail(where, f"expected a number, got {v!r}")
            v = (float(v),)
        else:
            if not isinstance(v, list) or len(v) != target.dim or not all(_number(x) for x in v):
                raise fail(where, f"expected a list of {target.dim} numbers, got {v!r}")
            v = tuple(float(x) for x in v)
        if target.kind == "orientation":
            values.append(Q.from_zyx(*v))
        else:
            for ch in target.channels:
                if ch < N_SHOW:
                    r = ShowCommand.RANGES[SHOW_CHANNELS[ch]]
                    comp = v[target.channels.index(ch) % target.dim]
                    if not r.lower <= comp <= r.upper:
                        raise fail(where, f"{SHOW_CHANNELS[ch]} = {comp} outside [{r.lower}, {r.upper}]")
            if name in NECK_JOINTS:
                j = ROBOT.joints[ROBOT.index(name)]
                if not j.lower <= v[0] <= j.upper:
                    raise fail(where, f"{name} = {v[0]} outside the joint range [{j.lower}, {j.upper}]")
            values.append(v)
        times.append(t)
    if target.dim != len(target.channels) and target.kind == "show":
        # A group: repeat the key value over its channels.
        reps = len(target.channels) // target.dim
        values = [v * reps for v in values]
        target = TrackTarget(target.channels, len(target.channels), "show")
    return Track(name, target, interp, times, values, duration, loop)


def parse_clip(data: Any, path: Path | str = "<memory>") -> Clip:
    """Validate a clip given as parsed YAML; raises ClipError (file, track or key, reason)."""

    def fail(key: str, reason: str) -> ClipError:
        return ClipError(f"{path}: {key}: {reason}")

    if not isinstance(data, dict):
        raise fail("<top>", "expected a mapping")
    known = ("format", "name", "duration", "loop", "sustain", "description", "tracks", "audio")
    for k in data:
        if k not in known:
            raise fail(str(k), f"unknown key; valid: {', '.join(known)}")
    if data.get("format") != FORMAT:
        raise fail("format", f"expected {FORMAT!r}, got {data.get('format')!r}")
    name = data.get("name")
    if not isinstance(name, str) or not name:
        raise fail("name", "missing or not a string")
    duration = data.get("duration")
    if not _number(duration) or duration <= 0:
        raise fail("duration", f"expected a positive number of seconds, got {duration!r}")
    duration = float(duration)
    loop, sustain = data.get("loop", False), data.get("sustain", False)
    if not isinstance(loop, bool) or not isinstance(sustain, bool):
        raise fail("loop" if not isinstance(loop, bool) else "sustain", "expected true or false")
    if loop and sustain:
        raise fail("sustain", "a clip cannot both loop and sustain")
    tracks_raw = data.get("tracks")
    if not isinstance(tracks_raw, dict) or not tracks_raw:
        raise fail("tracks", "expected a non-empty mapping of track name -> track")
    tracks = [_parse_track(fail, str(n), s, duration, loop) for n, s in tracks_raw.items()]
    channels: dict[int, str] = {}
    for tr in tracks:
        for ch in tr.target.channels:
            if ch in channels:
                raise fail(f"tracks.{tr.name}", f"animates a channel that {channels[ch]} already does")
            channels[ch] = tr.name
    audio = []
    markers = data.get("audio", []) or []
    if not isinstance(markers, list):
        raise fail("audio", "expected a list of {t: seconds, sound: name}")
    for i, m in enumerate(markers):
        where = f"audio[{i}]"
        if not isinstance(m, dict) or set(m) != {"t", "sound"}:
            raise fail(where, "expected {t: seconds, sound: name}")
        if not _number(m["t"]) or not 0 <= m["t"] <= duration:
            raise fail(f"{where}.t", f"expected a time in [0, {duration}], got {m['t']!r}")
        if not isinstance(m["sound"], str) or not m["sound"]:
            hint = (" (YAML reads a bare yes or no as true or false: quote it)"
                    if isinstance(m["sound"], bool) else "")
            raise fail(f"{where}.sound", f"expected a sound name, got {m['sound']!r}{hint}")
        audio.append(AudioMarker(float(m["t"]), m["sound"]))
    return Clip(name, duration, loop, sustain, tuple(tracks),
                tuple(sorted(audio, key=lambda m: m.t)), str(data.get("description", "")), str(path))


def load_clip(path: Path | str) -> Clip:
    """Load and validate one clip file."""
    path = Path(path)
    try:
        data = yaml.safe_load(path.read_text())
    except OSError as e:
        raise ClipError(f"{path}: <file>: {e.strerror}") from None
    except UnicodeDecodeError as e:
        raise ClipError(f"{path}: <file>: not UTF-8 text ({e.reason} at byte {e.start})") from None
    except yaml.YAMLError as e:
        raise ClipError(f"{path}: <yaml>: {e}") from None
    except RecursionError:
        raise ClipError(f"{path}: <yaml>: nested too deeply") from None
    clip = parse_clip(data, path)
    if clip.name != path.stem:
        raise ClipError(f"{path}: name: {clip.name!r} must match the file name {path.stem!r}")
    return clip
