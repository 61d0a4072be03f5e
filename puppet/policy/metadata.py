"""The contract a policy file carries: its metadata, and its check against the robot.

Every ONNX policy file holds these keys in its ``metadata_props``, each value a
JSON text (see docs/onboard.md for the full table)::

    puppet.schema       1
    puppet.kind         "perpetual" | "periodic" | "episodic"
    puppet.name         "standing", "walking" or the episodic motion's name
    puppet.observation  ObservationLayout.to_metadata()
    puppet.command      {"type", "names", "lower", "upper", "default"} (null for episodic)
    puppet.phase        {"features", "size", "harmonics" | "bases", "sigma"}
    puppet.action       {"scale", "nominal", "clip"}  (J numbers each, clip one number)
    puppet.joints       the joint names, in the policy's action order
    puppet.rates        {"policy_hz", "lowlevel_hz", "filter_cutoff_hz"}
    puppet.duration     s, episodic motions (null otherwise)
    puppet.robot        {"name", "hash"}  (ROBOT.hash())
    puppet.provenance   {"task", "iterations", "samples", "wall_seconds", "commit"}
    puppet.walk         periodic only: {"phase_rate": PhaseRateTable, "double_support":
                        [[start, end], ...], "left_step_phase", "right_step_phase"}

``PolicyMetadata.for_robot`` writes it from the robot description (export);
``PolicyMetadata.from_props`` reads it back and ``check_robot`` refuses a file
that does not match this robot, naming the file, the field and the reason.
"""

from __future__ import annotations

import functools
import json
import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from puppet.control import phase as phase_features
from puppet.control.observation import COMMAND_TYPES, KINDS, ObservationLayout
from puppet.control.phase import PhaseRateTable
from puppet.robot import FILTER_CUTOFF_HZ, LOWLEVEL_RATE_HZ, POLICY_RATE_HZ, ROBOT, RobotDescription
from puppet.control.modes import episodic_mode

SCHEMA_VERSION = 1
PREFIX = "puppet."
FIELDS = ("schema", "kind", "name", "observation", "command", "phase", "action", "joints", "rates",
          "duration", "robot", "provenance", "walk")
DEFAULT_ACTION_CLIP = 4.0  # the training environment's clip on raw actions


class PolicyFileError(ValueError):
    """A policy file is refused; ``path``, ``field`` and ``reason`` say where and why."""

    def __init__(self, path: str, field_name: str, reason: str):
        super().__init__(f"{path}: field {field_name!r}: {reason}")
        self.path, self.field, self.reason = str(path), field_name, reason


@dataclass(frozen=True)
class WalkTiming:
    """What the runtime needs of the walking reference: the phase rate over the velocity
    command, the double-support windows (phase intervals [start, end) where both feet are
    down) and the phases at which a left and a right step start."""

    phase_rate: PhaseRateTable
    double_support: tuple[tuple[float, float], ...]
    left_step_phase: float
    right_step_phase: float

    def in_double_support(self, phase):
        """Whether ``phase`` (a float, or an array of them) lies in a double-support window."""
        p = phase % 1.0
        inside = False
        for start, end in self.double_support:  # & and |: the same for floats and arrays
            inside = inside | ((start <= p) & (p < end))
        return inside

    def to_metadata(self) -> dict:
        return {"phase_rate": self.phase_rate.to_metadata(),
                "double_support": [list(w) for w in self.double_support],
                "left_step_phase": self.left_step_phase, "right_step_phase": self.right_step_phase}

    @classmethod
    def from_metadata(cls, d: Any) -> "WalkTiming":
        if not isinstance(d, dict):
            raise ValueError("must be an object")
        table = PhaseRateTable.from_metadata(d.get("phase_rate"))
        windows = d.get("double_support")
        if (not isinstance(windows, list) or not windows
                or not all(isinstance(w, list) and len(w) == 2 for w in windows)):
            raise ValueError("double_support must be a non-empty list of [start, end] pairs")
        ds = tuple((float(a), float(b)) for a, b in windows)
        if not all(0.0 <= a < b <= 1.0 for a, b in ds):
            raise ValueError(f"double_support windows {ds} must satisfy 0 <= start < end <= 1")
        steps = []
        for key in ("left_step_phase", "right_step_phase"):
            x = d.get(key)
            if not isinstance(x, (int, float)) or isinstance(x, bool) or not 0.0 <= x < 1.0:
                raise ValueError(f"{key} must be a number in [0, 1), got {x!r}")
            steps.append(float(x))
        return cls(table, ds, *steps)


