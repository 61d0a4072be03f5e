"""Policy commands and show-function commands: the signals between engine and onboard.

``StandCommand`` is the paper's g_perp, ``WalkCommand`` its g_peri, and
``ShowCommand`` the show-function command nu. Each declares its ranges: the
engine clamps to them, the onboard side clamps again (it is the authority),
the training environments sample uniformly from them and the policy files
record them. Commands also have a rate: in training each field moves towards
its next random value by at most its full range per ``COMMAND_SWEEP_SECONDS``
(``sweep``), and the onboard switcher holds what a policy sees to that rate.

Orientation offsets are ZYX Euler angles stored as (roll, pitch, yaw), in
radians, expressed in path-frame coordinates. Heights are metres above the
ground. Head commands are offsets from the nominal configuration.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, fields

import numpy as np


@dataclass(frozen=True)
class Range:
    lower: float
    upper: float
    default: float = 0.0

    def clamp(self, x: float) -> float:
        return float(min(max(x, self.lower), self.upper))


class _Vector:
    """Shared behaviour of the command dataclasses: ranges, clamping, array form."""

    RANGES: dict[str, Range] = {}

    @classmethod
    @functools.cache  # per class; the commands cross the 50 Hz loop several times a tick
    def names(cls) -> tuple[str, ...]:
        return tuple(f.name for f in fields(cls))  # type: ignore[arg-type]

    def values(self) -> tuple[float, ...]:
        """The field values in field order (dataclasses.astuple without its deep copy)."""
        return tuple(getattr(self, n) for n in self.names())

    @classmethod
    def lower(cls) -> np.ndarray:
        return np.array([cls.RANGES[n].lower for n in cls.names()])

    @classmethod
    def upper(cls) -> np.ndarray:
        return np.array([cls.RANGES[n].upper for n in cls.names()])

    @classmethod
    def default(cls):
        return cls(*(cls.RANGES[n].default for n in cls.names()))

    @classmethod
    def from_array(cls, values) -> "_Vector":
        values = np.asarray(values, dtype=float).reshape(-1)
        if values.shape[0] != len(cls.names()):
            raise ValueError(f"{cls.__name__} needs {len(cls.names())} values, got {values.shape[0]}")
        return cls(*(float(v) for v in values))

    def to_array(self) -> np.ndarray:
        return np.array(self.values(), dtype=float)

    def clamped(self):
        """A copy inside the declared ranges; a non-finite value becomes the default."""
        out = []
        for name, value in zip(self.names(), self.values()):
            r = self.RANGES[name]
            out.append(r.clamp(value) if np.isfinite(value) else r.default)
        return type(self)(*out)

    def is_within_ranges(self) -> bool:
        a = self.to_array()
        return bool(np.all(np.isfinite(a)) and np.all(a >= self.lower()) and np.all(a <= self.upper()))


# A field's full range takes this long to sweep: the command rate the policies are trained on.
COMMAND_SWEEP_SECONDS = 1.0


def sweep_step(lower: np.ndarray, upper: np.ndarray, dt: float) -> np.ndarray:
    """The largest change per period ``dt`` (s) of each field with these bounds."""
    return (upper - lower) / COMMAND_SWEEP_SECONDS * dt


def sweep(current: np.ndarray, target: np.ndarray, step: np.ndarray) -> np.ndarray:
    """``current`` moved towards ``target`` by at most ``step`` per field."""
    return current + np.clip(target - current, -step, step)


_HEAD_RANGES = {
    "head_height": Range(-0.10, 0.05),  # m, offset from nominal
    "head_roll": Range(-0.4, 0.4),
    "head_pitch": Range(-0.7, 0.7),  # positive looks down
    "head_yaw": Range(-1.2, 1.2),  # positive looks left
}


@dataclass(frozen=True)
class StandCommand(_Vector):
    """g_perp = (dh_head, dtheta_head, h_torso, theta_torso)."""

    head_height: float = 0.0
    head_roll: float = 0.0
    head_pitch: float = 0.0
    head_yaw: float = 0.0
    torso_height: float = 0.34
    torso_roll: float = 0.0
    torso_pitch: float = 0.0
    torso_yaw: float = 0.0

    RANGES = {
        **_HEAD_RANGES,
        "torso_height": Range(0.25, 0.36, 0.34),
        "torso_roll": Range(-0.2, 0.2),
        "torso_pitch": Range(-0.25, 0.35),  # positive pitches forward
        "torso_yaw": Range(-0.45, 0.45),
    }


@dataclass(frozen=True)
class WalkCommand(_Vector):
    """g_peri = (dh_head, dtheta_head, v_xy, omega) in path coordinates."""

    head_height: float = 0.0
    head_roll: float = 0.0
    head_pitch: float = 0.0
    head_yaw: float = 0.0
    vx: float = 0.0
    vy: float = 0.0
    yaw_rate: float = 0.0

    RANGES = {
        **_HEAD_RANGES,
        "vx": Range(-0.3, 0.7),  # m/s
        "vy": Range(-0.4, 0.4),  # m/s, positive to the left
        "yaw_rate": Range(-1.8, 1.8),  # rad/s, positive turns left
    }


# The command each policy mode between standing and walking runs on.
MODE_COMMANDS: dict[str, type[_Vector]] = {"walk": WalkCommand, "stand": StandCommand}


def with_head_of(command: np.ndarray, ctype: type[_Vector], other: np.ndarray,
                 other_type: type[_Vector]) -> np.ndarray:
    """A copy of ``command`` (..., C) of ``ctype`` whose head fields (those of _HEAD_RANGES)
    are ``other``'s, a command of ``other_type``: where one policy's head command leaves off
    when another takes over."""
    out = np.array(command, dtype=float)
    out[..., [ctype.names().index(n) for n in _HEAD_RANGES]] = \
        np.asarray(other)[..., [other_type.names().index(n) for n in _HEAD_RANGES]]
    return out


@dataclass(frozen=True)
class ShowCommand(_Vector):
    """nu: antenna angles (rad), eye RGB (0..1), eye radii and lamp brightness (0..1 = 0..100 %)."""

    left_antenna: float = 0.0
    right_antenna: float = 0.0
    left_eye_r: float = 0.3
    left_eye_g: float = 0.8
    left_eye_b: float = 1.0
    right_eye_r: float = 0.3
    right_eye_g: float = 0.8
    right_eye_b: float = 1.0
    left_eye_radius: float = 1.0
    right_eye_radius: float = 1.0
    lamp: float = 0.0

    RANGES = {
        "left_antenna": Range(-1.5, 1.0),
        "right_antenna": Range(-1.5, 1.0),
        **{f"{side}_eye_{c}": Range(0.0, 1.0, d)
           for side in ("left", "right") for c, d in (("r", 0.3), ("g", 0.8), ("b", 1.0))},
        "left_eye_radius": Range(0.0, 1.0, 1.0),
        "right_eye_radius": Range(0.0, 1.0, 1.0),
        "lamp": Range(0.0, 1.0, 0.0),
    }
