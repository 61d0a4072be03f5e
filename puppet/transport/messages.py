"""Typed wire messages: one frozen dataclass per message type, kept apart from Zenoh.

Each message has a ``TYPE`` tag and the common header fields ``seq``, ``t``,
``sender`` and ``robot`` (filled in by the publisher). ``to_dict`` gives the
flat JSON object that goes on the wire (see docs/protocol.md); ``from_dict``
validates a received object and raises ``Rejected`` with one drop reason.
Command values outside their declared ranges do not reject a message: their
dotted names land in ``flags`` and the consumer clamps.

Command vectors reuse the dataclasses of ``puppet.control.commands``; the
per-joint telemetry arrays follow the joint order of ``puppet.robot.ROBOT``.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, field, fields
from typing import Any, ClassVar

from puppet.control.commands import Range, ShowCommand, StandCommand, WalkCommand, _Vector
from puppet.input.frame import InputFrame
from puppet.robot import ROBOT
from puppet.transport import validate as v
from puppet.transport.keys import PROTOCOL_VERSION, ROLES, check_name
from puppet.transport.validate import Rejected

HEADER_FIELDS = ("type", "version", "robot", "sender", "seq", "t")

POLICY_MODES = ("stand", "walk", "episodic")
AUDIO_ACTIONS = ("play", "stop", "level")
AUDIO_LEVELS = ("full", "half", "mute", "toggle")
CUES = ("stand", "walk", "clip", "episodic", "audio", "motion_stop")
GAIN_RANGE = Range(0.0, 2.0, 1.0)  # linear clip gain
UNIT_RANGE = Range(-1.0, 1.0)  # stick axes
POSITIVE_UNIT_RANGE = Range(0.0, 1.0)  # triggers, touch positions and pressure
TRIGGER_AXES = ("lefttrigger", "righttrigger")


def _vector_dict(cmd: _Vector) -> dict[str, float]:
    return {n: float(x) for n, x in zip(cmd.names(), cmd.values())}


def _vector(d: dict, name: str, cls: type[_Vector], flags: list[str]) -> Any:
    """Parse the object ``d[name]`` holding every field of the command dataclass ``cls``."""
    o = v.obj(d, name)
    values = []
    for n in cls.names():
        if n not in o:
            raise Rejected("missing_field", f"{name}.{n}")
        x = v.as_number(o[n], f"{name}.{n}")
        values.append(v.check_range(x, cls.RANGES[n], f"{name}.{n}", flags))
    extra = set(o) - set(cls.names())
    if extra:
        raise Rejected("bad_field", f"{name} has unknown fields {sorted(extra)}")
    return cls(*values)


@dataclass(frozen=True, kw_only=True)
class Message:
    """Common header. ``t``: sender's wall clock, seconds since the Unix epoch."""

    TYPE: ClassVar[str] = ""
    seq: int = 0
    t: float = 0.0
    sender: str = ""
    robot: str = ""
    flags: tuple[str, ...] = field(default=(), compare=False)

    def body(self) -> dict[str, Any]:
        """The type-specific fields as JSON values."""
        raise NotImplementedError

    @classmethod
    def parse_body(cls, d: dict, flags: list[str]) -> dict[str, Any]:
        """Validate the type-specific fields of ``d``; return constructor keyword arguments."""
        raise NotImplementedError

    def to_dict(self) -> dict[str, Any]:
        return {"type": self.TYPE, "version": PROTOCOL_VERSION, "robot": self.robot,
                "sender": self.sender, "seq": self.seq, "t": self.t, **self.body()}


@dataclass(frozen=True, kw_only=True)
class PolicyMsg(Message):
    """Mode request and both policy commands (operator -> onboard, every engine tick).

    ``mode``: requested policy ("stand", "walk", "episodic"); ``motion`` names the
    episodic motion. ``motion_stop``, ``home`` and ``resume`` are requests; the
    onboard safety logic decides what they do.
    """

    TYPE: ClassVar[str] = "policy"
    mode: str = "stand"
    motion: str | None = None
    stand: StandCommand = field(default_factory=StandCommand)
    walk: WalkCommand = field(default_factory=WalkCommand)
    motion_stop: bool = False
    home: bool = False
    resume: bool = False

    def body(self) -> dict[str, Any]:
        return {"mode": self.mode, "motion": self.motion, "stand": _vector_dict(self.stand),
                "walk": _vector_dict(self.walk), "motion_stop": self.motion_stop,
                "home": self.home, "resume": self.resume}

    @classmethod
    def parse_body(cls, d: dict, flags: list[str]) -> dict[str, Any]:
        mode = v.string(d, "mode", choices=POLICY_MODES)
        motion = v.string(d, "motion", optional=True)
        if mode == "episodic" and motion is None:
            raise Rejected("missing_field", "motion (required when mode is episodic)")
        return {"mode": mode, "motion": motion,
                "stand": _vector(d, "stand", StandCommand, flags),
                "walk": _vector(d, "walk", WalkCommand, flags),
                "motion_stop": v.boolean(d, "motion_stop"), "home": v.boolean(d, "home"),
                "resume": v.boolean(d, "resume")}


