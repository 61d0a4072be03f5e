"""Button maps (mappings/*.yaml): which control triggers which operator action.

A map binds inputs (buttons, paddles, trackpad quadrants, keys, axes) to the
operator's actions and continuous axes. How a press counts -- edge, release,
short or long press, hold -- and the long-press time are properties of the
map, not of the code. The format is documented in docs/mappings.md.

Loading validates everything and fails with ``MappingError`` naming the file,
the key (for example ``bindings[3].when``) and the reason. ``Mapper`` in
puppet/input/gestures.py applies a loaded map to InputFrames.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

from puppet.input.frame import AXES, BUTTONS, KEY_PREFIX, PADDLES, QUADRANTS

FORMAT = "puppet-mapping/1"
MAPPINGS_DIR = Path(__file__).resolve().parents[2] / "mappings"

# Discrete actions; parametrised ones are written "<kind>:<name>".
ACTIONS: tuple[str, ...] = (
    "motion_stop", "homing", "stand", "walk_toggle", "tuck", "cancel", "background_on",
    "audio_level", "lamp_toggle",
)
PARAM_ACTIONS: tuple[str, ...] = ("clip", "episodic", "audio")
# Level actions: true while their binding is held (gesture "hold").
HOLD_ACTIONS: tuple[str, ...] = ("velocity_gain_full",)
# Continuous intents, each -1..1 in the robot's sign convention (docs/mappings.md).
AXIS_INTENTS: tuple[str, ...] = (
    "posture_pitch", "posture_yaw", "posture_roll", "gaze_pitch", "gaze_yaw",
    "head_height", "head_roll",
)
GESTURES: tuple[str, ...] = ("press", "release", "short", "long", "hold")
DEVICES: tuple[str, ...] = ("gamepad", "keyboard")
TOUCH_INPUTS: tuple[str, ...] = tuple(f"pad{p}_{q}" for p in (0, 1) for q in QUADRANTS)


MAX_SCALE = 1e6  # largest axis scale magnitude (intents are clamped to -1..1 anyway)


def _seconds(x: Any) -> bool:
    """A long-press time: a number of seconds in [0.05, 5] (not a bool)."""
    return isinstance(x, (int, float)) and not isinstance(x, bool) and 0.05 <= x <= 5.0


class MappingError(ValueError):
    """A button map is malformed: the message names the file, the key and the reason."""


@dataclass(frozen=True)
class Binding:
    """One input -> action rule. ``modifier`` must be held when ``input`` goes down."""

    input: str
    when: str
    action: str
    modifier: str | None = None
    long_s: float = 0.5


@dataclass(frozen=True)
class AxisBinding:
    """An axis intent from an axis (``input`` times ``scale``) or from a positive/negative pair
    of inputs (each a button, key or trigger axis; value = positive - negative)."""

    intent: str
    input: str | None = None
    scale: float = 1.0
    positive: str | None = None
    negative: str | None = None


@dataclass(frozen=True)
class ButtonMap:
    """A validated button map."""

    name: str
    device: str
    path: str
    long_press_s: float
    modifiers: tuple[str, ...]
    bindings: tuple[Binding, ...]
    axes: tuple[AxisBinding, ...]
    labels: dict[str, str]

    def actions(self) -> set[str]:
        """Every action some binding reaches."""
        return {b.action for b in self.bindings}

    def clip_names(self) -> set[str]:
        return {b.action.split(":", 1)[1] for b in self.bindings if b.action.startswith("clip:")}


def _valid_inputs(device: str) -> set[str]:
    if device == "gamepad":
        return set(BUTTONS) | set(PADDLES) | set(TOUCH_INPUTS)
    return set()  # keys are checked by name with pygame


def _is_key(name: str) -> bool:
    if not name.startswith(KEY_PREFIX):
        return False
    import pygame

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            pygame.key.key_code(name[len(KEY_PREFIX):].replace("_", " "))
        except ValueError:
            return False
    return True


class _Loader:
    def __init__(self, path: Path) -> None:
        self.path = path

    def fail(self, key: str, reason: str) -> MappingError:
        return MappingError(f"{self.path}: {key}: {reason}")

    def resolve(self, name: Any, key: str, device: str, labels: dict[str, str],
                allow_axes: bool = False) -> str:
        if not isinstance(name, str):
            raise self.fail(key, f"expected an input name, got {name!r}")
        name = labels.get(name, name)
        if name in _valid_inputs(device) or (allow_axes and device == "gamepad" and name in AXES):
            return name
        if device == "keyboard" and _is_key(name):
            return name
        if device == "keyboard":
            raise self.fail(key, f"unknown key {name!r}; keys are 'key_' + a pygame key name "
                                 "with spaces as underscores (key_w, key_left_shift)")
        valid = sorted(_valid_inputs(device) | (set(AXES) if allow_axes else set()) | set(labels))
        raise self.fail(key, f"unknown input {name!r}; valid: {', '.join(valid)}")

    def action(self, name: Any, key: str, gesture: str) -> str:
        if not isinstance(name, str):
            raise self.fail(key, f"expected an action name, got {name!r}")
        if gesture == "hold":
            if name not in HOLD_ACTIONS:
                raise self.fail(key, f"gesture 'hold' needs a level action ({', '.join(HOLD_ACTIONS)}), "
                                     f"got {name!r}")
            return name
        if name in ACTIONS:
            return name
        kind, _, arg = name.partition(":")
        if kind in PARAM_ACTIONS and arg:
            if kind == "episodic":
                from puppet.control.modes import EPISODIC_MOTIONS

                if arg not in EPISODIC_MOTIONS:
                    raise self.fail(key, f"unknown episodic motion {arg!r}; valid: "
                                         f"{', '.join(EPISODIC_MOTIONS)}")
            return name
        raise self.fail(key, f"unknown action {name!r}; valid: {', '.join(ACTIONS + HOLD_ACTIONS)} "
                             f"or {', '.join(k + ':<name>' for k in PARAM_ACTIONS)}")

    def load(self, data: Any) -> ButtonMap:
        if not isinstance(data, dict):
            raise self.fail("<top>", "expected a mapping at the top level")
        known = {"format", "name", "device", "long_press_s", "labels", "modifiers", "bindings",
                 "axes", "description"}
        for k in data:
            if k not in known:
                raise self.fail(str(k), f"unknown key; valid: {', '.join(sorted(known))}")
        if data.get("format") != FORMAT:
            raise self.fail("format", f"expected {FORMAT!r}, got {data.get('format')!r}")
        name = data.get("name")
        if not isinstance(name, str) or not name:
            raise self.fail("name", "missing or not a string")
        device = data.get("device")
        if device not in DEVICES:
            raise self.fail("device", f"expected one of {', '.join(DEVICES)}, got {device!r}")
        long_press_s = data.get("long_press_s", 0.5)
        if not _seconds(long_press_s):
            raise self.fail("long_press_s", f"expected seconds in [0.05, 5], got {long_press_s!r}")
        labels = data.get("labels", {}) or {}
        if not isinstance(labels, dict):
            raise self.fail("labels", "expected a mapping label -> input name")
        labels = {str(k): v for k, v in labels.items()}
        for k, v in labels.items():
            self.resolve(v, f"labels.{k}", device, {}, allow_axes=True)
        modifiers = data.get("modifiers", []) or []
        if not isinstance(modifiers, list):
            raise self.fail("modifiers", "expected a list of input names")
        modifiers = tuple(self.resolve(m, f"modifiers[{i}]", device, labels)
                          for i, m in enumerate(modifiers))
        bindings = self.bindings(data.get("bindings"), device, labels, modifiers, long_press_s)
        axes = self.axes(data.get("axes", {}) or {}, device, labels)
        return ButtonMap(name, device, str(self.path), float(long_press_s), modifiers, bindings,
                         axes, labels)

    def bindings(self, raw: Any, device: str, labels: dict[str, str], modifiers: tuple[str, ...],
                 long_press_s: float) -> tuple[Binding, ...]:
        if not isinstance(raw, list) or not raw:
            raise self.fail("bindings", "expected a non-empty list")
        out = []
        seen: dict[tuple, int] = {}
        for i, b in enumerate(raw):
            key = f"bindings[{i}]"
            if not isinstance(b, dict):
                raise self.fail(key, "expected a mapping with input, when, action")
            for k in b:
                if k not in ("input", "when", "action", "with", "long_s"):
                    raise self.fail(f"{key}.{k}", "unknown key; valid: input, when, action, with, long_s")
            for k in ("input", "when", "action"):
                if k not in b:
                    raise self.fail(f"{key}.{k}", "missing")
            inp = self.resolve(b["input"], f"{key}.input", device, labels)
            if inp in modifiers:
                raise self.fail(f"{key}.input", f"{inp!r} is a modifier and cannot be bound itself")
            on = b["when"]
            if on not in GESTURES:
                raise self.fail(f"{key}.when", f"unknown gesture {on!r}; valid: {', '.join(GESTURES)}")
            action = self.action(b["action"], f"{key}.action", on)
            modifier = None
            if "with" in b:
                modifier = self.resolve(b["with"], f"{key}.with", device, labels)
                if modifier not in modifiers:
                    raise self.fail(f"{key}.with", f"{modifier!r} is not declared in 'modifiers'")
            long_s = b.get("long_s", long_press_s)
            if not _seconds(long_s):
                raise self.fail(f"{key}.long_s", f"expected seconds in [0.05, 5], got {long_s!r}")
            ident = (inp, modifier, on)
            if ident in seen and on != "hold":
                raise self.fail(key, f"duplicates bindings[{seen[ident]}] ({inp}, {on}"
                                     f"{', with ' + modifier if modifier else ''})")
            seen[ident] = i
            out.append(Binding(inp, on, action, modifier, float(long_s)))
        return tuple(out)

    def axes(self, raw: Any, device: str, labels: dict[str, str]) -> tuple[AxisBinding, ...]:
        if not isinstance(raw, dict):
            raise self.fail("axes", "expected a mapping intent -> binding")
        out = []
        for intent, spec in raw.items():
            key = f"axes.{intent}"
            if intent not in AXIS_INTENTS:
                raise self.fail(key, f"unknown axis intent; valid: {', '.join(AXIS_INTENTS)}")
            if not isinstance(spec, dict):
                raise self.fail(key, "expected {input, scale} or {positive, negative}")
            for k in spec:
                if k not in ("input", "scale", "positive", "negative"):
                    raise self.fail(f"{key}.{k}", "unknown key; valid: input, scale, positive, negative")
            if "input" in spec:
                if "positive" in spec or "negative" in spec:
                    raise self.fail(key, "give either 'input' or 'positive'/'negative', not both")
                inp = self.resolve(spec["input"], f"{key}.input", device, labels, allow_axes=True)
                if inp not in AXES:
                    raise self.fail(f"{key}.input", f"{inp!r} is not an axis; valid: {', '.join(AXES)}")
                scale = spec.get("scale", 1.0)
                if (isinstance(scale, bool) or not isinstance(scale, (int, float)) or scale == 0
                        or not -MAX_SCALE <= scale <= MAX_SCALE):  # NaN fails the range too
                    raise self.fail(f"{key}.scale", f"expected a non-zero number in "
                                                    f"[-{MAX_SCALE:g}, {MAX_SCALE:g}], got {scale!r}")
                out.append(AxisBinding(intent, input=inp, scale=float(scale)))
            else:
                if "positive" not in spec or "negative" not in spec:
                    raise self.fail(key, "needs 'input' or both 'positive' and 'negative'")
                pos = self.resolve(spec["positive"], f"{key}.positive", device, labels, allow_axes=True)
                neg = self.resolve(spec["negative"], f"{key}.negative", device, labels, allow_axes=True)
                out.append(AxisBinding(intent, positive=pos, negative=neg))
        return tuple(out)


def load_mapping(path: Path | str) -> ButtonMap:
    """Load and validate a button map; raises MappingError (file, key, reason)."""
    path = Path(path)
    if not path.is_file() and not path.suffix:
        path = MAPPINGS_DIR / f"{path}.yaml"
    if not path.is_file():
        available = sorted(p.stem for p in MAPPINGS_DIR.glob("*.yaml"))
        raise MappingError(f"{path}: file not found; maps in {MAPPINGS_DIR}: {', '.join(available)}")
    try:
        data = yaml.safe_load(path.read_text())
    except UnicodeDecodeError as e:
        raise MappingError(f"{path}: <file>: not UTF-8 text ({e.reason} at byte {e.start})") from None
    except yaml.YAMLError as e:
        raise MappingError(f"{path}: <yaml>: {e}") from None
    except RecursionError:
        raise MappingError(f"{path}: <yaml>: nested too deeply") from None
    return _Loader(path).load(data)
