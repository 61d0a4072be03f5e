"""InputFrame: one timestamped snapshot of the operator's controls.

Every input source (SDL gamepad, keyboard, scripted list, a remote client over
Zenoh, the show player) produces this one type; the mapping turns it into
operator intents. It is a plain dataclass that converts to and from a dict of
JSON types (``to_dict`` / ``from_dict``) so it can travel over the wire and be
written to show files.

Conventions:

* ``axes``: stick axes in -1..1 with **y positive up** (pushing the stick
  away from you) and x positive right; triggers in 0..1. Names follow SDL's
  GameController API: ``leftx, lefty, rightx, righty, lefttrigger,
  righttrigger``. Deadzones are applied by the source.
* ``buttons``: names of the buttons held down, SDL GameController names
  (``a, b, x, y, back, guide, start, leftstick, rightstick, leftshoulder,
  rightshoulder, dpup, dpdown, dpleft, dpright, misc1, touchpad``) or, from
  the keyboard, ``key_<pygame key name>`` (``key_w``, ``key_space``).
* ``paddles``: names of the back paddles held down, ``paddle1..paddle4``
  (SDL buttons 16-19; on a Steam Deck paddle1 = R4, paddle2 = L4,
  paddle3 = R5, paddle4 = L5).
* ``touches``: fingers on the trackpads, x and y in 0..1 from the top-left
  corner of the pad (SDL touchpad convention); pad 0 is the left trackpad.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

AXES: tuple[str, ...] = ("leftx", "lefty", "rightx", "righty", "lefttrigger", "righttrigger")
BUTTONS: tuple[str, ...] = (
    "a", "b", "x", "y", "back", "guide", "start", "leftstick", "rightstick",
    "leftshoulder", "rightshoulder", "dpup", "dpdown", "dpleft", "dpright", "misc1", "touchpad",
)
PADDLES: tuple[str, ...] = ("paddle1", "paddle2", "paddle3", "paddle4")
KEY_PREFIX = "key_"


@dataclass(frozen=True)
class Touch:
    """One finger on a trackpad: pad index, finger id, position (0..1, from top-left), pressure (0..1)."""

    pad: int
    finger: int
    x: float
    y: float
    pressure: float = 1.0

    def quadrant(self) -> str:
        """``upper_left``, ``upper_right``, ``lower_left`` or ``lower_right`` (split at 0.5)."""
        return ("upper" if self.y < 0.5 else "lower") + ("_left" if self.x < 0.5 else "_right")


QUADRANTS: tuple[str, ...] = ("upper_left", "upper_right", "lower_left", "lower_right")


@dataclass(frozen=True)
class InputFrame:
    """A snapshot of the controls at time ``t`` (seconds, on the injected clock).

    ``axes`` maps axis name to value (sticks -1..1, y up; triggers 0..1); a missing
    axis reads 0. ``buttons`` and ``paddles`` hold the names of what is pressed.
    ``touches`` lists the fingers on the trackpads. ``connected`` is False when the
    source has no device (a frame with nothing pressed). ``source`` names the producer.
    """

    t: float
    axes: dict[str, float] = field(default_factory=dict)
    buttons: frozenset[str] = frozenset()
    paddles: frozenset[str] = frozenset()
    touches: tuple[Touch, ...] = ()
    connected: bool = True
    source: str = ""

    def axis(self, name: str) -> float:
        return self.axes.get(name, 0.0)

    def pressed(self, name: str) -> bool:
        """Whether button, key or paddle ``name`` is held."""
        return name in self.buttons or name in self.paddles

    def to_dict(self) -> dict[str, Any]:
        """A dict of JSON types (sorted lists, so equal frames give equal dicts)."""
        return {
            "t": float(self.t),
            "axes": {k: float(v) for k, v in sorted(self.axes.items())},
            "buttons": sorted(self.buttons),
            "paddles": sorted(self.paddles),
            "touches": [[tc.pad, tc.finger, tc.x, tc.y, tc.pressure] for tc in self.touches],
            "connected": self.connected,
            "source": self.source,
        }

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> "InputFrame":
        """Inverse of ``to_dict``; raises ValueError naming the field that is wrong."""
        if not isinstance(data, dict):
            raise ValueError(f"InputFrame: expected a dict, got {type(data).__name__}")
        try:
            t = float(data["t"])
        except (KeyError, TypeError, ValueError):
            raise ValueError("InputFrame: field 't' missing or not a number") from None
        axes = data.get("axes", {})
        if not isinstance(axes, dict) or not all(isinstance(v, (int, float)) for v in axes.values()):
            raise ValueError("InputFrame: field 'axes' must map names to numbers")
        for name in ("buttons", "paddles"):
            v = data.get(name, [])
            if not isinstance(v, (list, tuple)) or not all(isinstance(b, str) for b in v):
                raise ValueError(f"InputFrame: field {name!r} must be a list of names")
        touches = []
        for i, tc in enumerate(data.get("touches", [])):
            if not isinstance(tc, (list, tuple)) or len(tc) != 5:
                raise ValueError(f"InputFrame: touches[{i}] must be [pad, finger, x, y, pressure]")
            touches.append(Touch(int(tc[0]), int(tc[1]), float(tc[2]), float(tc[3]), float(tc[4])))
        return cls(
            t=t,
            axes={str(k): float(v) for k, v in axes.items()},
            buttons=frozenset(data.get("buttons", [])),
            paddles=frozenset(data.get("paddles", [])),
            touches=tuple(touches),
            connected=bool(data.get("connected", True)),
            source=str(data.get("source", "")),
        )