@dataclass(frozen=True, kw_only=True)
class ShowMsg(Message):
    """Show-function command nu (operator -> onboard)."""

    TYPE: ClassVar[str] = "show"
    show: ShowCommand = field(default_factory=ShowCommand)

    def body(self) -> dict[str, Any]:
        return {"show": _vector_dict(self.show)}

    @classmethod
    def parse_body(cls, d: dict, flags: list[str]) -> dict[str, Any]:
        return {"show": _vector(d, "show", ShowCommand, flags)}


@dataclass(frozen=True, kw_only=True)
class AudioMsg(Message):
    """Audio command: play a clip by name, stop one (or all), or set the output level."""

    TYPE: ClassVar[str] = "audio"
    action: str = "play"
    clip: str | None = None
    gain: float = 1.0
    level: str | None = None

    def body(self) -> dict[str, Any]:
        return {"action": self.action, "clip": self.clip, "gain": self.gain, "level": self.level}

    @classmethod
    def parse_body(cls, d: dict, flags: list[str]) -> dict[str, Any]:
        action = v.string(d, "action", choices=AUDIO_ACTIONS)
        clip = v.string(d, "clip", optional=True)
        level = v.string(d, "level", choices=AUDIO_LEVELS, optional=True)
        gain = v.number(d, "gain", default=1.0, optional=True)
        v.check_range(gain, GAIN_RANGE, "gain", flags)
        if action == "play" and clip is None:
            raise Rejected("missing_field", "clip (required when action is play)")
        if action == "level" and level is None:
            raise Rejected("missing_field", "level (required when action is level)")
        return {"action": action, "clip": clip, "gain": gain, "level": level}


@dataclass(frozen=True, kw_only=True)
class InputMsg(Message):
    """One operator InputFrame, as ``InputFrame.to_dict()`` gives it (puppet/input/frame.py).

    Checked with ``InputFrame.from_dict``; every number must be finite. Sticks
    outside -1..1, triggers, touch positions and pressures outside 0..1 are flagged.
    """

    TYPE: ClassVar[str] = "input"
    frame: dict[str, Any] = field(default_factory=dict)

    def body(self) -> dict[str, Any]:
        return {"frame": self.frame}

    def to_frame(self) -> InputFrame:
        return InputFrame.from_dict(self.frame)

    @classmethod
    def parse_body(cls, d: dict, flags: list[str]) -> dict[str, Any]:
        frame = v.obj(d, "frame")
        v.all_finite(frame, "frame")
        axes = frame.get("axes", {})
        if isinstance(axes, dict) and any(isinstance(x, bool) for x in axes.values()):
            raise Rejected("bad_field", "frame.axes values must be numbers")
        try:
            parsed = InputFrame.from_dict(frame)
        except (ValueError, TypeError) as e:
            raise Rejected("bad_field", f"frame: {e}") from None
        for name, x in parsed.axes.items():
            r = UNIT_RANGE if name not in TRIGGER_AXES else POSITIVE_UNIT_RANGE
            v.check_range(x, r, f"frame.axes.{name}", flags)
        for i, tc in enumerate(parsed.touches):
            for attr in ("x", "y", "pressure"):
                v.check_range(getattr(tc, attr), POSITIVE_UNIT_RANGE,
                              f"frame.touches[{i}].{attr}", flags)
        return {"frame": frame}


@dataclass(frozen=True, kw_only=True)
class CueMsg(Message):
    """A high-level show cue for remote control (see docs/protocol.md for each cue's fields)."""

    TYPE: ClassVar[str] = "cue"
    cue: str = "stand"
    name: str | None = None
    vx: float = 0.0
    vy: float = 0.0
    yaw_rate: float = 0.0
    duration: float | None = None
    gain: float = 1.0

    def body(self) -> dict[str, Any]:
        return {"cue": self.cue, "name": self.name, "vx": self.vx, "vy": self.vy,
                "yaw_rate": self.yaw_rate, "duration": self.duration, "gain": self.gain}

    @classmethod
    def parse_body(cls, d: dict, flags: list[str]) -> dict[str, Any]:
        cue = v.string(d, "cue", choices=CUES)
        name = v.string(d, "name", optional=True)
        if cue in ("clip", "episodic", "audio") and name is None:
            raise Rejected("missing_field", f"name (required for cue {cue!r})")
        out: dict[str, Any] = {"cue": cue, "name": name}
        for n in ("vx", "vy", "yaw_rate"):
            out[n] = v.check_range(v.number(d, n, default=0.0, optional=True),
                                   WalkCommand.RANGES[n], n, flags)
        out["duration"] = v.optional_number(d, "duration")
        if out["duration"] is not None and out["duration"] <= 0:
            raise Rejected("bad_field", "duration must be > 0 seconds or null")
        out["gain"] = v.check_range(v.number(d, "gain", default=1.0, optional=True),
                                    GAIN_RANGE, "gain", flags)
        return out


