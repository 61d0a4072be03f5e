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

ZERO_AXES = dict.fromkeys(AXIS_INTENTS, 0.0)  # every axis intent at rest; copy before changing it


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
    held = {*frame.buttons, *frame.paddles}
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
        # The axis bindings resolved once (whether each pair input is an axis), for update's
        # per-tick loop: (intent, axis input or None, scale, positive, is axis, negative, is axis).
        self._axis_rules = tuple((a.intent, a.input, a.scale, a.positive, a.positive in AXES,
                                  a.negative, a.negative in AXES) for a in button_map.axes)

    def reset(self) -> None:
        self._down.clear()
        self._long_fired.clear()

    def update(self, frame: InputFrame, t: float) -> Intents:
        if not frame.connected:  # device lost: forget presses without firing their releases
            self.reset()
            return Intents(t, (), frozenset(), ZERO_AXES.copy())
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

        axes = ZERO_AXES.copy()
        values = frame.axes
        for intent, inp, scale, pos, pos_axis, neg, neg_axis in self._axis_rules:
            if inp is not None:
                v = values.get(inp, 0.0) * scale
            else:  # a pair: an axis reads its value, a button 1 when held
                v = ((values.get(pos, 0.0) if pos_axis else 1.0 if pos in held else 0.0)
                     - (values.get(neg, 0.0) if neg_axis else 1.0 if neg in held else 0.0))
            axes[intent] = -1.0 if v < -1.0 else 1.0 if v > 1.0 else v
        return Intents(t, tuple([a for _, a in actions]), frozenset(holds), axes)
