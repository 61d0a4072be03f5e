"""Apply a button map to a stream of InputFrames: edges, short/long presses, holds, axes.

``Mapper.update(frame, t)`` returns the operator's ``Intents`` for that tick.
Time is passed in (seconds on the injected clock), so the same frames at the
same times always give the same intents.

Modifiers (declared in the map, for example the Xbox guide button): a binding
``with`` a modifier sees its input only when the modifier was held at the
moment the input went down; a binding without one sees its input only when no
modifier was held then.
"""

from __future__ import annotations

from typing import NamedTuple

from puppet.input.frame import AXES, InputFrame
from puppet.input.mapping import AXIS_INTENTS, Binding, ButtonMap


class Intents(NamedTuple):
    """What the operator asks for in one tick.

    ``actions``: discrete actions fired this tick, in map order (``stand``,
    ``clip:yes``, ``episodic:jump``, ...). ``holds``: level actions currently
    held (``velocity_gain_full``). ``axes``: every intent of AXIS_INTENTS, -1..1.
    """

    t: float
    actions: tuple[str, ...]
    holds: frozenset[str]
    axes: dict[str, float]


def _held_inputs(frame: InputFrame) -> set[str]:
    """Buttons, paddles, keys and trackpad quadrants (``pad0_upper_left``) held in ``frame``."""
    held = set(frame.buttons) | set(frame.paddles)
    for touch in frame.touches:
        held.add(f"pad{touch.pad}_{touch.quadrant()}")
    return held


class Mapper:
    """Stateful application of one ButtonMap."""

    def __init__(self, button_map: ButtonMap) -> None:
        self.map = button_map
        self._modifiers = set(button_map.modifiers)
        self._by_input: dict[str, list[tuple[int, Binding]]] = {}
        for i, b in enumerate(button_map.bindings):
            self._by_input.setdefault(b.input, []).append((i, b))
        # Per input: time it went down and the modifier held then ("" for none), or absent.
        self._down: dict[str, tuple[float, str]] = {}
        self._long_fired: set[int] = set()

    def reset(self) -> None:
        self._down.clear()
        self._long_fired.clear()

    def _value(self, name: str, frame: InputFrame, held: set[str]) -> float:
        if name in AXES:
            return frame.axis(name)
        return 1.0 if name in held else 0.0

    def update(self, frame: InputFrame, t: float) -> Intents:
        if not frame.connected:  # device lost: forget presses without firing their releases
            self.reset()
            return Intents(t, (), frozenset(), dict.fromkeys(AXIS_INTENTS, 0.0))
        held = _held_inputs(frame)
        actions: list[str] = []
        holds: set[str] = set()
        if held or self._down:
            modifier_now = next((m for m in self.map.modifiers if m in held), "")
            for name, bindings in self._by_input.items():
                is_held = name in held
                state = self._down.get(name)
                if state is None and not is_held:
                    continue
                pressed = released = False
                if is_held and state is None:
                    state = self._down[name] = (t, modifier_now)
                    pressed = True
                elif not is_held:
                    del self._down[name]
                    released = True
                since, modifier = state
                for i, b in bindings:
                    if modifier != (b.modifier or ""):
                        continue
                    when = b.when
                    if when == "press":
                        if pressed:
                            actions.append((i, b.action))
                    elif when == "release":
                        if released:
                            actions.append((i, b.action))
                    elif when == "short":
                        if released and t - since < b.long_s:
                            actions.append((i, b.action))
                    elif when == "long":
                        if released:
                            self._long_fired.discard(i)
                        elif i not in self._long_fired and t - since >= b.long_s:
                            actions.append((i, b.action))
                            self._long_fired.add(i)
                    elif not released:  # hold
                        holds.add(b.action)
            actions.sort()  # map order, whatever the input order

        axes = dict.fromkeys(AXIS_INTENTS, 0.0)
        values = frame.axes
        for a in self.map.axes:
            if a.input is not None:
                v = values.get(a.input, 0.0) * a.scale
            else:
                v = self._value(a.positive, frame, held) - self._value(a.negative, frame, held)
            axes[a.intent] = -1.0 if v < -1.0 else 1.0 if v > 1.0 else v
        return Intents(t=t, actions=tuple(a for _, a in actions), holds=frozenset(holds), axes=axes)