JOINT_ARRAYS = ("q", "qdot", "q_des", "tau", "tau_limit", "motor_temp")


@dataclass(frozen=True, kw_only=True)
class StateMsg(Message):
    """Telemetry (onboard -> operator, 50 Hz). Joint arrays follow ROBOT.joint_names.

    Units: q, q_des rad; qdot rad/s; tau, tau_limit N m; motor_temp deg C;
    path_frame (x m, y m, yaw rad); battery_v V; phase cycle fraction in [0, 1)
    or null. ``link`` is the onboard's view of the operator link (LinkStats).
    """

    TYPE: ClassVar[str] = "state"
    policy: str = "stand"
    phase: float | None = None
    path_frame: tuple[float, float, float] = (0.0, 0.0, 0.0)
    q: tuple[float, ...] = ()
    qdot: tuple[float, ...] = ()
    q_des: tuple[float, ...] = ()
    tau: tuple[float, ...] = ()
    tau_limit: tuple[float, ...] = ()
    motor_temp: tuple[float, ...] = ()
    battery_v: float = 0.0
    link: dict[str, Any] = field(default_factory=dict)
    faults: tuple[str, ...] = ()

    def body(self) -> dict[str, Any]:
        out: dict[str, Any] = {"policy": self.policy, "phase": self.phase,
                               "path_frame": [float(x) for x in self.path_frame]}
        for n in JOINT_ARRAYS:
            out[n] = [float(x) for x in getattr(self, n)]
        out.update(battery_v=self.battery_v, link=self.link, faults=list(self.faults))
        return out

    @classmethod
    def parse_body(cls, d: dict, flags: list[str]) -> dict[str, Any]:
        out: dict[str, Any] = {"policy": v.string(d, "policy"),
                               "phase": v.optional_number(d, "phase"),
                               "path_frame": v.number_list(d, "path_frame", 3)}
        for n in JOINT_ARRAYS:
            out[n] = v.number_list(d, n, ROBOT.num_joints)
        out["battery_v"] = v.number(d, "battery_v")
        out["link"] = v.obj(d, "link")
        v.all_finite(out["link"], "link")
        faults = d.get("faults", [])
        if not isinstance(faults, list) or not all(isinstance(f, str) for f in faults):
            raise Rejected("bad_field", "faults must be a list of strings")
        out["faults"] = tuple(faults)
        return out


@dataclass(frozen=True, kw_only=True)
class HeartbeatMsg(Message):
    """Presence and liveness at a steady rate (both directions); ``role`` is the sender's."""

    TYPE: ClassVar[str] = "heartbeat"
    role: str = "operator"

    def body(self) -> dict[str, Any]:
        return {"role": self.role}

    @classmethod
    def parse_body(cls, d: dict, flags: list[str]) -> dict[str, Any]:
        return {"role": v.string(d, "role", choices=ROLES)}


MESSAGE_TYPES: dict[str, type[Message]] = {
    c.TYPE: c for c in (PolicyMsg, ShowMsg, AudioMsg, InputMsg, CueMsg, StateMsg, HeartbeatMsg)
}


@functools.cache
def _known_fields(cls: type[Message]) -> frozenset[str]:
    """Every top-level field a message of ``cls`` may carry."""
    return frozenset(HEADER_FIELDS) | {f.name for f in fields(cls)} - {"flags"}


def from_dict(d: Any) -> Message:
    """Validate a decoded JSON object and build its message. Raises ``Rejected``."""
    if not isinstance(d, dict):
        raise Rejected("bad_field", "a message must be a JSON object")
    version = d.get("version")
    if isinstance(version, bool) or version != PROTOCOL_VERSION:
        raise Rejected("wrong_version", f"version {version!r}, expected {PROTOCOL_VERSION}")
    msg_type = d.get("type")
    cls = MESSAGE_TYPES.get(msg_type) if isinstance(msg_type, str) else None
    if cls is None:
        raise Rejected("unknown_type", f"type {msg_type!r}; valid: {', '.join(MESSAGE_TYPES)}")
    robot, sender = v.string(d, "robot"), v.string(d, "sender")
    try:
        check_name("robot", robot)
    except ValueError as e:
        raise Rejected("bad_field", str(e)) from None
    header = {"robot": robot, "sender": sender, "seq": v.integer(d, "seq"), "t": v.number(d, "t")}
    extra = set(d) - _known_fields(cls)
    if extra:
        raise Rejected("bad_field", f"unknown fields {sorted(extra)} for type {msg_type!r}")
    flags: list[str] = []
    body = cls.parse_body(d, flags)
    return cls(**header, **body, flags=tuple(flags))