@dataclass(frozen=True)
class PolicyMetadata:
    kind: str
    name: str
    observation: dict
    command: dict | None
    phase: dict
    action: dict
    joints: tuple[str, ...]
    rates: dict
    duration: float | None
    robot: dict
    provenance: dict = field(default_factory=dict)
    walk: WalkTiming | None = None
    schema: int = SCHEMA_VERSION

    # -- writing ----------------------------------------------------------------------------
    @classmethod
    def for_robot(cls, kind: str, name: str, provenance: dict | None = None, *,
                  duration: float | None = None, walk: WalkTiming | None = None,
                  action_clip: float = DEFAULT_ACTION_CLIP,
                  robot: RobotDescription = ROBOT) -> "PolicyMetadata":
        """The metadata of a policy of ``kind`` trained for ``robot`` (what export writes)."""
        layout = ObservationLayout.for_kind(kind, robot)
        if kind == "episodic" and (duration is None or not duration > 0):
            raise ValueError(f"episodic policy {name!r} needs a duration > 0 s, got {duration!r}")
        if kind == "periodic" and walk is None:
            raise ValueError(f"walking policy {name!r} needs the walk timing (phase rate, "
                             "double support, step phases)")
        ctype = COMMAND_TYPES[kind]
        command = None if ctype is None else {
            "type": ctype.__name__, "names": list(ctype.names()), "lower": ctype.lower().tolist(),
            "upper": ctype.upper().tolist(), "default": ctype.default().to_array().tolist()}
        return cls(
            kind=kind, name=name, observation=layout.to_metadata(), command=command,
            phase=phase_metadata(kind),
            action={"scale": robot.action_scale.tolist(), "nominal": robot.nominal.tolist(),
                    "clip": float(action_clip)},
            joints=robot.joint_names,
            rates={"policy_hz": POLICY_RATE_HZ, "lowlevel_hz": LOWLEVEL_RATE_HZ,
                   "filter_cutoff_hz": FILTER_CUTOFF_HZ},
            duration=None if duration is None else float(duration),
            robot={"name": robot.name, "hash": robot.hash()},
            provenance=dict(provenance or {}),
            walk=walk if kind == "periodic" else None)

    def to_props(self) -> dict[str, str]:
        """ONNX ``metadata_props``: one JSON text per field, keys prefixed ``puppet.``."""
        values = {"schema": self.schema, "kind": self.kind, "name": self.name,
                  "observation": self.observation, "command": self.command, "phase": self.phase,
                  "action": self.action, "joints": list(self.joints), "rates": self.rates,
                  "duration": self.duration, "robot": self.robot, "provenance": self.provenance,
                  "walk": None if self.walk is None else self.walk.to_metadata()}
        return {PREFIX + k: json.dumps(v, allow_nan=False) for k, v in values.items()}

    # -- reading ----------------------------------------------------------------------------
    @classmethod
    def from_props(cls, props: dict[str, str], path: str) -> "PolicyMetadata":
        """Parse ``metadata_props``; raises PolicyFileError for a missing or malformed field."""
        raw: dict[str, Any] = {}
        for name in FIELDS:
            key = PREFIX + name
            if key not in props:
                raise PolicyFileError(path, key, "missing (not a puppet policy file, or exported "
                                      "by an older tool: re-export it with sim/export.py)")
            try:
                raw[name] = json.loads(props[key])
            except json.JSONDecodeError as e:
                raise PolicyFileError(path, key, f"not valid JSON ({e})") from None
        if raw["schema"] != SCHEMA_VERSION:
            raise PolicyFileError(path, PREFIX + "schema",
                                  f"version {raw['schema']!r}, this runtime reads {SCHEMA_VERSION}")
        kind = raw["kind"]
        if kind not in KINDS:
            raise PolicyFileError(path, PREFIX + "kind", f"{kind!r}; valid: {', '.join(KINDS)}")
        _need(path, "name", raw["name"], str)
        for name in ("observation", "phase", "action", "rates", "robot", "provenance"):
            _need(path, name, raw[name], dict)
        _need(path, "joints", raw["joints"], list)
        duration = raw["duration"]
        if kind == "episodic":
            if not _finite_numbers([duration], 1) or not duration > 0:
                raise PolicyFileError(path, PREFIX + "duration",
                                      f"an episodic policy needs a duration > 0 s, got {duration!r}")
            duration = float(duration)
        walk = None
        if kind == "periodic":
            try:
                walk = WalkTiming.from_metadata(raw["walk"])
            except (ValueError, TypeError, KeyError, OverflowError) as e:
                raise PolicyFileError(path, PREFIX + "walk", str(e) or type(e).__name__) from None
        return cls(kind=kind, name=raw["name"], observation=raw["observation"],
                   command=raw["command"], phase=raw["phase"], action=raw["action"],
                   joints=tuple(raw["joints"]), rates=raw["rates"], duration=duration,
                   robot=raw["robot"], provenance=raw["provenance"], walk=walk, schema=raw["schema"])

    def check_robot(self, path: str, robot: RobotDescription = ROBOT) -> None:
        """Refuse (PolicyFileError) a policy that was not trained for ``robot``."""
        if self.robot.get("hash") != robot.hash():
            raise PolicyFileError(path, PREFIX + "robot", f"robot hash {self.robot.get('hash')!r}, "
                                  f"this robot is {robot.hash()!r} (the robot description changed "
                                  "since training: retrain or re-export)")
        if self.joints != robot.joint_names:
            raise PolicyFileError(path, PREFIX + "joints", f"joint names {list(self.joints)} differ "
                                  f"from the robot's {list(robot.joint_names)}")
        expected = ObservationLayout.for_kind(self.kind, robot).to_metadata()
        if self.observation != json.loads(json.dumps(expected)):
            blocks = self.observation.get("blocks")
            raise PolicyFileError(path, PREFIX + "observation",
                                  f"layout {blocks} (size {_layout_size(blocks)}) differs "
                                  f"from this runtime's {expected['blocks']} (size "
                                  f"{ObservationLayout.for_kind(self.kind, robot).size})")
        if self.phase != phase_metadata(self.kind):
            raise PolicyFileError(path, PREFIX + "phase",
                                  f"{self.phase} differs from this runtime's {phase_metadata(self.kind)}")
        for key, ours in (("scale", robot.action_scale), ("nominal", robot.nominal)):
            theirs = self.action.get(key)
            if not _finite_numbers(theirs, robot.num_joints) or not np.allclose(
                    theirs, ours, rtol=0, atol=1e-9):
                raise PolicyFileError(path, PREFIX + "action", f"{key} {theirs} differs from the "
                                      f"robot's {ours.tolist()}")
        clip = self.action.get("clip")
        if not _finite_numbers([clip], 1) or not clip > 0:
            raise PolicyFileError(path, PREFIX + "action", f"clip must be a number > 0, got {clip!r}")
        ours = {"policy_hz": POLICY_RATE_HZ, "lowlevel_hz": LOWLEVEL_RATE_HZ,
                "filter_cutoff_hz": FILTER_CUTOFF_HZ}
        if self.rates != ours:
            raise PolicyFileError(path, PREFIX + "rates", f"{self.rates} differ from {ours}")
        self._check_command(path)

    def _check_command(self, path: str) -> None:
        ctype = COMMAND_TYPES[self.kind]
        key = PREFIX + "command"
        if ctype is None:
            if self.command is not None:
                raise PolicyFileError(path, key, "an episodic policy takes no command (must be null)")
            return
        c = self.command
        if not isinstance(c, dict) or c.get("names") != list(ctype.names()):
            names = c.get("names") if isinstance(c, dict) else c
            raise PolicyFileError(path, key, f"names {names} differ from {list(ctype.names())} "
                                  f"({ctype.__name__})")
        n = len(ctype.names())
        for part in ("lower", "upper", "default"):
            v = c.get(part)
            if not _finite_numbers(v, n):
                raise PolicyFileError(path, key, f"{part} must be {n} finite numbers, got {v!r}")
        lo, hi, d = (np.array(c[p], dtype=float) for p in ("lower", "upper", "default"))
        if np.any(lo > hi) or np.any(d < lo) or np.any(d > hi):
            raise PolicyFileError(path, key, "needs lower <= default <= upper for every field")

    # -- convenience ----------------------------------------------------------------------
    @property
    def layout(self) -> ObservationLayout:
        return ObservationLayout.for_kind(self.kind)

    @property
    def mode(self) -> str:
        """The switcher's name for this policy: stand, walk or episodic:<name>."""
        return {"perpetual": "stand", "periodic": "walk"}.get(self.kind, episodic_mode(self.name))

    def command_bounds(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(lower, upper, default) of the trained command ranges, read-only; empty for episodic."""
        return self._command_bounds

    @functools.cached_property
    def _command_bounds(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        # Built once: the switcher clamps a command with these every 50 Hz tick.
        parts = ("lower", "upper", "default")
        bounds = tuple(np.zeros(0) if self.command is None else np.array(self.command[p], dtype=float)
                       for p in parts)
        for b in bounds:
            b.flags.writeable = False
        return bounds


def phase_metadata(kind: str) -> dict:
    """The phase-feature description of a policy kind (what the observation's phase block holds)."""
    size = phase_features.FEATURE_SIZES[kind]
    if kind == "periodic":
        return {"features": "harmonics", "size": size, "harmonics": list(phase_features.HARMONICS)}
    if kind == "episodic":
        n = phase_features.EPISODIC_BASES
        return {"features": "gaussian", "size": size, "bases": n, "sigma": 1.0 / n}
    return {"features": "none", "size": 0}


def _finite_numbers(v: Any, n: int) -> bool:
    """Whether ``v`` is a list of ``n`` finite numbers that fit a float (no bools)."""
    if not isinstance(v, list) or len(v) != n:
        return False
    try:
        return all(isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x)
                   for x in v)
    except OverflowError:  # an integer too large for a float
        return False


def _layout_size(blocks: Any) -> Any:
    """The size of an observation layout's blocks as written, or "?" when malformed."""
    try:
        return sum(int(n) for _, n in blocks)
    except (TypeError, ValueError, OverflowError):
        return "?"


def _need(path: str, name: str, value: Any, typ: type) -> None:
    if not isinstance(value, typ):
        raise PolicyFileError(path, PREFIX + name,
                              f"must be a JSON {typ.__name__}, got {type(value).__name__}")
